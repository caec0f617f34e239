// DDPG (agents/ddpg/ddpg.h): the one-critic target against the formula in double, termination vs
// truncation, the (optionally delayed) cadence, the critic and actor steps, the actor gradient
// against central differences, the Mnemo-G seam, determinism, exact resume, option validation,
// the exploration schedule and no allocation in an update.
#include "agents/ddpg/ddpg.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "agents/buffers/replay_buffer.h"
#include "tests/agents/actor_critic_reference.h"
#include "tests/agents/allocation_counting.h"

namespace mnemo::agents {
namespace {

using Eigen::MatrixXf;
using Eigen::VectorXd;
using mnemo::testing::BitsEqual;
using mnemo::testing::ForwardDouble;
using mnemo::testing::InvalidArgumentOf;
using mnemo::testing::QDouble;
using mnemo::testing::RandomBatch;

constexpr int kObs = 3;
const VectorXd kLow = (VectorXd(2) << -2.0, -1.0).finished();
const VectorXd kHigh = (VectorXd(2) << 2.0, 3.0).finished();

DDPGOptions Small(std::vector<int> hidden = {8, 8}, int batch = 16) {
  DDPGOptions o = DDPGOptions::CleanRLDefaults();
  o.actor_hidden = hidden;
  o.critic_hidden = hidden;
  o.batch_size = batch;
  return o;
}

std::vector<Eigen::VectorXf> AllParams(DDPG& a) {
  return {a.actor().params(), a.actor_target().params(), a.qf1().params(), a.qf1_target().params()};
}

TEST(DDPG, TargetIsRewardPlusDiscountedTargetQ) {
  DDPGOptions o = Small();
  o.gamma = 0.95;
  Rng init(1), data(2), rng(3);
  DDPG agent(kObs, kLow, kHigh, o, init);
  const ReplayBatch batch = RandomBatch(kObs, kLow, kHigh, 16, data, 0.3);
  VectorXd y(16);
  for (int i = 0; i < 16; ++i) {
    const VectorXd sn = batch.next_obs.col(i).cast<double>();
    const double q = QDouble(agent.qf1_target(), sn, ForwardDouble(agent.actor_target(), sn));
    y[i] = batch.reward(0, i) + 0.95 * (1.0 - batch.terminated(0, i)) * q;
  }
  Rng before = rng;
  agent.Update(batch, rng);
  EXPECT_TRUE(rng == before) << "DDPG's update draws nothing";
  ASSERT_GT(batch.terminated.sum(), 0.0f);
  for (int i = 0; i < 16; ++i) {
    if (batch.terminated(0, i) == 1.0f) {
      EXPECT_EQ(agent.last_targets()(0, i), batch.reward(0, i)) << "no bootstrap at a terminal";
    }
    EXPECT_NEAR(agent.last_targets()(0, i), y[i], 1e-5 * std::max(1.0, std::abs(y[i]))) << i;
  }
}

TEST(DDPG, TruncatedTransitionsBootstrap) {
  Rng init(4), rng(5);
  DDPG agent(kObs, kLow, kHigh, Small(), init);
  ReplayBuffer rb(kObs, 2, 4);
  envs::StepResult end;
  end.observation = VectorXd::Constant(kObs, 0.7);
  end.reward = -1.0;
  end.truncated = true;
  rb.Add(VectorXd::Zero(kObs), VectorXd::Zero(2), end);
  ReplayBatch batch(kObs, 2, 16);
  rb.Sample(rng, batch);
  agent.Update(batch, rng);
  const double q = QDouble(agent.qf1_target(), end.observation,
                           ForwardDouble(agent.actor_target(), end.observation));
  for (int i = 0; i < 16; ++i) EXPECT_NEAR(agent.last_targets()(0, i), -1.0 + 0.99 * q, 1e-5);
}

TEST(DDPG, ActorAndTargetsChangeOnlyEveryPolicyFrequencyUpdate) {
  for (int d : {1, 2}) {
    DDPGOptions o = Small();
    o.policy_frequency = d;
    Rng init(6), data(7), rng(8);
    DDPG agent(kObs, kLow, kHigh, o, init);
    for (int n = 1; n <= 5; ++n) {
      const auto before = AllParams(agent);
      const DDPGUpdateStats stats = agent.Update(RandomBatch(kObs, kLow, kHigh, 16, data), rng);
      const auto after = AllParams(agent);
      const bool delayed_step = n % d == 0;
      EXPECT_EQ(stats.actor_updated, delayed_step);
      for (int k = 0; k < 4; ++k)
        EXPECT_EQ(!BitsEqual(before[k], after[k]), k == 2 || delayed_step)
            << "net " << k << " d " << d << " n " << n;
    }
  }
}

TEST(DDPG, CriticLossDecreasesOnAFixedBatch) {
  DDPGOptions o = Small({32, 32}, 32);
  o.tau = 0.0;
  o.policy_frequency = 1'000'000;
  o.critic_optimizer.learning_rate = 1e-3;
  Rng init(9), data(10), rng(11);
  DDPG agent(kObs, kLow, kHigh, o, init);
  const ReplayBatch batch = RandomBatch(kObs, kLow, kHigh, 32, data);
  const DDPGUpdateStats first = agent.Update(batch, rng);
  DDPGUpdateStats last;
  for (int k = 0; k < 400; ++k) last = agent.Update(batch, rng);
  EXPECT_LT(last.qf1_loss, 0.25 * first.qf1_loss);
}

TEST(DDPG, ActorStepIncreasesQOfThePolicyAndMatchesCentralDifferences) {
  DDPGOptions o = Small({4, 3}, 6);
  o.actor_optimizer.learning_rate = 1e-4;
  Rng init(12), data(13);
  DDPG agent(kObs, kLow, kHigh, o, init);
  const ReplayBatch batch = RandomBatch(kObs, kLow, kHigh, 6, data);
  auto loss = [&](const VectorXd& theta) {
    double sum = 0.0;
    for (Eigen::Index i = 0; i < 6; ++i) {
      const VectorXd s = batch.obs.col(i).cast<double>();
      sum += QDouble(agent.qf1(), s, ForwardDouble(agent.actor(), theta, s));
    }
    return -sum / 6.0;
  };
  agent.ComputeActorGradient(batch.obs);
  const VectorXd analytic = agent.actor().grads().cast<double>();
  const VectorXd theta = agent.actor().params().cast<double>();
  for (Eigen::Index k = 0; k < theta.size(); ++k) {
    VectorXd tp = theta, tm = theta;
    tp[k] += 1e-6;
    tm[k] -= 1e-6;
    const double numeric = (loss(tp) - loss(tm)) / 2e-6;
    EXPECT_NEAR(analytic[k], numeric, 1e-5 + 1e-3 * std::abs(numeric)) << k;
  }
  const double before = loss(theta);
  agent.UpdateActor(batch.obs);
  EXPECT_LT(loss(agent.actor().params().cast<double>()), before) << "−Q falls, Q rises";
}

class IdentityTransform : public ActionGradientTransform {
 public:
  void Apply(const Eigen::Ref<const MatrixXf>&,
             const Eigen::Ref<const MatrixXf>& actions,
             Eigen::Ref<MatrixXf> grads,
             CriticProbe& critic,
             std::int64_t index) override {
    indices.push_back(index);
    q_.resize(1, actions.cols());
    g_.resize(actions.rows(), actions.cols());
    critic.Evaluate(actions, q_, g_);  // the same point again: the same gradients
    grads = g_;
  }
  std::vector<std::int64_t> indices;

 private:
  MatrixXf q_, g_;
};

TEST(DDPG, IdentityTransformGivesBitIdenticalResultsToNone) {
  IdentityTransform identity;
  std::vector<std::vector<Eigen::VectorXf>> results;
  for (ActionGradientTransform* t : {static_cast<ActionGradientTransform*>(nullptr),
                                     static_cast<ActionGradientTransform*>(&identity)}) {
    Rng init(14), data(15), rng(16);
    DDPG agent(kObs, kLow, kHigh, Small(), init);
    for (int n = 0; n < 6; ++n) agent.Update(RandomBatch(kObs, kLow, kHigh, 16, data), rng, t);
    results.push_back(AllParams(agent));
  }
  for (int k = 0; k < 4; ++k) EXPECT_TRUE(BitsEqual(results[0][k], results[1][k])) << k;
  EXPECT_EQ(identity.indices, (std::vector<std::int64_t>{0, 1, 2}));  // d = 2: updates 2, 4, 6
}

void RunUpdates(DDPG& agent, Rng& data, Rng& rng, int updates) {
  VectorXd action(2);
  for (int n = 0; n < updates; ++n) {
    const ReplayBatch batch = RandomBatch(kObs, kLow, kHigh, 16, data);
    agent.Update(batch, rng);
    agent.Explore(batch.obs.col(0).cast<double>(), rng, action);
  }
}

TEST(DDPG, SameSeedsSameBitsAndSaveLoadContinueMatchesAnUninterruptedRun) {
  Rng init(17), data(18), rng(19);
  DDPG agent(kObs, kLow, kHigh, Small(), init);
  RunUpdates(agent, data, rng, 5);
  std::stringstream checkpoint;
  agent.Save(checkpoint);
  const std::string data_state = data.Save(), rng_state = rng.Save();
  RunUpdates(agent, data, rng, 7);

  Rng init_same(17), data_same(18), rng_same(19);
  DDPG twin(kObs, kLow, kHigh, Small(), init_same);
  RunUpdates(twin, data_same, rng_same, 12);

  Rng other_init(98);
  DDPG resumed(kObs, kLow, kHigh, Small(), other_init);
  ASSERT_FALSE(BitsEqual(resumed.actor().params(), twin.actor().params()));
  resumed.Load(checkpoint);
  Rng data2, rng2;
  data2.Restore(data_state);
  rng2.Restore(rng_state);
  RunUpdates(resumed, data2, rng2, 7);

  const auto a = AllParams(agent), b = AllParams(resumed), c = AllParams(twin);
  for (int k = 0; k < 4; ++k) {
    EXPECT_TRUE(BitsEqual(a[k], b[k])) << k;
    EXPECT_TRUE(BitsEqual(a[k], c[k])) << k;
  }
  std::stringstream sa, sb;
  agent.Save(sa);
  resumed.Save(sb);
  EXPECT_EQ(sa.str(), sb.str());
  // Another architecture is refused, naming the field, and nothing changes.
  Rng init3(1);
  DDPG wider(kObs, kLow, kHigh, Small({8, 9}), init3);
  const Eigen::VectorXf before = wider.actor().params();
  std::istringstream in(sa.str());
  EXPECT_NE(InvalidArgumentOf([&] { wider.Load(in); }).find("hidden[1]"), std::string::npos);
  EXPECT_TRUE(BitsEqual(wider.actor().params(), before));
}

TEST(DDPG, BadOptionsAreRefusedNamingTheField) {
  struct Case {
    const char* field;
    void (*edit)(DDPGOptions&);
  };
  const Case cases[] = {
      {"ddpg.gamma", [](DDPGOptions& o) { o.gamma = -0.5; }},
      {"ddpg.tau", [](DDPGOptions& o) { o.tau = 2.0; }},
      {"ddpg.policy_frequency", [](DDPGOptions& o) { o.policy_frequency = -1; }},
      {"ddpg.exploration_noise_final", [](DDPGOptions& o) { o.exploration_noise_final = -1.0; }},
      {"ddpg.actor_hidden[0]", [](DDPGOptions& o) { o.actor_hidden = {0}; }},
      {"ddpg.critic_optimizer", [](DDPGOptions& o) { o.critic_optimizer.eps = -1.0; }},
      {"ddpg.batch_size", [](DDPGOptions& o) { o.batch_size = -3; }},
  };
  for (const Case& c : cases) {
    DDPGOptions o = Small();
    c.edit(o);
    EXPECT_NE(InvalidArgumentOf([&] { o.Validate(); }).find(c.field), std::string::npos) << c.field;
    Rng init(1);
    EXPECT_THROW(DDPG(kObs, kLow, kHigh, o, init), InvalidArgument) << c.field;
  }
  for (const DDPGOptions& o : {DDPGOptions::CleanRLDefaults(), DDPGOptions::PaperDefaults()})
    EXPECT_NO_THROW(o.Validate());
}

TEST(DDPG, ExplorationScheduleIsLinearFromStartToFinal) {
  const DDPGOptions paper = DDPGOptions::PaperDefaults();  // XuanCe 0.5 → 0.1
  EXPECT_DOUBLE_EQ(paper.ExplorationSigma(0.0), 0.5);
  EXPECT_DOUBLE_EQ(paper.ExplorationSigma(0.5), 0.3);
  EXPECT_DOUBLE_EQ(paper.ExplorationSigma(1.0), 0.1);
  EXPECT_DOUBLE_EQ(paper.ExplorationSigma(2.0), 0.1);
  EXPECT_DOUBLE_EQ(DDPGOptions::CleanRLDefaults().ExplorationSigma(0.7), 0.1);
  // σ = 0 exploration is the deterministic action.
  Rng init(20), rng(21);
  DDPG agent(kObs, kLow, kHigh, Small(), init);
  const VectorXd s = VectorXd::Constant(kObs, 0.3);
  VectorXd a(2), e(2);
  agent.Act(s, a);
  agent.Explore(s, 0.0, rng, e);
  EXPECT_EQ(a, e);
}

TEST(DDPG, UpdateStepDoesNotAllocate) {
  if (!mnemo::testing::kAllocationCountingAvailable) GTEST_SKIP() << "malloc cannot be counted";
  DDPGOptions o = DDPGOptions::CleanRLDefaults();
  o.actor_hidden = o.critic_hidden = {64, 64};
  const VectorXd low = VectorXd::Constant(1, -2.0), high = -low;
  Rng init(22), rng(23), data(24);
  DDPG agent(3, low, high, o, init);
  ReplayBuffer rb(3, 1, 500);
  for (int k = 0; k < 300; ++k)
    rb.Add(VectorXd::Random(3), VectorXd::Random(1), data.Normal(), VectorXd::Random(3), false);
  ReplayBatch batch(3, 1, o.batch_size);
  VectorXd s = VectorXd::Zero(3), a(1);
  const long allocations = mnemo::testing::CountAllocations([&] {
    for (int n = 0; n < 4; ++n) {
      rb.Sample(rng, batch);
      agent.Update(batch, rng);
      agent.Explore(s, rng, a);
    }
  });
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(agent.num_actor_updates(), 2);
}

}  // namespace
}  // namespace mnemo::agents
