#include "reference/categorical_fusion.h"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "core/errors.h"

namespace mnemo {

Eigen::MatrixXd JensenShannonPointMassCost(Eigen::Index n) {
  if (n < 1) ThrowInvalid("n", fmt::format("must be >= 1 (got {})", n));
  // JS(δ_i, δ_j) = ½ KL(δ_i ‖ m) + ½ KL(δ_j ‖ m), m = ½(δ_i + δ_j): ½ log 2 + ½ log 2 = log 2 for
  // i ≠ j, and 0 for i = j (Alg. 3 line 22).
  Eigen::MatrixXd cost = Eigen::MatrixXd::Constant(n, n, std::numbers::ln2);  // C_ij = log 2
  cost.diagonal().setZero();                                                  // C_ii = 0
  return cost;
}

CategoricalFusionResult CategoricalFuse(const Eigen::VectorXd& p,
                                        const Eigen::VectorXd& p_hist,
                                        const SinkhornOptions& sinkhorn) {
  RequireProbabilityVector(p, "p");
  RequireProbabilityVector(p_hist, "p_hist");
  RequireSize(p_hist.size(), p.size(), "p_hist");
  sinkhorn.Validate();

  CategoricalFusionResult result;
  const Eigen::MatrixXd cost = JensenShannonPointMassCost(p.size());  // C (line 22)
  result.sinkhorn = Sinkhorn(p, p_hist, cost, sinkhorn);  // P* = diag(u) K diag(v) (line 24)
  const Eigen::VectorXd transported =
      result.sinkhorn.plan.transpose() * p;  // P*ᵀ p_t (line 30), (P*ᵀ p)_j = Σ_i P*_ij p_i
  const double mass = transported.sum();     // 1ᵀ P*ᵀ p = (P*1)ᵀ p ≈ ‖p‖² > 0
  // p̃_t = P*ᵀ p_t / 1ᵀ P*ᵀ p_t (line 30, "normalize"). mass = 0 only when the Sinkhorn iteration
  // failed before producing a plan (plan = 0, sinkhorn.converged = false); fused is then 0.
  result.valid = mass > 0.0 && std::isfinite(mass);
  result.fused = result.valid ? Eigen::VectorXd(transported / mass)
                              : Eigen::VectorXd(Eigen::VectorXd::Zero(p.size()));
  result.converged = result.sinkhorn.converged;
  if (!result.valid)
    result.message = fmt::format(
        "fused is not a probability vector: the plan has no mass (1ᵀP*ᵀp = {}), so line 30 "
        "cannot normalise; Sinkhorn: {}",
        FormatNumber(mass), result.sinkhorn.message);
  else if (!result.converged)
    result.message = fmt::format("Sinkhorn did not converge: {}", result.sinkhorn.message);
  return result;
}

}  // namespace mnemo
