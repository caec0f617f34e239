// InvertedDoublePendulum-v4/v5 against specs/gymnasium-envs.md §9 (semantics), §13.8 (compiled
// model), §18 (rollout).
#include "envs/mujoco/inverted_double_pendulum.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/errors.h"
#include "tests/envs/env_testing.h"

namespace mnemo::envs {
namespace {

using testing::AsMujoco;

InvertedDoublePendulum& AsIdp(Env& env) {
  return dynamic_cast<InvertedDoublePendulum&>(env.Unwrapped());
}

// site_xpos of "tip" recomputed from the current qpos (fresh kinematics), on a copy of the env's
// mjData so that the env's own (stale) fields stay untouched.
Eigen::Vector3d FreshTip(const MujocoEnv& env) {
  const mjModel* m = env.model();
  mjData* d = mj_makeData(m);
  mj_copyData(d, m, env.data());
  mj_kinematics(m, d);
  const Eigen::Vector3d tip(d->site_xpos + 3 * mj_name2id(m, mjOBJ_SITE, "tip"));
  mj_deleteData(d);
  return tip;
}

TEST(InvertedDoublePendulum, CompiledModelMatchesTheSpec) {
  auto env = MakeUnlimited("InvertedDoublePendulum-v4");
  const mjModel* m = AsMujoco(*env).model();
  EXPECT_EQ(m->nq, 3);
  EXPECT_EQ(m->nv, 3);
  EXPECT_EQ(m->nu, 1);
  EXPECT_EQ(m->nbody, 4);
  EXPECT_EQ(m->njnt, 3);
  EXPECT_EQ(m->ngeom, 5);
  EXPECT_EQ(m->nsite, 1);
  EXPECT_EQ(m->nstack, 3000);
  EXPECT_EQ(m->opt.timestep, 0.01);
  EXPECT_EQ(m->opt.integrator, mjINT_RK4);
  EXPECT_EQ(m->opt.gravity[0], 1e-5);  // the tiny x component
  EXPECT_EQ(m->opt.gravity[1], 0.0);
  EXPECT_EQ(m->opt.gravity[2], -9.81);
  EXPECT_EQ(m->opt.solver, mjSOL_NEWTON);
  EXPECT_EQ(m->opt.iterations, 100);
  // The file's custom frame_skip = 2 is present but unused: the task steps 5 frames.
  ASSERT_EQ(m->nnumeric, 1);
  EXPECT_EQ(m->numeric_data[m->numeric_adr[0]], 2.0);
  EXPECT_DOUBLE_EQ(env->dt(), 0.05);
  // §13.8 bodies: world, cart, pole, pole2 (6 significant digits).
  const double mass[] = {0, 10.472, 4.19874, 4.19874};
  const double inertia[][3] = {{0, 0, 0},
                               {0.126711, 0.126711, 0.0481711},
                               {0.154971, 0.154971, 0.00417393},
                               {0.154971, 0.154971, 0.00417393}};
  const double pos_z[] = {0, 0, 0, 0.6}, com_z[] = {0, 0, 0.3, 0.3};
  const int parent[] = {0, 0, 1, 2};
  double total = 0;
  for (int b = 0; b < 4; ++b) {
    EXPECT_NEAR(m->body_mass[b], mass[b], 5e-6 * mass[b]) << "body " << b;
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(m->body_inertia[3 * b + k], inertia[b][k], 5e-6 * inertia[b][k]) << b;
    EXPECT_NEAR(m->body_pos[3 * b + 2], pos_z[b], 1e-12) << b;
    EXPECT_EQ(m->body_pos[3 * b], 0.0) << b;
    EXPECT_NEAR(m->body_ipos[3 * b + 2], com_z[b], 1e-12) << b;
    EXPECT_EQ(m->body_ipos[3 * b], 0.0) << b;
    EXPECT_EQ(m->body_parentid[b], parent[b]) << b;
    total += m->body_mass[b];
  }
  EXPECT_NEAR(total, 18.8695, 5e-5);
  // Joints: the slider is limited to ±1 with limit margin 0.01, the hinges are unlimited.
  EXPECT_EQ(m->jnt_type[0], mjJNT_SLIDE);
  EXPECT_EQ(m->jnt_axis[0], 1.0);
  EXPECT_EQ(m->jnt_limited[0], 1);
  EXPECT_EQ(m->jnt_range[0], -1.0);
  EXPECT_EQ(m->jnt_range[1], 1.0);
  EXPECT_EQ(m->jnt_margin[0], 0.01);
  for (int j = 1; j < 3; ++j) {
    EXPECT_EQ(m->jnt_type[j], mjJNT_HINGE) << j;
    EXPECT_EQ(m->jnt_axis[3 * j + 1], 1.0) << j;
    EXPECT_EQ(m->jnt_limited[j], 0) << j;
    EXPECT_EQ(m->jnt_margin[j], 0.0) << j;
  }
  for (int j = 0; j < 3; ++j) {
    EXPECT_EQ(m->dof_damping[j], 0.05) << j;
    EXPECT_EQ(m->dof_armature[j], 0.0) << j;
    EXPECT_EQ(m->jnt_stiffness[j], 0.0) << j;
    EXPECT_EQ(m->qpos0[j], 0.0) << j;
  }
  // Geoms: floor, rail, cart, cpole, cpole2; no contacts.
  const double radius[] = {40, 0.02, 0.1, 0.045, 0.045}, half[] = {40, 1, 0.1, 0.3, 0.3};
  for (int g = 0; g < 5; ++g) {
    EXPECT_EQ(m->geom_contype[g], 0) << g;
    EXPECT_EQ(m->geom_conaffinity[g], 1) << g;
    EXPECT_NEAR(m->geom_size[3 * g], radius[g], 1e-12) << g;
    EXPECT_NEAR(m->geom_size[3 * g + 1], half[g], 1e-12) << g;
    EXPECT_EQ(m->geom_friction[3 * g + 2], 0.1) << g;
  }
  EXPECT_EQ(m->geom_pos[2], -3.0);  // floor
  // The tip site on pole2, 0.6 above its hinge (1.2 above the cart when upright).
  EXPECT_EQ(mj_name2id(m, mjOBJ_SITE, "tip"), 0);
  EXPECT_EQ(m->site_bodyid[0], 3);
  EXPECT_NEAR(m->site_pos[2], 0.6, 1e-12);
  EXPECT_EQ(m->actuator_trnid[0], 0);
  EXPECT_EQ(m->actuator_gear[0], 500.0);
  EXPECT_EQ(m->actuator_ctrllimited[0], 1);
  EXPECT_EQ(m->actuator_ctrlrange[0], -1.0);
  EXPECT_EQ(m->actuator_ctrlrange[1], 1.0);
}

// §18 with the v5 reset_noise_scale = 0 (warm-started Newton, as Gymnasium; no constraint is
// active): the upright poles only drift, from the 1e-5 x gravity.
TEST(InvertedDoublePendulum, ZeroActionRolloutMatchesTheSpecReference) {
  testing::ExpectReferenceRollout({"InvertedDoublePendulum-v5",
                                   {{"reset_noise_scale", 0.0}},
                                   {0.000005, 0.000000, -0.000001},
                                   {0.000010, 0.000002, -0.000006},
                                   0.0,
                                   0.5,  // printed "0"
                                   0});
}

TEST(InvertedDoublePendulum, DriftComesFromTheXGravityAlone) {
  auto env = MakeUnlimited("InvertedDoublePendulum-v5", {{"reset_noise_scale", 0.0}});
  MujocoEnv& m = AsMujoco(*env);
  m.MutableModel()->opt.gravity[0] = 0.0;
  env->Reset(0);
  for (int t = 0; t < 20; ++t) env->Step(Eigen::VectorXd::Zero(1));
  EXPECT_EQ(m.qpos(), Eigen::Vector3d::Zero());  // exactly balanced without it
  EXPECT_EQ(m.qvel(), Eigen::Vector3d::Zero());
}

// v4 has no noise option: set qpos0 / qvel = 0 by hand; the run is bit-identical to v5's.
TEST(InvertedDoublePendulum, V4AndV5HaveTheSameDynamics) {
  auto v4 = MakeUnlimited("InvertedDoublePendulum-v4");
  auto v5 = MakeUnlimited("InvertedDoublePendulum-v5", {{"reset_noise_scale", 0.0}});
  MujocoEnv &m4 = AsMujoco(*v4), &m5 = AsMujoco(*v5);
  v4->Reset(0);
  EXPECT_NE(m4.qpos(), m4.init_qpos());  // v4 always draws noise
  m4.SetState(m4.init_qpos(), m4.init_qvel());
  v5->Reset(0);
  for (int t = 0; t < 20; ++t) {
    const Eigen::VectorXd a = Eigen::VectorXd::Constant(1, 0.05 * (t % 5) - 0.1);
    const StepResult r4 = v4->Step(a), r5 = v5->Step(a);
    ASSERT_EQ(m4.StateVector(), m5.StateVector()) << t;
    ASSERT_EQ(r5.observation.size(), 9);
    ASSERT_EQ(r4.observation.head(9), r5.observation) << t;  // v5 drops entries 9, 10
  }
}

TEST(InvertedDoublePendulum, SpacesTimingAndRegistration) {
  for (const char* id : {"InvertedDoublePendulum-v4", "InvertedDoublePendulum-v5"}) {
    const bool v5 = std::string(id) == "InvertedDoublePendulum-v5";
    testing::ExpectMujocoSpaces(id, {v5 ? 9 : 11, 1, -1.0, 1.0, 0.05});
    testing::ExpectRegistered(id, 1000, 9100.0, "mujoco");
  }
}

TEST(InvertedDoublePendulum, ObservationLayoutWithClippedVelocitiesAndConstraintForces) {
  for (const char* id : {"InvertedDoublePendulum-v4", "InvertedDoublePendulum-v5"}) {
    const bool v5 = std::string(id) == "InvertedDoublePendulum-v5";
    auto env = MakeUnlimited(id);
    InvertedDoublePendulum& p = AsIdp(*env);
    env->Reset(1);
    const Eigen::Vector3d q(0.5, 0.3, -1.2), v(12.0, -0.5, -30.0);
    p.SetState(q, v);
    Eigen::VectorXd obs = p.Observation();
    ASSERT_EQ(obs.size(), v5 ? 9 : 11);
    EXPECT_EQ(obs(0), q(0));
    EXPECT_EQ(obs(1), std::sin(q(1)));
    EXPECT_EQ(obs(2), std::sin(q(2)));
    EXPECT_EQ(obs(3), std::cos(q(1)));
    EXPECT_EQ(obs(4), std::cos(q(2)));
    EXPECT_EQ(obs(5), 10.0);  // clipped
    EXPECT_EQ(obs(6), -0.5);
    EXPECT_EQ(obs(7), -10.0);
    EXPECT_EQ(obs.tail(obs.size() - 8), Eigen::VectorXd::Zero(obs.size() - 8));  // no constraint
    // Inside the slider's limit margin (|x| > 1 − 0.01) the limit is active: qfrc_constraint[0]
    // appears, clipped to ±10; the hinges are unlimited, so [1:3] stay 0.
    p.SetState(Eigen::Vector3d(0.995, 0.0, 0.0), Eigen::Vector3d(3.0, 0.0, 0.0));
    obs = p.Observation();
    const double force = p.data()->qfrc_constraint[0];
    EXPECT_LT(force, 0.0) << id;  // pushes the cart back
    EXPECT_EQ(obs(8), std::max(force, -10.0)) << id;
    if (!v5) {
      EXPECT_EQ(obs(9), 0.0);
      EXPECT_EQ(obs(10), 0.0);
    }
    p.SetState(Eigen::Vector3d(0.985, 0.0, 0.0), Eigen::Vector3d(3.0, 0.0, 0.0));
    EXPECT_EQ(p.data()->nefc, 0) << id << ": outside the margin the limit is inactive";
    EXPECT_EQ(p.Observation()(8), 0.0) << id;
  }
}

TEST(InvertedDoublePendulum, RewardFollowsTheStaleTipPositionAndTheHingeVelocities) {
  for (const char* id : {"InvertedDoublePendulum-v4", "InvertedDoublePendulum-v5"}) {
    auto env = MakeUnlimited(id);
    InvertedDoublePendulum& p = AsIdp(*env);
    env->Reset(2);
    Rng rng(8);
    for (int t = 0; t < 30; ++t) {
      const StepResult r = env->Step(Eigen::VectorXd::Constant(1, rng.Uniform(-1, 1)));
      const Eigen::Vector3d tip = p.TipPosition();
      ASSERT_EQ(r.info.at("x_tip"), tip(0));
      ASSERT_EQ(r.info.at("y_tip"), tip(2));
      const double x = tip(0), y = tip(2), v1 = p.qvel()(1), v2 = p.qvel()(2);
      EXPECT_EQ(r.info.at("reward_distance"), -(0.01 * x * x + (y - 2) * (y - 2))) << t;
      EXPECT_EQ(r.info.at("reward_velocity"), -(1e-3 * v1 * v1 + 5e-3 * v2 * v2)) << t;
      EXPECT_EQ(r.info.at("distance_penalty"), r.info.at("reward_distance"));
      EXPECT_EQ(r.info.at("velocity_penalty"), r.info.at("reward_velocity"));
      EXPECT_EQ(r.info.at("reward_survive"),
                r.terminated && std::string(id).ends_with("v5") ? 0.0 : 10.0);
      // Stale: the tip of the last internal RK4 evaluation, not of the integrated state.
      EXPECT_GT((tip - FreshTip(p)).norm(), 1e-9) << id << " step " << t;
      if (r.terminated) break;
    }
  }
}

TEST(InvertedDoublePendulum, RewardTermsAddUp) {
  const std::vector<std::string> terms = {"reward_survive", "reward_distance", "reward_velocity"};
  testing::ExpectRewardTermsAddUp("InvertedDoublePendulum-v4", terms);
  testing::ExpectRewardTermsAddUp("InvertedDoublePendulum-v5", terms);
  testing::ExpectRewardTermsAddUp("InvertedDoublePendulum-v5", terms, {{"healthy_reward", 3.0}});
}

TEST(InvertedDoublePendulum, TerminatesWhenTheTipIsAtOrBelowOneMetre) {
  EXPECT_TRUE(InvertedDoublePendulum::Terminates(1.0));  // inclusive
  EXPECT_TRUE(InvertedDoublePendulum::Terminates(0.3));
  EXPECT_FALSE(InvertedDoublePendulum::Terminates(std::nextafter(1.0, 2.0)));
  EXPECT_FALSE(InvertedDoublePendulum::Terminates(1.2));
  // In a rollout, terminated is exactly y_tip ≤ 1 on the (stale) tip the reward used.
  for (const int version : {4, 5}) {
    InvertedDoublePendulumOptions options;
    options.version = version;
    options.healthy_reward = 7.0;  // v5 only reads it through make(); the class takes it as is
    InvertedDoublePendulum env(options);
    env.Reset(3);
    int steps = 0;
    for (; steps < 500; ++steps) {
      const StepResult r = env.Step(Eigen::VectorXd::Constant(1, 0.3));
      EXPECT_EQ(r.terminated, r.info.at("y_tip") <= 1.0);
      if (r.terminated) {
        EXPECT_EQ(r.info.at("reward_survive"), version == 4 ? 7.0 : 0.0) << version;
        break;
      }
      EXPECT_EQ(r.info.at("reward_survive"), 7.0);
    }
    EXPECT_LT(steps, 500) << "a constant push should topple the poles";
  }
}

TEST(InvertedDoublePendulum, V5HealthyRewardOption) {
  auto env = MakeUnlimited("InvertedDoublePendulum-v5", {{"healthy_reward", 4.0}});
  env->Reset(0);
  const StepResult r = env->Step(Eigen::VectorXd::Zero(1));
  ASSERT_FALSE(r.terminated);
  EXPECT_EQ(r.info.at("reward_survive"), 4.0);
}

TEST(InvertedDoublePendulum, ResetNoiseIsUniformInQposAndGaussianInQvel) {
  testing::ExpectResetNoise("InvertedDoublePendulum-v4", {}, 0.1, testing::Noise::kNormal, 0.1);
  testing::ExpectResetNoise("InvertedDoublePendulum-v5", {{"reset_noise_scale", 0.25}}, 0.25,
                            testing::Noise::kNormal, 0.25);
}

TEST(InvertedDoublePendulum, SameSeedSameTrajectory) {
  testing::ExpectDeterministic("InvertedDoublePendulum-v4");
  testing::ExpectDeterministic("InvertedDoublePendulum-v5");
}

TEST(InvertedDoublePendulum, BadActionsAreRejectedAndLeaveTheStateUntouched) {
  testing::ExpectBadActionsLeaveStateUntouched("InvertedDoublePendulum-v4");
  testing::ExpectBadActionsLeaveStateUntouched("InvertedDoublePendulum-v5");
}

TEST(InvertedDoublePendulum, UnknownOrMistypedOptionsAreRejectedNamingThem) {
  for (const char* v5_only : {"healthy_reward", "reset_noise_scale", "frame_skip"})
    testing::ExpectOptionRejected("InvertedDoublePendulum-v4", {{v5_only, 1.0}}, v5_only);
  testing::ExpectUnknownOptionRejected("InvertedDoublePendulum-v5", "alive_bonus", "healthy_reward",
                                       5.0);
  EXPECT_THROW(Make("InvertedDoublePendulum-v5", {{"reset_noise_scale", -1.0}}), InvalidArgument);
  EXPECT_THROW(Make("InvertedDoublePendulum-v5", {{"healthy_reward", false}}), InvalidArgument);
  // A model without the "tip" site.
  testing::ExpectOptionRejected("InvertedDoublePendulum-v5",
                                {{"xml_file", std::string("inverted_pendulum.xml")}}, "tip");
}

}  // namespace
}  // namespace mnemo::envs
