// Scripted controllers for tasks that have one (Gymnasium ships them for LunarLander and
// BipedalWalker to show that an env is right): `mnemo env rollout ID --policy heuristic`.
// A controller may keep state across steps (BipedalWalker's gait phase); Reset() starts an episode.
// The built-in controllers are registered explicitly (envs/builtin_envs.h) before the first lookup;
// RegisterHeuristic adds more.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace mnemo::envs {

class HeuristicController {
 public:
  virtual ~HeuristicController() = default;
  virtual void Reset() {}
  // The action for this observation (a 1-vector holding the index for a Discrete action space).
  virtual Eigen::VectorXd Act(const Eigen::VectorXd& observation) = 0;
};

using HeuristicFactory = std::function<std::unique_ptr<HeuristicController>()>;

bool RegisterHeuristic(const std::string& env_id, HeuristicFactory factory);
bool HasHeuristic(const std::string& env_id);
// Throws InvalidArgument naming the id and listing the ids that have a controller.
std::unique_ptr<HeuristicController> MakeHeuristic(const std::string& env_id);
std::vector<std::string> HeuristicEnvIds();

}  // namespace mnemo::envs
