// Hopper-v4 against specs/gymnasium-envs.md §2 (semantics), §13.1 (compiled model), §18 (rollout).
#include "envs/mujoco/hopper.h"

#include <gtest/gtest.h>

#include <limits>

#include "core/errors.h"
#include "tests/envs/env_testing.h"

namespace mnemo::envs {
namespace {

using testing::AsMujoco;

TEST(Hopper, CompiledModelMatchesTheSpec) {
  auto env = MakeUnlimited("Hopper-v4");
  const mjModel* m = AsMujoco(*env).model();
  EXPECT_EQ(m->nq, 6);
  EXPECT_EQ(m->nv, 6);
  EXPECT_EQ(m->nu, 3);
  EXPECT_EQ(m->nbody, 5);
  EXPECT_EQ(m->ngeom, 5);
  EXPECT_EQ(m->opt.timestep, 0.002);
  EXPECT_EQ(m->opt.integrator, mjINT_RK4);
  // §13.1 body masses and inertias (6 significant digits).
  const double mass[] = {0, 3.66519, 4.05789, 2.78136, 5.31557};
  const double inertia_x[] = {0, 0.0692459, 0.0932988, 0.0723025, 0.103523};
  const double inertia_z[] = {0, 0.00445059, 0.00494146, 0.00218219, 0.00924231};
  for (int b = 0; b < 5; ++b) {
    EXPECT_NEAR(m->body_mass[b], mass[b], 5e-6 * (1 + mass[b])) << "body " << b;
    EXPECT_NEAR(m->body_inertia[3 * b], inertia_x[b], 5e-6 * inertia_x[b] + 1e-12) << b;
    EXPECT_NEAR(m->body_inertia[3 * b + 2], inertia_z[b], 5e-6 * inertia_z[b] + 1e-12) << b;
  }
  double total = 0;
  for (int b = 0; b < m->nbody; ++b) total += m->body_mass[b];
  EXPECT_NEAR(total, 15.82, 5e-3);
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(m->actuator_gear[6 * a], 200.0);
    EXPECT_EQ(m->actuator_ctrlrange[2 * a], -1.0);
    EXPECT_EQ(m->actuator_ctrlrange[2 * a + 1], 1.0);
  }
  EXPECT_NEAR(m->jnt_range[2 * 3], -2.61799, 5e-6);      // thigh_joint −150°
  EXPECT_NEAR(m->jnt_range[2 * 5 + 1], 0.785398, 5e-7);  // foot_joint +45°
  EXPECT_EQ(m->qpos0[1], 1.25);
  EXPECT_EQ(m->geom_friction[3 * 4], 2.0);  // foot
  EXPECT_EQ(m->dof_armature[3], 1.0);
  EXPECT_EQ(m->dof_armature[0], 0.0);
}

// The spec's rollout is the converged constraint solution: MuJoCo 2.2.2's Newton solver run cold
// reproduces it to every printed digit, and so does PGS at tolerance 0 with 5000 iterations; warm
// started (MuJoCo's default, and Gymnasium's), Newton stops short on the foot's first contacts
// (t ≈ 0.09 s) and the trajectory differs from it in the 5th decimal. Walker2d, the same body
// plan with other contact parameters, matches either way.
TEST(Hopper, ZeroActionRolloutMatchesTheSpecReference) {
  testing::ReferenceRollout ref{"Hopper-v4",
                                {{"reset_noise_scale", 0.0}},
                                {-0.001607, 1.201455, -0.001698, -0.000224, -0.001304, 0.009674},
                                {-0.012519, 0.132801, -0.048792, -0.011931, -0.068746, 0.022863},
                                21127.4,
                                0.05,
                                2};
  ref.cold_solver = true;
  testing::ExpectReferenceRollout(ref);
}

TEST(Hopper, WarmStartedRolloutStaysNearTheConvergedOne) {
  const auto run = [](bool cold) {
    auto env = MakeUnlimited("Hopper-v4", {{"reset_noise_scale", 0.0}});
    MujocoEnv& m = testing::AsMujoco(*env);
    if (cold) m.MutableModel()->opt.disableflags |= mjDSBL_WARMSTART;
    env->Reset(0);
    for (int t = 0; t < 20; ++t) env->Step(Eigen::VectorXd::Zero(3));
    return m.StateVector();
  };
  const Eigen::VectorXd warm = run(false), cold = run(true);
  EXPECT_NE(warm, cold);  // the two solver paths do differ
  EXPECT_LT((warm - cold).cwiseAbs().maxCoeff(), 1e-4);
}

TEST(Hopper, SpacesAndTiming) {
  testing::ExpectMujocoSpaces("Hopper-v4", {11, 3, -1.0, 1.0, 0.008});
  auto with_x = Make("Hopper-v4", {{"exclude_current_positions_from_observation", false}});
  EXPECT_EQ(with_x->Reset(0).size(), 12);
}

TEST(Hopper, ObservationIsQposWithoutXThenClippedQvel) {
  auto env = MakeUnlimited("Hopper-v4");
  Hopper& h = dynamic_cast<Hopper&>(env->Unwrapped());
  env->Reset(1);
  Eigen::VectorXd q = h.qpos(), v(6);
  v << 20, -30, 1, 2, -3, 9.5;
  h.SetState(q, v);
  const Eigen::VectorXd obs = h.Observation();
  EXPECT_EQ(obs.head(5), q.tail(5));
  Eigen::VectorXd clipped(6);
  clipped << 10, -10, 1, 2, -3, 9.5;
  EXPECT_EQ(obs.tail(6), clipped);
}

TEST(Hopper, RewardTermsAddUpAndSurviveIsPaidOnTheTerminalStep) {
  testing::ExpectRewardTermsAddUp("Hopper-v4", {"reward_forward", "reward_survive", "reward_ctrl"});
  auto env = MakeUnlimited("Hopper-v4");
  env->Reset(2);
  Rng rng(1);
  for (int t = 0; t < 2000; ++t) {
    const Eigen::VectorXd a = testing::RandomAction(rng, 3);
    const StepResult r = env->Step(a);
    EXPECT_EQ(r.info.at("reward_survive"), 1.0);  // v4: +1 also on the terminating step
    EXPECT_NEAR(r.info.at("reward_ctrl"), -1e-3 * a.squaredNorm(), 1e-15);
    if (r.terminated) return;
  }
  FAIL() << "a random policy should make the hopper fall within 2000 steps";
}

TEST(Hopper, V5PaysNoSurviveRewardOnTheTerminalStep) {
  auto env = MakeUnlimited("Hopper-v5");
  env->Reset(2);
  Rng rng(1);
  for (int t = 0; t < 2000; ++t) {
    const StepResult r = env->Step(testing::RandomAction(rng, 3));
    EXPECT_EQ(r.info.at("reward_survive"), r.terminated ? 0.0 : 1.0);
    if (r.terminated) return;
  }
  FAIL() << "no termination";
}

TEST(Hopper, HealthyRangesAreStrict) {
  auto env = MakeUnlimited("Hopper-v4", {{"reset_noise_scale", 0.0}});
  Hopper& h = dynamic_cast<Hopper&>(env->Unwrapped());
  env->Reset(0);
  const auto healthy_with = testing::HealthyWith(h);
  EXPECT_TRUE(healthy_with(0, 0.0));
  EXPECT_FALSE(healthy_with(1, 0.7));  // z > 0.7 strictly
  EXPECT_TRUE(healthy_with(1, std::nextafter(0.7, 1.0)));
  EXPECT_FALSE(healthy_with(2, 0.2));  // |angle| < 0.2 strictly
  EXPECT_FALSE(healthy_with(2, -0.2));
  EXPECT_TRUE(healthy_with(2, std::nextafter(0.2, 0.0)));
  EXPECT_FALSE(healthy_with(3, 100.0));  // state_vector()[2:] in (−100, 100)
  EXPECT_TRUE(healthy_with(3, std::nextafter(100.0, 0.0)));
  EXPECT_FALSE(healthy_with(6 + 5, -100.0));  // qvel, unclipped
  EXPECT_TRUE(healthy_with(0, 1e6));          // x (state_vector()[0]) is not tested
  EXPECT_TRUE(healthy_with(6 + 0, 99.0));     // qvel[0] is tested but is inside
}

TEST(Hopper, TerminationFollowsHealthAndCanBeSwitchedOff) {
  for (const bool terminate : {true, false}) {
    auto env = MakeUnlimited("Hopper-v4", {{"terminate_when_unhealthy", terminate}});
    Hopper& h = dynamic_cast<Hopper&>(env->Unwrapped());
    env->Reset(0);
    Eigen::VectorXd q = h.qpos();
    q(2) = 0.5;  // torso pitched beyond the healthy angle
    h.SetState(q, h.qvel());
    const StepResult r = env->Step(Eigen::VectorXd::Zero(3));
    EXPECT_EQ(r.terminated, terminate);
    EXPECT_EQ(r.info.at("reward_survive"), terminate ? 1.0 : 0.0);
  }
}

TEST(Hopper, ResetNoiseIsUniformWithTheGivenScale) {
  testing::ExpectResetNoise("Hopper-v4", {}, 5e-3, testing::Noise::kUniform, 5e-3);
}

TEST(Hopper, SameSeedSameTrajectory) {
  testing::ExpectDeterministic("Hopper-v4");
}

TEST(Hopper, BadActionsAreRejectedAndLeaveTheStateUntouched) {
  testing::ExpectBadActionsLeaveStateUntouched("Hopper-v4");
}

TEST(Hopper, UnknownOrMistypedOptionsAreRejectedNamingThem) {
  testing::ExpectUnknownOptionRejected("Hopper-v4", "ctrl_cost", "ctrl_cost_weight", 0.1);
  EXPECT_THROW(Make("Hopper-v4", {{"terminate_when_unhealthy", 1.0}}), InvalidArgument);
  EXPECT_THROW(Make("Hopper-v4", {{"reset_noise_scale", -1.0}}), InvalidArgument);
  EXPECT_THROW(Make("Hopper-v4", {{"xml_file", std::string("hopper.xml")}}), InvalidArgument);
}

TEST(Hopper, MissingOrBrokenXmlIsReportedWithTheFileAndMujocosMessage) {
  testing::ExpectOptionRejected("Hopper-v5", {{"xml_file", std::string("no_such_model.xml")}},
                                "no_such_model.xml");
  const std::string broken = ::testing::TempDir() + "broken_hopper.xml";
  FILE* f = std::fopen(broken.c_str(), "w");
  std::fputs("<mujoco><worldbody><body><geom type='capsule' size='0.1'/></body>", f);
  std::fclose(f);
  try {
    Make("Hopper-v5", {{"xml_file", broken}});
    FAIL();
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("broken_hopper.xml"), std::string::npos) << what;
    EXPECT_NE(what.find("MuJoCo"), std::string::npos) << what;
  }
}

TEST(Hopper, TimeLimitTruncatesAtOneThousandSteps) {
  testing::ExpectTruncatesAt("Hopper-v4", 1000, {{"terminate_when_unhealthy", false}});
}

}  // namespace
}  // namespace mnemo::envs
