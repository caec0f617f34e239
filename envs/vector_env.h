// VectorEnv: N copies of an env, built by a factory, reset and stepped together on a fixed pool
// of threads (as gymnasium.vector.SyncVectorEnv / AsyncVectorEnv, with threads instead of
// processes). Copy i is stepped by exactly one thread and the copies share no mutable state, so
// the results are bit-identical to stepping the copies one by one, for any thread count.
//
// Batches: observations and actions are Eigen::MatrixXd with one row per copy (row i = copy i);
// rewards a vector, terminated / truncated boolean arrays (kept distinct).
//
// Reset(seed): copy i is reset with seed + i (Gymnasium's convention); without a seed each copy's
// own generator continues.
//
// Auto-reset mode: SAME-STEP (Gymnasium 0.29's vector envs, AutoresetMode.SAME_STEP in 1.x; not
// 1.x's default NEXT_STEP). When copy i ends on a step (terminated or truncated), it is reset
// (unseeded) within that same Step call, and
//   observations.row(i)  = the first observation of its new episode,
//   final_observation[i] = the last observation of the episode that ended,
//   final_info[i]        = that step's info (reward terms, RecordEpisodeStatistics' episode_*),
//   infos[i]             = the reset's info, which is empty (Env::Reset returns none),
//   rewards(i), terminated(i), truncated(i) = that step's;
// for a copy that did not end, final_observation[i] and final_info[i] are empty and infos[i] is
// the step's info. So a learner bootstraps a truncated transition from final_observation[i].
//
// Threads: num_threads = 0 means min(N, std::thread::hardware_concurrency()); any value is capped
// at N. The pool (envs/copy_pool.h) steps each copy exactly once per call, the calling thread
// being one of its threads.
//
// Errors: the action matrix is checked first (shape, and every row against the copy's action
// space): a bad row throws InvalidArgument "VectorEnv copy <i>: …" and no copy is stepped. An
// exception thrown inside a copy's Step or Reset is caught on its thread (the pool never
// deadlocks), the other copies finish their step, and the lowest-index failure is rethrown on the
// caller as "VectorEnv copy <i>: <message>" (InvalidArgument and SimulationError keep their type,
// anything else becomes std::runtime_error); the batch is then inconsistent, and Step throws until
// the next Reset.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "envs/copy_pool.h"
#include "envs/env.h"
#include "envs/options.h"

namespace mnemo::envs {

using ArrayXb = Eigen::Array<bool, Eigen::Dynamic, 1>;

struct VectorEnvOptions {
  int num_threads = 0;  // 0: min(num_envs, hardware_concurrency); capped at num_envs
};

struct VectorStepResult {
  Eigen::MatrixXd observations;  // num_envs × obs_dim (a new episode's first row where one ended)
  Eigen::VectorXd rewards;
  ArrayXb terminated, truncated;
  std::vector<Info> infos;
  std::vector<std::optional<Eigen::VectorXd>> final_observation;  // set where an episode ended
  std::vector<std::optional<Info>> final_info;                    // set where an episode ended
};

class VectorEnv {
 public:
  // Builds copy i with factory(i), i = 0, …, num_envs − 1, on the calling thread. Every copy must
  // have the same observation and action spaces.
  using Factory = std::function<std::unique_ptr<Env>(int index)>;
  VectorEnv(int num_envs, const Factory& factory, const VectorEnvOptions& options = {});
  ~VectorEnv();
  VectorEnv(const VectorEnv&) = delete;
  VectorEnv& operator=(const VectorEnv&) = delete;

  int num_envs() const { return static_cast<int>(envs_.size()); }
  int num_threads() const { return pool_->num_threads(); }
  const Space& single_observation_space() const { return envs_[0]->observation_space(); }
  const Space& single_action_space() const { return envs_[0]->action_space(); }
  double dt() const { return envs_[0]->dt(); }
  std::string id() const { return envs_[0]->id(); }
  Env& env(int index);

  Eigen::MatrixXd Reset(std::optional<std::uint64_t> seed = std::nullopt);
  VectorStepResult Step(const Eigen::MatrixXd& actions);

 private:
  [[noreturn]] void RethrowWithIndex(int index, const std::exception_ptr& error);

  std::vector<std::unique_ptr<Env>> envs_;
  bool needs_reset_ = true;
  std::unique_ptr<CopyPool> pool_;  // envs/copy_pool.h: who steps which copy
};

// N copies of Make(id, options) (each with its TimeLimit), as gymnasium.make_vec.
std::unique_ptr<VectorEnv> MakeVector(const std::string& id,
                                      int num_envs,
                                      const Options& options = {},
                                      const VectorEnvOptions& vector_options = {});

}  // namespace mnemo::envs
