#include "reference/gaussian_barycenter.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "core/errors.h"

namespace mnemo {
namespace {

// Validates the retrieved set {N(μ_i, diag σ_i²)} and its weights w (eq. 14: Σ_i w_i = 1).
void ValidateComponents(const std::vector<DiagGaussian>& components,
                        const Eigen::VectorXd& weights,
                        std::string_view components_field,
                        std::string_view weights_field) {
  RequireNonEmpty(static_cast<Eigen::Index>(components.size()), components_field);
  const std::string first = fmt::format("{}[0]", components_field);
  components.front().Validate(first);
  for (std::size_t i = 1; i < components.size(); ++i)
    RequireSameDim(components.front(), components[i], first,
                   fmt::format("{}[{}]", components_field, i));
  RequireSize(weights.size(), static_cast<Eigen::Index>(components.size()), weights_field);
  RequireProbabilityVector(weights, weights_field);
}

}  // namespace

DiagGaussian GaussianBarycenter(const std::vector<DiagGaussian>& components,
                                const Eigen::VectorXd& weights) {
  ValidateComponents(components, weights, "components", "weights");
  const Eigen::Index d = components.front().dim();
  DiagGaussian barycenter{Eigen::VectorXd::Zero(d), Eigen::VectorXd::Zero(d)};
  for (std::size_t i = 0; i < components.size(); ++i) {
    const double w = weights(static_cast<Eigen::Index>(i));
    // μ_hist = Σ_i w_i μ_i (Alg. 3 line 18).
    barycenter.mean += w * components[i].mean;
    // σ_hist = Σ_i w_i σ_i, i.e. Σ^{1/2} = Σ_i w_i Σ_i^{1/2} (Agueh & Carlier fixed point).
    barycenter.std += w * components[i].std;
  }
  return barycenter;
}

void GaussianMixture::Validate(std::string_view field) const {
  ValidateComponents(components, weights, std::string(field) + ".components",
                     std::string(field) + ".weights");
}

Eigen::VectorXd GaussianMixture::Mean() const {
  Validate();
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(components.front().dim());
  // E = Σ_i w_i μ_i (eq. 14, first moment).
  for (std::size_t i = 0; i < components.size(); ++i)
    mean += weights(static_cast<Eigen::Index>(i)) * components[i].mean;
  return mean;
}

Eigen::VectorXd GaussianMixture::Variance() const {
  const Eigen::VectorXd mean = Mean();
  Eigen::VectorXd variance = Eigen::VectorXd::Zero(mean.size());
  // Var_j = Σ_i w_i (σ_ij² + μ_ij²) − E_j², computed as the equal Σ_i w_i (σ_ij² + (μ_ij − E_j)²)
  // (law of total variance), which has no cancellation and is ≥ min_i σ_ij² > 0.
  for (std::size_t i = 0; i < components.size(); ++i) {
    const DiagGaussian& c = components[i];
    variance += weights(static_cast<Eigen::Index>(i)) *
                (c.std.array().square() + (c.mean - mean).array().square()).matrix();
  }
  return variance;
}

DiagGaussian GaussianMixture::MomentMatched() const {
  // N(E, diag Var): the Gaussian with the mixture's first two moments.
  return DiagGaussian{Mean(), Variance().array().sqrt().matrix()};
}

double GaussianMixture::LogDensity(const Eigen::VectorXd& a) const {
  Validate();
  RequireSize(a.size(), components.front().dim(), "a");
  RequireFinite(a, "a");
  const double log_sqrt_2pi = 0.5 * std::log(2.0 * std::numbers::pi);
  // l_i = log w_i + log N(a; μ_i, diag σ_i²); components with w_i = 0 contribute nothing.
  Eigen::VectorXd log_terms(static_cast<Eigen::Index>(components.size()));
  double max_term = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < components.size(); ++i) {
    const Eigen::Index k = static_cast<Eigen::Index>(i);
    const DiagGaussian& c = components[i];
    if (weights(k) == 0.0) {
      log_terms(k) = -std::numeric_limits<double>::infinity();
      continue;
    }
    // log N(a; μ, diag σ²) = Σ_j [−log √(2π) − log σ_j − ((a_j − μ_j)/σ_j)²/2].
    const double log_normal = -static_cast<double>(a.size()) * log_sqrt_2pi -
                              c.std.array().log().sum() -
                              0.5 * ((a - c.mean).array() / c.std.array()).square().sum();
    log_terms(k) = std::log(weights(k)) + log_normal;
    if (log_terms(k) > max_term) max_term = log_terms(k);
  }
  // log Σ_i exp(l_i) = M + log Σ_i exp(l_i − M), M = max_i l_i (log-sum-exp; M finite since some
  // w_i > 0 and every l_i with w_i > 0 is finite).
  double sum = 0.0;
  for (Eigen::Index k = 0; k < log_terms.size(); ++k)
    if (weights(k) != 0.0) sum += std::exp(log_terms(k) - max_term);
  return max_term + std::log(sum);
}

GaussianMixture AggregateHistory(const std::vector<DiagGaussian>& components,
                                 const Eigen::VectorXd& weights,
                                 HistoryForm form) {
  switch (form) {
    case HistoryForm::kBarycenter:
      // B_t as a one-component mixture (weight 1).
      return GaussianMixture{Eigen::VectorXd::Ones(1), {GaussianBarycenter(components, weights)}};
    case HistoryForm::kMixture: {
      // ν_t = Σ_i w_i N(μ_i, diag σ_i²) (eq. 14).
      ValidateComponents(components, weights, "components", "weights");
      return GaussianMixture{weights, components};
    }
  }
  MNEMO_CHECK(false) << "unknown HistoryForm " << static_cast<int>(form);
}

const char* ToString(HistoryForm form) {
  switch (form) {
    case HistoryForm::kBarycenter:
      return "barycenter";
    case HistoryForm::kMixture:
      return "mixture";
  }
  MNEMO_CHECK(false) << "unknown HistoryForm " << static_cast<int>(form);
}

HistoryForm ParseHistoryForm(std::string_view name, std::string_view field) {
  if (name == "barycenter") return HistoryForm::kBarycenter;
  if (name == "mixture") return HistoryForm::kMixture;
  ThrowInvalid(field, fmt::format("must be \"barycenter\" or \"mixture\" (got \"{}\")", name));
}

}  // namespace mnemo
