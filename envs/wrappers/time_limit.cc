#include "envs/wrappers/time_limit.h"

#include "core/errors.h"

namespace mnemo::envs {

TimeLimit::TimeLimit(std::unique_ptr<Env> inner, int max_episode_steps)
    : Wrapper(std::move(inner)), max_episode_steps_(max_episode_steps) {
  if (max_episode_steps <= 0)
    ThrowInvalid("max_episode_steps",
                 "must be positive (got " + std::to_string(max_episode_steps) + ")");
}

Eigen::VectorXd TimeLimit::Reset(std::optional<std::uint64_t> seed) {
  elapsed_steps_ = 0;
  return inner_->Reset(seed);
}

StepResult TimeLimit::Step(const Eigen::VectorXd& action) {
  StepResult result = inner_->Step(action);  // throws before counting a rejected action
  ++elapsed_steps_;
  if (elapsed_steps_ >= max_episode_steps_) result.truncated = true;
  return result;
}

}  // namespace mnemo::envs
