// Properties of the closed-form KL between diagonal Gaussians (eq. 15, App. C): non-negativity and
// zero iff equal, agreement with a Monte Carlo estimate, asymmetry, invariance under a common
// affine change of coordinates, the transport–entropy inequality (B5) with Talagrand's constant,
// and bad input.
#include "reference/gaussian_kl.h"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <string>
#include <utility>

#include "core/errors.h"
#include "core/rng.h"
#include "reference/gaussian_w2.h"

namespace mnemo {
namespace {

const bool kGaussianKlRapidCheckSeed = [] { return setenv("RC_PARAMS", "seed=3303", 0) == 0; }();

DiagGaussian GaussianKlRandomGaussian(Eigen::Index d, Rng& rng) {
  DiagGaussian g{Eigen::VectorXd(d), Eigen::VectorXd(d)};
  for (Eigen::Index j = 0; j < d; ++j) {
    g.mean(j) = rng.Normal();
    g.std(j) = std::pow(10.0, rng.Uniform01() - 0.5);
  }
  return g;
}

// log N(x; μ, diag σ²), written out here.
double LogDensity(const Eigen::VectorXd& x, const DiagGaussian& g) {
  double log_p = 0.0;
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    const double z = (x(j) - g.mean(j)) / g.std(j);
    log_p += -0.5 * z * z - std::log(g.std(j)) - 0.5 * std::log(2.0 * std::numbers::pi);
  }
  return log_p;
}

TEST(GaussianKL, KLIsNonNegativeAndZeroIffEqual) {
  Rng rng(21);
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Index d = 1 + trial % 4;
    const DiagGaussian a = GaussianKlRandomGaussian(d, rng), b = GaussianKlRandomGaussian(d, rng);
    EXPECT_GT(GaussianKL(a, b), 0.0);
    EXPECT_EQ(GaussianKL(a, a), 0.0);
    // Tiny differences in one parameter still give a strictly positive divergence.
    DiagGaussian near = a;
    near.mean(0) += 1e-6 * a.std(0);
    EXPECT_GT(GaussianKL(a, near), 0.0);
    EXPECT_NEAR(GaussianKL(a, near), 0.5e-12, 1e-16);  // ½ (Δμ/σ)²
    near = a;
    near.std(0) *= 1.0 + 1e-4;
    // ½(r² − 1) − log r with r = 1/(1 + 1e-4) is (1e-4)² to leading order.
    EXPECT_NEAR(GaussianKL(a, near), 1e-8, 2e-12);
  }
}

TEST(GaussianKL, KLMatchesMonteCarlo) {
  // KL(a‖b) = E_a[log p_a(X) − log p_b(X)]. With n draws the estimator's standard error is
  // sd/√n (sd estimated from the same draws); a 5-standard-error band is exceeded by chance with
  // probability < 1e-6 under the CLT, and the seed is fixed, so a failure means a wrong formula.
  Rng rng(22);
  const Eigen::Index n = 200000;
  for (int trial = 0; trial < 5; ++trial) {
    const DiagGaussian a = GaussianKlRandomGaussian(3, rng), b = GaussianKlRandomGaussian(3, rng);
    const Eigen::MatrixXd x = SampleDiagGaussian(a.mean, a.std, n, rng);
    double sum = 0.0, sum_sq = 0.0;
    for (Eigen::Index p = 0; p < n; ++p) {
      const Eigen::VectorXd xp = x.row(p).transpose();
      const double l = LogDensity(xp, a) - LogDensity(xp, b);
      sum += l;
      sum_sq += l * l;
    }
    const double mean = sum / n;
    const double sd = std::sqrt((sum_sq / n - mean * mean) * n / (n - 1.0));
    EXPECT_NEAR(GaussianKL(a, b), mean, 5.0 * sd / std::sqrt(static_cast<double>(n)))
        << "trial " << trial;
  }
}

TEST(GaussianKL, KLIsNotSymmetric) {
  const DiagGaussian a{Eigen::VectorXd::Zero(1), Eigen::VectorXd::Constant(1, 1.0)};
  const DiagGaussian b{Eigen::VectorXd::Zero(1), Eigen::VectorXd::Constant(1, 2.0)};
  // KL(a‖b) = log 2 + 1/8 − 1/2, KL(b‖a) = −log 2 + 2 − 1/2.
  EXPECT_NEAR(GaussianKL(a, b), std::log(2.0) - 0.375, 1e-15);
  EXPECT_NEAR(GaussianKL(b, a), 1.5 - std::log(2.0), 1e-15);
}

TEST(GaussianKL, TransportEntropyInequalityHoldsWithTalagrandConstant) {
  // (B5): W_2²(a, b) ≤ c_TE KL(a‖b). For Gaussian b, Talagrand's T_2 inequality gives
  // c_TE = 2 max_j σ_b,j², which is sharp: it is attained by pure mean shifts. So c_TE is uniform
  // only when the reference stds are bounded.
  Rng rng(23);
  for (int trial = 0; trial < 2000; ++trial) {
    const DiagGaussian a = GaussianKlRandomGaussian(3, rng), b = GaussianKlRandomGaussian(3, rng);
    const double c_te = 2.0 * b.std.array().square().maxCoeff();
    EXPECT_LE(GaussianW2Squared(a, b), c_te * GaussianKL(a, b) * (1.0 + 1e-12));
  }
  DiagGaussian a = GaussianKlRandomGaussian(2, rng), b = a;
  b.mean(1) += 0.3;
  b.std(0) = 0.5 * b.std(1);  // the largest σ_b is in the shifted coordinate
  a.std(0) = b.std(0);
  EXPECT_NEAR(GaussianW2Squared(a, b), 2.0 * b.std(1) * b.std(1) * GaussianKL(a, b), 1e-14);
}

// σ_a/σ_b below the normal range (subnormal, ~4 significant digits, or 0): KL = log(σ_b/σ_a) +
// (σ_a² + (μ_a − μ_b)²)/(2σ_b²) − ½, here log σ_b − log σ_a − ½ up to terms below 1e-300, must
// still be accurate to rounding (the reverse prox compares such values at 1e-12).
TEST(GaussianKL, KLStaysAccurateWhenTheStdRatioIsNotNormal) {
  for (const auto& [s_a, s_b] : {std::pair{4.4993294829763396e-170, 7.8745580427028938e+149},
                                 std::pair{1e-300, 1e300}, std::pair{1e-200, 1e150}}) {
    const DiagGaussian a{Eigen::VectorXd::Constant(1, 0.0), Eigen::VectorXd::Constant(1, s_a)};
    const DiagGaussian b{Eigen::VectorXd::Constant(1, 1.0), Eigen::VectorXd::Constant(1, s_b)};
    const double expected = (std::log(s_b) - std::log(s_a)) - 0.5;
    EXPECT_NEAR(GaussianKL(a, b), expected, 4e-16 * expected) << s_a << " " << s_b;
  }
}

TEST(GaussianKL, BadInputThrowsNamingField) {
  const DiagGaussian one{Eigen::VectorXd::Zero(1), Eigen::VectorXd::Ones(1)};
  const DiagGaussian two{Eigen::VectorXd::Zero(2), Eigen::VectorXd::Ones(2)};
  const DiagGaussian zero_std{Eigen::VectorXd::Zero(1), Eigen::VectorXd::Zero(1)};
  const auto message = [](auto&& call) {
    try {
      call();
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_EQ(message([&] { GaussianKL(one, two); }).rfind("b.mean: has size 2", 0), 0u);
  EXPECT_EQ(message([&] { GaussianKL(zero_std, one); }).rfind("a.std:", 0), 0u);
  EXPECT_EQ(message([&] { GaussianKL(one, zero_std); }).rfind("b.std:", 0), 0u);
  const DiagGaussian inf_mean{Eigen::VectorXd::Constant(1, std::numeric_limits<double>::infinity()),
                              Eigen::VectorXd::Ones(1)};
  EXPECT_NE(message([&] { GaussianKL(inf_mean, one); }).find("inf"), std::string::npos);
}

// RapidCheck: KL is invariant under x ↦ c ⊙ x + t applied to both arguments (c_j > 0).
RC_GTEST_PROP(GaussianKLLaws, KLIsInvariantUnderCommonAffineMaps, ()) {
  const auto num = [](int lo, int hi) { return *rc::gen::inRange(lo, hi) / 100.0; };
  DiagGaussian a{Eigen::VectorXd(2), Eigen::VectorXd(2)}, b{Eigen::VectorXd(2), Eigen::VectorXd(2)};
  Eigen::Array2d c, t;
  for (int j = 0; j < 2; ++j) {
    a.mean(j) = num(-300, 301);
    b.mean(j) = num(-300, 301);
    a.std(j) = std::pow(10.0, num(-100, 101));
    b.std(j) = std::pow(10.0, num(-100, 101));
    c(j) = std::pow(10.0, num(-200, 201));
    t(j) = num(-1000, 1001);
  }
  const auto map = [&](const DiagGaussian& g) {
    return DiagGaussian{(c * g.mean.array() + t).matrix(), (c * g.std.array()).matrix()};
  };
  const double kl = GaussianKL(a, b);
  RC_ASSERT(kl >= 0.0);
  // Rounding of c μ + t relative to c σ: ε (|t|/(c σ_b) + 1) in z, times |z| in KL.
  const double z_slack =
      1e-15 * ((t.abs() / (c * b.std.array())).maxCoeff() + 10.0) * (std::sqrt(2.0 * kl) + 1.0);
  RC_ASSERT(std::abs(GaussianKL(map(a), map(b)) - kl) <= 1e-13 * (1.0 + kl) + 10.0 * z_slack);
}

}  // namespace
}  // namespace mnemo
