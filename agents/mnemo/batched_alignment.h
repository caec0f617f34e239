// Mnemo-π for a whole minibatch of B query states at once, in float32 storage (§4.2 eq. 13–17,
// Alg. 3 lines 13–32, App. C; retrieval eq. 19–21, 58). Three steps, each a batched twin of a
// reference/ operator (double, one query at a time) and differential-tested against it:
//
//  1. RetrieveHistoryBatch — retrieval and the history aggregate π_hist(·|s_b) of eq. 14:
//     the neighbours I_k(s_b) and weights w_i exactly as batched_retrieval.h (RetrievalOptions:
//     κ of eq. 19/59–61, top-k / all / eq. 20's k_t, weights eq. 58 / 21 / Alg. 3 line 15 /
//     eq. 60), then (reference/gaussian_barycenter.h)
//       kBarycenter (default)  μ_hist = Σ w_i μ_i, σ_hist = Σ w_i σ_i (Alg. 3 line 18: the W_2
//                              barycentre of the diagonal Gaussians);
//       kMixture               Σ_i w_i N(μ_i, σ_i²) (eq. 14); mean/std hold its moments
//                              E = Σ w_i μ_i, Var = Σ w_i (σ_i² + (μ_i − E)²), the neighbours are
//                              kept for HistoryLogDensityBatch;
//       categorical            p_hist = Σ w_i p_i (Alg. 3 line 21).
//  2. The alignment π^align(·|s_b) (eq. 15), one of
//       AlignGaussianBatch          eq. 15 over diagonal Gaussians from the barycentre:
//                                   kForward (default, eq. 15 as written, KL(π ‖ π_θ)) the closed
//                                   form of proofs_notes/eq15-closed-form.md A/B,
//                                     m* = (2σ_θ² m_h + ρ m_θ)/(2σ_θ² + ρ),
//                                     s* = (s_h + √(s_h² + (2 + ρ/σ_θ²)ρ))/(2 + ρ/σ_θ²);
//                                   kReverse (App. C's M_π, KL(π_θ ‖ π)) the per-coordinate root
//                                   find of reference/gaussian_prox.h (same brackets, grid,
//                                   hidden-pair search, TOMS 748 + bisection, least g).
//       AlignCategoricalBatch       eq. 15 for finite actions with Alg. 3 line 22's cost (0 on the
//                                   diagonal, log 2 elsewhere; OT_C = log 2 · TV), solved exactly
//                                   (proofs_notes/alg3-fusion.md "X"; theory/categorical_prox.h):
//                                     p_i = clip(p_hist,i, Z a p_θ,i, Z p_θ,i / a),
//                                     a = 2^{−1/(2ρ)}, Z > 0 with Σ p = 1 — the default.
//       Alg3CategoricalFuseBatch    LITERAL Alg. 3 lines 22–24, 30
//       (reference/categorical_fusion.h):
//                                   Sinkhorn between p_θ and p_hist, p̃ = normalise(P*ᵀ p_θ).
//                                   alg3-fusion.md C1: this is eq. 15's minimiser for NO ρ.
//       Alg3GaussianSampleFuseBatch LITERAL Alg. 3 lines 19, 24, 27–28
//                                   (reference/gaussian_sample_fusion.h): n samples of π_θ and of
//                                   π_hist from an explicit Rng, C = ‖a_p − b_q‖², Sinkhorn,
//                                   μ̃ = mean(P*ᵀA), σ̃ = std(P*ᵀA). alg3-fusion.md G1/G2: not an
//                                   alignment (mean shrunk by n; or ≈ π_θ).
//  3. Per-query diagnostics, filled by every alignment: W_2² (Gaussian; categorical: the transport
//     cost OT_C = log 2 · (1 − Σ min) of line 22's cost) and both KLs between π_θ and π^align, and
//     the retrieval distances (HistoryBatch::retrieval).
//
// "No memory ⇒ plain PPO" (defined here, tested): when the memory is empty (HistoryBatch::empty)
// or ρ = +∞ (accepted by the options as "memory off"), every alignment returns π^align = π_θ
// bit for bit (copied, no arithmetic), with diagnostics 0 and `memory_off` = true. The literal
// fusions do the same on an empty memory (there is no π_hist to sample or transport to).
//
// Precision: inputs and outputs are float32; the arithmetic per query is in double (the
// per-coordinate prox and root find as the reference, in long double where it does), Sinkhorn in
// double (its stopping rule, marginal error <= tol = 1e-9 by default, is below float resolution).
// Probability vectors (p_θ, p_hist) are renormalised in double before use, as the reference's
// preconditions ask of float32 input. So the outputs equal the double reference evaluated on the
// same float inputs up to float rounding of the result (and of the Sinkhorn stopping point).
//
// Allocation: none after the first call with given sizes (AlignmentWorkspace and the outputs grow
// once). Outcomes (unconverged Sinkhorn, a failed reverse root find, an invalid literal σ̃ = 0) are
// counted in the result with the first failing query, never silently.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <string_view>

#include "agents/mnemo/batched_retrieval.h"
#include "agents/mnemo/distribution_memory.h"
#include "core/rng.h"
#include "reference/gaussian_barycenter.h"
#include "reference/gaussian_prox.h"
#include "reference/gaussian_sample_fusion.h"
#include "reference/retrieval.h"
#include "reference/sinkhorn.h"

namespace mnemo::batched {

// π_hist for B queries; column b belongs to query b.
struct HistoryBatch {
  PolicyKind kind = PolicyKind::kDiagGaussian;
  HistoryForm form = HistoryForm::kBarycenter;
  Eigen::MatrixXf mean;  ///< Gaussian: d_a × B, μ_hist (barycentre) or E (mixture); 0 if empty
  Eigen::MatrixXf std;  ///< Gaussian: d_a × B, σ_hist (barycentre) or √Var (mixture); 0 if empty
  Eigen::MatrixXf probs;  ///< categorical: n × B, p_hist; 0 if empty
  /// The retrieval: count, distances (nearest and Σ w ‖s − s_i‖) per query; indices and weights of
  /// every I_k(s_b) when form = kMixture (RetrievalDetail::kNeighbours).
  BatchRetrieval retrieval;
  bool empty = true;  ///< the memory had no items: no π_hist (alignments return π_θ)
};

// Retrieval + aggregate (step 1). queries: d_s × B. `form` applies to Gaussian memories (ignored
// for categorical). Throws InvalidArgument naming the field (batched_retrieval.h's checks).
void RetrieveHistoryBatch(const DistributionMemory& memory,
                          const Eigen::Ref<const Eigen::MatrixXf>& queries,
                          const RetrievalOptions& options,
                          HistoryForm form,
                          RetrievalWorkspace& workspace,
                          HistoryBatch& out);

// log π_hist(a_b | s_b) for every column (Gaussian actions d_a × B): the barycentre's log-density,
// or the mixture's log Σ_i w_i N(a_b; μ_i, σ_i²) (log-sum-exp over I_k(s_b)) — the numerator of
// eq. 17 as written. `memory` must be the one `history` was retrieved from, unchanged since.
// Throws InvalidArgument "history" if the history is empty or categorical.
void HistoryLogDensityBatch(const DistributionMemory& memory,
                            const HistoryBatch& history,
                            const Eigen::Ref<const Eigen::MatrixXf>& actions,
                            Eigen::VectorXf& out);
// Categorical: log p_hist(a_b) for action indices a_b ∈ [0, n) ("actions").
void HistoryLogDensityBatch(const HistoryBatch& history,
                            const Eigen::Ref<const Eigen::VectorXi>& actions,
                            Eigen::VectorXf& out);

// Options of the eq. 15 alignment. The paper gives no value of ρ (eq. 15: "ρ"; App. C: "λ > 0").
struct AlignmentOptions {
  /// ρ of eq. 15 (λ of App. C), > 0; +∞ switches the memory off (π^align = π_θ exactly).
  /// Default 1: ours (the W_2² and KL terms on an equal footing; no value in the paper).
  double rho = 1.0;
  /// Direction of the KL. Default kForward: eq. 15 as written (KL(π ‖ π_θ)), the closed form;
  /// kReverse is App. C's KL(π_θ ‖ π'), a root find (Gaussian only; categorical is forward only).
  ProxKL kl = ProxKL::kForward;

  // InvalidArgument "<field>.rho: must be > 0 (got …)" and the like.
  void Validate(std::string_view field = "alignment") const;
};

// Options of the literal Gaussian sample fusion (Alg. 3 lines 19, 24, 27–28).
struct SampleFusionOptions {
  /// ε, transport reading, ddof, std floor: reference/gaussian_sample_fusion.h's struct and
  /// defaults (kAsWritten = line 27 literally).
  GaussianSampleFusionOptions fusion;
  /// n of Alg. 3 line 19 ("Gaussian samples n"), >= 2. Default 64: ours (no value in the paper).
  int samples = 64;

  void Validate(std::string_view field = "sample_fusion") const;
};

// π^align for B queries, and the diagnostics between π_θ and π^align.
struct AlignmentBatch {
  Eigen::MatrixXf mean, std;  ///< Gaussian π^align: d_a × B
  Eigen::MatrixXf probs;      ///< categorical π^align: n × B
  /// Per query: W_2²(π_θ, π^align) (Gaussian: ‖Δμ‖² + ‖Δσ‖²; categorical: OT_C with line 22's
  /// cost, log 2 · (1 − Σ_i min(p_θ,i, p_i))).
  Eigen::VectorXf w2_squared;
  Eigen::VectorXf kl_align_theta;  ///< KL(π^align ‖ π_θ) (eq. 15's term)
  Eigen::VectorXf kl_theta_align;  ///< KL(π_θ ‖ π^align) (App. C's term; a PPO penalty's); may be
                                   ///< +∞ for the categorical literal (p̃_j = 0 < p_θ,j)
  bool memory_off = false;          ///< empty memory or ρ = ∞: π^align = π_θ copied
  int failures = 0;                 ///< queries with a numerical failure (see the function)
  int first_failure = -1;           ///< the first such query, −1 if none
  int sinkhorn_iterations = 0;      ///< literal forms: the largest sweep count over the queries
  double max_marginal_error = 0.0;  ///< literal forms: the largest Sinkhorn marginal error
};

// Scratch; grows on first use, then reused (members are the functions'; keep one per call site).
struct AlignmentWorkspace {
  Eigen::MatrixXd cost, kernel, plan, source, target, transported;  // literal forms
  Eigen::VectorXd a, b, f, g, f_next, g_next;  // Sinkhorn marginals and potentials (or u, v)
  Eigen::VectorXd p, q, r, breaks;             // categorical, per query
  Eigen::VectorXd grid, slopes;                // reverse root find, per coordinate
  Eigen::VectorXd m_star, s_star;              // π^align of one query, in double
};

// Eq. 15 for diagonal Gaussians (default: forward closed form). mean_theta, std_theta: d_a × B,
// π_θ(·|s_b) (std finite and > 0). A reverse root find that fails on a query (inputs outside the
// double range, reference/gaussian_prox.h) leaves π_θ in that column and counts a failure.
// Throws InvalidArgument naming "mean_theta", "std_theta", "history" (kind, size, or a mixture
// history: eq. 15 with the mixture has no Gaussian minimiser, eq15-closed-form.md D) or the option.
void AlignGaussianBatch(const HistoryBatch& history,
                        const Eigen::Ref<const Eigen::MatrixXf>& mean_theta,
                        const Eigen::Ref<const Eigen::MatrixXf>& std_theta,
                        const AlignmentOptions& options,
                        AlignmentWorkspace& workspace,
                        AlignmentBatch& out);

// Eq. 15 for categorical policies with line 22's cost, exact (default). probs_theta: n × B. Entries
// of p_θ that are 0 stay 0 in π^align (KL(π ‖ π_θ) < ∞). options.kl must be kForward.
void AlignCategoricalBatch(const HistoryBatch& history,
                           const Eigen::Ref<const Eigen::MatrixXf>& probs_theta,
                           const AlignmentOptions& options,
                           AlignmentWorkspace& workspace,
                           AlignmentBatch& out);

// LITERAL Alg. 3 lines 22–24 and 30: p̃ = normalise(P*ᵀ p_θ) with P* the Sinkhorn plan between
// p_θ and p_hist under the JS point-mass cost. Failures: queries whose plan has no mass (the
// plain-domain iteration failed before its first sweep; p̃ = π_θ there) or did not converge.
void Alg3CategoricalFuseBatch(const HistoryBatch& history,
                              const Eigen::Ref<const Eigen::MatrixXf>& probs_theta,
                              const SinkhornOptions& sinkhorn,
                              AlignmentWorkspace& workspace,
                              AlignmentBatch& out);

// LITERAL Alg. 3 lines 19, 24, 27–28. For query b = 0, 1, …: A = n samples of π_θ(·|s_b), then
// B = n samples of π_hist(·|s_b), drawn from `rng` as reference/gaussian_sample_fusion.h's
// sampling overload does (row by row, coordinate by coordinate, mean + std · rng.Normal()), so the
// reference called query after query with the same Rng sees the same samples. Needs a barycentre
// history. Failures: queries whose fused σ̃ has a zero (σ̃ = 0, `fusion.std_floor` = 0: the column
// is then π_θ) or whose Sinkhorn did not converge.
void Alg3GaussianSampleFuseBatch(const HistoryBatch& history,
                                 const Eigen::Ref<const Eigen::MatrixXf>& mean_theta,
                                 const Eigen::Ref<const Eigen::MatrixXf>& std_theta,
                                 const SampleFusionOptions& options,
                                 Rng& rng,
                                 AlignmentWorkspace& workspace,
                                 AlignmentBatch& out);

}  // namespace mnemo::batched
