#include "agents/ppo/diag_gaussian_policy.h"

#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "agents/nn/init.h"
#include "core/errors.h"

namespace mnemo::agents {
namespace {

// ½ log 2π, the Gaussian's normalising constant per dimension.
const float kHalfLog2Pi = static_cast<float>(0.5 * std::log(2.0 * std::numbers::pi));

nn::MlpOptions MeanNetOptions(const DiagGaussianPolicyOptions& o) {
  nn::MlpOptions m;
  m.input_dim = o.obs_dim;
  m.hidden = o.hidden;
  m.output_dim = o.action_dim;
  m.activation = o.activation;
  m.head = o.mean_head;
  m.conv = o.conv;
  return m;
}

}  // namespace

void DiagGaussianPolicyOptions::Validate(std::string_view field) const {
  const std::string f(field);
  if (obs_dim < 1)
    ThrowInvalid(f + ".obs_dim", "must be >= 1 (got " + std::to_string(obs_dim) + ")");
  if (action_dim < 1)
    ThrowInvalid(f + ".action_dim", "must be >= 1 (got " + std::to_string(action_dim) + ")");
  if (mean_head == nn::OutputHead::kScaledTanh)
    ThrowInvalid(f + ".mean_head", "must be identity or tanh (got scaled_tanh)");
  RequirePositive(initial_std, f + ".initial_std");
  MeanNetOptions(*this).Validate(f + ".mean_net");
}

void DiagGaussianLogProb(const Eigen::Ref<const Eigen::MatrixXf>& mean,
                         const Eigen::Ref<const Eigen::VectorXf>& log_std,
                         const Eigen::Ref<const Eigen::MatrixXf>& actions,
                         Eigen::Ref<Eigen::MatrixXf> log_prob) {
  MNEMO_CHECK(mean.rows() == log_std.size() && actions.rows() == mean.rows() &&
              actions.cols() == mean.cols() && log_prob.rows() == 1 &&
              log_prob.cols() == mean.cols());
  const Eigen::Index d = mean.rows();
  for (Eigen::Index i = 0; i < mean.cols(); ++i) {
    float sum = 0.0f;
    for (Eigen::Index j = 0; j < d; ++j) {
      const float sigma = std::exp(log_std[j]);       // σ_j = exp ℓ_j
      const float diff = actions(j, i) - mean(j, i);  // a − μ
      // −(a − μ)² / (2σ²) − ℓ − ½ log 2π
      sum += -(diff * diff) / (2.0f * (sigma * sigma)) - log_std[j] - kHalfLog2Pi;
    }
    log_prob(0, i) = sum;
  }
}

float DiagGaussianEntropy(const Eigen::Ref<const Eigen::VectorXf>& log_std) {
  float h = 0.0f;
  for (Eigen::Index j = 0; j < log_std.size(); ++j) h += 0.5f + kHalfLog2Pi + log_std[j];
  return h;  // Σ_j ½ + ½ log 2π + ℓ_j
}

void DiagGaussianBackward(const Eigen::Ref<const Eigen::MatrixXf>& mean,
                          const Eigen::Ref<const Eigen::VectorXf>& log_std,
                          const Eigen::Ref<const Eigen::MatrixXf>& actions,
                          const Eigen::Ref<const Eigen::MatrixXf>& dlog_prob,
                          const Eigen::Ref<const Eigen::MatrixXf>& dentropy,
                          Eigen::Ref<Eigen::MatrixXf> dmean,
                          Eigen::Ref<Eigen::VectorXf> dlog_std) {
  const Eigen::Index d = mean.rows();
  const Eigen::Index b = mean.cols();
  MNEMO_CHECK(log_std.size() == d && actions.rows() == d && actions.cols() == b &&
              dlog_prob.cols() == b && dentropy.cols() == b && dmean.rows() == d &&
              dmean.cols() == b && dlog_std.size() == d);
  dlog_std.setZero();
  for (Eigen::Index j = 0; j < d; ++j) {
    const float sigma = std::exp(log_std[j]);
    const float inv_var = 1.0f / (sigma * sigma);  // 1/σ²
    float g = 0.0f;
    for (Eigen::Index i = 0; i < b; ++i) {
      const float diff = actions(j, i) - mean(j, i);
      const float w = dlog_prob(0, i);
      dmean(j, i) = w * diff * inv_var;                          // w (a − μ)/σ²
      g += w * (diff * diff * inv_var - 1.0f) + dentropy(0, i);  // w ((a − μ)²/σ² − 1) + e
    }
    dlog_std[j] = g;
  }
}

void DiagGaussianSample(const Eigen::Ref<const Eigen::MatrixXf>& mean,
                        const Eigen::Ref<const Eigen::VectorXf>& log_std,
                        Rng& rng,
                        Eigen::Ref<Eigen::MatrixXf> actions) {
  MNEMO_CHECK(mean.rows() == log_std.size() && actions.rows() == mean.rows() &&
              actions.cols() == mean.cols());
  for (Eigen::Index i = 0; i < mean.cols(); ++i)
    for (Eigen::Index j = 0; j < mean.rows(); ++j)
      actions(j, i) = mean(j, i) + std::exp(log_std[j]) * static_cast<float>(rng.Normal());
}

DiagGaussianPolicy::DiagGaussianPolicy(DiagGaussianPolicyOptions options)
    : options_((options.Validate(), std::move(options))),
      mean_net_(MeanNetOptions(options_)),
      log_std_(Eigen::VectorXf::Constant(options_.action_dim,
                                         static_cast<float>(std::log(options_.initial_std)))),
      log_std_grad_(Eigen::VectorXf::Zero(options_.action_dim)) {}

void DiagGaussianPolicy::InitOrthogonal(double hidden_gain, double output_gain, Rng& rng) {
  nn::InitOrthogonal(mean_net_, hidden_gain, output_gain, 0.0f, rng);
  log_std_.setConstant(static_cast<float>(std::log(options_.initial_std)));
}

}  // namespace mnemo::agents
