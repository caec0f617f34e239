// MinAtar Seaquest against specs/minatar.md §5 (rules, timing, examples, quirks §9.3–9.5) and §7.
#include <gtest/gtest.h>

#include <vector>

#include "envs/minatar/seaquest.h"
#include "tests/envs/minatar_testing.h"

namespace mnemo::envs {
namespace {

using minatar::Seaquest;
using namespace minatar_testing;

Seaquest& AsSeaquest(Env& env) {
  return dynamic_cast<Seaquest&>(AsMinAtar(env).game());
}

std::unique_ptr<Env> SeaquestNoSticky() {
  return Make("MinAtar/Seaquest-v0", {{"sticky_action_prob", 0.0}});
}

TEST(MinatarSeaquest, RegistrySpacesAndReset) {
  auto v0 = Make("MinAtar/Seaquest-v0");
  auto v1 = Make("MinAtar/Seaquest-v1");
  EXPECT_EQ(v0->action_space().n(), 6);
  EXPECT_EQ(v1->action_space().n(), 6);
  EXPECT_EQ(v0->observation_space().dim(), 1000);
  EXPECT_EQ(AsMinAtar(*v0).channel_names(),
            (std::vector<std::string>{"sub_front", "sub_back", "friendly_bullet", "trail",
                                      "enemy_bullet", "enemy_fish", "enemy_sub", "oxygen_guage",
                                      "diver_guage", "diver"}));
  const Eigen::VectorXd obs = v0->Reset(std::uint64_t{0});
  EXPECT_EQ(MinatarBits(obs), 12);
  const minatar::Grid g = AsSeaquest(*v0).Observe();
  EXPECT_TRUE(g.Get(0, 5, 0));
  EXPECT_TRUE(g.Get(0, 6, 1));
  EXPECT_EQ(g.Count(7), 10);
}

TEST(MinatarSeaquest, SurfacingWithoutDiversEnds) {
  auto env = SeaquestNoSticky();
  env->Reset(std::uint64_t{0});
  EXPECT_FALSE(env->Step(MinatarAction(4)).terminated);
  EXPECT_TRUE(env->Step(MinatarAction(2)).terminated);
}

TEST(MinatarSeaquest, SurfacingWithThreeDivers) {
  auto env = SeaquestNoSticky();
  env->Reset(std::uint64_t{0});
  Seaquest::State& s = AsSeaquest(*env).mutable_state();
  env->Step(MinatarAction(4));
  s.diver_count = 3;
  const StepResult r = env->Step(MinatarAction(2));
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(r.reward, 0.0);
  EXPECT_EQ(s.diver_count, 2);
  EXPECT_EQ(s.oxygen, 200);
  EXPECT_EQ(s.ramp_index, 1);
  EXPECT_EQ(s.e_spawn_speed, 19);
}

TEST(MinatarSeaquest, FullRescueLeavesMinusOne) {
  auto env = SeaquestNoSticky();
  env->Reset(std::uint64_t{0});
  Seaquest::State& s = AsSeaquest(*env).mutable_state();
  env->Step(MinatarAction(4));
  for (int k = 0; k < 10; ++k) env->Step(MinatarAction(0));  // 11 steps underwater
  EXPECT_EQ(s.oxygen, 189);
  s.diver_count = 6;
  StepResult r = env->Step(MinatarAction(2));
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(r.reward, 9.0);  // floor(189·10/200)
  EXPECT_EQ(s.diver_count, -1);
  EXPECT_EQ(AsSeaquest(*env).Observe().Count(8), 0);
  env->Step(MinatarAction(4));
  r = env->Step(MinatarAction(2));
  EXPECT_FALSE(r.terminated);
  EXPECT_EQ(r.reward, 0.0);
  EXPECT_EQ(s.diver_count, -2);
  EXPECT_EQ(s.ramp_index, 2);
}

TEST(MinatarSeaquest, DiverGauge) {
  auto env = SeaquestNoSticky();
  env->Reset(std::uint64_t{0});
  Seaquest::State& s = AsSeaquest(*env).mutable_state();
  for (int d = 1; d <= 6; ++d) {
    s.diver_count = d;
    const minatar::Grid g = AsSeaquest(*env).Observe();
    EXPECT_EQ(g.Count(8), d);
    for (int x = 9 - d; x <= 8; ++x) EXPECT_TRUE(g.Get(9, x, 8));
    EXPECT_FALSE(g.Get(9, 9, 8));
  }
}

TEST(MinatarSeaquest, OxygenLastsTwoHundredSteps) {
  auto env = SeaquestNoSticky();
  env->Reset(std::uint64_t{0});
  Seaquest::State& s = AsSeaquest(*env).mutable_state();
  for (int t = 1; t <= 201; ++t) {
    const StepResult r = env->Step(MinatarAction(t == 1 ? 4 : 0));
    s.e_fish.clear();
    s.e_subs.clear();
    s.e_bullets.clear();
    s.divers.clear();
    ASSERT_EQ(r.terminated, t == 201) << "step " << t;
    const int gauge = AsSeaquest(*env).Observe().Count(7);
    if (t == 180) {
      EXPECT_EQ(gauge, 1);  // oxygen 20: floor(20·10/200)
    }
    if (t == 199 || t == 200) {
      EXPECT_EQ(gauge, 0) << "step " << t;  // oxygen 1, then 0
    }
  }
}

TEST(MinatarSeaquest, SurfaceIsSafe) {
  auto env = SeaquestNoSticky();
  env->Reset(std::uint64_t{0});
  for (int t = 0; t < 2000; ++t) ASSERT_FALSE(env->Step(MinatarAction(0)).terminated);
}

TEST(MinatarSeaquest, EnemySubTimingAndShots) {
  auto env = SeaquestNoSticky();
  env->Reset(std::uint64_t{0});
  Seaquest::State& s = AsSeaquest(*env).mutable_state();
  s.e_spawn_timer = 100000;  // no random spawns
  s.d_spawn_timer = 100000;
  for (int t = 1; t <= 20; ++t) env->Step(MinatarAction(0));
  s.e_subs.push_back({9, 5, false, 5, 10});  // as the spawn phase of step 21 leaves it
  std::vector<int> fired;
  for (int t = 21; t <= 42; ++t) {
    const std::size_t bullets = s.e_bullets.size();
    env->Step(MinatarAction(0));
    ASSERT_EQ(s.e_subs.size(), 1u);
    const Seaquest::Sub& sub = s.e_subs[0];
    if (t == 21) {
      EXPECT_EQ(sub.move_timer, 4);
      EXPECT_EQ(sub.shot_timer, 9);
    }
    const int want_x = t < 26 ? 9 : t < 32 ? 8 : t < 38 ? 7 : 6;
    EXPECT_EQ(sub.x, want_x) << "step " << t;
    if (s.e_bullets.size() > bullets) fired.push_back(t);
    if (t >= 31 && t <= 38) {
      ASSERT_FALSE(s.e_bullets.empty());
      EXPECT_EQ(s.e_bullets[0].x, 7 - (t - 31)) << "step " << t;
      EXPECT_EQ(s.e_bullets[0].y, 5);
    }
  }
  EXPECT_EQ(fired, (std::vector<int>{31, 42}));
}

TEST(MinatarSeaquest, DestroyedSubStillFires) {
  auto env = SeaquestNoSticky();
  env->Reset(std::uint64_t{0});
  Seaquest::State& s = AsSeaquest(*env).mutable_state();
  s.e_subs.push_back({5, 3, false, 0, 0});
  s.f_bullets.push_back({3, 3, true});  // moves to x = 4 before the sub moves onto it
  const StepResult r = env->Step(MinatarAction(0));
  EXPECT_EQ(r.reward, 1.0);
  EXPECT_TRUE(s.e_subs.empty());
  EXPECT_TRUE(s.f_bullets.empty());
  ASSERT_EQ(s.e_bullets.size(), 1u);  // fired from x = 4, then moved once
  EXPECT_EQ(s.e_bullets[0].x, 3);
  EXPECT_EQ(s.e_bullets[0].y, 3);
  EXPECT_FALSE(s.e_bullets[0].moves_right);
}

TEST(MinatarSeaquest, SeededSpawnsOfSeedZero) {
  auto env = SeaquestNoSticky();
  env->Reset(std::uint64_t{0});
  const Seaquest::State& s = AsSeaquest(*env).state();
  for (int t = 1; t <= 21; ++t) env->Step(MinatarAction(0));
  ASSERT_EQ(s.e_fish.size(), 1u);
  EXPECT_TRUE(s.e_subs.empty());
  EXPECT_EQ(s.e_fish[0].x, 9);
  EXPECT_EQ(s.e_fish[0].y, 4);
  EXPECT_FALSE(s.e_fish[0].moves_right);
  EXPECT_EQ(s.e_fish[0].move_timer, 4);
  for (int t = 22; t <= 31; ++t) env->Step(MinatarAction(0));
  ASSERT_EQ(s.e_fish.size(), 1u);
  EXPECT_EQ(s.e_fish[0].x, 8);
  ASSERT_EQ(s.divers.size(), 1u);
  EXPECT_EQ(s.divers[0].x, 0);
  EXPECT_EQ(s.divers[0].y, 5);
  EXPECT_TRUE(s.divers[0].moves_right);
}

TEST(MinatarSeaquest, GoldenResetHash) {
  auto env = Make("MinAtar/Seaquest-v0");
  MinatarFnv fnv;
  fnv.Add(env->Reset(std::uint64_t{0}));
  EXPECT_EQ(fnv.value(), 0xf53e26337d0ee05full);
}

TEST(MinatarSeaquest, GoldenProtocolA) {
  ExpectMinatarProtocolA(
      "MinAtar/Seaquest-v0",
      {{0, {94, 0, 1416, 0x83676ae14acef685ull, 2}, {94, 1, 1354, 0xa2e8c55a0608f887ull, 1}},
       {1, {85, 0, 1314, 0x1503cf3a116483bdull, 0}, {105, 1, 1604, 0xe9205c4e125abc55ull, 2}},
       {2, {12, 0, 151, 0x8c206b185a1407d6ull, 2}, {33, 0, 430, 0xfd84711776f7c659ull, 2}}});
}

TEST(MinatarSeaquest, GoldenProtocolB) {
  const MinatarTotals d = MinatarProtocolB("MinAtar/Seaquest-v0", {});
  EXPECT_EQ(d.steps, 3293);
  EXPECT_EQ(d.ret, 8);
  EXPECT_EQ(d.hash, 0xbbdf092e09c6db84ull);
  EXPECT_EQ(d.max_ramp, 2);
  const MinatarTotals p0 = MinatarProtocolB("MinAtar/Seaquest-v0", MinatarNoStickyNoRamp());
  EXPECT_EQ(p0.steps, 2829);
  EXPECT_EQ(p0.ret, 10);
  EXPECT_EQ(p0.hash, 0xa12bde8f238f1af0ull);
  EXPECT_EQ(p0.max_ramp, 0);
}

}  // namespace
}  // namespace mnemo::envs
