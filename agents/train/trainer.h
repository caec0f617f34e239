// The off-policy training loop behind `mnemo train` (DDPG and TD3, with or without Mnemo-G), as
// CleanRL's ddpg_continuous_action.py / td3_continuous_action.py run it, plus the run files,
// checkpoints and exact resume.
//
// One env step t = 1, 2, …, total_steps:
//   a_t = uniform in the box            while t <= learning_starts (warm-up)
//       = clip(μ(s_t) + noise)           afterwards (the agent's Explore)
//   (s_{t+1}, r, terminated, truncated) = env.step(a_t); the transition goes into the replay buffer
//   with the true final observation and only `terminated` (truncation bootstraps);
//   t > learning_starts: one Update on a uniform minibatch (Mnemo-G as the actor's transform);
//   t % log_every == 0: a progress.csv row; t % eval_every == 0 (and t = total_steps): eval.csv;
//   at an episode's end: an episodes.csv row, and a checkpoint if one is due (see below).
//
// Randomness: four mnemo::Rng streams seeded from train.seed (network init, actions, updates —
// minibatch draws and TD3's smoothing noise —, and the seeds of the training env's resets: every
// episode starts with Reset(seed drawn from that stream), so an episode boundary is a complete
// state). Evaluation uses its own env instance, episode e with seed eval_seed + e, every time.
//
// Checkpoints hold everything the loop needs to continue bit for bit: the agent (networks,
// targets, Adam states, counters), the replay buffer (train.checkpoint_replay, default on), the
// Mnemo-G memory, the Rng streams, the loop's counters and partial sums, and the byte length of
// each CSV file at that moment. They are taken at the first episode boundary at or after each
// multiple of checkpoint_every, and at the end, written atomically (agents/train/checkpoint.h).
// Resume loads the newest valid checkpoint, truncates the CSV files to the recorded lengths (the
// killed process may have written rows after it), and continues: the files then hold exactly the
// rows of an uninterrupted run with the same seed (on the same machine and GEMM path). Without
// the replay buffer in the checkpoint the run resumes with an empty buffer: not exact (said so).
//
// Divergence: a NaN or Inf loss, Q value or parameter stops the run with a clear message;
// nothing is checkpointed after it, so the last checkpoint is the last good state.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "agents/train/config.h"

namespace mnemo::agents {

struct TrainRunOptions {
  std::filesystem::path out_dir;
  // Continue from the newest valid checkpoint in out_dir (the caller loads out_dir/config.yaml).
  bool resume = false;
  // Allow a non-empty out_dir for a new run (its run files and checkpoints are replaced).
  bool force = false;
  // Progress lines (steps, steps/s, recent return, ETA), e.g. &std::cerr; nullptr = none.
  std::ostream* progress = nullptr;
  double progress_every_seconds = 2.0;
  // Written under `run:` in config.yaml (version, git revision, machine, ...).
  std::vector<std::pair<std::string, std::string>> run_info;
  // Called after every env step t once its rows (and checkpoint, if any) are written; returning
  // false stops the run there (tests). The CLI uses it to kill itself with SIGKILL at a chosen
  // step (MNEMO_TRAIN_SIGKILL_AT_STEP, for the resume tests).
  std::function<bool(std::int64_t step)> after_step;
};

struct TrainSummary {
  std::int64_t steps = 0;          // env steps done in total (resumed runs count from 0)
  std::int64_t resumed_from = -1;  // the checkpoint's step, −1 for a fresh run
  std::int64_t episodes = 0;
  bool diverged = false;
  std::string message;  // why the run stopped early (divergence), else empty
  std::optional<double> final_eval_mean;
  std::optional<double> final_eval_std;
  std::filesystem::path last_checkpoint;
  double seconds = 0.0;
};

// Refuses an unusable out_dir before anything is written (InvalidArgument "--out: ..."): not a
// directory, not writable, or non-empty without resume / force; resume without a checkpoint is
// allowed (the run starts from step 0).
void CheckOutputDirectory(const TrainRunOptions& run);

// Trains `config` (validated here again) into run.out_dir: config.yaml, progress.csv,
// episodes.csv, eval.csv, checkpoints/.
TrainSummary RunTraining(const TrainConfig& config, const TrainRunOptions& run);

// The deterministic evaluation: `episodes` episodes of μ(s) on a fresh env, episode e with seed
// first_seed + e. Returns the per-episode returns and lengths.
struct EvaluationResult {
  std::vector<double> returns;
  std::vector<std::int64_t> lengths;
  double mean() const;
  double std() const;  // population standard deviation (numpy's default, as SB3's evaluate_policy)
};

// Loads the run in `run_dir` (config.yaml and the newest valid checkpoint, or `checkpoint` when
// given) and evaluates its actor.
struct LoadedRunEvaluation {
  std::filesystem::path checkpoint;
  std::int64_t step = 0;
  EvaluationResult result;
};
LoadedRunEvaluation EvaluateRun(const std::filesystem::path& run_dir,
                                int episodes,
                                std::optional<std::uint64_t> first_seed,
                                const std::filesystem::path& checkpoint = {});

}  // namespace mnemo::agents
