// Alg. 3's categorical fusion (lines 21–24 and 29–30), exactly as written:
//
//   p_hist = Σ_i w_i p_i                                                   (line 21)
//   C_ij = JS(δ_i, δ_j): 0 on the diagonal, log 2 elsewhere                 (line 22)
//   K = exp(−C/ε); Sinkhorn between p_t and p_hist; P* = diag(u) K diag(v)  (line 24)
//   p̃_t = P*ᵀ p_t, normalised to sum 1                                      (line 30)
//
// Note the algebra of line 30: (P*ᵀ p_t)_j = Σ_i P*_ij p_t,i — the plan applied to the current
// distribution once more, not the plan's column marginal (which would be p_hist). The audit
// (alg3-fusion) compares it with the alignment of eq. 15. Consequences (checked in
// tests/reference/categorical_fusion_test.cc):
//   normaliser 1ᵀP*ᵀp = (P*1)ᵀp = ‖p‖², so p̃ = P*ᵀp / ‖p‖²;
//   p uniform (on its support)  ⇒ P*ᵀp = p_hist / n ⇒ p̃ = p_hist, for every ε;
//   p_hist = p, ε → 0           ⇒ P* → diag(p)     ⇒ p̃ → p ⊙ p / ‖p‖² (≠ p unless p is uniform);
//   ε → ∞                       ⇒ P* → p p_histᵀ   ⇒ p̃ → p_hist;
//   p_hist_j = 0                ⇒ p̃_j = 0.
// Outcome (never a silently invalid result): `valid` is true iff fused is a probability vector.
// It is false only when the Sinkhorn iteration failed before its first sweep completed
// (plain-domain underflow or overflow; plan = 0, so 1ᵀP*ᵀp = 0 and line 30 cannot normalise):
// fused is then the zero vector. `converged` copies sinkhorn.converged: an unconverged plan
// (max_iter reached, or a later sweep underflowed) still gives a valid fused, from the last
// complete sweep. `message` says what went wrong, empty iff ok(). Preconditions: p, p_hist
// probability vectors of one size ("p", "p_hist"; the tolerance rule is kProbabilitySumTolerance in
// core/errors.h: renormalise float32 input in double); ε > 0.
#pragma once

#include <Eigen/Core>
#include <string>

#include "reference/sinkhorn.h"

namespace mnemo {

// C_ij = JS(δ_i, δ_j): the Jensen–Shannon divergence between point masses (natural log).
Eigen::MatrixXd JensenShannonPointMassCost(Eigen::Index n);

struct CategoricalFusionResult {
  Eigen::VectorXd fused;    ///< p̃_t, a probability vector iff `valid`
  SinkhornResult sinkhorn;  ///< the plan and its diagnostics
  bool valid = false;       ///< fused is a probability vector (the plan has mass)
  bool converged = false;   ///< sinkhorn.converged
  std::string message;      ///< what is wrong when !ok(), else empty

  bool ok() const { return valid && converged; }
};

// `sinkhorn.epsilon` is ε of line 24 (no value in the paper: Alg. 3 line 1 lists it as a
// hyperparameter; the defaults are sinkhorn.h's, ours).
CategoricalFusionResult CategoricalFuse(const Eigen::VectorXd& p,
                                        const Eigen::VectorXd& p_hist,
                                        const SinkhornOptions& sinkhorn = {});

}  // namespace mnemo
