// The replay buffer: terminated stored and truncated not, ring overwrite, uniform sampling with an
// explicit Rng and without allocation, the memory bound, and checked bit-exact save/load.
#include "agents/buffers/replay_buffer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>

#include "core/errors.h"
#include "tests/agents/allocation_counting.h"

namespace mnemo::agents {
namespace {

using Eigen::VectorXd;

// A transition whose every entry encodes k, so slots can be identified.
void AddNumbered(ReplayBuffer& rb, int k, bool terminated = false) {
  const VectorXd obs = VectorXd::Constant(rb.obs_dim(), k);
  const VectorXd act = VectorXd::Constant(rb.action_dim(), 0.5 * k);
  const VectorXd next = VectorXd::Constant(rb.obs_dim(), k + 0.25);
  rb.Add(obs, act, -k, next, terminated);
}

template <class F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "(no InvalidArgument)";
}

TEST(ReplayBuffer, StoresTerminationButNotTruncation) {
  ReplayBuffer rb(3, 1, 10);
  const VectorXd s = VectorXd::LinSpaced(3, 0.1, 0.3);
  const VectorXd a = VectorXd::Constant(1, -0.7);
  envs::StepResult truncated;
  truncated.observation = VectorXd::LinSpaced(3, 1.0, 3.0);  // the true final observation
  truncated.reward = -2.5;
  truncated.truncated = true;
  envs::StepResult terminated = truncated;
  terminated.truncated = false;
  terminated.terminated = true;
  rb.Add(s, a, truncated);
  rb.Add(s, a, terminated);
  ReplayBatch one(3, 1, 1);
  rb.Get(0, one);
  EXPECT_EQ(one.terminated(0, 0), 0.0f) << "a time-limit end must bootstrap";
  EXPECT_EQ(one.reward(0, 0), -2.5f);
  for (int j = 0; j < 3; ++j) {
    EXPECT_EQ(one.next_obs(j, 0), static_cast<float>(truncated.observation[j]));
    EXPECT_EQ(one.obs(j, 0), static_cast<float>(s[j]));
  }
  EXPECT_EQ(one.action(0, 0), -0.7f);
  rb.Get(1, one);
  EXPECT_EQ(one.terminated(0, 0), 1.0f);
}

TEST(ReplayBuffer, RingOverwritesTheOldestFirst) {
  ReplayBuffer rb(2, 1, 3);
  for (int k = 0; k < 5; ++k) AddNumbered(rb, k);
  EXPECT_EQ(rb.size(), 3);
  EXPECT_TRUE(rb.full());
  EXPECT_EQ(rb.total_added(), 5);
  EXPECT_EQ(rb.position(), 5 % 3);
  // Slots after 5 adds into 3: slot 0 ← 3, slot 1 ← 4, slot 2 ← 2 (0 and 1 overwritten).
  ReplayBatch one(2, 1, 1);
  const int expected[3] = {3, 4, 2};
  for (int slot = 0; slot < 3; ++slot) {
    rb.Get(slot, one);
    EXPECT_EQ(one.obs(0, 0), static_cast<float>(expected[slot])) << slot;
    EXPECT_EQ(one.reward(0, 0), static_cast<float>(-expected[slot])) << slot;
    EXPECT_EQ(one.next_obs(1, 0), static_cast<float>(expected[slot] + 0.25)) << slot;
  }
}

TEST(ReplayBuffer, SampleDrawsIndicesBelowSizeInOrderFromTheRng) {
  ReplayBuffer rb(2, 2, 16);
  for (int k = 0; k < 11; ++k) AddNumbered(rb, k, k % 3 == 0);
  ReplayBatch batch(2, 2, 64);
  Rng rng(7), replay(7);
  rb.Sample(rng, batch);
  ReplayBatch one(2, 2, 1);
  for (Eigen::Index i = 0; i < batch.size(); ++i) {
    const auto j = static_cast<std::int64_t>(replay.Below(11));
    rb.Get(j, one);
    EXPECT_EQ(batch.obs.col(i), one.obs.col(0)) << i;
    EXPECT_EQ(batch.action.col(i), one.action.col(0)) << i;
    EXPECT_EQ(batch.reward(0, i), one.reward(0, 0)) << i;
    EXPECT_EQ(batch.next_obs.col(i), one.next_obs.col(0)) << i;
    EXPECT_EQ(batch.terminated(0, i), one.terminated(0, 0)) << i;
  }
  EXPECT_TRUE(rng == replay);
}

TEST(ReplayBuffer, SampleIsUniformOverStoredTransitions) {
  // 4 stored in a capacity-8 buffer: only slots 0..3 may appear, each with probability 1/4.
  ReplayBuffer rb(1, 1, 8);
  for (int k = 0; k < 4; ++k) AddNumbered(rb, k);
  ReplayBatch batch(1, 1, 1000);
  Rng rng(3);
  int counts[4] = {0, 0, 0, 0};
  for (int rep = 0; rep < 40; ++rep) {
    rb.Sample(rng, batch);
    for (Eigen::Index i = 0; i < batch.size(); ++i) {
      const int k = static_cast<int>(batch.obs(0, i));
      ASSERT_GE(k, 0);
      ASSERT_LT(k, 4);
      ++counts[k];
    }
  }
  // 40,000 draws: each count ~ Binomial(40000, 1/4), sd ≈ 86.6; 5 sd = 433.
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(counts[k], 10000, 433) << k;
}

TEST(ReplayBuffer, SampleDoesNotAllocate) {
  if (!mnemo::testing::kAllocationCountingAvailable) GTEST_SKIP() << "malloc cannot be counted";
  ReplayBuffer rb(11, 3, 1000);
  for (int k = 0; k < 500; ++k) AddNumbered(rb, k);
  ReplayBatch batch(11, 3, 256);
  Rng rng(1);
  rb.Sample(rng, batch);
  EXPECT_EQ(mnemo::testing::CountAllocations([&] {
              for (int rep = 0; rep < 5; ++rep) rb.Sample(rng, batch);
            }),
            0);
}

TEST(ReplayBuffer, MillionHopperTransitionsFitIn250MB) {
  // Per transition: obs 11 + next_obs 11 + action 3 + reward 1 + terminated 1 floats = 108 bytes.
  const std::size_t bytes = ReplayBuffer::BytesFor(11, 3, 1'000'000);
  EXPECT_EQ(bytes, std::size_t{108} * 1'000'000);
  EXPECT_LT(bytes, std::size_t{250} * 1'000'000);
  ReplayBuffer small(11, 3, 1000);
  EXPECT_EQ(small.bytes(), std::size_t{108} * 1000);
}

TEST(ReplayBuffer, SaveLoadRoundTripIsBitExact) {
  ReplayBuffer rb(3, 2, 7);
  Rng fill(11);
  for (int k = 0; k < 12; ++k) {  // wraps around
    const VectorXd s = VectorXd::NullaryExpr(3, [&] { return fill.Normal(); });
    const VectorXd a = VectorXd::NullaryExpr(2, [&] { return fill.Uniform(-1, 1); });
    const VectorXd n = VectorXd::NullaryExpr(3, [&] { return fill.Normal(); });
    rb.Add(s, a, fill.Normal(), n, fill.Uniform01() < 0.3);
  }
  std::stringstream first;
  rb.Save(first);
  ReplayBuffer copy(3, 2, 7);
  copy.Load(first);
  EXPECT_EQ(copy.size(), rb.size());
  EXPECT_EQ(copy.position(), rb.position());
  EXPECT_EQ(copy.total_added(), rb.total_added());
  std::stringstream second;
  copy.Save(second);
  EXPECT_EQ(first.str(), second.str());
  ReplayBatch a(3, 2, 32), b(3, 2, 32);
  Rng ra(5), rb_rng(5);
  rb.Sample(ra, a);
  copy.Sample(rb_rng, b);
  EXPECT_EQ(a.obs, b.obs);
  EXPECT_EQ(a.action, b.action);
  EXPECT_EQ(a.reward, b.reward);
  EXPECT_EQ(a.next_obs, b.next_obs);
  EXPECT_EQ(a.terminated, b.terminated);
}

TEST(ReplayBuffer, LoadRefusesMismatchesNamingTheField) {
  ReplayBuffer rb(3, 2, 7);
  for (int k = 0; k < 4; ++k) AddNumbered(rb, k);
  std::stringstream saved;
  rb.Save(saved);
  const std::string bytes = saved.str();
  auto load_into = [&](ReplayBuffer& target, const std::string& data) {
    std::istringstream in(data);
    return ErrorOf([&] { target.Load(in); });
  };
  ReplayBuffer other_capacity(3, 2, 8), other_obs(4, 2, 7), other_act(3, 1, 7);
  EXPECT_NE(load_into(other_capacity, bytes).find("replay_buffer.capacity: stored 7"),
            std::string::npos);
  EXPECT_NE(load_into(other_obs, bytes).find("replay_buffer.obs_dim"), std::string::npos);
  EXPECT_NE(load_into(other_act, bytes).find("replay_buffer.action_dim"), std::string::npos);
  EXPECT_NE(load_into(other_obs, "not a buffer").find("replay_buffer.magic"), std::string::npos);
  // A stream cut short in the data leaves the target as it was.
  ReplayBuffer target(3, 2, 7);
  AddNumbered(target, 42);
  EXPECT_NE(load_into(target, bytes.substr(0, bytes.size() - 3)).find("replay_buffer.terminated"),
            std::string::npos);
  EXPECT_EQ(target.size(), 1);
  ReplayBatch one(3, 2, 1);
  target.Get(0, one);
  EXPECT_EQ(one.obs(0, 0), 42.0f);
}

TEST(ReplayBuffer, RefusesBadInputNamingTheField) {
  EXPECT_NE(ErrorOf([] { ReplayBuffer(0, 1, 5); }).find("replay_buffer.obs_dim"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ReplayBuffer(2, 1, 0); }).find("replay_buffer.capacity"),
            std::string::npos);
  ReplayBuffer rb(2, 1, 5);
  ReplayBatch batch(2, 1, 4);
  Rng rng(1);
  EXPECT_NE(ErrorOf([&] { rb.Sample(rng, batch); }).find("replay_buffer.size"), std::string::npos);
  const VectorXd s = VectorXd::Zero(2), a = VectorXd::Zero(1);
  EXPECT_NE(
      ErrorOf([&] { rb.Add(VectorXd::Zero(3), a, 0.0, s, false); }).find("replay_buffer.add.obs"),
      std::string::npos);
  EXPECT_NE(ErrorOf([&] { rb.Add(s, a, std::nan(""), s, false); }).find("replay_buffer.add.reward"),
            std::string::npos);
  EXPECT_EQ(rb.size(), 0);
  AddNumbered(rb, 1);
  ReplayBatch wrong(3, 1, 4);
  EXPECT_NE(ErrorOf([&] { rb.Sample(rng, wrong); }).find("replay_batch.obs"), std::string::npos);
}

}  // namespace
}  // namespace mnemo::agents
