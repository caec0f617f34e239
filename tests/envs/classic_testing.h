// Shared checks of the classic-control tests (pendulum, mountain_car_continuous, cart_pole); the
// generic ones are in env_testing.h.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "core/errors.h"
#include "envs/registry.h"
#include "tests/envs/env_testing.h"  // ExpectUnknownOptionRejected, ExpectRegistered, …

namespace mnemo::envs::testing {

// x rounded to float32 and back. Through a volatile: GCC 12.2's SLP vectorizer may drop a plain
// double → float → double round trip (see envs/classic/float32.h).
inline double Float32(double x) {
  volatile float f = static_cast<float>(x);
  return f;
}

// Every entry representable in float32 (the observation is a float32 array in Gymnasium).
inline bool IsFloat32Valued(const Eigen::VectorXd& x) {
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (Float32(x(i)) != x(i)) return false;
  return true;
}

// Sample statistics of n draws of U(lo, hi): all inside [lo, hi), the extremes close to the
// bounds, mean and variance within 5 standard errors (Var U = w²/12, Var (U − μ)² = w⁴/180).
struct UniformSample {
  double lo, hi;
  int n = 0;
  double sum = 0, sum_sq = 0, min = INFINITY, max = -INFINITY;
  void Add(double x) {
    ++n;
    sum += x;
    sum_sq += (x - 0.5 * (lo + hi)) * (x - 0.5 * (lo + hi));
    min = std::min(min, x);
    max = std::max(max, x);
  }
  void Expect(const std::string& what) const {
    const double w = hi - lo, mean = 0.5 * (lo + hi), var = w * w / 12;
    EXPECT_GE(min, lo) << what;
    EXPECT_LT(max, hi) << what;
    EXPECT_LT(min, lo + 0.01 * w) << what;
    EXPECT_GT(max, hi - 0.01 * w) << what;
    EXPECT_NEAR(sum / n, mean, 5 * std::sqrt(var / n)) << what;
    EXPECT_NEAR(sum_sq / n, var, 5 * std::sqrt(w * w * w * w / 180 / n)) << what;
  }
};

// Each bad action throws InvalidArgument naming the action, and `state()` is unchanged after it.
inline void ExpectRejected(Env& env,
                           const std::vector<Eigen::VectorXd>& bad_actions,
                           const std::function<Eigen::VectorXd()>& state) {
  const Eigen::VectorXd before = state();
  for (const Eigen::VectorXd& bad : bad_actions) {
    try {
      env.Step(bad);
      ADD_FAILURE() << env.id() << ": bad action [" << bad.transpose() << "] accepted";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("action"), std::string::npos) << e.what();
    }
    EXPECT_EQ(state(), before) << "after [" << bad.transpose() << "]";
  }
}

// The wrong-size and non-finite actions every Box task must reject.
inline std::vector<Eigen::VectorXd> BadBoxActions(int dim) {
  Eigen::VectorXd nan_action = Eigen::VectorXd::Zero(dim), inf_action = nan_action;
  nan_action(dim - 1) = std::nan("");
  inf_action(0) = -INFINITY;
  return {Eigen::VectorXd::Zero(dim + 1), Eigen::VectorXd(), nan_action, inf_action};
}

// After Reset(5) and one step of 0.3 in every entry, each of BadBoxActions is rejected and
// leaves `state()` unchanged.
inline void ExpectBadBoxActionsRejected(Env& env, const std::function<Eigen::VectorXd()>& state) {
  const int dim = env.action_space().dim();
  env.Reset(5);
  env.Step(Eigen::VectorXd::Constant(dim, 0.3));
  ExpectRejected(env, BadBoxActions(dim), state);
}

}  // namespace mnemo::envs::testing
