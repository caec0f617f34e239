// LunarLander-v2 / LunarLanderContinuous-v2 against specs/gymnasium-envs.md §15 (task) and §17.2
// (Box2D 2.4.1 vs pybox2d 2.3), plus the scripted controller of lunar_lander_heuristic.h.
#include "envs/box2d/lunar_lander.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "core/errors.h"
#include "envs/box2d/lunar_lander_heuristic.h"
#include "envs/heuristic.h"
#include "envs/registry.h"
#include "tests/envs/box2d_testing.h"
#include "tests/envs/env_testing.h"

namespace mnemo::envs {
namespace {

using C = LunarLanderConstants;
constexpr const char* kDiscrete = "LunarLander-v2";
constexpr const char* kContinuous = "LunarLanderContinuous-v2";

LunarLander& AsLander(Env& env) {
  return dynamic_cast<LunarLander&>(env.Unwrapped());
}

// A uniformly random action of the env's space (an index for Discrete(4)).
Eigen::VectorXd LunarLanderRandomAction(const Space& space, Rng& rng) {
  if (space.is_discrete()) return Eigen::VectorXd::Constant(1, static_cast<double>(rng.Below(4)));
  Eigen::VectorXd a(space.dim());
  for (int i = 0; i < space.dim(); ++i) a(i) = rng.Uniform(space.low()(i), space.high()(i));
  return a;
}

Eigen::VectorXd Noop(const Env& env) {
  return Eigen::VectorXd::Zero(env.action_space().dim());
}

double Shaping(const std::array<double, 8>& s) {  // §15.3.8
  return -100 * std::sqrt(s[0] * s[0] + s[1] * s[1]) - 100 * std::sqrt(s[2] * s[2] + s[3] * s[3]) -
         100 * std::abs(s[4]) + 10 * s[6] + 10 * s[7];
}

// Lets the lander fall for a few steps so the legs' joints have pulled their anchors together,
// then places it (lunar_lander.h, PlaceLander).
void Place(LunarLander& lander,
           double x,
           double y,
           double angle = 0,
           double vx = 0,
           double vy = 0,
           double omega = 0) {
  lander.Reset(3);
  const Eigen::VectorXd noop = Eigen::VectorXd::Zero(lander.action_space().dim());
  for (int t = 0; t < 30; ++t) lander.Step(noop);
  lander.PlaceLander(x, y, angle, vx, vy, omega);
}

TEST(LunarLander, RegistrationAndSpaces) {
  for (const char* id : {kDiscrete, kContinuous}) {
    const EnvSpec& spec = FindEnv(id);
    EXPECT_EQ(spec.max_episode_steps, 1000) << id;
    ASSERT_TRUE(spec.reward_threshold.has_value());
    EXPECT_EQ(*spec.reward_threshold, 200.0);
    EXPECT_EQ(spec.family, "box2d");
    EXPECT_TRUE(HasHeuristic(id)) << id;
  }
  auto d = Make(kDiscrete), c = Make(kContinuous);
  EXPECT_EQ(d->id(), kDiscrete);
  EXPECT_EQ(c->id(), kContinuous);
  EXPECT_TRUE(d->action_space().is_discrete());
  EXPECT_EQ(d->action_space().n(), 4);
  EXPECT_FALSE(c->action_space().is_discrete());
  EXPECT_EQ(c->action_space().dim(), 2);
  EXPECT_EQ(c->action_space().dtype(), DType::kFloat32);
  EXPECT_EQ(c->action_space().low(), Eigen::Vector2d(-1, -1));
  EXPECT_EQ(c->action_space().high(), Eigen::Vector2d(1, 1));
  EXPECT_DOUBLE_EQ(d->dt(), 0.02);
  // v2's declared observation bounds (§15.3.7), as float32.
  const Space& obs = d->observation_space();
  ASSERT_EQ(obs.dim(), 8);
  EXPECT_EQ(obs.dtype(), DType::kFloat32);
  const double pi_f = static_cast<float>(std::numbers::pi);
  const std::vector<double> high = {1.5, 1.5, 5, 5, pi_f, 5, 1, 1};
  const std::vector<double> low = {-1.5, -1.5, -5, -5, -pi_f, -5, 0, 0};
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(obs.high()(i), high[i]) << i;
    EXPECT_EQ(obs.low()(i), low[i]) << i;
  }
  // The `continuous` option works through either id, as Gymnasium's kwargs do.
  EXPECT_FALSE(Make(kDiscrete, {{"continuous", true}})->action_space().is_discrete());
  EXPECT_TRUE(Make(kContinuous, {{"continuous", false}})->action_space().is_discrete());
}

TEST(LunarLander, BodiesFixturesAndJointsMatchTheSpec) {
  auto env = MakeUnlimited(kDiscrete);
  LunarLander& l = AsLander(*env);
  env->Reset(4);
  b2World* w = l.world();
  EXPECT_EQ(w->GetGravity().y, -10.0f);
  EXPECT_EQ(w->GetGravity().x, 0.0f);
  EXPECT_TRUE(w->GetAllowSleeping());  // the landing signal needs it (§17.2.3)
  EXPECT_EQ(w->GetBodyCount(), 4);     // moon, lander, 2 legs
  EXPECT_EQ(w->GetJointCount(), 2);

  // Lander: area 0.963333 m², density 5 ⇒ 4.81667 kg; legs 0.071111 kg (§15.1).
  EXPECT_NEAR(l.lander()->GetMass(), 4.81667, 5e-6);
  const b2Fixture* lf = l.lander()->GetFixtureList();
  ASSERT_NE(lf, nullptr);
  EXPECT_EQ(lf->GetNext(), nullptr);
  EXPECT_EQ(lf->GetFriction(), 0.1f);
  EXPECT_EQ(lf->GetRestitution(), 0.0f);
  EXPECT_EQ(lf->GetDensity(), 5.0f);
  EXPECT_EQ(lf->GetFilterData().categoryBits, 0x0010);
  EXPECT_EQ(lf->GetFilterData().maskBits, 0x0001);
  EXPECT_EQ(static_cast<const b2PolygonShape*>(lf->GetShape())->m_count, 6);
  for (int i = 0; i < 2; ++i) {
    b2Body* leg = l.leg(i);
    EXPECT_NEAR(leg->GetMass(), 0.0711111, 5e-7) << i;
    const b2Fixture* f = leg->GetFixtureList();
    EXPECT_EQ(f->GetFriction(), 0.2f);  // Box2D default
    EXPECT_EQ(f->GetFilterData().categoryBits, 0x0020);
    EXPECT_EQ(f->GetFilterData().maskBits, 0x0001);
  }
  // legs[0] (i = −1) on the +x side, legs[1] on the −x side (after the reset's one step).
  EXPECT_GT(l.leg(0)->GetPosition().x, l.lander()->GetPosition().x);
  EXPECT_LT(l.leg(1)->GetPosition().x, l.lander()->GetPosition().x);

  // Joints: motor 40 N·m at ∓0.3 rad/s, limits [0.4, 0.9] and [−0.9, −0.4] from the reference
  // angle, anchors as listed.
  int seen = 0;
  for (b2Joint* j = w->GetJointList(); j != nullptr; j = j->GetNext()) {
    ASSERT_EQ(j->GetType(), e_revoluteJoint);
    auto* r = static_cast<b2RevoluteJoint*>(j);
    EXPECT_EQ(r->GetBodyA(), l.lander());
    const int k = r->GetBodyB() == l.leg(0) ? 0 : 1;
    ASSERT_EQ(r->GetBodyB(), l.leg(k));
    const double i = k == 0 ? -1.0 : 1.0;
    EXPECT_TRUE(r->IsMotorEnabled());
    EXPECT_TRUE(r->IsLimitEnabled());
    EXPECT_EQ(r->GetMaxMotorTorque(), 40.0f);
    EXPECT_EQ(r->GetMotorSpeed(), static_cast<float>(0.3 * i));
    EXPECT_EQ(r->GetLowerLimit(), static_cast<float>(k == 0 ? 0.4 : -0.9));
    EXPECT_EQ(r->GetUpperLimit(), static_cast<float>(k == 0 ? 0.9 : -0.4));
    // §15.2.6: leg angle − lander angle at creation (leg i at i·0.05, the lander at 0).
    EXPECT_EQ(r->GetReferenceAngle(), static_cast<float>(i * 0.05)) << k;
    EXPECT_EQ(r->GetLocalAnchorA(), b2Vec2(0, 0));
    EXPECT_EQ(r->GetLocalAnchorB().x, static_cast<float>(i * 20.0 / 30.0));
    EXPECT_EQ(r->GetLocalAnchorB().y, static_cast<float>(18.0 / 30.0));
    ++seen;
  }
  EXPECT_EQ(seen, 2);
}

using testing::ExpectPressedOnLimit;

// §15.2.6: the limits [0.4, 0.9] (legs[0], i = −1) and [−0.9, −0.4] (legs[1], i = +1) count from
// the reference angle i·0.05, so a leg's angle relative to the lander stays in [0.35, 0.85] and
// [−0.85, −0.35]. In flight the motors (0.3·i rad/s, 40 N·m) hold each leg on its inner limit,
// ±0.35; a torque larger than the motor's pushes it onto its outer limit, ±0.85. With a reference
// of 0 the legs would rest 0.05 further out (±0.4, ±0.9), more than the slop allows.
TEST(LunarLander, LegAnglesCountFromTheReferenceAngleUnderLoad) {
  auto env = MakeUnlimited(kDiscrete);
  LunarLander& l = AsLander(*env);
  const auto relative = [&l](int k) { return l.leg(k)->GetAngle() - l.lander()->GetAngle(); };
  const auto joint_angle = [&l](int k) {
    for (b2JointEdge* e = l.lander()->GetJointList(); e != nullptr; e = e->next)
      if (e->other == l.leg(k)) return static_cast<b2RevoluteJoint*>(e->joint)->GetJointAngle();
    ADD_FAILURE() << "no joint to leg " << k;
    return 0.0f;
  };
  Place(l, 10.0, 12.0);  // high above the pad (3.3): the next 50 steps fall 5 m
  for (int t = 0; t < 20; ++t) env->Step(Noop(*env));
  ASSERT_FALSE(l.leg_contact(0) || l.leg_contact(1) || l.game_over());
  // The motors turn legs[0] down (−0.3 rad/s) and legs[1] up (+0.3 rad/s): the inner limits.
  ExpectPressedOnLimit(relative(0), 0.35, false, "legs[0] in flight");
  ExpectPressedOnLimit(relative(1), -0.35, true, "legs[1] in flight");
  ExpectPressedOnLimit(joint_angle(0), 0.4, false, "joint 0 in flight");
  ExpectPressedOnLimit(joint_angle(1), -0.4, true, "joint 1 in flight");
  // Spread the legs with 100 N·m each (opposite, so the assembly gets no net torque).
  for (int t = 0; t < 30; ++t) {
    l.leg(0)->ApplyTorque(100.0f, true);
    l.leg(1)->ApplyTorque(-100.0f, true);
    env->Step(Noop(*env));
  }
  ASSERT_FALSE(l.leg_contact(0) || l.leg_contact(1) || l.game_over());
  ExpectPressedOnLimit(relative(0), 0.85, true, "legs[0] spread");
  ExpectPressedOnLimit(relative(1), -0.85, false, "legs[1] spread");
  ExpectPressedOnLimit(joint_angle(0), 0.9, true, "joint 0 spread");
  ExpectPressedOnLimit(joint_angle(1), -0.9, false, "joint 1 spread");
}

TEST(LunarLander, TerrainIsTwoSidedEdgesThroughTheSmoothedHeights) {
  auto env = MakeUnlimited(kDiscrete);
  LunarLander& l = AsLander(*env);
  for (std::uint64_t seed : {0, 1, 2, 3, 4}) {
    env->Reset(seed);
    const auto& y = l.smooth_y();
    // The pad: h[3..7] = H/4 ⇒ smooth_y[4..6] = 0.99·H/4 = 3.3 (factor 0.33, not 1/3).
    for (int i = 4; i <= 6; ++i) EXPECT_NEAR(y[i], 0.99 * C::kH / 4, 1e-12) << i;
    for (int i = 0; i < C::kChunks; ++i) {
      EXPECT_GE(y[i], 0.0);
      EXPECT_LT(y[i], 0.99 * C::kH / 2);  // three heights in [0, H/2)
    }
    b2Body* moon = nullptr;
    for (b2Body* b = l.world()->GetBodyList(); b != nullptr; b = b->GetNext())
      if (b->GetType() == b2_staticBody) moon = b;
    ASSERT_NE(moon, nullptr);
    std::vector<const b2Fixture*> fixtures;  // Box2D lists them newest first
    for (const b2Fixture* f = moon->GetFixtureList(); f != nullptr; f = f->GetNext())
      fixtures.insert(fixtures.begin(), f);
    ASSERT_EQ(fixtures.size(), 11u);
    for (int k = 0; k < 11; ++k) {
      ASSERT_EQ(fixtures[k]->GetType(), b2Shape::e_edge);
      const auto* e = static_cast<const b2EdgeShape*>(fixtures[k]->GetShape());
      EXPECT_FALSE(e->m_oneSided) << k;  // SetTwoSided (§17.2.1)
      EXPECT_EQ(fixtures[k]->GetFilterData().categoryBits, 0x0001);
      if (k == 0) {  // the base (0,0)–(W,0) with the default friction
        EXPECT_EQ(fixtures[k]->GetFriction(), 0.2f);
        EXPECT_EQ(e->m_vertex1, b2Vec2(0, 0));
        EXPECT_EQ(e->m_vertex2, b2Vec2(20, 0));
        continue;
      }
      const int i = k - 1;
      EXPECT_EQ(fixtures[k]->GetFriction(), 0.1f);
      EXPECT_EQ(e->m_vertex1, b2Vec2(2.0f * i, static_cast<float>(y[i])));
      EXPECT_EQ(e->m_vertex2, b2Vec2(2.0f * (i + 1), static_cast<float>(y[i + 1])));
    }
  }
}

TEST(LunarLander, ResetReturnsTheObservationOfOneNoopStepFromTheTopCentre) {
  auto env = MakeUnlimited(kDiscrete);
  LunarLander& l = AsLander(*env);
  double max_vx = 0, max_vy = 0, sum_vx = 0;
  const int n = 300;
  for (int k = 0; k < n; ++k) {
    const Eigen::VectorXd obs = env->Reset(100 + k);
    const b2Vec2 p = l.lander()->GetPosition(), v = l.lander()->GetLinearVelocity();
    // One 1/50 s step from (10, 40/3) at rest, pushed by at most 1000 N per axis.
    const double dv = 1000.0 * 0.02 / l.lander()->GetMass();
    EXPECT_LE(std::abs(v.x), dv + 1e-3);
    EXPECT_LE(std::abs(v.y + 10 * 0.02), dv + 1e-3);
    EXPECT_NEAR(p.x, 10.0, 0.02 * dv + 1e-4);
    EXPECT_NEAR(p.y, C::kH, 0.02 * (dv + 0.2) + 1e-4);
    EXPECT_EQ(obs(6), 0.0);
    EXPECT_EQ(obs(7), 0.0);
    EXPECT_FALSE(l.game_over());
    max_vx = std::max(max_vx, std::abs(double(v.x)));
    max_vy = std::max(max_vy, std::abs(v.y + 0.2));
    sum_vx += v.x;
  }
  // The push is U(−1000, 1000)² N: it spreads over nearly the whole range, centred on 0.
  const double dv = 1000.0 * 0.02 / 4.96;
  EXPECT_GT(max_vx, 0.9 * dv);
  EXPECT_GT(max_vy, 0.9 * dv);
  EXPECT_NEAR(sum_vx / n, 0.0, 4 * dv / std::sqrt(3.0 * n));
}

TEST(LunarLander, ObservationIsTheScaledFloat32BodyState) {
  auto env = MakeUnlimited(kContinuous);
  LunarLander& l = AsLander(*env);
  env->Reset(8);
  Rng rng(8);
  for (int t = 0; t < 200; ++t) {
    const StepResult r = env->Step(LunarLanderRandomAction(env->action_space(), rng));
    const b2Body* b = l.lander();
    const b2Vec2 p = b->GetPosition(), v = b->GetLinearVelocity();
    const std::array<double, 8> expected = {(p.x - 10.0) / 10.0,
                                            (p.y - (C::kH / 4 + 18.0 / 30.0)) / (C::kH / 2),
                                            v.x * 10.0 / 50.0,
                                            v.y * (C::kH / 2) / 50.0,
                                            b->GetAngle(),
                                            20.0 * b->GetAngularVelocity() / 50.0,
                                            l.leg_contact(0) ? 1.0 : 0.0,
                                            l.leg_contact(1) ? 1.0 : 0.0};
    const std::array<double, 8> s = l.State();
    for (int i = 0; i < 8; ++i) {
      EXPECT_NEAR(s[i], expected[i], 1e-15 * (1 + std::abs(expected[i]))) << i;
      EXPECT_EQ(r.observation(i), static_cast<float>(s[i])) << "float32 cast, entry " << i;
    }
    EXPECT_TRUE(r.observation(6) == 0.0 || r.observation(6) == 1.0);
    if (r.terminated) break;
  }
}

TEST(LunarLander, HeuristicFlightsStayInsideTheDeclaredBounds) {
  // The bounds are declared, not enforced; a flown episode stays inside them except that a strong
  // upward push at reset can lift s1 a little above 1.5: at most (40/3 + v²/2g − 3.9333)/6.6667
  // with v = 1000·0.02/4.96 m/s.
  const double v = 1000 * 0.02 / 4.96,
               s1_max = (C::kH + v * v / 20 - (C::kH / 4 + 0.6)) / (C::kH / 2);
  for (const char* id : {kDiscrete, kContinuous}) {
    auto env = Make(id);
    auto controller = MakeHeuristic(id);
    const Space& space = env->observation_space();
    for (std::uint64_t seed = 0; seed < 5; ++seed) {
      Eigen::VectorXd obs = env->Reset(seed);
      controller->Reset();
      for (int t = 0; t < 1000; ++t) {
        for (int i = 0; i < 8; ++i) {
          EXPECT_GE(obs(i), space.low()(i)) << id << " seed " << seed << " entry " << i;
          EXPECT_LE(obs(i), i == 1 ? s1_max : space.high()(i)) << id << " entry " << i;
        }
        const StepResult r = env->Step(controller->Act(obs));
        obs = r.observation;
        if (r.terminated || r.truncated) break;
      }
    }
  }
}

TEST(LunarLander, RewardTermsAddUpAndFollowTheirFormulas) {
  for (const char* id : {kDiscrete, kContinuous}) {
    auto env = Make(id);
    LunarLander& l = AsLander(*env);
    Rng rng(3);
    env->Reset(11);
    double prev = Shaping(l.State());  // set by the reset's noop step
    int terminal_steps = 0, steps = 0;
    for (int t = 0; t < 3000; ++t) {
      const Eigen::VectorXd a = LunarLanderRandomAction(env->action_space(), rng);
      const StepResult r = env->Step(a);
      ++steps;
      const double sum = r.info.at("reward_shaping") + r.info.at("reward_main_fuel") +
                         r.info.at("reward_side_fuel") + r.info.at("reward_terminal");
      ASSERT_EQ(sum, r.reward) << id << " step " << t;
      const double shaping = Shaping(l.State());
      EXPECT_EQ(r.info.at("shaping"), shaping);
      // Engine powers: discrete 1 or 0; continuous m = (clip(a0)+1)/2 if a0 > 0, s =
      // clip(|a1|, 0.5, 1) if |a1| > 0.5 (a clipped and cast to float32).
      double m = 0, s = 0;
      if (l.options().continuous) {
        const double a0 = static_cast<float>(a(0)), a1 = static_cast<float>(a(1));
        if (a0 > 0) m = (a0 + 1) / 2;
        if (std::abs(a1) > 0.5) s = std::abs(a1);
      } else {
        m = a(0) == 2 ? 1 : 0;
        s = (a(0) == 1 || a(0) == 3) ? 1 : 0;
      }
      EXPECT_EQ(r.info.at("main_power"), m);
      EXPECT_EQ(r.info.at("side_power"), s);
      if (r.terminated) {
        ++terminal_steps;
        EXPECT_EQ(std::abs(r.reward), 100.0);
        EXPECT_EQ(r.info.at("reward_terminal"), r.reward);
        EXPECT_EQ(r.info.at("reward_shaping"), 0.0);
        EXPECT_EQ(r.info.at("reward_main_fuel"), 0.0);
        EXPECT_EQ(r.info.at("reward_side_fuel"), 0.0);
        // −100 iff game over or |s0| ≥ 1, unless asleep (+100 wins).
        const bool asleep = !l.lander()->IsAwake();
        EXPECT_EQ(r.reward, asleep ? 100.0 : -100.0);
        if (!asleep) {
          EXPECT_TRUE(l.game_over() || std::abs(l.State()[0]) >= 1.0);
        }
      } else {
        EXPECT_FALSE(l.game_over());
        EXPECT_LT(std::abs(l.State()[0]), 1.0);
        EXPECT_EQ(r.info.at("reward_terminal"), 0.0);
        EXPECT_EQ(r.info.at("reward_shaping"), shaping - prev);
        EXPECT_EQ(r.info.at("reward_main_fuel"), -0.3 * m);
        EXPECT_EQ(r.info.at("reward_side_fuel"), -0.03 * s);
      }
      prev = shaping;
      if (r.terminated || r.truncated) {
        env->Reset();
        prev = Shaping(l.State());
      }
    }
    EXPECT_GT(terminal_steps, 10) << id;  // random play ends often (crashes)
  }
}

TEST(LunarLander, SharedChecksOnTheContinuousVariant) {
  // env_testing.h's generic checks sample Box actions, so they apply to the continuous id only;
  // the tests below cover both ids with Discrete(4) sampled as indices.
  testing::ExpectDeterministic(kContinuous);
  testing::ExpectRewardTermsAddUp(
      kContinuous, {"reward_shaping", "reward_main_fuel", "reward_side_fuel", "reward_terminal"});
}

TEST(LunarLander, SameSeedSameTrajectoryAndResetRebuildsTheWorld) {
  for (const char* id : {kDiscrete, kContinuous}) {
    for (const bool wind : {false, true}) {
      const Options options{{"enable_wind", wind}};
      auto a = Make(id, options), b = Make(id, options), c = Make(id, options);
      Eigen::VectorXd oa = a->Reset(123), ob = b->Reset(123);
      ASSERT_EQ(oa, ob);
      EXPECT_NE(oa, c->Reset(124));
      Rng actions(7);
      std::vector<Eigen::VectorXd> first_episode;
      for (int t = 0; t < 400; ++t) {
        const Eigen::VectorXd act = LunarLanderRandomAction(a->action_space(), actions);
        const StepResult ra = a->Step(act), rb = b->Step(act);
        ASSERT_EQ(ra.observation, rb.observation) << id << " step " << t;
        ASSERT_EQ(ra.reward, rb.reward);
        ASSERT_EQ(ra.terminated, rb.terminated);
        ASSERT_EQ(ra.info, rb.info);
        if (ra.terminated || ra.truncated) {
          ASSERT_EQ(a->Reset(), b->Reset());
        }
      }
      // A used env reset with a seed replays that seed exactly (a fresh world, v3 semantics).
      auto fresh = Make(id, options);
      EXPECT_EQ(a->Reset(55), fresh->Reset(55));
      Rng again(9), again2(9);
      for (int t = 0; t < 100; ++t) {
        const StepResult ra = a->Step(LunarLanderRandomAction(a->action_space(), again));
        const StepResult rf = fresh->Step(LunarLanderRandomAction(fresh->action_space(), again2));
        ASSERT_EQ(ra.observation, rf.observation) << t;
        if (ra.terminated) break;
      }
    }
  }
}

TEST(LunarLander, UnseededFirstResetIsSeedZero) {
  auto a = Make(kDiscrete), b = Make(kDiscrete);
  EXPECT_EQ(a->Reset(), b->Reset(0));
  // Step before any Reset acts on the state Reset(0) gives.
  auto c = Make(kDiscrete), d = Make(kDiscrete);
  d->Reset(0);
  EXPECT_EQ(c->Step(Eigen::VectorXd::Constant(1, 2)).observation,
            d->Step(Eigen::VectorXd::Constant(1, 2)).observation);
}

TEST(LunarLander, CrashOnTheBodyEndsWithMinusOneHundred) {
  auto env = MakeUnlimited(kDiscrete);
  LunarLander& l = AsLander(*env);
  Place(l, 10.0, 5.0, std::numbers::pi, 0, -1);  // upside down over the pad
  for (int t = 0; t < 100; ++t) {
    const StepResult r = env->Step(Noop(*env));
    if (r.terminated) {
      EXPECT_TRUE(l.game_over());
      EXPECT_EQ(r.reward, -100.0);
      EXPECT_EQ(r.info.at("reward_terminal"), -100.0);
      EXPECT_EQ(r.info.at("game_over"), 1.0);
      EXPECT_EQ(r.info.at("awake"), 1.0);
      EXPECT_LT(std::abs(l.State()[0]), 1.0);  // it is the contact, not the bounds
      return;
    }
    ASSERT_FALSE(l.game_over());
  }
  FAIL() << "the upside-down lander should have hit the pad";
}

TEST(LunarLander, CrashAtFixedSeedsUnderFreeFall) {
  // Engines off from the start: the lander falls ~9 m onto the terrain, far faster than the legs'
  // springs can absorb, and the body hits the ground.
  auto env = MakeUnlimited(kDiscrete);
  LunarLander& l = AsLander(*env);
  for (std::uint64_t seed : {0, 1, 2}) {
    env->Reset(seed);
    bool ended = false;
    for (int t = 0; t < 300 && !ended; ++t) {
      const StepResult r = env->Step(Noop(*env));
      if (r.terminated) {
        ended = true;
        EXPECT_EQ(r.reward, -100.0) << seed;
        EXPECT_TRUE(l.game_over() || std::abs(l.State()[0]) >= 1.0) << seed;
      }
    }
    EXPECT_TRUE(ended) << seed;
  }
}

TEST(LunarLander, OutOfBoundsIsInclusiveAtAbsXEqualToOne) {
  auto env = MakeUnlimited(kDiscrete);
  LunarLander& l = AsLander(*env);
  // Placed exactly at x = 20 at rest, in the air: the symmetric assembly does not move sideways
  // in one step, so s0 = (20 − 10)/10 = 1 exactly ⇒ terminated with −100 (|s0| ≥ 1).
  Place(l, 20.0, 10.0);
  StepResult r = env->Step(Noop(*env));
  ASSERT_EQ(l.State()[0], 1.0);
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.reward, -100.0);
  EXPECT_FALSE(l.game_over());
  // Just inside on either side: flying on.
  for (const double x : {19.9, 0.1}) {
    Place(l, x, 10.0);
    r = env->Step(Noop(*env));
    EXPECT_LT(std::abs(l.State()[0]), 1.0);
    EXPECT_FALSE(r.terminated) << x;
  }
  Place(l, -0.5, 10.0);
  r = env->Step(Noop(*env));
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.reward, -100.0);
}

TEST(LunarLander, LandingAtRestEndsWithPlusOneHundredWhenTheBodySleeps) {
  auto env = MakeUnlimited(kContinuous);
  LunarLander& l = AsLander(*env);
  Place(l, 10.0, 3.95);  // legs a few cm above the pad, upright, at rest
  bool both_down = false;
  for (int t = 0; t < 200; ++t) {
    const StepResult r = env->Step(Noop(*env));
    both_down = both_down || (l.leg_contact(0) && l.leg_contact(1));
    if (r.terminated) {
      EXPECT_TRUE(both_down);
      EXPECT_FALSE(l.lander()->IsAwake());
      EXPECT_FALSE(l.game_over());
      EXPECT_EQ(r.reward, 100.0);
      EXPECT_EQ(r.info.at("reward_terminal"), 100.0);
      EXPECT_EQ(r.info.at("awake"), 0.0);
      EXPECT_EQ(r.observation(6), 1.0);
      EXPECT_EQ(r.observation(7), 1.0);
      // Box2D needs 0.5 s (25 steps) below the sleep tolerances first.
      EXPECT_GE(t, 25);
      // Firing the main engine wakes the lander and lifts it: the leg flags go back to 0
      // (EndContact).
      for (int k = 0; k < 40; ++k) env->Step(Eigen::Vector2d(1.0, 0.0));
      EXPECT_TRUE(l.lander()->IsAwake());
      EXPECT_FALSE(l.leg_contact(0));
      EXPECT_FALSE(l.leg_contact(1));
      return;
    }
  }
  FAIL() << "the lander never came to rest";
}

TEST(LunarLander, RestWinsOverAnEarlierCrash) {
  // Gymnasium checks "not awake" second: a crashed lander that keeps being stepped until it
  // sleeps gets +100 although game_over stays set.
  auto env = MakeUnlimited(kDiscrete);
  LunarLander& l = AsLander(*env);
  Place(l, 10.0, 4.3, std::numbers::pi / 2);  // on its side just over the pad
  bool crashed = false;
  for (int t = 0; t < 1000; ++t) {
    const StepResult r = env->Step(Noop(*env));
    if (!r.terminated) continue;
    ASSERT_TRUE(l.game_over());
    if (!crashed) {
      EXPECT_EQ(r.reward, -100.0);
    }
    crashed = true;
    if (!l.lander()->IsAwake()) {
      EXPECT_EQ(r.reward, 100.0);
      EXPECT_EQ(r.info.at("game_over"), 1.0);
      return;
    }
    EXPECT_EQ(r.reward, -100.0);
  }
  FAIL() << "the lander never fell asleep";
}

// Linear and angular momentum of the lander with its legs, the angular one about the assembly's
// centre of mass. Joint forces are internal and gravity acts at the centre of mass, so in the air
// one step changes them by exactly the engine impulses J (plus M·g·dt) and Σ (P − C) × J.
struct Momenta {
  Eigen::Vector2d linear = Eigen::Vector2d::Zero(), com = Eigen::Vector2d::Zero();
  double angular = 0, mass = 0;
};

Momenta MomentaOf(LunarLander& l) {
  Momenta m;
  const std::array<b2Body*, 3> bodies = {l.lander(), l.leg(0), l.leg(1)};
  const auto v2 = [](const b2Vec2& v) { return Eigen::Vector2d(v.x, v.y); };
  for (b2Body* b : bodies) {
    m.mass += b->GetMass();
    m.linear += b->GetMass() * v2(b->GetLinearVelocity());
    m.com += b->GetMass() * v2(b->GetWorldCenter());
  }
  m.com /= m.mass;
  const Eigen::Vector2d v = m.linear / m.mass;
  for (b2Body* b : bodies) {
    const Eigen::Vector2d r = v2(b->GetWorldCenter()) - m.com, u = v2(b->GetLinearVelocity()) - v;
    // b2Body::GetInertia is about the body origin; the spin term needs it about its own centre.
    const double spin = b->GetInertia() - b->GetMass() * b->GetLocalCenter().LengthSquared();
    m.angular += spin * b->GetAngularVelocity() + b->GetMass() * (r.x() * u.y() - r.y() * u.x());
  }
  return m;
}

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

TEST(LunarLander, EngineImpulsesFollowTheSpecFormulas) {
  // §15.3.2–4 with tip = (sin θ, cos θ), side = (−cos θ, sin θ), d0, d1 ∈ [−1/30, 1/30]:
  //   main  o = tip·(+x, −y)·(4/30 + 2·d0) + side·(+x, −y)·d1, J = −13·m·o at P = pos + o;
  //   side  o = tip·(+x, −y)·d0 + side·(+x, −y)·(3·d1 + 0.4·dir), J = −0.6·s·o at
  //         P = pos + o + (−tip.x·17/30, tip.y·14/30).
  // Along the body axes up = (−tip.x, tip.y) and bx = (tip.y, tip.x) the impulses are
  //   J·up = 13·m·(4/30 + 2·d0) + 0.6·s·d0,  J·bx = 13·m·d1 + 0.6·s·(3·d1 + 0.4·dir),
  // so each step's dispersion can be read back from the measured impulse, must lie in its range,
  // and must predict the measured angular impulse; over many steps d0 and d1 average to 0.
  struct Case {
    const char* id;
    Eigen::VectorXd action;
    double m, s, dir;
  };
  const std::vector<Case> cases = {
      {kDiscrete, Eigen::VectorXd::Constant(1, 0), 0, 0, 0},
      {kDiscrete, Eigen::VectorXd::Constant(1, 2), 1, 0, 0},
      {kDiscrete, Eigen::VectorXd::Constant(1, 1), 0, 1, -1},
      {kDiscrete, Eigen::VectorXd::Constant(1, 3), 0, 1, +1},
      {kContinuous, Eigen::Vector2d(0.0, 0.5), 0, 0, 0},  // thresholds are strict
      {kContinuous, Eigen::Vector2d(0.5, 0.0), 0.75, 0, 0},
      {kContinuous, Eigen::Vector2d(-1.0, -0.75), 0, 0.75, -1},
      {kContinuous, Eigen::Vector2d(-1.0, 0.9), 0, static_cast<float>(0.9), +1},
      {kContinuous, Eigen::Vector2d(1.0, 1.0), 1, 1, +1},  // both engines, one dispersion
      {kContinuous, Eigen::Vector2d(0.2, -0.6), static_cast<float>(0.2) / 2 + 0.5,
       static_cast<float>(0.6), -1}};
  const int n = 400;
  const double tol = 1e-5;  // float32 state of ~10 m and ~1 kg·m/s, summed over three bodies
  for (const Case& c : cases) {
    auto env = MakeUnlimited(c.id);
    LunarLander& l = AsLander(*env);
    Place(l, 10.0, 10.0);
    double sum_d0 = 0, sum_d1 = 0;
    for (int k = 0; k < n; ++k) {
      const double angle = -0.6 + 1.2 * k / (n - 1);
      l.PlaceLander(10.0, 10.0, angle, 0, 0, 0);  // upright to ±0.6 rad, at rest, in the air
      const Momenta before = MomentaOf(l);
      const double theta = l.lander()->GetAngle();
      const Eigen::Vector2d pos(l.lander()->GetPosition().x, l.lander()->GetPosition().y);
      const StepResult r = env->Step(c.action);
      ASSERT_FALSE(l.leg_contact(0) || l.leg_contact(1) || l.game_over());
      EXPECT_EQ(r.info.at("main_power"), c.m);
      EXPECT_EQ(r.info.at("side_power"), c.s);
      const Momenta after = MomentaOf(l);
      const Eigen::Vector2d J =
          after.linear - before.linear - Eigen::Vector2d(0, -10.0 * before.mass / 50.0);
      const double dL = after.angular - before.angular;
      if (c.m == 0 && c.s == 0) {
        EXPECT_NEAR(J.norm(), 0.0, tol);
        EXPECT_NEAR(dL, 0.0, tol);
        continue;
      }
      const Eigen::Vector2d tip(std::sin(theta), std::cos(theta)), side(-tip.y(), tip.x());
      const Eigen::Vector2d up(-tip.x(), tip.y()), bx(tip.y(), tip.x());
      const double km = 13 * c.m, ks = 0.6 * c.s;
      const double d0 = (J.dot(up) - km * 4 / 30) / (2 * km + ks);
      const double d1 = (J.dot(bx) - ks * 0.4 * c.dir) / (km + 3 * ks);
      EXPECT_LE(std::abs(d0), 1.0 / 30 + tol) << c.id << " " << c.action.transpose();
      EXPECT_LE(std::abs(d1), 1.0 / 30 + tol) << c.id << " " << c.action.transpose();
      sum_d0 += d0;
      sum_d1 += d1;
      const auto flip = [](const Eigen::Vector2d& v) { return Eigen::Vector2d(v.x(), -v.y()); };
      const Eigen::Vector2d o_main = flip(tip) * (4.0 / 30 + 2 * d0) + flip(side) * d1;
      const Eigen::Vector2d o_side = flip(tip) * d0 + flip(side) * (3 * d1 + 0.4 * c.dir);
      const Eigen::Vector2d p_main = pos + o_main;
      const Eigen::Vector2d p_side =
          pos + o_side + Eigen::Vector2d(-tip.x() * 17 / 30, tip.y() * 14 / 30);
      const Eigen::Vector2d j_main = -km * o_main, j_side = -ks * o_side;
      EXPECT_NEAR((j_main + j_side - J).norm(), 0.0, tol);
      const double predicted =
          Cross(p_main - before.com, j_main) + Cross(p_side - before.com, j_side);
      EXPECT_NEAR(dL, predicted, tol) << c.id << " " << c.action.transpose() << " angle " << angle;
    }
    if (c.m == 0 && c.s == 0) continue;
    // U(−1/30, 1/30) has standard deviation 1/(30·√3): the means lie within 4 standard errors.
    const double se = 1.0 / (30 * std::sqrt(3.0 * n));
    EXPECT_NEAR(sum_d0 / n, 0.0, 4 * se) << c.id << " " << c.action.transpose();
    EXPECT_NEAR(sum_d1 / n, 0.0, 4 * se) << c.id << " " << c.action.transpose();
  }
}

TEST(LunarLander, ContinuousActionsAreClippedToTheBox) {
  auto a = MakeUnlimited(kContinuous), b = MakeUnlimited(kContinuous);
  a->Reset(21);
  b->Reset(21);
  for (int t = 0; t < 30; ++t) {
    const Eigen::Vector2d big(t % 2 ? 7.0 : -3.0, t % 3 ? -5.0 : 2.5);
    const Eigen::Vector2d clipped = big.cwiseMax(-1.0).cwiseMin(1.0);
    const StepResult ra = a->Step(big), rb = b->Step(clipped);
    ASSERT_EQ(ra.observation, rb.observation) << t;
    ASSERT_EQ(ra.reward, rb.reward) << t;
  }
}

TEST(LunarLander, BadActionsAreRejectedAndLeaveTheStateUntouched) {
  const std::vector<std::pair<const char*, std::vector<Eigen::VectorXd>>> cases = {
      {kDiscrete,
       {Eigen::VectorXd(), Eigen::VectorXd::Zero(2), Eigen::VectorXd::Constant(1, 4),
        Eigen::VectorXd::Constant(1, -1), Eigen::VectorXd::Constant(1, 1.5),
        Eigen::VectorXd::Constant(1, std::nan("")), Eigen::VectorXd::Constant(1, INFINITY)}},
      {kContinuous,
       {Eigen::VectorXd(), Eigen::VectorXd::Zero(1), Eigen::VectorXd::Zero(3),
        Eigen::Vector2d(std::nan(""), 0), Eigen::Vector2d(0, -INFINITY)}}};
  for (const auto& [id, bad_actions] : cases) {
    auto env = Make(id), twin = Make(id);
    LunarLander& l = AsLander(*env);
    env->Reset(5);
    twin->Reset(5);
    const Eigen::VectorXd good = Eigen::VectorXd::Constant(env->action_space().dim(), 1.0);
    env->Step(good);
    twin->Step(good);
    const b2Transform pose = l.lander()->GetTransform();
    const float angle = l.lander()->GetAngle();
    const b2Vec2 velocity = l.lander()->GetLinearVelocity();
    for (const Eigen::VectorXd& bad : bad_actions) {
      try {
        env->Step(bad);
        ADD_FAILURE() << id << ": a bad action was accepted";
      } catch (const InvalidArgument& e) {
        EXPECT_NE(std::string(e.what()).find("action"), std::string::npos) << e.what();
      }
      EXPECT_EQ(l.lander()->GetTransform().p, pose.p);
      EXPECT_EQ(l.lander()->GetAngle(), angle);
      EXPECT_EQ(l.lander()->GetTransform().q.s, pose.q.s);
      EXPECT_EQ(l.lander()->GetLinearVelocity(), velocity);
    }
    // Nothing moved and no random number was drawn: the next steps match the twin's exactly.
    for (int t = 0; t < 20; ++t) {
      const StepResult r = env->Step(good), rt = twin->Step(good);
      ASSERT_EQ(r.observation, rt.observation) << id << " step " << t;
      ASSERT_EQ(r.reward, rt.reward);
    }
  }
}

TEST(LunarLander, OptionsAreValidatedWithGymnasiumsRanges) {
  // gravity in (−12, 0) (Gymnasium asserts); wind_power in [0, 20] and turbulence_power in
  // [0, 2] (Gymnasium warns; rejected here, lunar_lander.h).
  for (const double g : std::vector<double>{-12.0, 0.0, 1.0, -13.0, -INFINITY})
    EXPECT_THROW(Make(kDiscrete, {{"gravity", g}}), InvalidArgument) << g;
  for (const double w : std::vector<double>{-0.1, 20.1, INFINITY})
    EXPECT_THROW(Make(kDiscrete, {{"wind_power", w}}), InvalidArgument) << w;
  for (const double p : std::vector<double>{-0.1, 2.1})
    EXPECT_THROW(Make(kContinuous, {{"turbulence_power", p}}), InvalidArgument) << p;
  EXPECT_THROW(Make(kDiscrete, {{"wind_power", std::nan("")}}), InvalidArgument);
  EXPECT_NO_THROW(Make(kDiscrete, {{"gravity", -11.99}, {"wind_power", 0.0}}));
  EXPECT_NO_THROW(Make(kDiscrete, {{"wind_power", 20.0}, {"turbulence_power", 2.0}}));
  EXPECT_NO_THROW(Make(kDiscrete, {{"turbulence_power", 0.0}, {"enable_wind", true}}));
  try {
    Make(kDiscrete, {{"wind_power", 25.0}});
    FAIL();
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("wind_power"), std::string::npos) << what;
    EXPECT_NE(what.find("25"), std::string::npos) << what;
  }
  try {
    Make(kDiscrete, {{"wind", 5.0}});
    FAIL();
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("wind"), std::string::npos) << what;
    EXPECT_NE(what.find("turbulence_power"), std::string::npos) << what;  // listed as valid
  }
  EXPECT_THROW(Make(kDiscrete, {{"enable_wind", 1.0}}), InvalidArgument);
  EXPECT_THROW(Make(kDiscrete, {{"continuous", std::string("yes")}}), InvalidArgument);
  // gravity reaches the world.
  auto low_g = MakeUnlimited(kDiscrete, {{"gravity", -5.0}});
  low_g->Reset(0);
  EXPECT_EQ(AsLander(*low_g).world()->GetGravity().y, -5.0f);
}

TEST(LunarLander, WindAndTurbulenceFollowTheirProfilesWhileAirborne) {
  const double wind_power = 12.0, turbulence = 0.8;
  auto env = MakeUnlimited(
      kContinuous,
      {{"enable_wind", true}, {"wind_power", wind_power}, {"turbulence_power", turbulence}});
  LunarLander& l = AsLander(*env);
  std::vector<int> phases;
  for (std::uint64_t seed : {1, 2, 3, 4}) {
    env->Reset(seed);
    EXPECT_GE(l.wind_idx(), -9999 + 1);  // drawn in [−9999, 9999), +1 for the reset's step
    EXPECT_LT(l.wind_idx(), 9999 + 1);
    phases.push_back(l.wind_idx());
  }
  EXPECT_NE(phases[0], phases[1]);  // re-drawn at every reset (v3 semantics)
  env->Reset(7);
  auto again = MakeUnlimited(kContinuous, {{"enable_wind", true}});
  again->Reset(7);
  EXPECT_EQ(AsLander(*again).wind_idx(), l.wind_idx());  // same seed, same phase
  const auto profile = [](int k) {
    return std::tanh(std::sin(0.02 * k) + std::sin(0.01 * std::numbers::pi * k));
  };
  auto controller = MakeHeuristic(kContinuous);
  Eigen::VectorXd obs = env->Reset(7);
  int airborne_steps = 0, touching_steps = 0;
  for (int t = 0; t < 1000; ++t) {
    const int k = l.wind_idx(), j = l.torque_idx();
    const bool airborne = !l.leg_contact(0) && !l.leg_contact(1);
    const StepResult r = env->Step(controller->Act(obs));
    obs = r.observation;
    if (airborne) {
      ++airborne_steps;
      EXPECT_DOUBLE_EQ(r.info.at("wind_force"), profile(k) * wind_power);
      EXPECT_DOUBLE_EQ(r.info.at("wind_torque"), profile(j) * turbulence);
      EXPECT_EQ(l.wind_idx(), k + 1);
      EXPECT_EQ(l.torque_idx(), j + 1);
    } else {
      ++touching_steps;
      EXPECT_EQ(r.info.at("wind_force"), 0.0);
      EXPECT_EQ(r.info.at("wind_torque"), 0.0);
      EXPECT_EQ(l.wind_idx(), k);
      EXPECT_EQ(l.torque_idx(), j);
    }
    if (r.terminated) break;
  }
  EXPECT_GT(airborne_steps, 50);
  EXPECT_GT(touching_steps, 5);
  // In the air with the engines off, one step changes the assembly's momentum by the wind
  // impulse F·dt (applied at the lander's centre) and its angular momentum by τ·dt plus F's moment.
  Place(l, 10.0, 10.0);
  for (int t = 0; t < 20; ++t) {
    const Momenta before = MomentaOf(l);
    const Eigen::Vector2d lander_com(l.lander()->GetWorldCenter().x,
                                     l.lander()->GetWorldCenter().y);
    const StepResult r = env->Step(Eigen::Vector2d(0.0, 0.0));
    const Momenta after = MomentaOf(l);
    const Eigen::Vector2d impulse(r.info.at("wind_force") / 50.0, 0.0);
    const Eigen::Vector2d dp = after.linear - before.linear;
    EXPECT_NEAR(dp.x(), impulse.x(), 1e-5);
    EXPECT_NEAR(after.angular - before.angular,
                r.info.at("wind_torque") / 50.0 + Cross(lander_com - before.com, impulse), 1e-5);
  }
  // Without enable_wind, no wind.
  auto calm = MakeUnlimited(kContinuous);
  calm->Reset(7);
  EXPECT_EQ(calm->Step(Eigen::Vector2d(0, 0)).info.at("wind_force"), 0.0);
}

struct EpisodeStats {
  int landed = 0, episodes = 0;
  double mean_return = 0;
};

EpisodeStats RunHeuristic(const char* id, int episodes, const Options& options = {}) {
  auto env = Make(id, options);
  auto controller = MakeHeuristic(id);
  EpisodeStats stats;
  for (int seed = 0; seed < episodes; ++seed) {
    Eigen::VectorXd obs = env->Reset(1000 + seed);
    controller->Reset();
    double ret = 0;
    for (;;) {
      const StepResult r = env->Step(controller->Act(obs));
      obs = r.observation;
      ret += r.reward;
      if (r.terminated && r.reward == 100.0) ++stats.landed;
      if (r.terminated || r.truncated) break;
    }
    stats.mean_return += ret / episodes;
    ++stats.episodes;
  }
  return stats;
}

// Measured (Box2D 2.4.1, seeds 1000..1019): LunarLander-v2 20/20 landed at rest, mean return
// 252.2; LunarLanderContinuous-v2 20/20, mean 263.2. (Seeds 0..499: discrete 500/500, mean 254.7,
// min 198.3; continuous 500/500, mean 264.7, min 151.3.)
TEST(LunarLanderHeuristic, LandsMostEpisodesWithAMeanReturnWellAbove200) {
  for (const char* id : {kDiscrete, kContinuous}) {
    const EpisodeStats s = RunHeuristic(id, 20);
    EXPECT_GE(s.landed, 18) << id;
    EXPECT_GT(s.mean_return, 230.0) << id;
    std::printf("%s heuristic: %d/%d landed at rest, mean return %.1f\n", id, s.landed, s.episodes,
                s.mean_return);
  }
}

TEST(LunarLanderHeuristic, CopesWithOtherGravity) {
  // lunar_lander_heuristic.h: the discrete bang-bang needs no gravity estimate, the continuous
  // controller's integral takes it up. Measured (seeds 1000..1009): gravity −5: 10/10 landed,
  // means 270.9 (discrete) and 276.7 (continuous); gravity −11.5: 10/10, means 249.8 and 264.0.
  for (const double g : {-5.0, -11.5})
    for (const char* id : {kDiscrete, kContinuous}) {
      const EpisodeStats s = RunHeuristic(id, 10, {{"gravity", g}});
      EXPECT_GE(s.landed, 8) << id << " gravity " << g;
      EXPECT_GT(s.mean_return, 200.0) << id << " gravity " << g;
      std::printf("%s gravity %g heuristic: %d/%d landed, mean return %.1f\n", id, g, s.landed,
                  s.episodes, s.mean_return);
    }
}

TEST(LunarLanderHeuristic, DiscreteActionsAreIndicesAndContinuousStayInTheBox) {
  LunarLanderHeuristic d(false), c(true);
  auto env = Make(kContinuous), discrete = Make(kDiscrete);
  Eigen::VectorXd obs = env->Reset(2);
  for (int t = 0; t < 300; ++t) {
    const Eigen::VectorXd ad = d.Act(obs), ac = c.Act(obs);
    ASSERT_EQ(ad.size(), 1);
    EXPECT_TRUE(discrete->action_space().Contains(ad));
    ASSERT_EQ(ac.size(), 2);
    EXPECT_TRUE(env->action_space().Contains(ac));
    const StepResult r = env->Step(ac);
    obs = r.observation;
    if (r.terminated) break;
  }
}

// Uniformly random actions crash almost every episode. Gymnasium's documentation prints no number
// for a random policy; the figure users know is about −200 per episode (range −100 to −250 here):
// e.g. the README of github.com/celisun/Playing_atari_with_Reinforcement_Learning reports for
// LunarLander-v2 "random agent: average r = −2.5, duration = 80 steps/episode" (≈ −200 per
// episode), and untrained agents' published evaluations on huggingface.co sit around −150 to −210.
// Measured here over seeds 0..99: discrete −197.6 (sd 117, 92 steps/episode), continuous −231.6
// (sd 155, 108 steps/episode).
TEST(LunarLander, RandomPolicyMeanReturnIsInTheFamiliarRange) {
  for (const char* id : {kDiscrete, kContinuous}) {
    auto env = Make(id);
    Rng rng(env->action_space().is_discrete() ? 1 : 2);
    const int n = 100;
    double mean = 0;
    int crashes = 0;
    for (int ep = 0; ep < n; ++ep) {
      env->Reset(ep);
      double ret = 0;
      for (;;) {
        const StepResult r = env->Step(LunarLanderRandomAction(env->action_space(), rng));
        ret += r.reward;
        if (r.terminated && r.reward < 0) ++crashes;
        if (r.terminated || r.truncated) break;
      }
      mean += ret / n;
    }
    EXPECT_GT(mean, -250.0) << id;
    EXPECT_LT(mean, -100.0) << id;
    EXPECT_GE(crashes, 90) << id;
    std::printf("%s random policy: mean return %.1f over %d episodes, %d crashes\n", id, mean, n,
                crashes);
  }
}

}  // namespace
}  // namespace mnemo::envs
