#include "agents/ddpg/deterministic_actor_critic.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/errors.h"

namespace mnemo::agents {

ActionBounds ActionBounds::FromBox(const Eigen::VectorXd& low,
                                   const Eigen::VectorXd& high,
                                   std::string_view field) {
  const std::string f(field);
  if (low.size() == 0) ThrowInvalid(f + ".low", "the action space has no dimensions");
  RequireSize(high.size(), low.size(), f + ".high");
  for (Eigen::Index j = 0; j < low.size(); ++j) {
    const std::string lj = f + ".low[" + std::to_string(j) + "]";
    const std::string hj = f + ".high[" + std::to_string(j) + "]";
    if (!std::isfinite(low[j]))
      ThrowInvalid(lj, "must be finite (got " + FormatNumber(low[j]) + ")");
    if (!std::isfinite(high[j]))
      ThrowInvalid(hj, "must be finite (got " + FormatNumber(high[j]) + ")");
    if (!(low[j] < high[j]))
      ThrowInvalid(lj, "must be below high (got " + FormatNumber(low[j]) +
                           " >= " + FormatNumber(high[j]) + ")");
  }
  ActionBounds b;
  b.low = low.cast<float>();
  b.high = high.cast<float>();
  b.scale = ((high - low) / 2.0).cast<float>();
  b.bias = ((high + low) / 2.0).cast<float>();
  return b;
}

nn::MlpOptions DeterministicActorOptions(int obs_dim,
                                         const std::vector<int>& hidden,
                                         nn::Activation activation,
                                         const ActionBounds& bounds) {
  nn::MlpOptions o;
  o.input_dim = obs_dim;
  o.hidden = hidden;
  o.output_dim = bounds.dim();
  o.activation = activation;
  o.head = nn::OutputHead::kScaledTanh;
  o.action_low.assign(bounds.low.data(), bounds.low.data() + bounds.low.size());
  o.action_high.assign(bounds.high.data(), bounds.high.data() + bounds.high.size());
  return o;
}

nn::MlpOptions QCriticOptions(int obs_dim,
                              int action_dim,
                              const std::vector<int>& hidden,
                              nn::Activation activation) {
  nn::MlpOptions o;
  o.input_dim = obs_dim + action_dim;  // [s; a], CleanRL's torch.cat([x, a], 1)
  o.hidden = hidden;
  o.output_dim = 1;
  o.activation = activation;
  o.head = nn::OutputHead::kIdentity;
  return o;
}

void AddExplorationNoise(const ActionBounds& bounds,
                         double sigma,
                         Rng& rng,
                         Eigen::Ref<Eigen::VectorXf> action) {
  MNEMO_CHECK(action.size() == bounds.dim()) << action.size() << " vs " << bounds.dim();
  const auto s = static_cast<float>(sigma);
  for (Eigen::Index j = 0; j < action.size(); ++j) {
    const float eps =
        (s * bounds.scale[j]) * static_cast<float>(rng.Normal());            // ε ~ N(0, σ·scale)
    action[j] = std::clamp(action[j] + eps, bounds.low[j], bounds.high[j]);  // clip to the box
  }
}

void SampleUniformAction(const ActionBounds& bounds, Rng& rng, Eigen::Ref<Eigen::VectorXd> action) {
  MNEMO_CHECK(action.size() == bounds.dim()) << action.size() << " vs " << bounds.dim();
  for (Eigen::Index j = 0; j < action.size(); ++j)
    action[j] = static_cast<double>(
        static_cast<float>(rng.Uniform(bounds.low[j], bounds.high[j])));  // float32 Box sample
}

void CriticProbe::Evaluate(const Eigen::Ref<const Eigen::MatrixXf>& actions,
                           Eigen::Ref<Eigen::MatrixXf> q,
                           Eigen::Ref<Eigen::MatrixXf> dq_da) {
  const Eigen::Index b = batch_size();
  const int act = action_dim();
  MNEMO_CHECK(actions.rows() == act && actions.cols() == b);
  MNEMO_CHECK(q.rows() == 1 && q.cols() == b);
  MNEMO_CHECK(dq_da.rows() == act && dq_da.cols() == b);
  input_.bottomRows(act) = actions;
  q = critic_.Forward(input_);
  // Each Q_i depends on its own column only, so backpropagating dy = 1 gives every ∂Q_i/∂a_i.
  critic_.Backward(ones_, nn::ParamGrad::kSkip, /*want_input_grad=*/true);
  dq_da = critic_.input_grad().bottomRows(act);
}

double DeterministicPolicyGradient(nn::Mlp& actor,
                                   nn::Mlp& critic,
                                   const Eigen::Ref<const Eigen::MatrixXf>& states,
                                   Eigen::MatrixXf& critic_in,
                                   Eigen::MatrixXf& mu,
                                   Eigen::MatrixXf& action_grad,
                                   const Eigen::MatrixXf& ones,
                                   ActionGradientTransform* transform,
                                   std::int64_t actor_update_index) {
  mu = actor.Forward(states);  // μ_θ(s)
  return DeterministicPolicyGradientAfterForward(actor, critic, states, critic_in, mu, action_grad,
                                                 ones, transform, actor_update_index);
}

double DeterministicPolicyGradientAfterForward(nn::Mlp& actor,
                                               nn::Mlp& critic,
                                               const Eigen::Ref<const Eigen::MatrixXf>& states,
                                               Eigen::MatrixXf& critic_in,
                                               const Eigen::MatrixXf& mu,
                                               Eigen::MatrixXf& action_grad,
                                               const Eigen::MatrixXf& ones,
                                               ActionGradientTransform* transform,
                                               std::int64_t actor_update_index) {
  const Eigen::Index obs_dim = states.rows(), b = states.cols();
  const Eigen::Index act = mu.rows();
  // Q(s, μ(s)).
  critic_in.topRows(obs_dim) = states;
  critic_in.bottomRows(act) = mu;
  const double actor_loss = -critic.Forward(critic_in).cast<double>().mean();  // L = −mean Q
  // g_i = ∂Q/∂a at (s_i, μ(s_i)) (eq. 8): backpropagate dy = 1 to the critic's input, critic
  // parameters untouched (the critic is not trained by the actor loss).
  critic.Backward(ones, nn::ParamGrad::kSkip, /*want_input_grad=*/true);
  action_grad = critic.input_grad().bottomRows(act);
  // The Mnemo-G seam: the transform may replace g (and may query the critic elsewhere).
  if (transform != nullptr) {
    CriticProbe probe(critic, critic_in, ones, static_cast<int>(obs_dim));
    transform->Apply(states, mu, action_grad, probe, actor_update_index);
  }
  // dL/da_i = −g_i / B, backpropagated through the actor into dL/dθ.
  action_grad *= -1.0f / static_cast<float>(b);
  actor.Backward(action_grad, nn::ParamGrad::kOverwrite);
  return actor_loss;
}

void ActDeterministic(nn::Mlp& actor,
                      const Eigen::Ref<const Eigen::VectorXd>& obs,
                      Eigen::MatrixXf& obs_one,
                      Eigen::VectorXf& act_one,
                      Eigen::Ref<Eigen::VectorXd> action) {
  obs_one.col(0) = obs.cast<float>();
  act_one = actor.Forward(obs_one).col(0);
  action = act_one.cast<double>();
}

}  // namespace mnemo::agents
