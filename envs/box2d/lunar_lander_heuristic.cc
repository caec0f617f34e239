#include "envs/box2d/lunar_lander_heuristic.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "envs/box2d/box2d_math.h"
#include "envs/builtin_envs.h"

namespace mnemo::envs {
namespace {

constexpr double kGravity = 10.0;                // m/s², the default gravity
constexpr double kMainAccel = 17.5;              // m/s² of full main thrust on the whole lander
constexpr double kSideAlpha = 5.0;               // rad/s² of a full side engine
constexpr double kKx = 0.35, kKv = 1.1;          // horizontal loop (1/s², 1/s)
constexpr double kKtheta = 20.0, kKomega = 8.0;  // attitude loop (1/s², 1/s)
constexpr double kKy = 5.0;                      // vertical velocity loop (1/s)
constexpr double kVTouch = 0.4, kKh = 0.6, kVMax = 4.0;  // descent profile (m/s, 1/s, m/s)
constexpr double kMaxTilt = 0.4, kMaxTiltLow = 0.15;     // rad
constexpr double kKiY = 2.0, kMaxIy = 6.0;  // vertical integral (1/s², m/s²): unknown gravity
constexpr double kDt = 1.0 / 50.0;

using box2d_math::Sign;

}  // namespace

void LunarLanderHeuristic::Reset() {
  integral_y_ = pulse_ = 0.0;
}

LunarLanderHeuristic::Command LunarLanderHeuristic::Plan(const Eigen::VectorXd& s) {
  // Undo the observation scalings (lunar_lander.h).
  const double x = 10.0 * s(0);          // m from the pad centre
  const double h = s(1) * (20.0 / 3.0);  // m above the resting height over the pad
  const double vx = 5.0 * s(2), vy = 7.5 * s(3);
  const double theta = s(4), omega = 2.5 * s(5);
  const bool left = s(6) > 0.5, right = s(7) > 0.5;

  Command c;
  if (left && right) {
    c.settle = true;
    return c;
  }
  const bool touching = left || right;

  // Horizontal: tilt the thrust towards the pad, damping the drift.
  double theta_target = 0.0;
  if (!touching) {
    const double ax = -kKx * x - kKv * vx;
    const double limit = h < 1.0 ? kMaxTiltLow : kMaxTilt;
    theta_target = std::clamp(-ax / kGravity, -limit, limit);
  }
  // Attitude.
  const double alpha = kKtheta * (theta_target - theta) - kKomega * omega;
  c.side = alpha / kSideAlpha;
  // Vertical: descent-rate profile; the integral takes up a gravity other than kGravity.
  const double vy_target = -std::min(kVMax, kVTouch + kKh * std::max(h, 0.0));
  const double error = vy_target - vy;
  // Continuous thrust meets its request on average, so a gravity other than kGravity leaves a
  // velocity offset (a hover above the pad at g = −5) that the integral removes; the discrete
  // bang-bang engine switches at a fixed error whatever the gravity and needs none.
  if (continuous_ && !touching && std::abs(error) < 1.0)  // only while tracking: no wind-up
    integral_y_ = std::clamp(integral_y_ + kKiY * error * kDt, -kMaxIy, kMaxIy);
  const double ay = kGravity + kKy * error + integral_y_;
  c.main = ay / (kMainAccel * std::max(std::cos(theta), 0.5));
  return c;
}

Eigen::VectorXd LunarLanderHeuristic::Act(const Eigen::VectorXd& observation) {
  const Command c = Plan(observation);
  if (continuous_) {
    Eigen::VectorXd a(2);
    if (c.settle) {
      a << -1.0, 0.0;
      return a;
    }
    // Thrust below the engine's minimum (half power) by pulses of half power whose average is
    // the requested fraction (a first-order sigma-delta modulator).
    if (c.main >= 0.5) {
      a(0) = std::min(2.0 * c.main - 1.0, 1.0);
      pulse_ = 0.0;
    } else {
      pulse_ = std::max(pulse_ + c.main, 0.0);
      a(0) = pulse_ >= 0.5 ? 1e-3 : -1.0;  // 1e-3: m_power = 0.5005
      if (pulse_ >= 0.5) pulse_ -= 0.5;
    }
    a(1) = std::abs(c.side) > 0.25 ? -Sign(c.side) * std::min(std::max(std::abs(c.side), 0.51), 1.0)
                                   : 0.0;
    return a;
  }
  int action = 0;  // noop
  if (!c.settle) {
    const double u = std::abs(c.side);
    if (u > 0.5 && u >= c.main)
      action = c.side > 0 ? 1 : 3;  // 1: counter-clockwise, 3: clockwise
    else if (c.main > 0.5)
      action = 2;
    else if (u > 0.3)
      action = c.side > 0 ? 1 : 3;
  }
  return Eigen::VectorXd::Constant(1, action);
}

void RegisterLunarLanderHeuristics() {
  RegisterHeuristic("LunarLander-v2", [] { return std::make_unique<LunarLanderHeuristic>(false); });
  RegisterHeuristic("LunarLanderContinuous-v2",
                    [] { return std::make_unique<LunarLanderHeuristic>(true); });
}

}  // namespace mnemo::envs
