// Pendulum-v1 against specs/gymnasium-envs.md §16.1 and §17.3.1.
#include "envs/classic/pendulum.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/errors.h"
#include "envs/registry.h"
#include "tests/envs/classic_testing.h"
#include "tests/envs/env_testing.h"

namespace mnemo::envs {
namespace {

constexpr double kPi = std::numbers::pi;

Pendulum& PendulumAsPendulum(Env& env) {
  return dynamic_cast<Pendulum&>(env.Unwrapped());
}

// The spec's equations, written out again: the wrap by floor rather than by fmod.
struct PendulumExpected {
  double reward, theta, theta_dot;
};
PendulumExpected PendulumSpecStep(double th, double thdot, double a, double g = 10.0) {
  const double u = a < -2 ? -2 : (a > 2 ? 2 : a);
  const double wrapped = th + kPi - 2 * kPi * std::floor((th + kPi) / (2 * kPi)) - kPi;
  const double cost = wrapped * wrapped + 0.1 * thdot * thdot + 0.001 * u * u;
  double new_thdot = thdot + (3 * g / 2 * std::sin(th) + 3 * u) * 0.05;
  new_thdot = std::max(-8.0, std::min(8.0, new_thdot));
  return {-cost, th + new_thdot * 0.05, new_thdot};
}

TEST(Pendulum, RegistrySpacesAndTiming) {
  testing::ExpectRegistered("Pendulum-v1", 200, std::nullopt, "classic");
  auto env = Make("Pendulum-v1");
  const Space& obs = env->observation_space();
  EXPECT_EQ(obs.dtype(), DType::kFloat32);
  EXPECT_EQ(obs.low(), Eigen::Vector3d(-1, -1, -8));
  EXPECT_EQ(obs.high(), Eigen::Vector3d(1, 1, 8));
  const Space& act = env->action_space();
  EXPECT_FALSE(act.is_discrete());
  EXPECT_EQ(act.dtype(), DType::kFloat32);
  EXPECT_EQ(act.ToString(), "Box(-2.0, 2.0, (1,), float32)");
  EXPECT_EQ(env->dt(), 0.05);
  EXPECT_EQ(env->id(), "Pendulum-v1");
}

TEST(Pendulum, OneStepMatchesTheSpecEquations) {
  auto env = MakeUnlimited("Pendulum-v1");
  Pendulum& p = PendulumAsPendulum(*env);
  env->Reset(0);
  struct Case {
    double th, thdot, a;
  };
  // Plain; torque clipped (±5 → ±2); speed saturating at ±8; θ beyond ±π (wrapped in the cost
  // only); θ exactly ±π.
  for (const Case c : {Case{0.3, -0.7, 1.2}, Case{-2.0, 0.4, 5.0}, Case{1.0, 7.9, 2.0},
                       Case{-1.0, -7.95, -5.0}, Case{7.0, 3.0, -0.5}, Case{-9.5, -2.0, 0.1},
                       Case{kPi, 0.0, 0.0}, Case{-kPi, 0.5, -1.0}, Case{0.0, 0.0, 0.0}}) {
    p.SetState(c.th, c.thdot);
    const StepResult r = env->Step(Eigen::VectorXd::Constant(1, c.a));
    const PendulumExpected e = PendulumSpecStep(c.th, c.thdot, c.a);
    EXPECT_NEAR(r.reward, e.reward, 1e-12) << c.th << " " << c.thdot << " " << c.a;
    EXPECT_NEAR(p.theta(), e.theta, 1e-14) << c.th;
    EXPECT_NEAR(p.theta_dot(), e.theta_dot, 1e-14) << c.th;
    EXPECT_FALSE(r.terminated);
    EXPECT_FALSE(r.truncated);
  }
}

TEST(Pendulum, CostUsesThePreUpdateStateAndTheClippedTorque) {
  auto env = MakeUnlimited("Pendulum-v1");
  Pendulum& p = PendulumAsPendulum(*env);
  env->Reset(0);
  p.SetState(0.5, 2.0);
  const StepResult r = env->Step(Eigen::VectorXd::Constant(1, 10.0));
  EXPECT_EQ(r.info.at("reward_angle"), -(0.5 * 0.5));
  EXPECT_EQ(r.info.at("reward_speed"), -(0.1 * (2.0 * 2.0)));
  EXPECT_EQ(r.info.at("reward_torque"), -(0.001 * (2.0 * 2.0)));  // u = 10 clipped to 2
  EXPECT_NE(p.theta(), 0.5);                                      // the state did move
  // The same action at −10 and at −2 gives the same step.
  p.SetState(0.5, 2.0);
  const StepResult big = env->Step(Eigen::VectorXd::Constant(1, -10.0));
  const double th_big = p.theta();
  p.SetState(0.5, 2.0);
  const StepResult two = env->Step(Eigen::VectorXd::Constant(1, -2.0));
  EXPECT_EQ(big.reward, two.reward);
  EXPECT_EQ(th_big, p.theta());
}

TEST(Pendulum, RewardTermsAddUp) {
  testing::ExpectRewardTermsAddUp("Pendulum-v1", {"reward_angle", "reward_speed", "reward_torque"});
}

TEST(Pendulum, WrapIsPythonModShiftedByPi) {
  EXPECT_EQ(Pendulum::AngleNormalize(0.0), 0.0);
  EXPECT_EQ(Pendulum::AngleNormalize(kPi), -kPi);   // [−π, π): +π maps to −π
  EXPECT_EQ(Pendulum::AngleNormalize(-kPi), -kPi);  // (−π + π) mod 2π = 0
  EXPECT_NEAR(Pendulum::AngleNormalize(1.5 * kPi), -0.5 * kPi, 1e-15);
  EXPECT_NEAR(Pendulum::AngleNormalize(-1.5 * kPi), 0.5 * kPi, 1e-15);
  EXPECT_NEAR(Pendulum::AngleNormalize(7.0), 7.0 - 2 * kPi, 1e-15);
  EXPECT_NEAR(Pendulum::AngleNormalize(-20.0), -20.0 + 6 * kPi, 1e-14);
  for (double x = -30; x < 30; x += 0.0137) {
    const double w = Pendulum::AngleNormalize(x);
    EXPECT_GE(w, -kPi) << x;
    EXPECT_LT(w, kPi) << x;
    EXPECT_NEAR(std::remainder(x - w, 2 * kPi), 0.0, 1e-13) << x;  // differs by a multiple of 2π
  }
}

TEST(Pendulum, RewardRangeIsMinusSixteenPointTwoSevenToZero) {
  auto env = MakeUnlimited("Pendulum-v1");
  Pendulum& p = PendulumAsPendulum(*env);
  env->Reset(0);
  p.SetState(kPi, 8.0);  // worst case: upside down, full speed, full torque
  const double worst = env->Step(Eigen::VectorXd::Constant(1, 2.0)).reward;
  EXPECT_NEAR(worst, -(kPi * kPi + 6.4 + 0.004), 1e-12);
  EXPECT_NEAR(worst, -16.27, 0.005);
  p.SetState(0.0, 0.0);
  EXPECT_EQ(env->Step(Eigen::VectorXd::Zero(1)).reward, 0.0);  // the best: −0 = 0
  Rng actions(4);
  env->Reset(4);
  for (int t = 0; t < 2000; ++t) {
    const StepResult r = env->Step(Eigen::VectorXd::Constant(1, actions.Uniform(-3, 3)));
    ASSERT_LE(r.reward, 0.0);
    ASSERT_GE(r.reward, worst);
  }
}

TEST(Pendulum, ObservationIsCosSinSpeedInFloat32AndThetaIsNotWrapped) {
  auto env = MakeUnlimited("Pendulum-v1");
  Pendulum& p = PendulumAsPendulum(*env);
  Eigen::VectorXd obs = env->Reset(3);
  ASSERT_FALSE(testing::IsFloat32Valued(Eigen::Vector2d(1.0, 0.1)));  // the check can fail
  EXPECT_TRUE(testing::IsFloat32Valued(obs));
  EXPECT_EQ(obs(0), testing::Float32(std::cos(p.theta())));
  EXPECT_EQ(obs(1), testing::Float32(std::sin(p.theta())));
  EXPECT_EQ(obs(2), testing::Float32(p.theta_dot()));
  // Full torque one way spins the pendulum over the top: θ keeps growing past π.
  double max_theta = p.theta();
  for (int t = 0; t < 200; ++t) {
    obs = env->Step(Eigen::VectorXd::Constant(1, 2.0)).observation;
    ASSERT_TRUE(testing::IsFloat32Valued(obs));
    ASSERT_TRUE(env->observation_space().Contains(obs));
    ASSERT_EQ(obs(2), testing::Float32(p.theta_dot()));
    max_theta = std::max(max_theta, p.theta());
  }
  EXPECT_GT(max_theta, 3 * kPi);
}

TEST(Pendulum, GravityOptionAndItsAbsenceInTheDynamics) {
  auto env = MakeUnlimited("Pendulum-v1", {{"g", 9.81}});
  Pendulum& p = PendulumAsPendulum(*env);
  EXPECT_EQ(p.options().g, 9.81);
  env->Reset(0);
  p.SetState(1.0, 0.5);
  env->Step(Eigen::VectorXd::Constant(1, 0.7));
  const PendulumExpected e = PendulumSpecStep(1.0, 0.5, 0.7, 9.81);
  EXPECT_NEAR(p.theta_dot(), e.theta_dot, 1e-14);
  auto zero_g = MakeUnlimited("Pendulum-v1", {{"g", 0.0}});
  Pendulum& q = PendulumAsPendulum(*zero_g);
  zero_g->Reset(0);
  q.SetState(1.0, 0.5);
  zero_g->Step(Eigen::VectorXd::Constant(1, 0.7));
  EXPECT_NEAR(q.theta_dot(), 0.5 + 3 * 0.7 * 0.05, 1e-15);  // only the torque acts
}

TEST(Pendulum, NeverTerminatesAndTheTimeLimitTruncatesAt200) {
  auto env = Make("Pendulum-v1");
  env->Reset(0);
  testing::ExpectTruncatesAt(*env, 200, [](int t) -> Eigen::VectorXd {
    return Eigen::VectorXd::Constant(1, t % 2 ? 2.0 : -2.0);
  });
}

TEST(Pendulum, ResetIsUniformOverTheSpecBoundsAndTheResetOptionsOverrideThem) {
  auto env = MakeUnlimited("Pendulum-v1");
  Pendulum& p = PendulumAsPendulum(*env);
  testing::UniformSample theta{-kPi, kPi}, speed{-1, 1};
  env->Reset(17);
  for (int k = 0; k < 4000; ++k) {
    env->Reset();
    theta.Add(p.theta());
    speed.Add(p.theta_dot());
  }
  theta.Expect("theta");
  speed.Expect("theta_dot");

  testing::UniformSample narrow_theta{-0.5, 0.5}, narrow_speed{-3, 3};
  for (int k = 0; k < 4000; ++k) {
    p.Reset(std::nullopt, PendulumResetOptions{0.5, 3.0});
    narrow_theta.Add(p.theta());
    narrow_speed.Add(p.theta_dot());
  }
  narrow_theta.Expect("theta, x_init = 0.5");
  narrow_speed.Expect("theta_dot, y_init = 3");
  // Options apply to that reset only; the plain reset is back to U(−π, π) × U(−1, 1).
  double max_speed = 0;
  for (int k = 0; k < 200; ++k) {
    env->Reset();
    max_speed = std::max(max_speed, std::abs(p.theta_dot()));
  }
  EXPECT_LE(max_speed, 1.0);
  EXPECT_THROW(p.Reset(0, PendulumResetOptions{NAN, 1.0}), InvalidArgument);
  EXPECT_THROW(p.Reset(0, PendulumResetOptions{kPi, INFINITY}), InvalidArgument);
}

TEST(Pendulum, SameSeedSameTrajectory) {
  testing::ExpectDeterministic("Pendulum-v1");
}

TEST(Pendulum, BadActionsAreRejectedAndLeaveTheStateUntouched) {
  auto env = Make("Pendulum-v1");
  Pendulum& p = PendulumAsPendulum(*env);
  testing::ExpectBadBoxActionsRejected(
      *env, [&] { return Eigen::VectorXd(Eigen::Vector2d(p.theta(), p.theta_dot())); });
  // Out of the Box but finite: accepted and clipped (Gymnasium clips, it does not reject).
  EXPECT_NO_THROW(env->Step(Eigen::VectorXd::Constant(1, 100.0)));
}

TEST(Pendulum, UnknownOrMistypedOptionsAreRejectedNamingThem) {
  testing::ExpectUnknownOptionRejected("Pendulum-v1", "gravity", "g");
  EXPECT_THROW(Make("Pendulum-v1", {{"g", true}}), InvalidArgument);
  EXPECT_THROW(Make("Pendulum-v1", {{"g", INFINITY}}), InvalidArgument);
}

// Gymnasium users know a uniformly random policy scores about −1200 per 200-step episode (the
// figure usually quoted for the random baseline in tutorials and RL-library benchmarks; not a spec
// fact). Measured here over 2000 episodes: mean −1225, standard deviation 290, extremes −1871 and
// −620; so 300 episodes give a standard error of about 17.
TEST(Pendulum, RandomPolicyReturnIsAboutMinusTwelveHundred) {
  auto env = Make("Pendulum-v1");
  Rng actions(2024);
  const int episodes = 300;
  double total = 0;
  env->Reset(1);
  for (int e = 0; e < episodes; ++e) {
    double ret = 0;
    for (bool done = false; !done;) {
      const StepResult r = env->Step(Eigen::VectorXd::Constant(1, actions.Uniform(-2, 2)));
      ret += r.reward;
      done = r.terminated || r.truncated;
    }
    EXPECT_LT(ret, -200);
    EXPECT_GT(ret, -2200);
    total += ret;
    env->Reset();
  }
  EXPECT_GT(total / episodes, -1400);
  EXPECT_LT(total / episodes, -1050);
}

}  // namespace
}  // namespace mnemo::envs
