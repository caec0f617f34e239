// MultiAgentVectorEnv (envs/mpe/multi_agent_vector_env.h) over mpe/simple_spread: copy e behaves
// as a lone env seeded with seed + stride·e, the MAPPO worker's auto-reset, and bit-identical
// batches for every thread count.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"
#include "envs/mpe/multi_agent_vector_env.h"
#include "envs/mpe/simple_spread.h"

namespace mnemo::envs {
namespace {

MultiAgentVectorEnv::Factory MpeSpreadFactory() {
  return [](int) { return std::make_unique<SimpleSpread>(); };
}

std::vector<Eigen::MatrixXd> MpeRandomActions(Rng& rng, int num_envs) {
  std::vector<Eigen::MatrixXd> actions(3, Eigen::MatrixXd(num_envs, 1));
  for (Eigen::MatrixXd& a : actions)
    for (int e = 0; e < num_envs; ++e) a(e, 0) = static_cast<double>(rng.Below(5));
  return actions;
}

TEST(MpeVectorEnv, CopyMatchesLoneEnvWithStridedSeedAndAutoReset) {
  const int m = 5;
  MultiAgentVectorEnvOptions options;
  options.num_threads = 2;
  options.seed_stride = 1000;  // MAPPO's seed + 1000·rank
  MultiAgentVectorEnv vec(m, MpeSpreadFactory(), options);
  std::vector<SimpleSpread> lone(m);
  const MultiAgentVectorEnv::ResetResult first = vec.Reset(3);
  for (int e = 0; e < m; ++e) {
    const std::vector<Eigen::VectorXd> obs = lone[e].Reset(3 + 1000 * e);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(first.observations[i].row(e).transpose(), obs[i]);
    EXPECT_EQ(first.states.row(e).transpose(), lone[e].State());
  }
  Rng rng(21);
  for (int t = 1; t <= 60; ++t) {
    const std::vector<Eigen::MatrixXd> actions = MpeRandomActions(rng, m);
    const MultiAgentVectorStepResult s = vec.Step(actions);
    for (int e = 0; e < m; ++e) {
      std::vector<int> a(3);
      for (int i = 0; i < 3; ++i) a[i] = static_cast<int>(actions[i](e, 0));
      MultiAgentStepResult r = lone[e].StepIndices(a);
      const bool done = t % 25 == 0;  // every episode is exactly 25 steps
      EXPECT_EQ(r.done(), done);
      EXPECT_EQ(s.truncated(e), done);
      EXPECT_FALSE(s.terminated(e));
      EXPECT_EQ(s.rewards.row(e).transpose(), r.rewards);
      EXPECT_EQ(s.final_observations[e].has_value(), done);
      if (done) {
        for (int i = 0; i < 3; ++i) EXPECT_EQ((*s.final_observations[e])[i], r.observations[i]);
        r.observations = lone[e].Reset();  // the worker's reset, unseeded: the stream continues
      }
      for (int i = 0; i < 3; ++i)
        EXPECT_EQ(s.observations[i].row(e).transpose(), r.observations[i]);
      EXPECT_EQ(s.states.row(e).transpose(), lone[e].State());
    }
  }
}

TEST(MpeVectorEnv, BitIdenticalForAnyThreadCount) {
  const int m = 7;
  std::vector<std::vector<Eigen::MatrixXd>> runs;
  for (int threads : {1, 2, 3, 7}) {
    MultiAgentVectorEnvOptions options;
    options.num_threads = threads;
    MultiAgentVectorEnv vec(m, MpeSpreadFactory(), options);
    EXPECT_EQ(vec.num_threads(), threads);
    vec.Reset(11);
    Rng rng(5);
    std::vector<Eigen::MatrixXd> trace;
    for (int t = 0; t < 40; ++t) {
      const MultiAgentVectorStepResult s = vec.Step(MpeRandomActions(rng, m));
      trace.push_back(s.rewards);
      trace.push_back(s.states);
    }
    runs.push_back(trace);
  }
  for (std::size_t r = 1; r < runs.size(); ++r)
    for (std::size_t k = 0; k < runs[0].size(); ++k) ASSERT_EQ(runs[r][k], runs[0][k]) << k;
}

TEST(MpeVectorEnv, BadActionsNameTheCopyAndStepNothing) {
  MultiAgentVectorEnv vec(3, MpeSpreadFactory(), {});
  EXPECT_THROW(vec.Step(std::vector<Eigen::MatrixXd>(3, Eigen::MatrixXd::Zero(3, 1))),
               InvalidArgument);  // before Reset
  vec.Reset(0);
  std::vector<Eigen::MatrixXd> actions(3, Eigen::MatrixXd::Zero(3, 1));
  actions[1](2, 0) = 7.0;
  try {
    vec.Step(actions);
    ADD_FAILURE() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("copy 2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("agent 1"), std::string::npos) << e.what();
  }
  for (int e = 0; e < 3; ++e) EXPECT_EQ(static_cast<SimpleSpread&>(vec.env(e)).current_step(), 0);
  EXPECT_THROW(vec.Step(std::vector<Eigen::MatrixXd>(2, Eigen::MatrixXd::Zero(3, 1))),
               InvalidArgument);
  EXPECT_THROW(vec.Step(std::vector<Eigen::MatrixXd>(3, Eigen::MatrixXd::Zero(2, 1))),
               InvalidArgument);
  EXPECT_THROW(MultiAgentVectorEnv(0, MpeSpreadFactory(), {}), InvalidArgument);
  // A copy that fails inside its step is reported by index, with its type.
  static_cast<SimpleSpread&>(vec.env(1))
      .SetState({Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 1)},
                std::vector<Eigen::Vector2d>(3, Eigen::Vector2d::Zero()),
                std::vector<Eigen::Vector2d>(3, Eigen::Vector2d::Zero()));
  try {
    vec.Step(std::vector<Eigen::MatrixXd>(3, Eigen::MatrixXd::Zero(3, 1)));
    ADD_FAILURE() << "no throw";
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("copy 1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(vec.Step(std::vector<Eigen::MatrixXd>(3, Eigen::MatrixXd::Zero(3, 1))),
               InvalidArgument);  // needs a Reset after a failure
}

}  // namespace
}  // namespace mnemo::envs
