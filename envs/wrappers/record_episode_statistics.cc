#include "envs/wrappers/record_episode_statistics.h"

#include "core/errors.h"

namespace mnemo::envs {

RecordEpisodeStatistics::RecordEpisodeStatistics(std::unique_ptr<Env> inner, int buffer_length)
    : Wrapper(std::move(inner)), buffer_length_(buffer_length) {
  if (buffer_length <= 0)
    ThrowInvalid("RecordEpisodeStatistics.buffer_length",
                 "must be positive (got " + std::to_string(buffer_length) + ")");
}

Eigen::VectorXd RecordEpisodeStatistics::Reset(std::optional<std::uint64_t> seed) {
  Eigen::VectorXd observation = inner_->Reset(seed);
  episode_return_ = 0.0;
  episode_length_ = 0;
  return observation;
}

StepResult RecordEpisodeStatistics::Step(const Eigen::VectorXd& action) {
  StepResult result = inner_->Step(action);  // a rejected action throws before counting
  episode_return_ += result.reward;
  ++episode_length_;
  if (result.terminated || result.truncated) {
    for (const char* key : {"episode_return", "episode_length", "episode_time"})
      if (result.info.count(key))
        ThrowInvalid("RecordEpisodeStatistics",
                     std::string("info already holds \"") + key + "\" (wrapped twice?)");
    result.info["episode_return"] = episode_return_;
    result.info["episode_length"] = episode_length_;
    result.info["episode_time"] = episode_length_ * dt();  // simulated seconds
    return_queue_.push_back(episode_return_);
    length_queue_.push_back(episode_length_);
    if (static_cast<int>(return_queue_.size()) > buffer_length_) {
      return_queue_.pop_front();
      length_queue_.pop_front();
    }
    ++episode_count_;
  }
  return result;
}

}  // namespace mnemo::envs
