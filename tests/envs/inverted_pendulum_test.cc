// InvertedPendulum-v4/v5 against specs/gymnasium-envs.md §8 (semantics), §13.7 (compiled model),
// §18 (rollout).
#include "envs/mujoco/inverted_pendulum.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "core/errors.h"
#include "tests/envs/env_testing.h"

namespace mnemo::envs {
namespace {

using testing::AsMujoco;

InvertedPendulum& InvertedPendulumAsPendulum(Env& env) {
  return dynamic_cast<InvertedPendulum&>(env.Unwrapped());
}

TEST(InvertedPendulum, CompiledModelMatchesTheSpec) {
  auto env = MakeUnlimited("InvertedPendulum-v4");
  const mjModel* m = AsMujoco(*env).model();
  EXPECT_EQ(m->nq, 2);
  EXPECT_EQ(m->nv, 2);
  EXPECT_EQ(m->nu, 1);
  EXPECT_EQ(m->nbody, 3);
  EXPECT_EQ(m->njnt, 2);
  EXPECT_EQ(m->ngeom, 3);
  EXPECT_EQ(m->nsite, 0);
  EXPECT_EQ(m->nstack, 3000);
  EXPECT_EQ(m->opt.timestep, 0.02);
  EXPECT_EQ(m->opt.integrator, mjINT_RK4);
  EXPECT_EQ(m->opt.gravity[0], 0.0);
  EXPECT_EQ(m->opt.gravity[2], -9.81);
  EXPECT_EQ(m->opt.solver, mjSOL_NEWTON);
  EXPECT_EQ(m->opt.iterations, 100);
  // §13.7 bodies: world, cart, pole (mass and inertia to 6 significant digits).
  const double mass[] = {0, 10.472, 5.01859};
  const double inertia[][3] = {
      {0, 0, 0}, {0.126711, 0.126711, 0.0481711}, {0.18875, 0.18875, 0.0059065}};
  double total = 0;
  for (int b = 0; b < 3; ++b) {
    EXPECT_NEAR(m->body_mass[b], mass[b], 5e-6 * mass[b]) << "body " << b;
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(m->body_inertia[3 * b + k], inertia[b][k], 5e-6 * inertia[b][k]) << b;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(m->body_pos[3 * b + k], 0.0) << b;
    total += m->body_mass[b];
  }
  EXPECT_NEAR(total, 15.4906, 5e-5);
  // The pole's axis ends at x = 0.001: its COM is 0.0005 off the hinge axis.
  EXPECT_NEAR(m->body_ipos[3 * 2], 0.0005, 1e-12);
  EXPECT_NEAR(m->body_ipos[3 * 2 + 2], 0.3, 1e-12);
  EXPECT_NEAR(m->geom_size[3 * 2], 0.049, 1e-12);
  EXPECT_NEAR(m->geom_size[3 * 2 + 1], 0.3, 1e-6);   // half of √(0.6² + 0.001²)
  EXPECT_NEAR(m->geom_size[3 * 1 + 1], 0.1, 1e-12);  // cart
  EXPECT_NEAR(m->geom_size[3 * 0 + 1], 1.0, 1e-12);  // rail
  for (int g = 0; g < 3; ++g) {
    EXPECT_EQ(m->geom_contype[g], 0) << g;  // no contacts
    EXPECT_EQ(m->geom_conaffinity[g], 1) << g;
    EXPECT_EQ(m->geom_friction[3 * g + 1], 0.1) << g;
  }
  EXPECT_EQ(m->jnt_type[0], mjJNT_SLIDE);
  EXPECT_EQ(m->jnt_axis[0], 1.0);
  EXPECT_EQ(m->jnt_type[1], mjJNT_HINGE);
  EXPECT_EQ(m->jnt_axis[3 + 1], 1.0);
  for (int j = 0; j < 2; ++j) {
    EXPECT_EQ(m->jnt_limited[j], 1) << j;
    EXPECT_EQ(m->dof_damping[j], 1.0) << j;
    EXPECT_EQ(m->dof_armature[j], 0.0) << j;
    EXPECT_EQ(m->jnt_margin[j], 0.0) << j;
    EXPECT_EQ(m->qpos0[j], 0.0) << j;
  }
  EXPECT_EQ(m->jnt_range[0], -1.0);
  EXPECT_EQ(m->jnt_range[1], 1.0);
  EXPECT_NEAR(m->jnt_range[2], -std::numbers::pi / 2, 1e-15);  // ±90°
  EXPECT_NEAR(m->jnt_range[3], std::numbers::pi / 2, 1e-15);
  EXPECT_EQ(m->actuator_trnid[0], 0);
  EXPECT_EQ(m->actuator_gear[0], 100.0);
  EXPECT_EQ(m->actuator_ctrllimited[0], 1);
  EXPECT_EQ(m->actuator_ctrlrange[0], -3.0);
  EXPECT_EQ(m->actuator_ctrlrange[1], 3.0);
}

// §18 with the v5 reset_noise_scale = 0 (warm-started Newton, as Gymnasium; no constraint is ever
// active here, so the solver plays no part).
TEST(InvertedPendulum, ZeroActionRolloutMatchesTheSpecReference) {
  testing::ExpectReferenceRollout({"InvertedPendulum-v5",
                                   {{"reset_noise_scale", 0.0}},
                                   {-0.003419, 0.035623},
                                   {-0.016216, 0.169233},
                                   0.0,
                                   0.5,  // printed "0"
                                   0});
}

// v4 has no noise option: set qpos0 / qvel = 0 by hand; the run is bit-identical to v5's.
TEST(InvertedPendulum, V4AndV5HaveTheSameDynamics) {
  auto v4 = MakeUnlimited("InvertedPendulum-v4");
  auto v5 = MakeUnlimited("InvertedPendulum-v5", {{"reset_noise_scale", 0.0}});
  MujocoEnv &m4 = AsMujoco(*v4), &m5 = AsMujoco(*v5);
  v4->Reset(0);
  EXPECT_NE(m4.qpos(), m4.init_qpos());  // v4 always draws noise
  m4.SetState(m4.init_qpos(), m4.init_qvel());
  EXPECT_EQ(v5->Reset(0), m4.Observation());
  for (int t = 0; t < 20; ++t) {
    const Eigen::VectorXd a = Eigen::VectorXd::Constant(1, 0.1 * (t % 5) - 0.2);
    ASSERT_EQ(v4->Step(a).observation, v5->Step(a).observation) << t;
  }
  EXPECT_EQ(m4.StateVector(), m5.StateVector());
  EXPECT_EQ(testing::SumCfrcExtSquared(m4), 0.0);
}

TEST(InvertedPendulum, SpacesTimingAndRegistration) {
  for (const char* id : {"InvertedPendulum-v4", "InvertedPendulum-v5"}) {
    testing::ExpectMujocoSpaces(id, {4, 1, -3.0, 3.0, 0.04});
    testing::ExpectRegistered(id, 1000, 950.0, "mujoco");
  }
}

TEST(InvertedPendulum, ObservationIsQposThenQvel) {
  auto env = MakeUnlimited("InvertedPendulum-v4");
  InvertedPendulum& p = InvertedPendulumAsPendulum(*env);
  env->Reset(1);
  p.SetState(Eigen::Vector2d(0.3, -0.15), Eigen::Vector2d(-2.0, 25.0));  // qvel is not clipped
  EXPECT_EQ(p.Observation(), Eigen::Vector4d(0.3, -0.15, -2.0, 25.0));
}

TEST(InvertedPendulum, TerminatesStrictlyBeyondPointTwoRadiansOrOnNonFiniteObservations) {
  const auto obs = [](double angle) { return Eigen::Vector4d(0.0, angle, 0.0, 0.0); };
  EXPECT_FALSE(InvertedPendulum::Terminates(obs(0.0)));
  EXPECT_FALSE(InvertedPendulum::Terminates(obs(0.2)));  // |angle| > 0.2 strictly
  EXPECT_FALSE(InvertedPendulum::Terminates(obs(-0.2)));
  EXPECT_TRUE(InvertedPendulum::Terminates(obs(std::nextafter(0.2, 1.0))));
  EXPECT_TRUE(InvertedPendulum::Terminates(obs(std::nextafter(-0.2, -1.0))));
  Eigen::Vector4d far_cart(0.99, 0.0, 1e3, -1e3);  // only the angle and finiteness count
  EXPECT_FALSE(InvertedPendulum::Terminates(far_cart));
  for (int i = 0; i < 4; ++i) {
    for (const double bad : {std::nan(""), std::numeric_limits<double>::infinity()}) {
      Eigen::Vector4d o = obs(0.0);
      o(i) = bad;
      EXPECT_TRUE(InvertedPendulum::Terminates(o)) << i;
    }
  }
}

// Without noise the pole falls by itself (its COM is off-axis); the episode ends on the first
// post-step observation with |angle| > 0.2. v4 pays +1 on that step, v5 pays 0.
TEST(InvertedPendulum, FallingPoleTerminatesAndV5PaysNothingOnTheTerminalStep) {
  for (const int version : {4, 5}) {
    InvertedPendulumOptions options;
    options.version = version;
    options.reset_noise_scale = 0.0;
    InvertedPendulum env(options);
    env.Reset(0);
    double previous_angle = 0.0;
    int steps = 0;
    for (; steps < 200; ++steps) {
      const StepResult r = env.Step(Eigen::VectorXd::Zero(1));
      EXPECT_EQ(r.terminated, InvertedPendulum::Terminates(r.observation));
      EXPECT_EQ(r.info.at("reward_survive"), r.reward);
      if (r.terminated) {
        EXPECT_GT(std::abs(r.observation(1)), 0.2);
        EXPECT_LE(std::abs(previous_angle), 0.2);
        EXPECT_EQ(r.reward, version == 4 ? 1.0 : 0.0) << version;
        break;
      }
      EXPECT_EQ(r.reward, 1.0);
      previous_angle = r.observation(1);
    }
    EXPECT_LT(steps, 200) << "the unactuated pole should fall";
    EXPECT_GT(previous_angle, 0.0) << "it falls towards +x, where its COM lies";
  }
}

TEST(InvertedPendulum, RewardTermsAddUp) {
  testing::ExpectRewardTermsAddUp("InvertedPendulum-v4", {"reward_survive"});
  testing::ExpectRewardTermsAddUp("InvertedPendulum-v5", {"reward_survive"});
}

TEST(InvertedPendulum, ResetNoiseIsUniformWithTheGivenScale) {
  testing::ExpectResetNoise("InvertedPendulum-v4", {}, 0.01, testing::Noise::kUniform, 0.01);
  testing::ExpectResetNoise("InvertedPendulum-v5", {{"reset_noise_scale", 0.05}}, 0.05,
                            testing::Noise::kUniform, 0.05);
}

TEST(InvertedPendulum, SameSeedSameTrajectory) {
  testing::ExpectDeterministic("InvertedPendulum-v4");
  testing::ExpectDeterministic("InvertedPendulum-v5");
}

TEST(InvertedPendulum, BadActionsAreRejectedAndLeaveTheStateUntouched) {
  testing::ExpectBadActionsLeaveStateUntouched("InvertedPendulum-v4");
  testing::ExpectBadActionsLeaveStateUntouched("InvertedPendulum-v5");
}

TEST(InvertedPendulum, UnknownOrMistypedOptionsAreRejectedNamingThem) {
  for (const char* v5_only : {"reset_noise_scale", "frame_skip"})
    testing::ExpectOptionRejected("InvertedPendulum-v4", {{v5_only, 1.0}}, v5_only);
  testing::ExpectUnknownOptionRejected("InvertedPendulum-v5", "noise_scale", "reset_noise_scale",
                                       0.1);
  EXPECT_THROW(Make("InvertedPendulum-v5", {{"reset_noise_scale", -0.1}}), InvalidArgument);
  EXPECT_THROW(Make("InvertedPendulum-v5", {{"reset_noise_scale", std::string("a")}}),
               InvalidArgument);
  EXPECT_THROW(Make("InvertedPendulum-v5", {{"xml_file", std::string("no_such_pendulum.xml")}}),
               InvalidArgument);
}

TEST(InvertedPendulum, TimeLimitTruncates) {
  // Zero actions: the pole needs ~1 s to pass 0.2 rad, so it does not terminate first.
  testing::ExpectTruncatesAt("InvertedPendulum-v4", 10, {{"max_episode_steps", 10.0}});
}

}  // namespace
}  // namespace mnemo::envs
