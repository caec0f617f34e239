// The built-in tasks and heuristic controllers, registered explicitly. Registration used to run
// from static initialisers in each task's .cc, which a static or interface library drops at link
// time (the objects are never pulled in, so Make("Hopper-v4") found no such id). Now the registry
// calls RegisterBuiltinEnvs() once, before its first lookup or registration, and the heuristic
// table calls RegisterBuiltinHeuristics(): any executable that links mnemo::envs, directly or
// through another library, sees every id. Each task's .cc defines its Register<Task>() below.
#pragma once

#include <mutex>

namespace mnemo::envs {

// The registry's (and the heuristic table's) storage: one Map per instantiation, filled by Fill()
// before its first use. Fill() registers through the public functions, which call back here: the
// recursive mutex lets that thread through and the state says the filling is under way, so nothing
// is registered twice; another thread arriving meanwhile waits for the table to be complete.
// Lookups after that are plain reads; registering further entries must not race with lookups
// (register from one thread, before any env is made concurrently).
template <class Map, void (*Fill)()>
Map& TableFilledOnce() {
  static Map table;  // function-local: safe from static initialisation order
  static std::recursive_mutex mutex;
  static enum { kNotStarted, kInProgress, kDone } state = kNotStarted;
  std::lock_guard lock(mutex);
  if (state == kNotStarted) {
    state = kInProgress;
    Fill();
    state = kDone;
  }
  return table;
}

// Called by the registries (registry.cc, heuristic.cc), once; not for user code.
void RegisterBuiltinEnvs();
void RegisterBuiltinHeuristics();

void RegisterBipedalWalker();
void RegisterLunarLander();
void RegisterCartPole();
void RegisterMountainCarContinuous();
void RegisterPendulum();
void RegisterAnt();
void RegisterHalfCheetah();
void RegisterHopper();
void RegisterHumanoid();
void RegisterHumanoidStandup();
void RegisterInvertedDoublePendulum();
void RegisterInvertedPendulum();
void RegisterReacher();
void RegisterSwimmer();
void RegisterWalker2d();
void RegisterMinAtarBreakout();
void RegisterMinAtarFreeway();
void RegisterMinAtarAsterix();
void RegisterMinAtarSpaceInvaders();
void RegisterMinAtarSeaquest();

void RegisterBipedalWalkerHeuristics();
void RegisterLunarLanderHeuristics();

}  // namespace mnemo::envs
