#include "reference/adaptive_gate.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/errors.h"

namespace mnemo {
namespace {

// ε of eq. 10 is both the denominator's stabiliser and the clip margin, so it must leave a
// non-empty clip range [ε, 1 − ε]: 0 < ε < 1/2.
void RequireGateEps(double eps) {
  if (!std::isfinite(eps) || !(eps > 0.0) || !(eps < 0.5))
    ThrowInvalid("eps", fmt::format("must be in (0, 0.5) (got {})", FormatNumber(eps)));
}

void RequireGateInputs(const Eigen::VectorXd& grad_hist, const Eigen::VectorXd& grad, double eps) {
  RequireNonEmpty(grad.size(), "grad");
  RequireSize(grad_hist.size(), grad.size(), "grad_hist");
  RequireFinite(grad, "grad");
  RequireFinite(grad_hist, "grad_hist");
  RequireGateEps(eps);
}

}  // namespace

double GateCosine(const Eigen::VectorXd& grad_hist, const Eigen::VectorXd& grad, double eps) {
  RequireGateInputs(grad_hist, grad, eps);
  // ‖∇_t^hist‖ and ‖∇_t‖ (eq. 10), scaled so that finite entries never overflow the norm.
  const double norm_hist = grad_hist.stableNorm();
  const double norm_grad = grad.stableNorm();
  // Empty memory (∇^hist = 0) or a vanishing ∇_t: ⟨∇^hist, ∇_t⟩ = 0, so c = 0 (eq. 10).
  if (norm_hist == 0.0 || norm_grad == 0.0) return 0.0;
  // cos = ⟨∇^hist/‖∇^hist‖, ∇_t/‖∇_t‖⟩ ∈ [−1, 1] (Cauchy–Schwarz; the clamp removes rounding).
  const double cosine = std::clamp((grad_hist / norm_hist).dot(grad / norm_grad), -1.0, 1.0);
  // p = ‖∇^hist‖ ‖∇_t‖, the unstabilised denominator of eq. 10 (may round to +inf: then ε/p = 0).
  const double p = norm_hist * norm_grad;
  // c = ⟨∇^hist, ∇_t⟩ / (p + ε) = cos · 1 / (1 + ε/p) (eq. 10, rewritten to avoid overflow).
  return cosine / (1.0 + eps / p);
}

double Sigmoid(double x) {
  if (std::isnan(x)) ThrowInvalid("x", fmt::format("must not be NaN (got {})", FormatNumber(x)));
  if (x >= 0.0) {
    // σ(x) = 1 / (1 + e^{−x}) for x ≥ 0: e^{−x} ∈ (0, 1], no overflow.
    return 1.0 / (1.0 + std::exp(-x));
  }
  // σ(x) = e^{x} / (1 + e^{x}) for x < 0: e^{x} ∈ (0, 1), no overflow, no cancellation.
  const double e = std::exp(x);
  return e / (1.0 + e);
}

double AdaptiveGate(const Eigen::VectorXd& grad_hist,
                    const Eigen::VectorXd& grad,
                    double alpha,
                    double eps) {
  RequireFinite(alpha, "alpha");
  // c = ⟨∇^hist, ∇_t⟩ / (‖∇^hist‖ ‖∇_t‖ + ε), |c| < 1 (eq. 10); validates grad, grad_hist, eps.
  const double c = GateCosine(grad_hist, grad, eps);
  // σ(α c), with |α c| ≤ |α| finite (eq. 10).
  const double gate = Sigmoid(alpha * c);
  // β_t = clip(σ(α c), ε, 1 − ε) (eq. 10).
  return std::clamp(gate, eps, 1.0 - eps);
}

}  // namespace mnemo
