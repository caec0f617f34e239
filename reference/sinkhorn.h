// Entropy-regularised optimal transport by Sinkhorn's iteration (eq. 16; Alg. 3 line 24).
//
//   P* = argmin_{P ∈ U(a, b)} ⟨C, P⟩ + ε Σ_ij P_ij (log P_ij − 1),  U(a,b) = {P ≥ 0 : P1 = a, Pᵀ1 =
//   b}.
//
// Eq. 16 writes "+ ε H(P)" with H the entropy; minimising ⟨C,P⟩ + ε·entropy would favour
// low-entropy plans and is not what Sinkhorn's iteration solves. The iteration below (and the
// paper's own K = exp(−C/ε) in Alg. 3) solves the problem with the negative entropy −H(P) = Σ P log
// P, as in Cuturi 2013 and POT (proofs_notes/notation.md).
//
//   kPlain (Alg. 3 line 24): K = exp(−C/ε); repeat u = a ⊘ (K v), v = b ⊘ (Kᵀ u); P = diag(u) K
//   diag(v). kLog: the same updates on the potentials f = ε log u, g = ε log v with log-sum-exp,
//         f_i = ε log a_i − ε LSE_j((g_j − C_ij)/ε),  g_j = ε log b_j − ε LSE_i((f_i − C_ij)/ε);
//         stable for small ε where K underflows.
// Both start from v = 1 (g = 0). After each sweep the column marginal is exact; the iteration
// stops when the marginal error ‖P1 − a‖₁ + ‖Pᵀ1 − b‖₁ ≤ tol (checked every iteration), or after
// max_iter sweeps (converged = false). Zero entries of a or b are allowed (their rows / columns of
// P are 0). In the plain domain an underflow of K v or Kᵀ u to 0 where the marginal is positive
// stops the iteration with converged = false and a message naming it: use the log domain.
//
// In the log domain the potentials stay finite, but the plan e^{(f_i+g_j−C_ij)/ε} can still
// overflow when ε is far below the rounding of f + g − C (|C| ≈ 1e12 at ε = 1e-8): that too stops
// the iteration with converged = false and a message naming it.
//
// When the iteration stops early (underflow/overflow), the result holds the last complete sweep
// (plan 0 and potentials 0 if the first sweep fails), `iterations` counts completed sweeps, and all
// outputs stay finite. K is formed with std::exp entry by entry: Eigen 3.4's vectorised exp clamps
// arguments below ≈ −708.4 to 5.6e-309 instead of 0, which hides the underflow and flattens P.
//
// Conditioning (a property of Sinkhorn, not of this code): when a 2-cycle of C gains Δ over the
// optimal matching, convergence takes of order e^{Δ/ε} sweeps, so small ε relative to the cost
// spread can exhaust max_iter (converged = false). Rounding in f_i + g_j − C_ij also floors the
// attainable marginal error near n·m·ulp(max|C|)/ε, so a tol below that never converges.
//
// Preconditions: a ∈ R^n, b ∈ R^m probability vectors (entries >= 0, |Σ − 1| <= 1e-9 absolute: the
// rule of kProbabilitySumTolerance in core/errors.h; renormalise float32 input in double), C ∈
// R^{n×m} finite, ε > 0, max_iter ≥ 1, tol > 0. Violations throw InvalidArgument naming "a", "b",
// "cost", "epsilon", "max_iter" or "tol".
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>

namespace mnemo {

enum class SinkhornDomain { kLog, kPlain };

// Provenance of the defaults: the paper gives none. Eq. 16 requires ε > 0 and Alg. 3 line 1 lists
// "Sinkhorn reg. ε" as a hyperparameter without a value; Alg. 3 line 24 says "iterate" without a
// count or a stopping rule.
struct SinkhornOptions {
  /// ε > 0, the entropic strength. Default 0.1: ours (a moderate value against costs of order 1,
  /// such as the JS cost log 2 of Alg. 3 line 22); not from the paper.
  double epsilon = 0.1;
  /// Iteration cap. Default 1000: ours, POT's default numItermax (not from the paper).
  int max_iter = 1000;
  /// Marginal-error threshold. Default 1e-9: ours, POT's default stopThr (not from the paper).
  double tol = 1e-9;
  /// Default kLog: ours. Alg. 3 line 24 writes the plain iteration; the log domain has the same
  /// fixed point and never underflows, so it is the safe default (kPlain reproduces line 24).
  SinkhornDomain domain = SinkhornDomain::kLog;

  void Validate() const;  // throws InvalidArgument naming the field
};

struct SinkhornResult {
  Eigen::MatrixXd plan;         ///< P*
  double transport_cost = 0.0;  ///< ⟨C, P*⟩ (no entropy term; POT's sinkhorn2)
  double objective = 0.0;       ///< ⟨C, P*⟩ + ε Σ P (log P − 1), with 0 log 0 = 0
  int iterations = 0;           ///< sweeps run
  double marginal_error = 0.0;  ///< ‖P1 − a‖₁ + ‖Pᵀ1 − b‖₁ at exit
  bool converged = false;       ///< marginal_error ≤ tol within max_iter
  std::string message;          ///< why it stopped
  Eigen::VectorXd f;            ///< dual potential ε log u (−inf where a_i = 0 → stored as 0)
  Eigen::VectorXd g;            ///< dual potential ε log v
};

SinkhornResult Sinkhorn(const Eigen::VectorXd& a,
                        const Eigen::VectorXd& b,
                        const Eigen::MatrixXd& cost,
                        const SinkhornOptions& options = {});

// "log" / "plain"; ParseSinkhornDomain throws InvalidArgument naming `field` on any other name.
const char* ToString(SinkhornDomain domain);
SinkhornDomain ParseSinkhornDomain(std::string_view name, std::string_view field = "domain");

}  // namespace mnemo
