// A library between the probe and mnemo::envs: its one function uses the registry, as an agents or
// experiments library would.
#include <cstddef>

#include "envs/registry.h"

namespace mnemo::link_probe {

std::size_t CountRegisteredEnvs() {
  return envs::RegisteredEnvs().size();
}

}  // namespace mnemo::link_probe
