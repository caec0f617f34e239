// MultiAgentVectorEnv: M copies of a MultiAgentEnv stepped together on a fixed pool of threads, as
// the MAPPO runner's SubprocVecEnv (specs/mpe-mappo.md §A7), with threads instead of processes.
// Copy e is stepped by exactly one thread (the pool of envs/copy_pool.h, shared with VectorEnv)
// and copies share no mutable state, so the results are bit-identical to stepping the copies one
// by one, for any thread count.
//
// Batches: per agent i, observations[i] is M × obs_dim(i) (row e = copy e); states M × state_dim
// (the centralised state of each copy); rewards M × N; terminated / truncated one flag per copy
// (the team's). Actions: per agent i, an M × action_dim(i) matrix.
//
// Reset(seed): copy e is reset with seed + seed_stride·e (MAPPO: seed + 1000·rank, so
// seed_stride = 1000; the default 1 is Gymnasium's seed + e); without a seed each copy's own
// generator continues.
//
// Auto-reset (the MAPPO worker's): when copy e is done on a step, it is reset (unseeded) inside the
// same Step, and its observation rows and state row are the NEW episode's first ones (the terminal
// observation is kept in final_observations[e], the MAPPO worker discards it); rewards and flags
// are the step's.
//
// Errors: every action is checked before any copy is stepped (InvalidArgument "MultiAgentVectorEnv
// copy <e>: …"). An exception inside a copy's Step or Reset is caught on its thread, the others
// finish, and the lowest-index one is rethrown as "MultiAgentVectorEnv copy <e>: …"
// (InvalidArgument and SimulationError keep their type); Step then throws until the next Reset.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "envs/copy_pool.h"
#include "envs/mpe/multi_agent_env.h"

namespace mnemo::envs {

struct MultiAgentVectorEnvOptions {
  int num_threads = 0;            // 0: min(num_envs, hardware_concurrency); capped at num_envs
  std::uint64_t seed_stride = 1;  // copy e is seeded with seed + seed_stride·e (MAPPO: 1000)
};

struct MultiAgentVectorStepResult {
  std::vector<Eigen::MatrixXd> observations;  // per agent: M × obs_dim (new episode where done)
  Eigen::MatrixXd states;                     // M × state_dim (new episode where done)
  Eigen::MatrixXd rewards;                    // M × N
  Eigen::Array<bool, Eigen::Dynamic, 1> terminated, truncated;  // per copy, the team's
  std::vector<Info> infos;                                      // per copy, the step's
  // Per copy: the terminal observations (one per agent) where the copy was done.
  std::vector<std::optional<std::vector<Eigen::VectorXd>>> final_observations;
};

class MultiAgentVectorEnv {
 public:
  using Factory = std::function<std::unique_ptr<MultiAgentEnv>(int index)>;
  // Builds copy e with factory(e) on the calling thread. Every copy must have the same number of
  // agents and the same spaces.
  MultiAgentVectorEnv(int num_envs,
                      const Factory& factory,
                      const MultiAgentVectorEnvOptions& options = {});
  ~MultiAgentVectorEnv();
  MultiAgentVectorEnv(const MultiAgentVectorEnv&) = delete;
  MultiAgentVectorEnv& operator=(const MultiAgentVectorEnv&) = delete;

  int num_envs() const { return static_cast<int>(envs_.size()); }
  int num_agents() const { return envs_[0]->num_agents(); }
  int num_threads() const { return pool_->num_threads(); }
  MultiAgentEnv& env(int index);

  struct ResetResult {
    std::vector<Eigen::MatrixXd> observations;  // per agent: M × obs_dim
    Eigen::MatrixXd states;                     // M × state_dim
  };
  ResetResult Reset(std::optional<std::uint64_t> seed = std::nullopt);
  MultiAgentVectorStepResult Step(const std::vector<Eigen::MatrixXd>& actions);

 private:
  [[noreturn]] void RethrowWithIndex(int index, const std::exception_ptr& error);

  std::vector<std::unique_ptr<MultiAgentEnv>> envs_;
  MultiAgentVectorEnvOptions options_;
  bool needs_reset_ = true;
  std::unique_ptr<CopyPool> pool_;  // envs/copy_pool.h: who steps which copy
};

}  // namespace mnemo::envs
