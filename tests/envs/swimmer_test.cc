// Swimmer-v4 / -v5 against specs/gymnasium-envs.md §6 (semantics), §13.5 (compiled model),
// §17.1 item 14 and §18 (rollout).
#include "envs/mujoco/swimmer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/errors.h"
#include "tests/envs/env_testing.h"

namespace mnemo::envs {
namespace {

using testing::AsMujoco;
using testing::RandomAction;

// A travelling wave through the two joints: period 1 s, the back joint a quarter period behind.
Eigen::VectorXd Gait(int t, double dt) {
  const double phase = 2 * std::numbers::pi * t * dt;
  Eigen::VectorXd a(2);
  a << std::sin(phase), std::sin(phase + std::numbers::pi / 2);
  return a;
}

TEST(Swimmer, CompiledModelMatchesTheSpec) {
  auto env = MakeUnlimited("Swimmer-v4");
  const mjModel* m = AsMujoco(*env).model();
  EXPECT_EQ(m->nq, 5);
  EXPECT_EQ(m->nv, 5);
  EXPECT_EQ(m->nu, 2);
  EXPECT_EQ(m->nbody, 4);
  EXPECT_EQ(m->njnt, 5);
  EXPECT_EQ(m->ngeom, 4);
  EXPECT_EQ(m->opt.timestep, 0.01);
  EXPECT_EQ(m->opt.integrator, mjINT_RK4);
  EXPECT_EQ(m->opt.solver, mjSOL_NEWTON);
  EXPECT_EQ(m->opt.density, 4000.0);  // the fluid that propels the swimmer
  EXPECT_EQ(m->opt.viscosity, 0.1);
  EXPECT_EQ(m->opt.gravity[2], -9.81);
  // Three capsules r 0.1, length 1, density 1000: 35.6047 kg each, 106.814 kg in total.
  double total = 0;
  for (int b = 1; b < 4; ++b) {
    total += m->body_mass[b];
    EXPECT_NEAR(m->body_mass[b], 35.6047, 5e-6 * 35.6047) << b;
    EXPECT_NEAR(m->body_inertia[3 * b], 3.91757, 5e-6 * 3.91757) << b;
    EXPECT_NEAR(m->body_inertia[3 * b + 1], 3.91757, 5e-6 * 3.91757) << b;
    EXPECT_NEAR(m->body_inertia[3 * b + 2], 0.173835, 5e-6 * 0.173835) << b;
  }
  EXPECT_NEAR(total, 106.814, 5e-4);
  EXPECT_NEAR(m->body_ipos[3 * 1], 1.0, 1e-12);  // torso capsule from x = 1.5 to 0.5
  EXPECT_NEAR(m->body_ipos[3 * 2], -0.5, 1e-12);
  EXPECT_NEAR(m->body_ipos[3 * 3], -0.5, 1e-12);
  EXPECT_EQ(m->body_pos[3 * 2], 0.5);   // mid at (0.5, 0, 0) in the torso
  EXPECT_EQ(m->body_pos[3 * 3], -1.0);  // back at (−1, 0, 0) in mid
  // No contacts at all: contype = conaffinity = 0 everywhere (the floor is visual only).
  for (int g = 0; g < 4; ++g) {
    EXPECT_EQ(m->geom_contype[g], 0) << g;
    EXPECT_EQ(m->geom_conaffinity[g], 0) << g;
    EXPECT_EQ(m->geom_condim[g], g == 0 ? 3 : 1) << g;
  }
  EXPECT_EQ(m->geom_type[0], mjGEOM_PLANE);
  EXPECT_EQ(m->geom_pos[2], -0.1);
  for (int g = 1; g < 4; ++g) {
    EXPECT_EQ(m->geom_size[3 * g], 0.1) << g;
    EXPECT_NEAR(m->geom_size[3 * g + 1], 0.5, 1e-12) << g;
  }
  // Joints: slider1 (x), slider2 (y), free_body_rot (z), motor1_rot, motor2_rot (z, ±100°).
  const int types[] = {mjJNT_SLIDE, mjJNT_SLIDE, mjJNT_HINGE, mjJNT_HINGE, mjJNT_HINGE};
  for (int j = 0; j < 5; ++j) {
    EXPECT_EQ(m->jnt_type[j], types[j]) << j;
    EXPECT_EQ(m->dof_armature[j], 0.1) << j;
    EXPECT_EQ(m->dof_damping[j], 0.0) << j;
    EXPECT_EQ(m->jnt_stiffness[j], 0.0) << j;
    EXPECT_EQ(m->jnt_limited[j], j >= 3 ? 1 : 0) << j;
    EXPECT_EQ(m->qpos0[j], 0.0) << j;
  }
  EXPECT_EQ(m->jnt_axis[0], 1.0);
  EXPECT_EQ(m->jnt_axis[3 + 1], 1.0);
  for (int j = 2; j < 5; ++j) EXPECT_EQ(m->jnt_axis[3 * j + 2], 1.0) << j;
  EXPECT_NEAR(m->jnt_range[2 * 3], -1.74533, 5e-6);
  EXPECT_NEAR(m->jnt_range[2 * 4 + 1], 1.74533, 5e-6);
  for (int a = 0; a < 2; ++a) {
    EXPECT_EQ(m->actuator_gear[6 * a], 150.0);
    EXPECT_EQ(m->actuator_ctrlrange[2 * a], -1.0);
    EXPECT_EQ(m->actuator_ctrlrange[2 * a + 1], 1.0);
    EXPECT_EQ(m->actuator_trnid[2 * a], 3 + a);
  }
}

TEST(Swimmer, ZeroActionRolloutMatchesTheSpecReference) {
  testing::ExpectReferenceRollout(
      {"Swimmer-v4", {{"reset_noise_scale", 0.0}}, {0, 0, 0, 0, 0}, {0, 0, 0, 0, 0}, 0.0, 0.5, 0});
}

// The fluid (inertia-box drag) is what makes it swim: it only ever takes energy out
// (qfrc_passive · qvel < 0 while moving), it never makes contacts, and a travelling wave moves the
// centre of mass; without the fluid there is no passive force at all.
TEST(Swimmer, FluidDragIsDissipativeAndPropelsAndThereAreNoContacts) {
  for (const bool fluid : {true, false}) {
    auto env = MakeUnlimited("Swimmer-v4", {{"reset_noise_scale", 0.0}});
    Swimmer& s = dynamic_cast<Swimmer&>(env->Unwrapped());
    if (!fluid) {
      s.MutableModel()->opt.density = 0;
      s.MutableModel()->opt.viscosity = 0;
    }
    env->Reset(0);
    for (int t = 0; t < 250; ++t) {
      env->Step(Gait(t, s.dt()));
      s.SetState(s.qpos(), s.qvel());  // mj_forward: passive force of the current state
      const mjData* d = s.data();
      ASSERT_EQ(d->ncon, 0) << t;
      const Eigen::Map<const Eigen::VectorXd> passive(d->qfrc_passive, 5);
      if (fluid) {
        EXPECT_LT(passive.dot(s.qvel()), 0.0) << t;
      } else {
        EXPECT_EQ(passive, Eigen::VectorXd::Zero(5)) << t;
      }
    }
    const double com_x = s.data()->subtree_com[0];
    if (fluid) {
      EXPECT_GT(com_x, 0.3) << "the wave swims forward";
    }
  }
  // Random actions, far beyond the bounds: still never a contact.
  auto env = MakeUnlimited("Swimmer-v4");
  env->Reset(3);
  Rng rng(4);
  for (int t = 0; t < 300; ++t) {
    env->Step(5 * RandomAction(rng, 2));
    ASSERT_EQ(AsMujoco(*env).data()->ncon, 0) << t;
  }
}

TEST(Swimmer, SpacesTimingAndRegistration) {
  for (const char* id : {"Swimmer-v4", "Swimmer-v5"}) {
    testing::ExpectMujocoSpaces(id, {8, 2, -1.0, 1.0, 0.04});
    testing::ExpectRegistered(id, 1000, 360.0, "mujoco");
  }
  auto with_xy = Make("Swimmer-v4", {{"exclude_current_positions_from_observation", false}});
  EXPECT_EQ(with_xy->observation_space().dim(), 10);
  EXPECT_EQ(with_xy->Reset(0).size(), 10);
  auto v5 = Make("Swimmer-v5", {{"frame_skip", 2.0}});
  EXPECT_DOUBLE_EQ(v5->dt(), 0.02);
}

TEST(Swimmer, ObservationIsQposWithoutXYThenUnclippedQvel) {
  for (const bool exclude : {true, false}) {
    auto env =
        MakeUnlimited("Swimmer-v4", {{"exclude_current_positions_from_observation", exclude}});
    Swimmer& s = dynamic_cast<Swimmer&>(env->Unwrapped());
    env->Reset(1);
    Eigen::VectorXd q(5), v(5);
    q << 1.5, -2.5, 0.3, -0.4, 0.5;
    v << 20, -30, 11, -12.5, 100;
    s.SetState(q, v);
    const Eigen::VectorXd obs = s.Observation();
    const int skip = exclude ? 2 : 0;
    ASSERT_EQ(obs.size(), 10 - skip);
    EXPECT_EQ(obs.head(5 - skip), q.tail(5 - skip));
    EXPECT_EQ(obs.tail(5), v);  // no clipping
  }
}

TEST(Swimmer, RewardTermsAddUpAndFollowTheirFormulas) {
  testing::ExpectRewardTermsAddUp("Swimmer-v4", {"reward_fwd", "reward_ctrl"});
  testing::ExpectRewardTermsAddUp("Swimmer-v5", {"reward_forward", "reward_ctrl"});
  const double w_f = 3.0, w_c = 0.02;
  auto env =
      MakeUnlimited("Swimmer-v4", {{"forward_reward_weight", w_f}, {"ctrl_cost_weight", w_c}});
  Swimmer& s = dynamic_cast<Swimmer&>(env->Unwrapped());
  env->Reset(4);
  Rng rng(5);
  for (int t = 0; t < 100; ++t) {
    const Eigen::VectorXd before = s.qpos();
    const Eigen::VectorXd a = 1.5 * RandomAction(rng, 2);  // beyond the bounds: cost sees it raw
    const StepResult r = env->Step(a);
    const Eigen::VectorXd after = s.qpos();
    // Forward progress is the torso frame's x (qpos[0]), not the centre of mass (§17.1 item 14).
    EXPECT_NEAR(r.info.at("x_velocity"), (after(0) - before(0)) / 0.04, 1e-10);
    EXPECT_NEAR(r.info.at("y_velocity"), (after(1) - before(1)) / 0.04, 1e-10);
    EXPECT_NEAR(r.info.at("reward_fwd"), w_f * (after(0) - before(0)) / 0.04, 1e-10);
    EXPECT_NEAR(r.info.at("reward_ctrl"), -w_c * a.squaredNorm(), 1e-15);
    EXPECT_EQ(r.info.at("x_position"), after(0));
    EXPECT_EQ(r.info.at("y_position"), after(1));
    EXPECT_NEAR(r.info.at("distance_from_origin"), after.head(2).norm(), 1e-15);
    EXPECT_EQ(r.info.count("reward_forward"), 0u);
  }
  auto v4 = MakeUnlimited("Swimmer-v4");
  v4->Reset(0);
  EXPECT_NEAR(v4->Step(Eigen::VectorXd::Constant(2, 0.5)).info.at("reward_ctrl"), -1e-4 * 0.5,
              1e-18);  // default weight 1e-4
}

TEST(Swimmer, V5HasTheSameDynamicsObservationAndReward) {
  testing::ExpectV5StepsLikeV4("Swimmer-v4", "Swimmer-v5", {{"reward_fwd", "reward_forward"}});
}

TEST(Swimmer, NeverTerminatesOnlyTheTimeLimitEndsAnEpisode) {
  auto env = Make("Swimmer-v4");
  Swimmer& s = dynamic_cast<Swimmer&>(env->Unwrapped());
  env->Reset(3);
  Eigen::VectorXd q = s.qpos(), v = s.qvel();
  q(2) = 10.0;  // any heading, any speed
  v(0) = 5.0;
  s.SetState(q, v);
  Rng rng(6);
  testing::ExpectTruncatesAt(*env, 1000, [&](int) { return RandomAction(rng, 2); });
}

TEST(Swimmer, ResetNoiseIsUniformWithTheGivenScale) {
  testing::ExpectResetNoise("Swimmer-v4", {}, 0.1, testing::Noise::kUniform, 0.1);
}

TEST(Swimmer, SameSeedSameTrajectory) {
  testing::ExpectDeterministic("Swimmer-v4");
  testing::ExpectDeterministic("Swimmer-v5");
}

TEST(Swimmer, BadActionsAreRejectedAndLeaveTheStateUntouched) {
  testing::ExpectBadActionsLeaveStateUntouched("Swimmer-v4");
  testing::ExpectBadActionsLeaveStateUntouched("Swimmer-v5");
}

TEST(Swimmer, UnknownOrMistypedOptionsAreRejectedNamingThem) {
  testing::ExpectUnknownOptionRejected("Swimmer-v4", "ctrl_cost", "forward_reward_weight", 1e-4);
  EXPECT_THROW(Make("Swimmer-v4", {{"healthy_reward", 1.0}}), InvalidArgument);
  EXPECT_THROW(Make("Swimmer-v4", {{"exclude_current_positions_from_observation", 1.0}}),
               InvalidArgument);
  EXPECT_THROW(Make("Swimmer-v4", {{"reset_noise_scale", -0.1}}), InvalidArgument);
  EXPECT_THROW(Make("Swimmer-v4", {{"xml_file", std::string("swimmer.xml")}}), InvalidArgument);
  EXPECT_THROW(Make("Swimmer-v4", {{"frame_skip", 4.0}}), InvalidArgument);
  EXPECT_NO_THROW(Make("Swimmer-v5", {{"xml_file", std::string("swimmer.xml")}}));
}

}  // namespace
}  // namespace mnemo::envs
