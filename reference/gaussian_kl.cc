#include "reference/gaussian_kl.h"

#include <boost/math/special_functions/log1p.hpp>
#include <cmath>

namespace mnemo {
namespace internal {

double GaussianKLCoordinate(double mean_a, double std_a, double mean_b, double std_b) {
  // z = (μ_a − μ_b)/σ_b: the mean term of KL is z²/2.
  const double z = (mean_a - mean_b) / std_b;
  // The scale term φ(r) = (r² − 1)/2 − log r ≥ 0, r = σ_a/σ_b (KL = φ(r) + z²/2).
  double scale_term;
  const double u = (std_a - std_b) / std_b;  // u = r − 1
  if (std::abs(u) < 0.5) {
    // φ = u + u²/2 − log(1 + u) = u²/2 − (log1p(u) − u): two terms ≥ 0, no cancellation.
    scale_term = 0.5 * u * u - boost::math::log1pmx(u);
  } else {
    const double r = std_a / std_b;  // r = σ_a/σ_b, far from 1: the direct form is accurate
    // log r, also where r itself underflows, is subnormal (too few digits for an accurate log) or
    // overflows (σ_a = 1e-300, σ_b = 1e300)
    const double log_r = std::isnormal(r) ? std::log(r) : std::log(std_a) - std::log(std_b);
    scale_term = 0.5 * (r * r - 1.0) - log_r;
  }
  return scale_term + 0.5 * z * z;
}

}  // namespace internal

double GaussianKL(const DiagGaussian& a, const DiagGaussian& b) {
  RequireSameDim(a, b, "a", "b");
  double kl = 0.0;
  // KL(a ‖ b) = Σ_j [log(σ_b,j/σ_a,j) + (σ_a,j² + (μ_a,j − μ_b,j)²)/(2σ_b,j²) − 1/2].
  for (Eigen::Index j = 0; j < a.dim(); ++j)
    kl += internal::GaussianKLCoordinate(a.mean(j), a.std(j), b.mean(j), b.std(j));
  return kl;
}

}  // namespace mnemo
