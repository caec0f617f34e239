#include "theory/ppo_surrogate.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/errors.h"
#include "core/rng.h"
#include "reference/gaussian_prox.h"

namespace mnemo::theory {
namespace {

// log π_role(a_i | s_i) at sample i.
double RoleLogDensity(const SurrogateBatch& batch,
                      const Eigen::VectorXd& theta,
                      PolicyRole role,
                      Eigen::Index i) {
  const Eigen::VectorXd s = batch.states.row(i).transpose();
  const Eigen::VectorXd a = batch.actions.row(i).transpose();
  switch (role) {
    case PolicyRole::kVariable:
      return batch.policy.LogDensity(theta, s, a);  // π_θ: the optimisation variable
    case PolicyRole::kCurrent:
      return batch.policy.LogDensity(batch.theta_t, s, a);  // π_θt: fixed at iteration t
    case PolicyRole::kHistory:
      return DiagGaussianLogDensity(batch.history[i], a);  // π_t^hist: fixed at iteration t
    case PolicyRole::kAlign:
      return DiagGaussianLogDensity(batch.align[i], a);  // π_t^align: fixed at iteration t
  }
  MNEMO_CHECK(false) << "unknown PolicyRole";
}

}  // namespace

DiagGaussian LinearGaussianPolicy::At(const Eigen::VectorXd& theta,
                                      const Eigen::VectorXd& state) const {
  MNEMO_CHECK(theta.size() == ParamDim() && state.size() == state_dim) << "shapes";
  DiagGaussian g{Eigen::VectorXd(action_dim), Eigen::VectorXd(action_dim)};
  for (int j = 0; j < action_dim; ++j) {
    double mu = theta(action_dim * state_dim + j);                                  // b_j
    for (int k = 0; k < state_dim; ++k) mu += theta(j * state_dim + k) * state(k);  // (W s)_j
    g.mean(j) = mu;
    g.std(j) = std::exp(theta(action_dim * state_dim + action_dim + j));  // σ_j = e^{ℓ_j}
  }
  return g;
}

double DiagGaussianLogDensity(const DiagGaussian& g, const Eigen::VectorXd& a) {
  double lp = 0.0;
  for (Eigen::Index j = 0; j < g.dim(); ++j) {
    const double z = (a(j) - g.mean(j)) / g.std(j);
    lp += -0.5 * z * z - std::log(g.std(j)) - 0.5 * std::log(2.0 * std::numbers::pi);
  }
  return lp;
}

double LinearGaussianPolicy::LogDensity(const Eigen::VectorXd& theta,
                                        const Eigen::VectorXd& state,
                                        const Eigen::VectorXd& action) const {
  return DiagGaussianLogDensity(At(theta, state), action);
}

Eigen::VectorXd LinearGaussianPolicy::GradLogDensity(const Eigen::VectorXd& theta,
                                                     const Eigen::VectorXd& state,
                                                     const Eigen::VectorXd& action) const {
  const DiagGaussian g = At(theta, state);
  Eigen::VectorXd grad(ParamDim());
  for (int j = 0; j < action_dim; ++j) {
    const double z = (action(j) - g.mean(j)) / g.std(j);
    const double d_mu = z / g.std(j);  // ∂ log π / ∂μ_j = (a_j − μ_j)/σ_j²
    for (int k = 0; k < state_dim; ++k) grad(j * state_dim + k) = d_mu * state(k);  // ∂/∂W_jk
    grad(action_dim * state_dim + j) = d_mu;                                        // ∂/∂b_j
    grad(action_dim * state_dim + action_dim + j) = z * z - 1.0;                    // ∂/∂ℓ_j
  }
  return grad;
}

const char* ToString(PolicyRole role) {
  switch (role) {
    case PolicyRole::kVariable:
      return "pi_theta";
    case PolicyRole::kCurrent:
      return "pi_theta_t";
    case PolicyRole::kHistory:
      return "pi_hist";
    case PolicyRole::kAlign:
      return "pi_align";
  }
  return "unknown";
}

double ClippedSurrogate(const SurrogateBatch& batch,
                        const Eigen::VectorXd& theta,
                        SurrogateRatio ratio,
                        double eps_clip) {
  const Eigen::Index n = batch.states.rows();
  double sum = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    // r_i = π_num(a_i|s_i) / π_den(a_i|s_i)
    const double r = std::exp(RoleLogDensity(batch, theta, ratio.numerator, i) -
                              RoleLogDensity(batch, theta, ratio.denominator, i));
    const double adv = batch.advantages(i);
    const double clipped = std::clamp(r, 1.0 - eps_clip, 1.0 + eps_clip);
    sum += std::min(r * adv, clipped * adv);  // min(r Â, clip(r, 1−ε, 1+ε) Â)
  }
  return sum / static_cast<double>(n);
}

Eigen::VectorXd ClippedSurrogateGradient(const SurrogateBatch& batch,
                                         const Eigen::VectorXd& theta,
                                         SurrogateRatio ratio,
                                         double eps_clip) {
  const Eigen::Index n = batch.states.rows();
  Eigen::VectorXd grad = Eigen::VectorXd::Zero(batch.policy.ParamDim());
  const double sign = (ratio.numerator == PolicyRole::kVariable ? 1.0 : 0.0) -
                      (ratio.denominator == PolicyRole::kVariable ? 1.0 : 0.0);
  if (sign == 0.0) return grad;  // θ enters neither or both: r does not depend on θ
  for (Eigen::Index i = 0; i < n; ++i) {
    const double r = std::exp(RoleLogDensity(batch, theta, ratio.numerator, i) -
                              RoleLogDensity(batch, theta, ratio.denominator, i));
    const double adv = batch.advantages(i);
    const double clipped = std::clamp(r, 1.0 - eps_clip, 1.0 + eps_clip);
    if (r * adv > clipped * adv) continue;  // the clipped (θ-free) term is the min
    // Â ∂r/∂θ = ± Â r ∇ log π_θ(a_i|s_i)
    grad += sign * adv * r *
            batch.policy.GradLogDensity(theta, batch.states.row(i).transpose(),
                                        batch.actions.row(i).transpose());
  }
  return grad / static_cast<double>(n);
}

SurrogateBatch RandomSurrogateBatch(
    Rng& rng, int state_dim, int action_dim, int n, double hist_spread, double rho) {
  SurrogateBatch b;
  b.policy.state_dim = state_dim;
  b.policy.action_dim = action_dim;
  const int p = b.policy.ParamDim();
  b.theta_t = Eigen::VectorXd(p);
  Eigen::VectorXd theta_h(p);
  for (int k = 0; k < p; ++k) {
    b.theta_t(k) = 0.5 * rng.Normal();
    theta_h(k) = b.theta_t(k) + hist_spread * rng.Normal();
  }
  b.states = Eigen::MatrixXd(n, state_dim);
  b.actions = Eigen::MatrixXd(n, action_dim);
  b.advantages = Eigen::VectorXd(n);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < state_dim; ++k) b.states(i, k) = rng.Normal();
    const Eigen::VectorXd s = b.states.row(i).transpose();
    const DiagGaussian current = b.policy.At(b.theta_t, s);
    for (int j = 0; j < action_dim; ++j)
      b.actions(i, j) = current.mean(j) + current.std(j) * rng.Normal();  // a_i ~ π_θt
    b.advantages(i) = rng.Normal();
    b.history.push_back(b.policy.At(theta_h, s));  // π^hist(·|s_i)
    b.align.push_back(GaussianProx(b.history.back(), current, rho, ProxKL::kForward).minimiser);
  }
  return b;
}

Eigen::VectorXd CentralDifferenceGradient(const std::function<double(const Eigen::VectorXd&)>& f,
                                          const Eigen::VectorXd& theta,
                                          double h) {
  Eigen::VectorXd grad(theta.size());
  for (Eigen::Index k = 0; k < theta.size(); ++k) {
    Eigen::VectorXd plus = theta, minus = theta;
    plus(k) += h;
    minus(k) -= h;
    grad(k) = (f(plus) - f(minus)) / (2.0 * h);
  }
  return grad;
}

}  // namespace mnemo::theory
