#include "agents/ppo/rollout_buffer.h"

#include <istream>
#include <limits>
#include <numeric>
#include <ostream>
#include <string>
#include <utility>

#include "agents/buffers/record_tag.h"
#include "agents/nn/serialize.h"
#include "agents/ppo/gae.h"
#include "core/errors.h"

namespace mnemo::agents {
namespace {

constexpr char kRolloutBufferMagic[] = "MNEMO-RO";
constexpr std::uint32_t kRolloutBufferVersion = 1;

int RequireAtLeastOne(int v, const char* field) {
  if (v < 1) ThrowInvalid(field, "must be >= 1 (got " + std::to_string(v) + ")");
  return v;
}

}  // namespace

RolloutBuffer::RolloutBuffer(int num_steps, int num_envs, int obs_dim, int action_dim)
    : num_steps_(RequireAtLeastOne(num_steps, "rollout_buffer.num_steps")),
      num_envs_(RequireAtLeastOne(num_envs, "rollout_buffer.num_envs")) {
  RequireAtLeastOne(obs_dim, "rollout_buffer.obs_dim");
  RequireAtLeastOne(action_dim, "rollout_buffer.action_dim");
  const Eigen::Index n = static_cast<Eigen::Index>(num_steps) * num_envs;
  if (n > std::numeric_limits<int>::max())
    ThrowInvalid("rollout_buffer.num_steps",
                 "num_steps × num_envs = " + std::to_string(n) + " exceeds the index range");
  obs_.setZero(obs_dim, n);
  actions_.setZero(action_dim, n);
  for (Eigen::MatrixXf* m : {&log_probs_, &values_, &rewards_, &terminated_, &truncated_,
                             &final_values_, &advantages_, &returns_})
    m->setZero(1, n);
  last_values_.setZero(1, num_envs);
  indices_.resize(static_cast<std::size_t>(n));
  std::iota(indices_.begin(), indices_.end(), 0);
}

Eigen::Index RolloutBuffer::Col(int t) const {
  MNEMO_CHECK(t >= 0 && t < num_steps_) << "step " << t << " of " << num_steps_;
  return static_cast<Eigen::Index>(t) * num_envs_;
}

void RolloutBuffer::ComputeAdvantages(double gamma, double lambda) {
  ComputeGae(num_steps_, num_envs_, gamma, lambda, rewards_, values_, terminated_, truncated_,
             final_values_, last_values_, advantages_, returns_);
}

void RolloutBuffer::Shuffle(Rng& rng) {
  std::iota(indices_.begin(), indices_.end(), 0);
  for (std::size_t i = indices_.size() - 1; i >= 1; --i) {
    const auto j = static_cast<std::size_t>(rng.Below(i + 1));  // j ∈ {0, …, i}
    std::swap(indices_[i], indices_[j]);
  }
}

void RolloutBuffer::Save(std::ostream& out) const {
  WriteRecordTag(out, kRolloutBufferMagic, kRolloutBufferVersion);
  nn::BinaryWriter w(out);
  w.U32(static_cast<std::uint32_t>(num_steps_));
  w.U32(static_cast<std::uint32_t>(num_envs_));
  w.U32(static_cast<std::uint32_t>(obs_dim()));
  w.U32(static_cast<std::uint32_t>(action_dim()));
  for (const Eigen::MatrixXf* m :
       {&obs_, &actions_, &log_probs_, &values_, &rewards_, &terminated_, &truncated_,
        &final_values_, &last_values_, &advantages_, &returns_})
    w.F32s(m->data(), static_cast<std::size_t>(m->size()));
  for (int i : indices_) w.U32(static_cast<std::uint32_t>(i));
}

void RolloutBuffer::Load(std::istream& in) {
  ReadRecordTag(in, kRolloutBufferMagic, kRolloutBufferVersion, "rollout_buffer");
  nn::BinaryReader r(in);
  r.ExpectU32(static_cast<std::uint32_t>(num_steps_), "rollout_buffer.num_steps", "buffer");
  r.ExpectU32(static_cast<std::uint32_t>(num_envs_), "rollout_buffer.num_envs", "buffer");
  r.ExpectU32(static_cast<std::uint32_t>(obs_dim()), "rollout_buffer.obs_dim", "buffer");
  r.ExpectU32(static_cast<std::uint32_t>(action_dim()), "rollout_buffer.action_dim", "buffer");
  RolloutBuffer copy = *this;  // commit only after every read succeeded
  const char* names[] = {"obs",         "actions",    "log_probs", "values",
                         "rewards",     "terminated", "truncated", "final_values",
                         "last_values", "advantages", "returns"};
  int k = 0;
  for (Eigen::MatrixXf* m :
       {&copy.obs_, &copy.actions_, &copy.log_probs_, &copy.values_, &copy.rewards_,
        &copy.terminated_, &copy.truncated_, &copy.final_values_, &copy.last_values_,
        &copy.advantages_, &copy.returns_})
    r.F32s(m->data(), static_cast<std::size_t>(m->size()),
           std::string("rollout_buffer.") + names[k++]);
  const std::size_t n = copy.indices_.size();
  std::vector<bool> seen(n, false);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t v = r.U32("rollout_buffer.indices");
    if (v >= n || seen[v])
      ThrowInvalid("rollout_buffer.indices", "not a permutation of 0.." + std::to_string(n - 1) +
                                                 " (entry " + std::to_string(i) + " is " +
                                                 std::to_string(v) + ")");
    seen[v] = true;
    copy.indices_[i] = static_cast<int>(v);
  }
  *this = std::move(copy);
}

}  // namespace mnemo::agents
