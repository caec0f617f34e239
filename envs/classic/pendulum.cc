#include "envs/classic/pendulum.h"

#include <algorithm>
#include <cmath>

#include "core/errors.h"
#include "core/float32.h"
#include "envs/builtin_envs.h"
#include "envs/registry.h"

namespace mnemo::envs {

void PendulumOptions::Read(OptionReader& reader) {
  reader.Read("g", &g);
}

Pendulum::Pendulum(const PendulumOptions& options)
    : options_(options),
      observation_space_(Space::Box(Eigen::Vector3d(-1.0, -1.0, -kMaxSpeed),
                                    Eigen::Vector3d(1.0, 1.0, kMaxSpeed),
                                    DType::kFloat32)),
      action_space_(Space::Box(1, -kMaxTorque, kMaxTorque, DType::kFloat32)) {
  if (!std::isfinite(options.g))
    ThrowInvalid(id() + " option g", "must be finite (got " + FormatNumber(options.g) + ")");
}

double Pendulum::AngleNormalize(double x) {
  // Python's float %: fmod, then shifted by the divisor when the signs differ; a zero takes the
  // divisor's sign.
  const double two_pi = 2 * std::numbers::pi;
  double mod = std::fmod(x + std::numbers::pi, two_pi);
  if (mod != 0.0) {
    if (mod < 0.0) mod += two_pi;
  } else {
    mod = 0.0;
  }
  return mod - std::numbers::pi;
}

Eigen::VectorXd Pendulum::Observation() const {
  Eigen::VectorXd obs(3);
  obs << RoundToFloat32(std::cos(theta_)), RoundToFloat32(std::sin(theta_)),
      RoundToFloat32(theta_dot_);
  return obs;
}

void Pendulum::SetState(double theta, double theta_dot) {
  theta_ = theta;
  theta_dot_ = theta_dot;
}

Eigen::VectorXd Pendulum::Reset(std::optional<std::uint64_t> seed) {
  return Reset(seed, PendulumResetOptions{});
}

Eigen::VectorXd Pendulum::Reset(std::optional<std::uint64_t> seed,
                                const PendulumResetOptions& bounds) {
  if (!std::isfinite(bounds.x_init))
    ThrowInvalid(id() + " reset option x_init",
                 "must be finite (got " + FormatNumber(bounds.x_init) + ")");
  if (!std::isfinite(bounds.y_init))
    ThrowInvalid(id() + " reset option y_init",
                 "must be finite (got " + FormatNumber(bounds.y_init) + ")");
  if (seed) rng_.Seed(*seed);
  // high = [x_init, y_init], low = −high, one uniform draw per coordinate, θ first.
  theta_ = rng_.Uniform(-bounds.x_init, bounds.x_init);
  theta_dot_ = rng_.Uniform(-bounds.y_init, bounds.y_init);
  return Observation();
}

StepResult Pendulum::Step(const Eigen::VectorXd& action) {
  ValidateAction(action_space_, action, id());  // before anything is written
  const double g = options_.g, m = kMass, l = kLength, dt = kDt;
  const double th = theta_, thdot = theta_dot_;
  const double u = std::clamp(action(0), -kMaxTorque, kMaxTorque);

  // Costs on the pre-update state with the clipped torque.
  const double angle = AngleNormalize(th);
  const double angle_cost = angle * angle;
  const double speed_cost = 0.1 * (thdot * thdot);
  const double torque_cost = 0.001 * (u * u);
  const double costs = angle_cost + speed_cost + torque_cost;

  double new_thdot = thdot + (3 * g / (2 * l) * std::sin(th) + 3.0 / (m * (l * l)) * u) * dt;
  new_thdot = std::clamp(new_thdot, -kMaxSpeed, kMaxSpeed);
  theta_ = th + new_thdot * dt;
  theta_dot_ = new_thdot;

  StepResult result;
  result.observation = Observation();
  result.reward = -costs;
  result.terminated = false;
  result.info = {{"reward_angle", -angle_cost},
                 {"reward_speed", -speed_cost},
                 {"reward_torque", -torque_cost}};
  return result;
}

namespace {

std::unique_ptr<Env> MakePendulum(OptionReader& reader) {
  PendulumOptions options;
  options.Read(reader);
  return std::make_unique<Pendulum>(options);
}

}  // namespace

void RegisterPendulum() {
  RegisterEnv({"Pendulum-v1", 200, std::nullopt, "classic", MakePendulum});
}

}  // namespace mnemo::envs
