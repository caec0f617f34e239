// HumanoidStandup-v4 / v5 against specs/gymnasium-envs.md §11 (semantics), §13.10 (compiled
// model), §17.1 item 4 (opt.timestep, not dt), §18 (rollout).
#include "envs/mujoco/humanoid_standup.h"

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

// §13.10 body table, bodies 1–9 (HumanoidBodies adds the world and the arms, alike in both files).
const std::vector<testing::HumanoidBodyRow> kHumanoidStandupBodies =
    testing::HumanoidBodies({{"torso",
                              0,
                              {0, 0, 0.105},
                              {1, 0, 0, 0},
                              8.90746,
                              {0.132205, 0.112897, 0.0410431},
                              {-0.0235, 0, 0}},
                             {"lwaist",
                              1,
                              {0.21, 0, 0},
                              {1, 0, -0.002, 0},
                              2.26195,
                              {0.00985304, 0.00985304, 0.00374578},
                              {0, 0, 0}},
                             {"pelvis",
                              2,
                              {0.165, 0, 0},
                              {1, 0, -0.002, 0},
                              6.61619,
                              {0.052318, 0.052318, 0.0243221},
                              {-0.02, 0, 0}},
                             {"right_thigh",
                              3,
                              {0, -0.1, 0},
                              {1, 0, 0, 0},
                              4.75175,
                              {0.0749517, 0.0749517, 0.00822743},
                              {0.17, 0.005, 0}},
                             {"right_shin",
                              4,
                              {0.403, 0.01, 0},
                              {1, 0, 0, 0},
                              2.7557,
                              {0.032608, 0.032608, 0.00318989},
                              {0.15, 0, 0}},
                             {"right_foot",
                              5,
                              {0.35, 0, -0.1},
                              {1, 0, 0, 0},
                              1.76715,
                              {0.00397608, 0.00397608, 0.00397608},
                              {0, 0, 0.1}},
                             {"left_thigh",
                              3,
                              {0, 0.1, 0},
                              {1, 0, 0, 0},
                              4.75175,
                              {0.0749517, 0.0749517, 0.00822743},
                              {0.17, -0.005, 0}},
                             {"left_shin",
                              7,
                              {0.403, -0.01, 0},
                              {1, 0, 0, 0},
                              2.7557,
                              {0.032608, 0.032608, 0.00318989},
                              {0.15, 0, 0}},
                             {"left_foot",
                              8,
                              {0.35, 0, -0.1},
                              {1, 0, 0, 0},
                              1.76715,
                              {0.00397608, 0.00397608, 0.00397608},
                              {0, 0, 0.1}}});

// §13.10 geom table, geoms 0–11: geometry as written, compiled size (HumanoidGeoms adds the arms).
const std::vector<testing::HumanoidGeomRow> kHumanoidStandupGeoms = testing::HumanoidGeoms(
    {{"floor", 0, mjGEOM_PLANE, {0, 0, 0}, {20, 20, 0.125}},
     {"torso1", 1, mjGEOM_CAPSULE, {0, -0.07, 0, 0, 0.07, 0}, {0.07, 0.07, 0}},
     {"head", 1, mjGEOM_SPHERE, {-0.15, 0, 0}, {0.09, 0, 0}},
     {"uwaist", 1, mjGEOM_CAPSULE, {0.11, -0.06, 0, 0.11, 0.06, 0}, {0.06, 0.06, 0}},
     {"lwaist", 2, mjGEOM_CAPSULE, {0, -0.06, 0, 0, 0.06, 0}, {0.06, 0.06, 0}},
     {"butt", 3, mjGEOM_CAPSULE, {-0.02, -0.07, 0, -0.02, 0.07, 0}, {0.09, 0.07, 0}},
     {"right_thigh1", 4, mjGEOM_CAPSULE, {0, 0, 0, 0.34, 0.01, 0}, {0.06, 0.170074, 0}},
     {"right_shin1", 5, mjGEOM_CAPSULE, {0, 0, 0, 0.3, 0, 0}, {0.049, 0.15, 0}},
     {"right_foot", 6, mjGEOM_SPHERE, {0, 0, 0.1}, {0.075, 0, 0}},
     {"left_thigh1", 7, mjGEOM_CAPSULE, {0, 0, 0, 0.34, -0.01, 0}, {0.06, 0.170074, 0}},
     {"left_shin1", 8, mjGEOM_CAPSULE, {0, 0, 0, 0.3, 0, 0}, {0.049, 0.15, 0}},
     {"left_foot", 9, mjGEOM_SPHERE, {0, 0, 0.1}, {0.075, 0, 0}}});

TEST(HumanoidStandup, CompiledModelMatchesTheSpec) {
  auto env = MakeUnlimited("HumanoidStandup-v4");
  const mjModel* m = AsMujoco(*env).model();
  testing::ExpectHumanoidModel(m, 0.105, kHumanoidStandupBodies, kHumanoidStandupGeoms,
                               -2.0944);  // left_hip_y down to −120°
  // Lying on the floor at qpos0: 10 contacts.
  mjData* d = mj_makeData(m);
  mj_forward(m, d);
  EXPECT_EQ(d->ncon, 10);
  mj_deleteData(d);
}

// v4 takes no reset_noise_scale argument, so the noise-free reference runs on v5 (the same model
// and dynamics; V4AndV5StepIdentically shows they agree). Warm-started PGS matches every digit.
TEST(HumanoidStandup, ZeroActionRolloutMatchesTheSpecReference) {
  testing::ExpectReferenceRollout(
      {"HumanoidStandup-v5",
       {{"reset_noise_scale", 0.0}},
       {-0.031405, 0.000003,  0.087384,  0.999959, -0.000003, 0.009054,  -0.000005, -0.000001,
        -0.063694, 0.000006,  -0.009990, 0.000249, 0.059583,  -0.033242, -0.009989, 0.000230,
        0.059584,  -0.033240, -0.186352, 0.146514, -0.219856, 0.186389,  -0.146485, -0.219872},
       {0.004039,  0.000001,  0.019854,  -0.000003, 0.061929,  0.000007,  -0.000009, -0.015811,
        -0.000009, -0.022917, 0.003687,  -0.044437, 0.002655,  -0.022929, 0.003683,  -0.044479,
        0.002583,  0.028183,  -0.017484, -0.596178, -0.028199, 0.017470,  -0.596219},
       58383.1,
       0.05,
       7});
}

TEST(HumanoidStandup, V4AndV5StepIdentically) {
  auto v4 = MakeUnlimited("HumanoidStandup-v4");
  auto v5 = MakeUnlimited("HumanoidStandup-v5");
  MujocoEnv &m4 = AsMujoco(*v4), &m5 = AsMujoco(*v5);
  Eigen::VectorXd o4 = v4->Reset(8), o5 = v5->Reset(8);
  Rng rng(9);
  for (int t = 0; t <= 30; ++t) {
    ASSERT_EQ(m4.StateVector(), m5.StateVector()) << "step " << t;
    ASSERT_EQ(o4.size(), 376);
    ASSERT_EQ(o5.size(), 348);
    ASSERT_EQ(o5, testing::HumanoidV5Observation(o4)) << "step " << t;
    const Eigen::VectorXd a = HumanoidRandomAction(rng);
    const StepResult r4 = v4->Step(a), r5 = v5->Step(a);
    ASSERT_EQ(r4.reward, r5.reward) << "step " << t;
    o4 = r4.observation;
    o5 = r5.observation;
  }
}

TEST(HumanoidStandup, SpacesAndTiming) {
  testing::ExpectMujocoSpaces("HumanoidStandup-v4", {376, 17, -0.4f, 0.4f, 0.015});
  EXPECT_EQ(AsMujoco(*Make("HumanoidStandup-v4")).frame_skip(), 5);
  EXPECT_EQ(Make("HumanoidStandup-v5")->observation_space().dim(), 348);
  auto with_xy =
      Make("HumanoidStandup-v5", {{"exclude_current_positions_from_observation", false}});
  const Eigen::VectorXd obs = with_xy->Reset(0);
  ASSERT_EQ(obs.size(), 350);
  EXPECT_EQ(obs.head(24), AsMujoco(*with_xy).qpos());
  EXPECT_EQ(
      Make("HumanoidStandup-v5", {{"include_cfrc_ext_in_observation", false}})->Reset(0).size(),
      270);
}

TEST(HumanoidStandup, ObservationIsTheMjDataBlocksAndTheFirstHasNoForces) {
  auto env = MakeUnlimited("HumanoidStandup-v4");
  MujocoEnv& h = AsMujoco(*env);
  const Eigen::VectorXd first = env->Reset(4);
  EXPECT_EQ(first.segment(269, 23), Eigen::VectorXd::Zero(23));  // qfrc_actuator (ctrl = 0)
  EXPECT_EQ(first.tail(84), Eigen::VectorXd::Zero(84));          // cfrc_ext, though contacts press
  EXPECT_GT(h.data()->ncon, 0);  // the body lies on the floor (10 contacts at qpos0)
  Rng rng(2);
  StepResult r;
  for (int t = 0; t < 10; ++t) r = env->Step(HumanoidRandomAction(rng));
  const mjData* d = h.data();
  const Eigen::VectorXd& obs = r.observation;
  using Map = Eigen::Map<const Eigen::VectorXd>;
  EXPECT_EQ(obs.segment(0, 22), h.qpos().tail(22));
  EXPECT_EQ(obs.segment(22, 23), h.qvel());
  EXPECT_EQ(obs.segment(45, 140), Map(d->cinert, 140));
  EXPECT_EQ(obs.segment(185, 84), Map(d->cvel, 84));
  EXPECT_EQ(obs.segment(269, 23), Map(d->qfrc_actuator, 23));
  EXPECT_EQ(obs.segment(292, 84), Map(d->cfrc_ext, 84));
  EXPECT_NE(obs.segment(298, 78), Eigen::VectorXd::Zero(78));
  EXPECT_NE(obs.segment(275, 17), Eigen::VectorXd::Zero(17));
}

TEST(HumanoidStandup, RewardTermsAddUp) {
  const std::vector<std::string> terms = {"reward_linup", "reward_quadctrl", "reward_impact",
                                          "reward_alive"};
  testing::ExpectRewardTermsAddUp("HumanoidStandup-v4", terms);
  testing::ExpectRewardTermsAddUp("HumanoidStandup-v5", terms);
}

// reward = qpos[2] / opt.timestep − 0.1 Σ a² − min(0.5e-6 Σ cfrc_ext², 10) + 1.
TEST(HumanoidStandup, RewardTermsFollowTheirFormulas) {
  auto env = MakeUnlimited("HumanoidStandup-v4");
  MujocoEnv& h = AsMujoco(*env);
  env->Reset(5);
  Rng rng(4);
  for (int t = 0; t < 30; ++t) {
    const Eigen::VectorXd a =
        HumanoidRandomAction(rng, 1.0);  // beyond ±0.4: MuJoCo clamps, cost does not
    const StepResult r = env->Step(a);
    SCOPED_TRACE(t);
    const double z = h.qpos()(2);
    EXPECT_EQ(r.info.at("reward_linup"), z / 0.003);  // opt.timestep …
    EXPECT_NE(r.info.at("reward_linup"), z / 0.015);  // … not dt
    EXPECT_NEAR(r.info.at("reward_quadctrl"), -0.1 * a.squaredNorm(), 1e-14);
    const Eigen::VectorXd clamped = a.cwiseMax(-0.4).cwiseMin(0.4);
    EXPECT_LT(r.info.at("reward_quadctrl"), -0.1 * clamped.squaredNorm() - 1e-6);
    const double impact = 0.5e-6 * testing::SumCfrcExtSquared(h);
    EXPECT_NEAR(r.info.at("reward_impact"), -std::min(impact, 10.0), 1e-12 * (1 + impact));
    EXPECT_EQ(r.info.at("reward_alive"), 1.0);
    EXPECT_FALSE(r.terminated);
  }
  // Lying still: ≈ 0.1 m / 0.003 s ≈ 30 per step from the height term.
  auto still = MakeUnlimited("HumanoidStandup-v5", {{"reset_noise_scale", 0.0}});
  still->Reset(0);
  StepResult r;
  for (int t = 0; t < 20; ++t) r = still->Step(Eigen::VectorXd::Zero(17));
  EXPECT_NEAR(r.info.at("reward_linup"), 0.087384 / 0.003, 5e-7 / 0.003);  // §18's qpos[2]
  EXPECT_EQ(r.info.at("reward_quadctrl"), 0.0);
  EXPECT_NEAR(r.info.at("reward_impact"), -0.5e-6 * 58383.1, 0.5e-6 * 0.05);  // §18's Σ cfrc²
}

TEST(HumanoidStandup, ImpactCostIsCappedAtTenAndTheRangeIsAV5Option) {
  for (const double high : {10.0, 2.5}) {
    auto env = high == 10.0 ? MakeUnlimited("HumanoidStandup-v4")
                            : MakeUnlimited("HumanoidStandup-v5",
                                            {{"impact_cost_range", Range{-INFINITY, high}}});
    MujocoEnv& h = AsMujoco(*env);
    env->Reset(0);
    Eigen::VectorXd v = h.qvel();
    v(2) = -10.0;  // slammed onto the floor
    h.SetState(h.qpos(), v);
    const StepResult r = env->Step(Eigen::VectorXd::Zero(17));
    ASSERT_GT(0.5e-6 * testing::SumCfrcExtSquared(h), high);
    EXPECT_EQ(r.info.at("reward_impact"), -high);
  }
}

TEST(HumanoidStandup, V5InfoReportsPositionAndTendons) {
  auto env = MakeUnlimited("HumanoidStandup-v5");
  MujocoEnv& h = AsMujoco(*env);
  env->Reset(3);
  Rng rng(3);
  for (int t = 0; t < 5; ++t) {
    const StepResult r = env->Step(HumanoidRandomAction(rng));
    EXPECT_EQ(r.info.at("x_position"), h.qpos()(0));
    EXPECT_EQ(r.info.at("y_position"), h.qpos()(1));
    EXPECT_EQ(r.info.at("z_distance_from_origin"), h.qpos()(2) - 0.105);
    for (int k = 0; k < 2; ++k) {
      EXPECT_EQ(r.info.at("tendon_length_" + std::to_string(k)), h.data()->ten_length[k]);
      EXPECT_EQ(r.info.at("tendon_velocity_" + std::to_string(k)), h.data()->ten_velocity[k]);
    }
  }
  // The fixed tendons: left_hipknee = left_knee − left_hip_y, right_hipknee = right_knee −
  // right_hip_y (coefficients −1 and +1), at the current state after SetState's mj_forward.
  Eigen::VectorXd q = h.qpos();
  q(16) = -0.3;  // left_hip_y
  q(17) = -0.7;  // left_knee
  q(12) = 0.2;   // right_hip_y
  q(13) = -1.1;  // right_knee
  h.SetState(q, h.qvel());
  EXPECT_NEAR(h.data()->ten_length[0], -0.7 + 0.3, 1e-15);
  EXPECT_NEAR(h.data()->ten_length[1], -1.1 - 0.2, 1e-15);
  auto v4 = MakeUnlimited("HumanoidStandup-v4");
  v4->Reset(3);
  EXPECT_EQ(v4->Step(Eigen::VectorXd::Zero(17)).info.count("x_position"), 0u);
}

TEST(HumanoidStandup, NeverTerminatesAndTheTimeLimitTruncatesAtOneThousandSteps) {
  testing::ExpectRegistered("HumanoidStandup-v4", 1000, std::nullopt, "mujoco");
  auto env = Make("HumanoidStandup-v4");
  env->Reset(0);
  Rng rng(6);
  testing::ExpectTruncatesAt(*env, 1000, [&](int) { return HumanoidRandomAction(rng); });
}

TEST(HumanoidStandup, ResetNoiseIsUniformWithScaleOneHundredth) {
  // Every coordinate, the root quaternion's four included (not re-normalised, §0).
  testing::ExpectResetNoise("HumanoidStandup-v4", {}, 1e-2, testing::Noise::kUniform, 1e-2);
}

TEST(HumanoidStandup, SameSeedSameTrajectory) {
  testing::ExpectDeterministic("HumanoidStandup-v4");
  testing::ExpectDeterministic("HumanoidStandup-v5");
}

TEST(HumanoidStandup, BadActionsAreRejectedAndLeaveTheStateUntouched) {
  testing::ExpectBadActionsLeaveStateUntouched("HumanoidStandup-v4");
  testing::ExpectBadActionsLeaveStateUntouched("HumanoidStandup-v5");
}

TEST(HumanoidStandup, V4TakesNoOptionsAndV5RejectsUnknownOnes) {
  // Gymnasium's HumanoidStandup-v4 has no constructor arguments: every keyword is unknown.
  for (const char* name : {"reset_noise_scale", "ctrl_cost_weight", "impact_cost_weight"})
    testing::ExpectOptionRejected("HumanoidStandup-v4", {{name, 0.0}}, name);
  EXPECT_NO_THROW(Make("HumanoidStandup-v4", {{"max_episode_steps", 10.0}}));  // make()'s own
  testing::ExpectUnknownOptionRejected("HumanoidStandup-v5", "uph_cost", "uph_cost_weight");
  EXPECT_THROW(Make("HumanoidStandup-v5", {{"reset_noise_scale", -1.0}}), InvalidArgument);
  EXPECT_THROW(Make("HumanoidStandup-v5", {{"impact_cost_range", 10.0}}), InvalidArgument);
  EXPECT_NO_THROW(Make("HumanoidStandup-v5", {{"uph_cost_weight", 2.0},
                                              {"impact_cost_weight", 0.0},
                                              {"xml_file", std::string("humanoidstandup.xml")}}));
}

}  // namespace
}  // namespace mnemo::envs
