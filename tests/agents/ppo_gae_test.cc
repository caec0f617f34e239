// agents/ppo/gae and rollout_buffer: GAE(γ, λ) on hand-computed rollouts (terminated, truncated,
// rollout end, several envs), its Monte-Carlo limit, and the buffer's layout, permutation and
// save/load.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include "agents/ppo/gae.h"
#include "agents/ppo/rollout_buffer.h"
#include "core/errors.h"
#include "core/rng.h"

namespace mnemo::agents {
namespace {

// One env, T = 3: r = (1, 2, 3), V = (10, 20, 30), V(s_T) = 40, γ = λ = 0.5 (γλ = 0.25).
RolloutBuffer ThreeStepRollout() {
  RolloutBuffer buf(3, 1, 1, 1);
  buf.mutable_rewards() << 1, 2, 3;
  buf.mutable_values() << 10, 20, 30;
  buf.last_values() << 40;
  buf.mutable_final_values() << 1e6f, 1e6f, 1e6f;  // read only at a truncation
  return buf;
}

void ExpectRow(const Eigen::MatrixXf& got, std::vector<float> expected, const char* what) {
  ASSERT_EQ(got.cols(), static_cast<Eigen::Index>(expected.size()));
  for (std::size_t k = 0; k < expected.size(); ++k)
    EXPECT_FLOAT_EQ(got(0, static_cast<Eigen::Index>(k)), expected[k]) << what << "[" << k << "]";
}

TEST(PPOGae, RolloutEndBootstrapsTheLastValue) {
  RolloutBuffer buf = ThreeStepRollout();
  buf.ComputeAdvantages(0.5, 0.5);
  // δ2 = 3 + ½·40 − 30 = −7;  δ1 = 2 + ½·30 − 20 = −3;  δ0 = 1 + ½·20 − 10 = 1
  // A2 = −7, A1 = −3 + ¼(−7) = −4.75, A0 = 1 + ¼(−4.75) = −0.1875
  ExpectRow(buf.advantages(), {-0.1875f, -4.75f, -7.0f}, "A");
  ExpectRow(buf.returns(), {9.8125f, 15.25f, 23.0f}, "R");
}

TEST(PPOGae, TerminatedStepIsNotBootstrapped) {
  RolloutBuffer buf = ThreeStepRollout();
  buf.mutable_terminated() << 0, 1, 0;
  buf.ComputeAdvantages(0.5, 0.5);
  // δ1 = 2 + 0 − 20 = −18 and no credit across the reset: A1 = −18, A0 = 1 + ¼(−18) = −3.5
  ExpectRow(buf.advantages(), {-3.5f, -18.0f, -7.0f}, "A");
  ExpectRow(buf.returns(), {6.5f, 2.0f, 23.0f}, "R");
}

TEST(PPOGae, TruncatedStepBootstrapsItsFinalObservation) {
  RolloutBuffer buf = ThreeStepRollout();
  buf.mutable_truncated() << 0, 1, 0;
  buf.mutable_final_values() << 1e6f, 100, 1e6f;
  buf.ComputeAdvantages(0.5, 0.5);
  // δ1 = 2 + ½·100 − 20 = 32, no credit across the reset: A1 = 32, A0 = 1 + ¼·32 = 9
  ExpectRow(buf.advantages(), {9.0f, 32.0f, -7.0f}, "A");
}

TEST(PPOGae, TerminatedWinsOverTruncatedAndTheLastStepMayEnd) {
  RolloutBuffer buf = ThreeStepRollout();
  buf.mutable_terminated() << 0, 1, 0;
  buf.mutable_truncated() << 0, 1, 1;
  buf.mutable_final_values() << 1e6f, 1e6f, 8;
  buf.ComputeAdvantages(0.5, 0.5);
  // t = 2 truncated: δ2 = 3 + ½·8 − 30 = −23 (V(s_T) = 40 unused); t = 1 as terminated
  ExpectRow(buf.advantages(), {-3.5f, -18.0f, -23.0f}, "A");
}

TEST(PPOGae, EnvsAreIndependentInTheFlatLayout) {
  // Env 0 is the terminated rollout, env 1 the truncated one, interleaved at column t·2 + e.
  RolloutBuffer buf(3, 2, 1, 1);
  buf.mutable_rewards() << 1, 1, 2, 2, 3, 3;
  buf.mutable_values() << 10, 10, 20, 20, 30, 30;
  buf.last_values() << 40, 40;
  buf.mutable_terminated() << 0, 0, 1, 0, 0, 0;
  buf.mutable_truncated() << 0, 0, 0, 1, 0, 0;
  buf.mutable_final_values() << 0, 0, 0, 100, 0, 0;
  buf.ComputeAdvantages(0.5, 0.5);
  ExpectRow(buf.advantages(), {-3.5f, 9.0f, -18.0f, 32.0f, -7.0f, -7.0f}, "A");
}

TEST(PPOGae, GammaAndLambdaOneGiveMonteCarloReturns) {
  // With γ = λ = 1 and no ending, R_t = Σ_{k >= t} r_k + V(s_T) whatever V(s_t) is.
  Rng rng(4);
  const int t_steps = 7;
  RolloutBuffer buf(t_steps, 1, 1, 1);
  for (int t = 0; t < t_steps; ++t) {
    buf.rewards(t)(0, 0) = static_cast<float>(rng.Uniform(-1, 1));
    buf.values(t)(0, 0) = static_cast<float>(rng.Uniform(-5, 5));
  }
  buf.last_values() << 2.5f;
  buf.ComputeAdvantages(1.0, 1.0);
  for (int t = 0; t < t_steps; ++t) {
    double tail = 2.5;
    for (int k = t; k < t_steps; ++k) tail += buf.rewards()(0, k);
    EXPECT_NEAR(buf.returns()(0, t), tail, 1e-5) << "t = " << t;
  }
}

TEST(PPORolloutBuffer, StepViewsAreTheFlatColumns) {
  RolloutBuffer buf(4, 3, 2, 1);
  for (int t = 0; t < 4; ++t)
    for (int e = 0; e < 3; ++e) {
      buf.obs(t).col(e) << static_cast<float>(t), static_cast<float>(e);
      buf.rewards(t)(0, e) = static_cast<float>(10 * t + e);
    }
  for (int t = 0; t < 4; ++t)
    for (int e = 0; e < 3; ++e) {
      EXPECT_EQ(buf.obs()(0, t * 3 + e), t);
      EXPECT_EQ(buf.obs()(1, t * 3 + e), e);
      EXPECT_EQ(buf.rewards()(0, t * 3 + e), 10 * t + e);
    }
}

TEST(PPORolloutBuffer, ShuffleDrawsUniformPermutationsFromTheRng) {
  RolloutBuffer buf(3, 1, 1, 1);
  Rng rng(8);
  std::map<std::vector<int>, int> counts;
  const int draws = 6000;
  for (int k = 0; k < draws; ++k) {
    buf.Shuffle(rng);
    counts[buf.indices()]++;
  }
  ASSERT_EQ(counts.size(), 6u);  // every permutation of 3 occurs, nothing else
  for (const auto& [perm, c] : counts) {
    std::vector<int> sorted = perm;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(sorted, (std::vector<int>{0, 1, 2}));
    // 1/6 each, within 5 standard errors
    EXPECT_NEAR(c / static_cast<double>(draws), 1.0 / 6,
                5 * std::sqrt((1.0 / 6) * (5.0 / 6) / draws));
  }
  // The permutation depends on the Rng's state alone, not on the previous permutation.
  RolloutBuffer a(5, 4, 1, 1), b(5, 4, 1, 1);
  Rng ra(3);
  a.Shuffle(ra);
  Rng rb = ra;
  a.Shuffle(ra);
  b.Shuffle(rb);
  EXPECT_EQ(a.indices(), b.indices());
}

TEST(PPORolloutBuffer, SaveLoadRoundTripIsBitExactAndChecksTheShape) {
  Rng rng(12);
  RolloutBuffer buf(3, 2, 2, 1);
  for (Eigen::MatrixXf* m : {&buf.mutable_obs(), &buf.mutable_actions(), &buf.mutable_rewards(),
                             &buf.mutable_values(), &buf.mutable_log_probs()})
    for (Eigen::Index i = 0; i < m->size(); ++i) m->data()[i] = static_cast<float>(rng.Normal());
  buf.mutable_truncated()(0, 3) = 1;
  buf.last_values() << 0.25f, -0.5f;
  buf.ComputeAdvantages(0.9, 0.8);
  buf.Shuffle(rng);
  std::stringstream s;
  buf.Save(s);
  RolloutBuffer copy(3, 2, 2, 1);
  copy.Load(s);
  std::stringstream s2;
  copy.Save(s2);
  EXPECT_EQ(s.str(), s2.str());
  EXPECT_EQ(copy.indices(), buf.indices());
  EXPECT_EQ(copy.advantages(), buf.advantages());
  RolloutBuffer other(3, 2, 3, 1);
  std::stringstream s3(s.str());
  try {
    other.Load(s3);
    ADD_FAILURE() << "loaded another shape";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("rollout_buffer.obs_dim"), std::string::npos) << e.what();
  }
  EXPECT_THROW(RolloutBuffer(0, 1, 1, 1), InvalidArgument);
}

}  // namespace
}  // namespace mnemo::agents
