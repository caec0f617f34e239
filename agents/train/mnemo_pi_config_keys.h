// The mnemo_pi.* keys of the config table (config.h): Mnemo-π's options for PPO
// (TrainConfig::mnemo_pi, agents/mnemo/mnemo_pi.h), one key per field, spelled as the struct and
// the enums' ToString/Parse functions spell them. `mnemo_pi.preset` (default | literal_eq17 |
// literal_alg3) selects the base; the other keys modify it.
#pragma once

#include <vector>

#include "agents/train/config.h"

namespace mnemo::agents {

std::vector<ConfigKey> MnemoPiConfigKeys();

}  // namespace mnemo::agents
