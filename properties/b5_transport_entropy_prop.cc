// Assumption (B5) (App. C): ∃ c_TE > 0 with W₂²(N(μ,Σ), N(μ',Σ')) ≤ c_TE KL(N(μ,Σ) ‖ N(μ',Σ')) for
// diagonal Gaussians.
//
// Refuted as displayed (deterministic test: equal stds s and a mean shift give W₂²/KL = 2s²).
// Corrected statement (properties): Talagrand's T₂ for the Gaussian reference N(μ', Σ'),
//   W₂² ≤ Σ_j 2σ'_j² KL_j ≤ 2 max_j σ'_j² KL,
// in both argument orders (the reference is always KL's second argument), checked near equality
// (equal covariances, mean shift along the largest σ'_j); the constant built from the first
// argument's std fails (deterministic test).
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <vector>

#include "properties/generators.h"
#include "reference/diag_gaussian.h"
#include "reference/gaussian_kl.h"
#include "reference/gaussian_w2.h"

namespace mnemo::theory {
namespace {

using properties::DoubleInRange;
using properties::IntInRange;

const bool kB5TransportEntropyRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=4715", /*overwrite=*/0) == 0;
}();

DiagGaussian B5Gaussian(const std::vector<double>& m, const std::vector<double>& s) {
  return DiagGaussian{Eigen::Map<const Eigen::VectorXd>(m.data(), Eigen::Index(m.size())),
                      Eigen::Map<const Eigen::VectorXd>(s.data(), Eigen::Index(s.size()))};
}

TEST(B5Witness, EqualStdsAndAMeanShiftDefeatEveryConstant) {
  // W₂² = Δ² and KL = Δ²/(2s²): the ratio 2s² exceeds any c_TE once s² > c_TE/2.
  for (const double s : {1.0, 10.0, 1e3, 1e5}) {
    const DiagGaussian a = B5Gaussian({0.0}, {s}), b = B5Gaussian({1.0}, {s});
    const double ratio = GaussianW2Squared(a, b) / GaussianKL(a, b);
    EXPECT_NEAR(ratio, 2.0 * s * s, 1e-12 * s * s);
  }
  const double c_te = 1e8, s = 1e4;  // s² = c_TE
  const DiagGaussian a = B5Gaussian({0.0}, {s}), b = B5Gaussian({1.0}, {s});
  EXPECT_GT(GaussianW2Squared(a, b), c_te * GaussianKL(a, b) * 1.9);  // 1 against 0.5
}

TEST(B5Witness, ConstantFromTheFirstArgumentsStdFails) {
  // N(0, 0.1²) against N(0, 1): W₂² = 0.81 but 2·0.1²·KL = 0.02·(log 10 + 0.005 − 0.5) ≈ 0.036.
  const DiagGaussian a = B5Gaussian({0.0}, {0.1}), b = B5Gaussian({0.0}, {1.0});
  EXPECT_NEAR(GaussianW2Squared(a, b), 0.81, 1e-15);
  EXPECT_GT(GaussianW2Squared(a, b), 20.0 * 2.0 * 0.01 * GaussianKL(a, b));
  // The reference's std (σ' = 1) gives a valid constant: 0.81 ≤ 2·1·1.8076.
  EXPECT_LE(GaussianW2Squared(a, b), 2.0 * GaussianKL(a, b));
}

// A pair near equality of T₂: equal stds with a mean shift concentrated on the largest σ'_j (kind
// 0), stds off by a relative 10^-k (kind 1), or unrelated (kind 2).
struct PairDraw {
  DiagGaussian a, b;
};
rc::Gen<PairDraw> NearEqualityPair() {
  return rc::gen::exec([] {
    const int d = *IntInRange(1, 4), kind = *IntInRange(0, 2);
    const std::vector<double> log_std =
        *rc::gen::container<std::vector<double>>(std::size_t(d), DoubleInRange(-2.0, 2.0));
    const std::vector<double> mean_b =
        *rc::gen::container<std::vector<double>>(std::size_t(d), DoubleInRange(-5.0, 5.0));
    const std::vector<double> noise =
        *rc::gen::container<std::vector<double>>(std::size_t(d), DoubleInRange(-1.0, 1.0));
    const double perturb = std::pow(10.0, *DoubleInRange(-9.0, -1.0));
    std::vector<double> std_b(d), mean_a(d), std_a(d);
    int jmax = 0;
    for (int j = 0; j < d; ++j) {
      std_b[j] = std::pow(10.0, log_std[j]);
      if (std_b[j] > std_b[jmax]) jmax = j;
    }
    for (int j = 0; j < d; ++j) {
      if (kind == 2) {
        mean_a[j] = mean_b[j] + 3.0 * noise[j];
        std_a[j] = std_b[j] * std::exp(2.0 * noise[j]);
        continue;
      }
      mean_a[j] = mean_b[j] + (j == jmax ? 1.0 : perturb) * std_b[j] * (noise[j] + 1.5);
      std_a[j] = kind == 0 ? std_b[j] : std_b[j] * std::exp(perturb * noise[j]);
    }
    return PairDraw{B5Gaussian(mean_a, std_a), B5Gaussian(mean_b, std_b)};
  });
}

// W₂²(a, b) ≤ Σ_j 2σ_b,j² KL_j(a ‖ b) ≤ 2 max_j σ_b,j² KL(a ‖ b), and the same with a and b
// swapped.
RC_GTEST_PROP(B5TransportEntropy, TalagrandBoundWithTheReferenceStdHoldsInBothOrders, ()) {
  const PairDraw p = *NearEqualityPair();
  RC_LOG() << std::setprecision(17) << "a.mean=" << p.a.mean.transpose()
           << " a.std=" << p.a.std.transpose() << " b.mean=" << p.b.mean.transpose()
           << " b.std=" << p.b.std.transpose();
  for (const bool swap : {false, true}) {
    const DiagGaussian& x = swap ? p.b : p.a;
    const DiagGaussian& y = swap ? p.a : p.b;  // the reference
    const double w2 = GaussianW2Squared(x, y);
    double per_coordinate = 0.0;  // Σ_j 2σ_y,j² KL_j
    for (Eigen::Index j = 0; j < x.dim(); ++j)
      per_coordinate += 2.0 * y.std(j) * y.std(j) *
                        internal::GaussianKLCoordinate(x.mean(j), x.std(j), y.mean(j), y.std(j));
    const double sigma_max = y.std.maxCoeff();
    const double uniform = 2.0 * sigma_max * sigma_max * GaussianKL(x, y);
    // Both sides are closed forms accurate to ~1e-15 relative (the KL without cancellation).
    RC_ASSERT(w2 <= per_coordinate * (1.0 + 1e-12));
    RC_ASSERT(per_coordinate <= uniform * (1.0 + 1e-12));
  }
}

// Equality of T₂ for a mean shift at equal covariances along the largest σ': the constant 2σ'_max²
// cannot be lowered.
RC_GTEST_PROP(B5TransportEntropy, MeanShiftAtEqualCovariancesAttainsTheConstant, ()) {
  const double s = std::pow(10.0, *DoubleInRange(-3.0, 3.0)), shift = *DoubleInRange(1e-6, 10.0);
  RC_LOG() << std::setprecision(17) << "s=" << s << " shift=" << shift;
  const DiagGaussian a = B5Gaussian({0.0, 0.0}, {s, 0.5 * s}),
                     b = B5Gaussian({shift * s, 0.0}, {s, 0.5 * s});
  const double ratio = GaussianW2Squared(a, b) / (2.0 * s * s * GaussianKL(a, b));
  RC_ASSERT(std::abs(ratio - 1.0) <= 1e-12);
}

}  // namespace
}  // namespace mnemo::theory
