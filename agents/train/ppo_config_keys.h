// The ppo.* keys of the config table (config.h): one key per field of PPOOptions
// (agents/ppo/ppo.h), spelled as the struct spells them, plus `ppo.preset`, the base the others
// modify (cleanrl: CleanRLContinuous(), cleanrl_discrete: CleanRLDiscrete(), paper:
// PaperDefaults(), rltools_pendulum: RLtoolsPendulum(), gymnax_minatar: GymnaxMinAtar()).
// PPOOptions::total_timesteps has no key: the run's length is train.total_steps, which the
// on-policy loop copies into it.
#pragma once

#include <string>
#include <vector>

#include "agents/ppo/ppo.h"
#include "agents/train/config.h"

namespace mnemo::agents {

// The base options named by `ppo.preset`; InvalidArgument "<key>: unknown preset ..." otherwise.
PPOOptions PpoBase(const std::string& name, const std::string& key);

std::vector<ConfigKey> PpoConfigKeys();

}  // namespace mnemo::agents
