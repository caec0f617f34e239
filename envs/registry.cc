#include "envs/registry.h"

#include <algorithm>
#include <map>

#include "core/errors.h"
#include "envs/builtin_envs.h"
#include "envs/wrappers/time_limit.h"

namespace mnemo::envs {
namespace {

std::map<std::string, EnvSpec>& RegistryTable() {
  return TableFilledOnce<std::map<std::string, EnvSpec>, RegisterBuiltinEnvs>();
}

}  // namespace

bool RegisterEnv(EnvSpec spec) {
  const std::string id = spec.id;
  const bool inserted = RegistryTable().emplace(id, std::move(spec)).second;
  if (!inserted) throw std::logic_error("env id registered twice: " + id);
  return true;
}

std::vector<EnvSpec> RegisteredEnvs() {
  std::vector<EnvSpec> out;
  for (const auto& [id, spec] : RegistryTable()) out.push_back(spec);
  return out;
}

const EnvSpec& FindEnv(const std::string& id) {
  const auto it = RegistryTable().find(id);
  if (it != RegistryTable().end()) return it->second;
  std::string valid;
  for (const auto& [known, spec] : RegistryTable()) valid += (valid.empty() ? "" : ", ") + known;
  ThrowInvalid("env id", "unknown id '" + id + "'; registered ids: " + valid);
}

namespace {

std::unique_ptr<Env> Build(const std::string& id, const Options& options, bool limit) {
  const EnvSpec& spec = FindEnv(id);
  OptionReader reader(options, id);
  int max_steps = spec.max_episode_steps;
  reader.Read("max_episode_steps", &max_steps);
  if (max_steps < 0)
    ThrowInvalid(id + " option max_episode_steps",
                 "must be >= 0, 0 removing the time limit (got " + std::to_string(max_steps) + ")");
  std::unique_ptr<Env> env = spec.factory(reader);
  reader.Finish();
  if (limit && max_steps > 0) env = std::make_unique<TimeLimit>(std::move(env), max_steps);
  return env;
}

}  // namespace

std::unique_ptr<Env> Make(const std::string& id, const Options& options) {
  return Build(id, options, true);
}

std::unique_ptr<Env> MakeUnlimited(const std::string& id, const Options& options) {
  return Build(id, options, false);
}

}  // namespace mnemo::envs
