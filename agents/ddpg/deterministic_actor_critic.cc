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

}  // namespace mnemo::agents
