// Finite (tabular) discounted MDPs with exact dynamic programming: a fixture with known answers for
// the policy-improvement operator T of (B6), remark (iv) of App. C (KL-proximal policy iteration)
// and the value functions J(π) of App. B / Lemma B.4.
//
// An MDP M = (S, A, P, r, γ) has states s ∈ {0, …, S−1}, actions a ∈ {0, …, A−1}, transition
// kernel P(s'|s, a), reward r(s, a) and discount γ ∈ [0, 1). Storage:
//   P  (S·A × S): row s·A + a is the probability vector P(·|s, a)       (TabularMdp::Row(s, a))
//   r  (S × A):   r(s, a)
// A (stochastic) policy is an S × A row-stochastic matrix π(a|s); a deterministic policy is
// one-hot.
//
// Definitions, all exact (linear solves, no sampling):
//   P_π(s, s') = Σ_a π(a|s) P(s'|s, a),   r_π(s) = Σ_a π(a|s) r(s, a)
//   V^π = (I − γ P_π)^{-1} r_π                                     (policy evaluation)
//   Q^π(s, a) = r(s, a) + γ Σ_{s'} P(s'|s, a) V^π(s')
//   (T^π V)(s)    = r_π(s) + γ (P_π V)(s)                           (Bellman expectation, on V)
//   (T^π Q)(s, a) = r(s, a) + γ Σ_{s'} P(s'|s, a) Σ_{a'} π(a'|s') Q(s', a')       (on Q)
//   (T* V)(s)     = max_a [r(s, a) + γ Σ_{s'} P(s'|s, a) V(s')]     (Bellman optimality, on V)
//   (T* Q)(s, a)  = r(s, a) + γ Σ_{s'} P(s'|s, a) max_{a'} Q(s', a')             (on Q)
//   J(π) = μ₀ᵀ V^π                                                  (expected return from μ₀)
// T^π and T* are γ-contractions in the sup norm; V^π = T^π V^π and V* = T* V*.
//
// Entropy-regularised ("soft") control with temperature τ > 0 (Haarnoja et al. 2018):
//   V_τ(s) = τ log Σ_a exp(Q(s, a)/τ)                              (soft maximum)
//   (T*_τ Q)(s, a) = r(s, a) + γ Σ_{s'} P(s'|s, a) V_τ(s')          (soft optimality operator)
//   (T^π_τ Q)(s, a) = r(s, a) + γ Σ_{s'} P(s'|s, a) Σ_{a'} π(a'|s')[Q(s', a') − τ log π(a'|s')]
//   soft policy iteration: Q_k = Q^{π_k}_τ (exact), π_{k+1} = softmax(Q_k/τ)
// and the bounds 0 ≤ V*_τ − V* ≤ τ log A / (1 − γ) (so soft → hard as τ → 0).
//
// KL-proximal policy iteration with step 1/η (mirror-descent PI, TRPO/PPO-style, App. C rem. (iv)):
//   (T_η π)(a|s) = π(a|s) exp(Q^π(s, a)/η) / Σ_b π(b|s) exp(Q^π(s, b)/η)
// i.e. argmax_{π'} ⟨π'(·|s), Q^π(s, ·)⟩ − η KL(π'(·|s) ‖ π(·|s)) per state. T_η improves
// monotonically (V^{T_η π} ≥ V^π pointwise) but it fixes every deterministic policy, so it has many
// fixed points and is NOT a contraction in any metric (see KlProximalStep below).
#pragma once

#include <Eigen/Core>

#include "core/rng.h"

namespace mnemo::theory {

struct TabularMdp {
  Eigen::Index S = 0;  ///< number of states, S ≥ 1
  Eigen::Index A = 0;  ///< number of actions, A ≥ 1
  double gamma = 0.9;  ///< discount γ ∈ [0, 1)
  Eigen::MatrixXd P;   ///< (S·A × S), row Row(s, a) = P(·|s, a), each row a probability vector
  Eigen::MatrixXd r;   ///< (S × A), r(s, a), finite

  // Index of the row of P holding P(·|s, a).
  Eigen::Index Row(Eigen::Index s, Eigen::Index a) const { return s * A + a; }

  // Throws InvalidArgument naming the field (S, A, gamma, P, r) and the offending value.
  void Validate() const;
};

// A random MDP: each row of P is Dirichlet(1, …, 1) (normalised i.i.d. Exp(1) draws, E =
// −log(1−U)), rewards r(s, a) ~ Uniform[0, 1). Every transition probability is > 0 almost surely.
TabularMdp RandomTabularMdp(Eigen::Index S, Eigen::Index A, double gamma, Rng& rng);

// Throws InvalidArgument naming `field` unless `pi` is S × A, finite, non-negative and each row
// sums to 1 within 1e-9.
void ValidatePolicy(const TabularMdp& mdp, const Eigen::MatrixXd& pi, const char* field = "pi");

// π(a|s) = 1/A.
Eigen::MatrixXd UniformPolicy(const TabularMdp& mdp);
// Rows i.i.d. Dirichlet(1, …, 1): a random interior (fully stochastic) policy.
Eigen::MatrixXd RandomPolicy(const TabularMdp& mdp, Rng& rng);
// The deterministic policy π(a|s) = 1[a = actions(s)]; actions has S entries in [0, A).
Eigen::MatrixXd DeterministicPolicy(const TabularMdp& mdp, const Eigen::VectorXi& actions);

// P_π (S × S) and r_π (S).
Eigen::MatrixXd PolicyTransition(const TabularMdp& mdp, const Eigen::MatrixXd& pi);
Eigen::VectorXd PolicyReward(const TabularMdp& mdp, const Eigen::MatrixXd& pi);

// V^π = (I − γ P_π)^{-1} r_π, by an LU solve (I − γ P_π is invertible for γ < 1).
Eigen::VectorXd EvaluatePolicy(const TabularMdp& mdp, const Eigen::MatrixXd& pi);
// Q^π = r + γ P V^π.
Eigen::MatrixXd EvaluatePolicyQ(const TabularMdp& mdp, const Eigen::MatrixXd& pi);
// The one-step look-ahead Q(s, a) = r(s, a) + γ Σ_{s'} P(s'|s, a) V(s') of an arbitrary V.
Eigen::MatrixXd QFromV(const TabularMdp& mdp, const Eigen::VectorXd& V);
// J(π) = μ₀ᵀ V^π; mu0 must be a probability vector over the S states.
double ExpectedReturn(const TabularMdp& mdp, const Eigen::MatrixXd& pi, const Eigen::VectorXd& mu0);

// Bellman operators (see the header comment).
Eigen::VectorXd BellmanExpectationV(const TabularMdp& mdp,
                                    const Eigen::MatrixXd& pi,
                                    const Eigen::VectorXd& V);
Eigen::MatrixXd BellmanExpectationQ(const TabularMdp& mdp,
                                    const Eigen::MatrixXd& pi,
                                    const Eigen::MatrixXd& Q);
Eigen::VectorXd BellmanOptimalityV(const TabularMdp& mdp, const Eigen::VectorXd& V);
Eigen::MatrixXd BellmanOptimalityQ(const TabularMdp& mdp, const Eigen::MatrixXd& Q);

// The deterministic greedy policy π(s) = argmax_a Q(s, a), ties broken towards the lowest index.
Eigen::MatrixXd GreedyPolicy(const Eigen::MatrixXd& Q);
// Greedy actions argmax_a Q(s, a) (lowest index on ties).
Eigen::VectorXi GreedyActions(const Eigen::MatrixXd& Q);

struct DpOptions {
  double tol = 1e-10;           ///< target accuracy (sup norm) of the returned values; > 0
  int max_iterations = 100000;  ///< hard cap on sweeps / improvement steps; ≥ 1
  void Validate() const;        // throws InvalidArgument naming tol / max_iterations
};

// Result of an exact DP solver for the optimal control problem.
struct OptimalControlResult {
  Eigen::VectorXd V;       ///< V* (S)
  Eigen::MatrixXd Q;       ///< Q* = r + γ P V* (S × A)
  Eigen::MatrixXd pi;      ///< a deterministic optimal policy, greedy w.r.t. Q (S × A, one-hot)
  int iterations = 0;      ///< VI: sweeps of T*; PI: evaluation/improvement rounds
  double residual = 0;     ///< ‖T* V − V‖∞ at the returned V
  double error_bound = 0;  ///< certified bound on ‖V − V*‖∞ (see the solver)
  bool converged = false;  ///< VI: error_bound ≤ tol; PI: the policy stopped changing
};

// Value iteration V_{k+1} = T* V_k from V_0 = 0, stopped when γ/(1−γ)‖V_{k+1} − V_k‖∞ ≤ tol,
// which certifies ‖V_{k+1} − V*‖∞ ≤ tol. error_bound = min(γ/(1−γ)‖V_{k+1} − V_k‖∞,
// ‖T*V_{k+1} − V_{k+1}‖∞/(1 − γ)); Q and pi are the look-ahead and greedy policy of the returned V.
OptimalControlResult ValueIteration(const TabularMdp& mdp, const DpOptions& options = {});

// Howard's policy iteration from π_0 = "action 0 everywhere": exact evaluation, greedy
// improvement, an action changes only if it improves Q by more than 1e-12·(1 + ‖Q‖∞) (no cycling
// between tied actions). Terminates in finitely many rounds with an optimal policy (up to the
// round-off of the linear solves); error_bound = residual/(1 − γ).
OptimalControlResult PolicyIteration(const TabularMdp& mdp, const DpOptions& options = {});

// --- Entropy-regularised (soft) control, temperature τ > 0 -------------------------------------

// V_τ(s) = τ log Σ_a exp(Q(s, a)/τ), computed stably (max subtracted).
Eigen::VectorXd SoftMaximum(const Eigen::MatrixXd& Q, double temperature);
// π(a|s) = exp(Q(s, a)/τ) / Σ_b exp(Q(s, b)/τ) (Boltzmann / softmax policy).
Eigen::MatrixXd SoftmaxPolicy(const Eigen::MatrixXd& Q, double temperature);
// H(π)(s) = −Σ_a π(a|s) log π(a|s), with 0 log 0 = 0.
Eigen::VectorXd PolicyEntropy(const Eigen::MatrixXd& pi);
// T*_τ Q = r + γ P V_τ(Q).
Eigen::MatrixXd SoftBellmanOptimalityQ(const TabularMdp& mdp,
                                       const Eigen::MatrixXd& Q,
                                       double temperature);
// T^π_τ Q = r + γ P [Σ_{a'} π(a'|·)(Q(·, a') − τ log π(a'|·))].
Eigen::MatrixXd SoftBellmanExpectationQ(const TabularMdp& mdp,
                                        const Eigen::MatrixXd& pi,
                                        const Eigen::MatrixXd& Q,
                                        double temperature);
// Exact soft evaluation: V^π_τ = (I − γ P_π)^{-1}(r_π + τ H(π)), Q^π_τ = r + γ P V^π_τ, the fixed
// point of T^π_τ.
Eigen::MatrixXd EvaluateSoftPolicyQ(const TabularMdp& mdp,
                                    const Eigen::MatrixXd& pi,
                                    double temperature);

// V^π_τ = (I − γ P_π)^{-1}(r_π + τ H(π)), the soft value that soft policy iteration maximises
// (V^π_τ(s) = Σ_a π(a|s)[Q^π_τ(s, a) − τ log π(a|s)]).
Eigen::VectorXd EvaluateSoftPolicy(const TabularMdp& mdp,
                                   const Eigen::MatrixXd& pi,
                                   double temperature);

// One step of soft policy iteration, Tπ = softmax(Q^π_τ/τ); its fixed point is π*_τ.
Eigen::MatrixXd SoftPolicyImprovement(const TabularMdp& mdp,
                                      const Eigen::MatrixXd& pi,
                                      double temperature);
// One step of (Howard's) policy iteration, Tπ = greedy(Q^π) (lowest index on ties); it fixes every
// optimal deterministic policy.
Eigen::MatrixXd GreedyPolicyImprovement(const TabularMdp& mdp, const Eigen::MatrixXd& pi);

struct SoftControlResult {
  Eigen::MatrixXd Q;       ///< Q*_τ (S × A), the fixed point of T*_τ
  Eigen::VectorXd V;       ///< V*_τ = V_τ(Q*_τ) (S)
  Eigen::MatrixXd pi;      ///< π*_τ = softmax(Q*_τ/τ)
  int iterations = 0;      ///< rounds (soft PI) or sweeps (soft VI)
  double residual = 0;     ///< ‖T*_τ Q − Q‖∞ at the returned Q
  double error_bound = 0;  ///< residual/(1 − γ) ≥ ‖Q − Q*_τ‖∞
  bool converged = false;  ///< error_bound ≤ tol
};

// Soft policy iteration from the uniform policy: Q_k = EvaluateSoftPolicyQ(π_k),
// π_{k+1} = softmax(Q_k/τ); stops when ‖T*_τ Q_k − Q_k‖∞/(1 − γ) ≤ tol.
SoftControlResult SoftPolicyIteration(const TabularMdp& mdp,
                                      double temperature,
                                      const DpOptions& options = {});
// Soft value iteration Q_{k+1} = T*_τ Q_k from Q_0 = 0, same stopping rule as ValueIteration.
SoftControlResult SoftValueIteration(const TabularMdp& mdp,
                                     double temperature,
                                     const DpOptions& options = {});

// --- KL-proximal policy iteration ----------------------------------------------------------------

// (T_η π)(a|s) ∝ π(a|s) exp(Q^π(s, a)/η), η > 0 (the inverse step size; η → 0 is greedy PI,
// η → ∞ freezes π). Computed in the log domain. Supports of π(·|s) are preserved, so every
// deterministic policy is a fixed point (and so is any π with Q^π(s, ·) constant on its support).
Eigen::MatrixXd KlProximalStep(const TabularMdp& mdp, const Eigen::MatrixXd& pi, double eta);

}  // namespace mnemo::theory
