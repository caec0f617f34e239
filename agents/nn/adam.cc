#include "agents/nn/adam.h"

#include <cmath>
#include <string>

#include "agents/nn/elementwise.h"
#include "agents/nn/mlp.h"
#include "agents/nn/serialize.h"
#include "core/errors.h"

namespace mnemo::nn {

void AdamOptions::Validate(std::string_view field) const {
  const std::string f(field);
  RequirePositive(learning_rate, f + ".learning_rate");
  RequireFinite(beta1, f + ".beta1");
  RequireFinite(beta2, f + ".beta2");
  if (!(beta1 >= 0.0 && beta1 < 1.0))
    ThrowInvalid(f + ".beta1", "must be in [0, 1) (got " + FormatNumber(beta1) + ")");
  if (!(beta2 >= 0.0 && beta2 < 1.0))
    ThrowInvalid(f + ".beta2", "must be in [0, 1) (got " + FormatNumber(beta2) + ")");
  RequireNonNegative(eps, f + ".eps");
}

Adam::Adam(Eigen::Index num_params, AdamOptions options) : options_(options) {
  options_.Validate();
  MNEMO_CHECK(num_params >= 0) << "negative parameter count";
  m_ = Eigen::VectorXf::Zero(num_params);
  v_ = Eigen::VectorXf::Zero(num_params);
}

Adam::Adam(const Mlp& net, AdamOptions options) : Adam(net.num_params(), options) {}

void Adam::set_learning_rate(double lr) {
  RequirePositive(lr, "adam.learning_rate");
  options_.learning_rate = lr;
}

void Adam::Step(Eigen::Ref<Eigen::VectorXf> params,
                const Eigen::Ref<const Eigen::VectorXf>& grads) {
  MNEMO_CHECK(params.size() == m_.size() && grads.size() == m_.size())
      << "Adam::Step: " << params.size() << " params, " << grads.size() << " grads, state for "
      << m_.size();
  Apply(Advance(), params, grads, 0, m_.size());
}

Adam::StepScalars Adam::Advance() {
  ++step_;  // t ← t + 1
  const double t = static_cast<double>(step_);
  const double c1 = 1.0 - std::pow(options_.beta1, t);  // c₁ = 1 − β₁ᵗ
  const double c2 = 1.0 - std::pow(options_.beta2, t);  // c₂ = 1 − β₂ᵗ
  StepScalars k;
  k.neg_step = static_cast<float>(-(options_.learning_rate / c1));  // −s = −lr/c₁
  k.c2_sqrt = static_cast<float>(std::sqrt(c2));                    // √c₂
  k.b1 = static_cast<float>(options_.beta1);
  k.one_minus_b1 = static_cast<float>(1.0 - options_.beta1);
  k.b2 = static_cast<float>(options_.beta2);
  k.one_minus_b2 = static_cast<float>(1.0 - options_.beta2);
  k.eps = static_cast<float>(options_.eps);
  return k;
}

void Adam::Apply(const StepScalars& k,
                 Eigen::Ref<Eigen::VectorXf> params,
                 const Eigen::Ref<const Eigen::VectorXf>& grads,
                 Eigen::Index begin,
                 Eigen::Index end) {
  MNEMO_CHECK(params.size() == m_.size() && grads.size() == m_.size() && 0 <= begin &&
              begin <= end && end <= m_.size())
      << "Adam::Apply: entries [" << begin << ", " << end << ") of " << params.size() << " params, "
      << grads.size() << " grads, state for " << m_.size();
  // m ← m β₁ + (1 − β₁) g;  v ← v β₂ + ((1 − β₂) g) g;  θ ← θ + (−s m) / (√v/√c₂ + ε)
  elementwise::AdamUpdate(params.data() + begin, grads.data() + begin, m_.data() + begin,
                          v_.data() + begin, static_cast<std::size_t>(end - begin), k.b1,
                          k.one_minus_b1, k.b2, k.one_minus_b2, k.neg_step, k.c2_sqrt, k.eps);
}

void Adam::Step(Mlp& net) {
  Step(net.params(), net.grads());
}

void Adam::Save(std::ostream& out) const {
  BinaryWriter w(out);
  w.Header(RecordKind::kAdam);
  w.F64(options_.learning_rate);
  w.F64(options_.beta1);
  w.F64(options_.beta2);
  w.F64(options_.eps);
  w.I64(step_);
  w.U64(static_cast<std::uint64_t>(m_.size()));
  w.F32s(m_.data(), static_cast<std::size_t>(m_.size()));
  w.F32s(v_.data(), static_cast<std::size_t>(v_.size()));
}

void Adam::Load(std::istream& in) {
  BinaryReader r(in);
  r.Header(RecordKind::kAdam, "adam");
  AdamOptions options;
  options.learning_rate = r.F64("adam.learning_rate");
  options.beta1 = r.F64("adam.beta1");
  options.beta2 = r.F64("adam.beta2");
  options.eps = r.F64("adam.eps");
  options.Validate("adam");
  const std::int64_t step = r.I64("adam.step");
  if (step < 0) ThrowInvalid("adam.step", "must be >= 0 (got " + std::to_string(step) + ")");
  r.ExpectU64(static_cast<std::uint64_t>(m_.size()), "adam.size", "this optimiser");
  Eigen::VectorXf m(m_.size()), v(v_.size());
  r.F32s(m.data(), static_cast<std::size_t>(m.size()), "adam.exp_avg");
  r.F32s(v.data(), static_cast<std::size_t>(v.size()), "adam.exp_avg_sq");
  // Commit only once everything has been read and checked.
  options_ = options;
  step_ = step;
  m_.swap(m);
  v_.swap(v);
}

}  // namespace mnemo::nn
