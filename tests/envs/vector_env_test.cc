// VectorEnv (envs/vector_env.h): equal to stepping the copies one by one for any thread count,
// Gymnasium's seeding, same-step auto-reset, and errors propagated with the copy index.
#include "envs/vector_env.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"
#include "envs/registry.h"
#include "envs/wrappers/record_episode_statistics.h"
#include "envs/wrappers/time_limit.h"
#include "tests/envs/env_testing.h"
#include "tests/envs/fake_env.h"

namespace mnemo::envs {
namespace {

using testing::FakeEnv;

// Copy i of the fake vector env: terminates at t = 3 + i, truncated at 5 by its TimeLimit, so
// copy 0 terminates at 3, copy 1 at 4, copy 2 is terminated and truncated at 5, copy 3 only
// truncated at 5.
std::unique_ptr<Env> FakeCopy(int i) {
  return std::make_unique<RecordEpisodeStatistics>(
      std::make_unique<TimeLimit>(std::make_unique<FakeEnv>(3 + i), 5));
}

VectorEnv::Factory HopperCopies() {
  // A narrow healthy angle range and a short limit: episodes end both ways within the test.
  return [](int) {
    return Make("Hopper-v4",
                {{"max_episode_steps", 25.0}, {"healthy_angle_range", Range{-0.1, 0.1}}});
  };
}

// The definition: the copies, each stepped on its own, in index order, with same-step auto-reset.
struct OneByOne {
  std::vector<std::unique_ptr<Env>> envs;

  OneByOne(int n, const VectorEnv::Factory& factory) {
    for (int i = 0; i < n; ++i) envs.push_back(factory(i));
  }
  Eigen::MatrixXd Reset(std::optional<std::uint64_t> seed) {
    Eigen::MatrixXd obs(envs.size(), envs[0]->observation_space().dim());
    for (size_t i = 0; i < envs.size(); ++i)
      obs.row(i) =
          envs[i]->Reset(seed ? std::optional<std::uint64_t>(*seed + i) : std::nullopt).transpose();
    return obs;
  }
  VectorStepResult Step(const Eigen::MatrixXd& actions) {
    const int n = static_cast<int>(envs.size());
    VectorStepResult r;
    r.observations.resize(n, envs[0]->observation_space().dim());
    r.rewards.resize(n);
    r.terminated.resize(n);
    r.truncated.resize(n);
    r.infos.resize(n);
    r.final_observation.resize(n);
    r.final_info.resize(n);
    for (int i = 0; i < n; ++i) {
      StepResult s = envs[i]->Step(actions.row(i).transpose());
      r.rewards(i) = s.reward;
      r.terminated(i) = s.terminated;
      r.truncated(i) = s.truncated;
      if (s.terminated || s.truncated) {
        r.final_observation[i] = s.observation;
        r.final_info[i] = s.info;
        r.observations.row(i) = envs[i]->Reset().transpose();
      } else {
        r.observations.row(i) = s.observation.transpose();
        r.infos[i] = s.info;
      }
    }
    return r;
  }
};

void ExpectSame(const VectorStepResult& a, const VectorStepResult& b, int step) {
  ASSERT_EQ(a.observations, b.observations) << "step " << step;
  ASSERT_EQ(a.rewards, b.rewards) << "step " << step;
  ASSERT_TRUE((a.terminated == b.terminated).all()) << "step " << step;
  ASSERT_TRUE((a.truncated == b.truncated).all()) << "step " << step;
  ASSERT_EQ(a.infos, b.infos) << "step " << step;
  ASSERT_EQ(a.final_observation, b.final_observation) << "step " << step;
  ASSERT_EQ(a.final_info, b.final_info) << "step " << step;
}

Eigen::MatrixXd RandomActions(Rng& rng, int n, const Space& space) {
  Eigen::MatrixXd a(n, space.dim());
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < space.dim(); ++j) a(i, j) = rng.Uniform(space.low()(j), space.high()(j));
  return a;
}

// Runs `steps` steps of the vector env and of the one-by-one reference side by side; returns the
// numbers of terminated and of truncated-only endings seen.
std::pair<int, int> ExpectEqualsOneByOne(const VectorEnv::Factory& factory,
                                         int n,
                                         int num_threads,
                                         int steps) {
  VectorEnv vec(n, factory, {num_threads});
  OneByOne ref(n, factory);
  EXPECT_EQ(vec.num_threads(), std::min(num_threads, n));
  EXPECT_EQ(vec.Reset(17), ref.Reset(17));
  Rng rng(23);
  int terminated = 0, truncated = 0;
  for (int t = 0; t < steps; ++t) {
    const Eigen::MatrixXd actions = RandomActions(rng, n, vec.single_action_space());
    const VectorStepResult a = vec.Step(actions), b = ref.Step(actions);
    ExpectSame(a, b, t);
    if (::testing::Test::HasFatalFailure()) return {terminated, truncated};
    terminated += static_cast<int>(a.terminated.count());
    truncated += static_cast<int>((a.truncated && !a.terminated).count());
  }
  EXPECT_EQ(vec.Reset(), ref.Reset(std::nullopt));  // unseeded resets continue the generators
  return {terminated, truncated};
}

TEST(VectorEnv, HopperEqualsSteppingTheCopiesOneByOneForAnyThreadCount) {
  for (const int threads : {1, 2, 4}) {
    SCOPED_TRACE("num_threads = " + std::to_string(threads));
    const auto [terminated, truncated] = ExpectEqualsOneByOne(HopperCopies(), 4, threads, 120);
    EXPECT_GT(terminated, 0);  // both kinds of ending were exercised
    EXPECT_GT(truncated, 0);
  }
}

TEST(VectorEnv, FakeEnvEqualsSteppingTheCopiesOneByOneForAnyThreadCount) {
  for (const int threads : {1, 2, 4}) {
    SCOPED_TRACE("num_threads = " + std::to_string(threads));
    const auto [terminated, truncated] = ExpectEqualsOneByOne(FakeCopy, 5, threads, 60);
    EXPECT_GT(terminated, 0);
    EXPECT_GT(truncated, 0);
  }
}

TEST(VectorEnv, DefaultThreadCountIsCappedByTheNumberOfCopies) {
  const int hardware = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  EXPECT_EQ(VectorEnv(3, FakeCopy).num_threads(), std::min(3, hardware));
  EXPECT_EQ(VectorEnv(1, FakeCopy).num_threads(), 1);
  EXPECT_EQ(VectorEnv(2, FakeCopy, {8}).num_threads(), 2);
}

TEST(VectorEnv, ResetSeedsCopyIWithSeedPlusI) {
  VectorEnv vec(4, FakeCopy, {2});
  const Eigen::MatrixXd obs = vec.Reset(100);
  for (int i = 0; i < 4; ++i) {
    auto single = FakeCopy(i);
    EXPECT_EQ(Eigen::VectorXd(obs.row(i).transpose()), single->Reset(100 + i)) << i;
  }
  // Distinct seeds give distinct copies.
  EXPECT_NE(obs.row(0), obs.row(1));
}

// Same-step auto-reset: the row is the new episode's first observation, the last observation and
// info of the ended episode are kept, terminated and truncated stay distinct.
TEST(VectorEnv, AutoResetKeepsTheFinalObservationAndTheTwoFlagsApart) {
  VectorEnv vec(4, FakeCopy, {4});
  vec.Reset(0);
  std::vector<int> episode_step(4, 0);
  Eigen::MatrixXd actions(4, 2);
  actions.col(0).setConstant(0.25);
  actions.col(1).setConstant(-0.5);
  for (int t = 0; t < 12; ++t) {
    const VectorStepResult r = vec.Step(actions);
    for (int i = 0; i < 4; ++i) {
      SCOPED_TRACE("step " + std::to_string(t) + " copy " + std::to_string(i));
      const int k = ++episode_step[i];  // steps into copy i's episode
      const bool terminated = k == 3 + i, truncated = k == 5;
      ASSERT_EQ(r.terminated(i), terminated);
      ASSERT_EQ(r.truncated(i), truncated);
      if (terminated || truncated) {
        ASSERT_TRUE(r.final_observation[i].has_value());
        ASSERT_TRUE(r.final_info[i].has_value());
        EXPECT_EQ((*r.final_observation[i])(1), k);  // the finished episode's last observation
        EXPECT_EQ(r.final_info[i]->at("t"), k);      // and its info, with the episode statistics
        EXPECT_EQ(r.final_info[i]->at("episode_length"), k);
        EXPECT_EQ(r.observations(i, 1), 0.0);  // the new episode's first observation
        EXPECT_EQ(r.observations(i, 2), 0.0);
        EXPECT_TRUE(r.infos[i].empty());  // the reset's info
        episode_step[i] = 0;
      } else {
        EXPECT_FALSE(r.final_observation[i].has_value());
        EXPECT_FALSE(r.final_info[i].has_value());
        EXPECT_EQ(r.observations(i, 1), k);
        EXPECT_EQ(r.infos[i].at("t"), k);
      }
    }
  }
  EXPECT_EQ(vec.Reset(0), OneByOne(4, FakeCopy).Reset(0));
}

TEST(VectorEnv, BadActionNamesTheCopyAndStepsNoCopy) {
  VectorEnv vec(3, HopperCopies(), {3});
  OneByOne ref(3, HopperCopies());
  vec.Reset(4);
  ref.Reset(4);
  Eigen::MatrixXd actions = Eigen::MatrixXd::Constant(3, 3, 0.2);
  ExpectSame(vec.Step(actions), ref.Step(actions), 0);
  std::vector<Eigen::VectorXd> states;
  for (int i = 0; i < 3; ++i) states.push_back(testing::AsMujoco(vec.env(i)).StateVector());
  Eigen::MatrixXd bad = actions;
  bad(1, 2) = std::nan("");
  try {
    vec.Step(bad);
    ADD_FAILURE() << "a NaN action was accepted";
  } catch (const InvalidArgument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("copy 1"), std::string::npos) << message;
    EXPECT_NE(message.find("action[2]"), std::string::npos) << message;
  }
  EXPECT_THROW(vec.Step(Eigen::MatrixXd::Zero(2, 3)), InvalidArgument);
  EXPECT_THROW(vec.Step(Eigen::MatrixXd::Zero(3, 4)), InvalidArgument);
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(testing::AsMujoco(vec.env(i)).StateVector(), states[i]) << "copy " << i;
  // Nothing was stepped, so the two still agree.
  ExpectSame(vec.Step(actions), ref.Step(actions), 1);
}

TEST(VectorEnv, ExceptionInsideACopyPropagatesWithItsIndexWithoutDeadlock) {
  VectorEnv vec(6, FakeCopy, {4});
  Eigen::MatrixXd actions = Eigen::MatrixXd::Constant(6, 2, 0.1);
  for (int round = 0; round < 30; ++round) {
    vec.Reset(round);
    vec.Step(actions);
    Eigen::MatrixXd failing = actions;
    const int row = round % 6;
    failing(row, 0) = FakeEnv::kThrowRuntime;
    try {
      vec.Step(failing);
      ADD_FAILURE() << "no exception";
    } catch (const std::runtime_error& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("copy " + std::to_string(row)), std::string::npos) << message;
      EXPECT_NE(message.find("fake task failure"), std::string::npos) << message;
    }
    // The batch is now inconsistent: Step refuses until the next Reset.
    EXPECT_THROW(vec.Step(actions), InvalidArgument);
  }
  // Two failing copies: the lowest index is reported, an InvalidArgument keeps its type.
  vec.Reset(1);
  Eigen::MatrixXd failing = actions;
  failing(4, 0) = FakeEnv::kThrowRuntime;
  failing(2, 0) = FakeEnv::kThrowInvalid;
  try {
    vec.Step(failing);
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("copy 2"), std::string::npos) << e.what();
  }
  // And the pool still works, with the same results as the one-by-one reference.
  OneByOne ref(6, FakeCopy);
  EXPECT_EQ(vec.Reset(3), ref.Reset(3));
  for (int t = 0; t < 10; ++t) ExpectSame(vec.Step(actions), ref.Step(actions), t);
}

TEST(VectorEnv, RejectsBadConstructionAndStepBeforeReset) {
  const auto message = [](auto&& f) -> std::string {
    try {
      f();
    } catch (const InvalidArgument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message([] { VectorEnv(0, FakeCopy); }).find("num_envs"), std::string::npos);
  EXPECT_NE(message([] { VectorEnv(2, FakeCopy, {-1}); }).find("num_threads"), std::string::npos);
  EXPECT_NE(message([] {
              VectorEnv(2, [](int i) -> std::unique_ptr<Env> {
                if (i == 0) return std::make_unique<FakeEnv>();
                return Make("Hopper-v4");
              });
            }).find("copy 1"),
            std::string::npos);
  EXPECT_NE(
      message([] { VectorEnv(2, [](int) { return std::unique_ptr<Env>(); }); }).find("copy 0"),
      std::string::npos);
  VectorEnv vec(2, FakeCopy);
  EXPECT_NE(message([&] { vec.Step(Eigen::MatrixXd::Zero(2, 2)); }).find("Reset"),
            std::string::npos);
}

TEST(VectorEnv, MakeVectorBuildsRegisteredCopiesWithTheirTimeLimit) {
  auto vec = MakeVector("Hopper-v4", 2, {{"max_episode_steps", 3.0}}, {2});
  EXPECT_EQ(vec->num_envs(), 2);
  EXPECT_EQ(vec->single_observation_space().dim(), 11);
  vec->Reset(0);
  const Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(2, 3);
  vec->Step(zero);
  vec->Step(zero);
  const VectorStepResult r = vec->Step(zero);
  EXPECT_TRUE(r.truncated.all());
  EXPECT_FALSE(r.terminated.any());
}

}  // namespace
}  // namespace mnemo::envs
