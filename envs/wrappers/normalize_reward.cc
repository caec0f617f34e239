#include "envs/wrappers/normalize_reward.h"

#include <cmath>
#include <istream>
#include <ostream>

#include "core/errors.h"

namespace mnemo::envs {
namespace {

constexpr char kNormalizeRewardName[] = "NormalizeReward statistics";

}  // namespace

NormalizeReward::NormalizeReward(std::unique_ptr<Env> inner, const NormalizeRewardOptions& options)
    : Wrapper(std::move(inner)), options_(options) {
  if (!(options.gamma >= 0.0 && options.gamma <= 1.0))
    ThrowInvalid("NormalizeReward.gamma",
                 "must be in [0, 1] (got " + FormatNumber(options.gamma) + ")");
  if (!(options.epsilon >= 0.0) || !std::isfinite(options.epsilon))
    ThrowInvalid("NormalizeReward.epsilon",
                 "must be finite and >= 0 (got " + FormatNumber(options.epsilon) + ")");
}

NormalizeReward::NormalizeReward(std::unique_ptr<Env> inner, double gamma, double epsilon)
    : NormalizeReward(std::move(inner), NormalizeRewardOptions{gamma, epsilon, true}) {}

StepResult NormalizeReward::Step(const Eigen::VectorXd& action) {
  StepResult result = inner_->Step(action);
  const bool done = result.terminated || (options_.reset_on_truncation && result.truncated);
  // R_t = R_{t−1} · γ · (1 − d_t) + r_t, in Gymnasium's order of operations.
  discounted_return_ = discounted_return_ * options_.gamma * (done ? 0.0 : 1.0) + result.reward;
  if (update_) return_rms_.Update(Eigen::VectorXd::Constant(1, discounted_return_));
  result.reward = result.reward / std::sqrt(return_rms_.var()(0) + options_.epsilon);  // r / σ
  return result;
}

void NormalizeReward::SaveStatistics(std::ostream& out) const {
  out << "normalize_reward 1\n";
  out << "return " << stats_io::FormatHex(discounted_return_) << "\n";
  return_rms_.Save(out);
}

void NormalizeReward::LoadStatistics(std::istream& in) {
  stats_io::ExpectHeader(in, kNormalizeRewardName, "normalize_reward");
  stats_io::ExpectKeyword(in, kNormalizeRewardName, "return");
  const double discounted_return = stats_io::ReadFinite(in, kNormalizeRewardName, "return");
  RunningMeanStd loaded = return_rms_;
  loaded.Load(in, kNormalizeRewardName);  // throws before anything changes
  return_rms_ = loaded;
  discounted_return_ = discounted_return;
}

}  // namespace mnemo::envs
