#include "reference/gradient_fusion.h"

#include <fmt/format.h>

#include <cmath>
#include <string>

#include "core/errors.h"
#include "reference/adaptive_gate.h"

namespace mnemo {

void GradientFusionOptions::Validate() const {
  if (form != FusionForm::kRecursive && form != FusionForm::kConvex)
    ThrowInvalid("form", fmt::format("is not a FusionForm (got {})", static_cast<int>(form)));
  RequireFinite(alpha, "alpha");
  if (!std::isfinite(eps) || !(eps > 0.0) || !(eps < 0.5))
    ThrowInvalid("eps", fmt::format("must be in (0, 0.5) (got {})", FormatNumber(eps)));
  if (beta.has_value()) RequireInRange(*beta, 0.0, 1.0, "beta");
}

FusedGradient FuseGradient(const Eigen::VectorXd& grad,
                           const Eigen::VectorXd& grad_hist,
                           const Eigen::VectorXd& grad_all_prev,
                           const GradientFusionOptions& options) {
  options.Validate();
  RequireNonEmpty(grad.size(), "grad");
  RequireSize(grad_hist.size(), grad.size(), "grad_hist");
  RequireSize(grad_all_prev.size(), grad.size(), "grad_all_prev");
  RequireFinite(grad, "grad");
  RequireFinite(grad_hist, "grad_hist");
  RequireFinite(grad_all_prev, "grad_all_prev");

  FusedGradient out;
  // β_t: the fixed β if given, otherwise the adaptive gate of eq. 10 on (∇_t^hist, ∇_t).
  out.beta = options.beta.has_value() ? *options.beta
                                      : AdaptiveGate(grad_hist, grad, options.alpha, options.eps);
  const double beta = out.beta;
  switch (options.form) {
    case FusionForm::kRecursive:
      // ∇_t^all = β_t ∇_{t−1}^all + (1 − β_t) ∇_t (eq. 9); ∇_t^hist enters only through β_t.
      out.fused = beta * grad_all_prev + (1.0 - beta) * grad;
      break;
    case FusionForm::kConvex:
      // ∇_t^all = (1 − β_t) ∇_t + β_t ∇_t^hist (App. B d_t; App. E eq. 45 with λ_t = β_t).
      out.fused = (1.0 - beta) * grad + beta * grad_hist;
      break;
  }
  return out;
}

const char* ToString(FusionForm form) {
  switch (form) {
    case FusionForm::kRecursive:
      return "recursive";
    case FusionForm::kConvex:
      return "convex";
  }
  MNEMO_CHECK(false) << "unknown FusionForm " << static_cast<int>(form);
  return "";
}

FusionForm ParseFusionForm(std::string_view name, std::string_view field) {
  if (name == "recursive") return FusionForm::kRecursive;
  if (name == "convex") return FusionForm::kConvex;
  ThrowInvalid(field, fmt::format("must be \"recursive\" or \"convex\" (got \"{}\")", name));
}

}  // namespace mnemo
