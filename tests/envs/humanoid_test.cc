// Humanoid-v4 / v5 against specs/gymnasium-envs.md §10 (semantics), §13.9 (compiled model), §17.1
// (traps), §18 (rollout).
#include "envs/mujoco/humanoid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "core/errors.h"
#include "tests/envs/env_testing.h"
#include "tests/envs/humanoid_testing.h"

namespace mnemo::envs {
namespace {

using testing::AsMujoco;
using testing::HumanoidRandomAction;

// §13.9 body table, bodies 1–9 (HumanoidBodies adds the world and the arms, alike in both files).
const std::vector<testing::HumanoidBodyRow> kHumanoidBodies =
    testing::HumanoidBodies({{"torso",
                              0,
                              {0, 0, 1.4},
                              {1, 0, 0, 0},
                              8.90746,
                              {0.173242, 0.15401, 0.0411192},
                              {-0.0025, 0, 0.0347}},
                             {"lwaist",
                              1,
                              {-0.01, 0, -0.26},
                              {1, 0, -0.002, 0},
                              2.26195,
                              {0.00985304, 0.00985304, 0.00374578},
                              {0, 0, 0}},
                             {"pelvis",
                              2,
                              {0, 0, -0.165},
                              {1, 0, -0.002, 0},
                              6.61619,
                              {0.052318, 0.052318, 0.0243221},
                              {-0.02, 0, 0}},
                             {"right_thigh",
                              3,
                              {0, -0.1, -0.04},
                              {1, 0, 0, 0},
                              4.75175,
                              {0.0749517, 0.0749517, 0.00822743},
                              {0, 0.005, -0.17}},
                             {"right_shin",
                              4,
                              {0, 0.01, -0.403},
                              {1, 0, 0, 0},
                              2.7557,
                              {0.032608, 0.032608, 0.00318989},
                              {0, 0, -0.15}},
                             {"right_foot",
                              5,
                              {0, 0, -0.45},
                              {1, 0, 0, 0},
                              1.76715,
                              {0.00397608, 0.00397608, 0.00397608},
                              {0, 0, 0.1}},
                             {"left_thigh",
                              3,
                              {0, 0.1, -0.04},
                              {1, 0, 0, 0},
                              4.75175,
                              {0.0749517, 0.0749517, 0.00822743},
                              {0, -0.005, -0.17}},
                             {"left_shin",
                              7,
                              {0, -0.01, -0.403},
                              {1, 0, 0, 0},
                              2.7557,
                              {0.032608, 0.032608, 0.00318989},
                              {0, 0, -0.15}},
                             {"left_foot",
                              8,
                              {0, 0, -0.45},
                              {1, 0, 0, 0},
                              1.76715,
                              {0.00397608, 0.00397608, 0.00397608},
                              {0, 0, 0.1}}});

// §13.9 geom table, geoms 0–11: geometry as written, compiled size (HumanoidGeoms adds the arms).
const std::vector<testing::HumanoidGeomRow> kHumanoidGeoms = testing::HumanoidGeoms(
    {{"floor", 0, mjGEOM_PLANE, {0, 0, 0}, {20, 20, 0.125}},
     {"torso1", 1, mjGEOM_CAPSULE, {0, -0.07, 0, 0, 0.07, 0}, {0.07, 0.07, 0}},
     {"head", 1, mjGEOM_SPHERE, {0, 0, 0.19}, {0.09, 0, 0}},
     {"uwaist", 1, mjGEOM_CAPSULE, {-0.01, -0.06, -0.12, -0.01, 0.06, -0.12}, {0.06, 0.06, 0}},
     {"lwaist", 2, mjGEOM_CAPSULE, {0, -0.06, 0, 0, 0.06, 0}, {0.06, 0.06, 0}},
     {"butt", 3, mjGEOM_CAPSULE, {-0.02, -0.07, 0, -0.02, 0.07, 0}, {0.09, 0.07, 0}},
     {"right_thigh1", 4, mjGEOM_CAPSULE, {0, 0, 0, 0, 0.01, -0.34}, {0.06, 0.170074, 0}},
     {"right_shin1", 5, mjGEOM_CAPSULE, {0, 0, 0, 0, 0, -0.3}, {0.049, 0.15, 0}},
     {"right_foot", 6, mjGEOM_SPHERE, {0, 0, 0.1}, {0.075, 0, 0}},
     {"left_thigh1", 7, mjGEOM_CAPSULE, {0, 0, 0, 0, -0.01, -0.34}, {0.06, 0.170074, 0}},
     {"left_shin1", 8, mjGEOM_CAPSULE, {0, 0, 0, 0, 0, -0.3}, {0.049, 0.15, 0}},
     {"left_foot", 9, mjGEOM_SPHERE, {0, 0, 0.1}, {0.075, 0, 0}}});

// The mass-weighted body COM, computed here from xipos as mjData holds it.
Eigen::Vector3d MassCenter(const mjModel* m, const mjData* d) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  double mass = 0;
  for (int b = 0; b < m->nbody; ++b) {
    for (int k = 0; k < 3; ++k) c(k) += m->body_mass[b] * d->xipos[3 * b + k];
    mass += m->body_mass[b];
  }
  return c / mass;
}

// A copy of `d` brought up to date with mj_forward (what Gymnasium does NOT do after a step).
struct FreshData {
  FreshData(const mjModel* m, const mjData* d) : data(mj_makeData(m)) {
    mj_copyData(data, m, d);
    mj_forward(m, data);
  }
  ~FreshData() { mj_deleteData(data); }
  mjData* data;
};

TEST(Humanoid, CompiledModelMatchesTheSpec) {
  auto env = MakeUnlimited("Humanoid-v4");
  testing::ExpectHumanoidModel(AsMujoco(*env).model(), 1.4, kHumanoidBodies, kHumanoidGeoms,
                               -1.91986);
}

// Warm-started PGS (Gymnasium's setting) reproduces every printed digit; no cold_solver needed.
TEST(Humanoid, ZeroActionRolloutMatchesTheSpecReference) {
  testing::ExpectReferenceRollout(
      {"Humanoid-v4",
       {{"reset_noise_scale", 0.0}},
       {0.015510,  -0.000205, 1.278128,  0.995644,  -0.000056, 0.093235,  0.000098, 0.000116,
        -0.265524, 0.002805,  -0.002784, -0.000083, -0.078306, -0.314415, 0.003022, -0.000213,
        -0.073401, -0.304457, 0.432688,  -0.287600, -0.277275, -0.431828, 0.287610, -0.277492},
       {0.151730,  -0.003612, -0.210456, -0.000179, 1.409068,  0.007697, 0.003498,  -1.935544,
        0.035491,  -0.039610, -0.002989, -0.722303, -2.388803, 0.039864, -0.005797, -0.699435,
        -2.339656, 2.050724,  -1.314313, -2.745295, -2.041694, 1.310877, -2.748611},
       60641.5,
       0.05,
       2});
}

TEST(Humanoid, SpacesAndTiming) {
  // Box(float32) of the ctrlrange: bounds rounded to float, as Gymnasium's.
  testing::ExpectMujocoSpaces("Humanoid-v4", {376, 17, -0.4f, 0.4f, 0.015});
  EXPECT_EQ(AsMujoco(*Make("Humanoid-v4")).frame_skip(), 5);
  auto with_xy = Make("Humanoid-v4", {{"exclude_current_positions_from_observation", false}});
  EXPECT_EQ(with_xy->observation_space().dim(), 378);
  MujocoEnv& m = AsMujoco(*with_xy);
  const Eigen::VectorXd obs = with_xy->Reset(0);
  ASSERT_EQ(obs.size(), 378);
  EXPECT_EQ(obs.head(24), m.qpos());
  EXPECT_EQ(Make("Humanoid-v5")->observation_space().dim(), 348);
  EXPECT_EQ(
      Make("Humanoid-v5", {{"exclude_current_positions_from_observation", false}})->Reset(0).size(),
      350);
}

// The reset runs mj_forward only: no contact forces (cfrc_ext comes from mj_rnePostConstraint) and
// no actuator forces (ctrl = 0) in the first observation.
// The quaternion (§0, §17.1 item 10): the noisy root quaternion stays un-normalised in qpos and in
// the first observation, while the kinematics use its normalisation (MujocoEnv::SetState undoes
// libmujoco 2.2.2's in-place normalisation).
TEST(Humanoid, FirstObservationHasZeroContactAndActuatorForces) {
  auto env = MakeUnlimited("Humanoid-v4");
  MujocoEnv& m = AsMujoco(*env);
  env->Reset(0);
  // Leave contact and actuator forces behind, then reset.
  for (int t = 0; t < 100 && testing::SumCfrcExtSquared(m) == 0.0; ++t)
    env->Step(Eigen::VectorXd::Constant(17, 0.05));
  ASSERT_GT(testing::SumCfrcExtSquared(m), 0.0);
  ASSERT_GT(Eigen::Map<const Eigen::VectorXd>(m.data()->qfrc_actuator, 23).norm(), 0.0);
  const Eigen::VectorXd obs = env->Reset(3);
  EXPECT_EQ(obs.segment(269, 23), Eigen::VectorXd::Zero(23));   // qfrc_actuator (ctrl = 0)
  EXPECT_EQ(obs.tail(84), Eigen::VectorXd::Zero(84));           // cfrc_ext (only mj_forward ran)
  EXPECT_NE(obs.segment(45, 140), Eigen::VectorXd::Zero(140));  // cinert is up to date
  EXPECT_NE(obs.segment(185, 84), Eigen::VectorXd::Zero(84));   // cvel (qvel noise)
  EXPECT_EQ(obs.head(22), m.qpos().tail(22));
  const Eigen::Vector4d quat = obs.segment(1, 4);  // qpos[3:7]
  EXPECT_NE(quat, Eigen::Vector4d(1, 0, 0, 0));    // noisy
  EXPECT_GT(std::abs(quat.norm() - 1.0), 1e-6);    // and not re-normalised
  const Eigen::Vector4d unit = quat.normalized();  // the torso's orientation uses q / |q|
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(m.data()->xquat[4 + k], unit(k), 1e-15) << k;
}

TEST(Humanoid, ObservationIsTheStaleMjDataBlocksInOrder) {
  auto env = MakeUnlimited("Humanoid-v4", {{"terminate_when_unhealthy", false}});
  MujocoEnv& h = AsMujoco(*env);
  env->Reset(4);
  Rng rng(2);
  StepResult r;
  for (int t = 0; t < 25; ++t)
    r = env->Step(HumanoidRandomAction(rng));  // the feet are on the floor
  const mjData* d = h.data();
  const Eigen::VectorXd& obs = r.observation;
  ASSERT_EQ(obs.size(), 376);
  using Map = Eigen::Map<const Eigen::VectorXd>;
  EXPECT_EQ(obs.segment(0, 22), h.qpos().tail(22));
  EXPECT_EQ(obs.segment(22, 23), h.qvel());
  EXPECT_EQ(obs.segment(45, 140), Map(d->cinert, 140));
  EXPECT_EQ(obs.segment(185, 84), Map(d->cvel, 84));
  EXPECT_EQ(obs.segment(269, 23), Map(d->qfrc_actuator, 23));
  EXPECT_EQ(obs.segment(292, 84), Map(d->cfrc_ext, 84));
  EXPECT_EQ(obs.segment(45, 10), Eigen::VectorXd::Zero(10));   // world row of cinert
  EXPECT_EQ(obs.segment(269, 6), Eigen::VectorXd::Zero(6));    // free joint: no actuator
  EXPECT_NE(obs.segment(298, 78), Eigen::VectorXd::Zero(78));  // contact forces after a step
  EXPECT_NE(obs.segment(275, 17), Eigen::VectorXd::Zero(17));  // actuator forces after a step
  // Stale (§0): the kinematic blocks are those of the last RK4 stage, not of the final state.
  FreshData fresh(h.model(), d);
  EXPECT_GT((obs.segment(45, 140) - Map(fresh.data->cinert, 140)).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GT((obs.segment(185, 84) - Map(fresh.data->cvel, 84)).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Humanoid, V5DropsTheWorldRowsAndTheFreeJointForces) {
  auto v4 = MakeUnlimited("Humanoid-v4", {{"terminate_when_unhealthy", false}});
  auto v5 = MakeUnlimited("Humanoid-v5", {{"terminate_when_unhealthy", false}});
  Eigen::VectorXd o4 = v4->Reset(8), o5 = v5->Reset(8);
  Rng rng(9);
  for (int t = 0; t <= 20; ++t) {
    ASSERT_EQ(o5.size(), 348);
    ASSERT_EQ(o5, testing::HumanoidV5Observation(o4)) << "step " << t;
    const Eigen::VectorXd a = HumanoidRandomAction(rng);
    o4 = v4->Step(a).observation;
    o5 = v5->Step(a).observation;
  }
  // Each block can be left out.
  const std::vector<std::pair<const char*, int>> blocks = {
      {"include_cinert_in_observation", 130},
      {"include_cvel_in_observation", 78},
      {"include_qfrc_actuator_in_observation", 17},
      {"include_cfrc_ext_in_observation", 78}};
  for (const auto& [flag, size] : blocks) {
    auto env = Make("Humanoid-v5", {{flag, false}});
    EXPECT_EQ(env->observation_space().dim(), 348 - size) << flag;
    EXPECT_EQ(env->Reset(0).size(), 348 - size) << flag;
  }
  auto bare = Make("Humanoid-v5", {{"include_cinert_in_observation", false},
                                   {"include_cvel_in_observation", false},
                                   {"include_qfrc_actuator_in_observation", false},
                                   {"include_cfrc_ext_in_observation", false}});
  MujocoEnv& m = AsMujoco(*bare);
  const Eigen::VectorXd obs = bare->Reset(1);
  ASSERT_EQ(obs.size(), 45);
  EXPECT_EQ(obs.head(22), m.qpos().tail(22));
  EXPECT_EQ(obs.tail(23), m.qvel());
}

TEST(Humanoid, RewardTermsAddUp) {
  testing::ExpectRewardTermsAddUp("Humanoid-v4",
                                  {"reward_linvel", "reward_alive", "reward_quadctrl"});
  testing::ExpectRewardTermsAddUp(
      "Humanoid-v5", {"reward_forward", "reward_survive", "reward_ctrl", "reward_contact"});
}

TEST(Humanoid, ForwardRewardIsTheStaleMassCentreVelocityAndCtrlCostUsesTheRawAction) {
  auto env = MakeUnlimited("Humanoid-v4", {{"terminate_when_unhealthy", false}});
  MujocoEnv& h = AsMujoco(*env);
  env->Reset(5);
  Rng rng(4);
  for (int t = 0; t < 30; ++t) {
    const Eigen::Vector3d before = MassCenter(h.model(), h.data());
    const Eigen::VectorXd a =
        HumanoidRandomAction(rng, 1.0);  // beyond ±0.4: MuJoCo clamps, cost does not
    const StepResult r = env->Step(a);
    const Eigen::Vector3d after = MassCenter(h.model(), h.data());
    const Eigen::Vector2d velocity = (after - before).head<2>() / 0.015;
    SCOPED_TRACE(t);
    EXPECT_NEAR(r.info.at("reward_linvel"), 1.25 * velocity.x(), 1e-12);
    EXPECT_EQ(r.info.at("forward_reward"), r.info.at("reward_linvel"));
    EXPECT_NEAR(r.info.at("x_velocity"), velocity.x(), 1e-12);
    EXPECT_NEAR(r.info.at("y_velocity"), velocity.y(), 1e-12);
    EXPECT_NEAR(r.info.at("x_position"), after.x(), 1e-15);
    EXPECT_NEAR(r.info.at("y_position"), after.y(), 1e-15);
    EXPECT_NEAR(r.info.at("distance_from_origin"), after.head<2>().norm(), 1e-15);
    EXPECT_NEAR(r.info.at("reward_quadctrl"), -0.1 * a.squaredNorm(), 1e-14);
    const Eigen::VectorXd clamped = a.cwiseMax(-0.4).cwiseMin(0.4);
    EXPECT_LT(r.info.at("reward_quadctrl"), -0.1 * clamped.squaredNorm() - 1e-6);
    const double z = h.qpos()(2);
    EXPECT_EQ(r.info.at("reward_alive"), 1.0 < z && z < 2.0 ? 5.0 : 0.0);  // no termination here
    // The centre is taken from the stale xipos of the last internal evaluation, not refreshed.
    FreshData fresh(h.model(), h.data());
    EXPECT_GT((MassCenter(h.model(), fresh.data) - after).norm(), 1e-9);
  }
}

TEST(Humanoid, V5ContactCostIsClippedSumOfSquaredExternalForces) {
  for (const double high : {10.0, 1e-3}) {
    auto env = MakeUnlimited("Humanoid-v5", {{"terminate_when_unhealthy", false},
                                             {"contact_cost_range", Range{-INFINITY, high}}});
    MujocoEnv& h = AsMujoco(*env);
    env->Reset(6);
    Rng rng(5);
    bool clipped = false, touched = false;
    for (int t = 0; t < 40; ++t) {
      const Eigen::VectorXd a = HumanoidRandomAction(rng);
      const StepResult r = env->Step(a);
      const double sum = testing::SumCfrcExtSquared(h);
      touched |= sum > 0;
      clipped |= 5e-7 * sum > high;
      EXPECT_NEAR(r.info.at("reward_contact"), -std::min(5e-7 * sum, high), 1e-12 * high) << t;
      EXPECT_NEAR(r.info.at("reward_ctrl"), -0.1 * a.squaredNorm(), 1e-14);
      EXPECT_EQ(r.info.at("x_position"), h.qpos()(0));  // v5: from qpos, not the COM
      EXPECT_EQ(r.info.at("y_position"), h.qpos()(1));
      EXPECT_EQ(r.info.at("distance_from_origin"), std::hypot(h.qpos()(0), h.qpos()(1)));
      EXPECT_EQ(r.info.at("tendon_length_0"), h.data()->ten_length[0]);
      EXPECT_EQ(r.info.at("tendon_velocity_1"), h.data()->ten_velocity[1]);
    }
    EXPECT_TRUE(touched);
    EXPECT_EQ(clipped, high < 1);  // the 1e-3 cap is reached, the default 10 is not here
  }
}

TEST(Humanoid, HealthyZRangeIsStrict) {
  auto env = MakeUnlimited("Humanoid-v4", {{"reset_noise_scale", 0.0}});
  auto& h = dynamic_cast<Humanoid&>(env->Unwrapped());
  env->Reset(0);
  const auto healthy_with = testing::HealthyWith(h);
  const auto healthy_with_z = [&](double z) { return healthy_with(2, z); };
  EXPECT_TRUE(healthy_with_z(1.4));
  EXPECT_FALSE(healthy_with_z(1.0));
  EXPECT_TRUE(healthy_with_z(std::nextafter(1.0, 2.0)));
  EXPECT_FALSE(healthy_with_z(2.0));
  EXPECT_TRUE(healthy_with_z(std::nextafter(2.0, 1.0)));
  EXPECT_FALSE(healthy_with_z(0.5));
  auto wide = MakeUnlimited("Humanoid-v4", {{"healthy_z_range", Range{0.4, 3.0}}});
  auto& w = dynamic_cast<Humanoid&>(wide->Unwrapped());
  wide->Reset(0);
  Eigen::VectorXd q = w.qpos();
  q(2) = 0.5;
  w.SetState(q, w.qvel());
  EXPECT_TRUE(w.IsHealthy());
}

TEST(Humanoid, TerminationFollowsHealthAndCanBeSwitchedOff) {
  for (const int version : {4, 5}) {
    for (const bool terminate : {true, false}) {
      const std::string id = "Humanoid-v" + std::to_string(version);
      auto env = MakeUnlimited(id, {{"terminate_when_unhealthy", terminate}});
      auto& h = dynamic_cast<Humanoid&>(env->Unwrapped());
      env->Reset(0);
      Eigen::VectorXd q = h.qpos();
      q(2) = 2.5;  // in the air above the healthy range: still unhealthy after one step
      h.SetState(q, h.qvel());
      const StepResult r = env->Step(Eigen::VectorXd::Zero(17));
      SCOPED_TRACE(id + (terminate ? " terminating" : " not terminating"));
      ASSERT_GT(h.qpos()(2), 2.0);
      EXPECT_EQ(r.terminated, terminate);
      const char* survive = version == 4 ? "reward_alive" : "reward_survive";
      // v4 pays (healthy or terminate_when_unhealthy) · 5; v5 only while healthy.
      EXPECT_EQ(r.info.at(survive), version == 4 && terminate ? 5.0 : 0.0);
    }
  }
}

TEST(Humanoid, RandomPolicyFallsAndTheTerminalStepPaysSurviveOnlyInV4) {
  for (const int version : {4, 5}) {
    const std::string id = "Humanoid-v" + std::to_string(version);
    auto env = MakeUnlimited(id);
    MujocoEnv& h = AsMujoco(*env);
    env->Reset(2);
    Rng rng(1);
    bool terminated = false;
    for (int t = 0; t < 1000 && !terminated; ++t) {
      const StepResult r = env->Step(HumanoidRandomAction(rng));
      terminated = r.terminated;
      const double z = h.qpos()(2);
      EXPECT_EQ(r.terminated, !(1.0 < z && z < 2.0)) << id << " step " << t;
      const double survive = r.info.at(version == 4 ? "reward_alive" : "reward_survive");
      EXPECT_EQ(survive, version == 4 || !r.terminated ? 5.0 : 0.0) << id << " step " << t;
    }
    EXPECT_TRUE(terminated) << id << ": a random policy should fall within 1000 steps";
  }
}

TEST(Humanoid, ResetNoiseIsUniformWithTheGivenScale) {
  // Every coordinate, the root quaternion's four included (not re-normalised, §0).
  testing::ExpectResetNoise("Humanoid-v4", {}, 1e-2, testing::Noise::kUniform, 1e-2);
  auto scaled = MakeUnlimited("Humanoid-v4", {{"reset_noise_scale", 0.1}});
  MujocoEnv& hs = AsMujoco(*scaled);
  double scaled_max = 0;
  for (int k = 0; k < 200; ++k) {
    scaled->Reset(k);
    scaled_max = std::max(scaled_max, (hs.qpos() - hs.init_qpos()).tail(17).cwiseAbs().maxCoeff());
  }
  EXPECT_LE(scaled_max, 0.1);
  EXPECT_GT(scaled_max, 0.09);
}

TEST(Humanoid, SameSeedSameTrajectory) {
  testing::ExpectDeterministic("Humanoid-v4");
  testing::ExpectDeterministic("Humanoid-v5");
}

TEST(Humanoid, BadActionsAreRejectedAndLeaveTheStateUntouched) {
  testing::ExpectBadActionsLeaveStateUntouched("Humanoid-v4");
  testing::ExpectBadActionsLeaveStateUntouched("Humanoid-v5");
}

TEST(Humanoid, UnknownOrMistypedOptionsAreRejectedNamingThem) {
  testing::ExpectUnknownOptionRejected("Humanoid-v4", "ctrl_cost", "ctrl_cost_weight", 0.1);
  // v5-only arguments are unknown to v4.
  for (const char* v5_only : {"contact_cost_weight", "include_cinert_in_observation"})
    testing::ExpectOptionRejected("Humanoid-v4", {{v5_only, 1.0}}, v5_only);
  EXPECT_THROW(Make("Humanoid-v4", {{"xml_file", std::string("humanoid.xml")}}), InvalidArgument);
  EXPECT_THROW(Make("Humanoid-v4", {{"terminate_when_unhealthy", 1.0}}), InvalidArgument);
  EXPECT_THROW(Make("Humanoid-v4", {{"reset_noise_scale", -1.0}}), InvalidArgument);
  EXPECT_THROW(Make("Humanoid-v5", {{"include_cvel_in_observation", 0.0}}), InvalidArgument);
  EXPECT_NO_THROW(Make("Humanoid-v5", {{"contact_cost_weight", 0.0}, {"frame_skip", 5.0}}));
}

TEST(Humanoid, TimeLimitTruncatesAtOneThousandSteps) {
  testing::ExpectRegistered("Humanoid-v4", 1000, std::nullopt, "mujoco");
  testing::ExpectTruncatesAt("Humanoid-v4", 1000, {{"terminate_when_unhealthy", false}});
}

}  // namespace
}  // namespace mnemo::envs
