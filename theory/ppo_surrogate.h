// A small stochastic policy and the clipped surrogate of eq. 17 with a selectable ratio, for the
// audit of eq17.
//
//   π_θ(·|s) = N(W s + b, diag e^{2ℓ}),   θ = (vec W (row-major), b, ℓ) ∈ R^{d_a d_s + 2 d_a},
//   L(θ) = (1/N) Σ_i min(r_i Â_i, clip(r_i, 1 − ε, 1 + ε) Â_i),   r_i = π_num(a_i|s_i) /
//   π_den(a_i|s_i),
//
// where each of π_num, π_den is one of the four policies of §4.2 at sample i: the variable π_θ,
// the current π_θt (which drew a_i), the retrieved history π_t^hist (eq. 14) and the alignment
// π_t^align (eq. 15). Eq. 17 as written is (num, den) = (hist, current); PPO is (variable,
// current); the anchor reading the text describes is (variable, align). ε here is eps_clip.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "core/rng.h"
#include "reference/diag_gaussian.h"

namespace mnemo::theory {

struct LinearGaussianPolicy {
  int state_dim = 1;
  int action_dim = 1;

  int ParamDim() const { return action_dim * state_dim + 2 * action_dim; }
  DiagGaussian At(const Eigen::VectorXd& theta, const Eigen::VectorXd& state) const;
  // log π_θ(a|s) and its gradient in θ.
  double LogDensity(const Eigen::VectorXd& theta,
                    const Eigen::VectorXd& state,
                    const Eigen::VectorXd& action) const;
  Eigen::VectorXd GradLogDensity(const Eigen::VectorXd& theta,
                                 const Eigen::VectorXd& state,
                                 const Eigen::VectorXd& action) const;
};

// log N(a; μ, diag σ²).
double DiagGaussianLogDensity(const DiagGaussian& g, const Eigen::VectorXd& a);

enum class PolicyRole { kVariable, kCurrent, kHistory, kAlign };
const char* ToString(PolicyRole role);  // "pi_theta", "pi_theta_t", "pi_hist", "pi_align"

struct SurrogateBatch {
  LinearGaussianPolicy policy;
  Eigen::VectorXd theta_t;            ///< θ_t, the parameters that drew the actions
  Eigen::MatrixXd states;             ///< one row per sample
  Eigen::MatrixXd actions;            ///< a_i ~ π_θt(·|s_i)
  Eigen::VectorXd advantages;         ///< Â(s_i, a_i)
  std::vector<DiagGaussian> history;  ///< π_t^hist(·|s_i)
  std::vector<DiagGaussian> align;    ///< π_t^align(·|s_i)
};

struct SurrogateRatio {
  PolicyRole numerator = PolicyRole::kVariable;
  PolicyRole denominator = PolicyRole::kCurrent;
};

// L(θ) of eq. 17 with the given ratio.
double ClippedSurrogate(const SurrogateBatch& batch,
                        const Eigen::VectorXd& theta,
                        SurrogateRatio ratio,
                        double eps_clip);

// Its gradient in θ where the ratio is differentiable: only roles kVariable carry θ, and
//   ∂/∂θ min(r Â, clip(r) Â) = Â ∂r/∂θ when the unclipped term is the smaller (or r ∈ [1−ε, 1+ε]),
//   0 otherwise; ∂r/∂θ = ± r ∇ log π_θ (numerator / denominator).
Eigen::VectorXd ClippedSurrogateGradient(const SurrogateBatch& batch,
                                         const Eigen::VectorXd& theta,
                                         SurrogateRatio ratio,
                                         double eps_clip);

// A random batch at iteration t: θ_t ~ N(0, 0.25 I); a historical θ_h = θ_t + N(0, hist_spread² I)
// (θ_h = θ_t when hist_spread = 0); states ~ N(0, I); a_i ~ π_θt(·|s_i); Â_i ~ N(0, 1);
// π^hist(·|s) = π_θh(·|s) (one retrieved Gaussian); π^align = the forward prox of eq. 15
// (reference/gaussian_prox.h) of π^hist and π_θt with strength ρ.
SurrogateBatch RandomSurrogateBatch(
    Rng& rng, int state_dim, int action_dim, int n, double hist_spread, double rho);

// Central differences (f(θ + h e_k) − f(θ − h e_k)) / 2h.
Eigen::VectorXd CentralDifferenceGradient(const std::function<double(const Eigen::VectorXd&)>& f,
                                          const Eigen::VectorXd& theta,
                                          double h);

}  // namespace mnemo::theory
