#include "agents/train/ppo_config_keys.h"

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

PPOOptions PpoBase(const std::string& name, const std::string& key) {
  if (name == "cleanrl") return PPOOptions::CleanRLContinuous();
  if (name == "cleanrl_discrete") return PPOOptions::CleanRLDiscrete();
  if (name == "paper") return PPOOptions::PaperDefaults();
  if (name == "rltools_pendulum") return PPOOptions::RLtoolsPendulum();
  if (name == "gymnax_minatar") return PPOOptions::GymnaxMinAtar();
  ThrowInvalid(key,
               "unknown preset, expected cleanrl, cleanrl_discrete, paper, rltools_pendulum or "
               "gymnax_minatar (got " +
                   name + ")");
}

#define MNEMO_PPO_NUMBER_KEY(NAME, FIELD)                                                        \
  ConfigKey {                                                                                    \
    NAME, "number", [](TrainConfig& c, const Node& v, Key k) { c.ppo.FIELD = V::Number(v, k); }, \
        [](const TrainConfig& c) { return V::FormatNumber(c.ppo.FIELD); }                        \
  }
#define MNEMO_PPO_INT_KEY(NAME, FIELD)                                                         \
  ConfigKey {                                                                                  \
    NAME, "integer", [](TrainConfig& c, const Node& v, Key k) { c.ppo.FIELD = V::Int(v, k); }, \
        [](const TrainConfig& c) { return V::FormatInt(c.ppo.FIELD); }                         \
  }
#define MNEMO_PPO_BOOL_KEY(NAME, FIELD)                                            \
  ConfigKey {                                                                      \
    NAME, "true | false",                                                          \
        [](TrainConfig& c, const Node& v, Key k) { c.ppo.FIELD = V::Bool(v, k); }, \
        [](const TrainConfig& c) { return V::FormatBool(c.ppo.FIELD); }            \
  }
#define MNEMO_PPO_LIST_KEY(NAME, FIELD)                                               \
  ConfigKey {                                                                         \
    NAME, "int list",                                                                 \
        [](TrainConfig& c, const Node& v, Key k) { c.ppo.FIELD = V::IntList(v, k); }, \
        [](const TrainConfig& c) { return V::FormatIntList(c.ppo.FIELD); }            \
  }

std::vector<ConfigKey> PpoConfigKeys() {
  return {
      ConfigKey{"ppo.preset",
                "cleanrl | cleanrl_discrete | paper | rltools_pendulum | gymnax_minatar",
                [](TrainConfig& c, const Node& v, Key k) {
                  const std::string name = V::Scalar(v, k, "a preset name");
                  c.ppo = PpoBase(name, k);
                  c.ppo_preset = name;
                },
                [](const TrainConfig& c) { return V::FormatString(c.ppo_preset); }},
      MNEMO_PPO_INT_KEY("ppo.num_envs", num_envs),
      MNEMO_PPO_INT_KEY("ppo.num_steps", num_steps),
      MNEMO_PPO_NUMBER_KEY("ppo.gamma", gamma),
      MNEMO_PPO_NUMBER_KEY("ppo.gae_lambda", gae_lambda),
      MNEMO_PPO_INT_KEY("ppo.update_epochs", update_epochs),
      MNEMO_PPO_INT_KEY("ppo.num_minibatches", num_minibatches),
      MNEMO_PPO_NUMBER_KEY("ppo.clip_coef", clip_coef),
      MNEMO_PPO_BOOL_KEY("ppo.clip_vloss", clip_vloss),
      MNEMO_PPO_NUMBER_KEY("ppo.vf_coef", vf_coef),
      MNEMO_PPO_NUMBER_KEY("ppo.ent_coef", ent_coef),
      MNEMO_PPO_NUMBER_KEY("ppo.max_grad_norm", max_grad_norm),
      MNEMO_PPO_NUMBER_KEY("ppo.optimizer.learning_rate", optimizer.learning_rate),
      MNEMO_PPO_NUMBER_KEY("ppo.optimizer.beta1", optimizer.beta1),
      MNEMO_PPO_NUMBER_KEY("ppo.optimizer.beta2", optimizer.beta2),
      MNEMO_PPO_NUMBER_KEY("ppo.optimizer.eps", optimizer.eps),
      MNEMO_PPO_BOOL_KEY("ppo.anneal_lr", anneal_lr),
      ConfigKey{
          "ppo.target_kl", "number or null (none)",
          [](TrainConfig& c, const Node& v, Key k) { c.ppo.target_kl = V::OptionalNumber(v, k); },
          [](const TrainConfig& c) { return V::FormatOptionalNumber(c.ppo.target_kl); }},
      MNEMO_PPO_BOOL_KEY("ppo.norm_adv", norm_adv),
      ConfigKey{"ppo.network", "mlp | minatar_conv",
                [](TrainConfig& c, const Node& v, Key k) {
                  c.ppo.network = ParsePpoNetwork(V::Scalar(v, k, "a name"), k);
                },
                [](const TrainConfig& c) {
                  return V::FormatString(std::string(PpoNetworkName(c.ppo.network)));
                }},
      MNEMO_PPO_LIST_KEY("ppo.actor_hidden", actor_hidden),
      MNEMO_PPO_LIST_KEY("ppo.critic_hidden", critic_hidden),
      ConfigKey{"ppo.activation", "relu | tanh | leaky_relu | identity",
                [](TrainConfig& c, const Node& v, Key k) {
                  c.ppo.activation = nn::ParseActivation(V::Scalar(v, k, "a name"), k);
                },
                [](const TrainConfig& c) {
                  return V::FormatString(std::string(nn::ActivationName(c.ppo.activation)));
                }},
      ConfigKey{"ppo.mean_head", "identity | tanh | scaled_tanh",
                [](TrainConfig& c, const Node& v, Key k) {
                  c.ppo.mean_head = nn::ParseOutputHead(V::Scalar(v, k, "a name"), k);
                },
                [](const TrainConfig& c) {
                  return V::FormatString(std::string(nn::OutputHeadName(c.ppo.mean_head)));
                }},
      MNEMO_PPO_NUMBER_KEY("ppo.initial_std", initial_std),
      MNEMO_PPO_NUMBER_KEY("ppo.hidden_gain", hidden_gain),
      MNEMO_PPO_NUMBER_KEY("ppo.actor_output_gain", actor_output_gain),
      MNEMO_PPO_NUMBER_KEY("ppo.critic_output_gain", critic_output_gain),
  };
}

#undef MNEMO_PPO_NUMBER_KEY
#undef MNEMO_PPO_INT_KEY
#undef MNEMO_PPO_BOOL_KEY
#undef MNEMO_PPO_LIST_KEY

}  // namespace mnemo::agents
