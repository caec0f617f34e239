// ValueNorm: the running normaliser of the MAPPO critic's targets (specs/mpe-mappo.md §B5; the
// authors' onpolicy/utils/valuenorm.py at HEAD, which the Spread script uses), float32 state:
//   running mean m, running mean of squares s, debiasing term w, all 0 at the start;
//   statistics  μ = m / max(w, ε),  σ² = max(s / max(w, ε) − μ², var_floor)
//   normalise(x) = (x − μ)/σ,  de-normalise(y) = y·σ + μ
//   update(batch x): m ← β m + (1 − β) mean(x);  s ← β s + (1 − β) mean(x²);  w ← β w + (1 − β)
// with β = 0.99999, ε = 1e-5, var_floor = 0.01. So before any update μ = 0 and σ = 0.1
// (de-normalise multiplies by 0.1), and after the first update μ = mean(x) and σ² =
// max(var(x), 0.01) up to float rounding: w's 1 − β in m, s and w cancels. With β ≈ 1 the
// statistics track the all-time average of the batch statistics. MAPPO updates it inside the
// value loss of every mini-batch, on that mini-batch's returns, before normalising them (§B8);
// only value targets are normalised (not rewards or observations).
// Batch means are summed in double and rounded to float once; the updates are in float.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <iosfwd>
#include <string_view>

namespace mnemo::agents {

struct ValueNormOptions {
  double beta = 0.99999;    // β ∈ (0, 1): valuenorm.py's default
  double epsilon = 1e-5;    // ε > 0: the clamp of w
  double var_floor = 0.01;  // > 0: the clamp of σ² (1e-2 in valuenorm.py)
  // InvalidArgument("<field>.<member>: … (got …)").
  void Validate(std::string_view field = "mappo.value_norm") const;
};

class ValueNorm {
 public:
  explicit ValueNorm(ValueNormOptions options = {});

  const ValueNormOptions& options() const { return options_; }
  // One update with a batch of values (every entry; >= 1 of them, finite: InvalidArgument
  // "mappo.value_norm.batch" otherwise).
  void Update(const Eigen::Ref<const Eigen::MatrixXf>& batch);
  float mean() const;      // μ
  float variance() const;  // σ²
  float stddev() const;    // σ
  float Normalize(float x) const { return (x - mean()) / stddev(); }
  float Denormalize(float y) const { return y * stddev() + mean(); }
  std::int64_t updates() const { return updates_; }
  float running_mean() const { return m_; }
  float running_mean_sq() const { return s_; }
  float debiasing_term() const { return w_; }

  // m, s, w and the update count, bit-exact (record tag "MNEMO-VN" v1).
  void Save(std::ostream& out) const;
  void Load(std::istream& in);

 private:
  ValueNormOptions options_;
  float beta_, one_minus_beta_, eps_, floor_;
  float m_ = 0.0f, s_ = 0.0f, w_ = 0.0f;
  std::int64_t updates_ = 0;
};

}  // namespace mnemo::agents
