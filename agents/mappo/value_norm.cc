#include "agents/mappo/value_norm.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <istream>
#include <ostream>
#include <string>

#include "agents/buffers/record_tag.h"
#include "agents/nn/serialize.h"
#include "core/errors.h"

namespace mnemo::agents {
namespace {
constexpr char kValueNormMagic[] = "MNEMO-VN";
constexpr std::uint32_t kValueNormVersion = 1;
}  // namespace

void ValueNormOptions::Validate(std::string_view field) const {
  const std::string f(field);
  if (!(beta > 0.0 && beta < 1.0))
    ThrowInvalid(f + ".beta", fmt::format("must be in (0, 1) (got {})", beta));
  RequirePositive(epsilon, f + ".epsilon");
  RequirePositive(var_floor, f + ".var_floor");
}

ValueNorm::ValueNorm(ValueNormOptions options)
    : options_((options.Validate(), options)),
      beta_(static_cast<float>(options_.beta)),
      one_minus_beta_(static_cast<float>(1.0 - options_.beta)),
      eps_(static_cast<float>(options_.epsilon)),
      floor_(static_cast<float>(options_.var_floor)) {}

void ValueNorm::Update(const Eigen::Ref<const Eigen::MatrixXf>& batch) {
  const Eigen::Index n = batch.size();
  if (n < 1) ThrowInvalid("mappo.value_norm.batch", "is empty");
  double sum = 0.0, sum_sq = 0.0;
  for (Eigen::Index j = 0; j < batch.cols(); ++j)
    for (Eigen::Index i = 0; i < batch.rows(); ++i) {
      const double x = batch(i, j);
      sum += x;
      sum_sq += x * x;
    }
  if (!std::isfinite(sum) || !std::isfinite(sum_sq))
    ThrowInvalid("mappo.value_norm.batch", "holds a value that is not finite");
  const auto mean = static_cast<float>(sum / static_cast<double>(n));        // mean(x)
  const auto mean_sq = static_cast<float>(sum_sq / static_cast<double>(n));  // mean(x²)
  m_ = m_ * beta_ + mean * one_minus_beta_;     // m ← β m + (1 − β) mean(x)
  s_ = s_ * beta_ + mean_sq * one_minus_beta_;  // s ← β s + (1 − β) mean(x²)
  w_ = w_ * beta_ + one_minus_beta_;            // w ← β w + (1 − β)
  ++updates_;
}

float ValueNorm::mean() const {
  return m_ / std::max(w_, eps_);  // μ = m / max(w, ε)
}

float ValueNorm::variance() const {
  const float mu = mean();
  return std::max(s_ / std::max(w_, eps_) - mu * mu, floor_);  // σ² = max(s/max(w, ε) − μ², floor)
}

float ValueNorm::stddev() const {
  return std::sqrt(variance());
}

void ValueNorm::Save(std::ostream& out) const {
  WriteRecordTag(out, kValueNormMagic, kValueNormVersion);
  nn::BinaryWriter w(out);
  const float state[3] = {m_, s_, w_};
  w.F32s(state, 3);
  w.I64(updates_);
}

void ValueNorm::Load(std::istream& in) {
  ReadRecordTag(in, kValueNormMagic, kValueNormVersion, "mappo.value_norm");
  nn::BinaryReader r(in);
  float state[3];
  r.F32s(state, 3, "mappo.value_norm.state");
  const std::int64_t updates = r.I64("mappo.value_norm.updates");
  if (updates < 0)
    ThrowInvalid("mappo.value_norm.updates", fmt::format("must be >= 0 (got {})", updates));
  m_ = state[0];
  s_ = state[1];
  w_ = state[2];
  updates_ = updates;
}

}  // namespace mnemo::agents
