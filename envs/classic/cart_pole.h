// CartPole-v1 and CartPole-v0 (specs/gymnasium-envs.md §16.3, §17.3.3). No MuJoCo.
//   state      [x, ẋ, θ, θ̇], float64 (θ = 0 upright).
//   observation (4, float32) = the state cast to float32; bounds ±4.8, ±inf, ±0.418879 (24°), ±inf.
//   action     Discrete(2) as a 1-vector: 0 → F = −10, 1 → F = +10. Anything else (out of range,
//              non-integral, non-finite, wrong size) throws InvalidArgument, state untouched.
//   dynamics   g 9.8, m_cart 1, m_pole 0.1, M = 1.1, l = 0.5 (half length), m_pole·l, τ = 0.02:
//              tmp = (F + m_p·l·θ̇²·sin θ)/M;
//              θ̈ = (g·sin θ − cos θ·tmp) / (l·(4/3 − m_p·cos²θ/M)); ẍ = tmp − m_p·l·θ̈·cos θ/M;
//              explicit Euler (default): x += τẋ, ẋ += τẍ, θ += τθ̇, θ̇ += τθ̈, all with the old
//              values; kinematics_integrator = "semi-implicit" updates each velocity first.
//   terminated x < −2.4 or x > 2.4 or θ < −12° or θ > 12° (strict), on the post-step state.
//   reward     +1 on every step, the terminating one included; sutton_barto_reward = true: 0 per
//              step and −1 on the terminating step.
//   reset      all four ~ U(−0.05, 0.05).
//   limits     v1: TimeLimit 500, reward_threshold 475; v0: 200, 195 (same dynamics).
// Options: sutton_barto_reward (false); kinematics_integrator ("euler" or "semi-implicit": an
// attribute of Gymnasium's CartPoleEnv, exposed here as an option).
// info: none (the reward is a single term).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>

#include "core/rng.h"
#include "envs/env.h"
#include "envs/options.h"

namespace mnemo::envs {

struct CartPoleOptions {
  int version = 1;  // 0 or 1: only the id and the registry's limits differ
  bool sutton_barto_reward = false;
  std::string kinematics_integrator = "euler";

  void Read(OptionReader& reader);
};

class CartPole : public Env {
 public:
  static constexpr double kGravity = 9.8;
  static constexpr double kMassCart = 1.0;
  static constexpr double kMassPole = 0.1;
  static constexpr double kTotalMass = kMassPole + kMassCart;
  static constexpr double kLength = 0.5;  // half the pole's length
  static constexpr double kPoleMassLength = kMassPole * kLength;
  static constexpr double kForceMag = 10.0;
  static constexpr double kTau = 0.02;
  static constexpr double kXThreshold = 2.4;
  static double ThetaThreshold();  // 12° = 12·2π/360 rad

  explicit CartPole(const CartPoleOptions& options = {});

  std::string id() const override { return options_.version == 0 ? "CartPole-v0" : "CartPole-v1"; }
  const Space& observation_space() const override { return observation_space_; }
  const Space& action_space() const override { return action_space_; }
  double dt() const override { return kTau; }

  Eigen::VectorXd Reset(std::optional<std::uint64_t> seed = std::nullopt) override;
  StepResult Step(const Eigen::VectorXd& action) override;

  // [x, ẋ, θ, θ̇] in float64.
  const Eigen::Vector4d& state() const { return state_; }
  void SetState(const Eigen::Vector4d& state) { state_ = state; }
  Eigen::VectorXd Observation() const;
  const CartPoleOptions& options() const { return options_; }

 private:
  CartPoleOptions options_;
  bool euler_ = true;
  Space observation_space_, action_space_;
  Rng rng_;
  Eigen::Vector4d state_ = Eigen::Vector4d::Zero();
};

}  // namespace mnemo::envs
