#include "agents/train/mappo_config_keys.h"

#include <string>
#include <vector>

#include "agents/nn/layers.h"
#include "agents/train/config_values.h"
#include "core/errors.h"

namespace mnemo::agents {
namespace {

namespace V = config_values;
using Node = YAML::Node;
using Key = const std::string&;

}  // namespace

MAPPOOptions MappoBase(const std::string& name, const std::string& key) {
  if (name == "spread") return MAPPOOptions::Spread();
  if (name == "config_defaults") return MAPPOOptions::ConfigDefaults();
  ThrowInvalid(key, "unknown preset, expected spread or config_defaults (got " + name + ")");
}

#define MNEMO_MAPPO_NUMBER_KEY(NAME, FIELD)                                                        \
  ConfigKey {                                                                                      \
    NAME, "number", [](TrainConfig& c, const Node& v, Key k) { c.mappo.FIELD = V::Number(v, k); }, \
        [](const TrainConfig& c) { return V::FormatNumber(c.mappo.FIELD); }                        \
  }
#define MNEMO_MAPPO_INT_KEY(NAME, FIELD)                                                         \
  ConfigKey {                                                                                    \
    NAME, "integer", [](TrainConfig& c, const Node& v, Key k) { c.mappo.FIELD = V::Int(v, k); }, \
        [](const TrainConfig& c) { return V::FormatInt(c.mappo.FIELD); }                         \
  }
#define MNEMO_MAPPO_BOOL_KEY(NAME, FIELD)                                            \
  ConfigKey {                                                                        \
    NAME, "true | false",                                                            \
        [](TrainConfig& c, const Node& v, Key k) { c.mappo.FIELD = V::Bool(v, k); }, \
        [](const TrainConfig& c) { return V::FormatBool(c.mappo.FIELD); }            \
  }

std::vector<ConfigKey> MappoConfigKeys() {
  return {
      ConfigKey{"mappo.preset", "spread | config_defaults",
                [](TrainConfig& c, const Node& v, Key k) {
                  const std::string name = V::Scalar(v, k, "a preset name");
                  c.mappo = MappoBase(name, k);
                  c.mappo_preset = name;
                },
                [](const TrainConfig& c) { return V::FormatString(c.mappo_preset); }},
      MNEMO_MAPPO_BOOL_KEY("mappo.recurrent", recurrent),
      MNEMO_MAPPO_INT_KEY("mappo.data_chunk_length", data_chunk_length),
      MNEMO_MAPPO_INT_KEY("mappo.n_rollout_threads", n_rollout_threads),
      MNEMO_MAPPO_INT_KEY("mappo.episode_length", episode_length),
      MNEMO_MAPPO_INT_KEY("mappo.ppo_epoch", ppo_epoch),
      MNEMO_MAPPO_INT_KEY("mappo.num_mini_batch", num_mini_batch),
      MNEMO_MAPPO_NUMBER_KEY("mappo.clip_param", clip_param),
      MNEMO_MAPPO_NUMBER_KEY("mappo.entropy_coef", entropy_coef),
      MNEMO_MAPPO_NUMBER_KEY("mappo.value_loss_coef", value_loss_coef),
      MNEMO_MAPPO_NUMBER_KEY("mappo.max_grad_norm", max_grad_norm),
      MNEMO_MAPPO_NUMBER_KEY("mappo.gamma", gamma),
      MNEMO_MAPPO_NUMBER_KEY("mappo.gae_lambda", gae_lambda),
      MNEMO_MAPPO_BOOL_KEY("mappo.use_huber_loss", use_huber_loss),
      MNEMO_MAPPO_NUMBER_KEY("mappo.huber_delta", huber_delta),
      MNEMO_MAPPO_BOOL_KEY("mappo.use_clipped_value_loss", use_clipped_value_loss),
      MNEMO_MAPPO_BOOL_KEY("mappo.use_valuenorm", use_valuenorm),
      MNEMO_MAPPO_NUMBER_KEY("mappo.value_norm.beta", value_norm.beta),
      MNEMO_MAPPO_NUMBER_KEY("mappo.value_norm.epsilon", value_norm.epsilon),
      MNEMO_MAPPO_NUMBER_KEY("mappo.value_norm.var_floor", value_norm.var_floor),
      MNEMO_MAPPO_NUMBER_KEY("mappo.actor_optimizer.learning_rate", actor_optimizer.learning_rate),
      MNEMO_MAPPO_NUMBER_KEY("mappo.actor_optimizer.beta1", actor_optimizer.beta1),
      MNEMO_MAPPO_NUMBER_KEY("mappo.actor_optimizer.beta2", actor_optimizer.beta2),
      MNEMO_MAPPO_NUMBER_KEY("mappo.actor_optimizer.eps", actor_optimizer.eps),
      MNEMO_MAPPO_NUMBER_KEY("mappo.critic_optimizer.learning_rate",
                             critic_optimizer.learning_rate),
      MNEMO_MAPPO_NUMBER_KEY("mappo.critic_optimizer.beta1", critic_optimizer.beta1),
      MNEMO_MAPPO_NUMBER_KEY("mappo.critic_optimizer.beta2", critic_optimizer.beta2),
      MNEMO_MAPPO_NUMBER_KEY("mappo.critic_optimizer.eps", critic_optimizer.eps),
      MNEMO_MAPPO_INT_KEY("mappo.hidden_size", hidden_size),
      MNEMO_MAPPO_INT_KEY("mappo.layer_n", layer_n),
      ConfigKey{"mappo.activation", "tanh | relu | leaky_relu | identity",
                [](TrainConfig& c, const Node& v, Key k) {
                  c.mappo.activation = nn::ParseActivation(V::Scalar(v, k, "a name"), k);
                },
                [](const TrainConfig& c) {
                  return V::FormatString(std::string(nn::ActivationName(c.mappo.activation)));
                }},
      MNEMO_MAPPO_BOOL_KEY("mappo.use_feature_normalization", use_feature_normalization),
      MNEMO_MAPPO_NUMBER_KEY("mappo.actor_output_gain", actor_output_gain),
      MNEMO_MAPPO_NUMBER_KEY("mappo.critic_output_gain", critic_output_gain),
      MNEMO_MAPPO_BOOL_KEY("mappo.use_centralized_v", use_centralized_v),
  };
}

#undef MNEMO_MAPPO_NUMBER_KEY
#undef MNEMO_MAPPO_INT_KEY
#undef MNEMO_MAPPO_BOOL_KEY

}  // namespace mnemo::agents
