// The memory operator M_π of App. C for a finite action set (the categorical reading), and the
// joint operator Φ_η = (1 − η)T + ηM_π on tabular policies (theory/tabular_mdp.h): the fixtures of
// the tabular readings of the fixed-point claim and of Lemma C.1 (theory/claim_fixed_point.cc,
// theory/claim_c1.cc).
//
// M_π (App. C, "Distributional Experience in Mnemo"), per state s, anchor π = π_t(·|s), memory
// ν = ν_t(·|s), both in the simplex Δ_A:
//   M_π[π](·|s) ∈ argmin_{p ∈ Δ_A} W₂²(p, ν) + λ KL(π ‖ p)          (App. C, reverse KL, default)
//   π^align(·|s) ∈ argmin_{p ∈ Δ_A} W₂²(p, ν) + λ KL(p ‖ π)         (eq. 15, forward KL)
// with W₂ on the action set under the discrete metric d(a, b) = √c · 1[a ≠ b] (a finite action set
// has no other canonical geometry), so W₂²(p, ν) = c · TV(p, ν) = (c/2)‖p − ν‖₁ (keep min(p, ν) in
// place, move the rest at cost c). c = 1 is the discrete metric itself; Alg. 3 line 22's JS cost
// is c = log 2.
//
// Reverse KL, exact solution (KKT). With h = c/2 and the multiplier μ of Σ p = 1, stationarity
// h g_a − λ π_a/p_a + μ = 0, g_a ∈ ∂|p_a − ν_a|, gives on the support of π
//   p_a = clip(ν_a, λπ_a/(μ + h), λπ_a/(μ − h)),    μ > h,                               (R1)
// and p_a = 0 off the support (there h g_a + μ > 0 is the multiplier of p_a ≥ 0). Σ_a p_a(μ) is
// continuous and non-increasing in μ; on the piece where I+ = {p > ν}, I− = {p < ν}, I0 = {p = ν}
// are fixed it is A/(μ + h) + B/(μ − h) + C₀ with A = λΣ_{I+}π, B = λΣ_{I−}π, C₀ = Σ_{I0}ν, so
// Σ p = 1 is the quadratic (1 − C₀)(μ² − h²) = A(μ − h) + B(μ + h), solved in closed form on its
// piece (the piece is found among the ≤ 2A breakpoints λπ_a/ν_a − h ± h of μ first). If S₀ =
// Σ_{π_a>0} max(ν_a, λπ_a/c) ≤ 1 the multiplier sits at μ = h: p_a = max(ν_a, λπ_a/c) on the
// support and the remaining mass 1 − S₀ ≤ Σ_{π_a=0} ν_a is free below ν off the support (every such
// split has the same objective); it is split in proportion to ν (the canonical choice).
// Consequences used by the audit: for an interior π, M_π[π] = π iff ν = π; for a deterministic
// anchor π = δ_a,
//   M_π[δ_a] = (min(1, max(ν_a, λ/c)) at a, the rest ∝ ν elsewhere),                      (R2)
// so M_π[δ_a] = δ_a iff λ ≥ c or ν_a = 1.
//
// Forward KL: theory/categorical_prox.h (CategoricalProx with q = ν, r = π, ρ = λ, eq. 15 with
// Alg. 3's cost). It needs an interior anchor (π > 0); at an anchor with zeros KL(p ‖ π) = ∞ unless
// p = 0 there (support lock: M[δ_a] = δ_a for every ν), which the audit states but does not run.
//
// Φ_η on tabular policies: the mixture (1 − η)Tπ + ηM_π[π] per state — on a finite action set the
// convex combination stays in the simplex and is the TV and W₁ geodesic between the two.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <numbers>
#include <vector>

#include "theory/tabular_mdp.h"

namespace mnemo::theory {

enum class CategoricalKL {
  kReverse,  ///< KL(π_t ‖ p), App. C as written (default)
  kForward,  ///< KL(p ‖ π_t), eq. 15
};
const char* ToString(CategoricalKL direction);  // "reverse" / "forward"

struct CategoricalMemoryOptions {
  double lambda_prox = 1.0;  ///< λ > 0, the strength of the KL anchor (App. C); default 1
  double cost = 1.0;  ///< c > 0: W₂² = c·TV (discrete metric, c = 1 default; log 2 = Alg. 3)
  CategoricalKL direction = CategoricalKL::kReverse;  ///< App. C's reverse KL by default
  void Validate() const;  // throws InvalidArgument naming lambda_prox / cost
};

// c·TV(p, ν) + λ KL(π ‖ p) (reverse) or + λ KL(p ‖ π) (forward), 0 log 0 = 0, +∞ where undefined.
double CategoricalMemoryObjective(const Eigen::VectorXd& p,
                                  const Eigen::VectorXd& anchor,
                                  const Eigen::VectorXd& memory,
                                  const CategoricalMemoryOptions& options);

// M_π for one state: the exact minimiser (R1)/(R2) or, forward, CategoricalProx.
// anchor, memory: probability vectors of one size ≥ 1 (InvalidArgument naming "anchor"/"memory";
// forward KL: the anchor must be > 0).
Eigen::VectorXd CategoricalMemoryStep(const Eigen::VectorXd& anchor,
                                      const Eigen::VectorXd& memory,
                                      const CategoricalMemoryOptions& options);

// M_π[π] row by row: anchor and memory are S × A row-stochastic tables.
Eigen::MatrixXd CategoricalMemoryOperator(const Eigen::MatrixXd& anchor,
                                          const Eigen::MatrixXd& memory,
                                          const CategoricalMemoryOptions& options);

// Oracle (cross-check only): NLopt LN_SBPLX over softmax coordinates, multi-started from ν, π,
// their mean and `starts` random points; returns the best p evaluated.
Eigen::VectorXd NloptCategoricalMemoryStep(const Eigen::VectorXd& anchor,
                                           const Eigen::VectorXd& memory,
                                           const CategoricalMemoryOptions& options,
                                           int starts,
                                           unsigned seed);

// --- Distances between tabular policies --------------------------------------------------------

// TV(p, q) = ½‖p − q‖₁.
double TotalVariation(const Eigen::VectorXd& p, const Eigen::VectorXd& q);
// W₁ on the ordered action set {0, …, A−1} with ground metric |a − b|: Σ_k |F_p(k) − F_q(k)|.
double ActionW1(const Eigen::VectorXd& p, const Eigen::VectorXd& q);
// max_s TV(π(·|s), π'(·|s)).
double MaxStateTV(const Eigen::MatrixXd& pi, const Eigen::MatrixXd& pi_prime);

// --- The policy-update operator T and the joint operator Φ_η -----------------------------------

enum class TabularPolicyUpdate {
  kSoftPolicyIteration,   ///< Tπ = softmax(Q^π_τ/τ), fixed point π*_τ (SoftPolicyIteration)
  kExactPolicyIteration,  ///< Tπ = greedy(Q^π) (lowest index on ties), fixed point π* (PI)
};
const char* ToString(TabularPolicyUpdate update);  // "soft-PI" / "exact-PI"

struct TabularJointOperator {
  TabularMdp mdp;
  TabularPolicyUpdate update = TabularPolicyUpdate::kSoftPolicyIteration;
  double temperature = 0.1;  ///< τ > 0 of soft PI (unused by exact PI); default 0.1
  CategoricalMemoryOptions memory_options;

  // Validates mdp, temperature and memory_options. FixedPointOfT() and IterateTabularMixing() call
  // it; PolicyUpdate() and Apply() (applied thousands of times) check only their policy arguments.
  void Validate() const;
  // Tπ.
  Eigen::MatrixXd PolicyUpdate(const Eigen::MatrixXd& pi) const;
  // The fixed point of T: π*_τ (soft PI to 1e-13) or the deterministic π* of policy iteration.
  Eigen::MatrixXd FixedPointOfT() const;
  // Φ_η π = (1 − η)Tπ + ηM_π[π] with memory ν (S × A), η ∈ [0, 1].
  Eigen::MatrixXd Apply(const Eigen::MatrixXd& pi, const Eigen::MatrixXd& memory, double eta) const;
  // The value that T optimises: V^π_τ (soft PI) or V^π (exact PI).
  Eigen::VectorXd Value(const Eigen::MatrixXd& pi) const;
};

// The memory ν_t fed to M_π along an iteration.
struct TabularMemory {
  enum class Kind {
    kFixed,  ///< ν_t = ν_0 for all t
    kEma,    ///< e_{t+1}(·|s) = (1 − β)e_t(·|s) + βπ_{t+1}(·|s), ν_t = e_t (same state)
    kSmoothedEma,  ///< the same EMA, retrieved across states: ν_t(·|s) = Σ_{s'} W(s, s') e_t(·|s')
  };
  Kind kind = Kind::kFixed;
  Eigen::MatrixXd initial;  ///< ν_0 = e_0 (S × A, row-stochastic)
  double beta = 0.1;        ///< EMA rate β ∈ (0, 1]; default 0.1
  Eigen::MatrixXd kernel;   ///< W (S × S, row-stochastic), kSmoothedEma only
};

// The retrieval kernel of eq. 58 with κ_Euc (eq. 59) over state features x_s (rows of `features`):
// W(s, s') = exp(−‖x_s − x_{s'}‖²/τ_r) / Σ_j exp(−‖x_s − x_j‖²/τ_r), temperature τ_r > 0.
Eigen::MatrixXd SimilarityKernel(const Eigen::MatrixXd& features, double temperature);

struct TabularMixingTrace {
  std::vector<double> error;  ///< e_t = max_s TV(π_t, π*), t = 0..steps (π* = pi_star)
  std::vector<double> eta;    ///< η_t, t = 0..steps−1
  Eigen::MatrixXd last;       ///< π_steps
  Eigen::MatrixXd memory;     ///< ν_steps
  double last_step = 0.0;     ///< max_s TV(π_steps, π_{steps−1}) (0 at a fixed point)
  int steps = 0;              ///< steps taken (fewer than asked when stopped at a fixed point)
};

// π_{t+1} = (1 − η_t)Tπ_t + η_t M_{ν_t}[π_t], ν_t updated by `memory` after each step. Stops early
// once max_s TV(π_{t+1}, π_t) ≤ stop_tol and the memory has stopped moving (stop_tol = 0: never).
TabularMixingTrace IterateTabularMixing(const TabularJointOperator& phi,
                                        const Eigen::MatrixXd& pi_star,
                                        const Eigen::MatrixXd& pi0,
                                        const TabularMemory& memory,
                                        const std::function<double(int)>& eta_schedule,
                                        int steps,
                                        double stop_tol = 0.0);

}  // namespace mnemo::theory
