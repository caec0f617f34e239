// The MinAtar wrapper (envs/minatar/minatar_env.h) against specs/minatar.md §1.2–1.5: options,
// seeding, the sticky draw on every step, last_action across resets, the v1 action mapping.
#include "envs/minatar/minatar_env.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "envs/minatar/breakout.h"
#include "envs/minatar/space_invaders.h"
#include "tests/envs/minatar_testing.h"
#include "tests/support/testing.h"

namespace mnemo::envs {
namespace {

using namespace minatar_testing;

TEST(MinatarEnv, AllTenIdsAreRegistered) {
  for (const char* name : {"Asterix", "Breakout", "Freeway", "Seaquest", "SpaceInvaders"})
    for (const char* v : {"-v0", "-v1"}) {
      const std::string id = std::string("MinAtar/") + name + v;
      const EnvSpec& spec = FindEnv(id);
      EXPECT_EQ(spec.family, "minatar");
      EXPECT_EQ(spec.max_episode_steps, 0) << id;  // no step limit, as in the reference
      auto env = Make(id);
      EXPECT_EQ(env->id(), id);
      EXPECT_EQ(env->observation_space().dim(), 100 * AsMinAtar(*env).num_channels());
      EXPECT_EQ(env->observation_space().low().minCoeff(), 0.0);
      EXPECT_EQ(env->observation_space().high().maxCoeff(), 1.0);
    }
}

TEST(MinatarEnv, OptionsAreValidated) {
  ::mnemo::testing::ExpectThrowsNaming(
      [] {
        Make("MinAtar/Breakout-v0", {{"sticky_action_prob", 1.5}});
      },
      "MinAtar/Breakout-v0 option sticky_action_prob", "1.5");
  ::mnemo::testing::ExpectThrowsNaming(
      [] {
        Make("MinAtar/Freeway-v1", {{"sticky_action_prob", -0.1}});
      },
      "MinAtar/Freeway-v1 option sticky_action_prob", "-0.1");
  EXPECT_THROW(Make("MinAtar/Breakout-v0", {{"frame_skip", 4.0}}), InvalidArgument);
  EXPECT_THROW(Make("MinAtar/Breakout-v0", {{"difficulty_ramping", 1.0}}), InvalidArgument);
  auto env =
      Make("MinAtar/Asterix-v0", {{"sticky_action_prob", 0.25}, {"difficulty_ramping", false}});
  EXPECT_EQ(AsMinAtar(*env).options().sticky_action_prob, 0.25);
  EXPECT_FALSE(AsMinAtar(*env).options().difficulty_ramping);
}

TEST(MinatarEnv, SeedRangeAndBadActions) {
  auto env = Make("MinAtar/Breakout-v0");
  ::mnemo::testing::ExpectThrowsNaming([&] { env->Reset(std::uint64_t{1} << 32); },
                                       "MinAtar/Breakout-v0 seed", "4294967296");
  EXPECT_NO_THROW(env->Reset(std::uint64_t{0xFFFFFFFF}));
  ::mnemo::testing::ExpectThrowsNaming([&] { env->Step(MinatarAction(6)); },
                                       "MinAtar/Breakout-v0 action", "6");
  auto v1 = Make("MinAtar/Breakout-v1");
  v1->Reset(std::uint64_t{0});
  ::mnemo::testing::ExpectThrowsNaming([&] { v1->Step(MinatarAction(3)); },
                                       "MinAtar/Breakout-v1 action", "3");
  auto fresh = Make("MinAtar/Breakout-v0");
  ::mnemo::testing::ExpectThrowsNaming([&] { fresh->Step(MinatarAction(0)); },
                                       "MinAtar/Breakout-v0 Step");
}

TEST(MinatarEnv, UnseededFirstResetIsSeedZero) {
  auto a = Make("MinAtar/Freeway-v0");
  auto b = Make("MinAtar/Freeway-v0");
  EXPECT_EQ(a->Reset(), b->Reset(std::uint64_t{0}));
  // A later reset without a seed continues the stream (Freeway draws 16 values per reset).
  EXPECT_EQ(a->Reset(), b->Reset());
  EXPECT_NE(a->Reset(), Make("MinAtar/Freeway-v0")->Reset(std::uint64_t{0}));
}

// Space Invaders draws nothing itself: every step consumes exactly the sticky uniform (two 32-bit
// outputs), with p = 0 and after the end too.
TEST(MinatarEnv, StickyDrawOnEveryStep) {
  auto env = Make("MinAtar/SpaceInvaders-v0", {{"sticky_action_prob", 0.0}});
  env->Reset(std::uint64_t{11});
  int steps = 0;
  bool ended = false;
  for (; steps < 40; ++steps) ended = env->Step(MinatarAction(0)).terminated || ended;
  EXPECT_TRUE(ended);  // the no-op cannon dies on step 17; 23 more steps after the end
  std::mt19937 mt(11);
  for (int i = 0; i < 2 * steps; ++i) mt();
  EXPECT_EQ(AsMinAtar(*env).rng().NextUint32(), static_cast<std::uint32_t>(mt()));
}

TEST(MinatarEnv, StickyRepeatsTheLastExecutedAction) {
  // p = 1: the executed action is always last_action, 0 from construction: the paddle never moves.
  auto env = Make("MinAtar/Breakout-v0", {{"sticky_action_prob", 1.0}});
  env->Reset(std::uint64_t{0});
  for (int t = 0; t < 5; ++t) env->Step(MinatarAction(3));
  EXPECT_EQ(dynamic_cast<minatar::Breakout&>(AsMinAtar(*env).game()).state().pos, 4);
  EXPECT_EQ(AsMinAtar(*env).last_action(), 0);
  // p = 0.5 against the stream: executed = u < 0.5 ? last : requested.
  auto half = Make("MinAtar/SpaceInvaders-v0", {{"sticky_action_prob", 0.5}});
  half->Reset(std::uint64_t{21});
  minatar::NumpyRandomState mirror(21);
  int last = 0;
  for (int t = 0; t < 30; ++t) {
    const int requested = t % 6;
    const double u = mirror.RandomSample();
    if (!(u < 0.5)) last = requested;
    half->Step(MinatarAction(requested));
    ASSERT_EQ(AsMinAtar(*half).last_action(), last) << "step " << t;
  }
}

TEST(MinatarEnv, LastActionSurvivesReset) {
  auto env = Make("MinAtar/Breakout-v0", {{"sticky_action_prob", 0.0}});
  env->Reset(std::uint64_t{0});
  env->Step(MinatarAction(3));
  EXPECT_EQ(AsMinAtar(*env).last_action(), 3);
  env->Reset(std::uint64_t{0});
  EXPECT_EQ(AsMinAtar(*env).last_action(), 3);
}

TEST(MinatarEnv, V1MapsThroughTheMinimalSet) {
  // Breakout v1: {n, l, r}, so index 2 is r (3).
  auto env = Make("MinAtar/Breakout-v1", {{"sticky_action_prob", 0.0}});
  env->Reset(std::uint64_t{0});
  env->Step(MinatarAction(2));
  EXPECT_EQ(AsMinAtar(*env).last_action(), 3);
  EXPECT_EQ(dynamic_cast<minatar::Breakout&>(AsMinAtar(*env).game()).state().pos, 5);
  const std::vector<std::pair<std::string, std::vector<int>>> sets = {
      {"Asterix", {0, 1, 2, 3, 4}},
      {"Breakout", {0, 1, 3}},
      {"Freeway", {0, 2, 4}},
      {"Seaquest", {0, 1, 2, 3, 4, 5}},
      {"SpaceInvaders", {0, 1, 3, 5}}};
  for (const auto& [name, set] : sets) {
    auto e = Make("MinAtar/" + name + "-v1");
    EXPECT_EQ(AsMinAtar(*e).game().minimal_action_set(), set) << name;
    EXPECT_EQ(e->action_space().n(), static_cast<int>(set.size()));
  }
}

TEST(MinatarEnv, MaxEpisodeStepsOption) {
  auto env = Make("MinAtar/Seaquest-v0", {{"max_episode_steps", 50.0}});
  env->Reset(std::uint64_t{0});
  StepResult r;
  int t = 0;
  do {
    r = env->Step(MinatarAction(0));  // row 0 is safe: only the limit ends it
    ++t;
  } while (!r.terminated && !r.truncated);
  EXPECT_EQ(t, 50);
  EXPECT_TRUE(r.truncated);
  EXPECT_FALSE(r.terminated);
}

TEST(MinatarEnv, ObservationLayoutIsYThenXThenChannel) {
  auto env = Make("MinAtar/Breakout-v0");
  const Eigen::VectorXd obs = env->Reset(std::uint64_t{1});  // ball and trail at (3, 9)
  const minatar::Grid g = AsMinAtar(*env).game().Observe();
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x)
      for (int c = 0; c < 4; ++c) ASSERT_EQ(obs((y * 10 + x) * 4 + c), g.Get(y, x, c) ? 1.0 : 0.0);
  EXPECT_EQ(obs((3 * 10 + 9) * 4 + 1), 1.0);
  EXPECT_EQ(obs((9 * 10 + 4) * 4 + 0), 1.0);
}

}  // namespace
}  // namespace mnemo::envs
