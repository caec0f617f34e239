// MountainCarContinuous-v0 (specs/gymnasium-envs.md §16.2, §17.3.2). No MuJoCo.
//   state      position x, velocity v. Stored as float32 after every step; the reset state is the
//              float64 draw (only the observation is cast), as the spec words it.
//   observation (2, float32) = [x, v], bounds [−1.2, 0.6] × [−0.07, 0.07].
//   action     Box([−1], [1]) float32; force = min(max(a, −1), 1).
//   dynamics   (in float64 on the stored state) v ← v + (force·0.0015 − 0.0025·cos 3x);
//              v ← clip(v, −0.07, 0.07); x ← x + v; x ← clip(x, −1.2, 0.6);
//              if x == −1.2 and v < 0: v ← 0. Then the state is stored as float32.
//   terminated x ≥ 0.45 and v ≥ goal_velocity (inclusive, on the float64 values before storing).
//   reward     +100 on the terminating step, −0.1·a² with the *unclipped* action every step.
//   reset      x ~ U(−0.6, −0.4), v = 0.
//   limits     TimeLimit 999, reward_threshold 90. dt() is 1: the dynamics have no time unit.
// Option: goal_velocity (0.0).
// info: reward_goal + reward_ctrl = reward.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "core/rng.h"
#include "envs/env.h"
#include "envs/options.h"

namespace mnemo::envs {

struct MountainCarContinuousOptions {
  double goal_velocity = 0.0;

  void Read(OptionReader& reader);
};

class MountainCarContinuous : public Env {
 public:
  static constexpr double kMinAction = -1.0;
  static constexpr double kMaxAction = 1.0;
  static constexpr double kMinPosition = -1.2;
  static constexpr double kMaxPosition = 0.6;
  static constexpr double kMaxSpeed = 0.07;
  static constexpr double kGoalPosition = 0.45;
  static constexpr double kPower = 0.0015;

  explicit MountainCarContinuous(const MountainCarContinuousOptions& options = {});

  std::string id() const override { return "MountainCarContinuous-v0"; }
  const Space& observation_space() const override { return observation_space_; }
  const Space& action_space() const override { return action_space_; }
  double dt() const override { return 1.0; }

  Eigen::VectorXd Reset(std::optional<std::uint64_t> seed = std::nullopt) override;
  StepResult Step(const Eigen::VectorXd& action) override;

  double position() const { return position_; }
  double velocity() const { return velocity_; }
  // Writes the internal state as given (no float32 rounding: tests may set any float64 state).
  void SetState(double position, double velocity);
  Eigen::VectorXd Observation() const;
  const MountainCarContinuousOptions& options() const { return options_; }

 private:
  MountainCarContinuousOptions options_;
  Space observation_space_, action_space_;
  Rng rng_;
  double position_ = 0.0, velocity_ = 0.0;
};

}  // namespace mnemo::envs
