#include "reference/perturbed_action.h"

#include <fmt/format.h>

#include <cmath>

#include "core/errors.h"

namespace mnemo {

void PerturbationSchedule::Validate() const {
  RequireNonNegative(lambda_min, "lambda_min");
  RequireFinite(lambda_max, "lambda_max");
  if (!(lambda_max >= lambda_min))
    ThrowInvalid("lambda_max", fmt::format("must be >= lambda_min = {} (got {})",
                                           FormatNumber(lambda_min), FormatNumber(lambda_max)));
  RequirePositive(t_max, "t_max");
  RequirePositive(eps, "eps");
}

double PerturbationSchedule::Lambda(double t) const {
  Validate();
  RequireInRange(t, 0.0, t_max, "t");
  // r = t / T_max ∈ [0, 1], the schedule's progress (eq. 11's λ_t).
  const double r = t / t_max;
  // λ_t = λ_min + r (λ_max − λ_min) (eq. 11's schedule); std::lerp is exact at r = 0 and r = 1
  // and monotone in r.
  return std::lerp(lambda_min, lambda_max, r);
}

PerturbedAction PerturbAction(const Eigen::VectorXd& action,
                              const Eigen::VectorXd& direction,
                              double t,
                              const PerturbationSchedule& schedule) {
  schedule.Validate();
  RequireNonEmpty(action.size(), "action");
  RequireSize(direction.size(), action.size(), "direction");
  RequireFinite(action, "action");
  RequireFinite(direction, "direction");

  PerturbedAction out;
  // λ_t of eq. 11's schedule; throws naming "t" unless 0 ≤ t ≤ T_max.
  out.lambda = schedule.Lambda(t);
  // ‖∇_t^all‖, scaled so that finite entries never overflow (eq. 11).
  const double norm = direction.stableNorm();
  // u = ∇_t^all / (‖∇_t^all‖ + ε), ‖u‖ < 1; u = 0 when ∇_t^all = 0 (eq. 11).
  const Eigen::VectorXd unit = direction / (norm + schedule.eps);
  // a_pert = π_θt(s_t) + λ_t u (eq. 11).
  out.action = action + out.lambda * unit;
  return out;
}

}  // namespace mnemo
