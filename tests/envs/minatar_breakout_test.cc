// MinAtar Breakout against specs/minatar.md §3 (rules, worked examples, invariants) and §7 (golden
// vectors of protocols A and B, reset hash).
#include <gtest/gtest.h>

#include <utility>
#include <vector>

#include "envs/minatar/breakout.h"
#include "tests/envs/minatar_testing.h"

namespace mnemo::envs {
namespace {

using minatar::Breakout;
using namespace minatar_testing;

Breakout& AsBreakout(Env& env) {
  return dynamic_cast<Breakout&>(AsMinAtar(env).game());
}

TEST(MinatarBreakout, RegistrySpacesAndChannels) {
  for (const char* id : {"MinAtar/Breakout-v0", "MinAtar/Breakout-v1"}) {
    EXPECT_EQ(FindEnv(id).family, "minatar");
    EXPECT_EQ(FindEnv(id).max_episode_steps, 0);
  }
  auto v0 = Make("MinAtar/Breakout-v0");
  auto v1 = Make("MinAtar/Breakout-v1");
  EXPECT_EQ(v0->id(), "MinAtar/Breakout-v0");
  EXPECT_EQ(v0->action_space().n(), 6);
  EXPECT_EQ(v1->action_space().n(), 3);
  EXPECT_EQ(v0->observation_space().dim(), 400);
  EXPECT_EQ(v0->observation_space().dtype(), DType::kFloat32);
  EXPECT_EQ(AsMinAtar(*v0).channel_names(),
            (std::vector<std::string>{"paddle", "ball", "trail", "brick"}));
  EXPECT_FALSE(AsMinAtar(*v0).difficulty_ramp().has_value());
}

TEST(MinatarBreakout, ResetStartsAndBits) {
  // Seeds 0, 2, 3: left start; seed 1: right start.
  const std::vector<std::pair<int, int>> starts = {{0, 0}, {1, 9}, {2, 0}, {3, 0}};
  for (const auto& [seed, x] : starts) {
    auto env = Make("MinAtar/Breakout-v0");
    const Eigen::VectorXd obs = env->Reset(static_cast<std::uint64_t>(seed));
    const auto& s = AsBreakout(*env).state();
    EXPECT_EQ(s.ball_x, x) << "seed " << seed;
    EXPECT_EQ(s.ball_y, 3);
    EXPECT_EQ(s.ball_dir, x == 0 ? 2 : 3);
    EXPECT_EQ(MinatarBits(obs), 33);
    const minatar::Grid grid = AsBreakout(*env).Observe();
    EXPECT_EQ(grid.Count(3), 30);
    EXPECT_TRUE(grid.Get(3, x, 1));
    EXPECT_TRUE(grid.Get(3, x, 2));
    EXPECT_TRUE(grid.Get(9, 4, 0));
  }
}

TEST(MinatarBreakout, LeftStartNoOpTrace) {
  auto env = Make("MinAtar/Breakout-v0");  // default sticky 0.1: last_action is 0 anyway
  env->Reset(std::uint64_t{0});
  const auto& s = AsBreakout(*env).state();
  const std::vector<std::pair<int, int>> cells = {{4, 1}, {5, 2}, {6, 3}, {7, 4}, {8, 5}};
  for (const auto& [y, x] : cells) {
    const StepResult r = env->Step(MinatarAction(0));
    EXPECT_FALSE(r.terminated);
    EXPECT_EQ(s.ball_y, y);
    EXPECT_EQ(s.ball_x, x);
  }
  const StepResult r = env->Step(MinatarAction(0));
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.reward, 0.0);
  EXPECT_EQ(s.ball_y, 9);
  EXPECT_EQ(s.ball_x, 6);
}

TEST(MinatarBreakout, RightStartNoOpTrace) {
  auto env = Make("MinAtar/Breakout-v0");
  env->Reset(std::uint64_t{1});
  const auto& s = AsBreakout(*env).state();
  struct Row {
    int y, x, dir, reward, bricks;
    bool terminal;
  };
  const std::vector<Row> rows = {
      {4, 8, 3, 0, 30, false}, {5, 7, 3, 0, 30, false}, {6, 6, 3, 0, 30, false},
      {7, 5, 3, 0, 30, false}, {8, 4, 3, 0, 30, false}, {8, 3, 0, 0, 30, false},
      {7, 2, 0, 0, 30, false}, {6, 1, 0, 0, 30, false}, {5, 0, 0, 0, 30, false},
      {4, 0, 1, 0, 30, false}, {4, 1, 2, 1, 29, false}, {5, 2, 2, 0, 29, false},
      {6, 3, 2, 0, 29, false}, {7, 4, 2, 0, 29, false}, {8, 5, 2, 0, 29, false},
      {9, 6, 2, 0, 29, true}};
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const StepResult r = env->Step(MinatarAction(0));
    const Row& e = rows[k];
    EXPECT_EQ(s.ball_y, e.y) << "step " << k + 1;
    EXPECT_EQ(s.ball_x, e.x) << "step " << k + 1;
    EXPECT_EQ(s.ball_dir, e.dir) << "step " << k + 1;
    EXPECT_EQ(r.reward, e.reward) << "step " << k + 1;
    EXPECT_EQ(AsBreakout(*env).Observe().Count(3), e.bricks) << "step " << k + 1;
    EXPECT_EQ(r.terminated, e.terminal) << "step " << k + 1;
  }
  EXPECT_FALSE(s.brick_map[3][1]);
}

TEST(MinatarBreakout, StrikeFlagPassThrough) {
  auto env = Make("MinAtar/Breakout-v0", {{"sticky_action_prob", 0.0}});
  env->Reset(std::uint64_t{0});
  Breakout::State& s = AsBreakout(*env).mutable_state();
  s.ball_x = 4;
  s.ball_y = 2;
  s.ball_dir = 2;
  s.brick_map[2][4] = false;
  ASSERT_TRUE(s.brick_map[3][5]);
  StepResult r = env->Step(MinatarAction(0));
  EXPECT_EQ(r.reward, 1.0);
  EXPECT_FALSE(s.brick_map[3][5]);
  EXPECT_EQ(s.ball_y, 2);
  EXPECT_EQ(s.ball_x, 5);
  EXPECT_EQ(s.ball_dir, 1);
  EXPECT_TRUE(s.brick_map[2][5]);  // ball and brick overlap
  const minatar::Grid grid = AsBreakout(*env).Observe();
  EXPECT_TRUE(grid.Get(2, 5, 1) && grid.Get(2, 5, 3));
  r = env->Step(MinatarAction(0));  // into the brick at (1, 6): no reward, no bounce
  EXPECT_EQ(r.reward, 0.0);
  EXPECT_EQ(s.ball_y, 1);
  EXPECT_EQ(s.ball_x, 6);
  EXPECT_TRUE(s.brick_map[1][6]);
  EXPECT_TRUE(s.strike);
  r = env->Step(MinatarAction(0));
  EXPECT_EQ(s.ball_y, 0);
  EXPECT_EQ(s.ball_x, 7);
  EXPECT_FALSE(s.strike);
  r = env->Step(MinatarAction(0));
  EXPECT_EQ(s.ball_y, 0);
  EXPECT_EQ(s.ball_x, 8);
  EXPECT_EQ(s.ball_dir, 2);
}

TEST(MinatarBreakout, RefillOnlyAtThePaddleRowWithNoBricks) {
  auto env = Make("MinAtar/Breakout-v0", {{"sticky_action_prob", 0.0}});
  env->Reset(std::uint64_t{0});  // left start: the ball reaches row 9 on step 6 and is missed
  Breakout::State& s = AsBreakout(*env).mutable_state();
  s.brick_map = {};
  for (int k = 0; k < 5; ++k) {
    env->Step(MinatarAction(0));
    EXPECT_EQ(AsBreakout(*env).Observe().Count(3), 0);
  }
  const StepResult r = env->Step(MinatarAction(0));
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(AsBreakout(*env).Observe().Count(3), 30);  // refilled on the missing step too
}

TEST(MinatarBreakout, InvariantsUnderRandomPlay) {
  auto env = Make("MinAtar/Breakout-v0");
  minatar::NumpyRandomState actions(31);
  env->Reset(std::uint64_t{5});
  for (int t = 0; t < 3000; ++t) {
    const StepResult r = env->Step(MinatarAction(static_cast<int>(actions.RandInt(0, 6))));
    const minatar::Grid g = AsBreakout(*env).Observe();
    ASSERT_EQ(g.Count(0), 1);
    ASSERT_EQ(g.Count(1), 1);
    ASSERT_EQ(g.Count(2), 1);
    int paddle_row = 0, off_rows = 0;
    for (int x = 0; x < 10; ++x) {
      paddle_row += g.Get(9, x, 0) ? 1 : 0;
      for (int y : {0, 4, 5, 6, 7, 8, 9}) off_rows += g.Get(y, x, 3) ? 1 : 0;
    }
    ASSERT_EQ(paddle_row, 1);
    ASSERT_EQ(off_rows, 0);
    ASSERT_LE(r.reward, 1.0);
    if (r.terminated) {
      // Once terminal: (0, true), nothing changes.
      const Eigen::VectorXd before = r.observation;
      const StepResult again = env->Step(MinatarAction(3));
      EXPECT_TRUE(again.terminated);
      EXPECT_EQ(again.reward, 0.0);
      EXPECT_EQ(again.observation, before);
      env->Reset();
    }
  }
}

TEST(MinatarBreakout, GoldenResetHash) {
  auto env = Make("MinAtar/Breakout-v0");
  MinatarFnv fnv;
  fnv.Add(env->Reset(std::uint64_t{0}));
  EXPECT_EQ(fnv.value(), 0x8d55207346217692ull);
}

TEST(MinatarBreakout, GoldenProtocolA) {
  ExpectMinatarProtocolA(
      "MinAtar/Breakout-v0",
      {{0, {16, 1, 555, 0xa1cb026834e52ff6ull, 5}, {6, 0, 231, 0xb19fd6807077833eull, 2}},
       {1, {38, 3, 1236, 0x433986174d12aebdull, 0}, {6, 0, 231, 0xef36d4c73a60043aull, 5}},
       {2, {6, 0, 231, 0x675b353b37abfcaeull, 4}, {16, 1, 555, 0x483e0e65f4abff5aull, 1}}});
}

TEST(MinatarBreakout, GoldenProtocolB) {
  const MinatarTotals d = MinatarProtocolB("MinAtar/Breakout-v0", {});
  EXPECT_EQ(d.steps, 1144);
  EXPECT_EQ(d.ret, 53);
  EXPECT_EQ(d.hash, 0xcd58ec07c833f1d2ull);
  EXPECT_EQ(d.max_ramp, -1);
  const MinatarTotals p0 = MinatarProtocolB("MinAtar/Breakout-v0", MinatarNoStickyNoRamp());
  EXPECT_EQ(p0.steps, 1154);
  EXPECT_EQ(p0.ret, 54);
  EXPECT_EQ(p0.hash, 0x421973d225dc975eull);
}

}  // namespace
}  // namespace mnemo::envs
