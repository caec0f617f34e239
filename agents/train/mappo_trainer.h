// The multi-agent training loop behind `mnemo train --algo mappo [--mnemo]`: MAPPO, the MLP variant
// or (mappo.recurrent, rmappo) the GRU variant (agents/mappo/mappo.h), on a task of envs/mpe/
// (mpe/simple_spread: the MAPPO authors' Spread), as the authors' shared MPE runner runs it
// (specs/mpe-mappo.md §B3, §B9), with the run files, checkpoints and exact resume of the other
// loops (trainer.h, on_policy_trainer.h). RunTraining and EvaluateRun dispatch here for MAPPO.
//
// Envs: E = mappo.n_rollout_threads copies of MakeMultiAgent(env_id) on a MultiAgentVectorEnv with
// train.num_threads threads (bit-identical for any count). The loop starts every episode: when
// copy e's episode ends, the vector env's unseeded auto-reset is overridden by Reset(seed) with a
// seed drawn from copy e's own Rng stream (the first episodes too), so a copy's whole state is
// (its episode's seed, the actions since), which is what a checkpoint records.
//
// One iteration k = 1 … K, K = ⌊total_steps / (T·E)⌋ (env steps counted per env, §B9):
//   for t = 0 … T − 1: the shared actor samples every agent's action from its own observation, the
//   critic values share_obs (normalised units); all copies step; rewards per agent; where a copy
//   is done, mask[t+1] = 0 for its agents and slot t+1 holds the new episode's first
//   observations (a done — the horizon's truncation — ends the episode without bootstrapping, as
//   the authors' use_proper_time_limits = False: §B4);
//   recurrent: actor and critic take one GRU step from the states stored in slot t (× mask[t])
//   and write the new ones into slot t + 1, zeroed for the agents of a copy that is done (§B3);
//   V[T] ← critic(share_obs[T]); [Mnemo-π: PrepareRollout over the T·E·N agent observations];
//   MAPPO::Update; [Mnemo-π: Store]; slot T → slot 0 (§B3); the rows below.
//
// Run files: config.yaml first and atomically; progress.csv, one row per iteration (the authors
// log every 5th): step, iteration, episodes, average_episode_rewards (§B9: T × the mean of the
// reward buffer = the mean over copies of the rollout's summed reward, each agent's reward the
// shared one on Spread), the mean return of the episodes that ended, the recent return, the
// update's means (policy and value loss, entropy of the policy, ratio, clipfrac, grad norms),
// ValueNorm's μ and σ, the step counts, and with Mnemo-π its statistics (the policy entropy
// among them); episodes.csv, one row per finished episode (its return: the summed mean-over-agents
// reward, = the summed shared reward on Spread); eval.csv (train.eval_episodes deterministic
// argmax episodes on a separate env, episode e with seed eval_seed + e, the mean summed reward;
// after the iteration in which the step count reaches a multiple of train.eval_every, and after
// the last); timing.csv (wall-clock steps/s, the one file a resumed run does not reproduce).
//
// Checkpoints at iteration boundaries (after the first iteration at or past each multiple of
// train.checkpoint_every, and after the last), written atomically: MAPPO (networks, Adams,
// ValueNorm, update count), the Mnemo-π memory, the Rng streams, each copy's (seed, actions since,
// partial return and length), slot 0 of the buffer (observations, share_obs, masks; recurrent: the
// actor's and critic's GRU states in flight), the loop counters and the CSV lengths. Resume replays
// each copy's actions from its seed, checks that the replay reproduces the recorded observations
// bit for bit, restores the rest and truncates the CSV files, so they then hold exactly an
// uninterrupted run's rows.
#pragma once

#include <filesystem>
#include <optional>

#include "agents/train/config.h"
#include "agents/train/trainer.h"

namespace mnemo::agents {

// RunTraining for config.algo == kMappo.
TrainSummary RunMappoTraining(const TrainConfig& config, const TrainRunOptions& run);

// EvaluateRun for a MAPPO run: the checkpoint's shared actor, argmax per agent (recurrent: its GRU
// state carried through the episode, zero at its start); an episode's return is its summed
// mean-over-agents reward. `config` is the run's loaded config.yaml.
LoadedRunEvaluation EvaluateMappoRun(const TrainConfig& config,
                                     const std::filesystem::path& run_dir,
                                     int episodes,
                                     std::optional<std::uint64_t> first_seed,
                                     const std::filesystem::path& checkpoint);

}  // namespace mnemo::agents
