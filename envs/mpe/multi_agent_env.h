// MultiAgentEnv: a cooperative task of N agents acting together (specs/mpe-mappo.md §A7, §A8), the
// interface the MAPPO runner sees. Not an Env: one step takes one action per agent and returns one
// observation and one reward per agent, and the team ends together.
//   Reset(seed)   → the N first observations. A seed reseeds the task's own generator; without one
//                   the generator continues (the very first reset of an unseeded task uses seed 0).
//   Step(actions) → per-agent observations, per-agent rewards (what agent i is paid: the shared
//                   team reward for a collaborative task), one team `terminated` and one team
//                   `truncated` (done() = either; a horizon is a truncation), info.
//   State()       → the centralised state the MAPPO critic gets (share_obs, §A8).
// Every agent's action is an Eigen::VectorXd as for Env (a Discrete action is a 1-vector holding an
// integer in [0, n)). A wrong count, size or value throws InvalidArgument naming the agent and
// leaves the state untouched.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "envs/env.h"
#include "envs/space.h"

namespace mnemo::envs {

struct MultiAgentStepResult {
  std::vector<Eigen::VectorXd> observations;  // one per agent, in agent order
  Eigen::VectorXd rewards;                    // rewards(i): what agent i receives
  bool terminated = false;                    // the team's task ended
  bool truncated = false;                     // the team hit the horizon
  Info info;                                  // task diagnostics (e.g. individual_reward_<i>)
  bool done() const { return terminated || truncated; }
};

class MultiAgentEnv {
 public:
  virtual ~MultiAgentEnv() = default;

  virtual std::string id() const = 0;
  virtual int num_agents() const = 0;
  virtual const Space& observation_space(int agent) const = 0;
  virtual const Space& action_space(int agent) const = 0;
  virtual const Space& state_space() const = 0;  // the centralised state
  // Steps per episode (the team is done on this step), 0 if none.
  virtual int horizon() const = 0;

  virtual std::vector<Eigen::VectorXd> Reset(std::optional<std::uint64_t> seed = std::nullopt) = 0;
  virtual MultiAgentStepResult Step(const std::vector<Eigen::VectorXd>& actions) = 0;
  virtual Eigen::VectorXd State() const = 0;
};

// Throws InvalidArgument "<env_id> agent <i>: …" unless there is one action per agent and each
// passes ValidateAction against that agent's action space.
void ValidateMultiAgentActions(const MultiAgentEnv& env,
                               const std::vector<Eigen::VectorXd>& actions);

}  // namespace mnemo::envs
