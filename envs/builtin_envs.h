// The built-in tasks and heuristic controllers, registered explicitly. Registration used to run
// from static initialisers in each task's .cc, which a static or interface library drops at link
// time (the objects are never pulled in, so Make("Hopper-v4") found no such id). Now the registry
// calls RegisterBuiltinEnvs() once, before its first lookup or registration, and the heuristic
// table calls RegisterBuiltinHeuristics(): any executable that links mnemo::envs, directly or
// through another library, sees every id. Each task's .cc defines its Register<Task>() below.
#pragma once

namespace mnemo::envs {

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

void RegisterBipedalWalkerHeuristics();
void RegisterLunarLanderHeuristics();

}  // namespace mnemo::envs
