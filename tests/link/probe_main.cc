// Lists every registered id and makes, resets and steps each one (a zero action, or action 0 for a
// Discrete space). Exits non-zero naming what failed. Built twice: linked through a static library
// and through an interface library that depend on mnemo::envs (tests/link/CMakeLists.txt).
#include <cstdio>
#include <exception>
#include <string>

#include "envs/registry.h"

#ifdef MNEMO_PROBE_THROUGH_LIBRARY
#include <cstddef>
namespace mnemo::link_probe {
std::size_t CountRegisteredEnvs();
}
#endif

int main() {
  using namespace mnemo::envs;
  const auto specs = RegisteredEnvs();
  // The built-in families (README, "Environments"): 10 MuJoCo tasks × (v4, v5), 4 Box2D ids,
  // 4 classic ids.
  const std::size_t expected = 10 * 2 + 4 + 4;
  if (specs.size() < expected) {
    std::fprintf(stderr, "only %zu ids registered, expected at least %zu\n", specs.size(),
                 expected);
    return 1;
  }
#ifdef MNEMO_PROBE_THROUGH_LIBRARY
  if (mnemo::link_probe::CountRegisteredEnvs() != specs.size()) {
    std::fprintf(stderr, "the library sees another registry\n");
    return 1;
  }
#endif
  for (const EnvSpec& spec : specs) {
    try {
      auto env = Make(spec.id);
      const Eigen::VectorXd obs = env->Reset(0);
      if (obs.size() != env->observation_space().dim()) {
        std::fprintf(stderr, "%s: observation of size %ld\n", spec.id.c_str(), long(obs.size()));
        return 1;
      }
      env->Step(Eigen::VectorXd::Zero(env->action_space().dim()));  // 0 is in every space
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", spec.id.c_str(), e.what());
      return 1;
    }
    std::printf("%s\n", spec.id.c_str());
  }
  std::printf("%zu ids made, reset and stepped\n", specs.size());
  return 0;
}
