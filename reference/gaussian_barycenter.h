// The history distribution of Mnemo-π. The paper gives two incompatible forms, both implemented:
//
//   kBarycenter (Alg. 3 line 18; App. C's B_t): the W_2 barycentre of N(μ_i, diag σ_i²) with
//       weights w_i, which for diagonal Gaussians is the Gaussian
//           μ_hist = Σ_i w_i μ_i,   σ_hist = Σ_i w_i σ_i
//       (commuting covariances: the fixed-point equation Σ = Σ_i w_i (Σ^{1/2} Σ_i Σ^{1/2})^{1/2}
//       of Agueh & Carlier 2011 is solved by Σ^{1/2} = Σ_i w_i Σ_i^{1/2}).
//   kMixture (eq. 14; App. C's ν_t): π^hist = Σ_i w_i N(μ_i, diag σ_i²), a Gaussian mixture —
//       not a Gaussian in general; its moments are
//           E = Σ_i w_i μ_i,   Var_j = Σ_i w_i (σ_ij² + μ_ij²) − E_j².
// Default: kBarycenter (it is what Alg. 3 computes and what the prox of eq. 15 can take in closed
// form). Preconditions: weights a probability vector (every entry >= 0, |Σ w − 1| <= 1e-9: the
// rule of kProbabilitySumTolerance in core/errors.h, so float32 weights must be renormalised in
// double first), one dimension for all.
#pragma once

#include <Eigen/Core>
#include <string_view>
#include <vector>

#include "reference/diag_gaussian.h"

namespace mnemo {

enum class HistoryForm { kBarycenter, kMixture };

// The W_2 barycentre (closed form above).
DiagGaussian GaussianBarycenter(const std::vector<DiagGaussian>& components,
                                const Eigen::VectorXd& weights);

// The mixture of eq. 14.
struct GaussianMixture {
  Eigen::VectorXd weights;
  std::vector<DiagGaussian> components;

  void Validate(std::string_view field = "mixture") const;
  Eigen::VectorXd Mean() const;        ///< Σ w_i μ_i
  Eigen::VectorXd Variance() const;    ///< per coordinate, Σ w_i (σ_i² + μ_i²) − mean²
  DiagGaussian MomentMatched() const;  ///< N(Mean, diag Variance)
  double LogDensity(const Eigen::VectorXd& a) const;
};

// Returns the history of `form`: the barycentre as a one-component mixture, or the mixture.
GaussianMixture AggregateHistory(const std::vector<DiagGaussian>& components,
                                 const Eigen::VectorXd& weights,
                                 HistoryForm form);

const char* ToString(HistoryForm form);
// "barycenter" or "mixture" (the names ToString gives).
HistoryForm ParseHistoryForm(std::string_view name, std::string_view field = "history");

}  // namespace mnemo
