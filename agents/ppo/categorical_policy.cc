#include "agents/ppo/categorical_policy.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "agents/nn/init.h"
#include "core/errors.h"

namespace mnemo::agents {
namespace {

nn::MlpOptions LogitsNetOptions(const CategoricalPolicyOptions& o) {
  nn::MlpOptions m;
  m.input_dim = o.obs_dim;
  m.hidden = o.hidden;
  m.output_dim = o.num_actions;
  m.activation = o.activation;
  m.conv = o.conv;
  return m;
}

}  // namespace

void CategoricalPolicyOptions::Validate(std::string_view field) const {
  const std::string f(field);
  if (obs_dim < 1)
    ThrowInvalid(f + ".obs_dim", "must be >= 1 (got " + std::to_string(obs_dim) + ")");
  if (num_actions < 2)
    ThrowInvalid(f + ".num_actions", "must be >= 2 (got " + std::to_string(num_actions) + ")");
  LogitsNetOptions(*this).Validate(f + ".logits_net");
}

void CategoricalLogSoftmax(const Eigen::Ref<const Eigen::MatrixXf>& logits,
                           Eigen::Ref<Eigen::MatrixXf> log_softmax) {
  MNEMO_CHECK(log_softmax.rows() == logits.rows() && log_softmax.cols() == logits.cols());
  const Eigen::Index n = logits.rows();
  for (Eigen::Index i = 0; i < logits.cols(); ++i) {
    float m = logits(0, i);  // M = max_k z_k
    for (Eigen::Index k = 1; k < n; ++k) m = std::max(m, logits(k, i));
    float sum = 0.0f;  // Σ_k exp(z_k − M)
    for (Eigen::Index k = 0; k < n; ++k) sum += std::exp(logits(k, i) - m);
    const float lse = m + std::log(sum);                                          // log Σ exp z
    for (Eigen::Index k = 0; k < n; ++k) log_softmax(k, i) = logits(k, i) - lse;  // ls_k
  }
}

void CategoricalLogProb(const Eigen::Ref<const Eigen::MatrixXf>& log_softmax,
                        const Eigen::Ref<const Eigen::MatrixXf>& actions,
                        Eigen::Ref<Eigen::MatrixXf> log_prob,
                        std::string_view field) {
  MNEMO_CHECK(actions.rows() == 1 && actions.cols() == log_softmax.cols() && log_prob.rows() == 1 &&
              log_prob.cols() == log_softmax.cols());
  const auto n = static_cast<float>(log_softmax.rows());
  for (Eigen::Index i = 0; i < log_softmax.cols(); ++i) {
    const float a = actions(0, i);
    if (!(a >= 0.0f && a < n && a == std::floor(a)))
      ThrowInvalid(std::string(field) + "(0, " + std::to_string(i) + ")",
                   "must be an action index in [0, " + std::to_string(log_softmax.rows()) +
                       ") (got " + FormatNumber(a) + ")");
    log_prob(0, i) = log_softmax(static_cast<Eigen::Index>(a), i);  // ls_a
  }
}

void CategoricalEntropy(const Eigen::Ref<const Eigen::MatrixXf>& log_softmax,
                        Eigen::Ref<Eigen::MatrixXf> entropy) {
  MNEMO_CHECK(entropy.rows() == 1 && entropy.cols() == log_softmax.cols());
  for (Eigen::Index i = 0; i < log_softmax.cols(); ++i) {
    float h = 0.0f;
    for (Eigen::Index k = 0; k < log_softmax.rows(); ++k) {
      const float p = std::exp(log_softmax(k, i));
      if (p > 0.0f) h -= p * log_softmax(k, i);  // −Σ p_k ls_k
    }
    entropy(0, i) = h;
  }
}

void CategoricalBackward(const Eigen::Ref<const Eigen::MatrixXf>& log_softmax,
                         const Eigen::Ref<const Eigen::MatrixXf>& entropy,
                         const Eigen::Ref<const Eigen::MatrixXf>& actions,
                         const Eigen::Ref<const Eigen::MatrixXf>& dlog_prob,
                         const Eigen::Ref<const Eigen::MatrixXf>& dentropy,
                         Eigen::Ref<Eigen::MatrixXf> dlogits) {
  const Eigen::Index b = log_softmax.cols();
  MNEMO_CHECK(entropy.cols() == b && actions.cols() == b && dlog_prob.cols() == b &&
              dentropy.cols() == b && dlogits.rows() == log_softmax.rows() && dlogits.cols() == b);
  for (Eigen::Index i = 0; i < b; ++i) {
    const auto a = static_cast<Eigen::Index>(actions(0, i));
    const float w = dlog_prob(0, i);
    const float e = dentropy(0, i);
    const float h = entropy(0, i);
    for (Eigen::Index k = 0; k < log_softmax.rows(); ++k) {
      const float ls = log_softmax(k, i);
      const float p = std::exp(ls);
      const float onehot = k == a ? 1.0f : 0.0f;
      // ∂/∂z_k: w ([k = a] − p_k) − e p_k (ls_k + H); a p_k = 0 term adds nothing
      const float ent_term = p > 0.0f ? e * (p * (ls + h)) : 0.0f;
      dlogits(k, i) = w * (onehot - p) - ent_term;
    }
  }
}

void CategoricalSample(const Eigen::Ref<const Eigen::MatrixXf>& log_softmax,
                       Rng& rng,
                       Eigen::Ref<Eigen::MatrixXf> actions) {
  MNEMO_CHECK(actions.rows() == 1 && actions.cols() == log_softmax.cols());
  const Eigen::Index n = log_softmax.rows();
  for (Eigen::Index i = 0; i < log_softmax.cols(); ++i) {
    const double u = rng.Uniform01();
    double cdf = 0.0;
    Eigen::Index pick = -1;
    Eigen::Index last_positive = 0;
    for (Eigen::Index k = 0; k < n; ++k) {
      const double p = std::exp(static_cast<double>(log_softmax(k, i)));
      if (p > 0.0) last_positive = k;
      cdf += p;
      if (pick < 0 && cdf > u) pick = k;
    }
    // Rounding can leave Σ p a little below u: take the last action of positive probability.
    if (pick < 0) pick = last_positive;
    actions(0, i) = static_cast<float>(pick);
  }
}

int CategoricalArgmax(const Eigen::Ref<const Eigen::VectorXf>& logits) {
  int best = 0;
  for (Eigen::Index k = 1; k < logits.size(); ++k)
    if (logits[k] > logits[best]) best = static_cast<int>(k);
  return best;
}

CategoricalPolicy::CategoricalPolicy(CategoricalPolicyOptions options)
    : options_((options.Validate(), std::move(options))), logits_net_(LogitsNetOptions(options_)) {}

void CategoricalPolicy::InitOrthogonal(double hidden_gain, double output_gain, Rng& rng) {
  nn::InitOrthogonal(logits_net_, hidden_gain, output_gain, 0.0f, rng);
}

}  // namespace mnemo::agents
