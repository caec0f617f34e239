// The categorical policy of PPO for discrete actions, as CleanRL's ppo.py builds it
// (vwxyzjn/cleanrl@fe8d8a03, class Agent: an actor Mlp giving n logits, torch Categorical):
//   π_θ(k|s) = p_k = exp(z_k) / Σ_m exp(z_m),  z = f_θ(s) ∈ ℝⁿ
// Per sample i (a column), with the log-softmax ls_k = z_k − log Σ_m exp z_m (computed as
// z_k − M − log Σ_m exp(z_m − M), M = max_m z_m):
//   log π(a_i|s_i) = ls_{a_i}
//   H_i            = −Σ_k p_k ls_k             (terms with p_k = 0 count 0, as torch's clamp does)
// and for a loss L with per-sample weights w_i = ∂L/∂log π(a_i|s_i) and e_i = ∂L/∂H_i:
//   ∂L/∂z_ki = w_i ([k = a_i] − p_k) − e_i p_k (ls_k + H_i)
// Actions are stored as floats holding the index (0, 1, …, n − 1) so that one rollout buffer
// serves both policies. Sampling: one u = Rng::Uniform01() per column, a = the first k with
// p_0 + … + p_k > u (inverse CDF; torch's multinomial draws differently, so the numbers are not
// torch's). Act: argmax, the first maximal logit (torch.argmax).
#pragma once

#include <Eigen/Core>
#include <string_view>
#include <vector>

#include "agents/nn/mlp.h"
#include "core/rng.h"

namespace mnemo::agents {

struct CategoricalPolicyOptions {
  int obs_dim = 0;                                    // required, >= 1
  int num_actions = 0;                                // n, required, >= 2
  std::vector<int> hidden = {64, 64};                 // CleanRL ppo.py actor 64-64
  nn::Activation activation = nn::Activation::kTanh;  // CleanRL: tanh
  std::optional<nn::Conv2dShape> conv;                // conv input stage (mlp.h); none: MLP

  // InvalidArgument("<field>.<member>: … (got <value>)").
  void Validate(std::string_view field = "categorical_policy") const;
};

// Batched kernels (n × B logits, one column per sample).
// ls = log-softmax of each column.
void CategoricalLogSoftmax(const Eigen::Ref<const Eigen::MatrixXf>& logits,
                           Eigen::Ref<Eigen::MatrixXf> log_softmax);
// log π(a|s) = ls_a per column (1 × B). InvalidArgument("<field>(0, i): …") unless every action is
// an integer index in [0, n).
void CategoricalLogProb(const Eigen::Ref<const Eigen::MatrixXf>& log_softmax,
                        const Eigen::Ref<const Eigen::MatrixXf>& actions,
                        Eigen::Ref<Eigen::MatrixXf> log_prob,
                        std::string_view field = "categorical.actions");
// H per column (1 × B).
void CategoricalEntropy(const Eigen::Ref<const Eigen::MatrixXf>& log_softmax,
                        Eigen::Ref<Eigen::MatrixXf> entropy);
// ∂L/∂z (n × B, overwritten) for w = dlog_prob and e = dentropy (1 × B each); `entropy` is the
// H of CategoricalEntropy.
void CategoricalBackward(const Eigen::Ref<const Eigen::MatrixXf>& log_softmax,
                         const Eigen::Ref<const Eigen::MatrixXf>& entropy,
                         const Eigen::Ref<const Eigen::MatrixXf>& actions,
                         const Eigen::Ref<const Eigen::MatrixXf>& dlog_prob,
                         const Eigen::Ref<const Eigen::MatrixXf>& dentropy,
                         Eigen::Ref<Eigen::MatrixXf> dlogits);
// One index per column by inverse CDF (see the top), into actions (1 × B).
void CategoricalSample(const Eigen::Ref<const Eigen::MatrixXf>& log_softmax,
                       Rng& rng,
                       Eigen::Ref<Eigen::MatrixXf> actions);
// The first maximal entry of a column of logits.
int CategoricalArgmax(const Eigen::Ref<const Eigen::VectorXf>& logits);

// The policy's parameters: the logits network.
class CategoricalPolicy {
 public:
  explicit CategoricalPolicy(CategoricalPolicyOptions options);

  const CategoricalPolicyOptions& options() const { return options_; }
  int obs_dim() const { return options_.obs_dim; }
  int num_actions() const { return options_.num_actions; }

  // CleanRL's layer_init: orthogonal hidden layers with `hidden_gain` (√2), the logits layer with
  // `output_gain` (0.01), biases 0.
  void InitOrthogonal(double hidden_gain, double output_gain, Rng& rng);

  nn::Mlp& logits_net() { return logits_net_; }
  const nn::Mlp& logits_net() const { return logits_net_; }
  // z = f_θ(s) for obs (obs_dim × B); valid until the next Forward.
  nn::ConstMatrixMap Forward(const Eigen::Ref<const Eigen::MatrixXf>& obs) {
    return logits_net_.Forward(obs);
  }

 private:
  CategoricalPolicyOptions options_;
  nn::Mlp logits_net_;
};

}  // namespace mnemo::agents
