#include "envs/classic/cart_pole.h"

#include <cmath>
#include <limits>
#include <numbers>

#include "core/errors.h"
#include "core/float32.h"
#include "envs/builtin_envs.h"
#include "envs/registry.h"

namespace mnemo::envs {

void CartPoleOptions::Read(OptionReader& reader) {
  reader.Read("sutton_barto_reward", &sutton_barto_reward);
  reader.Read("kinematics_integrator", &kinematics_integrator);
}

double CartPole::ThetaThreshold() {
  return 12 * 2 * std::numbers::pi / 360;
}

CartPole::CartPole(const CartPoleOptions& options)
    : options_(options), action_space_(Space::Discrete(2)) {
  if (options.version != 0 && options.version != 1)
    ThrowInvalid("CartPole version",
                 "must be 0 or 1 (got " + std::to_string(options.version) + ")");
  if (options.kinematics_integrator == "euler") {
    euler_ = true;
  } else if (options.kinematics_integrator == "semi-implicit") {
    euler_ = false;
  } else {
    ThrowInvalid(
        id() + " option kinematics_integrator",
        "expected 'euler' or 'semi-implicit' (got '" + options.kinematics_integrator + "')");
  }
  const double inf = std::numeric_limits<double>::infinity();
  const Eigen::Vector4d high(kXThreshold * 2, inf, ThetaThreshold() * 2, inf);
  observation_space_ = Space::Box(-high, high, DType::kFloat32);
}

Eigen::VectorXd CartPole::Observation() const {
  return RoundToFloat32(Eigen::VectorXd(state_));
}

Eigen::VectorXd CartPole::Reset(std::optional<std::uint64_t> seed) {
  if (seed) rng_.Seed(*seed);
  for (int i = 0; i < 4; ++i) state_(i) = rng_.Uniform(-0.05, 0.05);
  return Observation();
}

StepResult CartPole::Step(const Eigen::VectorXd& action) {
  ValidateAction(action_space_, action, id());  // 0 or 1 only; before anything is written
  double x = state_(0), x_dot = state_(1), theta = state_(2), theta_dot = state_(3);
  const double force = action(0) == 1.0 ? kForceMag : -kForceMag;
  const double costheta = std::cos(theta), sintheta = std::sin(theta);

  const double temp = (force + kPoleMassLength * (theta_dot * theta_dot) * sintheta) / kTotalMass;
  const double thetaacc = (kGravity * sintheta - costheta * temp) /
                          (kLength * (4.0 / 3.0 - kMassPole * (costheta * costheta) / kTotalMass));
  const double xacc = temp - kPoleMassLength * thetaacc * costheta / kTotalMass;

  if (euler_) {
    x = x + kTau * x_dot;
    x_dot = x_dot + kTau * xacc;
    theta = theta + kTau * theta_dot;
    theta_dot = theta_dot + kTau * thetaacc;
  } else {  // semi-implicit Euler
    x_dot = x_dot + kTau * xacc;
    x = x + kTau * x_dot;
    theta_dot = theta_dot + kTau * thetaacc;
    theta = theta + kTau * theta_dot;
  }
  state_ << x, x_dot, theta, theta_dot;

  const double theta_threshold = ThetaThreshold();
  const bool terminated =
      x < -kXThreshold || x > kXThreshold || theta < -theta_threshold || theta > theta_threshold;

  StepResult result;
  result.observation = Observation();
  if (options_.sutton_barto_reward)
    result.reward = terminated ? -1.0 : 0.0;
  else
    result.reward = 1.0;
  result.terminated = terminated;
  return result;
}

namespace {

std::unique_ptr<Env> MakeCartPole(OptionReader& reader, int version) {
  CartPoleOptions options;
  options.version = version;
  options.Read(reader);
  return std::make_unique<CartPole>(options);
}

}  // namespace

void RegisterCartPole() {
  RegisterEnv(
      {"CartPole-v1", 500, 475.0, "classic", [](OptionReader& r) { return MakeCartPole(r, 1); }});
  RegisterEnv(
      {"CartPole-v0", 200, 195.0, "classic", [](OptionReader& r) { return MakeCartPole(r, 0); }});
}

}  // namespace mnemo::envs
