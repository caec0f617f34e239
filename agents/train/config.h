// The configuration of one training run (`mnemo train`): the algorithm and its options, Mnemo-G's
// options, and the loop's settings, addressed by dotted keys that mirror the structs
// (`td3.gamma`, `td3.actor_optimizer.learning_rate`, `mnemo.retrieval.weighting`,
// `train.total_steps`). One table of keys (ConfigKeys()) serves the YAML loader, `--set`, the
// resolved dump (ToYaml) and the unknown-key error, so the four cannot drift apart. PPO's
// sections are ppo.* (agents/train/ppo_config_keys.h) and the on-policy train.* keys below.
//
// Where a value comes from, lowest to highest precedence:
//   1. the algorithm's base options: `td3.preset` / `ddpg.preset` (cleanrl, the default: CleanRL's
//      Args; paper: PaperDefaults(); td3 also rltools_pendulum) and `mnemo.preset` (default,
//      literal_alg2). A base key selects the struct every other key of its section modifies, so it
//      is applied first whichever layer names it (the highest layer that names it wins);
//   2. the task preset: the entry for the env id in presets/<algo>.yaml (or --preset NAME);
//   3. the --config files, in order;
//   4. the --set key=value arguments, in order;
//   5. the command's own flags (--env, --steps, --seed, --mnemo).
// Keys under `run.` are informational (ToYaml writes the project version, git revision, machine
// and preset provenance there) and are ignored on load, so a run's config.yaml can be fed back.
//
// Errors are InvalidArgument naming where the value came from, the key and the value:
//   "run.yaml:12: td3.gamma: must be in [0, 1] (got 1.5)"     (a --config file, 1-based line)
//   "--set: td3.gamma: not a number (got abc)"                 (a --set argument)
//   "presets/td3.yaml:40 (Pendulum-v1): td3.tau: ..."          (a preset entry)
//   "run.yaml:3: td3.gama: unknown key; did you mean td3.gamma?"
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "agents/ddpg/ddpg.h"
#include "agents/mappo/mappo.h"
#include "agents/mnemo/mnemo_g.h"
#include "agents/mnemo/mnemo_pi.h"
#include "agents/ppo/ppo.h"
#include "agents/td3/td3.h"

namespace mnemo::agents {

enum class Algo { kDdpg, kTd3, kPpo, kMappo };
const char* ToString(Algo algo);  // "ddpg", "td3", "ppo", "mappo"
Algo ParseAlgo(std::string_view name, std::string_view field = "train.algo");

struct TrainConfig {
  Algo algo = Algo::kTd3;  // train.algo
  // train.env_id, required; a registered id with a Box action space (PPO: Box or Discrete)
  std::string env_id;
  // train.total_steps, env steps, > 0. Default 10^6: CleanRL's total_timesteps.
  std::int64_t total_steps = 1'000'000;
  std::uint64_t seed = 0;  // train.seed. Default 0: ours (CleanRL uses 1; the paper 123, 321, 666)
  bool use_mnemo = false;  // train.mnemo: Mnemo-G in the actor update (PPO: Mnemo-π)

  std::string td3_preset = "cleanrl";  // td3.preset: the base of td3.*
  TD3Options td3 = TD3Options::CleanRLDefaults();
  std::string ddpg_preset = "cleanrl";  // ddpg.preset: the base of ddpg.*
  DDPGOptions ddpg = DDPGOptions::CleanRLDefaults();
  std::string mnemo_preset = "default";  // mnemo.preset: default | literal_alg2
  MnemoGOptions mnemo = MnemoGOptions::Default();
  // ppo.preset: the base of ppo.* (cleanrl, cleanrl_discrete, paper, rltools_pendulum;
  // agents/train/ppo_config_keys.h). PPOOptions::total_timesteps follows train.total_steps.
  std::string ppo_preset = "cleanrl";
  PPOOptions ppo = PPOOptions::CleanRLContinuous();
  // mnemo_pi.preset (default | literal_eq17 | literal_alg3) and Mnemo-π's options, read when
  // train.mnemo is set for PPO (agents/train/mnemo_pi_config_keys.h).
  std::string mnemo_pi_preset = "default";
  MnemoPiOptions mnemo_pi = MnemoPiOptions::Default();
  // mappo.preset (spread) and MAPPO's options (agents/train/mappo_config_keys.h), for the
  // multi-agent tasks (envs/mpe/multi_agent_registry.h); Mnemo-π with train.mnemo reads mnemo_pi.*.
  std::string mappo_preset = "spread";
  MAPPOOptions mappo = MAPPOOptions::Spread();

  // The loop. train.eval_every: env steps between deterministic evaluations, >= 0 (0: only at
  // the end). Default 5,000 with 10 episodes: the TD3 paper's protocol (Fujimoto et al. 2018 §6).
  std::int64_t eval_every = 5'000;
  int eval_episodes = 10;  // train.eval_episodes, >= 1
  // train.eval_seed: the first evaluation episode's seed (episode e uses eval_seed + e). Default
  // seed + 10007: ours (a prime offset, so evaluation episodes are not the training episodes).
  std::optional<std::uint64_t> eval_seed;
  std::int64_t log_every = 1'000;  // train.log_every, env steps, >= 1. Default: ours
  // train.checkpoint_every, env steps, >= 0 (0: only the final checkpoint). Default 100,000: ours.
  std::int64_t checkpoint_every = 100'000;
  // train.checkpoint_keep, >= 1: checkpoints kept. Default 2: ours (the newest and one fallback).
  int checkpoint_keep = 2;
  // train.checkpoint_replay: store the replay buffer in checkpoints (exact resume; large files).
  bool checkpoint_replay = true;

  // The on-policy loop only (PPO; agents/train/on_policy_trainer.h), not written for DDPG/TD3.
  // train.num_threads, >= 1: the vector env's threads (results identical for any count; MAPPO's
  // MultiAgentVectorEnv too).
  int num_threads = 1;
  // train.normalize_observation / train.normalize_reward: unset ("auto") = on for a Box action
  // space, off for a discrete one (CleanRL's ppo_continuous_action.py wraps NormalizeObservation
  // and NormalizeReward; its ppo.py for CartPole does not).
  std::optional<bool> normalize_observation;
  std::optional<bool> normalize_reward;
  // train.clip_observation / train.clip_reward, > 0: the normalised values are clipped to
  // [−c, c] (CleanRL's TransformObservation / TransformReward with np.clip(·, −10, 10)).
  double clip_observation = 10.0;
  double clip_reward = 10.0;

  // Where the task preset came from ("<file>: <entry> (<provenance>)"), or why there is none.
  std::string preset_source;
  // key → where its value was last set ("run.yaml:12", "--set", ...); used by Validate's errors.
  std::map<std::string, std::string> origins;

  std::uint64_t EvalSeed() const { return eval_seed ? *eval_seed : seed + 10'007; }
  bool on_policy() const { return algo == Algo::kPpo || algo == Algo::kMappo; }
  // The options of every section (td3.Validate("td3"), ...), the loop fields, warm-up and batch
  // against the run, and the env: registered (else the closest ids are suggested) and with a Box
  // action space (DDPG and TD3 refuse a discrete one). Errors carry the key's origin.
  void Validate() const;
};

// One entry of the key table.
struct ConfigKey {
  std::string name;  // "td3.gamma"
  std::string type;  // what it accepts, for help and errors: "number", "int list", "td3 | ddpg"
  // Parses `value` (a YAML scalar or sequence) into the config; InvalidArgument "<name>: ...".
  void (*set)(TrainConfig&, const YAML::Node& value, const std::string& name);
  // The current value as YAML text that `set` reads back to the same value ("0.98", "[64, 64]").
  std::string (*get)(const TrainConfig&);
};
// Every key, in dump order: train.*, td3.*, ddpg.*, mnemo.*, ppo.*, mnemo_pi.*.
const std::vector<ConfigKey>& ConfigKeys();
// The mnemo.* part of the table (agents/train/mnemo_config_keys.cc).
std::vector<ConfigKey> MnemoConfigKeys();
// True for the train.* keys only the on-policy loop reads (left out of DDPG/TD3 dumps).
bool IsOnPolicyLoopKey(const std::string& name);

// One value to set, with its origin: what the YAML loader, --set and the presets produce.
struct ConfigAssignment {
  std::string key;
  YAML::Node value;
  std::string origin;  // "run.yaml:12", "--set", ...
};
// The assignments of a YAML document (nested maps, or dotted keys, or both; `run.*` skipped).
// Unknown keys throw, naming origin and key and suggesting the closest known key.
std::vector<ConfigAssignment> FlattenYaml(const YAML::Node& node, const std::string& source);
// Applies assignments: base keys (*.preset) first, then the rest in order; records origins.
void ApplyAssignments(TrainConfig& config, const std::vector<ConfigAssignment>& assignments);

// A YAML document into `config` (its base keys first); `source` names it in errors ("run.yaml").
void LoadYamlInto(TrainConfig& config, const YAML::Node& node, const std::string& source);
// Reads and loads a file (syntax errors: "<path>:<line>:<column>: YAML syntax error: ...").
void LoadYamlFileInto(TrainConfig& config, const std::filesystem::path& path);
// "key=value", the value parsed as YAML ("0.98", "[64, 64]", "Pendulum-v1").
void ApplySet(TrainConfig& config, std::string_view assignment);

// The resolved config as YAML, nested by section. kActive writes train.*, the algorithm's own
// section and its memory's (mnemo.* for DDPG/TD3); kAll writes every section. `run_info` goes
// first, under `run:`.
enum class YamlSections { kActive, kAll };
std::string ToYaml(const TrainConfig& config,
                   YamlSections sections = YamlSections::kActive,
                   const std::vector<std::pair<std::string, std::string>>& run_info = {});

// ---- Presets ----------------------------------------------------------------------------------

// $MNEMO_PRESETS_DIR if set and non-empty; else <executable's dir>/../share/mnemo/presets if it
// exists (`cmake --install`); else the source tree's agents/train/presets (compiled in).
std::filesystem::path PresetsDir();
std::string PresetsDirSource();  // "$MNEMO_PRESETS_DIR", "the installation" or "the source tree"
std::filesystem::path PresetFile(Algo algo, const std::filesystem::path& dir = PresetsDir());

struct PresetEntry {
  std::string name;        // an env id ("Pendulum-v1") or a named preset ("rltools-pendulum")
  std::string provenance;  // required in every entry
  std::string file;        // the preset file
  int line = 0;            // 1-based line of the entry
  std::vector<ConfigAssignment> assignments;
};
// Every entry of a preset file, in file order. A missing `provenance`, a key of another
// algorithm's section, or an unknown key throws naming file, line and entry.
std::vector<PresetEntry> LoadPresetFile(Algo algo, const std::filesystem::path& path);

// What `mnemo train` was given.
struct TrainConfigRequest {
  std::optional<Algo> algo;                         // --algo
  std::optional<std::string> env_id;                // --env
  std::optional<bool> use_mnemo;                    // --mnemo
  std::optional<std::int64_t> total_steps;          // --steps
  std::optional<std::uint64_t> seed;                // --seed
  std::vector<std::filesystem::path> config_files;  // --config, in order
  std::vector<std::string> sets;                    // --set key=value, in order
  // --preset: empty = the entry named after the env id, if the file has one; "none" = no preset.
  std::string preset;
  std::filesystem::path presets_dir;  // empty = PresetsDir()
};
// Builds the config in the order of precedence above and validates it.
TrainConfig ResolveTrainConfig(const TrainConfigRequest& request);

// The `count` known names closest to `name` by edit distance (for "did you mean" messages).
std::vector<std::string> ClosestNames(std::string_view name,
                                      const std::vector<std::string>& known,
                                      std::size_t count = 1);

}  // namespace mnemo::agents
