// Walker2d-v4 / -v5 against specs/gymnasium-envs.md §3 (semantics), §13.2 (compiled model),
// §17.1 items 5, 7, 12 (traps) and §18 (rollout).
#include "envs/mujoco/walker2d.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/errors.h"
#include "tests/envs/env_testing.h"

namespace mnemo::envs {
namespace {

using testing::AsMujoco;
using testing::RandomAction;

TEST(Walker2d, CompiledModelMatchesTheSpec) {
  auto env = MakeUnlimited("Walker2d-v4");
  const mjModel* m = AsMujoco(*env).model();
  EXPECT_EQ(m->nq, 9);
  EXPECT_EQ(m->nv, 9);
  EXPECT_EQ(m->nu, 6);
  EXPECT_EQ(m->nbody, 8);
  EXPECT_EQ(m->njnt, 9);
  EXPECT_EQ(m->ngeom, 8);
  EXPECT_EQ(m->opt.timestep, 0.002);
  EXPECT_EQ(m->opt.integrator, mjINT_RK4);
  EXPECT_EQ(m->opt.solver, mjSOL_NEWTON);
  EXPECT_EQ(m->opt.iterations, 100);
  // §13.2 body masses, diagonal inertias and COM offsets (6 significant digits).
  const double mass[] = {0, 3.66519, 4.05789, 2.78136, 3.16673, 4.05789, 2.78136, 3.16673};
  const double inertia_x[] = {0,         0.0692459, 0.0932988, 0.0723025,
                              0.0239977, 0.0932988, 0.0723025, 0.0239977};
  const double inertia_z[] = {0,          0.00445059, 0.00494146, 0.00218219,
                              0.00537439, 0.00494146, 0.00218219, 0.00537439};
  const double com_x[] = {0, 0, 0, 0, -0.1, 0, 0, -0.1};
  const double com_z[] = {0, 0, -0.225, 0, 0.1, -0.225, 0, 0.1};
  for (int b = 0; b < 8; ++b) {
    EXPECT_NEAR(m->body_mass[b], mass[b], 5e-6 * (1 + mass[b])) << "body " << b;
    EXPECT_NEAR(m->body_inertia[3 * b], inertia_x[b], 5e-6 * inertia_x[b] + 1e-12) << b;
    EXPECT_NEAR(m->body_inertia[3 * b + 1], inertia_x[b], 5e-6 * inertia_x[b] + 1e-12) << b;
    EXPECT_NEAR(m->body_inertia[3 * b + 2], inertia_z[b], 5e-6 * inertia_z[b] + 1e-12) << b;
    EXPECT_NEAR(m->body_ipos[3 * b], com_x[b], 1e-12) << b;
    EXPECT_NEAR(m->body_ipos[3 * b + 2], com_z[b], 1e-12) << b;
  }
  double total = 0;
  for (int b = 0; b < m->nbody; ++b) total += m->body_mass[b];
  EXPECT_NEAR(total, 23.6771, 5e-5);
  EXPECT_EQ(m->body_pos[3 * 4], 0.2);  // foot at (0.2, 0, −0.35) in the leg
  EXPECT_EQ(m->body_pos[3 * 4 + 2], -0.35);
  for (int a = 0; a < 6; ++a) {
    EXPECT_EQ(m->actuator_gear[6 * a], 100.0);
    EXPECT_EQ(m->actuator_ctrlrange[2 * a], -1.0);
    EXPECT_EQ(m->actuator_ctrlrange[2 * a + 1], 1.0);
    EXPECT_EQ(m->actuator_trnid[2 * a],
              3 + a);  // thigh, leg, foot, thigh_left, leg_left, foot_left
  }
  for (int j = 0; j < 3; ++j) {  // root joints: unlimited, no damping / armature
    EXPECT_EQ(m->jnt_limited[j], 0) << j;
    EXPECT_EQ(m->dof_damping[j], 0.0) << j;
    EXPECT_EQ(m->dof_armature[j], 0.0) << j;
  }
  for (int j = 3; j < 9; ++j) {
    EXPECT_EQ(m->jnt_limited[j], 1) << j;
    EXPECT_EQ(m->dof_damping[j], 0.1) << j;
    EXPECT_EQ(m->dof_armature[j], 0.01) << j;
    EXPECT_EQ(m->jnt_axis[3 * j + 1], -1.0) << j;  // actuated hinges rotate about −y
  }
  EXPECT_NEAR(m->jnt_range[2 * 3], -2.61799, 5e-6);      // thigh_joint −150°
  EXPECT_NEAR(m->jnt_range[2 * 7], -2.61799, 5e-6);      // leg_left_joint −150°
  EXPECT_NEAR(m->jnt_range[2 * 8 + 1], 0.785398, 5e-7);  // foot_left_joint +45°
  EXPECT_EQ(m->jnt_pos[3 * 5], -0.2);                    // foot_joint at (−0.2, 0, 0.1)
  EXPECT_EQ(m->qpos0[1], 1.25);                          // rootz ref: absolute torso height
  // Geoms: the floor collides with everything, the body geoms with the floor only.
  EXPECT_EQ(m->geom_conaffinity[0], 1);
  EXPECT_EQ(m->geom_friction[0], 0.7);
  for (int g = 1; g < 8; ++g) {
    EXPECT_EQ(m->geom_contype[g], 1) << g;
    EXPECT_EQ(m->geom_conaffinity[g], 0) << g;
    EXPECT_EQ(m->geom_condim[g], 3) << g;
    EXPECT_EQ(m->geom_friction[3 * g + 1], 0.1) << g;
    EXPECT_EQ(m->geom_friction[3 * g + 2], 0.1) << g;
    EXPECT_EQ(m->geom_margin[g], 0.0) << g;
    EXPECT_EQ(m->geom_solimp[5 * g], 0.9) << g;  // MuJoCo's default solimp
  }
  EXPECT_EQ(m->geom_friction[3 * 4], 0.9);  // right foot (v2–v4)
  EXPECT_EQ(m->geom_friction[3 * 7], 1.9);  // left foot
  EXPECT_EQ(m->geom_size[3 * 4 + 1], 0.1);  // foot capsule half-length
}

// The v5 file differs from the v4 one in the right foot's friction only (§13.2, §17.1 item 7).
TEST(Walker2d, V5ModelDiffersOnlyInTheRightFootFriction) {
  auto v4 = MakeUnlimited("Walker2d-v4"), v5 = MakeUnlimited("Walker2d-v5");
  const mjModel* a = AsMujoco(*v4).model();
  const mjModel* b = AsMujoco(*v5).model();
  ASSERT_EQ(a->ngeom, b->ngeom);
  ASSERT_EQ(a->nbody, b->nbody);
  ASSERT_EQ(a->njnt, b->njnt);
  for (int g = 0; g < a->ngeom; ++g)
    for (int k = 0; k < 3; ++k) {
      if (g == 4 && k == 0) continue;
      EXPECT_EQ(a->geom_friction[3 * g + k], b->geom_friction[3 * g + k]) << g << " " << k;
      EXPECT_EQ(a->geom_size[3 * g + k], b->geom_size[3 * g + k]) << g;
      EXPECT_EQ(a->geom_pos[3 * g + k], b->geom_pos[3 * g + k]) << g;
    }
  EXPECT_EQ(b->geom_friction[3 * 4], 1.9);
  EXPECT_EQ(b->geom_friction[3 * 7], 1.9);
  for (int i = 0; i < a->nbody; ++i) EXPECT_EQ(a->body_mass[i], b->body_mass[i]) << i;
  for (int i = 0; i < 3 * a->nbody; ++i) EXPECT_EQ(a->body_inertia[i], b->body_inertia[i]) << i;
  for (int i = 0; i < 2 * a->njnt; ++i) EXPECT_EQ(a->jnt_range[i], b->jnt_range[i]) << i;
  EXPECT_EQ(a->opt.timestep, b->opt.timestep);
  EXPECT_EQ(a->opt.integrator, b->opt.integrator);
}

// MuJoCo 2.2.2's Newton solver, warm-started as in Gymnasium, reproduces the spec's rollout to
// every printed digit (unlike Hopper, no cold solver is needed).
TEST(Walker2d, ZeroActionRolloutMatchesTheSpecReference) {
  testing::ExpectReferenceRollout({"Walker2d-v4",
                                   {{"reset_noise_scale", 0.0}},
                                   {-0.000005, 1.207656, -0.000072, 0.000015, -0.000497, 0.003074,
                                    -0.000094, 0.000006, 0.000156},
                                   {-0.000296, 0.070955, -0.002907, -0.000200, -0.000985, -0.042455,
                                    -0.003217, 0.000259, -0.002069},
                                   25791.9,
                                   0.05,
                                   4});
}

TEST(Walker2d, SpacesTimingAndRegistration) {
  for (const char* id : {"Walker2d-v4", "Walker2d-v5"}) {
    testing::ExpectMujocoSpaces(id, {17, 6, -1.0, 1.0, 0.008});
    testing::ExpectRegistered(id, 1000, std::nullopt, "mujoco");  // §1: no reward threshold
  }
  auto with_x = Make("Walker2d-v4", {{"exclude_current_positions_from_observation", false}});
  EXPECT_EQ(with_x->observation_space().dim(), 18);
  EXPECT_EQ(with_x->Reset(0).size(), 18);
  auto v5 = Make("Walker2d-v5", {{"frame_skip", 2.0}});
  EXPECT_DOUBLE_EQ(v5->dt(), 0.004);
}

TEST(Walker2d, ObservationIsQposWithoutXThenClippedQvel) {
  for (const bool exclude : {true, false}) {
    auto env =
        MakeUnlimited("Walker2d-v4", {{"exclude_current_positions_from_observation", exclude}});
    Walker2d& w = dynamic_cast<Walker2d&>(env->Unwrapped());
    env->Reset(1);
    Eigen::VectorXd q = w.qpos(), v(9);
    q(0) = 0.37;
    v << 20, -30, 1, 2, -3, 9.5, 10.5, -10, -10.25;
    w.SetState(q, v);
    const Eigen::VectorXd obs = w.Observation();
    const int skip = exclude ? 1 : 0;
    ASSERT_EQ(obs.size(), 18 - skip);
    EXPECT_EQ(obs.head(9 - skip), q.tail(9 - skip));
    Eigen::VectorXd clipped(9);
    clipped << 10, -10, 1, 2, -3, 9.5, 10, -10, -10;
    EXPECT_EQ(obs.tail(9), clipped);
  }
}

TEST(Walker2d, RewardTermsAddUpAndFollowTheirFormulas) {
  const std::vector<std::string> terms = {"reward_forward", "reward_survive", "reward_ctrl"};
  testing::ExpectRewardTermsAddUp("Walker2d-v4", terms);
  testing::ExpectRewardTermsAddUp("Walker2d-v5", terms);
  testing::ExpectRewardTermsAddUp(
      "Walker2d-v4", terms,
      {{"forward_reward_weight", 2.5}, {"ctrl_cost_weight", 0.3}, {"healthy_reward", 0.25}});
  const double w_f = 2.5, w_c = 0.3;
  auto env = MakeUnlimited("Walker2d-v4", {{"forward_reward_weight", w_f},
                                           {"ctrl_cost_weight", w_c},
                                           {"terminate_when_unhealthy", false}});
  Walker2d& w = dynamic_cast<Walker2d&>(env->Unwrapped());
  env->Reset(4);
  Rng rng(5);
  for (int t = 0; t < 100; ++t) {
    const double x_before = w.qpos()(0);
    const Eigen::VectorXd a = 1.5 * RandomAction(rng, 6);  // beyond the bounds: cost sees it raw
    const StepResult r = env->Step(a);
    const double x_after = w.qpos()(0);
    EXPECT_EQ(r.info.at("x_position"), x_after);
    EXPECT_NEAR(r.info.at("x_velocity"), (x_after - x_before) / 0.008, 1e-9);
    EXPECT_NEAR(r.info.at("reward_forward"), w_f * (x_after - x_before) / 0.008, 1e-9);
    EXPECT_NEAR(r.info.at("reward_ctrl"), -w_c * a.squaredNorm(), 1e-14);
    EXPECT_EQ(r.info.at("reward_survive"), w.IsHealthy() ? 1.0 : 0.0);
    EXPECT_EQ(r.info.count("z_distance_from_origin"), 0u);  // v5 only
  }
}

TEST(Walker2d, V4PaysSurviveOnTheTerminalStepV5DoesNot) {
  for (const int version : {4, 5}) {
    auto env = MakeUnlimited(version == 4 ? "Walker2d-v4" : "Walker2d-v5");
    Walker2d& w = dynamic_cast<Walker2d&>(env->Unwrapped());
    env->Reset(2);
    Rng rng(1);
    bool terminated = false;
    for (int t = 0; t < 3000 && !terminated; ++t) {
      const StepResult r = env->Step(RandomAction(rng, 6));
      terminated = r.terminated;
      EXPECT_EQ(r.terminated, !w.IsHealthy());
      EXPECT_EQ(r.info.at("reward_survive"), version == 4 || !r.terminated ? 1.0 : 0.0) << t;
      if (version == 5) {
        EXPECT_EQ(r.info.at("z_distance_from_origin"), w.qpos()(1) - 1.25);
      }
    }
    EXPECT_TRUE(terminated) << "a random policy should make the walker fall (v" << version << ")";
  }
}

TEST(Walker2d, HealthyRangesAreStrictAndNothingElseIsTested) {
  auto env = MakeUnlimited("Walker2d-v4", {{"reset_noise_scale", 0.0}});
  Walker2d& w = dynamic_cast<Walker2d&>(env->Unwrapped());
  env->Reset(0);
  const auto healthy_with = testing::HealthyWith(w);
  EXPECT_TRUE(healthy_with(0, 0.0));
  EXPECT_FALSE(healthy_with(1, 0.8));  // 0.8 < z < 2.0 strictly
  EXPECT_TRUE(healthy_with(1, std::nextafter(0.8, 1.0)));
  EXPECT_FALSE(healthy_with(1, 2.0));
  EXPECT_TRUE(healthy_with(1, std::nextafter(2.0, 0.0)));
  EXPECT_FALSE(healthy_with(2, 1.0));  // −1 < angle < 1 strictly
  EXPECT_FALSE(healthy_with(2, -1.0));
  EXPECT_TRUE(healthy_with(2, std::nextafter(1.0, 0.0)));
  EXPECT_TRUE(healthy_with(2, std::nextafter(-1.0, 0.0)));
  // No state-range test (unlike Hopper's ±100) and no finiteness test (§3, §17.1 item 12).
  EXPECT_TRUE(healthy_with(3, 150.0));
  EXPECT_TRUE(healthy_with(9 + 4, -1e6));
  EXPECT_TRUE(healthy_with(0, 1e6));
  // The ranges are options.
  auto wide = MakeUnlimited("Walker2d-v4", {{"healthy_z_range", Range{0.1, 3.0}},
                                            {"healthy_angle_range", Range{-2.0, 2.0}}});
  Walker2d& ww = dynamic_cast<Walker2d&>(wide->Unwrapped());
  wide->Reset(0);
  Eigen::VectorXd q = ww.qpos();
  q(1) = 2.5;
  q(2) = 1.5;
  ww.SetState(q, ww.qvel());
  EXPECT_TRUE(ww.IsHealthy());
  q(1) = 0.1;
  ww.SetState(q, ww.qvel());
  EXPECT_FALSE(ww.IsHealthy());
}

TEST(Walker2d, TerminationFollowsHealthAndCanBeSwitchedOff) {
  for (const bool terminate : {true, false}) {
    auto env = MakeUnlimited("Walker2d-v4", {{"terminate_when_unhealthy", terminate}});
    Walker2d& w = dynamic_cast<Walker2d&>(env->Unwrapped());
    env->Reset(0);
    Eigen::VectorXd q = w.qpos();
    q(2) = 1.3;  // torso pitched beyond the healthy angle
    w.SetState(q, w.qvel());
    const StepResult r = env->Step(Eigen::VectorXd::Zero(6));
    EXPECT_FALSE(w.IsHealthy());
    EXPECT_EQ(r.terminated, terminate);
    EXPECT_FALSE(r.truncated);
    EXPECT_EQ(r.info.at("reward_survive"), terminate ? 1.0 : 0.0);  // v4
  }
}

TEST(Walker2d, ResetNoiseIsUniformWithTheGivenScale) {
  for (const double s : {5e-3, 0.05})
    testing::ExpectResetNoise("Walker2d-v4", {{"reset_noise_scale", s}}, s,
                              testing::Noise::kUniform, s);
}

TEST(Walker2d, SameSeedSameTrajectory) {
  testing::ExpectDeterministic("Walker2d-v4");
  testing::ExpectDeterministic("Walker2d-v5");
}

TEST(Walker2d, BadActionsAreRejectedAndLeaveTheStateUntouched) {
  testing::ExpectBadActionsLeaveStateUntouched("Walker2d-v4");
  testing::ExpectBadActionsLeaveStateUntouched("Walker2d-v5");
}

TEST(Walker2d, UnknownOrMistypedOptionsAreRejectedNamingThem) {
  testing::ExpectUnknownOptionRejected("Walker2d-v4", "healthy_state_range",  // a Hopper option
                                       "healthy_angle_range", Range{-100, 100});
  EXPECT_THROW(Make("Walker2d-v4", {{"healthy_z_range", 0.8}}), InvalidArgument);
  EXPECT_THROW(Make("Walker2d-v4", {{"reset_noise_scale", -1.0}}), InvalidArgument);
  EXPECT_THROW(Make("Walker2d-v4", {{"xml_file", std::string("walker2d.xml")}}), InvalidArgument);
  EXPECT_THROW(Make("Walker2d-v4", {{"frame_skip", 2.0}}), InvalidArgument);
  EXPECT_THROW(Make("Walker2d-v5", {{"frame_skip", 0.0}}), InvalidArgument);
  EXPECT_THROW(Make("Walker2d-v5", {{"frame_skip", 2.5}}), InvalidArgument);
  // v5 takes xml_file: the v4 file gives back the v4 right foot.
  auto v5_old_foot = Make("Walker2d-v5", {{"xml_file", std::string("walker2d.xml")}});
  EXPECT_EQ(AsMujoco(*v5_old_foot).model()->geom_friction[3 * 4], 0.9);
}

TEST(Walker2d, TimeLimitTruncatesAtOneThousandSteps) {
  testing::ExpectTruncatesAt("Walker2d-v4", 1000, {{"terminate_when_unhealthy", false}});
}

}  // namespace
}  // namespace mnemo::envs
