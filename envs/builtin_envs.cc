#include "envs/builtin_envs.h"

namespace mnemo::envs {

void RegisterBuiltinEnvs() {
  RegisterBipedalWalker();
  RegisterLunarLander();
  RegisterCartPole();
  RegisterMountainCarContinuous();
  RegisterPendulum();
  RegisterAnt();
  RegisterHalfCheetah();
  RegisterHopper();
  RegisterHumanoid();
  RegisterHumanoidStandup();
  RegisterInvertedDoublePendulum();
  RegisterInvertedPendulum();
  RegisterReacher();
  RegisterSwimmer();
  RegisterWalker2d();
  RegisterMinAtarBreakout();
  RegisterMinAtarFreeway();
  RegisterMinAtarAsterix();
  RegisterMinAtarSpaceInvaders();
  RegisterMinAtarSeaquest();
}

void RegisterBuiltinHeuristics() {
  RegisterBipedalWalkerHeuristics();
  RegisterLunarLanderHeuristics();
}

}  // namespace mnemo::envs
