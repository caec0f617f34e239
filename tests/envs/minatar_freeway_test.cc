// MinAtar Freeway against specs/minatar.md §4 (rules, timing, invariants, initial speeds) and §7.
#include <gtest/gtest.h>

#include <cstdlib>
#include <vector>

#include "envs/minatar/freeway.h"
#include "tests/envs/minatar_testing.h"

namespace mnemo::envs {
namespace {

using minatar::Freeway;
using namespace minatar_testing;

Freeway& AsFreeway(Env& env) {
  return dynamic_cast<Freeway&>(AsMinAtar(env).game());
}

TEST(MinatarFreeway, RegistrySpacesAndChannels) {
  auto v0 = Make("MinAtar/Freeway-v0");
  auto v1 = Make("MinAtar/Freeway-v1");
  EXPECT_EQ(v0->action_space().n(), 6);
  EXPECT_EQ(v1->action_space().n(), 3);
  EXPECT_EQ(v0->observation_space().dim(), 700);
  EXPECT_EQ(AsMinAtar(*v0).channel_names(),
            (std::vector<std::string>{"chicken", "car", "speed1", "speed2", "speed3", "speed4",
                                      "speed5"}));
  EXPECT_FALSE(AsMinAtar(*v0).difficulty_ramp().has_value());
}

TEST(MinatarFreeway, InitialSpeedsAndPositions) {
  const std::vector<std::vector<int>> speeds = {{-5, 1, 4, -4, 4, 2, 4, 3},
                                                {-4, -5, -1, 2, -4, 1, -1, 2}};
  for (int seed = 0; seed < 2; ++seed) {
    auto env = Make("MinAtar/Freeway-v0");
    const Eigen::VectorXd obs = env->Reset(static_cast<std::uint64_t>(seed));
    EXPECT_EQ(MinatarBits(obs), 17);
    const Freeway& game = AsFreeway(*env);
    const minatar::Grid g = game.Observe();
    for (int i = 0; i < 8; ++i) {
      const Freeway::Car& car = game.state().cars[static_cast<std::size_t>(i)];
      EXPECT_EQ(car.speed, speeds[seed][i]) << "seed " << seed << " row " << i + 1;
      EXPECT_EQ(car.x, 0);
      EXPECT_EQ(car.y, i + 1);
      EXPECT_EQ(car.timer, std::abs(car.speed));
      EXPECT_TRUE(g.Get(i + 1, 0, 1));
      EXPECT_TRUE(g.Get(i + 1, car.speed > 0 ? 9 : 1, 1 + std::abs(car.speed)));
    }
    EXPECT_TRUE(g.Get(9, 4, 0));
  }
}

TEST(MinatarFreeway, CarMovesEverySpeedPlusOneSteps) {
  auto env = Make("MinAtar/Freeway-v0", {{"sticky_action_prob", 0.0}});
  env->Reset(std::uint64_t{0});  // row 1: speed −5 (every 6 steps, left); row 2: +1 (every 2)
  const Freeway& game = AsFreeway(*env);
  for (int t = 1; t <= 24; ++t) {
    env->Step(MinatarAction(0));
    const int left_moves = t / 6, right_moves = t / 2;
    EXPECT_EQ(game.state().cars[0].x, (10 - left_moves % 10) % 10) << "step " << t;
    EXPECT_EQ(game.state().cars[1].x, right_moves % 10) << "step " << t;
  }
}

TEST(MinatarFreeway, ChickenTimingCrossingAndCollision) {
  auto env = Make("MinAtar/Freeway-v1", {{"sticky_action_prob", 0.0}});
  env->Reset(std::uint64_t{3});
  Freeway& game = AsFreeway(*env);
  for (Freeway::Car& car : game.mutable_state().cars) car.timer = 100000;  // parked in column 0
  int t = 0;
  for (int move = 1; move <= 8; ++move) {
    for (int k = 0; k < (move == 1 ? 4 : 3); ++k) {
      const StepResult r = env->Step(MinatarAction(1));  // v1 action 1 = up
      ++t;
      EXPECT_EQ(r.reward, 0.0);
    }
    EXPECT_EQ(game.state().pos, 9 - move) << "step " << t;
  }
  // The ninth move reaches row 0: +1, back to row 9, speeds re-drawn (timers = |speed|).
  for (int k = 0; k < 2; ++k) env->Step(MinatarAction(1));
  EXPECT_EQ(game.state().pos, 1);
  const StepResult r = env->Step(MinatarAction(1));
  EXPECT_EQ(t + 3, 28);
  EXPECT_EQ(r.reward, 1.0);
  EXPECT_EQ(game.state().pos, 9);
  for (const Freeway::Car& car : game.state().cars) {
    EXPECT_EQ(car.x, 0);  // positions kept
    EXPECT_LE(car.timer, 5);
  }
  // A car in the chicken's column sends it back to row 9.
  Freeway::State& s = game.mutable_state();
  s.cars[7].x = 4;
  s.cars[7].timer = 1000;
  s.move_timer = 0;
  env->Step(MinatarAction(1));
  EXPECT_EQ(s.pos, 9);
}

TEST(MinatarFreeway, EveryEpisodeLasts2501StepsAnd17Bits) {
  auto env = Make("MinAtar/Freeway-v0");
  minatar::NumpyRandomState actions(8);
  env->Reset(std::uint64_t{8});
  int t = 0;
  StepResult r;
  do {
    r = env->Step(MinatarAction(static_cast<int>(actions.RandInt(0, 6))));
    ++t;
    ASSERT_EQ(MinatarBits(r.observation), 17);
    const minatar::Grid g = AsFreeway(*env).Observe();
    for (int x = 0; x < 10; ++x) ASSERT_FALSE(g.Get(0, x, 0));
    for (int y = 1; y <= 8; ++y) {
      int cars = 0;
      for (int x = 0; x < 10; ++x) cars += g.Get(y, x, 1) ? 1 : 0;
      ASSERT_EQ(cars, 1);
    }
  } while (!r.terminated);
  EXPECT_EQ(t, 2501);
}

TEST(MinatarFreeway, GoldenResetHash) {
  auto env = Make("MinAtar/Freeway-v0");
  MinatarFnv fnv;
  fnv.Add(env->Reset(std::uint64_t{0}));
  EXPECT_EQ(fnv.value(), 0xbf9fab6dcb0366aaull);
}

TEST(MinatarFreeway, GoldenProtocolA) {
  ExpectMinatarProtocolA(
      "MinAtar/Freeway-v0",
      {{0, {2501, 0, 42534, 0xf1e6e8cffe169569ull, 4}, {2501, 1, 42534, 0x57e42245c7a37015ull, 1}},
       {1, {2501, 0, 42534, 0xeba8dff380e1bda5ull, 1}, {2501, 0, 42534, 0x716a37f7a8bc3121ull, 5}},
       {2,
        {2501, 1, 42534, 0x83c0277605847f85ull, 2},
        {2501, 0, 42534, 0xd2824caeb0c39f7dull, 4}}});
}

}  // namespace
}  // namespace mnemo::envs
