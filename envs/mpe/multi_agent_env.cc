#include "envs/mpe/multi_agent_env.h"

#include <string>

#include "core/errors.h"

namespace mnemo::envs {

void ValidateMultiAgentActions(const MultiAgentEnv& env,
                               const std::vector<Eigen::VectorXd>& actions) {
  if (static_cast<int>(actions.size()) != env.num_agents())
    ThrowInvalid(env.id() + " actions",
                 "needs one action per agent: " + std::to_string(env.num_agents()) + " (got " +
                     std::to_string(actions.size()) + ")");
  for (int i = 0; i < env.num_agents(); ++i)
    ValidateAction(env.action_space(i), actions[i], env.id() + " agent " + std::to_string(i));
}

}  // namespace mnemo::envs
