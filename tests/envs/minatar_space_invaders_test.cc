// MinAtar Space Invaders against specs/minatar.md §6 (rules, timing, examples) and §7.
#include <gtest/gtest.h>

#include <vector>

#include "envs/minatar/space_invaders.h"
#include "tests/envs/minatar_testing.h"

namespace mnemo::envs {
namespace {

using minatar::SpaceInvaders;
using namespace minatar_testing;

SpaceInvaders& AsInvaders(Env& env) {
  return dynamic_cast<SpaceInvaders&>(AsMinAtar(env).game());
}

// Lowest/highest occupied column and row of the formation.
struct InvadersSpan {
  int x0 = 10, x1 = -1, y0 = 10, y1 = -1;
};
InvadersSpan InvadersSpanOf(const SpaceInvaders::State& s) {
  InvadersSpan span;
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x)
      if (s.alien_map[y][x]) {
        span.x0 = std::min(span.x0, x);
        span.x1 = std::max(span.x1, x);
        span.y0 = std::min(span.y0, y);
        span.y1 = std::max(span.y1, y);
      }
  return span;
}

TEST(MinatarSpaceInvaders, RegistrySpacesAndReset) {
  auto v0 = Make("MinAtar/SpaceInvaders-v0");
  auto v1 = Make("MinAtar/SpaceInvaders-v1");
  EXPECT_EQ(v0->action_space().n(), 6);
  EXPECT_EQ(v1->action_space().n(), 4);
  EXPECT_EQ(v0->observation_space().dim(), 600);
  EXPECT_EQ(AsMinAtar(*v0).channel_names(),
            (std::vector<std::string>{"cannon", "alien", "alien_left", "alien_right",
                                      "friendly_bullet", "enemy_bullet"}));
  const Eigen::VectorXd obs = v0->Reset(std::uint64_t{0});
  EXPECT_EQ(MinatarBits(obs), 49);
  const minatar::Grid g = AsInvaders(*v0).Observe();
  EXPECT_EQ(g.Count(1), 24);
  EXPECT_EQ(g.Count(2), 24);
  EXPECT_EQ(g.Count(3), 0);
  EXPECT_TRUE(g.Get(9, 5, 0));
}

TEST(MinatarSpaceInvaders, FormationScheduleWithoutKills) {
  auto env = Make("MinAtar/SpaceInvaders-v0", {{"sticky_action_prob", 0.0}});
  env->Reset(std::uint64_t{0});
  SpaceInvaders::State& s = AsInvaders(*env).mutable_state();
  struct Expect {
    int step, x0, x1, y0, dir;
  };
  const std::vector<Expect> schedule = {
      {12, 2, 7, 0, -1}, {13, 1, 6, 0, -1}, {25, 0, 5, 0, -1}, {37, 0, 5, 1, 1}, {49, 1, 6, 1, 1},
      {61, 2, 7, 1, 1},  {73, 3, 8, 1, 1},  {85, 4, 9, 1, 1},  {96, 4, 9, 1, 1}, {97, 4, 9, 2, -1}};
  std::size_t next = 0;
  for (int t = 1; t <= 97; ++t) {
    const StepResult r = env->Step(MinatarAction(0));
    s.e_bullet_map = {};  // keep the cannon alive
    ASSERT_FALSE(r.terminated) << "step " << t;
    if (next < schedule.size() && schedule[next].step == t) {
      const InvadersSpan span = InvadersSpanOf(s);
      EXPECT_EQ(span.x0, schedule[next].x0) << "step " << t;
      EXPECT_EQ(span.x1, schedule[next].x1) << "step " << t;
      EXPECT_EQ(span.y0, schedule[next].y0) << "step " << t;
      EXPECT_EQ(span.y1, schedule[next].y0 + 3) << "step " << t;
      EXPECT_EQ(s.alien_dir, schedule[next].dir) << "step " << t;
      ++next;
    }
  }
  EXPECT_EQ(next, schedule.size());
}

TEST(MinatarSpaceInvaders, FirstShotAndNoOpDeathAtStep17) {
  auto env = Make("MinAtar/SpaceInvaders-v0");  // any sticky probability: last_action stays 0
  env->Reset(std::uint64_t{0});
  const SpaceInvaders::State& s = AsInvaders(*env).state();
  double ret = 0.0;
  for (int t = 1; t <= 17; ++t) {
    const StepResult r = env->Step(MinatarAction(0));
    ret += r.reward;
    if (t == 10) {
      EXPECT_EQ(s.e_bullet_map, SpaceInvaders::Map{});
    }
    if (t == 11) {
      SpaceInvaders::Map only{};
      only[3][5] = true;
      EXPECT_EQ(s.e_bullet_map, only);
    }
    EXPECT_EQ(r.terminated, t == 17) << "step " << t;
  }
  EXPECT_EQ(ret, 0.0);
}

TEST(MinatarSpaceInvaders, ShotHitsAlienAndCoolDown) {
  auto env = Make("MinAtar/SpaceInvaders-v0", {{"sticky_action_prob", 0.0}});
  env->Reset(std::uint64_t{0});
  const SpaceInvaders::State& s = AsInvaders(*env).state();
  StepResult r = env->Step(MinatarAction(5));
  EXPECT_TRUE(s.f_bullet_map[8][5]);  // fired this step, already one row up
  EXPECT_EQ(s.shot_timer, 4);
  for (int t = 2; t <= 5; ++t) {
    r = env->Step(MinatarAction(5));  // cool-down: nothing fires
    EXPECT_EQ(r.reward, 0.0);
  }
  int bullets = 0;
  for (const auto& row : s.f_bullet_map)
    for (bool b : row) bullets += b ? 1 : 0;
  EXPECT_EQ(bullets, 1);
  r = env->Step(MinatarAction(0));  // step 6: the bullet reaches (3, 5)
  EXPECT_EQ(r.reward, 1.0);
  EXPECT_FALSE(s.alien_map[3][5]);
  EXPECT_FALSE(s.f_bullet_map[3][5]);
}

TEST(MinatarSpaceInvaders, TunnellingWithoutHit) {
  auto env = Make("MinAtar/SpaceInvaders-v0", {{"sticky_action_prob", 0.0}});
  env->Reset(std::uint64_t{0});
  SpaceInvaders::State& s = AsInvaders(*env).mutable_state();
  s.alien_map = {};
  s.alien_map[4][0] = true;     // moving left at column 0: the formation descends
  s.f_bullet_map[5][0] = true;  // rises to (4, 0) this step
  s.alien_move_timer = 0;
  s.alien_shot_timer = 5;
  const StepResult r = env->Step(MinatarAction(0));
  // They swapped cells without meeting after the motion: no hit (§9.7).
  EXPECT_EQ(r.reward, 0.0);
  EXPECT_TRUE(s.alien_map[5][0]);
  EXPECT_TRUE(s.f_bullet_map[4][0]);
  EXPECT_EQ(s.alien_dir, 1);
}

TEST(MinatarSpaceInvaders, ClearingAWaveRampsAndRefills) {
  for (bool ramping : {true, false}) {
    auto env = Make("MinAtar/SpaceInvaders-v0",
                    {{"sticky_action_prob", 0.0}, {"difficulty_ramping", ramping}});
    env->Reset(std::uint64_t{0});
    SpaceInvaders::State& s = AsInvaders(*env).mutable_state();
    s.alien_map = {};
    s.alien_map[3][5] = true;
    s.f_bullet_map[4][5] = true;
    const StepResult r = env->Step(MinatarAction(0));
    EXPECT_EQ(r.reward, 1.0);
    EXPECT_EQ(AsInvaders(*env).Observe().Count(1), 24);
    EXPECT_EQ(s.enemy_move_interval, ramping ? 11 : 12);
    EXPECT_EQ(s.ramp_index, ramping ? 1 : 0);
    EXPECT_EQ(AsMinAtar(*env).difficulty_ramp(), ramping ? 1 : 0);
  }
}

TEST(MinatarSpaceInvaders, GoldenResetHash) {
  auto env = Make("MinAtar/SpaceInvaders-v0");
  MinatarFnv fnv;
  fnv.Add(env->Reset(std::uint64_t{0}));
  EXPECT_EQ(fnv.value(), 0xf8766fbde2a9a1fcull);
}

TEST(MinatarSpaceInvaders, GoldenProtocolA) {
  ExpectMinatarProtocolA(
      "MinAtar/SpaceInvaders-v0",
      {{0, {46, 3, 2233, 0xd79bbe4eeffcda52ull, 0}, {107, 7, 4979, 0x003dd4d6d13a564eull, 2}},
       {1, {17, 2, 871, 0xc11e2b7b0802009eull, 0}, {27, 3, 1322, 0x610b488c2b834439ull, 5}},
       {2, {17, 1, 889, 0x846adf7d5cb02dd6ull, 3}, {56, 6, 2466, 0x90793cada8d51861ull, 0}}});
}

TEST(MinatarSpaceInvaders, GoldenProtocolB) {
  const MinatarTotals d = MinatarProtocolB("MinAtar/SpaceInvaders-v0", {});
  EXPECT_EQ(d.steps, 5789);
  EXPECT_EQ(d.ret, 344);
  EXPECT_EQ(d.hash, 0x8d91e3a8663ce8beull);
  EXPECT_EQ(d.max_ramp, 0);
  const MinatarTotals p0 = MinatarProtocolB("MinAtar/SpaceInvaders-v0", MinatarNoStickyNoRamp());
  EXPECT_EQ(p0.steps, 5607);
  EXPECT_EQ(p0.ret, 355);
  EXPECT_EQ(p0.hash, 0xab05baa30f9d4a58ull);
}

}  // namespace
}  // namespace mnemo::envs
