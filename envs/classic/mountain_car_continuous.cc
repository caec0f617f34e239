#include "envs/classic/mountain_car_continuous.h"

#include <algorithm>
#include <cmath>

#include "core/errors.h"
#include "core/float32.h"
#include "envs/builtin_envs.h"
#include "envs/registry.h"

namespace mnemo::envs {

void MountainCarContinuousOptions::Read(OptionReader& reader) {
  reader.Read("goal_velocity", &goal_velocity);
}

MountainCarContinuous::MountainCarContinuous(const MountainCarContinuousOptions& options)
    : options_(options),
      observation_space_(Space::Box(Eigen::Vector2d(kMinPosition, -kMaxSpeed),
                                    Eigen::Vector2d(kMaxPosition, kMaxSpeed),
                                    DType::kFloat32)),
      action_space_(Space::Box(1, kMinAction, kMaxAction, DType::kFloat32)) {}

Eigen::VectorXd MountainCarContinuous::Observation() const {
  return Eigen::Vector2d(RoundToFloat32(position_), RoundToFloat32(velocity_));
}

void MountainCarContinuous::SetState(double position, double velocity) {
  position_ = position;
  velocity_ = velocity;
}

Eigen::VectorXd MountainCarContinuous::Reset(std::optional<std::uint64_t> seed) {
  if (seed) rng_.Seed(*seed);
  position_ = rng_.Uniform(-0.6, -0.4);
  velocity_ = 0.0;
  return Observation();
}

StepResult MountainCarContinuous::Step(const Eigen::VectorXd& action) {
  ValidateAction(action_space_, action, id());  // before anything is written
  double position = position_, velocity = velocity_;
  const double force = std::min(std::max(action(0), kMinAction), kMaxAction);

  velocity += force * kPower - 0.0025 * std::cos(3 * position);
  if (velocity > kMaxSpeed) velocity = kMaxSpeed;
  if (velocity < -kMaxSpeed) velocity = -kMaxSpeed;
  position += velocity;
  if (position > kMaxPosition) position = kMaxPosition;
  if (position < kMinPosition) position = kMinPosition;
  if (position == kMinPosition && velocity < 0) velocity = 0;

  const bool terminated = position >= kGoalPosition && velocity >= options_.goal_velocity;
  const double goal = terminated ? 100.0 : 0.0;
  const double ctrl = -(action(0) * action(0)) * 0.1;  // the unclipped action

  position_ = RoundToFloat32(position);  // the state is stored as float32
  velocity_ = RoundToFloat32(velocity);

  StepResult result;
  result.observation = Observation();
  result.reward = goal + ctrl;
  result.terminated = terminated;
  result.info = {{"reward_goal", goal}, {"reward_ctrl", ctrl}};
  return result;
}

namespace {

std::unique_ptr<Env> MakeMountainCarContinuous(OptionReader& reader) {
  MountainCarContinuousOptions options;
  options.Read(reader);
  return std::make_unique<MountainCarContinuous>(options);
}

}  // namespace

void RegisterMountainCarContinuous() {
  RegisterEnv({"MountainCarContinuous-v0", 999, 90.0, "classic", MakeMountainCarContinuous});
}

}  // namespace mnemo::envs
