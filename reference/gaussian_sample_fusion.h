// Alg. 3's Gaussian sample fusion (lines 17–19, 24, 26–28), exactly as written:
//
//   μ_hist = Σ w_i μ_i, σ_hist = Σ w_i σ_i                         (line 18; gaussian_barycenter.h)
//   {a_p}_{p=1}^n ~ π_t, {b_q}_{q=1}^n ~ π_hist, C_pq = ‖a_p − b_q‖²   (line 19)
//   P* = Sinkhorn(1/n, 1/n, C, ε)                                     (line 24)
//   Ã = P*ᵀ A (n × d_a, row q = Σ_p P*_pq a_p)                         (line 27)
//   μ̃ = mean(Ã), σ̃ = std(Ã)  (over rows)                             (line 28)
//
// As written, each row of P*ᵀ A carries the column mass 1/n of the plan, so mean(Ã) = mean(A)/n:
// the fused mean shrinks toward 0 by the sample count. The option kBarycentricProjection reads line
// 27 as the usual barycentric map, row q of n P*ᵀ A (the conditional mean of the source samples
// transported onto b_q), and is provided for the audit. Default: kAsWritten.
// std is the population std (ddof = 0) by default; ddof = 1 gives PyTorch's default.
//
// Algebra of both readings (checked in tests/reference/gaussian_sample_fusion_test.cc), with
// P*1 = P*ᵀ1 = 1/n:
//   kAsWritten:             μ̃ = (P*1)ᵀA / n = mean(A)/n;  σ̃ = std(n P*ᵀA)/n ≤ std(A)/n.
//   kBarycentricProjection: μ̃ = (P*1)ᵀA = mean(A) exactly (the current policy's sample mean, not
//                           μ_hist); σ̃ ≤ std(A) (law of total variance), → std(A) as ε → 0
//                           (n P*ᵀA → a row permutation of A).
//   Both: ‖a_p − (b_q + c)‖² = ‖a_p − b_q‖² + (row term) + (column term), so P* is unchanged by a
//   translation c of the targets; the sampling overload draws B = μ_hist + σ_hist Z, so with one
//   seed the result does not depend on μ_hist at all, only on σ_hist (and the noise).
// Outcome (never a silently invalid result): σ̃ can be 0 (a constant source coordinate; ε → ∞,
// where every row of n P*ᵀA → mean(A); a Sinkhorn iteration that failed before its first sweep,
// plan = 0), and the plan may be unconverged. The result says so: `valid` is false when `fused`
// fails DiagGaussian::Validate (some σ̃_j = 0 after the optional floor), `converged` copies
// sinkhorn.converged, and `message` says what went wrong (empty iff ok()). `std_floor` > 0 floors
// σ̃_j at that value (an explicit choice of the caller, reported in `floored`); the default 0
// floors nothing, so line 28's σ̃ is returned as computed.
// source and target: n ≥ 2 rows, d ≥ 1 columns, one shape, finite, and squared distances
// ‖a_p − b_q‖² that do not overflow; errors name "source", "target", "ddof", "transport",
// "std_floor", or the SinkhornOptions field.
#pragma once

#include <Eigen/Core>
#include <string>

#include "core/rng.h"
#include "reference/diag_gaussian.h"
#include "reference/sinkhorn.h"

namespace mnemo {

enum class SampleTransport { kAsWritten, kBarycentricProjection };

// Provenance of the defaults: the paper (Alg. 3, the only place these appear) gives no value for
// any of them; Alg. 3 line 1 lists "Sinkhorn reg. ε" and "Gaussian samples n" as hyperparameters
// without values.
struct GaussianSampleFusionOptions {
  /// ε of line 24 and the stopping rule; defaults are ours (sinkhorn.h says why).
  SinkhornOptions sinkhorn;
  /// Default kAsWritten: ours, because it is line 27 literally (the paper gives one form only).
  SampleTransport transport = SampleTransport::kAsWritten;
  /// 0 (population) or 1 (sample) std. Default 0: ours — line 28 says "std" without a ddof; 0 is
  /// NumPy's default, 1 PyTorch's.
  int ddof = 0;
  /// Floor for σ̃_j, finite and ≥ 0. Default 0 (no floor): ours — the paper has no floor, and a
  /// floor changes the numbers, so it is the caller's explicit choice.
  double std_floor = 0.0;

  void Validate() const;
};

struct GaussianSampleFusionResult {
  DiagGaussian fused;           ///< N(μ̃, diag σ̃²); a valid Gaussian iff `valid`
  Eigen::MatrixXd transported;  ///< Ã
  SinkhornResult sinkhorn;
  bool valid = false;      ///< fused passes DiagGaussian::Validate (every σ̃_j > 0, finite)
  bool converged = false;  ///< sinkhorn.converged
  int floored = 0;         ///< coordinates raised to std_floor
  std::string message;     ///< what is wrong when !ok(), else empty

  bool ok() const { return valid && converged; }
};

// From explicit samples (rows): source A ~ π_t and target B ~ π_hist, both n × d_a (n ≥ 2).
// Deterministic, for cross-implementation checks.
GaussianSampleFusionResult GaussianSampleFuse(const Eigen::MatrixXd& source,
                                              const Eigen::MatrixXd& target,
                                              const GaussianSampleFusionOptions& options = {});

// Draws A = SampleDiagGaussian(current.mean, current.std, n, rng) first, then B from hist the
// same way (rng.h), then fuses. Errors name "current", "hist" (RequireSameDim) and "n" (n ≥ 2).
GaussianSampleFusionResult GaussianSampleFuse(const DiagGaussian& current,
                                              const DiagGaussian& hist,
                                              Eigen::Index n,
                                              Rng& rng,
                                              const GaussianSampleFusionOptions& options = {});

}  // namespace mnemo
