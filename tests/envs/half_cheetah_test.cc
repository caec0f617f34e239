// HalfCheetah-v4 / -v5 against specs/gymnasium-envs.md §4 (semantics), §13.3 (compiled model) and
// §18 (rollout).
#include "envs/mujoco/half_cheetah.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/errors.h"
#include "tests/envs/env_testing.h"

namespace mnemo::envs {
namespace {

using testing::AsMujoco;
using testing::RandomAction;

TEST(HalfCheetah, CompiledModelMatchesTheSpec) {
  auto env = MakeUnlimited("HalfCheetah-v4");
  const mjModel* m = AsMujoco(*env).model();
  EXPECT_EQ(m->nq, 9);
  EXPECT_EQ(m->nv, 9);
  EXPECT_EQ(m->nu, 6);
  EXPECT_EQ(m->nbody, 8);
  EXPECT_EQ(m->njnt, 9);
  EXPECT_EQ(m->ngeom, 9);
  EXPECT_EQ(m->opt.timestep, 0.01);
  EXPECT_EQ(m->opt.integrator, mjINT_EULER);
  EXPECT_EQ(m->opt.solver, mjSOL_NEWTON);
  EXPECT_EQ(m->opt.gravity[2], -9.81);
  // §13.3 body masses (settotalmass 14), principal inertias and COM offsets, 6 significant digits.
  const double mass[] = {0, 6.25021, 1.54351, 1.58745, 1.0954, 1.43807, 1.20084, 0.884519};
  const double inertia[][3] = {{0, 0, 0},
                               {0.897118, 0.885655, 0.0179609},
                               {0.0168443, 0.0168443, 0.00157602},
                               {0.0182674, 0.0182674, 0.0016225},
                               {0.00635242, 0.00635242, 0.00110191},
                               {0.0137396, 0.0137396, 0.00146447},
                               {0.00822211, 0.00822211, 0.00121347},
                               {0.00352911, 0.00352911, 0.000878804}};
  const double com[][2] = {{0, 0},         {0.1524, 0.0254}, {0.1, -0.13},   {-0.14, -0.07},
                           {0.03, -0.097}, {-0.07, -0.12},   {0.065, -0.09}, {0.045, -0.07}};
  double total = 0;
  for (int b = 0; b < 8; ++b) {
    total += m->body_mass[b];
    EXPECT_NEAR(m->body_mass[b], mass[b], 5e-6 * (1 + mass[b])) << "body " << b;
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(m->body_inertia[3 * b + k], inertia[b][k], 5e-6 * inertia[b][k] + 1e-12) << b;
    EXPECT_NEAR(m->body_ipos[3 * b], com[b][0], 5e-5) << b;  // printed to 4 decimals
    EXPECT_NEAR(m->body_ipos[3 * b + 2], com[b][1], 5e-5) << b;
  }
  EXPECT_NEAR(total, 14.0, 1e-12);  // settotalmass
  EXPECT_EQ(m->body_pos[3 * 1 + 2], 0.7);
  EXPECT_EQ(m->qpos0[1], 0.0);  // rootz has no ref: 0 at qpos0
  const double gear[] = {120, 90, 60, 120, 60, 30};
  for (int a = 0; a < 6; ++a) {
    EXPECT_EQ(m->actuator_gear[6 * a], gear[a]) << a;
    EXPECT_EQ(m->actuator_ctrlrange[2 * a], -1.0);
    EXPECT_EQ(m->actuator_ctrlrange[2 * a + 1], 1.0);
    EXPECT_EQ(m->actuator_ctrllimited[a], 1);
    EXPECT_EQ(m->actuator_trnid[2 * a], 3 + a);  // bthigh, bshin, bfoot, fthigh, fshin, ffoot
  }
  // Joints: radians as written; sprung hinges (stiffness about qpos0 = 0).
  const double lo[] = {-0.52, -0.785, -0.4, -1, -1.2, -0.5};
  const double hi[] = {1.05, 0.785, 0.785, 0.7, 0.87, 0.5};
  const double damping[] = {6, 4.5, 3, 4.5, 3, 1.5};
  const double stiffness[] = {240, 180, 120, 180, 120, 60};
  for (int j = 0; j < 3; ++j) {
    EXPECT_EQ(m->jnt_limited[j], 0) << j;
    EXPECT_EQ(m->jnt_stiffness[j], 0.0) << j;
    EXPECT_EQ(m->dof_damping[j], 0.0) << j;
    EXPECT_EQ(m->dof_armature[j], 0.0) << j;
  }
  for (int j = 3; j < 9; ++j) {
    EXPECT_EQ(m->jnt_limited[j], 1) << j;
    EXPECT_EQ(m->jnt_range[2 * j], lo[j - 3]) << j;
    EXPECT_EQ(m->jnt_range[2 * j + 1], hi[j - 3]) << j;
    EXPECT_EQ(m->dof_damping[j], damping[j - 3]) << j;
    EXPECT_EQ(m->jnt_stiffness[j], stiffness[j - 3]) << j;
    EXPECT_EQ(m->dof_armature[j], 0.1) << j;
    EXPECT_EQ(m->qpos_spring[j], 0.0) << j;
    EXPECT_EQ(m->jnt_axis[3 * j + 1], 1.0) << j;
    EXPECT_EQ(m->jnt_solref[2 * j], 0.02) << j;  // solreflimit
    EXPECT_EQ(m->jnt_solimp[5 * j], 0.0) << j;   // solimplimit (0, 0.8, 0.03)
    EXPECT_EQ(m->jnt_solimp[5 * j + 1], 0.8) << j;
    EXPECT_EQ(m->jnt_solimp[5 * j + 2], 0.03) << j;
  }
  // Geoms: friction 0.4, solimp (0, 0.8, 0.01) everywhere; the floor alone has conaffinity 1.
  EXPECT_EQ(m->geom_type[0], mjGEOM_PLANE);
  EXPECT_EQ(m->geom_conaffinity[0], 1);
  for (int g = 0; g < 9; ++g) {
    EXPECT_EQ(m->geom_friction[3 * g], 0.4) << g;
    EXPECT_EQ(m->geom_friction[3 * g + 1], 0.1) << g;
    EXPECT_EQ(m->geom_condim[g], 3) << g;
    EXPECT_EQ(m->geom_contype[g], 1) << g;
    EXPECT_EQ(m->geom_solimp[5 * g], 0.0) << g;
    EXPECT_EQ(m->geom_solimp[5 * g + 1], 0.8) << g;
    EXPECT_EQ(m->geom_solimp[5 * g + 2], 0.01) << g;
    if (g > 0) {
      EXPECT_EQ(m->geom_type[g], mjGEOM_CAPSULE) << g;
      EXPECT_EQ(m->geom_conaffinity[g], 0) << g;
      EXPECT_EQ(m->geom_size[3 * g], 0.046) << g;
    }
  }
  const double half_length[] = {0.5, 0.15, 0.145, 0.15, 0.094, 0.133, 0.106, 0.07};
  for (int g = 1; g < 9; ++g) EXPECT_NEAR(m->geom_size[3 * g + 1], half_length[g - 1], 1e-12) << g;
  // The head is tilted 0.87 rad about y: quat (cos 0.435, 0, sin 0.435, 0).
  EXPECT_NEAR(m->geom_quat[4 * 2], std::cos(0.435), 1e-12);
  EXPECT_NEAR(m->geom_quat[4 * 2 + 2], std::sin(0.435), 1e-12);
}

// MuJoCo 2.2.2 (Euler, warm-started Newton as in Gymnasium) reproduces every printed digit.
TEST(HalfCheetah, ZeroActionRolloutMatchesTheSpecReference) {
  testing::ExpectReferenceRollout({"HalfCheetah-v4",
                                   {{"reset_noise_scale", 0.0}},
                                   {-0.013837, -0.127587, 0.050715, 0.020892, 0.057551, -0.026852,
                                    -0.045887, -0.129027, -0.121098},
                                   {-0.015169, -0.008752, 0.006634, 0.009489, 0.012786, -0.003951,
                                    -0.056612, -0.021235, -0.003609},
                                   13051.2,
                                   0.05,
                                   2});
}

TEST(HalfCheetah, SpacesTimingAndRegistration) {
  for (const char* id : {"HalfCheetah-v4", "HalfCheetah-v5"}) {
    testing::ExpectMujocoSpaces(id, {17, 6, -1.0, 1.0, 0.05});
    EXPECT_EQ(AsMujoco(*Make(id)).frame_skip(), 5);
    testing::ExpectRegistered(id, 1000, 4800.0, "mujoco");
  }
  auto with_x = Make("HalfCheetah-v4", {{"exclude_current_positions_from_observation", false}});
  EXPECT_EQ(with_x->observation_space().dim(), 18);
  EXPECT_EQ(with_x->Reset(0).size(), 18);
  auto v5 = Make("HalfCheetah-v5", {{"frame_skip", 1.0}});
  EXPECT_DOUBLE_EQ(v5->dt(), 0.01);
}

TEST(HalfCheetah, ObservationIsQposWithoutXThenUnclippedQvel) {
  for (const bool exclude : {true, false}) {
    auto env =
        MakeUnlimited("HalfCheetah-v4", {{"exclude_current_positions_from_observation", exclude}});
    HalfCheetah& h = dynamic_cast<HalfCheetah&>(env->Unwrapped());
    env->Reset(1);
    Eigen::VectorXd q = h.qpos(), v(9);
    q(0) = 3.5;
    v << 20, -30, 1, 2, -3, 9.5, 10.5, -10, -100;
    h.SetState(q, v);
    const Eigen::VectorXd obs = h.Observation();
    const int skip = exclude ? 1 : 0;
    ASSERT_EQ(obs.size(), 18 - skip);
    EXPECT_EQ(obs.head(9 - skip), q.tail(9 - skip));
    EXPECT_EQ(obs.tail(9), v);  // no clipping
  }
}

TEST(HalfCheetah, RewardTermsAddUpAndFollowTheirFormulas) {
  testing::ExpectRewardTermsAddUp("HalfCheetah-v4", {"reward_run", "reward_ctrl"});
  testing::ExpectRewardTermsAddUp("HalfCheetah-v5", {"reward_forward", "reward_ctrl"});
  for (const double w_f : {1.0, 2.0}) {
    auto env = MakeUnlimited("HalfCheetah-v4", {{"forward_reward_weight", w_f}});
    HalfCheetah& h = dynamic_cast<HalfCheetah&>(env->Unwrapped());
    env->Reset(4);
    Rng rng(5);
    for (int t = 0; t < 100; ++t) {
      const double x_before = h.qpos()(0);
      const Eigen::VectorXd a = 1.5 * RandomAction(rng, 6);  // beyond the bounds: cost sees it raw
      const StepResult r = env->Step(a);
      const double x_after = h.qpos()(0);
      EXPECT_EQ(r.info.at("x_position"), x_after);
      EXPECT_NEAR(r.info.at("x_velocity"), (x_after - x_before) / 0.05, 1e-10);
      EXPECT_NEAR(r.info.at("reward_run"), w_f * (x_after - x_before) / 0.05, 1e-10);
      EXPECT_NEAR(r.info.at("reward_ctrl"), -0.1 * a.squaredNorm(), 1e-14);  // default weight 0.1
      EXPECT_EQ(r.info.count("reward_forward"), 0u);
      EXPECT_EQ(r.info.count("reward_survive"), 0u);  // no healthy reward
    }
  }
  auto v5 = MakeUnlimited("HalfCheetah-v5", {{"ctrl_cost_weight", 0.5}});
  v5->Reset(0);
  const StepResult r = v5->Step(Eigen::VectorXd::Constant(6, 0.5));
  EXPECT_NEAR(r.info.at("reward_ctrl"), -0.5 * 6 * 0.25, 1e-15);
  EXPECT_EQ(r.info.count("reward_run"), 0u);  // v5 renamed it reward_forward
}

TEST(HalfCheetah, V5HasTheSameDynamicsObservationAndReward) {
  testing::ExpectV5StepsLikeV4("HalfCheetah-v4", "HalfCheetah-v5",
                               {{"reward_run", "reward_forward"}});
}

TEST(HalfCheetah, NeverTerminatesOnlyTheTimeLimitEndsAnEpisode) {
  auto env = Make("HalfCheetah-v4");
  HalfCheetah& h = dynamic_cast<HalfCheetah&>(env->Unwrapped());
  env->Reset(3);
  // Flipped on its back, thrown upwards, spinning: still no termination.
  Eigen::VectorXd q = h.qpos(), v = h.qvel();
  q(2) = std::numbers::pi;
  q(1) = 5.0;
  v(2) = 50.0;
  h.SetState(q, v);
  Rng rng(6);
  testing::ExpectTruncatesAt(*env, 1000, [&](int) { return RandomAction(rng, 6); });
}

// qpos = qpos0 + U(−0.1, 0.1), qvel = 0.1 · N(0, 1) (§4): bounded uniform positions, unbounded
// normal velocities with variance 0.01 and kurtosis 3 (a uniform's is 1.8).
TEST(HalfCheetah, ResetNoiseIsUniformInQposAndNormalInQvel) {
  testing::ExpectResetNoise("HalfCheetah-v4", {}, 0.1, testing::Noise::kNormal, 0.1, 6000);
  auto scaled = MakeUnlimited("HalfCheetah-v4", {{"reset_noise_scale", 0.0}});
  scaled->Reset(1);
  EXPECT_EQ(AsMujoco(*scaled).qpos(), AsMujoco(*scaled).init_qpos());
  EXPECT_EQ(AsMujoco(*scaled).qvel(), Eigen::VectorXd::Zero(9));
}

TEST(HalfCheetah, SameSeedSameTrajectory) {
  testing::ExpectDeterministic("HalfCheetah-v4");
  testing::ExpectDeterministic("HalfCheetah-v5");
}

TEST(HalfCheetah, BadActionsAreRejectedAndLeaveTheStateUntouched) {
  testing::ExpectBadActionsLeaveStateUntouched("HalfCheetah-v4");
  testing::ExpectBadActionsLeaveStateUntouched("HalfCheetah-v5");
}

TEST(HalfCheetah, UnknownOrMistypedOptionsAreRejectedNamingThem) {
  // HalfCheetah has no healthy reward.
  testing::ExpectUnknownOptionRejected("HalfCheetah-v4", "healthy_reward", "ctrl_cost_weight");
  EXPECT_THROW(Make("HalfCheetah-v4", {{"terminate_when_unhealthy", false}}), InvalidArgument);
  EXPECT_THROW(Make("HalfCheetah-v4", {{"ctrl_cost_weight", std::string("0.1")}}), InvalidArgument);
  EXPECT_THROW(Make("HalfCheetah-v4", {{"reset_noise_scale", -0.1}}), InvalidArgument);
  EXPECT_THROW(Make("HalfCheetah-v4", {{"xml_file", std::string("half_cheetah.xml")}}),
               InvalidArgument);
  EXPECT_THROW(Make("HalfCheetah-v4", {{"frame_skip", 5.0}}), InvalidArgument);
  EXPECT_NO_THROW(Make("HalfCheetah-v5", {{"xml_file", std::string("half_cheetah.xml")}}));
  EXPECT_THROW(Make("HalfCheetah-v5", {{"xml_file", std::string("no_such_cheetah.xml")}}),
               InvalidArgument);
}

}  // namespace
}  // namespace mnemo::envs
