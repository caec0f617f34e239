// Properties of the closed-form W_2² between diagonal Gaussians (eq. 15's W_2², (B5)): it is (the
// square of) a metric, it agrees with the one-dimensional quantile formula W_2² = ∫₀¹ (F_a⁻¹(u) −
// F_b⁻¹(u))² du integrated numerically, it adds over coordinates, and bad input throws.
#include "reference/gaussian_w2.h"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <boost/math/distributions/normal.hpp>
#include <boost/math/quadrature/tanh_sinh.hpp>
#include <cmath>
#include <cstdlib>
#include <string>

#include "core/errors.h"
#include "core/rng.h"

namespace mnemo {
namespace {

const bool kGaussianW2RapidCheckSeed = [] { return setenv("RC_PARAMS", "seed=2202", 0) == 0; }();

DiagGaussian GaussianW2RandomGaussian(Eigen::Index d, Rng& rng) {
  DiagGaussian g{Eigen::VectorXd(d), Eigen::VectorXd(d)};
  for (Eigen::Index j = 0; j < d; ++j) {
    g.mean(j) = 2.0 * rng.Normal();
    g.std(j) = std::pow(10.0, 2.0 * rng.Uniform01() - 1.0);
  }
  return g;
}

double W2(const DiagGaussian& a, const DiagGaussian& b) {
  return std::sqrt(GaussianW2Squared(a, b));
}

TEST(GaussianW2, W2IsAMetric) {
  Rng rng(11);
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Index d = 1 + trial % 4;
    const DiagGaussian a = GaussianW2RandomGaussian(d, rng), b = GaussianW2RandomGaussian(d, rng),
                       c = GaussianW2RandomGaussian(d, rng);
    // Symmetry (exact: the same squared differences in the other order).
    EXPECT_EQ(GaussianW2Squared(a, b), GaussianW2Squared(b, a));
    // Zero iff equal.
    EXPECT_EQ(GaussianW2Squared(a, a), 0.0);
    EXPECT_GT(GaussianW2Squared(a, b), 0.0);
    DiagGaussian a_moved = a;
    a_moved.std(0) = std::nextafter(a.std(0), 2.0 * a.std(0));
    EXPECT_GT(GaussianW2Squared(a, a_moved), 0.0);
    // Triangle inequality for W_2 (not W_2²), up to rounding of the square roots.
    EXPECT_LE(W2(a, c), W2(a, b) + W2(b, c) + 1e-12 * (W2(a, b) + W2(b, c)));
  }
}

TEST(GaussianW2, TriangleInequalityIsTightOnAGeodesic) {
  // The McCann interpolant (μ_t, σ_t) = (1 − t)(μ_a, σ_a) + t(μ_c, σ_c) is a W_2 geodesic, so the
  // triangle inequality holds with equality through it (and fails for W_2² unless t ∈ {0, 1}).
  Rng rng(12);
  for (int trial = 0; trial < 100; ++trial) {
    const DiagGaussian a = GaussianW2RandomGaussian(3, rng), c = GaussianW2RandomGaussian(3, rng);
    const double t = rng.Uniform01();
    const DiagGaussian b{(1 - t) * a.mean + t * c.mean, (1 - t) * a.std + t * c.std};
    EXPECT_NEAR(W2(a, b) + W2(b, c), W2(a, c), 1e-12 * W2(a, c));
    EXPECT_NEAR(W2(a, b), t * W2(a, c), 1e-12 * W2(a, c));
  }
}

TEST(GaussianW2, W2MatchesOneDimensionalQuantileFormula) {
  // W_2²(a, b) = ∫₀¹ (F_a⁻¹(u) − F_b⁻¹(u))² du for laws on ℝ; integrate with boost normal quantiles
  // by tanh–sinh quadrature (the integrand grows like log(1/u) at the ends, which tanh–sinh
  // handles; its error estimate is checked too).
  Rng rng(13);
  boost::math::quadrature::tanh_sinh<double> integrator;
  for (int trial = 0; trial < 40; ++trial) {
    const DiagGaussian a = GaussianW2RandomGaussian(1, rng), b = GaussianW2RandomGaussian(1, rng);
    const boost::math::normal_distribution<double> fa(a.mean(0), a.std(0)), fb(b.mean(0), b.std(0));
    const auto integrand = [&](double u) {
      const double diff = quantile(fa, u) - quantile(fb, u);
      return diff * diff;
    };
    double error = 0.0;
    const double integral = integrator.integrate(integrand, 0.0, 1.0, 1e-12, &error);
    const double closed = GaussianW2Squared(a, b);
    EXPECT_LE(error, 1e-9 * integral);
    EXPECT_NEAR(integral, closed, 1e-8 * closed) << "trial " << trial;
  }
}

TEST(GaussianW2, W2SquaredAddsOverCoordinates) {
  Rng rng(14);
  const DiagGaussian a = GaussianW2RandomGaussian(5, rng), b = GaussianW2RandomGaussian(5, rng);
  double sum = 0.0;
  for (Eigen::Index j = 0; j < 5; ++j)
    sum += GaussianW2Squared(DiagGaussian{a.mean.segment(j, 1), a.std.segment(j, 1)},
                             DiagGaussian{b.mean.segment(j, 1), b.std.segment(j, 1)});
  EXPECT_NEAR(GaussianW2Squared(a, b), sum, 1e-14 * sum);
}

TEST(GaussianW2, BadInputThrowsNamingField) {
  const DiagGaussian one{Eigen::VectorXd::Zero(1), Eigen::VectorXd::Ones(1)};
  const DiagGaussian two{Eigen::VectorXd::Zero(2), Eigen::VectorXd::Ones(2)};
  const DiagGaussian bad{Eigen::VectorXd::Zero(1), Eigen::VectorXd::Constant(1, -0.5)};
  const DiagGaussian nan{Eigen::VectorXd::Constant(1, std::nan("")), Eigen::VectorXd::Ones(1)};
  const auto message = [](auto&& call) {
    try {
      call();
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_EQ(message([&] { GaussianW2Squared(one, two); }).rfind("b.mean: has size 2", 0), 0u);
  EXPECT_EQ(message([&] { GaussianW2Squared(bad, one); }).rfind("a.std:", 0), 0u);
  EXPECT_NE(message([&] { GaussianW2Squared(bad, one); }).find("-0.5"), std::string::npos);
  EXPECT_EQ(message([&] { GaussianW2Squared(one, nan); }).rfind("b.mean:", 0), 0u);
  EXPECT_NE(message([&] { GaussianW2Squared(one, nan); }).find("nan"), std::string::npos);
}

// RapidCheck: W_2² is invariant under a common translation and scales by c² under x ↦ c x.
RC_GTEST_PROP(GaussianW2Laws, W2SquaredIsTranslationInvariantAndTwoHomogeneous, ()) {
  const auto num = [](int lo, int hi) { return *rc::gen::inRange(lo, hi) / 100.0; };
  const DiagGaussian a{Eigen::VectorXd::Constant(1, num(-500, 501)),
                       Eigen::VectorXd::Constant(1, std::pow(10.0, num(-200, 201)))};
  const DiagGaussian b{Eigen::VectorXd::Constant(1, num(-500, 501)),
                       Eigen::VectorXd::Constant(1, std::pow(10.0, num(-200, 201)))};
  const double t = num(-1000, 1001), c = std::pow(10.0, num(-200, 201));
  const auto map = [&](const DiagGaussian& g) {
    return DiagGaussian{(c * g.mean.array() + t).matrix(), c * g.std};
  };
  const double w = GaussianW2Squared(a, b);
  const double scaled = GaussianW2Squared(map(a), map(b));
  // Rounding of c μ + t is ≈ ε (|c μ| + |t|) per mean; squared differences inherit it.
  const double slack =
      1e-12 * c * c * (w + 1.0) + 1e-13 * (std::abs(t) + c * 5.0) * (std::sqrt(c * c * w) + 1.0);
  RC_ASSERT(std::abs(scaled - c * c * w) <= slack);
}

}  // namespace
}  // namespace mnemo
