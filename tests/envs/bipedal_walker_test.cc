// BipedalWalker-v3 / BipedalWalkerHardcore-v3 against specs/gymnasium-envs.md §14 (and §17.2).
#include "envs/box2d/bipedal_walker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "core/errors.h"
#include "envs/box2d/bipedal_walker_heuristic.h"
#include "envs/heuristic.h"
#include "envs/wrappers/time_limit.h"
#include "tests/envs/box2d_testing.h"
#include "tests/envs/env_testing.h"

namespace mnemo::envs {
namespace {

using namespace bipedal;

BipedalWalker& AsWalker(Env& env) {
  return dynamic_cast<BipedalWalker&>(env.Unwrapped());
}

Eigen::VectorXd BipedalWalkerRandomAction(Rng& rng) {
  Eigen::VectorXd a(4);
  for (int i = 0; i < 4; ++i) a(i) = rng.Uniform(-1.0, 1.0);
  return a;
}

double F32(double x) {
  return static_cast<double>(static_cast<float>(x));
}

// The terrain height at x, interpolated between the terrain points (normal terrain: the edges are
// the only terrain there is).
double GroundAt(const BipedalWalker& w, double x) {
  const int i = static_cast<int>(x / kTerrainStep);
  const double t = (x - w.terrain_x()[i]) / (w.terrain_x()[i + 1] - w.terrain_x()[i]);
  return w.terrain_y()[i] + t * (w.terrain_y()[i + 1] - w.terrain_y()[i]);
}

// The fraction along the lidar ray at `angle` (from straight down, towards +x) of its closest
// crossing with the terrain polyline, 1 if none: an independent ray cast.
double ClosestTerrainHit(BipedalWalker& w, double angle) {
  const double px = w.hull()->GetPosition().x, py = w.hull()->GetPosition().y;
  const double dx = std::sin(angle) * kLidarRange, dy = -std::cos(angle) * kLidarRange;
  double best = 1.0;
  for (int i = 0; i + 1 < kTerrainLength; ++i) {
    const double ex = w.terrain_x()[i + 1] - w.terrain_x()[i];
    const double ey = w.terrain_y()[i + 1] - w.terrain_y()[i];
    const double den = dx * ey - dy * ex;
    if (den == 0.0) continue;
    const double qx = w.terrain_x()[i] - px, qy = w.terrain_y()[i] - py;
    const double t = (qx * ey - qy * ex) / den;  // along the ray
    const double u = (qx * dy - qy * dx) / den;  // along the edge
    if (t >= 0.0 && t <= 1.0 && u >= 0.0 && u <= 1.0) best = std::min(best, t);
  }
  return best;
}

// Everything the walker's state consists of, to compare states exactly.
std::vector<double> WalkerState(BipedalWalker& w) {
  std::vector<double> s;
  std::vector<b2Body*> bodies = {w.hull(), w.legs()[0], w.legs()[1], w.legs()[2], w.legs()[3]};
  for (b2Body* b : bodies) {
    s.insert(s.end(),
             {b->GetPosition().x, b->GetPosition().y, b->GetAngle(), b->GetLinearVelocity().x,
              b->GetLinearVelocity().y, b->GetAngularVelocity()});
  }
  for (b2RevoluteJoint* j : w.joints())
    s.insert(s.end(), {j->GetMotorSpeed(), j->GetMaxMotorTorque()});
  s.push_back(w.game_over());
  s.push_back(w.ground_contact(0));
  s.push_back(w.ground_contact(1));
  return s;
}

TEST(BipedalWalker, RegistrationAndSpaces) {
  const EnvSpec& normal = FindEnv("BipedalWalker-v3");
  const EnvSpec& hard = FindEnv("BipedalWalkerHardcore-v3");
  EXPECT_EQ(normal.max_episode_steps, 1600);
  EXPECT_EQ(hard.max_episode_steps, 2000);
  EXPECT_EQ(normal.reward_threshold, 300.0);
  EXPECT_EQ(hard.reward_threshold, 300.0);
  EXPECT_EQ(normal.family, "box2d");
  EXPECT_EQ(hard.family, "box2d");

  auto env = Make("BipedalWalker-v3");
  EXPECT_EQ(env->id(), "BipedalWalker-v3");
  EXPECT_DOUBLE_EQ(env->dt(), 0.02);
  const Space& act = env->action_space();
  EXPECT_EQ(act.dim(), 4);
  EXPECT_EQ(act.dtype(), DType::kFloat32);
  EXPECT_EQ(act.low(), Eigen::VectorXd::Constant(4, -1.0));
  EXPECT_EQ(act.high(), Eigen::VectorXd::Constant(4, 1.0));
  const Space& obs = env->observation_space();
  EXPECT_EQ(obs.dim(), 24);
  EXPECT_EQ(obs.dtype(), DType::kFloat32);
  const double pi = F32(std::numbers::pi);
  for (int i : {0, 4, 6, 9, 11}) EXPECT_EQ(obs.high()(i), pi) << i;  // angles ±π
  for (int i : {1, 2, 3, 5, 7, 10, 12}) EXPECT_EQ(obs.high()(i), 5.0) << i;
  for (int i : {8, 13}) {  // contacts: declared [-0, 5]
    EXPECT_EQ(obs.low()(i), 0.0);
    EXPECT_EQ(obs.high()(i), 5.0);
  }
  for (int i = 14; i < 24; ++i) {
    EXPECT_EQ(obs.low()(i), -1.0);
    EXPECT_EQ(obs.high()(i), 1.0);
  }
  EXPECT_FALSE(AsWalker(*env).options().hardcore);

  // §17.2.6: hardcore through BipedalWalker-v3 keeps the 1600-step limit.
  auto hard_v3 = Make("BipedalWalker-v3", {{"hardcore", true}});
  EXPECT_TRUE(AsWalker(*hard_v3).options().hardcore);
  EXPECT_EQ(dynamic_cast<TimeLimit&>(*hard_v3).max_episode_steps(), 1600);
  auto hardcore = Make("BipedalWalkerHardcore-v3");
  EXPECT_TRUE(AsWalker(*hardcore).options().hardcore);
  EXPECT_EQ(dynamic_cast<TimeLimit&>(*hardcore).max_episode_steps(), 2000);
  EXPECT_EQ(hardcore->id(), "BipedalWalkerHardcore-v3");
}

TEST(BipedalWalker, UnknownOptionIsRejectedByName) {
  try {
    Make("BipedalWalker-v3", {{"hard_core", true}});
    FAIL() << "unknown option accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("hard_core"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("hardcore"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Make("BipedalWalker-v3", {{"hardcore", 1.0}}), InvalidArgument);
}

TEST(BipedalWalker, BodiesFixturesAndJointsMatchTheSpec) {
  auto env = MakeUnlimited("BipedalWalker-v3");
  BipedalWalker& w = AsWalker(*env);
  env->Reset(3);
  b2World* world = w.world();
  EXPECT_EQ(world->GetGravity().x, 0.0f);
  EXPECT_EQ(world->GetGravity().y, -10.0f);
  EXPECT_TRUE(world->GetAllowSleeping());
  // 199 terrain edges (one static body each) + hull + 4 leg parts; 4 joints.
  EXPECT_EQ(world->GetBodyCount(), 199 + 5);
  EXPECT_EQ(world->GetJointCount(), 4);

  // §14.1/§14.2 masses (6 significant digits) and fixture parameters.
  EXPECT_NEAR(w.hull()->GetMass(), 5.42222, 5e-6);
  EXPECT_NEAR(w.legs()[0]->GetMass(), 0.302222, 5e-7);
  EXPECT_NEAR(w.legs()[1]->GetMass(), 0.241778, 5e-7);
  EXPECT_EQ(w.legs()[2]->GetMass(), w.legs()[0]->GetMass());
  EXPECT_EQ(w.legs()[3]->GetMass(), w.legs()[1]->GetMass());
  const b2Fixture* hull_fixture = w.hull()->GetFixtureList();
  EXPECT_FLOAT_EQ(hull_fixture->GetFriction(), 0.1f);
  EXPECT_EQ(hull_fixture->GetRestitution(), 0.0f);
  EXPECT_EQ(static_cast<const b2PolygonShape*>(hull_fixture->GetShape())->m_count, 5);
  for (const b2Body* b : {w.hull(), w.legs()[0], w.legs()[1], w.legs()[2], w.legs()[3]}) {
    EXPECT_EQ(b->GetFixtureList()->GetFilterData().categoryBits, 0x0020);
    EXPECT_EQ(b->GetFixtureList()->GetFilterData().maskBits, 0x0001);
    EXPECT_EQ(b->GetType(), b2_dynamicBody);
  }
  EXPECT_FLOAT_EQ(w.legs()[0]->GetFixtureList()->GetFriction(), 0.2f);
  int edges = 0;
  for (const b2Body* b = world->GetBodyList(); b != nullptr; b = b->GetNext()) {
    if (b->GetType() != b2_staticBody) continue;
    const b2Fixture* f = b->GetFixtureList();
    ASSERT_EQ(f->GetType(), b2Shape::e_edge);
    EXPECT_FALSE(static_cast<const b2EdgeShape*>(f->GetShape())->m_oneSided);  // §17.2.1
    EXPECT_FLOAT_EQ(f->GetFriction(), 2.5f);
    EXPECT_EQ(f->GetFilterData().categoryBits, 0x0001);
    EXPECT_EQ(f->GetFilterData().maskBits, 0xFFFF);
    ++edges;
  }
  EXPECT_EQ(edges, 199);

  // Joints: bodies, exact local anchors, reference angles, limits, motors.
  for (int side = 0; side < 2; ++side) {
    const double i = side == 0 ? -1.0 : 1.0;
    b2RevoluteJoint* hip = w.joints()[2 * side];
    b2RevoluteJoint* knee = w.joints()[2 * side + 1];
    EXPECT_EQ(hip->GetBodyA(), w.hull());
    EXPECT_EQ(hip->GetBodyB(), w.legs()[2 * side]);
    EXPECT_EQ(knee->GetBodyA(), w.legs()[2 * side]);
    EXPECT_EQ(knee->GetBodyB(), w.legs()[2 * side + 1]);
    EXPECT_EQ(hip->GetLocalAnchorA(), b2Vec2(0.0f, static_cast<float>(kLegDown)));
    EXPECT_EQ(hip->GetLocalAnchorB(), b2Vec2(0.0f, static_cast<float>(kLegH / 2)));
    EXPECT_EQ(knee->GetLocalAnchorA(), b2Vec2(0.0f, static_cast<float>(-kLegH / 2)));
    EXPECT_EQ(knee->GetLocalAnchorB(), b2Vec2(0.0f, static_cast<float>(kLegH / 2)));
    // §14.2: referenceAngle = angle_B − angle_A at creation. The hull starts at 0 and both parts
    // of leg i at i·0.05: i·0.05 at the hip, 0 at the knee.
    EXPECT_EQ(hip->GetReferenceAngle(), static_cast<float>(i * 0.05)) << "side " << side;
    EXPECT_EQ(knee->GetReferenceAngle(), 0.0f) << "side " << side;
    EXPECT_FLOAT_EQ(hip->GetLowerLimit(), -0.8f);
    EXPECT_FLOAT_EQ(hip->GetUpperLimit(), 1.1f);
    EXPECT_FLOAT_EQ(knee->GetLowerLimit(), -1.6f);
    EXPECT_FLOAT_EQ(knee->GetUpperLimit(), -0.1f);
    EXPECT_TRUE(hip->IsLimitEnabled() && hip->IsMotorEnabled());
    EXPECT_TRUE(knee->IsLimitEnabled() && knee->IsMotorEnabled());
    EXPECT_FALSE(hip->GetCollideConnected());
    // Reset's own step used action 0: speed 0, torque cap 0 (the creation values are gone).
    EXPECT_EQ(hip->GetMotorSpeed(), 0.0f);
    EXPECT_EQ(hip->GetMaxMotorTorque(), 0.0f);
  }
}

TEST(BipedalWalker, ResetTakesOnePhysicsStepAndSetsTheShapingBaseline) {
  auto env = MakeUnlimited("BipedalWalker-v3");
  BipedalWalker& w = AsWalker(*env);
  const Eigen::VectorXd obs = env->Reset(9);
  // The hull started at (TERRAIN_STEP·TERRAIN_STARTPAD/2, TERRAIN_HEIGHT + 2·LEG_H), at rest.
  EXPECT_NE(w.hull()->GetPosition().y, static_cast<float>(kTerrainHeight + 2 * kLegH));
  EXPECT_NEAR(w.hull()->GetPosition().x, kTerrainStep * kTerrainStartpad / 2, 0.01);
  EXPECT_NE(obs(2), 0.0);  // the random push U(−5, 5) N for one step
  const double x0 = w.hull()->GetPosition().x;
  const double angle0 = w.hull()->GetAngle();
  const StepResult r = env->Step(Eigen::VectorXd::Zero(4));
  const double x1 = w.hull()->GetPosition().x, angle1 = w.hull()->GetAngle();
  EXPECT_DOUBLE_EQ(r.info.at("reward_forward"), 130.0 * x1 / kScale - 130.0 * x0 / kScale);
  EXPECT_DOUBLE_EQ(r.info.at("reward_angle"), -(5.0 * std::abs(angle1) - 5.0 * std::abs(angle0)));
  EXPECT_EQ(r.info.at("reward_torque"), 0.0);
}

TEST(BipedalWalker, StepBeforeResetThrows) {
  auto env = MakeUnlimited("BipedalWalker-v3");
  EXPECT_THROW(env->Step(Eigen::VectorXd::Zero(4)), InvalidArgument);
}

TEST(BipedalWalker, NormalTerrainIsGrassWithAFlatStartPad) {
  for (std::uint64_t seed : {0, 1, 2}) {
    auto env = MakeUnlimited("BipedalWalker-v3");
    BipedalWalker& w = AsWalker(*env);
    env->Reset(seed);
    ASSERT_EQ(w.terrain_x().size(), 200u);
    ASSERT_EQ(w.terrain_y().size(), 200u);
    EXPECT_TRUE(w.obstacles().empty());
    for (int i = 0; i < 200; ++i) EXPECT_EQ(w.terrain_x()[i], i * kTerrainStep);
    // No randomness before i > TERRAIN_STARTPAD, and y starts at TERRAIN_HEIGHT: flat.
    for (int i = 0; i <= kTerrainStartpad; ++i) EXPECT_EQ(w.terrain_y()[i], kTerrainHeight) << i;
    bool rough = false;
    for (int i = 1; i < 200; ++i) {
      const double dy = w.terrain_y()[i] - w.terrain_y()[i - 1];
      EXPECT_LT(std::abs(dy), 0.25) << "grass changes slowly, i = " << i;
      rough = rough || dy != 0.0;
    }
    EXPECT_TRUE(rough);
  }
}

TEST(BipedalWalker, HardcoreTerrainHasStumpsStairsAndPits) {
  int stumps = 0, stairs = 0, pits = 0;
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    auto env = MakeUnlimited("BipedalWalkerHardcore-v3");
    BipedalWalker& w = AsWalker(*env);
    env->Reset(seed);
    ASSERT_FALSE(w.obstacles().empty()) << "seed " << seed;
    int polygons = 0;
    for (const b2Body* b = w.world()->GetBodyList(); b != nullptr; b = b->GetNext()) {
      if (b->GetType() != b2_staticBody) continue;
      const b2Fixture* f = b->GetFixtureList();
      if (f->GetType() != b2Shape::e_polygon) continue;
      ++polygons;
      EXPECT_FLOAT_EQ(f->GetFriction(), 2.5f);
      EXPECT_EQ(f->GetFilterData().categoryBits, 0x0001);
    }
    int expected_polygons = 0;
    for (const BipedalWalker::Obstacle& o : w.obstacles()) {
      EXPECT_GE(o.start, kTerrainStartpad) << "no obstacle on the start pad";
      expected_polygons += o.polygons;
      const int i = o.start;
      switch (o.kind) {
        case BipedalWalker::Obstacle::Kind::kStump:
          ++stumps;
          EXPECT_EQ(o.polygons, 1);
          break;
        case BipedalWalker::Obstacle::Kind::kStairs:
          ++stairs;
          EXPECT_TRUE(o.polygons == 3 || o.polygons == 4) << o.polygons;
          // Under the steps (width 4) the terrain line ramps by one TERRAIN_STEP per 4 points.
          if (i + 5 < kTerrainLength) {
            EXPECT_NEAR(std::abs(w.terrain_y()[i + 5] - w.terrain_y()[i + 1]), kTerrainStep, 1e-12);
          }
          break;
        case BipedalWalker::Obstacle::Kind::kPit:
          ++pits;
          EXPECT_EQ(o.polygons, 2);  // the two walls
          // The pit floor lies 4·TERRAIN_STEP below the ground before it.
          if (i + 1 < kTerrainLength) {
            EXPECT_NEAR(w.terrain_y()[i + 1], w.terrain_y()[i] - 4 * kTerrainStep, 1e-12);
          }
          break;
      }
    }
    EXPECT_EQ(polygons, expected_polygons) << "seed " << seed;
    EXPECT_EQ(w.world()->GetBodyCount(), 199 + 5 + polygons);
  }
  EXPECT_GT(stumps, 0);
  EXPECT_GT(stairs, 0);
  EXPECT_GT(pits, 0);
}

TEST(BipedalWalker, ObservationScalingsAndBounds) {
  auto env = MakeUnlimited("BipedalWalker-v3");
  BipedalWalker& w = AsWalker(*env);
  env->Reset(4);
  Rng rng(8);
  bool saw_contact = false, saw_lidar_hit = false;
  for (int t = 0; t < 300; ++t) {
    const StepResult r = env->Step(BipedalWalkerRandomAction(rng));
    const Eigen::VectorXd& o = r.observation;
    ASSERT_EQ(o.size(), 24);
    for (int i = 0; i < 24; ++i) ASSERT_EQ(o(i), F32(o(i))) << "float32 entry " << i;
    const b2Body* hull = w.hull();
    EXPECT_EQ(o(0), F32(hull->GetAngle()));
    EXPECT_EQ(o(1), F32(2.0 * hull->GetAngularVelocity() / kFps));
    EXPECT_EQ(o(2), F32(0.3 * hull->GetLinearVelocity().x * (kViewportW / kScale) / kFps));
    EXPECT_EQ(o(3), F32(0.3 * hull->GetLinearVelocity().y * (kViewportH / kScale) / kFps));
    for (int side = 0; side < 2; ++side) {
      const b2RevoluteJoint* hip = w.joints()[2 * side];
      const b2RevoluteJoint* knee = w.joints()[2 * side + 1];
      const int b = 4 + 5 * side;
      EXPECT_EQ(o(b), F32(hip->GetJointAngle()));
      // joint angle = angle_B − angle_A − referenceAngle: i·0.05 at the hip of leg i, 0 at the
      // knee (§14.2).
      const double i = side == 0 ? -1.0 : 1.0;
      EXPECT_NEAR(o(b), w.legs()[2 * side]->GetAngle() - hull->GetAngle() - i * 0.05, 1e-6);
      EXPECT_EQ(o(b + 1), F32(hip->GetJointSpeed() / kSpeedHip));
      EXPECT_EQ(o(b + 2), F32(knee->GetJointAngle() + 1.0));
      EXPECT_NEAR(o(b + 2) - 1.0,
                  w.legs()[2 * side + 1]->GetAngle() - w.legs()[2 * side]->GetAngle(), 1e-6);
      EXPECT_EQ(o(b + 3), F32(knee->GetJointSpeed() / kSpeedKnee));
      EXPECT_EQ(o(b + 4), w.ground_contact(side) ? 1.0 : 0.0);
      saw_contact = saw_contact || o(b + 4) == 1.0;
    }
    for (int k = 0; k < 10; ++k) {
      EXPECT_GE(o(14 + k), 0.0);
      EXPECT_LE(o(14 + k), 1.0);
      EXPECT_EQ(o(14 + k), w.lidar()[k]);
      saw_lidar_hit = saw_lidar_hit || o(14 + k) < 1.0;
    }
    // Lidar ray 0 points straight down: it hits the terrain edge below the hull origin.
    const double depth = hull->GetPosition().y - GroundAt(w, hull->GetPosition().x);
    if (depth < kLidarRange) {
      EXPECT_NEAR(o(14), depth / kLidarRange, 2e-5) << "t " << t;
    }
    for (int k = 0; k < 10; ++k)
      EXPECT_NEAR(o(14 + k), ClosestTerrainHit(w, 1.5 * k / 10.0), 2e-5) << "ray " << k;
    if (r.terminated) break;
  }
  EXPECT_TRUE(saw_contact);
  EXPECT_TRUE(saw_lidar_hit);
}

TEST(BipedalWalker, RewardTermsAddUpAndFollowTheirFormulas) {
  testing::ExpectRewardTermsAddUp(
      "BipedalWalker-v3", {"reward_forward", "reward_angle", "reward_torque", "reward_fall"});
  testing::ExpectRewardTermsAddUp("BipedalWalkerHardcore-v3", {"reward_forward", "reward_angle",
                                                               "reward_torque", "reward_fall"});
  auto env = MakeUnlimited("BipedalWalker-v3");
  BipedalWalker& w = AsWalker(*env);
  env->Reset(6);
  Rng rng(2);
  double x_prev = w.hull()->GetPosition().x, angle_prev = w.hull()->GetAngle();
  for (int t = 0; t < 200; ++t) {
    Eigen::VectorXd a =
        1.5 * BipedalWalkerRandomAction(rng);  // beyond the box: the cost clips |a| at 1
    const StepResult r = env->Step(a);
    if (r.terminated) break;
    double cost = 0.0;
    for (int j = 0; j < 4; ++j) cost += 0.00035 * 80.0 * std::min(std::abs(a(j)), 1.0);
    EXPECT_NEAR(r.info.at("reward_torque"), -cost, 1e-15);
    const double x = w.hull()->GetPosition().x, angle = w.hull()->GetAngle();
    EXPECT_EQ(r.info.at("x_position"), x);
    EXPECT_NEAR(r.info.at("reward_forward"), 130.0 * (x - x_prev) / kScale, 1e-12);
    EXPECT_NEAR(r.info.at("reward_angle"), -5.0 * (std::abs(angle) - std::abs(angle_prev)), 1e-12);
    EXPECT_EQ(r.info.at("reward_fall"), 0.0);
    EXPECT_EQ(r.info.at("hull_contact"), 0.0);
    x_prev = x;
    angle_prev = angle;
  }
}

TEST(BipedalWalker, HullContactEndsTheEpisodeWithMinus100) {
  // Zero action: no torque at all, the legs fold and the hull drops onto the terrain.
  auto env = MakeUnlimited("BipedalWalker-v3");
  BipedalWalker& w = AsWalker(*env);
  env->Reset(1);
  for (int t = 0; t < 500; ++t) {
    const StepResult r = env->Step(Eigen::VectorXd::Zero(4));
    if (!r.terminated) {
      EXPECT_FALSE(w.game_over());
      continue;
    }
    EXPECT_TRUE(w.game_over());
    EXPECT_EQ(r.reward, -100.0);
    EXPECT_EQ(r.info.at("reward_fall"), -100.0);
    EXPECT_EQ(r.info.at("reward_forward"), 0.0);
    EXPECT_EQ(r.info.at("hull_contact"), 1.0);
    EXPECT_GT(r.info.at("x_position"), 0.0);
    return;
  }
  FAIL() << "a limp walker should fall within 500 steps";
}

// Moves the walker rigidly by (dx, dy).
void Shift(BipedalWalker& w, double dx, double dy) {
  for (b2Body* b : {w.hull(), w.legs()[0], w.legs()[1], w.legs()[2], w.legs()[3]})
    b->SetTransform(b->GetPosition() + b2Vec2(static_cast<float>(dx), static_cast<float>(dy)),
                    b->GetAngle());
}

// §14.2: the hip observation of leg i is the thigh's angle relative to the hull minus the joint's
// reference i·0.05, so obs[4] = rel(−1) + 0.05 and obs[9] = rel(+1) − 0.05 (with a reference of 0
// both would be off by 0.05). Right after Reset the legs still hang close to where they were
// created (relative angle i·0.05), so both hip observations are close to 0.
TEST(BipedalWalker, HipObservationsCountFromTheReferenceAngleAtReset) {
  auto env = MakeUnlimited("BipedalWalker-v3");
  BipedalWalker& w = AsWalker(*env);
  for (std::uint64_t seed : {0, 1, 2, 3}) {
    const Eigen::VectorXd o = env->Reset(seed);
    const double hull = w.hull()->GetAngle();
    const double rel_minus = w.legs()[0]->GetAngle() - hull,
                 rel_plus = w.legs()[2]->GetAngle() - hull;
    EXPECT_NEAR(o(4), rel_minus + 0.05, 1e-6) << "seed " << seed;
    EXPECT_NEAR(o(9), rel_plus - 0.05, 1e-6) << "seed " << seed;
    // The knees' reference is 0: their observation is the plain relative angle + 1.
    EXPECT_NEAR(o(6), w.legs()[1]->GetAngle() - w.legs()[0]->GetAngle() + 1.0, 1e-6);
    EXPECT_NEAR(o(11), w.legs()[3]->GetAngle() - w.legs()[2]->GetAngle() + 1.0, 1e-6);
  }
}

using testing::ExpectPressedOnLimit;

// The hip limits [−0.8, 1.1] count from the reference i·0.05: driven hard against its limits (the
// walker lifted clear of the terrain, each motor at full torque), the thigh of leg i stops at
// −0.8 + i·0.05 and 1.1 + i·0.05 relative to the hull (with a reference of 0 it would stop 0.05
// further, more than the slop allows); the knees (reference 0) at −1.6 and −0.1.
TEST(BipedalWalker, HipLimitsCountFromTheReferenceAngleUnderLoad) {
  auto env = MakeUnlimited("BipedalWalker-v3");
  BipedalWalker& w = AsWalker(*env);
  for (const double sign : {1.0, -1.0}) {
    env->Reset(7);
    Shift(w, 0.0, 20.0);  // 40 steps of free fall take 3.2 m: the feet stay far above the terrain
    // sign = +1: leg −1's joints to their upper limits, leg +1's to their lower ones; −1: swapped.
    const Eigen::Vector4d a(sign, sign, -sign, -sign);
    StepResult r;
    for (int t = 0; t < 40; ++t) {
      r = env->Step(a);
      ASSERT_FALSE(r.terminated) << t;
      ASSERT_FALSE(w.ground_contact(0) || w.ground_contact(1)) << t;
    }
    for (int side = 0; side < 2; ++side) {
      const double i = side == 0 ? -1.0 : 1.0;
      const bool upper = (side == 0) == (sign > 0);
      const double hip_limit = upper ? 1.1 : -0.8, knee_limit = upper ? -0.1 : -1.6;
      const double thigh = w.legs()[2 * side]->GetAngle() - w.hull()->GetAngle();
      const double shank = w.legs()[2 * side + 1]->GetAngle() - w.legs()[2 * side]->GetAngle();
      const std::string where = " of leg " + std::to_string(static_cast<int>(i));
      ExpectPressedOnLimit(thigh, hip_limit + i * 0.05, upper, "thigh" + where);
      ExpectPressedOnLimit(shank, knee_limit, upper, "shank" + where);
      // The observation is the joint angle: on the limit as declared.
      ExpectPressedOnLimit(r.observation(4 + 5 * side), hip_limit, upper, "obs hip" + where);
      ExpectPressedOnLimit(r.observation(6 + 5 * side) - 1.0, knee_limit, upper,
                           "obs knee" + where);
    }
  }
}

TEST(BipedalWalker, LeavingTheWorldToTheLeftEndsWithMinus100) {
  auto env = MakeUnlimited("BipedalWalker-v3");
  BipedalWalker& w = AsWalker(*env);
  env->Reset(2);
  Shift(w, -w.hull()->GetPosition().x - 0.5, 0.0);  // x_hull = −0.5, still on the flat pad height
  const StepResult r = env->Step(Eigen::VectorXd::Zero(4));
  EXPECT_LT(r.info.at("x_position"), 0.0);
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.reward, -100.0);
  EXPECT_EQ(r.info.at("hull_contact"), 0.0);
}

TEST(BipedalWalker, PassingTheFarEndTerminatesWithoutPenalty) {
  auto env = MakeUnlimited("BipedalWalker-v3");
  BipedalWalker& w = AsWalker(*env);
  env->Reset(2);
  // Lift the walker well clear of the terrain just past the end: one step of free fall.
  const double x = kTerrainEnd + 0.3;
  const double lift = GroundAt(w, x) - kTerrainHeight + 1.0;
  Shift(w, x - w.hull()->GetPosition().x, lift);
  const StepResult r = env->Step(Eigen::VectorXd::Zero(4));
  EXPECT_GT(r.info.at("x_position"), kTerrainEnd);
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.info.at("reward_fall"), 0.0);
  EXPECT_GT(r.reward, 0.0);  // the shaping jump of the move
  // Just before the end the episode goes on.
  env->Reset(2);
  Shift(w, kTerrainEnd - 0.5 - w.hull()->GetPosition().x,
        GroundAt(w, kTerrainEnd - 0.5) - kTerrainHeight + 1.0);
  EXPECT_FALSE(env->Step(Eigen::VectorXd::Zero(4)).terminated);
}

TEST(BipedalWalker, TimeLimitTruncates) {
  auto env = Make("BipedalWalker-v3", {{"max_episode_steps", 40.0}});
  auto controller = MakeHeuristic("BipedalWalker-v3");
  Eigen::VectorXd o = env->Reset(0);
  controller->Reset();
  for (int t = 1; t <= 40; ++t) {
    const StepResult r = env->Step(controller->Act(o));
    o = r.observation;
    ASSERT_FALSE(r.terminated);
    EXPECT_EQ(r.truncated, t == 40);
  }
}

TEST(BipedalWalker, SameSeedSameTrajectory) {
  testing::ExpectDeterministic("BipedalWalker-v3");
  testing::ExpectDeterministic("BipedalWalkerHardcore-v3");
  // A new world per reset: the history before a seeded reset does not matter.
  auto fresh = MakeUnlimited("BipedalWalkerHardcore-v3");
  auto used = MakeUnlimited("BipedalWalkerHardcore-v3");
  Rng rng(5);
  used->Reset(77);
  for (int t = 0; t < 150; ++t)
    if (used->Step(BipedalWalkerRandomAction(rng)).terminated) used->Reset();
  Eigen::VectorXd a = fresh->Reset(42), b = used->Reset(42);
  ASSERT_EQ(a, b);
  Rng actions(6);
  for (int t = 0; t < 150; ++t) {
    const Eigen::VectorXd act = BipedalWalkerRandomAction(actions);
    const StepResult ra = fresh->Step(act), rb = used->Step(act);
    ASSERT_EQ(ra.observation, rb.observation) << t;
    ASSERT_EQ(ra.reward, rb.reward) << t;
    if (ra.terminated) break;
  }
}

TEST(BipedalWalker, BadActionsLeaveTheStateUntouched) {
  auto env = MakeUnlimited("BipedalWalker-v3");
  auto twin = MakeUnlimited("BipedalWalker-v3");
  BipedalWalker& w = AsWalker(*env);
  const Eigen::VectorXd good = Eigen::VectorXd::Constant(4, 0.3);
  env->Reset(5);
  twin->Reset(5);
  env->Step(good);
  twin->Step(good);
  const std::vector<double> before = WalkerState(w);
  Eigen::VectorXd nan_action = good, inf_action = good;
  nan_action(3) = std::nan("");
  inf_action(0) = -INFINITY;
  for (const Eigen::VectorXd& bad :
       {Eigen::VectorXd(Eigen::VectorXd::Zero(5)), Eigen::VectorXd(Eigen::VectorXd::Zero(3)),
        Eigen::VectorXd(), nan_action, inf_action}) {
    try {
      env->Step(bad);
      ADD_FAILURE() << "a bad action was accepted";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("action"), std::string::npos) << e.what();
    }
    EXPECT_EQ(WalkerState(w), before);
  }
  // The next good step is exactly the one the twin takes.
  const StepResult a = env->Step(good), b = twin->Step(good);
  EXPECT_EQ(a.observation, b.observation);
  EXPECT_EQ(a.reward, b.reward);
}

// Gymnasium users know a uniformly random policy at about −90 … −120 per episode. That band follows
// from the reward, not from a stored number: the walker makes no net progress, pays
// 0.028·E[Σ_j |a_j|] = 0.056 per step in torque (≈ −90 over a full 1600-step episode) and −100 when
// it falls. Untrained-agent episodes on Gymnasium's env reported in mlpack/examples PR #111 lie
// between −93 and −119. Measured here: these 20 episodes mean −98.9 (min −121.3, max −75.5);
// 200 episodes (seeds 100–299, the same action stream) mean −102.1, 5–95 % range −121 … −77.
TEST(BipedalWalker, RandomPolicyReturnIsInTheFamiliarRange) {
  auto env = Make("BipedalWalker-v3");
  Rng rng(12);
  double sum = 0.0;
  const int episodes = 20;
  for (int e = 0; e < episodes; ++e) {
    env->Reset(100 + e);
    double ret = 0.0;
    for (;;) {
      const StepResult r = env->Step(BipedalWalkerRandomAction(rng));
      ret += r.reward;
      if (r.terminated || r.truncated) break;
    }
    EXPECT_GT(ret, -200.0);
    EXPECT_LT(ret, -40.0);
    sum += ret;
  }
  EXPECT_GT(sum / episodes, -115.0);  // the mean of 20 has a standard error of ~3
  EXPECT_LT(sum / episodes, -85.0);
}

// The scripted gait covers the whole course without falling, on every terrain tried: each of
// seeds 0–29 (0 is the default seed of `mnemo env rollout BipedalWalker-v3 --policy heuristic`)
// must pass the far end (x > 88.67 m) before the 1600-step limit without the hull touching the
// ground, with a return above the task's reward threshold of 300.
// Measured over seeds 0–199: 200 reach the far end, 0 falls, 0 time-outs; return mean 336.5, min
// 335.75; 1152.6 steps on average, at most 1164. Seeds 2000–2999: 1000 reach the far end, 0 falls,
// return min 335.45. (The previous parameters fell on 23 of seeds 0–199, seed 0 at step 710 with
// return 122.5; see bipedal_walker_heuristic.h for the cause.)
TEST(BipedalWalkerHeuristic, WalksTheWholeCourseWithoutFalling) {
  ASSERT_TRUE(HasHeuristic("BipedalWalker-v3"));
  double min_return = INFINITY;
  int max_steps = 0;
  for (std::uint64_t seed = 0; seed < 30; ++seed) {
    auto env = Make("BipedalWalker-v3");
    auto controller = MakeHeuristic("BipedalWalker-v3");
    Eigen::VectorXd o = env->Reset(seed);
    controller->Reset();
    double ret = 0.0, x = 0.0;
    int steps = 0;
    bool fell = false, ended = false;
    while (!ended) {
      const StepResult r = env->Step(controller->Act(o));
      o = r.observation;
      ret += r.reward;
      x = r.info.at("x_position");
      ++steps;
      fell = r.info.at("reward_fall") != 0.0;
      ended = r.terminated || r.truncated;
    }
    EXPECT_FALSE(fell) << "seed " << seed << " fell at step " << steps << ", x = " << x;
    EXPECT_GT(x, kTerrainEnd) << "seed " << seed << ": stopped at x = " << x << " after " << steps
                              << " steps";
    EXPECT_GT(ret, 300.0) << "seed " << seed;
    min_return = std::min(min_return, ret);
    max_steps = std::max(max_steps, steps);
  }
  std::printf("seeds 0-29: min return %.1f, at most %d steps\n", min_return, max_steps);
}

TEST(BipedalWalkerHeuristic, IsDeterministicAndRestartsWithReset) {
  auto c = MakeHeuristic("BipedalWalker-v3");
  auto env = MakeUnlimited("BipedalWalker-v3");
  const Eigen::VectorXd o = env->Reset(0);
  c->Reset();
  const Eigen::VectorXd first = c->Act(o);
  for (int t = 0; t < 30; ++t) c->Act(o);
  c->Reset();
  EXPECT_EQ(c->Act(o), first);
  EXPECT_LE(first.cwiseAbs().maxCoeff(), 1.0);
}

}  // namespace
}  // namespace mnemo::envs
