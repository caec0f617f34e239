// The mappo.* keys of the config table (config.h): one key per field of MAPPOOptions
// (agents/mappo/mappo.h), spelled as the struct spells them, plus `mappo.preset`, the base the
// others modify (spread: MAPPOOptions::Spread(), the authors' train_mpe_spread.sh, MLP variant
// unless mappo.recurrent (rmappo, chunks of mappo.data_chunk_length);
// config_defaults: MAPPOOptions::ConfigDefaults(), onpolicy/config.py without the script's flags).
// The run's length is train.total_steps (env steps, counted per env as the authors' runner:
// iterations = ⌊total_steps / (episode_length · n_rollout_threads)⌋).
#pragma once

#include <string>
#include <vector>

#include "agents/mappo/mappo.h"
#include "agents/train/config.h"

namespace mnemo::agents {

// The base options named by `mappo.preset`; InvalidArgument "<key>: unknown preset ..." otherwise.
MAPPOOptions MappoBase(const std::string& name, const std::string& key);

std::vector<ConfigKey> MappoConfigKeys();

}  // namespace mnemo::agents
