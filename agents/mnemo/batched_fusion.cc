#include "agents/mnemo/batched_fusion.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "agents/mnemo/float_checks.h"
#include "core/errors.h"
#include "reference/adaptive_gate.h"

namespace mnemo::batched {
namespace {

using Eigen::Index;

// ‖x.col(b)‖ in double (float entries: the squares cannot overflow a double).
double ColumnNorm(const Eigen::Ref<const Eigen::MatrixXf>& x, Index b) {
  double sq = 0.0;
  for (Index r = 0; r < x.rows(); ++r) sq += static_cast<double>(x(r, b)) * x(r, b);
  return std::sqrt(sq);
}

// β_b of eq. 10 for one column (reference GateCosine + AdaptiveGate).
double Gate(const Eigen::Ref<const Eigen::MatrixXf>& grad_hist,
            const Eigen::Ref<const Eigen::MatrixXf>& grad,
            Index b,
            double alpha,
            double eps) {
  const double norm_hist = ColumnNorm(grad_hist, b);  // ‖∇^hist‖
  const double norm_grad = ColumnNorm(grad, b);       // ‖∇_t‖
  double c = 0.0;  // empty memory or a vanishing ∇_t: c = 0 (eq. 10)
  if (norm_hist > 0.0 && norm_grad > 0.0) {
    double dot = 0.0;
    for (Index r = 0; r < grad.rows(); ++r)
      dot += (grad_hist(r, b) / norm_hist) * (grad(r, b) / norm_grad);
    const double cosine = std::clamp(dot, -1.0, 1.0);  // cos ∈ [−1, 1]
    c = cosine / (1.0 + eps / (norm_hist * norm_grad));  // ⟨·,·⟩ / (‖·‖‖·‖ + ε), eq. 10
  }
  return std::clamp(Sigmoid(alpha * c), eps, 1.0 - eps);  // clip(σ(α c), ε, 1 − ε), eq. 10
}

void RequireGateParameters(double alpha, double eps) {
  RequireFinite(alpha, "alpha");
  if (!std::isfinite(eps) || !(eps > 0.0) || !(eps < 0.5))
    ThrowInvalid("eps", fmt::format("must be in (0, 0.5) (got {})", FormatNumber(eps)));
}

void RequireSameShape(const Eigen::Ref<const Eigen::MatrixXf>& x,
                      const Eigen::Ref<const Eigen::MatrixXf>& like,
                      std::string_view rows_field,
                      std::string_view cols_field) {
  RequireSize(x.rows(), like.rows(), rows_field);
  RequireSize(x.cols(), like.cols(), cols_field);
}

}  // namespace

void AdaptiveGateBatch(const Eigen::Ref<const Eigen::MatrixXf>& grad_hist,
                       const Eigen::Ref<const Eigen::MatrixXf>& grad,
                       double alpha,
                       double eps,
                       Eigen::Ref<Eigen::VectorXf> beta) {
  RequireGateParameters(alpha, eps);
  RequireNonEmpty(grad.rows(), "grad rows");
  RequireSameShape(grad_hist, grad, "grad_hist rows", "grad_hist cols");
  RequireSize(beta.size(), grad.cols(), "beta size");
  RequireFiniteFloat(grad, "grad");
  RequireFiniteFloat(grad_hist, "grad_hist");
  for (Index b = 0; b < grad.cols(); ++b)
    beta(b) = static_cast<float>(Gate(grad_hist, grad, b, alpha, eps));
}

void FuseGradientBatch(const Eigen::Ref<const Eigen::MatrixXf>& grad,
                       const Eigen::Ref<const Eigen::MatrixXf>& grad_hist,
                       const Eigen::Ref<const Eigen::MatrixXf>& grad_all_prev,
                       const GradientFusionOptions& options,
                       Eigen::Ref<Eigen::MatrixXf> fused,
                       Eigen::Ref<Eigen::VectorXf> beta) {
  options.Validate();
  RequireNonEmpty(grad.rows(), "grad rows");
  RequireSameShape(grad_hist, grad, "grad_hist rows", "grad_hist cols");
  RequireSameShape(fused, grad, "fused rows", "fused cols");
  RequireSize(beta.size(), grad.cols(), "beta size");
  RequireFiniteFloat(grad, "grad");
  RequireFiniteFloat(grad_hist, "grad_hist");
  const bool recursive = options.form == FusionForm::kRecursive;
  const bool shared_prev = recursive && grad_all_prev.cols() == 1 && grad.cols() != 1;
  if (recursive) {
    RequireSize(grad_all_prev.rows(), grad.rows(), "grad_all_prev rows");
    if (!shared_prev) RequireSize(grad_all_prev.cols(), grad.cols(), "grad_all_prev cols");
    RequireFiniteFloat(grad_all_prev, "grad_all_prev");
  }
  for (Index b = 0; b < grad.cols(); ++b) {
    // β_b: the fixed β if given, otherwise the gate of eq. 10 on (∇^hist_b, ∇_b).
    const double beta_b = options.beta.has_value()
                              ? *options.beta
                              : Gate(grad_hist, grad, b, options.alpha, options.eps);
    beta(b) = static_cast<float>(beta_b);
    const Index prev_col = shared_prev ? 0 : b;
    for (Index r = 0; r < grad.rows(); ++r) {
      const double g = grad(r, b);
      fused(r, b) = static_cast<float>(
          recursive ? beta_b * grad_all_prev(r, prev_col) + (1.0 - beta_b) * g  // eq. 9
                    : (1.0 - beta_b) * g + beta_b * grad_hist(r, b));           // App. B / E
    }
  }
}

double PerturbActionBatch(const Eigen::Ref<const Eigen::MatrixXf>& actions,
                          const Eigen::Ref<const Eigen::MatrixXf>& direction,
                          double t,
                          const PerturbationSchedule& schedule,
                          Eigen::Ref<Eigen::MatrixXf> perturbed) {
  schedule.Validate();
  RequireNonEmpty(actions.rows(), "actions rows");
  RequireSameShape(direction, actions, "direction rows", "direction cols");
  RequireSameShape(perturbed, actions, "perturbed rows", "perturbed cols");
  RequireFiniteFloat(actions, "actions");
  RequireFiniteFloat(direction, "direction");
  const double lambda = schedule.Lambda(t);  // λ_t; throws naming "t" unless 0 ≤ t ≤ T_max
  for (Index b = 0; b < actions.cols(); ++b) {
    const double scale = lambda / (ColumnNorm(direction, b) + schedule.eps);  // λ_t / (‖∇^all‖ + ε)
    for (Index r = 0; r < actions.rows(); ++r)
      perturbed(r, b) = static_cast<float>(actions(r, b) + scale * direction(r, b));  // eq. 11
  }
  return lambda;
}

void ActorActionDirectionBatch(ActorUpdateForm form,
                               const Eigen::Ref<const Eigen::MatrixXf>& actions,
                               const Eigen::Ref<const Eigen::MatrixXf>& fused,
                               const Eigen::Ref<const Eigen::MatrixXf>& perturbed,
                               const Eigen::Ref<const Eigen::MatrixXf>& critic_grad,
                               Eigen::Ref<Eigen::MatrixXf> h) {
  RequireNonEmpty(h.rows(), "h rows");
  RequireNonEmpty(h.cols(), "h cols");
  switch (form) {
    case ActorUpdateForm::kPerturbedCritic:
      RequireSameShape(critic_grad, h, "critic_grad rows", "critic_grad cols");
      RequireFiniteFloat(critic_grad, "critic_grad");
      h = critic_grad;  // h = ∇_a Q(s, a)|_{a = a_pert} (eq. 12)
      return;
    case ActorUpdateForm::kChainRule:
      RequireSameShape(fused, h, "fused rows", "fused cols");
      RequireFiniteFloat(fused, "fused");
      h = fused;  // h = ∇^all(s) (App. E eq. 45–46)
      return;
    case ActorUpdateForm::kTargetRegression:
      RequireSameShape(actions, h, "actions rows", "actions cols");
      RequireSameShape(perturbed, h, "perturbed rows", "perturbed cols");
      RequireFiniteFloat(actions, "actions");
      RequireFiniteFloat(perturbed, "perturbed");
      h = perturbed - actions;  // h = a_pert − π_θ(s) (Alg. 2 line 16)
      return;
  }
  ThrowInvalid("form", fmt::format("is not an ActorUpdateForm (got {})", static_cast<int>(form)));
}

double AcrossBatchVariance(const Eigen::Ref<const Eigen::MatrixXf>& x) {
  RequireNonEmpty(x.cols(), "x cols");
  RequireFiniteFloat(x, "x");
  const auto n = static_cast<double>(x.cols());
  double total = 0.0;
  for (Index r = 0; r < x.rows(); ++r) {
    double mean = 0.0;
    for (Index b = 0; b < x.cols(); ++b) mean += x(r, b);
    mean /= n;  // x̄_r
    for (Index b = 0; b < x.cols(); ++b) total += (x(r, b) - mean) * (x(r, b) - mean);
  }
  return total / n;  // (1/B) Σ_b ‖x_b − x̄‖²
}

}  // namespace mnemo::batched
