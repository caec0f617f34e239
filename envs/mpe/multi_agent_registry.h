// The multi-agent tasks, by id, apart from the single-agent registry (envs/registry.h): a
// MultiAgentEnv is not an Env.
//   mpe/simple_spread     options num_agents (3), num_landmarks (3), episode_length (25)
//   mpe/simple_spread_v3  options num_agents (3; landmarks = agents), max_cycles (25),
//                         local_ratio (0.5)
// An unknown id or option throws InvalidArgument listing the valid ones.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "envs/mpe/multi_agent_env.h"
#include "envs/options.h"

namespace mnemo::envs {

std::vector<std::string> MultiAgentIds();
bool IsMultiAgentId(const std::string& id);
std::unique_ptr<MultiAgentEnv> MakeMultiAgent(const std::string& id, const Options& options = {});

}  // namespace mnemo::envs
