// Pendulum-v1 (specs/gymnasium-envs.md §16.1, §17.3.1). No MuJoCo: the equations are written out.
//   state      θ (0 = upright, never wrapped in the state), θ̇; float64.
//   observation (3, float32) = [cos θ, sin θ, θ̇], bounds [±1, ±1, ±max_speed = ±8].
//   action     Box([−2], [2]) float32; the env clips u to [−max_torque, max_torque] = [−2, 2].
//   reward     −(wrap(θ)² + 0.1·θ̇² + 0.001·u²) on the state *before* the update with the clipped
//              u; wrap(θ) = ((θ + π) mod 2π) − π, Python's float mod (result has the divisor's
//              sign). reward ∈ [−(π² + 6.4 + 0.004), 0] ≈ [−16.27, 0].
//   dynamics   semi-implicit Euler, dt = 0.05, m = l = 1:
//              θ̇' = clip(θ̇ + (3g/(2l)·sin θ + 3/(m l²)·u)·dt, −8, 8); θ' = θ + θ̇'·dt.
//   terminated never (TimeLimit 200, no reward_threshold).
//   reset      θ ~ U(−x_init, x_init), θ̇ ~ U(−y_init, y_init); x_init = π, y_init = 1 unless the
//              reset options (Gymnasium's reset(options={"x_init", "y_init"})) say otherwise.
// Option: g (gravity, 10.0).
// info: reward_angle + reward_speed + reward_torque = reward (the three cost terms, negated).
#pragma once

#include <cstdint>
#include <numbers>
#include <optional>
#include <string>

#include "core/rng.h"
#include "envs/env.h"
#include "envs/options.h"

namespace mnemo::envs {

struct PendulumOptions {
  double g = 10.0;

  void Read(OptionReader& reader);
};

// Gymnasium's reset(options={"x_init": …, "y_init": …}); apply to that one reset only.
struct PendulumResetOptions {
  double x_init = std::numbers::pi;
  double y_init = 1.0;
};

class Pendulum : public Env {
 public:
  static constexpr double kMaxSpeed = 8.0;
  static constexpr double kMaxTorque = 2.0;
  static constexpr double kDt = 0.05;
  static constexpr double kMass = 1.0;
  static constexpr double kLength = 1.0;

  explicit Pendulum(const PendulumOptions& options = {});

  std::string id() const override { return "Pendulum-v1"; }
  const Space& observation_space() const override { return observation_space_; }
  const Space& action_space() const override { return action_space_; }
  double dt() const override { return kDt; }

  Eigen::VectorXd Reset(std::optional<std::uint64_t> seed = std::nullopt) override;
  // Reset with Gymnasium's reset options (finite x_init, y_init; else InvalidArgument).
  Eigen::VectorXd Reset(std::optional<std::uint64_t> seed, const PendulumResetOptions& bounds);
  StepResult Step(const Eigen::VectorXd& action) override;

  double theta() const { return theta_; }
  double theta_dot() const { return theta_dot_; }
  void SetState(double theta, double theta_dot);
  Eigen::VectorXd Observation() const;
  const PendulumOptions& options() const { return options_; }

  // ((x + π) mod 2π) − π with Python's float mod.
  static double AngleNormalize(double x);

 private:
  PendulumOptions options_;
  Space observation_space_, action_space_;
  Rng rng_;
  double theta_ = 0.0, theta_dot_ = 0.0;
};

}  // namespace mnemo::envs
