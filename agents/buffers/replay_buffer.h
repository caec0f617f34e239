// The replay buffer B of off-policy DDPG / TD3 (the paper's Alg. 2, lines 3, 6 and 7): a ring of
// `capacity` transitions (s, a, r, s', terminated) in preallocated float32 storage, overwritten
// oldest first once full, sampled uniformly with replacement (as SB3's ReplayBuffer, which CleanRL
// uses: indices uniform in [0, size)).
//
// Termination versus truncation (ARCHITECTURE.md: truncation bootstraps). Only `terminated` is
// stored: the TD target is y = r + γ (1 − terminated) Q'(s', a'), so a transition that ended by
// a time limit (truncated, not terminated) still bootstraps from its s'. The caller stores as s'
// the true final observation of the step (Env::Step's observation, before any reset), as
// CleanRL does with `final_observation` and `handle_timeout_termination=False`.
//
// Layout: one column per transition (features × capacity, column-major), so a transition is
// contiguous and a sample copies whole columns into the features × batch minibatch layout of
// agents/nn. Memory: capacity · (2·obs_dim + action_dim + 2) · 4 bytes (BytesFor), e.g. Hopper
// (obs 11, act 3) at 10⁶ transitions: 108 MB.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <iosfwd>

#include "core/rng.h"
#include "envs/env.h"

namespace mnemo::agents {

// A minibatch of B transitions, features × B (column i is transition i). Allocate it once with
// the batch size and reuse it: ReplayBuffer::Sample fills it without touching the heap.
struct ReplayBatch {
  ReplayBatch() = default;
  ReplayBatch(int obs_dim, int action_dim, Eigen::Index batch_size);

  Eigen::Index size() const { return obs.cols(); }

  Eigen::MatrixXf obs;       // s        obs_dim × B
  Eigen::MatrixXf action;    // a        action_dim × B
  Eigen::MatrixXf reward;    // r        1 × B
  Eigen::MatrixXf next_obs;  // s'       obs_dim × B (the true final observation at an episode end)
  Eigen::MatrixXf terminated;  // 1 if s' is terminal (no bootstrap), 0 otherwise; 1 × B
};

class ReplayBuffer {
 public:
  // obs_dim, action_dim >= 1, capacity >= 1 (InvalidArgument "replay_buffer.<field>: …").
  // Allocates all the storage now.
  ReplayBuffer(int obs_dim, int action_dim, std::int64_t capacity);

  int obs_dim() const { return obs_dim_; }
  int action_dim() const { return action_dim_; }
  std::int64_t capacity() const { return capacity_; }
  std::int64_t size() const { return size_; }  // stored transitions, <= capacity
  bool full() const { return size_ == capacity_; }
  std::int64_t position() const { return next_; }  // the slot the next Add writes
  std::int64_t total_added() const { return total_added_; }

  // Bytes of transition storage for a buffer of these sizes (the float32 columns only; the object
  // itself adds a few dozen bytes).
  static std::size_t BytesFor(int obs_dim, int action_dim, std::int64_t capacity);
  std::size_t bytes() const { return BytesFor(obs_dim_, action_dim_, capacity_); }

  // Stores one transition, rounding to float32; overwrites the oldest when full. Sizes are
  // checked (InvalidArgument "replay_buffer.add.<field>: …"), entries must be finite.
  void Add(const Eigen::Ref<const Eigen::VectorXd>& obs,
           const Eigen::Ref<const Eigen::VectorXd>& action,
           double reward,
           const Eigen::Ref<const Eigen::VectorXd>& next_obs,
           bool terminated);
  // The same from an env step: next_obs = step.observation, terminated = step.terminated;
  // step.truncated is deliberately not stored (a truncated transition bootstraps).
  void Add(const Eigen::Ref<const Eigen::VectorXd>& obs,
           const Eigen::Ref<const Eigen::VectorXd>& action,
           const envs::StepResult& step);

  // Fills `batch` (its size() transitions, sized by ReplayBatch's constructor for this buffer's
  // dims) with transitions drawn uniformly with replacement: index_i = rng.Below(size()), i =
  // 0..B−1 in order. Does not allocate. InvalidArgument on an empty buffer or mismatched batch
  // shapes.
  void Sample(Rng& rng, ReplayBatch& batch) const;

  // The transition in slot `index` (< size()) into a one-column batch view; for tests and tools.
  void Get(std::int64_t index, ReplayBatch& one) const;

  // Binary checkpoint (record_tag "MNEMO-RB" v1): u32 obs_dim · u32 action_dim · u64 capacity ·
  // u64 size · u64 position · u64 total_added · then, for the first `size` slots, f32 obs, action,
  // reward, next_obs, terminated column blocks. Load checks obs_dim, action_dim and capacity
  // against this buffer (InvalidArgument naming the field, e.g. "replay_buffer.capacity: stored
  // 1000, this buffer has 500") and leaves the buffer unchanged on any error.
  void Save(std::ostream& out) const;
  void Load(std::istream& in);

 private:
  int obs_dim_;
  int action_dim_;
  std::int64_t capacity_;
  std::int64_t size_ = 0;
  std::int64_t next_ = 0;
  std::int64_t total_added_ = 0;
  Eigen::MatrixXf obs_, action_, reward_, next_obs_, terminated_;  // features × capacity
};

}  // namespace mnemo::agents
