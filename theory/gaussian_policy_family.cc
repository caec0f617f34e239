#include "theory/gaussian_policy_family.h"

#include <fmt/format.h>

#include <cmath>
#include <cstddef>
#include <string_view>
#include <utility>

#include "core/errors.h"

namespace mnemo::theory {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

void RequireSameShape(const GaussianPolicyTable& pi,
                      const GaussianPolicyTable& other,
                      std::string_view field) {
  if (other.mean.rows() != pi.mean.rows() || other.mean.cols() != pi.mean.cols())
    ThrowInvalid(field,
                 fmt::format("has {} states x {} action dims, expected {} x {}", other.mean.rows(),
                             other.mean.cols(), pi.mean.rows(), pi.mean.cols()));
}

}  // namespace

void GaussianPolicyTable::Validate() const {
  RequireNonEmpty(mean.rows(), "mean");
  RequireNonEmpty(mean.cols(), "mean");
  RequireFinite(mean, "mean");
  if (std.rows() != mean.rows() || std.cols() != mean.cols())
    ThrowInvalid("std", fmt::format("has shape {} x {}, expected {} x {} (the shape of mean)",
                                    std.rows(), std.cols(), mean.rows(), mean.cols()));
  RequireAllPositive(std, "std");
}

DiagGaussian GaussianPolicyTable::At(Index s) const {
  if (s < 0 || s >= num_states())
    ThrowInvalid("s", fmt::format("must be in [0, {}) (got {})", num_states(), s));
  return DiagGaussian{mean.row(s).transpose(), std.row(s).transpose()};  // (μ(s), σ(s))
}

GaussianPolicyTable GaussianPolicyTable::FromStates(const std::vector<DiagGaussian>& states) {
  if (states.empty()) ThrowInvalid("states", "must not be empty");
  const Index d = states.front().mean.size();
  GaussianPolicyTable pi{MatrixXd(static_cast<Index>(states.size()), d),
                         MatrixXd(static_cast<Index>(states.size()), d)};
  for (std::size_t s = 0; s < states.size(); ++s) {
    if (states[s].mean.size() != d || states[s].std.size() != d)
      ThrowInvalid("states", fmt::format("entry [{}] has dimension {} / {}, expected {}", s,
                                         states[s].mean.size(), states[s].std.size(), d));
    pi.mean.row(static_cast<Index>(s)) = states[s].mean.transpose();  // row s = μ(s)ᵀ
    pi.std.row(static_cast<Index>(s)) = states[s].std.transpose();    // row s = σ(s)ᵀ
  }
  pi.Validate();
  return pi;
}

GaussianPolicyTable GaussianPolicyTable::OneDimensional(const VectorXd& mean, const VectorXd& std) {
  GaussianPolicyTable pi{mean, std};  // S × 1 columns
  pi.Validate();
  return pi;
}

GaussianPolicyTable RandomGaussianPolicyTable(
    Index num_states, Index action_dim, Rng& rng, double mean_scale, double std_scale) {
  if (num_states < 1) ThrowInvalid("num_states", fmt::format("must be >= 1 (got {})", num_states));
  if (action_dim < 1) ThrowInvalid("action_dim", fmt::format("must be >= 1 (got {})", action_dim));
  RequireNonNegative(mean_scale, "mean_scale");
  RequirePositive(std_scale, "std_scale");
  GaussianPolicyTable pi{MatrixXd(num_states, action_dim), MatrixXd(num_states, action_dim)};
  for (Index s = 0; s < num_states; ++s)
    for (Index j = 0; j < action_dim; ++j) {
      pi.mean(s, j) = mean_scale * rng.Normal();                // μ ~ N(0, scale²)
      pi.std(s, j) = std_scale * std::exp(0.5 * rng.Normal());  // σ log-normal, > 0
    }
  pi.Validate();
  return pi;
}

VectorXd PerStateW2Squared(const GaussianPolicyTable& pi, const GaussianPolicyTable& pi_prime) {
  pi.Validate();
  pi_prime.Validate();
  RequireSameShape(pi, pi_prime, "pi_prime");
  // W₂²(s) = ‖μ(s) − μ'(s)‖² + ‖σ(s) − σ'(s)‖² (diagonal covariances commute).
  return (pi.mean - pi_prime.mean).rowwise().squaredNorm() +
         (pi.std - pi_prime.std).rowwise().squaredNorm();
}

double StateAveragedW2(const GaussianPolicyTable& pi,
                       const GaussianPolicyTable& pi_prime,
                       const VectorXd& state_distribution) {
  const VectorXd w2_sq = PerStateW2Squared(pi, pi_prime);
  RequireSize(state_distribution.size(), w2_sq.size(), "state_distribution");
  RequireProbabilityVector(state_distribution, "state_distribution");
  return std::sqrt(state_distribution.dot(w2_sq));  // W̄₂ = (Σ_s d_s W₂²(s))^{1/2}
}

double StateAveragedW2(const GaussianPolicyTable& pi, const GaussianPolicyTable& pi_prime) {
  const VectorXd w2_sq = PerStateW2Squared(pi, pi_prime);
  return std::sqrt(w2_sq.mean());  // d_s = 1/S
}

TargetContraction::TargetContraction(GaussianPolicyTable target, double modulus)
    : target_(std::move(target)), modulus_(modulus) {
  target_.Validate();
  if (!std::isfinite(modulus) || !(modulus >= 0.0 && modulus < 1.0))
    ThrowInvalid("modulus", fmt::format("must be in [0, 1) (got {})", FormatNumber(modulus)));
}

GaussianPolicyTable TargetContraction::Apply(const GaussianPolicyTable& pi) const {
  return ApplyPower(pi, 1);
}

GaussianPolicyTable TargetContraction::ApplyPower(const GaussianPolicyTable& pi, int k) const {
  pi.Validate();
  RequireSameShape(target_, pi, "pi");
  if (k < 0) ThrowInvalid("k", fmt::format("must be >= 0 (got {})", k));
  const double ck = std::pow(modulus_, k);  // c^k (c^0 = 1, also for c = 0)
  GaussianPolicyTable out;
  out.mean = target_.mean + ck * (pi.mean - target_.mean);  // μ ← μ* + c^k (μ − μ*)
  out.std = target_.std + ck * (pi.std - target_.std);      // σ ← σ* + c^k (σ − σ*)
  MNEMO_CHECK((out.std.array() > 0.0).all()) << "(1 − c^k)σ* + c^k σ > 0 for σ, σ* > 0";
  return out;
}

}  // namespace mnemo::theory
