// MinAtar Asterix against specs/minatar.md §2 (rules, timing, ramp table, invariants) and §7.
#include <gtest/gtest.h>

#include <vector>

#include "envs/minatar/asterix.h"
#include "tests/envs/minatar_testing.h"

namespace mnemo::envs {
namespace {

using minatar::Asterix;
using namespace minatar_testing;

Asterix& AsAsterix(Env& env) {
  return dynamic_cast<Asterix&>(AsMinAtar(env).game());
}

TEST(MinatarAsterix, RegistrySpacesAndReset) {
  auto v0 = Make("MinAtar/Asterix-v0");
  auto v1 = Make("MinAtar/Asterix-v1");
  EXPECT_EQ(v0->action_space().n(), 6);
  EXPECT_EQ(v1->action_space().n(), 5);
  EXPECT_EQ(v0->observation_space().dim(), 400);
  EXPECT_EQ(AsMinAtar(*v0).channel_names(),
            (std::vector<std::string>{"player", "enemy", "trail", "gold"}));
  const Eigen::VectorXd obs = v0->Reset(std::uint64_t{0});
  EXPECT_EQ(MinatarBits(obs), 1);
  EXPECT_TRUE(AsAsterix(*v0).Observe().Get(5, 5, 0));
  EXPECT_EQ(AsMinAtar(*v0).difficulty_ramp(), 0);
}

TEST(MinatarAsterix, FirstSpawnAtStep11MovesAtOnce) {
  for (std::uint64_t seed : {0, 1, 2, 3}) {
    auto env = Make("MinAtar/Asterix-v0", {{"sticky_action_prob", 0.0}});
    env->Reset(seed);
    const Asterix::State& s = AsAsterix(*env).state();
    for (int t = 1; t <= 10; ++t) env->Step(MinatarAction(0));
    for (const auto& e : s.entities) EXPECT_FALSE(e.has_value());
    env->Step(MinatarAction(0));
    int n = 0;
    for (std::size_t i = 0; i < s.entities.size(); ++i)
      if (const auto& e = s.entities[i]) {
        ++n;
        EXPECT_EQ(e->y, static_cast<int>(i) + 1);
        EXPECT_EQ(e->x, e->moves_right ? 1 : 8);  // spawned at 0 or 9, moved in the same step
      }
    EXPECT_EQ(n, 1) << "seed " << seed;
  }
}

TEST(MinatarAsterix, RampSchedule) {
  auto env = Make("MinAtar/Asterix-v0", {{"sticky_action_prob", 0.0}});
  env->Reset(std::uint64_t{0});
  Asterix::State& s = AsAsterix(*env).mutable_state();
  struct Ramp {
    int spawn, move;
  };
  const std::vector<Ramp> table = {{9, 5}, {8, 4}, {7, 4}, {6, 3}, {5, 3},
                                   {4, 2}, {3, 2}, {2, 1}, {1, 1}};
  for (int t = 1; t <= 1200; ++t) {
    env->Step(MinatarAction(0));
    s.entities = {};  // nothing can reach the player: the episode goes on
    const int ramps = std::min(9, t / 102);
    ASSERT_EQ(s.ramp_index, ramps) << "step " << t;
    if (ramps > 0) {
      ASSERT_EQ(s.spawn_speed, table[static_cast<std::size_t>(ramps - 1)].spawn) << "step " << t;
      ASSERT_EQ(s.move_speed, table[static_cast<std::size_t>(ramps - 1)].move) << "step " << t;
    } else {
      ASSERT_EQ(s.spawn_speed, 10);
      ASSERT_EQ(s.move_speed, 5);
    }
  }
  // Ramping off: the intervals never change.
  auto off = Make("MinAtar/Asterix-v0", {{"difficulty_ramping", false}});
  off->Reset(std::uint64_t{0});
  for (int t = 1; t <= 300; ++t) {
    off->Step(MinatarAction(0));
    AsAsterix(*off).mutable_state().entities = {};
  }
  EXPECT_EQ(AsAsterix(*off).state().ramp_index, 0);
  EXPECT_EQ(AsAsterix(*off).state().spawn_speed, 10);
}

TEST(MinatarAsterix, ContactBeforeAndAfterMotion) {
  auto env = Make("MinAtar/Asterix-v0", {{"sticky_action_prob", 0.0}});
  env->Reset(std::uint64_t{0});
  Asterix::State& s = AsAsterix(*env).mutable_state();
  // Gold moving onto the player: +1, the slot empties.
  s.entities[4] = Asterix::Entity{4, 5, true, true};
  s.move_timer = 0;
  StepResult r = env->Step(MinatarAction(5));  // f behaves like n
  EXPECT_EQ(r.reward, 1.0);
  EXPECT_FALSE(r.terminated);
  EXPECT_FALSE(s.entities[4].has_value());
  // Player and enemy moving towards each other cannot swap: the player's move meets it first.
  s.entities[4] = Asterix::Entity{4, 5, true, false};
  s.move_timer = 0;
  r = env->Step(MinatarAction(1));
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(s.player_x, 4);
  EXPECT_TRUE(s.entities[4].has_value());  // the enemy stays
  r = env->Step(MinatarAction(0));
  EXPECT_EQ(r.reward, 0.0);
  EXPECT_TRUE(r.terminated);
}

TEST(MinatarAsterix, PlayerStaysInRows1To8) {
  auto env = Make("MinAtar/Asterix-v0", {{"sticky_action_prob", 0.0}});
  env->Reset(std::uint64_t{0});
  Asterix::State& s = AsAsterix(*env).mutable_state();
  for (int k = 0; k < 12; ++k) {
    env->Step(MinatarAction(2));
    s.entities = {};
  }
  EXPECT_EQ(s.player_y, 1);
  for (int k = 0; k < 12; ++k) {
    env->Step(MinatarAction(4));
    s.entities = {};
  }
  EXPECT_EQ(s.player_y, 8);
}

TEST(MinatarAsterix, InvariantsUnderRandomPlay) {
  auto env = Make("MinAtar/Asterix-v0");
  minatar::NumpyRandomState actions(4);
  env->Reset(std::uint64_t{4});
  for (int t = 0; t < 3000; ++t) {
    const StepResult r = env->Step(MinatarAction(static_cast<int>(actions.RandInt(0, 6))));
    const minatar::Grid g = AsAsterix(*env).Observe();
    ASSERT_EQ(g.Count(0), 1);
    for (int y = 0; y < 10; ++y) {
      int entities = 0;
      for (int x = 0; x < 10; ++x) entities += (g.Get(y, x, 1) ? 1 : 0) + (g.Get(y, x, 3) ? 1 : 0);
      ASSERT_LE(entities, 1);
      if (y == 0 || y == 9) {
        ASSERT_EQ(entities, 0);
      }
    }
    if (r.terminated) env->Reset();
  }
}

TEST(MinatarAsterix, GoldenResetHash) {
  auto env = Make("MinAtar/Asterix-v0");
  MinatarFnv fnv;
  fnv.Add(env->Reset(std::uint64_t{0}));
  EXPECT_EQ(fnv.value(), 0xdc8c2fc9f5cfff14ull);
}

TEST(MinatarAsterix, GoldenProtocolA) {
  ExpectMinatarProtocolA(
      "MinAtar/Asterix-v0",
      {{0, {47, 0, 224, 0xda39918a9c6f6385ull, 4}, {86, 2, 559, 0x9a971679a249bdfcull, 4}},
       {1, {81, 1, 560, 0xb9b709178b30250bull, 1}, {53, 0, 284, 0x9822d120b8708d17ull, 2}},
       {2, {91, 0, 662, 0x15af60018f327093ull, 3}, {101, 1, 748, 0x199bcb6839e217ebull, 2}}});
}

TEST(MinatarAsterix, GoldenProtocolB) {
  const MinatarTotals d = MinatarProtocolB("MinAtar/Asterix-v0", {});
  EXPECT_EQ(d.steps, 6878);
  EXPECT_EQ(d.ret, 47);
  EXPECT_EQ(d.hash, 0xb420b3fd47ddba9eull);
  EXPECT_EQ(d.max_ramp, 2);
  const MinatarTotals p0 = MinatarProtocolB("MinAtar/Asterix-v0", MinatarNoStickyNoRamp());
  EXPECT_EQ(p0.steps, 7722);
  EXPECT_EQ(p0.ret, 43);
  EXPECT_EQ(p0.hash, 0x60d624cfd2392b01ull);
  EXPECT_EQ(p0.max_ramp, 0);
}

}  // namespace
}  // namespace mnemo::envs
