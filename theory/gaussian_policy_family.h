// Diagonal-Gaussian policies on a finite state set, the state-averaged Wasserstein distance W̄₂ of
// App. C, and a policy operator with a known contraction modulus: fixtures for (B2), (B6),
// Lemmas C.1, C.2 and Theorem C.3.
//
// A policy on states s ∈ {0, …, S−1} with actions in R^d (policy class (B2)):
//   π(·|s) = N(μ(s), diag(σ(s)²)),   μ(s) ∈ R^d,  σ(s) ∈ R^d_{>0}
// stored as two S × d matrices (row s = μ(s)ᵀ, σ(s)ᵀ); d = 1 is the 1-D case.
//
// W₂ between diagonal Gaussians has the closed form (the Bures term of commuting covariances)
//   W₂²(N(μ, diag σ²), N(μ', diag σ'²)) = ‖μ − μ'‖² + ‖σ − σ'‖²,
// and the state-averaged distance of App. C with a reference state distribution d (weights
// d_s ≥ 0, Σ_s d_s = 1) is
//   W̄₂(π, π') = ( Σ_s d_s W₂²(π(·|s), π'(·|s)) )^{1/2}.
// W̄₂ is the weighted Euclidean norm of (μ − μ', σ − σ') (a metric on the parameters when d > 0).
//
// A known contraction toward a target policy π* (a stand-in for the policy-update operator T of
// (B6)) with modulus c ∈ [0, 1), per state and coordinate:
//   (T π)(s):  μ ← μ*(s) + c (μ(s) − μ*(s)),   σ ← σ*(s) + c (σ(s) − σ*(s)).
// Then W₂(Tπ(·|s), Tπ'(·|s)) = c W₂(π(·|s), π'(·|s)) for every s, so
//   W̄₂(Tπ, Tπ') = c W̄₂(π, π')   EXACTLY (for every d), and π* is the unique fixed point;
//   W̄₂(T^k π, π*) = c^k W̄₂(π, π*).
// σ stays positive: σ*(s) + c(σ − σ*) = (1 − c)σ* + cσ > 0. (W₂ between these diagonal Gaussians is
// computed locally here; the general reference operator is reference/gaussian_w2.h.)
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/rng.h"
#include "reference/diag_gaussian.h"

namespace mnemo::theory {

struct GaussianPolicyTable {
  Eigen::MatrixXd mean;  ///< S × d, row s = μ(s)ᵀ, finite
  Eigen::MatrixXd std;   ///< S × d, row s = σ(s)ᵀ, finite and > 0

  Eigen::Index num_states() const { return mean.rows(); }
  Eigen::Index action_dim() const { return mean.cols(); }
  // Throws InvalidArgument naming mean / std: non-empty, equal shapes, finite, std > 0.
  void Validate() const;

  // π(·|s) as a reference DiagGaussian (μ(s), σ(s)); s ∈ [0, S).
  DiagGaussian At(Eigen::Index s) const;

  // The 1-D family: π(·|s) = N(mean(s), std(s)²).
  static GaussianPolicyTable OneDimensional(const Eigen::VectorXd& mean,
                                            const Eigen::VectorXd& std);
  // Stacks per-state Gaussians (all of one dimension) into a table; validates the result.
  static GaussianPolicyTable FromStates(const std::vector<DiagGaussian>& states);
};

// A random policy: μ ~ N(0, mean_scale²) and σ = exp(N(0, 0.25)) · std_scale entrywise.
GaussianPolicyTable RandomGaussianPolicyTable(Eigen::Index num_states,
                                              Eigen::Index action_dim,
                                              Rng& rng,
                                              double mean_scale = 1.0,
                                              double std_scale = 1.0);

// W₂²(π(·|s), π'(·|s)) = ‖μ(s) − μ'(s)‖² + ‖σ(s) − σ'(s)‖², one entry per state.
Eigen::VectorXd PerStateW2Squared(const GaussianPolicyTable& pi,
                                  const GaussianPolicyTable& pi_prime);

// W̄₂(π, π') = (Σ_s d_s W₂²(s))^{1/2}; state_distribution is a probability vector of size S.
double StateAveragedW2(const GaussianPolicyTable& pi,
                       const GaussianPolicyTable& pi_prime,
                       const Eigen::VectorXd& state_distribution);
// The same with the uniform reference distribution d_s = 1/S.
double StateAveragedW2(const GaussianPolicyTable& pi, const GaussianPolicyTable& pi_prime);

// The contraction T toward `target` with modulus c (see the header comment).
class TargetContraction {
 public:
  // target valid; modulus c ∈ [0, 1). Throws InvalidArgument naming target / modulus.
  TargetContraction(GaussianPolicyTable target, double modulus);

  // T π; pi must have the target's shape.
  GaussianPolicyTable Apply(const GaussianPolicyTable& pi) const;
  // T^k π = π* + c^k (π − π*) (closed form of k applications), k ≥ 0.
  GaussianPolicyTable ApplyPower(const GaussianPolicyTable& pi, int k) const;

  const GaussianPolicyTable& target() const { return target_; }  ///< π*, the fixed point
  double modulus() const { return modulus_; }                    ///< c = γ_T

 private:
  GaussianPolicyTable target_;
  double modulus_;
};

}  // namespace mnemo::theory
