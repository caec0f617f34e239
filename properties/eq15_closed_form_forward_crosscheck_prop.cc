// eq15-closed-form, reading A: over diagonal Gaussians, eq. 15 (forward KL(π ‖ π_θt)) is
// minimised per coordinate by the closed form of reference/gaussian_prox.h,
//   m* = (2 s_a² m_h + ρ m_a)/(2 s_a² + ρ),  s* > 0 with (2 + ρ/s_a²) s² − 2 s_h s − ρ = 0.
// Instances sit near the edges of the domain: stds over 8 decades, ρ over 16, equal means and
// nearly equal stds (minimum value ≈ 0), means up to 1e6. The oracle is NLopt multi-start
// (theory/prox_oracle.h); the objective is evaluated in long double as a sum of non-negative
// terms, so its rounding is relative to its own value.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <limits>

#include "properties/generators.h"
#include "reference/gaussian_prox.h"
#include "theory/prox_oracle.h"

namespace mnemo::properties {
namespace {

using theory::ProxCoordinate;
using theory::ProxCoordinateObjective;

// Fixed RapidCheck seed unless RC_PARAMS is already set (deep mode locally).
const bool kEq15ClosedFormForwardCrosscheckRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=1515", /*overwrite=*/0) == 0;
}();

rc::Gen<ProxCoordinate> ExtremeCoordinate() {
  return rc::gen::exec([] {
    ProxCoordinate c{};
    c.s_a = std::pow(10.0, *DoubleInRange(-4, 4));
    c.s_h = *rc::gen::element(0, 1, 2) == 0
                ? c.s_a * (1.0 + *DoubleInRange(-1e-6, 1e-6))  // nearly equal stds
                : std::pow(10.0, *DoubleInRange(-4, 4));
    c.rho = std::pow(10.0, *DoubleInRange(-8, 8)) * (*rc::gen::element(0, 1) ? c.s_a * c.s_a : 1.0);
    const double scale = std::max(c.s_a, c.s_h) * std::pow(10.0, *DoubleInRange(-2, 2));
    c.m_a = scale * *DoubleInRange(-3, 3);
    c.m_h = *rc::gen::element(0, 1, 2) == 0 ? c.m_a : c.m_a + scale * *DoubleInRange(-3, 3);
    return c;
  });
}

std::pair<double, double> ClosedForm(const ProxCoordinate& c) {
  const DiagGaussian hist{Eigen::VectorXd::Constant(1, c.m_h), Eigen::VectorXd::Constant(1, c.s_h)};
  const DiagGaussian anchor{Eigen::VectorXd::Constant(1, c.m_a),
                            Eigen::VectorXd::Constant(1, c.s_a)};
  const GaussianProxResult r = GaussianProx(hist, anchor, c.rho, ProxKL::kForward);
  return {r.minimiser.mean(0), r.minimiser.std(0)};
}

void Eq15ClosedFormForwardCrosscheckLog(const ProxCoordinate& c) {
  RC_LOG() << std::setprecision(17) << "m_h=" << c.m_h << " s_h=" << c.s_h << " m_a=" << c.m_a
           << " s_a=" << c.s_a << " rho=" << c.rho << "\n";
}

RC_GTEST_PROP(Eq15ClosedFormForward, ClosedFormIsTheMinimiserOverDiagonalGaussians, ()) {
  const ProxCoordinate c = *ExtremeCoordinate();
  Eq15ClosedFormForwardCrosscheckLog(c);
  const auto [m, s] = ClosedForm(c);
  const long double f_closed = ProxCoordinateObjective(c, m, s, ProxKL::kForward);
  const theory::ProxOracleResult oracle = theory::NloptProxCoordinate(c, ProxKL::kForward, 4);
  // Rounding (m*, s*) to doubles costs ½ eᵀHe, e ~ ulps; the rest is relative rounding of f.
  const double eps = std::numeric_limits<double>::epsilon();
  const double size = std::abs(c.m_h) + std::abs(c.m_a) + c.s_h + c.s_a;
  const double curvature = 2.0 + c.rho / (c.s_a * c.s_a) + c.rho / (s * s);
  const double tol =
      1e-12 * static_cast<double>(oracle.objective) + 64.0 * eps * eps * size * size * curvature;
  RC_LOG() << std::setprecision(17) << "closed (" << m << ", " << s << ") f=" << f_closed
           << "; oracle (" << oracle.m << ", " << oracle.s << ") f=" << oracle.objective << "\n";
  RC_ASSERT(static_cast<double>(f_closed - oracle.objective) <= tol);
}

RC_GTEST_PROP(Eq15ClosedFormForward, ClosedFormIsStationary, ()) {
  const ProxCoordinate c = *ExtremeCoordinate();
  Eq15ClosedFormForwardCrosscheckLog(c);
  const auto [m, s] = ClosedForm(c);
  RC_ASSERT(s > 0.0);
  // (2 + ρ/s_a²) s² − 2 s_h s − ρ = 0, relative to the sum of the terms' sizes.
  const long double ls = s, k2 = 2.0L + static_cast<long double>(c.rho) / (c.s_a * c.s_a);
  const long double quad = k2 * ls * ls - 2.0L * c.s_h * ls - c.rho;
  RC_ASSERT(std::fabs(quad) <= 1e-14L * (k2 * ls * ls + 2.0L * c.s_h * ls + c.rho));
  // 2(m − m_h) + ρ(m − m_a)/s_a² = 0 ⇔ m is the convex combination with weight 2s_a²/(2s_a² + ρ).
  const long double lm = m, w = 2.0L * c.s_a * c.s_a / (2.0L * c.s_a * c.s_a + c.rho);
  const long double target = w * c.m_h + (1.0L - w) * c.m_a;
  RC_ASSERT(std::fabs(lm - target) <=
            1e-14L * (std::fabs(static_cast<long double>(c.m_h)) + std::fabs(c.m_a)));
}

RC_GTEST_PROP(Eq15ClosedFormForward, NoNearbyGaussianIsBetter, ()) {
  const ProxCoordinate c = *ExtremeCoordinate();
  Eq15ClosedFormForwardCrosscheckLog(c);
  const auto [m, s] = ClosedForm(c);
  // Perturbations from 1e-10 (just above the rounding of (m*, s*)) to O(1), relative.
  const double dm = (std::abs(m) + s) * std::pow(10.0, *DoubleInRange(-10, 0)) *
                    (*rc::gen::element(0, 1) ? 1.0 : -1.0);
  const double ds = std::pow(10.0, *DoubleInRange(-10, 0)) * (*rc::gen::element(0, 1) ? 1.0 : -1.0);
  const double m2 = m + dm, s2 = s * std::exp(ds);
  RC_LOG() << std::setprecision(17) << "perturbed (" << m2 << ", " << s2 << ")\n";
  const long double f0 = ProxCoordinateObjective(c, m, s, ProxKL::kForward);
  const long double f1 = ProxCoordinateObjective(c, m2, s2, ProxKL::kForward);
  RC_ASSERT(f1 >= f0 * (1.0L - 1e-16L));
}

}  // namespace
}  // namespace mnemo::properties
