#include "agents/buffers/replay_buffer.h"

#include <cmath>
#include <istream>
#include <ostream>
#include <string>
#include <utility>

#include "agents/buffers/record_tag.h"
#include "agents/nn/serialize.h"
#include "core/errors.h"

namespace mnemo::agents {
namespace {

constexpr char kReplayBufferMagic[] = "MNEMO-RB";
constexpr std::uint32_t kReplayBufferVersion = 1;

void RequireFiniteEntries(const Eigen::Ref<const Eigen::VectorXd>& v, std::string_view field) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      ThrowInvalid(
          field, "entry " + std::to_string(i) + " is not finite (got " + FormatNumber(v[i]) + ")");
}

void RequireRows(const Eigen::MatrixXf& m,
                 Eigen::Index rows,
                 Eigen::Index cols,
                 std::string_view field) {
  if (m.rows() != rows || m.cols() != cols)
    ThrowInvalid(field, "shape " + std::to_string(m.rows()) + "x" + std::to_string(m.cols()) +
                            ", this buffer needs " + std::to_string(rows) + "x" +
                            std::to_string(cols));
}

}  // namespace

ReplayBatch::ReplayBatch(int obs_dim, int action_dim, Eigen::Index batch_size)
    : obs(obs_dim, batch_size),
      action(action_dim, batch_size),
      reward(1, batch_size),
      next_obs(obs_dim, batch_size),
      terminated(1, batch_size) {
  if (obs_dim < 1)
    ThrowInvalid("replay_batch.obs_dim", "must be >= 1 (got " + std::to_string(obs_dim) + ")");
  if (action_dim < 1)
    ThrowInvalid("replay_batch.action_dim",
                 "must be >= 1 (got " + std::to_string(action_dim) + ")");
  if (batch_size < 1)
    ThrowInvalid("replay_batch.batch_size",
                 "must be >= 1 (got " + std::to_string(batch_size) + ")");
}

ReplayBuffer::ReplayBuffer(int obs_dim, int action_dim, std::int64_t capacity)
    : obs_dim_(obs_dim), action_dim_(action_dim), capacity_(capacity) {
  if (obs_dim < 1)
    ThrowInvalid("replay_buffer.obs_dim", "must be >= 1 (got " + std::to_string(obs_dim) + ")");
  if (action_dim < 1)
    ThrowInvalid("replay_buffer.action_dim",
                 "must be >= 1 (got " + std::to_string(action_dim) + ")");
  if (capacity < 1)
    ThrowInvalid("replay_buffer.capacity", "must be >= 1 (got " + std::to_string(capacity) + ")");
  obs_.resize(obs_dim, capacity);
  action_.resize(action_dim, capacity);
  reward_.resize(1, capacity);
  next_obs_.resize(obs_dim, capacity);
  terminated_.resize(1, capacity);
}

std::size_t ReplayBuffer::BytesFor(int obs_dim, int action_dim, std::int64_t capacity) {
  // obs + next_obs + action + reward + terminated, one float each per transition.
  const std::size_t per_transition =
      (2 * static_cast<std::size_t>(obs_dim) + static_cast<std::size_t>(action_dim) + 2) *
      sizeof(float);
  return per_transition * static_cast<std::size_t>(capacity);
}

void ReplayBuffer::Add(const Eigen::Ref<const Eigen::VectorXd>& obs,
                       const Eigen::Ref<const Eigen::VectorXd>& action,
                       double reward,
                       const Eigen::Ref<const Eigen::VectorXd>& next_obs,
                       bool terminated) {
  RequireSize(obs.size(), obs_dim_, "replay_buffer.add.obs");
  RequireSize(action.size(), action_dim_, "replay_buffer.add.action");
  RequireSize(next_obs.size(), obs_dim_, "replay_buffer.add.next_obs");
  RequireFiniteEntries(obs, "replay_buffer.add.obs");
  RequireFiniteEntries(action, "replay_buffer.add.action");
  RequireFiniteEntries(next_obs, "replay_buffer.add.next_obs");
  RequireFinite(reward, "replay_buffer.add.reward");
  // Slot `next_` is the oldest transition once the ring is full: overwrite it.
  obs_.col(next_) = obs.cast<float>();
  action_.col(next_) = action.cast<float>();
  reward_(0, next_) = static_cast<float>(reward);
  next_obs_.col(next_) = next_obs.cast<float>();
  terminated_(0, next_) = terminated ? 1.0f : 0.0f;
  next_ = (next_ + 1) % capacity_;
  if (size_ < capacity_) ++size_;
  ++total_added_;
}

void ReplayBuffer::Add(const Eigen::Ref<const Eigen::VectorXd>& obs,
                       const Eigen::Ref<const Eigen::VectorXd>& action,
                       const envs::StepResult& step) {
  Add(obs, action, step.reward, step.observation, step.terminated);
}

void ReplayBuffer::Sample(Rng& rng, ReplayBatch& batch) const {
  if (size_ == 0) ThrowInvalid("replay_buffer.size", "cannot sample from an empty buffer");
  const Eigen::Index b = batch.size();
  if (b < 1) ThrowInvalid("replay_batch.size", "the batch has no columns");
  RequireRows(batch.obs, obs_dim_, b, "replay_batch.obs");
  RequireRows(batch.action, action_dim_, b, "replay_batch.action");
  RequireRows(batch.reward, 1, b, "replay_batch.reward");
  RequireRows(batch.next_obs, obs_dim_, b, "replay_batch.next_obs");
  RequireRows(batch.terminated, 1, b, "replay_batch.terminated");
  for (Eigen::Index i = 0; i < b; ++i) {
    const auto j = static_cast<Eigen::Index>(rng.Below(static_cast<std::uint64_t>(size_)));
    batch.obs.col(i) = obs_.col(j);
    batch.action.col(i) = action_.col(j);
    batch.reward(0, i) = reward_(0, j);
    batch.next_obs.col(i) = next_obs_.col(j);
    batch.terminated(0, i) = terminated_(0, j);
  }
}

void ReplayBuffer::Get(std::int64_t index, ReplayBatch& one) const {
  if (index < 0 || index >= size_)
    ThrowInvalid("replay_buffer.index", "must be in [0, " + std::to_string(size_) + ") (got " +
                                            std::to_string(index) + ")");
  RequireRows(one.obs, obs_dim_, 1, "replay_batch.obs");
  RequireRows(one.action, action_dim_, 1, "replay_batch.action");
  RequireRows(one.reward, 1, 1, "replay_batch.reward");
  RequireRows(one.next_obs, obs_dim_, 1, "replay_batch.next_obs");
  RequireRows(one.terminated, 1, 1, "replay_batch.terminated");
  one.obs.col(0) = obs_.col(index);
  one.action.col(0) = action_.col(index);
  one.reward(0, 0) = reward_(0, index);
  one.next_obs.col(0) = next_obs_.col(index);
  one.terminated(0, 0) = terminated_(0, index);
}

void ReplayBuffer::Save(std::ostream& out) const {
  WriteRecordTag(out, kReplayBufferMagic, kReplayBufferVersion);
  nn::BinaryWriter w(out);
  w.U32(static_cast<std::uint32_t>(obs_dim_));
  w.U32(static_cast<std::uint32_t>(action_dim_));
  w.U64(static_cast<std::uint64_t>(capacity_));
  w.U64(static_cast<std::uint64_t>(size_));
  w.U64(static_cast<std::uint64_t>(next_));
  w.U64(static_cast<std::uint64_t>(total_added_));
  // Column-major storage: the first `size_` columns are contiguous.
  const auto n = static_cast<std::size_t>(size_);
  w.F32s(obs_.data(), n * static_cast<std::size_t>(obs_dim_));
  w.F32s(action_.data(), n * static_cast<std::size_t>(action_dim_));
  w.F32s(reward_.data(), n);
  w.F32s(next_obs_.data(), n * static_cast<std::size_t>(obs_dim_));
  w.F32s(terminated_.data(), n);
}

void ReplayBuffer::Load(std::istream& in) {
  ReadRecordTag(in, kReplayBufferMagic, kReplayBufferVersion, "replay_buffer");
  nn::BinaryReader r(in);
  r.ExpectU32(static_cast<std::uint32_t>(obs_dim_), "replay_buffer.obs_dim", "this buffer");
  r.ExpectU32(static_cast<std::uint32_t>(action_dim_), "replay_buffer.action_dim", "this buffer");
  r.ExpectU64(static_cast<std::uint64_t>(capacity_), "replay_buffer.capacity", "this buffer");
  const std::uint64_t size = r.U64("replay_buffer.size");
  const std::uint64_t next = r.U64("replay_buffer.position");
  const std::uint64_t total = r.U64("replay_buffer.total_added");
  const auto cap = static_cast<std::uint64_t>(capacity_);
  if (size > cap)
    ThrowInvalid("replay_buffer.size", "stored " + std::to_string(size) +
                                           ", more than the capacity " + std::to_string(cap));
  if (next >= cap || (size < cap && next != size))
    ThrowInvalid("replay_buffer.position", "stored " + std::to_string(next) +
                                               ", inconsistent with size " + std::to_string(size) +
                                               " and capacity " + std::to_string(cap));
  if (total < size)
    ThrowInvalid("replay_buffer.total_added", "stored " + std::to_string(total) +
                                                  ", fewer than the size " + std::to_string(size));
  // Read into fresh storage so that a short stream leaves this buffer as it was.
  const auto n = static_cast<Eigen::Index>(size);
  Eigen::MatrixXf obs(obs_dim_, capacity_), action(action_dim_, capacity_), reward(1, capacity_),
      next_obs(obs_dim_, capacity_), terminated(1, capacity_);
  const auto count = static_cast<std::size_t>(n);
  r.F32s(obs.data(), count * static_cast<std::size_t>(obs_dim_), "replay_buffer.obs");
  r.F32s(action.data(), count * static_cast<std::size_t>(action_dim_), "replay_buffer.action");
  r.F32s(reward.data(), count, "replay_buffer.reward");
  r.F32s(next_obs.data(), count * static_cast<std::size_t>(obs_dim_), "replay_buffer.next_obs");
  r.F32s(terminated.data(), count, "replay_buffer.terminated");
  obs_ = std::move(obs);
  action_ = std::move(action);
  reward_ = std::move(reward);
  next_obs_ = std::move(next_obs);
  terminated_ = std::move(terminated);
  size_ = static_cast<std::int64_t>(size);
  next_ = static_cast<std::int64_t>(next);
  total_added_ = static_cast<std::int64_t>(total);
}

}  // namespace mnemo::agents
