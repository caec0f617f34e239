// Tests of the perturbed action of eq. 11 and its λ_t schedule (reference/perturbed_action.h).
#include "reference/perturbed_action.h"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <limits>
#include <string>

#include "core/errors.h"
#include "tests/support/testing.h"

namespace mnemo {
namespace {

using ::mnemo::testing::DoubleInRange;
using ::mnemo::testing::DrawVector;
using ::mnemo::testing::ExpectThrowsNaming;
using ::mnemo::testing::Vec;

// Fixed RapidCheck seed unless RC_PARAMS is set in the environment.
const bool kPerturbedActionRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=1033", /*overwrite=*/0) == 0;
}();

PerturbationSchedule Schedule(double lambda_min,
                              double lambda_max,
                              double t_max,
                              double eps = 1e-8) {
  PerturbationSchedule s;
  s.lambda_min = lambda_min;
  s.lambda_max = lambda_max;
  s.t_max = t_max;
  s.eps = eps;
  return s;
}

TEST(PerturbedAction, DefaultScheduleIsValid) {
  const PerturbationSchedule s;
  EXPECT_NO_THROW(s.Validate());
  EXPECT_EQ(s.Lambda(0.0), 0.0);
  EXPECT_EQ(s.Lambda(1.0), 0.1);
}

TEST(PerturbedAction, LambdaScheduleEndpoints) {
  for (const auto& s : {Schedule(0.1, 0.3, 1000.0), Schedule(0.0, 0.05, 1.0),
                        Schedule(0.2, 0.7, 3.0), Schedule(1e-3, 1e3, 7e5),
                        // λ_min + (λ_max − λ_min) rounds away from λ_max for these two.
                        Schedule(0.1, 0.45, 1.0), Schedule(0.3, 0.9, 50.0)}) {
    EXPECT_EQ(s.Lambda(0.0), s.lambda_min);
    EXPECT_EQ(s.Lambda(s.t_max), s.lambda_max);
    EXPECT_NEAR(s.Lambda(0.5 * s.t_max), 0.5 * (s.lambda_min + s.lambda_max), 1e-15 * s.lambda_max);
    // Affine in t: λ_t − λ_min = (t / T_max)(λ_max − λ_min).
    const double t = 0.3 * s.t_max;
    EXPECT_NEAR(s.Lambda(t), s.lambda_min + 0.3 * (s.lambda_max - s.lambda_min),
                1e-15 * s.lambda_max);
    // Non-decreasing on a grid.
    double previous = -1.0;
    for (int k = 0; k <= 100; ++k) {
      const double lambda = s.Lambda(s.t_max * k / 100.0);
      EXPECT_GE(lambda, previous);
      previous = lambda;
    }
  }
  // λ_min = λ_max gives a constant magnitude.
  const auto flat = Schedule(0.25, 0.25, 10.0);
  for (double t : {0.0, 3.3, 10.0}) EXPECT_EQ(flat.Lambda(t), 0.25);
}

TEST(PerturbedAction, LambdaRejectsTOutsideHorizon) {
  const auto s = Schedule(0.1, 0.3, 100.0);
  for (double t : {-1e-12, -1.0, 100.0 + 1e-9, 1e9, std::numeric_limits<double>::quiet_NaN(),
                   std::numeric_limits<double>::infinity()}) {
    ExpectThrowsNaming([&] { s.Lambda(t); }, "t");
    ExpectThrowsNaming([&] { PerturbAction(Vec({0.0}), Vec({1.0}), t, s); }, "t");
  }
}

RC_GTEST_PROP(PerturbedAction, PerturbedStepHasLengthLambda, ()) {
  // ‖a_pert − a‖ = λ_t ‖∇^all‖ / (‖∇^all‖ + ε), along +∇^all.
  const int n = *rc::gen::inRange(1, 7);
  const Eigen::VectorXd action = DrawVector(n, -2.0, 2.0);
  const Eigen::VectorXd direction =
      DrawVector(n, -1.0, 1.0) * std::exp(*DoubleInRange(-15.0, 15.0));
  const double lambda_min = *DoubleInRange(0.0, 1.0);
  const double lambda_max = lambda_min + *DoubleInRange(0.0, 1.0);
  const double t_max = *DoubleInRange(1.0, 1e6);
  const double t = *DoubleInRange(0.0, t_max);
  const double eps = *DoubleInRange(1e-10, 1e-2);
  const auto s = Schedule(lambda_min, lambda_max, t_max, eps);
  const PerturbedAction out = PerturbAction(action, direction, t, s);
  RC_ASSERT(out.lambda == s.Lambda(t));
  const Eigen::VectorXd step = out.action - action;
  const double norm = direction.norm();
  const double expected = out.lambda * norm / (norm + eps);
  RC_LOG() << "step " << step.norm() << " expected " << expected;
  // The subtraction a_pert − a loses up to ulp(‖a‖) per entry.
  const double tol = 1e-14 * (expected + action.lpNorm<Eigen::Infinity>() + 1.0);
  RC_ASSERT(std::abs(step.norm() - expected) <= tol);
  // Direction: the step is a non-negative multiple of ∇^all.
  RC_ASSERT(std::abs(step.dot(direction) - step.norm() * norm) <= tol * norm * std::sqrt(n));
}

TEST(PerturbedAction, StepLengthApproachesLambdaForLargeGradients) {
  const auto s = Schedule(0.1, 0.5, 10.0, 1e-6);
  const Eigen::VectorXd a = Vec({0.2, -0.4});
  const PerturbedAction out = PerturbAction(a, Vec({3e4, -4e4}), 5.0, s);
  EXPECT_DOUBLE_EQ(out.lambda, 0.3);
  EXPECT_NEAR((out.action - a).norm(), 0.3 * 5e4 / (5e4 + 1e-6), 1e-15);
  EXPECT_NEAR(out.action[0], 0.2 + 0.3 * 0.6 * 5e4 / (5e4 + 1e-6), 1e-15);
  // Finite entries whose norm overflows a naive evaluation still give a step of length λ.
  const PerturbedAction huge = PerturbAction(a, Vec({1e300, 1e300}), 10.0, s);
  EXPECT_TRUE(huge.action.allFinite());
  EXPECT_NEAR((huge.action - a).norm(), 0.5, 1e-15);
}

TEST(PerturbedAction, SmallGradientsAreDampedByEps) {
  // ‖∇^all‖ ≪ ε: the step is ≈ λ ‖∇^all‖ / ε, not λ.
  const auto s = Schedule(1.0, 1.0, 1.0, 1e-2);
  const PerturbedAction out = PerturbAction(Vec({0.0}), Vec({1e-4}), 0.5, s);
  EXPECT_NEAR(out.action[0], 1e-4 / (1e-4 + 1e-2), 1e-16);
}

TEST(PerturbedAction, ZeroDirectionLeavesActionUnchanged) {
  const Eigen::VectorXd a = Vec({0.3, -0.9, 1.7});
  for (double t : {0.0, 4.0, 8.0}) {
    const PerturbedAction out =
        PerturbAction(a, Eigen::VectorXd::Zero(3), t, Schedule(0.1, 2.0, 8.0));
    EXPECT_EQ(out.action, a);
  }
}

TEST(PerturbedAction, ZeroLambdaLeavesActionUnchanged) {
  const Eigen::VectorXd a = Vec({0.3, -0.9});
  EXPECT_EQ(PerturbAction(a, Vec({5.0, 1.0}), 0.0, Schedule(0.0, 1.0, 8.0)).action, a);
}

TEST(PerturbedAction, BadInputThrowsNamingField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const Eigen::VectorXd a = Vec({0.0, 1.0});
  const Eigen::VectorXd d = Vec({1.0, 1.0});
  const auto ok = Schedule(0.1, 0.2, 10.0);
  for (double v : {-1e-9, nan, inf}) {
    ExpectThrowsNaming([&] { Schedule(v, 0.2, 10.0).Validate(); }, "lambda_min");
  }
  for (double v : {0.05, nan, inf}) {
    ExpectThrowsNaming([&] { Schedule(0.1, v, 10.0).Validate(); }, "lambda_max");
    ExpectThrowsNaming([&] { PerturbAction(a, d, 1.0, Schedule(0.1, v, 10.0)); }, "lambda_max");
  }
  for (double v : {0.0, -1.0, nan, inf}) {
    ExpectThrowsNaming([&] { Schedule(0.1, 0.2, v).Validate(); }, "t_max");
    ExpectThrowsNaming([&] { Schedule(0.1, 0.2, v).Lambda(0.0); }, "t_max");
  }
  for (double v : {0.0, -1e-8, nan, inf})
    ExpectThrowsNaming([&] { PerturbAction(a, d, 1.0, Schedule(0.1, 0.2, 10.0, v)); }, "eps");
  ExpectThrowsNaming([&] { PerturbAction(Vec({nan, 0.0}), d, 1.0, ok); }, "action");
  ExpectThrowsNaming([&] { PerturbAction(Eigen::VectorXd(), Eigen::VectorXd(), 1.0, ok); },
                     "action");
  ExpectThrowsNaming([&] { PerturbAction(a, Vec({1.0}), 1.0, ok); }, "direction");
  ExpectThrowsNaming([&] { PerturbAction(a, Vec({1.0, -inf}), 1.0, ok); }, "direction");
}

}  // namespace
}  // namespace mnemo
