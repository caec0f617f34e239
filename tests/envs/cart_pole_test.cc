// CartPole-v1 (and v0) against specs/gymnasium-envs.md §16.3 and §17.3.3.
#include "envs/classic/cart_pole.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/errors.h"
#include "envs/registry.h"
#include "tests/envs/classic_testing.h"

namespace mnemo::envs {
namespace {

CartPole& AsCartPole(Env& env) {
  return dynamic_cast<CartPole&>(env.Unwrapped());
}

Eigen::VectorXd Action(double a) {
  return Eigen::VectorXd::Constant(1, a);
}

// 12° in radians, as the spec states it.
const double kTheta12 = 12.0 * std::numbers::pi / 180.0;

// The spec's equations, written out again.
Eigen::Vector4d CartPoleSpecStep(const Eigen::Vector4d& s, int action, bool euler = true) {
  const double g = 9.8, mp = 0.1, M = 1.1, l = 0.5, tau = 0.02;
  const double F = action == 1 ? 10.0 : -10.0;
  const double x = s(0), xd = s(1), th = s(2), thd = s(3);
  const double tmp = (F + mp * l * thd * thd * std::sin(th)) / M;
  const double thdd = (g * std::sin(th) - std::cos(th) * tmp) /
                      (l * (4.0 / 3.0 - mp * std::cos(th) * std::cos(th) / M));
  const double xdd = tmp - mp * l * thdd * std::cos(th) / M;
  if (euler) return {x + tau * xd, xd + tau * xdd, th + tau * thd, thd + tau * thdd};
  const double xd2 = xd + tau * xdd, thd2 = thd + tau * thdd;
  return {x + tau * xd2, xd2, th + tau * thd2, thd2};
}

TEST(CartPole, RegistrySpacesAndTiming) {
  testing::ExpectRegistered("CartPole-v1", 500, 475.0, "classic");
  testing::ExpectRegistered("CartPole-v0", 200, 195.0, "classic");
  EXPECT_EQ(MakeUnlimited("CartPole-v0")->id(), "CartPole-v0");

  auto env = Make("CartPole-v1");
  EXPECT_EQ(env->id(), "CartPole-v1");
  EXPECT_EQ(env->dt(), 0.02);
  EXPECT_TRUE(env->action_space().is_discrete());
  EXPECT_EQ(env->action_space().n(), 2);
  EXPECT_EQ(env->action_space().ToString(), "Discrete(2)");
  const Space& obs = env->observation_space();
  EXPECT_EQ(obs.dtype(), DType::kFloat32);
  const Eigen::Vector4d high(testing::Float32(4.8), INFINITY, testing::Float32(2 * kTheta12),
                             INFINITY);
  EXPECT_EQ(obs.high(), high);
  EXPECT_EQ(obs.low(), -high);
  EXPECT_NEAR(obs.high()(2), 0.418879, 5e-7);  // as the spec prints it
  EXPECT_NEAR(CartPole::ThetaThreshold(), 0.2094395, 5e-8);
  EXPECT_NEAR(CartPole::ThetaThreshold(), kTheta12, 1e-16);
}

TEST(CartPole, OneStepIsExplicitEulerOnTheSpecEquations) {
  auto env = MakeUnlimited("CartPole-v1");
  CartPole& cp = AsCartPole(*env);
  env->Reset(0);
  for (const Eigen::Vector4d& s :
       {Eigen::Vector4d(0.01, -0.02, 0.03, 0.04), Eigen::Vector4d(-1.0, 0.5, -0.15, 1.3),
        Eigen::Vector4d(2.0, -1.5, 0.2, -2.0), Eigen::Vector4d(0, 0, 0, 0)}) {
    for (const int a : {0, 1}) {
      cp.SetState(s);
      const StepResult r = env->Step(Action(a));
      const Eigen::Vector4d e = CartPoleSpecStep(s, a);
      for (int i = 0; i < 4; ++i)
        EXPECT_NEAR(cp.state()(i), e(i), 1e-14 * (1 + std::abs(e(i)))) << i << " a=" << a;
      // Explicit Euler: the positions move by the *old* velocities.
      EXPECT_EQ(cp.state()(0), s(0) + 0.02 * s(1));
      EXPECT_EQ(cp.state()(2), s(2) + 0.02 * s(3));
      EXPECT_EQ(r.observation, cp.Observation());
    }
  }
  // From rest upright, the push accelerates the cart its way and tips the pole the other way.
  cp.SetState(Eigen::Vector4d::Zero());
  env->Step(Action(1));
  EXPECT_GT(cp.state()(1), 0.0);
  EXPECT_LT(cp.state()(3), 0.0);
}

TEST(CartPole, SemiImplicitIntegratorUpdatesTheVelocitiesFirst) {
  auto env =
      MakeUnlimited("CartPole-v1", {{"kinematics_integrator", std::string("semi-implicit")}});
  CartPole& cp = AsCartPole(*env);
  env->Reset(0);
  const Eigen::Vector4d s(-1.0, 0.5, -0.15, 1.3);
  cp.SetState(s);
  env->Step(Action(0));
  const Eigen::Vector4d e = CartPoleSpecStep(s, 0, false);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(cp.state()(i), e(i), 1e-14 * (1 + std::abs(e(i)))) << i;
  EXPECT_EQ(cp.state()(0), s(0) + 0.02 * cp.state()(1));  // the new velocity
  EXPECT_THROW(Make("CartPole-v1", {{"kinematics_integrator", std::string("rk4")}}),
               InvalidArgument);
}

TEST(CartPole, ObservationIsTheFloat64StateCastToFloat32) {
  auto env = MakeUnlimited("CartPole-v1");
  CartPole& cp = AsCartPole(*env);
  Eigen::VectorXd obs = env->Reset(9);
  ASSERT_FALSE(testing::IsFloat32Valued(Eigen::Vector2d(0.1, 0.0)));  // the check can fail
  EXPECT_FALSE(testing::IsFloat32Valued(cp.state()));                 // the state is float64
  for (int t = 0; t < 10; ++t) {
    ASSERT_TRUE(testing::IsFloat32Valued(obs));
    for (int i = 0; i < 4; ++i) ASSERT_EQ(obs(i), testing::Float32(cp.state()(i)));
    ASSERT_TRUE(env->observation_space().Contains(obs));
    obs = env->Step(Action(t % 2)).observation;
  }
}

// Termination is evaluated on the post-step state. With zero velocity the explicit-Euler step
// leaves the position (x or θ) exactly where it was set, so the thresholds are hit exactly.
TEST(CartPole, TerminationThresholdsAreStrict) {
  auto env = MakeUnlimited("CartPole-v1");
  CartPole& cp = AsCartPole(*env);
  env->Reset(0);
  const auto terminated_from = [&](double x, double theta) {
    cp.SetState(Eigen::Vector4d(x, 0.0, theta, 0.0));
    const StepResult r = env->Step(Action(1));
    EXPECT_EQ(cp.state()(0), x);
    EXPECT_EQ(cp.state()(2), theta);
    EXPECT_EQ(r.reward, 1.0);  // also on the terminating step
    return r.terminated;
  };
  EXPECT_FALSE(terminated_from(0.0, 0.0));
  EXPECT_FALSE(terminated_from(2.4, 0.0));
  EXPECT_FALSE(terminated_from(-2.4, 0.0));
  EXPECT_TRUE(terminated_from(std::nextafter(2.4, 3.0), 0.0));
  EXPECT_TRUE(terminated_from(std::nextafter(-2.4, -3.0), 0.0));
  EXPECT_FALSE(terminated_from(0.0, kTheta12));
  EXPECT_FALSE(terminated_from(0.0, -kTheta12));
  EXPECT_TRUE(terminated_from(0.0, std::nextafter(kTheta12, 1.0)));
  EXPECT_TRUE(terminated_from(0.0, std::nextafter(-kTheta12, -1.0)));
  EXPECT_TRUE(terminated_from(3.0, 0.5));
}

TEST(CartPole, RewardIsOneOnEveryStepIncludingTheTerminalOne) {
  auto env = Make("CartPole-v1");
  env->Reset(3);
  int steps = 0;
  for (bool done = false; !done; ++steps) {
    const StepResult r = env->Step(Action(1));  // always push right: falls within ~10 steps
    EXPECT_EQ(r.reward, 1.0);
    EXPECT_TRUE(r.info.empty());
    done = r.terminated || r.truncated;
    ASSERT_FALSE(r.truncated);
  }
  EXPECT_LT(steps, 30);
}

TEST(CartPole, SuttonBartoRewardIsZeroPerStepAndMinusOneOnTermination) {
  auto env = Make("CartPole-v1", {{"sutton_barto_reward", true}});
  EXPECT_TRUE(AsCartPole(*env).options().sutton_barto_reward);
  env->Reset(3);
  for (bool done = false; !done;) {
    const StepResult r = env->Step(Action(0));
    done = r.terminated;
    EXPECT_EQ(r.reward, done ? -1.0 : 0.0);
    ASSERT_FALSE(r.truncated);
  }
}

TEST(CartPole, ResetIsUniformInEveryCoordinate) {
  auto env = MakeUnlimited("CartPole-v1");
  CartPole& cp = AsCartPole(*env);
  std::vector<testing::UniformSample> coords(4, testing::UniformSample{-0.05, 0.05});
  env->Reset(41);
  for (int k = 0; k < 4000; ++k) {
    env->Reset();
    for (int i = 0; i < 4; ++i) coords[i].Add(cp.state()(i));
  }
  for (int i = 0; i < 4; ++i) coords[i].Expect("state[" + std::to_string(i) + "]");
}

TEST(CartPole, SameSeedSameTrajectory) {
  auto a = Make("CartPole-v1"), b = Make("CartPole-v1"), c = Make("CartPole-v1");
  Eigen::VectorXd oa = a->Reset(123), ob = b->Reset(123);
  ASSERT_EQ(oa, ob);
  EXPECT_NE(oa, c->Reset(124));
  Rng actions(7);
  int episodes = 0;
  for (int t = 0; t < 500; ++t) {
    const Eigen::VectorXd act = Action(static_cast<double>(actions.Below(2)));
    const StepResult ra = a->Step(act), rb = b->Step(act);
    ASSERT_EQ(ra.observation, rb.observation) << t;
    ASSERT_EQ(ra.reward, rb.reward);
    ASSERT_EQ(ra.terminated, rb.terminated);
    if (ra.terminated || ra.truncated) {
      ++episodes;
      ASSERT_EQ(a->Reset(), b->Reset());
    }
  }
  EXPECT_GT(episodes, 5);  // the comparison went through several resets
}

TEST(CartPole, BadActionsAreRejectedAndLeaveTheStateUntouched) {
  auto env = Make("CartPole-v1");
  CartPole& cp = AsCartPole(*env);
  env->Reset(5);
  env->Step(Action(1));
  std::vector<Eigen::VectorXd> bad = {
      Action(2),   Action(-1),       Action(0.5),       Action(std::nextafter(1.0, 2.0)),
      Action(NAN), Action(INFINITY), Eigen::VectorXd(), Eigen::Vector2d(0, 1)};
  testing::ExpectRejected(*env, bad, [&] { return Eigen::VectorXd(cp.state()); });
  EXPECT_NO_THROW(env->Step(Action(0)));
}

TEST(CartPole, UnknownOrMistypedOptionsAreRejectedNamingThem) {
  testing::ExpectUnknownOptionRejected("CartPole-v1", "sutton_barto", "sutton_barto_reward");
  EXPECT_THROW(Make("CartPole-v1", {{"sutton_barto_reward", 1.0}}), InvalidArgument);
  EXPECT_THROW(Make("CartPole-v1", {{"kinematics_integrator", 1.0}}), InvalidArgument);
}

// A linear state-feedback policy balances the pole, so the episode runs into the TimeLimit.
int BalancedEpisodeLength(const std::string& id) {
  auto env = Make(id);
  Eigen::VectorXd obs = env->Reset(1);
  for (int t = 1; t <= 1000; ++t) {
    const double score = 0.1 * obs(0) + 0.5 * obs(1) + 10.0 * obs(2) + 2.0 * obs(3);
    const StepResult r = env->Step(Action(score > 0 ? 1 : 0));
    if (r.terminated) return -t;
    if (r.truncated) return t;
    obs = r.observation;
  }
  return 0;
}

TEST(CartPole, TimeLimitTruncatesAt500ForV1And200ForV0) {
  EXPECT_EQ(BalancedEpisodeLength("CartPole-v1"), 500);
  EXPECT_EQ(BalancedEpisodeLength("CartPole-v0"), 200);
}

// Gymnasium users know a uniformly random policy lasts about 22 steps on average (the figure
// quoted for the random baseline in tutorials and RL-library benchmarks; not a spec fact). With
// a per-episode standard deviation of about 12 steps, 2000 episodes give a standard error of 0.3.
TEST(CartPole, RandomPolicyLastsAboutTwentyTwoSteps) {
  auto env = Make("CartPole-v1");
  Rng actions(5);
  const int episodes = 2000;
  long total = 0;
  int shortest = 1000;
  env->Reset(2);
  for (int e = 0; e < episodes; ++e) {
    int length = 0;
    for (bool done = false; !done; ++length) {
      const StepResult r = env->Step(Action(static_cast<double>(actions.Below(2))));
      done = r.terminated || r.truncated;
    }
    total += length;
    shortest = std::min(shortest, length);
    env->Reset();
  }
  const double mean = static_cast<double>(total) / episodes;
  EXPECT_GT(mean, 20.5);
  EXPECT_LT(mean, 24.0);
  EXPECT_GE(shortest, 8);  // no fall is faster than ~8 steps from |θ| ≤ 0.05
}

}  // namespace
}  // namespace mnemo::envs
