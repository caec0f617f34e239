// Adam (Kingma & Ba 2015) exactly as torch.optim.Adam(amsgrad=False, weight_decay=0,
// maximize=False) updates a float32 parameter — torch 1.13's _single_tensor_adam, in its order:
//   t ← t + 1
//   m ← m·β₁ + (1 − β₁)·g                     exp_avg.mul_(β₁).add_(g, alpha=1−β₁)
//   v ← v·β₂ + ((1 − β₂)·g)·g                 exp_avg_sq.mul_(β₂).addcmul_(g, g, value=1−β₂)
//   c₁ = 1 − β₁ᵗ,  c₂ = 1 − β₂ᵗ                 (double, as Python computes them)
//   s = lr / c₁                               (double)
//   d = √v / √c₂ + ε                          (exp_avg_sq.sqrt() / bias_correction2_sqrt).add_(ε)
//   θ ← θ + ((−s)·m) / d                      param.addcdiv_(exp_avg, denom, value=−s)
// Element-wise work is in float with the scalars rounded to float once per step, as torch's CPU
// kernels do (torch may fuse a multiply-add where we do not: results agree to rounding, not bits).
// One Adam serves one flat parameter vector (Mlp::params()); Step does not allocate.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <iosfwd>
#include <string_view>

namespace mnemo::nn {

class Mlp;

struct AdamOptions {
  double learning_rate = 1e-3;  // torch's default lr (CleanRL's TD3/DDPG use 3e-4: set it there)
  double beta1 = 0.9;           // torch default
  double beta2 = 0.999;         // torch default
  double eps = 1e-8;            // torch default
  // lr > 0 finite, 0 <= β₁, β₂ < 1, ε >= 0 finite; InvalidArgument("<field>.<member>: …").
  void Validate(std::string_view field = "adam") const;
};

class Adam {
 public:
  Adam(Eigen::Index num_params, AdamOptions options);
  explicit Adam(const Mlp& net, AdamOptions options = {});

  // One update of θ with gradient g (both num_params long).
  void Step(Eigen::Ref<Eigen::VectorXf> params, const Eigen::Ref<const Eigen::VectorXf>& grads);
  void Step(Mlp& net);

  // The same step in two parts, for threads that share it (TD3Options::threads = 2): Advance
  // does t ← t + 1 and returns the step's float scalars; Apply updates the entries [begin, end)
  // of θ, m and v with them. Step = Apply(Advance(), …) on every entry; the update is per entry,
  // so any split into ranges gives Step's bits.
  struct StepScalars {
    float b1, one_minus_b1, b2, one_minus_b2;  // β₁, 1 − β₁, β₂, 1 − β₂
    float neg_step;                            // −s = −lr / c₁
    float c2_sqrt;                             // √c₂
    float eps;                                 // ε
  };
  StepScalars Advance();
  void Apply(const StepScalars& k,
             Eigen::Ref<Eigen::VectorXf> params,
             const Eigen::Ref<const Eigen::VectorXf>& grads,
             Eigen::Index begin,
             Eigen::Index end);

  const AdamOptions& options() const { return options_; }
  // For schedules (e.g. PPO's annealed lr); validated.
  void set_learning_rate(double lr);
  std::int64_t step_count() const { return step_; }
  const Eigen::VectorXf& exp_avg() const { return m_; }
  const Eigen::VectorXf& exp_avg_sq() const { return v_; }
  Eigen::Index num_params() const { return m_.size(); }

  // Options, t, m and v (serialize.h); Load checks the size (InvalidArgument "adam.size: …")
  // and restores the options too, as torch's load_state_dict restores its param_groups.
  void Save(std::ostream& out) const;
  void Load(std::istream& in);

 private:
  AdamOptions options_;
  std::int64_t step_ = 0;
  Eigen::VectorXf m_;  // first moment
  Eigen::VectorXf v_;  // second moment
};

}  // namespace mnemo::nn
