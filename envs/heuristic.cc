#include "envs/heuristic.h"

#include <map>
#include <stdexcept>

#include "core/errors.h"
#include "envs/builtin_envs.h"

namespace mnemo::envs {
namespace {

std::map<std::string, HeuristicFactory>& HeuristicTable() {
  return TableFilledOnce<std::map<std::string, HeuristicFactory>, RegisterBuiltinHeuristics>();
}

}  // namespace

bool RegisterHeuristic(const std::string& env_id, HeuristicFactory factory) {
  if (!HeuristicTable().emplace(env_id, std::move(factory)).second)
    throw std::logic_error("heuristic registered twice for " + env_id);
  return true;
}

bool HasHeuristic(const std::string& env_id) {
  return HeuristicTable().count(env_id) > 0;
}

std::unique_ptr<HeuristicController> MakeHeuristic(const std::string& env_id) {
  const auto it = HeuristicTable().find(env_id);
  if (it != HeuristicTable().end()) return it->second();
  std::string valid;
  for (const auto& [id, factory] : HeuristicTable()) valid += (valid.empty() ? "" : ", ") + id;
  ThrowInvalid("policy heuristic", "no heuristic controller for '" + env_id +
                                       "'; available for: " + (valid.empty() ? "(none)" : valid));
}

std::vector<std::string> HeuristicEnvIds() {
  std::vector<std::string> ids;
  for (const auto& [id, factory] : HeuristicTable()) ids.push_back(id);
  return ids;
}

}  // namespace mnemo::envs
