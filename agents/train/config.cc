#include "agents/train/config.h"

#include <algorithm>
#include <cstdlib>
#include <set>

#include "agents/nn/layers.h"
#include "agents/ppo/ppo.h"
#include "agents/train/config_values.h"
#include "agents/train/mappo_config_keys.h"
#include "agents/train/mnemo_pi_config_keys.h"
#include "agents/train/ppo_config_keys.h"
#include "core/errors.h"
#include "envs/mpe/multi_agent_registry.h"
#include "envs/registry.h"

namespace mnemo::agents {
namespace {

namespace V = config_values;
using Node = YAML::Node;
using Key = const std::string&;

// The base keys: applied before every other key of their section (config.h, precedence 1).
constexpr const char* kBaseKeys[] = {"td3.preset", "ddpg.preset",     "mnemo.preset",
                                     "ppo.preset", "mnemo_pi.preset", "mappo.preset"};
bool IsBaseKey(const std::string& key) {
  for (const char* base : kBaseKeys)
    if (key == base) return true;
  return false;
}

// The sections a kActive dump and a preset file of `algo` leave out.
std::vector<std::string> InactiveSections(Algo algo) {
  switch (algo) {
    case Algo::kTd3:
      return {"ddpg", "ppo", "mnemo_pi", "mappo"};
    case Algo::kDdpg:
      return {"td3", "ppo", "mnemo_pi", "mappo"};
    case Algo::kPpo:
      return {"td3", "ddpg", "mnemo", "mappo"};
    case Algo::kMappo:
      return {"td3", "ddpg", "mnemo", "ppo"};
  }
  return {};
}
bool Contains(const std::vector<std::string>& v, const std::string& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

TD3Options Td3Base(const std::string& name, Key key) {
  if (name == "cleanrl") return TD3Options::CleanRLDefaults();
  if (name == "paper") return TD3Options::PaperDefaults();
  if (name == "rltools_pendulum") return TD3Options::RLtoolsPendulum();
  ThrowInvalid(key,
               "unknown preset, expected cleanrl, paper or rltools_pendulum (got " + name + ")");
}
DDPGOptions DdpgBase(const std::string& name, Key key) {
  if (name == "cleanrl") return DDPGOptions::CleanRLDefaults();
  if (name == "paper") return DDPGOptions::PaperDefaults();
  ThrowInvalid(key, "unknown preset, expected cleanrl or paper (got " + name + ")");
}

// Keys shared by td3.* and ddpg.* (S = the member, td3 or ddpg), in dump order.
#define MNEMO_AGENT_KEYS(S)                                                                     \
  ConfigKey{#S ".actor_hidden", "int list",                                                     \
            [](TrainConfig& c, const Node& v, Key k) { c.S.actor_hidden = V::IntList(v, k); },  \
            [](const TrainConfig& c) { return V::FormatIntList(c.S.actor_hidden); }},           \
      ConfigKey{                                                                                \
          #S ".critic_hidden", "int list",                                                      \
          [](TrainConfig& c, const Node& v, Key k) { c.S.critic_hidden = V::IntList(v, k); },   \
          [](const TrainConfig& c) { return V::FormatIntList(c.S.critic_hidden); }},            \
      ConfigKey{#S ".activation", "relu | tanh | leaky_relu | identity",                        \
                [](TrainConfig& c, const Node& v, Key k) {                                      \
                  c.S.activation = nn::ParseActivation(V::Scalar(v, k, "a name"), k);           \
                },                                                                              \
                [](const TrainConfig& c) {                                                      \
                  return V::FormatString(std::string(nn::ActivationName(c.S.activation)));      \
                }},                                                                             \
      MNEMO_NUMBER_KEY(#S ".actor_optimizer.learning_rate", S.actor_optimizer.learning_rate),   \
      MNEMO_NUMBER_KEY(#S ".actor_optimizer.beta1", S.actor_optimizer.beta1),                   \
      MNEMO_NUMBER_KEY(#S ".actor_optimizer.beta2", S.actor_optimizer.beta2),                   \
      MNEMO_NUMBER_KEY(#S ".actor_optimizer.eps", S.actor_optimizer.eps),                       \
      MNEMO_NUMBER_KEY(#S ".critic_optimizer.learning_rate", S.critic_optimizer.learning_rate), \
      MNEMO_NUMBER_KEY(#S ".critic_optimizer.beta1", S.critic_optimizer.beta1),                 \
      MNEMO_NUMBER_KEY(#S ".critic_optimizer.beta2", S.critic_optimizer.beta2),                 \
      MNEMO_NUMBER_KEY(#S ".critic_optimizer.eps", S.critic_optimizer.eps),                     \
      MNEMO_NUMBER_KEY(#S ".gamma", S.gamma), MNEMO_NUMBER_KEY(#S ".tau", S.tau)

#define MNEMO_NUMBER_KEY(NAME, FIELD)                                                        \
  ConfigKey {                                                                                \
    NAME, "number", [](TrainConfig& c, const Node& v, Key k) { c.FIELD = V::Number(v, k); }, \
        [](const TrainConfig& c) { return V::FormatNumber(c.FIELD); }                        \
  }
#define MNEMO_INT_KEY(NAME, FIELD)                                                         \
  ConfigKey {                                                                              \
    NAME, "integer", [](TrainConfig& c, const Node& v, Key k) { c.FIELD = V::Int(v, k); }, \
        [](const TrainConfig& c) { return V::FormatInt(c.FIELD); }                         \
  }
#define MNEMO_INT64_KEY(NAME, FIELD)                                                         \
  ConfigKey {                                                                                \
    NAME, "integer", [](TrainConfig& c, const Node& v, Key k) { c.FIELD = V::Int64(v, k); }, \
        [](const TrainConfig& c) { return V::FormatInt(c.FIELD); }                           \
  }
#define MNEMO_BOOL_KEY(NAME, FIELD)                                                              \
  ConfigKey {                                                                                    \
    NAME, "true | false", [](TrainConfig& c, const Node& v, Key k) { c.FIELD = V::Bool(v, k); }, \
        [](const TrainConfig& c) { return V::FormatBool(c.FIELD); }                              \
  }

// "auto" (or null) → unset, else true | false.
std::optional<bool> AutoBool(const Node& v, Key k) {
  if (v.IsNull() || (v.IsScalar() && v.Scalar() == "auto")) return std::nullopt;
  return V::Bool(v, k);
}
std::string FormatAutoBool(const std::optional<bool>& b) {
  return b ? V::FormatBool(*b) : std::string("auto");
}

std::vector<ConfigKey> BuildKeyTable() {
  std::vector<ConfigKey> keys = {
      // ---- the run and the loop
      ConfigKey{"train.algo", "td3 | ddpg | ppo | mappo",
                [](TrainConfig& c, const Node& v, Key k) {
                  c.algo = ParseAlgo(V::Scalar(v, k, "an algorithm name"), k);
                },
                [](const TrainConfig& c) { return V::FormatString(ToString(c.algo)); }},
      ConfigKey{"train.env_id", "a registered env id",
                [](TrainConfig& c, const Node& v, Key k) { c.env_id = V::String(v, k); },
                [](const TrainConfig& c) { return V::FormatString(c.env_id); }},
      MNEMO_INT64_KEY("train.total_steps", total_steps),
      ConfigKey{"train.seed", "integer >= 0",
                [](TrainConfig& c, const Node& v, Key k) { c.seed = V::Uint64(v, k); },
                [](const TrainConfig& c) { return V::FormatUint(c.seed); }},
      MNEMO_BOOL_KEY("train.mnemo", use_mnemo),
      MNEMO_INT64_KEY("train.eval_every", eval_every),
      MNEMO_INT_KEY("train.eval_episodes", eval_episodes),
      ConfigKey{"train.eval_seed", "integer >= 0 (default seed + 10007)",
                [](TrainConfig& c, const Node& v, Key k) { c.eval_seed = V::Uint64(v, k); },
                [](const TrainConfig& c) { return V::FormatUint(c.EvalSeed()); }},
      MNEMO_INT64_KEY("train.log_every", log_every),
      MNEMO_INT64_KEY("train.checkpoint_every", checkpoint_every),
      MNEMO_INT_KEY("train.checkpoint_keep", checkpoint_keep),
      MNEMO_BOOL_KEY("train.checkpoint_replay", checkpoint_replay),
      // ---- the on-policy loop only (IsOnPolicyLoopKey)
      MNEMO_INT_KEY("train.num_threads", num_threads),
      ConfigKey{
          "train.normalize_observation", "auto | true | false",
          [](TrainConfig& c, const Node& v, Key k) { c.normalize_observation = AutoBool(v, k); },
          [](const TrainConfig& c) { return FormatAutoBool(c.normalize_observation); }},
      ConfigKey{"train.normalize_reward", "auto | true | false",
                [](TrainConfig& c, const Node& v, Key k) { c.normalize_reward = AutoBool(v, k); },
                [](const TrainConfig& c) { return FormatAutoBool(c.normalize_reward); }},
      MNEMO_NUMBER_KEY("train.clip_observation", clip_observation),
      MNEMO_NUMBER_KEY("train.clip_reward", clip_reward),
      // ---- TD3 (agents/td3/td3.h)
      ConfigKey{"td3.preset", "cleanrl | paper | rltools_pendulum",
                [](TrainConfig& c, const Node& v, Key k) {
                  const std::string name = V::Scalar(v, k, "a preset name");
                  c.td3 = Td3Base(name, k);
                  c.td3_preset = name;
                },
                [](const TrainConfig& c) { return V::FormatString(c.td3_preset); }},
      MNEMO_AGENT_KEYS(td3),
      MNEMO_NUMBER_KEY("td3.policy_noise", td3.policy_noise),
      MNEMO_NUMBER_KEY("td3.noise_clip", td3.noise_clip),
      MNEMO_INT_KEY("td3.policy_frequency", td3.policy_frequency),
      MNEMO_NUMBER_KEY("td3.exploration_noise", td3.exploration_noise),
      MNEMO_INT_KEY("td3.batch_size", td3.batch_size),
      MNEMO_INT64_KEY("td3.buffer_size", td3.buffer_size),
      MNEMO_INT64_KEY("td3.learning_starts", td3.learning_starts),
      // ---- DDPG (agents/ddpg/ddpg.h)
      ConfigKey{"ddpg.preset", "cleanrl | paper",
                [](TrainConfig& c, const Node& v, Key k) {
                  const std::string name = V::Scalar(v, k, "a preset name");
                  c.ddpg = DdpgBase(name, k);
                  c.ddpg_preset = name;
                },
                [](const TrainConfig& c) { return V::FormatString(c.ddpg_preset); }},
      MNEMO_AGENT_KEYS(ddpg),
      MNEMO_INT_KEY("ddpg.policy_frequency", ddpg.policy_frequency),
      MNEMO_NUMBER_KEY("ddpg.exploration_noise", ddpg.exploration_noise),
      MNEMO_NUMBER_KEY("ddpg.exploration_noise_final", ddpg.exploration_noise_final),
      MNEMO_INT_KEY("ddpg.batch_size", ddpg.batch_size),
      MNEMO_INT64_KEY("ddpg.buffer_size", ddpg.buffer_size),
      MNEMO_INT64_KEY("ddpg.learning_starts", ddpg.learning_starts),
  };
  for (ConfigKey& k : MnemoConfigKeys()) keys.push_back(std::move(k));
  for (ConfigKey& k : PpoConfigKeys()) keys.push_back(std::move(k));
  for (ConfigKey& k : MappoConfigKeys()) keys.push_back(std::move(k));
  for (ConfigKey& k : MnemoPiConfigKeys()) keys.push_back(std::move(k));
  return keys;
}

#undef MNEMO_AGENT_KEYS
#undef MNEMO_NUMBER_KEY
#undef MNEMO_INT_KEY
#undef MNEMO_INT64_KEY
#undef MNEMO_BOOL_KEY

const ConfigKey* FindKey(const std::string& name) {
  for (const ConfigKey& k : ConfigKeys())
    if (k.name == name) return &k;
  return nullptr;
}

std::vector<std::string> KeyNames() {
  std::vector<std::string> names;
  for (const ConfigKey& k : ConfigKeys()) names.push_back(k.name);
  return names;
}

// Every known key that starts with "<prefix>.": non-empty iff `prefix` names a section.
std::vector<std::string> KeysUnder(const std::string& prefix) {
  std::vector<std::string> out;
  for (const ConfigKey& k : ConfigKeys())
    if (k.name.size() > prefix.size() && k.name.compare(0, prefix.size(), prefix) == 0 &&
        k.name[prefix.size()] == '.')
      out.push_back(k.name);
  return out;
}

std::string SectionOf(const std::string& key) {
  return key.substr(0, key.find('.'));
}

std::string LastComponent(const std::string& key) {
  const std::size_t dot = key.rfind('.');
  return dot == std::string::npos ? key : key.substr(dot + 1);
}

// "did you mean ...?" for an unknown key: keys with the same last component first (a key put in
// the wrong section), else the nearest by edit distance if it is near enough.
std::string Suggestion(const std::string& key) {
  std::vector<std::string> same_leaf, same_section;
  for (const ConfigKey& k : ConfigKeys()) {
    if (LastComponent(k.name) != LastComponent(key)) continue;
    same_leaf.push_back(k.name);
    if (SectionOf(k.name) == SectionOf(key)) same_section.push_back(k.name);
  }
  const std::vector<std::string>& pick = same_section.empty() ? same_leaf : same_section;
  if (!pick.empty() && pick.size() <= 4) {
    std::string s = "; did you mean ";
    for (std::size_t i = 0; i < pick.size(); ++i)
      s += (i == 0 ? "" : i + 1 == pick.size() ? " or " : ", ") + pick[i];
    return s + "?";
  }
  const std::vector<std::string> closest = ClosestNames(key, KeyNames(), 1);
  if (!closest.empty()) return "; did you mean " + closest[0] + "?";
  return "; the sections are train, td3, ddpg, mnemo, ppo, mappo and mnemo_pi";
}

[[noreturn]] void ThrowAt(const std::string& origin, const std::string& message) {
  throw InvalidArgument(origin.empty() ? message : origin + ": " + message);
}

std::string LineOrigin(const std::string& source, const Node& node) {
  const YAML::Mark mark = node.Mark();
  if (mark.line < 0) return source;
  return source + ":" + std::to_string(mark.line + 1);
}

void Flatten(const Node& node,
             const std::string& prefix,
             const std::string& source,
             std::vector<ConfigAssignment>& out) {
  if (!prefix.empty() && FindKey(prefix) != nullptr) {
    out.push_back({prefix, node, LineOrigin(source, node)});
    return;
  }
  if (node.IsMap()) {
    for (auto it = node.begin(); it != node.end(); ++it) {
      if (!it->first.IsScalar())
        ThrowAt(LineOrigin(source, it->first), "a key must be a plain name");
      const std::string name = it->first.Scalar();
      const std::string key = prefix.empty() ? name : prefix + "." + name;
      if (key == "run" || key.rfind("run.", 0) == 0) continue;  // informational (config.h)
      if (FindKey(key) == nullptr && !node[name].IsMap() && KeysUnder(key).empty())
        ThrowAt(LineOrigin(source, it->first), key + ": unknown key" + Suggestion(key));
      Flatten(it->second, key, source, out);
    }
    return;
  }
  if (prefix.empty()) {
    if (node.IsNull() || !node.IsDefined()) return;  // an empty document
    ThrowAt(LineOrigin(source, node), "a config is a map of keys (got " + V::Describe(node) + ")");
  }
  const std::vector<std::string> under = KeysUnder(prefix);
  if (!under.empty()) {
    std::string list;
    for (const std::string& k : under) list += (list.empty() ? "" : ", ") + k;
    ThrowAt(LineOrigin(source, node), prefix + ": is a section, not a key (got " +
                                          V::Describe(node) + "); its keys: " + list);
  }
  ThrowAt(LineOrigin(source, node), prefix + ": unknown key" + Suggestion(prefix));
}

// The origin recorded for the longest key that prefixes the message ("td3.gamma: ...",
// "td3.actor_hidden[1]: ...").
std::string OriginOfMessage(const TrainConfig& config, const std::string& message) {
  std::string best_key, best_origin;
  for (const auto& [key, origin] : config.origins) {
    if (message.size() > key.size() && message.compare(0, key.size(), key) == 0 &&
        (message[key.size()] == ':' || message[key.size()] == '[') &&
        key.size() > best_key.size()) {
      best_key = key;
      best_origin = origin;
    }
  }
  return best_origin;
}

void RequireAtLeast(std::int64_t value, std::int64_t lo, const std::string& key) {
  if (value < lo)
    ThrowInvalid(key, "must be >= " + std::to_string(lo) + " (got " + std::to_string(value) + ")");
}

// MAPPO's task: a multi-agent id whose agents share one observation and one Discrete action space
// (one shared actor), and a batch the mini-batches divide.
void ValidateMultiAgentEnv(const TrainConfig& c) {
  const std::vector<std::string> ids = envs::MultiAgentIds();
  if (!envs::IsMultiAgentId(c.env_id)) {
    std::string list;
    for (const std::string& id : ids) list += (list.empty() ? "" : ", ") + id;
    ThrowInvalid("train.env_id", "mappo trains the multi-agent tasks (" + list +
                                     "); not a multi-agent task (got " + c.env_id + ")");
  }
  const std::unique_ptr<envs::MultiAgentEnv> env = envs::MakeMultiAgent(c.env_id);
  for (int i = 0; i < env->num_agents(); ++i) {
    if (!env->action_space(i).is_discrete())
      ThrowInvalid("train.env_id", "mappo needs Discrete actions; agent " + std::to_string(i) +
                                       " of " + c.env_id + " has " +
                                       env->action_space(i).ToString() + " (got " + c.env_id + ")");
    if (env->observation_space(i).dim() != env->observation_space(0).dim() ||
        env->action_space(i).n() != env->action_space(0).n())
      ThrowInvalid("train.env_id",
                   "mappo's shared actor needs every agent to have the same "
                   "observation and action spaces (got " +
                       c.env_id + ")");
  }
  c.mappo.ValidateBatching(env->num_agents());
}

void ValidateEnv(const TrainConfig& c) {
  if (c.env_id.empty()) ThrowInvalid("train.env_id", "required (mnemo train --env ID)");
  if (c.algo == Algo::kMappo) {
    ValidateMultiAgentEnv(c);
    return;
  }
  if (envs::IsMultiAgentId(c.env_id))
    ThrowInvalid("train.env_id", c.env_id + " is a multi-agent task: train it with --algo mappo (" +
                                     std::string(ToString(c.algo)) +
                                     " trains single-agent tasks; got " + c.env_id + ")");
  std::vector<std::string> ids;
  for (const envs::EnvSpec& spec : envs::RegisteredEnvs()) ids.push_back(spec.id);
  if (std::find(ids.begin(), ids.end(), c.env_id) == ids.end()) {
    std::string close;
    for (const std::string& id : ClosestNames(c.env_id, ids, 3))
      close += (close.empty() ? "" : ", ") + id;
    ThrowInvalid("train.env_id", "unknown env id (got " + c.env_id + ")" +
                                     (close.empty() ? "" : "; closest registered ids: " + close));
  }
  const std::unique_ptr<envs::Env> env = envs::MakeUnlimited(c.env_id);
  if (!c.on_policy() && env->action_space().is_discrete())
    ThrowInvalid("train.env_id", std::string(ToString(c.algo)) +
                                     " needs a continuous (Box) action space; " + c.env_id +
                                     " has " + env->action_space().ToString() + " (got " +
                                     c.env_id + ")");
  if (env->observation_space().is_discrete())
    ThrowInvalid("train.env_id", "needs a Box observation space; " + c.env_id + " has " +
                                     env->observation_space().ToString() + " (got " + c.env_id +
                                     ")");
  // The conv torso reads a 10×10×C grid: refused here, with the config, not when PPO is built.
  if (c.algo == Algo::kPpo && c.ppo.network == PpoNetwork::kMinAtarConv)
    MinAtarConvShape(env->observation_space().dim(), "ppo.network");
}

// Warm-up and batch against the run (the algorithm's own Validate checks each field alone).
void ValidateAgainstRun(const std::string& section,
                        std::int64_t learning_starts,
                        int batch_size,
                        std::int64_t buffer_size,
                        std::int64_t total_steps) {
  if (learning_starts >= total_steps)
    ThrowInvalid(section + ".learning_starts",
                 "must be below train.total_steps = " + std::to_string(total_steps) +
                     ", or the run never updates (got " + std::to_string(learning_starts) + ")");
  if (batch_size > buffer_size)
    ThrowInvalid(section + ".batch_size", "must not exceed " + section +
                                              ".buffer_size = " + std::to_string(buffer_size) +
                                              " (got " + std::to_string(batch_size) + ")");
}

void ValidateFields(const TrainConfig& c) {
  RequireAtLeast(c.total_steps, 1, "train.total_steps");
  RequireAtLeast(c.eval_every, 0, "train.eval_every");
  RequireAtLeast(c.eval_episodes, 1, "train.eval_episodes");
  RequireAtLeast(c.log_every, 1, "train.log_every");
  RequireAtLeast(c.checkpoint_every, 0, "train.checkpoint_every");
  RequireAtLeast(c.checkpoint_keep, 1, "train.checkpoint_keep");
  c.td3.Validate("td3");
  c.ddpg.Validate("ddpg");
  c.mnemo.Validate("mnemo");
  c.ppo.Validate("ppo");
  c.mnemo_pi.Validate("mnemo_pi");
  c.mappo.Validate("mappo");
  RequireAtLeast(c.num_threads, 1, "train.num_threads");
  if (!(c.clip_observation > 0.0))
    ThrowInvalid("train.clip_observation",
                 "must be > 0 (got " + V::FormatNumber(c.clip_observation) + ")");
  if (!(c.clip_reward > 0.0))
    ThrowInvalid("train.clip_reward", "must be > 0 (got " + V::FormatNumber(c.clip_reward) + ")");
  if (c.algo == Algo::kMappo) {
    const std::int64_t iteration = std::int64_t{c.mappo.episode_length} * c.mappo.n_rollout_threads;
    if (c.total_steps < iteration)
      ThrowInvalid("train.total_steps",
                   "must be at least one MAPPO iteration, mappo.episode_length × "
                   "mappo.n_rollout_threads = " +
                       std::to_string(iteration) + " env steps (got " +
                       std::to_string(c.total_steps) + ")");
  } else if (c.algo == Algo::kPpo) {
    if (c.total_steps < c.ppo.batch_size())
      ThrowInvalid("train.total_steps",
                   "must be at least one PPO iteration, ppo.num_envs × ppo.num_steps = " +
                       std::to_string(c.ppo.batch_size()) + " (got " +
                       std::to_string(c.total_steps) + ")");
  } else if (c.algo == Algo::kTd3)
    ValidateAgainstRun("td3", c.td3.learning_starts, c.td3.batch_size, c.td3.buffer_size,
                       c.total_steps);
  else
    ValidateAgainstRun("ddpg", c.ddpg.learning_starts, c.ddpg.batch_size, c.ddpg.buffer_size,
                       c.total_steps);
  ValidateEnv(c);
}

// <exe dir>/MNEMO_PRESETS_FROM_BIN, if that directory exists (as envs/mujoco finds its assets).
std::string InstalledPresetsDir() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return "";
  const fs::path dir = (exe.parent_path() / MNEMO_PRESETS_FROM_BIN).lexically_normal();
  return fs::is_directory(dir, ec) ? dir.string() : "";
}

Node LoadYamlFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InvalidArgument(path.string() + ": no such file");
  try {
    return YAML::LoadFile(path.string());
  } catch (const YAML::ParserException& e) {
    throw InvalidArgument(path.string() + ":" + std::to_string(e.mark.line + 1) + ":" +
                          std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg);
  } catch (const YAML::BadFile&) {
    throw InvalidArgument(path.string() + ": cannot read the file");
  }
}

}  // namespace

// ---- Algo --------------------------------------------------------------------------------------

const char* ToString(Algo algo) {
  switch (algo) {
    case Algo::kDdpg:
      return "ddpg";
    case Algo::kTd3:
      return "td3";
    case Algo::kPpo:
      return "ppo";
    case Algo::kMappo:
      return "mappo";
  }
  return "td3";
}

bool IsOnPolicyLoopKey(const std::string& name) {
  return name == "train.num_threads" || name == "train.normalize_observation" ||
         name == "train.normalize_reward" || name == "train.clip_observation" ||
         name == "train.clip_reward";
}

Algo ParseAlgo(std::string_view name, std::string_view field) {
  if (name == "td3") return Algo::kTd3;
  if (name == "ddpg") return Algo::kDdpg;
  if (name == "ppo") return Algo::kPpo;
  if (name == "mappo") return Algo::kMappo;
  ThrowInvalid(
      field, "unknown algorithm, expected td3, ddpg, ppo or mappo (got " + std::string(name) + ")");
}

// ---- The key table -----------------------------------------------------------------------------

const std::vector<ConfigKey>& ConfigKeys() {
  static const std::vector<ConfigKey> keys = BuildKeyTable();
  return keys;
}

std::vector<std::string> ClosestNames(std::string_view name,
                                      const std::vector<std::string>& known,
                                      std::size_t count) {
  // Levenshtein distance, case-insensitive; only names within max(2, |name| / 3) edits qualify.
  auto lower = [](char ch) { return (ch >= 'A' && ch <= 'Z') ? static_cast<char>(ch + 32) : ch; };
  auto distance = [&](std::string_view a, std::string_view b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
      std::size_t diag = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= b.size(); ++j) {
        const std::size_t up = row[j];
        row[j] =
            std::min({row[j] + 1, row[j - 1] + 1, diag + (lower(a[i - 1]) != lower(b[j - 1]))});
        diag = up;
      }
    }
    return row[b.size()];
  };
  const std::size_t limit = std::max<std::size_t>(2, name.size() / 3);
  std::vector<std::pair<std::size_t, std::string>> scored;
  for (const std::string& k : known)
    if (const std::size_t d = distance(name, k); d <= limit) scored.emplace_back(d, k);
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::string> out;
  for (std::size_t i = 0; i < scored.size() && i < count; ++i) out.push_back(scored[i].second);
  return out;
}

// ---- Loading -----------------------------------------------------------------------------------

std::vector<ConfigAssignment> FlattenYaml(const YAML::Node& node, const std::string& source) {
  std::vector<ConfigAssignment> out;
  Flatten(node, "", source, out);
  return out;
}

void ApplyAssignments(TrainConfig& config, const std::vector<ConfigAssignment>& assignments) {
  auto apply = [&](const ConfigAssignment& a) {
    const ConfigKey* key = FindKey(a.key);
    if (key == nullptr) ThrowAt(a.origin, a.key + ": unknown key" + Suggestion(a.key));
    try {
      key->set(config, a.value, a.key);
    } catch (const InvalidArgument& e) {
      ThrowAt(a.origin, e.what());
    }
    config.origins[a.key] = a.origin;
  };
  // base keys first: the last assignment of each wins (config.h, precedence 1)
  for (const char* base : kBaseKeys) {
    const ConfigAssignment* last = nullptr;
    for (const ConfigAssignment& a : assignments)
      if (a.key == base) last = &a;
    if (last != nullptr) apply(*last);
  }
  for (const ConfigAssignment& a : assignments)
    if (!IsBaseKey(a.key)) apply(a);
}

void LoadYamlInto(TrainConfig& config, const YAML::Node& node, const std::string& source) {
  ApplyAssignments(config, FlattenYaml(node, source));
}

void LoadYamlFileInto(TrainConfig& config, const std::filesystem::path& path) {
  LoadYamlInto(config, LoadYamlFile(path), path.string());
}

namespace {
ConfigAssignment ParseSet(std::string_view assignment) {
  const std::size_t eq = assignment.find('=');
  if (eq == std::string_view::npos || eq == 0)
    throw InvalidArgument("--set: expected key=value (got " + std::string(assignment) + ")");
  std::string key(assignment.substr(0, eq));
  const std::string text(assignment.substr(eq + 1));
  if (FindKey(key) == nullptr) {
    if (const std::vector<std::string> under = KeysUnder(key); !under.empty())
      throw InvalidArgument("--set: " + key + ": is a section, not a key; e.g. " + under[0]);
    throw InvalidArgument("--set: " + key + ": unknown key" + Suggestion(key));
  }
  Node value;
  try {
    value = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InvalidArgument("--set: " + key + ": not a valid YAML value: " + e.msg + " (got " + text +
                          ")");
  }
  return {key, value, "--set"};
}
}  // namespace

void ApplySet(TrainConfig& config, std::string_view assignment) {
  ApplyAssignments(config, {ParseSet(assignment)});
}

// ---- Dumping -----------------------------------------------------------------------------------

std::string ToYaml(const TrainConfig& config,
                   YamlSections sections,
                   const std::vector<std::pair<std::string, std::string>>& run_info) {
  std::string out;
  if (!run_info.empty()) {
    out += "run:\n";
    for (const auto& [k, v] : run_info) out += "  " + k + ": " + V::FormatString(v) + "\n";
  }
  const std::vector<std::string> inactive = InactiveSections(config.algo);
  std::vector<std::string> open;  // the map headers written so far, outermost first
  for (const ConfigKey& key : ConfigKeys()) {
    if (sections == YamlSections::kActive &&
        (Contains(inactive, SectionOf(key.name)) ||
         (!config.on_policy() && IsOnPolicyLoopKey(key.name)) ||
         (config.algo == Algo::kMappo && IsOnPolicyLoopKey(key.name) &&
          key.name != "train.num_threads")))  // MAPPO normalises nothing but value targets
      continue;
    std::vector<std::string> parts;
    for (std::size_t start = 0;;) {
      const std::size_t dot = key.name.find('.', start);
      parts.push_back(key.name.substr(start, dot - start));
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    // keep the common prefix of headers, open the rest (the table lists each section's keys
    // contiguously, so every header is written once)
    std::size_t common = 0;
    while (common < open.size() && common + 1 < parts.size() && open[common] == parts[common])
      ++common;
    open.resize(common);
    for (std::size_t d = common; d + 1 < parts.size(); ++d) {
      out += std::string(2 * d, ' ') + parts[d] + ":\n";
      open.push_back(parts[d]);
    }
    out += std::string(2 * (parts.size() - 1), ' ') + parts.back() + ": " + key.get(config) + "\n";
  }
  return out;
}

// ---- Validation --------------------------------------------------------------------------------

void TrainConfig::Validate() const {
  try {
    ValidateFields(*this);
  } catch (const InvalidArgument& e) {
    const std::string message = e.what();
    const std::string origin = OriginOfMessage(*this, message);
    if (origin.empty()) throw;
    ThrowAt(origin, message);
  }
}

// ---- Presets -----------------------------------------------------------------------------------

std::filesystem::path PresetsDir() {
  if (const char* dir = std::getenv("MNEMO_PRESETS_DIR"); dir != nullptr && *dir != '\0')
    return dir;
  static const std::string installed = InstalledPresetsDir();
  if (!installed.empty()) return installed;
  return MNEMO_PRESETS_SOURCE_DIR;
}

std::string PresetsDirSource() {
  if (const char* dir = std::getenv("MNEMO_PRESETS_DIR"); dir != nullptr && *dir != '\0')
    return "$MNEMO_PRESETS_DIR";
  static const bool installed = !InstalledPresetsDir().empty();
  return installed ? "the installation" : "the source tree";
}

std::filesystem::path PresetFile(Algo algo, const std::filesystem::path& dir) {
  return dir / (std::string(ToString(algo)) + ".yaml");
}

std::vector<PresetEntry> LoadPresetFile(Algo algo, const std::filesystem::path& path) {
  const Node root = LoadYamlFile(path);
  const std::string file = path.string();
  if (!root.IsMap()) ThrowAt(file, "a preset file is a map from entry names to entries");
  const std::vector<std::string> other = InactiveSections(algo);
  std::vector<PresetEntry> entries;
  for (auto it = root.begin(); it != root.end(); ++it) {
    PresetEntry entry;
    entry.name = it->first.Scalar();
    entry.file = file;
    entry.line = it->first.Mark().line + 1;
    const std::string where = file + ":" + std::to_string(entry.line) + " (" + entry.name + ")";
    const Node body = it->second;
    if (!body.IsMap()) ThrowAt(where, "an entry is a map of keys and a provenance");
    Node keys(YAML::NodeType::Map);
    for (auto kv = body.begin(); kv != body.end(); ++kv) {
      if (kv->first.Scalar() == "provenance") {
        if (!kv->second.IsScalar() || kv->second.Scalar().empty())
          ThrowAt(where, "provenance: must be a non-empty string");
        entry.provenance = kv->second.Scalar();
      } else {
        keys[kv->first.Scalar()] = kv->second;
      }
    }
    if (entry.provenance.empty())
      ThrowAt(where, "provenance: missing (every entry says where its values come from)");
    Flatten(keys, "", file, entry.assignments);
    for (ConfigAssignment& a : entry.assignments) {
      a.origin += " (" + entry.name + ")";
      if (Contains(other, SectionOf(a.key)))
        ThrowAt(a.origin, a.key + ": a " + std::string(ToString(algo)) + " preset cannot set the " +
                              SectionOf(a.key) + " section");
    }
    entries.push_back(std::move(entry));
  }
  return entries;
}

// ---- Resolution --------------------------------------------------------------------------------

TrainConfig ResolveTrainConfig(const TrainConfigRequest& request) {
  // the layers above the preset, parsed first: they may name the algorithm and the env
  std::vector<ConfigAssignment> files, sets, flags;
  for (const std::filesystem::path& path : request.config_files) {
    const std::vector<ConfigAssignment> a = FlattenYaml(LoadYamlFile(path), path.string());
    files.insert(files.end(), a.begin(), a.end());
  }
  for (const std::string& s : request.sets) sets.push_back(ParseSet(s));
  auto flag = [&](const char* key, const std::string& text, const char* origin) {
    flags.push_back({key, Node(text), origin});
  };
  if (request.algo) flag("train.algo", ToString(*request.algo), "--algo");
  if (request.env_id) flag("train.env_id", *request.env_id, "--env");
  if (request.total_steps)
    flag("train.total_steps", std::to_string(*request.total_steps), "--steps");
  if (request.seed) flag("train.seed", std::to_string(*request.seed), "--seed");
  if (request.use_mnemo) flag("train.mnemo", *request.use_mnemo ? "true" : "false", "--mnemo");

  // the algorithm and the env: the highest layer that names them
  TrainConfig peek;
  for (const auto* layer : {&files, &sets, &flags})
    for (const ConfigAssignment& a : *layer)
      if (a.key == "train.algo" || a.key == "train.env_id") ApplyAssignments(peek, {a});

  std::vector<ConfigAssignment> all;
  TrainConfig config;
  config.algo = peek.algo;
  const std::filesystem::path dir =
      request.presets_dir.empty() ? PresetsDir() : request.presets_dir;
  const std::filesystem::path preset_file = PresetFile(peek.algo, dir);
  if (request.preset == "none") {
    config.preset_source = "none (--preset none): the algorithm's base options";
  } else {
    const std::string wanted = request.preset.empty() ? peek.env_id : request.preset;
    const std::vector<PresetEntry> entries = LoadPresetFile(peek.algo, preset_file);
    const auto it = std::find_if(entries.begin(), entries.end(),
                                 [&](const PresetEntry& e) { return e.name == wanted; });
    if (it == entries.end()) {
      if (!request.preset.empty()) {
        std::string names;
        for (const PresetEntry& e : entries) names += (names.empty() ? "" : ", ") + e.name;
        throw InvalidArgument("--preset: no entry " + request.preset + " in " +
                              preset_file.string() + " (entries: " + names + ")");
      }
      config.preset_source = "none: " + preset_file.string() + " has no entry for " +
                             (wanted.empty() ? std::string("an empty env id") : wanted) +
                             "; the algorithm's base options";
    } else {
      // a named preset made for one env must not be applied to another
      for (const ConfigAssignment& a : it->assignments)
        if (a.key == "train.env_id" && !peek.env_id.empty() && V::Describe(a.value) != peek.env_id)
          throw InvalidArgument("--preset: " + it->name + " is for " + V::Describe(a.value) +
                                " (got --env " + peek.env_id + ")");
      all = it->assignments;
      config.preset_source = preset_file.string() + ": " + it->name + " (" + it->provenance + ")";
    }
  }
  for (const auto* layer : {&files, &sets, &flags})
    all.insert(all.end(), layer->begin(), layer->end());
  ApplyAssignments(config, all);
  config.Validate();
  return config;
}

}  // namespace mnemo::agents
