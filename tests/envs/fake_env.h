// A small deterministic env for the wrapper and vector-env tests: everything it does is known in
// closed form, it records the last action it was given, and it can end or fail on demand.
//   observation (3) = [s, t, last a_0]; s_0 ~ U(−1, 1) from its own Rng; t = steps taken
//   step: s ← 0.9 s + a_0 − 0.5 a_1;  reward = s + 0.25 · N(0, 1)  (the generator continues);
//   terminated when t == terminate_at (0: never); never truncates (wrap it in a TimeLimit).
//   info: reward_state = s, reward_noise = reward − s, t.
//   a_0 == kThrowRuntime throws std::runtime_error, a_0 == kThrowInvalid throws InvalidArgument
//   (both finite, so they pass ValidateAction: failures from inside the task).
#pragma once

#include <limits>
#include <stdexcept>
#include <string>

#include "core/errors.h"
#include "core/rng.h"
#include "envs/env.h"

namespace mnemo::envs::testing {

class FakeEnv : public Env {
 public:
  static constexpr double kThrowRuntime = 777.0;
  static constexpr double kThrowInvalid = 555.0;

  explicit FakeEnv(int terminate_at = 0)
      : terminate_at_(terminate_at),
        observation_space_(Space::Box(3,
                                      -std::numeric_limits<double>::infinity(),
                                      std::numeric_limits<double>::infinity(),
                                      DType::kFloat64)),
        action_space_(
            Space::Box(Eigen::Vector2d(-1.0, -2.0), Eigen::Vector2d(1.0, 3.0), DType::kFloat64)) {}

  std::string id() const override { return "Fake-v0"; }
  const Space& observation_space() const override { return observation_space_; }
  const Space& action_space() const override { return action_space_; }
  double dt() const override { return 0.05; }

  Eigen::VectorXd Reset(std::optional<std::uint64_t> seed = std::nullopt) override {
    if (seed) rng_.Seed(*seed);
    s_ = rng_.Uniform(-1.0, 1.0);
    t_ = 0;
    last_action_ = Eigen::VectorXd::Zero(2);
    return Observation();
  }

  StepResult Step(const Eigen::VectorXd& action) override {
    ValidateAction(action_space_, action, id());
    if (action(0) == kThrowRuntime) throw std::runtime_error("fake task failure");
    if (action(0) == kThrowInvalid) ThrowInvalid("Fake-v0 action[0]", "555 is not allowed");
    last_action_ = action;
    s_ = 0.9 * s_ + action(0) - 0.5 * action(1);
    ++t_;
    StepResult r;
    const double noise = 0.25 * rng_.Normal();
    r.reward = s_ + noise;
    r.terminated = terminate_at_ > 0 && t_ == terminate_at_;
    r.observation = Observation();
    r.info = {{"reward_state", s_}, {"reward_noise", noise}, {"t", t_}};
    return r;
  }

  const Eigen::VectorXd& last_action() const { return last_action_; }
  int steps() const { return t_; }

 private:
  Eigen::VectorXd Observation() const {
    return Eigen::Vector3d(s_, static_cast<double>(t_), last_action_(0));
  }

  int terminate_at_;
  Space observation_space_, action_space_;
  Rng rng_{0};
  double s_ = 0.0;
  int t_ = 0;
  Eigen::VectorXd last_action_ = Eigen::VectorXd::Zero(2);
};

}  // namespace mnemo::envs::testing
