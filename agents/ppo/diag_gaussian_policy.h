// The diagonal-Gaussian policy of PPO for continuous actions, as CleanRL's
// ppo_continuous_action.py builds it (vwxyzjn/cleanrl@fe8d8a03, class Agent):
//   π_θ(a|s) = N(a; μ_θ(s), diag σ²),  σ_j = exp(ℓ_j)
// with the mean μ_θ(s) from an Mlp (64-64 tanh in CleanRL) and a STATE-INDEPENDENT log-std vector
// ℓ (CleanRL's `actor_logstd`, a parameter initialised to 0, i.e. σ = 1; RLtools' Pendulum PPO
// starts at σ = 2, `initial_std`).
//
// Per sample i (a column), with d = action_dim:
//   log π(a_i|s_i) = Σ_j [ −(a_ji − μ_ji)² / (2 σ_j²) − ℓ_j − ½ log 2π ]      (torch
//   Normal.log_prob,
//                                                                            summed over j)
//   H_i            = Σ_j [ ½ + ½ log 2π + ℓ_j ]                               (Normal.entropy)
// and for a loss L with per-sample weights w_i = ∂L/∂log π(a_i|s_i) and e_i = ∂L/∂H_i:
//   ∂L/∂μ_ji = w_i (a_ji − μ_ji) / σ_j²
//   ∂L/∂ℓ_j  = Σ_i [ w_i ((a_ji − μ_ji)² / σ_j² − 1) + e_i ]
// Sampling: a_ji = μ_ji + σ_j z, z ~ N(0, 1) from the caller's Rng, drawn column by column (sample
// i, then dimension j: the memory order of CleanRL's (envs, act) tensor). Actions are not clipped
// here (CleanRL stores the unclipped action and clips in the env wrapper ClipAction).
// Everything is float32, columns are samples (agents/nn/layers.h).
#pragma once

#include <Eigen/Core>
#include <iosfwd>
#include <string_view>
#include <vector>

#include "agents/nn/mlp.h"
#include "core/rng.h"

namespace mnemo::agents {

struct DiagGaussianPolicyOptions {
  int obs_dim = 0;                                    // required, >= 1
  int action_dim = 0;                                 // required, >= 1
  std::vector<int> hidden = {64, 64};                 // CleanRL actor_mean 64-64
  nn::Activation activation = nn::Activation::kTanh;  // CleanRL: tanh
  // The mean's output head: identity (CleanRL), tanh (XuanCe's activation_action).
  nn::OutputHead mean_head = nn::OutputHead::kIdentity;
  double initial_std = 1.0;             // σ at initialisation, > 0 (CleanRL: ℓ = 0, σ = 1)
  std::optional<nn::Conv2dShape> conv;  // conv input stage of the mean net (mlp.h); none: MLP

  // InvalidArgument("<field>.<member>: … (got <value>)").
  void Validate(std::string_view field = "gaussian_policy") const;
};

// Batched kernels (B = columns). `log_std` has action_dim entries.
// log π(a|s) per column into log_prob (1 × B).
void DiagGaussianLogProb(const Eigen::Ref<const Eigen::MatrixXf>& mean,
                         const Eigen::Ref<const Eigen::VectorXf>& log_std,
                         const Eigen::Ref<const Eigen::MatrixXf>& actions,
                         Eigen::Ref<Eigen::MatrixXf> log_prob);
// H of one sample (the same for every state: σ does not depend on s).
float DiagGaussianEntropy(const Eigen::Ref<const Eigen::VectorXf>& log_std);
// ∂L/∂μ (act × B, overwritten) and ∂L/∂ℓ (act, overwritten) for weights w = dlog_prob (1 × B)
// and e = dentropy (1 × B), formulas at the top.
void DiagGaussianBackward(const Eigen::Ref<const Eigen::MatrixXf>& mean,
                          const Eigen::Ref<const Eigen::VectorXf>& log_std,
                          const Eigen::Ref<const Eigen::MatrixXf>& actions,
                          const Eigen::Ref<const Eigen::MatrixXf>& dlog_prob,
                          const Eigen::Ref<const Eigen::MatrixXf>& dentropy,
                          Eigen::Ref<Eigen::MatrixXf> dmean,
                          Eigen::Ref<Eigen::VectorXf> dlog_std);
// a = μ + σ ⊙ z, column by column (see the top).
void DiagGaussianSample(const Eigen::Ref<const Eigen::MatrixXf>& mean,
                        const Eigen::Ref<const Eigen::VectorXf>& log_std,
                        Rng& rng,
                        Eigen::Ref<Eigen::MatrixXf> actions);

// The policy's parameters: the mean network and ℓ, with their gradients.
class DiagGaussianPolicy {
 public:
  explicit DiagGaussianPolicy(DiagGaussianPolicyOptions options);

  const DiagGaussianPolicyOptions& options() const { return options_; }
  int obs_dim() const { return options_.obs_dim; }
  int action_dim() const { return options_.action_dim; }

  // CleanRL's layer_init: orthogonal hidden layers with `hidden_gain` (√2), the mean's last layer
  // with `output_gain` (0.01), biases 0; then ℓ = log(initial_std) (draws nothing).
  void InitOrthogonal(double hidden_gain, double output_gain, Rng& rng);

  nn::Mlp& mean_net() { return mean_net_; }
  const nn::Mlp& mean_net() const { return mean_net_; }
  Eigen::VectorXf& log_std() { return log_std_; }
  const Eigen::VectorXf& log_std() const { return log_std_; }
  Eigen::VectorXf& log_std_grad() { return log_std_grad_; }
  const Eigen::VectorXf& log_std_grad() const { return log_std_grad_; }

  // μ_θ(s) for obs (obs_dim × B); valid until the next Forward.
  nn::ConstMatrixMap Forward(const Eigen::Ref<const Eigen::MatrixXf>& obs) {
    return mean_net_.Forward(obs);
  }

 private:
  DiagGaussianPolicyOptions options_;
  nn::Mlp mean_net_;
  Eigen::VectorXf log_std_;       // ℓ
  Eigen::VectorXf log_std_grad_;  // ∂L/∂ℓ
};

}  // namespace mnemo::agents
