// MountainCarContinuous-v0 against specs/gymnasium-envs.md §16.2 and §17.3.2.
#include "envs/classic/mountain_car_continuous.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/errors.h"
#include "envs/registry.h"
#include "tests/envs/classic_testing.h"
#include "tests/envs/env_testing.h"

namespace mnemo::envs {
namespace {

MountainCarContinuous& AsCar(Env& env) {
  return dynamic_cast<MountainCarContinuous&>(env.Unwrapped());
}

// The spec's step, written out again (in float64; the stored state is then rounded to float32).
// Gymnasium's `velocity += force * power - 0.0025 * cos(3 * position)` evaluates the right-hand
// side first.
struct MountainCarContinuousExpected {
  double x, v;  // before the float32 rounding
  bool terminated;
  double reward;
};
MountainCarContinuousExpected MountainCarContinuousSpecStep(double x,
                                                            double v,
                                                            double a,
                                                            double goal_velocity = 0.0) {
  const double force = std::min(std::max(a, -1.0), 1.0);
  v = v + (force * 0.0015 - 0.0025 * std::cos(3 * x));
  v = std::min(std::max(v, -0.07), 0.07);
  x = std::min(std::max(x + v, -1.2), 0.6);
  if (x == -1.2 && v < 0) v = 0;
  const bool terminated = x >= 0.45 && v >= goal_velocity;
  return {x, v, terminated, (terminated ? 100.0 : 0.0) - 0.1 * a * a};
}

TEST(MountainCarContinuous, RegistrySpacesAndTiming) {
  testing::ExpectRegistered("MountainCarContinuous-v0", 999, 90.0, "classic");
  auto env = Make("MountainCarContinuous-v0");
  const Space& obs = env->observation_space();
  EXPECT_EQ(obs.dtype(), DType::kFloat32);
  EXPECT_EQ(obs.dim(), 2);
  EXPECT_EQ(obs.low()(0), testing::Float32(-1.2));
  EXPECT_EQ(obs.high()(0), testing::Float32(0.6));
  EXPECT_EQ(obs.low()(1), testing::Float32(-0.07));
  EXPECT_EQ(obs.high()(1), testing::Float32(0.07));
  EXPECT_EQ(env->action_space().ToString(), "Box(-1.0, 1.0, (1,), float32)");
  EXPECT_EQ(env->dt(), 1.0);
}

TEST(MountainCarContinuous, OneStepMatchesTheSpecEquationsAndStoresFloat32) {
  auto env = MakeUnlimited("MountainCarContinuous-v0");
  MountainCarContinuous& car = AsCar(*env);
  env->Reset(0);
  struct Case {
    double x, v, a;
  };
  // Plain; force clipped (3 → 1, −7 → −1, the cost unclipped); speed clipped at ±0.07.
  for (const Case c :
       {Case{-0.5, 0.0, 0.4}, Case{-0.3, 0.02, 3.0}, Case{0.1, -0.03, -7.0},
        Case{-0.5, 0.0699, 1.0}, Case{-0.5, -0.0699, -1.0}, Case{-0.52, 0.001, 0.0}}) {
    const double x = testing::Float32(c.x), v = testing::Float32(c.v);
    car.SetState(x, v);
    const StepResult r = env->Step(Eigen::VectorXd::Constant(1, c.a));
    const MountainCarContinuousExpected e = MountainCarContinuousSpecStep(x, v, c.a);
    EXPECT_EQ(car.position(), testing::Float32(e.x)) << c.x << " " << c.v << " " << c.a;
    EXPECT_EQ(car.velocity(), testing::Float32(e.v)) << c.x << " " << c.v << " " << c.a;
    EXPECT_EQ(r.observation, Eigen::Vector2d(car.position(), car.velocity()));
    // −0.1·a² with the unclipped a (the spec does not fix the order of the two products).
    EXPECT_DOUBLE_EQ(r.reward, e.reward);
    EXPECT_DOUBLE_EQ(r.info.at("reward_ctrl"), -0.1 * c.a * c.a);
    EXPECT_FALSE(r.terminated);
    EXPECT_LE(std::abs(car.velocity()), testing::Float32(0.07));
  }
  EXPECT_FALSE(testing::IsFloat32Valued(Eigen::Vector2d(0.1, 0.0)));  // the check can fail
}

TEST(MountainCarContinuous, TheStateIsFloat32AfterEveryStepAndTheResetDrawIsNot) {
  auto env = MakeUnlimited("MountainCarContinuous-v0");
  MountainCarContinuous& car = AsCar(*env);
  int unrounded_resets = 0;
  Rng actions(8);
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd obs = env->Reset(100 + k);
    EXPECT_EQ(obs(0), testing::Float32(car.position()));
    EXPECT_EQ(obs(1), 0.0);
    if (testing::Float32(car.position()) != car.position()) ++unrounded_resets;
    for (int t = 0; t < 50; ++t) {
      const StepResult r = env->Step(Eigen::VectorXd::Constant(1, actions.Uniform(-1, 1)));
      ASSERT_TRUE(testing::IsFloat32Valued(Eigen::Vector2d(car.position(), car.velocity())));
      ASSERT_EQ(r.observation, Eigen::Vector2d(car.position(), car.velocity()));
      ASSERT_TRUE(env->observation_space().Contains(r.observation));
    }
  }
  EXPECT_GE(unrounded_resets, 18);  // a float64 uniform draw is float32-valued with tiny odds
}

TEST(MountainCarContinuous, LeftWallStopsTheCar) {
  auto env = MakeUnlimited("MountainCarContinuous-v0");
  MountainCarContinuous& car = AsCar(*env);
  env->Reset(0);
  car.SetState(-1.19, -0.05);  // crosses the wall: clipped to −1.2 with v ← 0
  env->Step(Eigen::VectorXd::Constant(1, -1.0));
  EXPECT_EQ(car.position(), testing::Float32(-1.2));
  EXPECT_EQ(car.velocity(), 0.0);
  car.SetState(-1.2, 0.0);  // at the wall, pushed right by the slope: v > 0 is kept
  env->Step(Eigen::VectorXd::Constant(1, -1.0));
  const MountainCarContinuousExpected e = MountainCarContinuousSpecStep(-1.2, 0.0, -1.0);
  EXPECT_GT(e.v, 0.0);
  EXPECT_EQ(car.velocity(), testing::Float32(e.v));
  EXPECT_GT(car.position(), -1.2);
}

TEST(MountainCarContinuous, GoalTerminatesWithTheBonusAndTheRightEdgeIsClipped) {
  auto env = MakeUnlimited("MountainCarContinuous-v0");
  MountainCarContinuous& car = AsCar(*env);
  env->Reset(0);
  car.SetState(0.59, 0.07);
  const StepResult r = env->Step(Eigen::VectorXd::Constant(1, 2.0));
  EXPECT_EQ(car.position(), testing::Float32(0.6));  // clipped at max_position
  EXPECT_TRUE(r.terminated);
  EXPECT_EQ(r.reward, 100.0 - 0.1 * 4.0);  // +100 on the terminal step, unclipped cost
  EXPECT_EQ(r.info.at("reward_goal"), 100.0);
  EXPECT_EQ(r.info.at("reward_ctrl"), -0.4);
  // Beyond the goal but moving back (v' < 0 = goal_velocity): not terminated, no bonus.
  car.SetState(0.5, 0.0);
  const StepResult back = env->Step(Eigen::VectorXd::Zero(1));
  ASSERT_LT(car.velocity(), 0.0);
  ASSERT_GT(car.position(), 0.45);
  EXPECT_FALSE(back.terminated);
  EXPECT_EQ(back.reward, 0.0);
}

TEST(MountainCarContinuous, GoalPositionIsInclusive) {
  auto env = MakeUnlimited("MountainCarContinuous-v0");
  MountainCarContinuous& car = AsCar(*env);
  env->Reset(0);
  // Find (x, v) with x + v'(x, v) == 0.45 exactly in float64 (v' from the spec's equation): a
  // fixed point in x (a contraction, |dv'/dx| < 0.01), then the neighbouring doubles, for a few v.
  double x = 0, v = 0;
  bool found = false;
  for (int j = 0; j < 50 && !found; ++j) {
    v = 0.002 + 1e-7 * j;
    x = 0.45 - v;
    for (int k = 0; k < 20; ++k) x = 0.45 - MountainCarContinuousSpecStep(x, v, 0.0).v;
    for (int k = 0; k < 8 && !found; ++k) {
      found = MountainCarContinuousSpecStep(x, v, 0.0).x == 0.45;
      if (!found)
        x = std::nextafter(x, MountainCarContinuousSpecStep(x, v, 0.0).x < 0.45 ? 1.0 : 0.0);
    }
  }
  ASSERT_EQ(MountainCarContinuousSpecStep(x, v, 0.0).x, 0.45);
  ASSERT_GT(MountainCarContinuousSpecStep(x, v, 0.0).v, 0.0);
  car.SetState(x, v);
  EXPECT_TRUE(env->Step(Eigen::VectorXd::Zero(1)).terminated);  // x' = 0.45: at the goal
  const double below = std::nextafter(x, 0.0);
  ASSERT_LT(MountainCarContinuousSpecStep(below, v, 0.0).x, 0.45);
  car.SetState(below, v);
  EXPECT_FALSE(env->Step(Eigen::VectorXd::Zero(1)).terminated);
}

TEST(MountainCarContinuous, GoalVelocityOptionIsInclusive) {
  const double x = 0.5, v = 0.01;
  const MountainCarContinuousExpected e = MountainCarContinuousSpecStep(x, v, 0.0);
  ASSERT_GT(e.x, 0.45);
  for (const bool at : {true, false}) {
    const double goal_velocity = at ? e.v : std::nextafter(e.v, 1.0);
    auto env = MakeUnlimited("MountainCarContinuous-v0", {{"goal_velocity", goal_velocity}});
    MountainCarContinuous& car = AsCar(*env);
    EXPECT_EQ(car.options().goal_velocity, goal_velocity);
    env->Reset(0);
    car.SetState(x, v);
    const StepResult r = env->Step(Eigen::VectorXd::Zero(1));
    EXPECT_EQ(r.terminated, at);
    EXPECT_EQ(r.reward, at ? 100.0 : 0.0);
  }
}

TEST(MountainCarContinuous, RewardTermsAddUp) {
  testing::ExpectRewardTermsAddUp("MountainCarContinuous-v0", {"reward_goal", "reward_ctrl"});
}

TEST(MountainCarContinuous, ResetIsUniformPositionAtRest) {
  auto env = MakeUnlimited("MountainCarContinuous-v0");
  MountainCarContinuous& car = AsCar(*env);
  testing::UniformSample x{-0.6, -0.4};
  env->Reset(31);
  for (int k = 0; k < 4000; ++k) {
    env->Reset();
    x.Add(car.position());
    ASSERT_EQ(car.velocity(), 0.0);
  }
  x.Expect("position");
}

TEST(MountainCarContinuous, SameSeedSameTrajectory) {
  testing::ExpectDeterministic("MountainCarContinuous-v0");
}

TEST(MountainCarContinuous, BadActionsAreRejectedAndLeaveTheStateUntouched) {
  auto env = Make("MountainCarContinuous-v0");
  MountainCarContinuous& car = AsCar(*env);
  testing::ExpectBadBoxActionsRejected(
      *env, [&] { return Eigen::VectorXd(Eigen::Vector2d(car.position(), car.velocity())); });
}

TEST(MountainCarContinuous, UnknownOrMistypedOptionsAreRejectedNamingThem) {
  testing::ExpectUnknownOptionRejected("MountainCarContinuous-v0", "goal_vel", "goal_velocity");
  EXPECT_THROW(Make("MountainCarContinuous-v0", {{"goal_velocity", std::string("fast")}}),
               InvalidArgument);
}

TEST(MountainCarContinuous, TimeLimitTruncatesAt999) {
  testing::ExpectTruncatesAt("MountainCarContinuous-v0", 999);  // zero actions: never at the goal
}

// A uniformly random policy seldom climbs out of the valley (the task's well-known exploration
// problem: the force averages out while gravity restores; about 1 episode in 150 reaches the goal
// here), so its return is mostly the action cost alone: −0.1·E[a²]·999 = −33.3 with E[a²] = 1/3
// for U(−1, 1), and a per-episode standard deviation of 0.1·√(999·4/45) ≈ 0.94 (Var a² = 4/45).
// Derived here, not from the spec; an episode that reaches the goal scores 100 − (its cost).
TEST(MountainCarContinuous, RandomPolicyReturnIsMostlyTheActionCostAlone) {
  auto env = Make("MountainCarContinuous-v0");
  Rng actions(99);
  const int episodes = 100;
  const double sd = 0.1 * std::sqrt(999 * 4.0 / 45);
  double total = 0;
  int goals = 0, timeouts = 0;
  env->Reset(3);
  for (int e = 0; e < episodes; ++e) {
    double ret = 0;
    bool goal = false;
    for (bool done = false; !done;) {
      const StepResult r = env->Step(Eigen::VectorXd::Constant(1, actions.Uniform(-1, 1)));
      ret += r.reward;
      goal = r.terminated;
      done = r.terminated || r.truncated;
    }
    if (goal) {
      ++goals;
      EXPECT_GT(ret, 100 - 0.1 * 999);
    } else {
      ++timeouts;
      total += ret;
      EXPECT_NEAR(ret, -33.3, 5 * sd);
    }
    env->Reset();
  }
  EXPECT_LE(goals, 5);
  EXPECT_NEAR(total / timeouts, -33.3, 5 * sd / std::sqrt(timeouts));
}

}  // namespace
}  // namespace mnemo::envs
