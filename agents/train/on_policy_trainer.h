// The on-policy training loop behind `mnemo train --algo ppo [--mnemo]`, as CleanRL's
// ppo_continuous_action.py (Box actions) and ppo.py (discrete actions) run it
// (vwxyzjn/cleanrl@fe8d8a03), with the project's fixes, and the run files, checkpoints and exact
// resume of the off-policy loop (trainer.h). RunTraining and EvaluateRun dispatch here for PPO.
//
// Envs: N = ppo.num_envs copies of Make(env_id) (each with its TimeLimit) on a VectorEnv with
// train.num_threads threads (bit-identical for any count). The loop, not the VectorEnv, starts
// every episode: when copy i's episode ends (terminated or truncated), the VectorEnv's unseeded
// same-step auto-reset is overridden by Reset(seed) with a seed drawn from copy i's own Rng
// stream (the first episodes too). A copy's whole state is then (its episode's seed, the actions
// since), which is what a checkpoint records (see below).
//
// Normalisation (train.normalize_observation / normalize_reward, default on for Box actions and
// off for discrete ones, as CleanRL's two scripts): the loop applies gymnasium 0.29's
// NormalizeObservation and NormalizeReward (envs/wrappers/ document the formulas) with
// statistics shared by the N copies — one RunningMeanStd over observations, updated with each
// vector step's N observations as one batch (as gymnasium.wrappers.vector and SB3's VecNormalize;
// CleanRL keeps one per copy, identical for its N = 1), and one over the per-copy discounted
// returns R_i = γ R_i (1 − d_i) + r_i (γ = ppo.gamma). Per vector step:
//   1. obs_rms ← the N observations the step returned (the final observation where a copy ended);
//   2. the truncated-not-terminated copies' final observations are normalised (as gymnasium
//      normalises them before the auto-reset), valued by V and written to buffer.final_values;
//   3. the ended copies are reset (seeded, above) and obs_rms ← their first observations;
//   4. the next observations are normalised, o = clip((x − mean)/√(var + 1e−8), ±clip_observation);
//   5. rewards r' = clip(r / √(ret_var + 1e−8), ±clip_reward).
// Actions: the Gaussian sample is stored unclipped and clipped to the Box for the env (CleanRL's
// ClipAction); categorical actions are the sampled index.
//
// One iteration k = 1 … K, K = total_steps / (T N) (CleanRL's num_iterations; the run does K·T·N
// env steps): lr ← AnnealedLearningRate when ppo.anneal_lr; T vector steps into the rollout
// buffer; last_values ← V(s_T); [Mnemo-π: PrepareRollout]; PPO::Update (GAE with truncation
// bootstrapping, the epochs); [Mnemo-π: Store]; then the rows below.
//
// Run files (as the off-policy loop's): config.yaml first and atomically; episodes.csv (one row
// per finished episode, its return the sum of the RAW env rewards); progress.csv (one row per
// iteration — train.log_every is not read —: step, iteration, episodes and the mean return and
// length of this iteration's episodes, recent return, learning rate, the PPOUpdateStats); eval.csv
// (train.eval_episodes deterministic episodes — the Gaussian mean clipped to the Box, or the
// argmax — on a separate env, episode e with seed eval_seed + e, observations normalised with a
// FROZEN copy of the statistics; after the iteration in which the step count reaches a multiple of
// train.eval_every, and after the last); timing.csv (step, seconds, steps/s: wall-clock, so it is
// the one file a resumed run does not reproduce byte for byte); a progress line on stderr.
//
// Checkpoints at iteration boundaries: after the first iteration at or after each multiple of
// train.checkpoint_every, and after the last. They hold PPO (networks, ℓ, Adams, update count),
// both normalisers, the Rng streams (init is spent at construction; action, update and every
// copy's reset stream), each copy's (episode seed, actions since, partial return and length, R_i),
// the normalised next observations, the loop counters, the CSV lengths, and the Mnemo-π memory.
// The rollout buffer is not needed (an iteration boundary is after the update). Resume resets
// each copy with its seed and replays its actions (at most max_episode_steps each; env steps are
// deterministic), checks that the replay reproduces the recorded observations bit for bit (else
// InvalidArgument: the env is not deterministic here), restores the rest and truncates the CSV
// files to the recorded lengths, so they then hold exactly an uninterrupted run's rows.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>

#include "agents/train/config.h"
#include "agents/train/trainer.h"

namespace mnemo::agents {

// RunTraining for config.algo == kPpo (validated by the caller).
TrainSummary RunOnPolicyTraining(const TrainConfig& config, const TrainRunOptions& run);

// EvaluateRun for a PPO run: the checkpoint's policy, deterministic, with its frozen observation
// statistics. `config` is the run's loaded config.yaml.
LoadedRunEvaluation EvaluateOnPolicyRun(const TrainConfig& config,
                                        const std::filesystem::path& run_dir,
                                        int episodes,
                                        std::optional<std::uint64_t> first_seed,
                                        const std::filesystem::path& checkpoint);

}  // namespace mnemo::agents
