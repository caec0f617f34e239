// The registry of task ids, as gymnasium.make: Make("Hopper-v4", options) builds the task with its
// keyword options and wraps it in a TimeLimit of the id's max_episode_steps (option
// "max_episode_steps" overrides it; 0 means no limit, a negative value is refused). MakeUnlimited
// builds the bare task. Unknown ids and unknown options throw InvalidArgument listing the valid
// ones. The built-in tasks are registered explicitly, once, before the first lookup or registration
// (envs/builtin_envs.h), so every executable that links mnemo::envs sees every id; RegisterEnv adds
// more (a duplicate id throws std::logic_error).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "envs/env.h"
#include "envs/options.h"

namespace mnemo::envs {

struct EnvSpec {
  std::string id;             // e.g. "Hopper-v4"
  int max_episode_steps = 0;  // TimeLimit applied by Make (0 = none)
  std::optional<double> reward_threshold;
  std::string family;  // "mujoco", "box2d", "classic"
  // Builds the bare task; reads its options through the reader (Make calls Finish()).
  std::function<std::unique_ptr<Env>(OptionReader&)> factory;
};

bool RegisterEnv(EnvSpec spec);
// Every registered spec, sorted by id.
std::vector<EnvSpec> RegisteredEnvs();
const EnvSpec& FindEnv(const std::string& id);  // throws InvalidArgument listing the ids

std::unique_ptr<Env> Make(const std::string& id, const Options& options = {});
std::unique_ptr<Env> MakeUnlimited(const std::string& id, const Options& options = {});

}  // namespace mnemo::envs
