// Properties of the two history forms (Alg. 3 line 18 / App. C's B_t: the W_2 barycentre; eq. 14
// / App. C's ν_t: the mixture): the barycentre is the minimiser of Σ_i w_i W_2²(·, π_i), a point
// mass gives its component, the mixture's moments and density agree with sampling and quadrature,
// the two forms coincide exactly when the components do, and bad input throws naming the field.
#include "reference/gaussian_barycenter.h"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <boost/math/quadrature/tanh_sinh.hpp>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"
#include "reference/gaussian_w2.h"

namespace mnemo {
namespace {

const bool kGaussianBarycenterRapidCheckSeed = [] {
  return setenv("RC_PARAMS", "seed=4404", 0) == 0;
}();

DiagGaussian GaussianBarycenterRandomGaussian(Eigen::Index d, Rng& rng) {
  DiagGaussian g{Eigen::VectorXd(d), Eigen::VectorXd(d)};
  for (Eigen::Index j = 0; j < d; ++j) {
    g.mean(j) = 2.0 * rng.Normal();
    g.std(j) = std::pow(10.0, rng.Uniform01() - 0.5);
  }
  return g;
}

std::vector<DiagGaussian> RandomComponents(int n, Eigen::Index d, Rng& rng) {
  std::vector<DiagGaussian> c;
  for (int i = 0; i < n; ++i) c.push_back(GaussianBarycenterRandomGaussian(d, rng));
  return c;
}

Eigen::VectorXd RandomWeights(int n, Rng& rng) {
  Eigen::VectorXd w(n);
  for (int i = 0; i < n; ++i) w(i) = 0.05 + rng.Uniform01();
  return w / w.sum();
}

// F(ν) = Σ_i w_i W_2²(ν, π_i), the barycentre functional.
double WeightedW2(const DiagGaussian& nu,
                  const std::vector<DiagGaussian>& c,
                  const Eigen::VectorXd& w) {
  double f = 0.0;
  for (std::size_t i = 0; i < c.size(); ++i)
    f += w(static_cast<Eigen::Index>(i)) * GaussianW2Squared(nu, c[i]);
  return f;
}

TEST(GaussianBarycenter, BarycentreOfPointMassIsThatComponent) {
  Rng rng(31);
  const std::vector<DiagGaussian> c = RandomComponents(4, 3, rng);
  for (int k = 0; k < 4; ++k) {
    const Eigen::VectorXd w = Eigen::VectorXd::Unit(4, k);
    const DiagGaussian b = GaussianBarycenter(c, w);
    EXPECT_EQ(b.mean, c[k].mean);
    EXPECT_EQ(b.std, c[k].std);
    // The mixture with a point mass is that component too.
    const GaussianMixture mix{w, c};
    EXPECT_EQ(mix.Mean(), c[k].mean);
    EXPECT_TRUE(mix.Variance().isApprox(c[k].std.array().square().matrix(), 1e-15));
  }
}

TEST(GaussianBarycenter, BarycentreMinimisesWeightedW2) {
  // In (μ, σ) coordinates F is the quadratic Σ_i w_i ‖x − x_i‖² (while σ > 0), minimised at
  // x = Σ_i w_i x_i with F(b + Δ) = F(b) + ‖Δ‖² exactly.
  Rng rng(32);
  for (int trial = 0; trial < 100; ++trial) {
    const int n = 1 + trial % 6;
    const std::vector<DiagGaussian> c = RandomComponents(n, 3, rng);
    const Eigen::VectorXd w = RandomWeights(n, rng);
    const DiagGaussian b = GaussianBarycenter(c, w);
    const double fb = WeightedW2(b, c, w);
    for (int p = 0; p < 20; ++p) {
      const double scale = std::pow(10.0, -4.0 * rng.Uniform01());
      DiagGaussian q = b;
      for (Eigen::Index j = 0; j < 3; ++j) {
        q.mean(j) += scale * rng.Normal();
        q.std(j) *= std::exp(scale * rng.Normal());
      }
      const double gap = (q.mean - b.mean).squaredNorm() + (q.std - b.std).squaredNorm();
      const double fq = WeightedW2(q, c, w);
      EXPECT_LT(fb, fq);
      EXPECT_NEAR(fq - fb, gap, 1e-12 * (1.0 + fb));
    }
    // Any component, and random Gaussians, are no better.
    for (const DiagGaussian& ci : c) EXPECT_LE(fb, WeightedW2(ci, c, w) + 1e-14 * fb);
    for (int p = 0; p < 20; ++p)
      EXPECT_LT(fb, WeightedW2(GaussianBarycenterRandomGaussian(3, rng), c, w));
  }
}

// Draws n points from Σ_i w_i N(μ_i, diag σ_i²): component by inverse CDF of w, then the Gaussian.
Eigen::MatrixXd SampleMixture(const GaussianMixture& mix, Eigen::Index n, Rng& rng) {
  Eigen::MatrixXd x(n, mix.components.front().dim());
  for (Eigen::Index p = 0; p < n; ++p) {
    const double u = rng.Uniform01();
    std::size_t i = 0;
    double cumulative = mix.weights(0);
    while (u >= cumulative && i + 1 < mix.components.size())
      cumulative += mix.weights(static_cast<Eigen::Index>(++i));
    x.row(p) = SampleDiagGaussian(mix.components[i].mean, mix.components[i].std, 1, rng).row(0);
  }
  return x;
}

TEST(GaussianMixture, MixtureMomentsMatchSampling) {
  // Sample mean and variance per coordinate against Mean() and Variance(), within 5 standard
  // errors (SE of the mean √(Var/n); of the variance √((m₄ − Var²)/n), m₄ the sample 4th central
  // moment): a chance failure has probability < 1e-6 per check; the seed is fixed.
  Rng rng(33);
  const Eigen::Index n = 400000;
  for (int trial = 0; trial < 3; ++trial) {
    const GaussianMixture mix{RandomWeights(4, rng), RandomComponents(4, 2, rng)};
    const Eigen::MatrixXd x = SampleMixture(mix, n, rng);
    const Eigen::VectorXd mean = mix.Mean(), var = mix.Variance();
    for (Eigen::Index j = 0; j < 2; ++j) {
      const double sample_mean = x.col(j).mean();
      const Eigen::ArrayXd centred = x.col(j).array() - sample_mean;
      const double sample_var = centred.square().sum() / (n - 1.0);
      const double m4 = centred.pow(4).mean();
      EXPECT_NEAR(sample_mean, mean(j), 5.0 * std::sqrt(var(j) / n)) << "trial " << trial;
      EXPECT_NEAR(sample_var, var(j), 5.0 * std::sqrt((m4 - sample_var * sample_var) / n))
          << "trial " << trial;
    }
    // MomentMatched is the Gaussian with exactly these moments.
    const DiagGaussian g = mix.MomentMatched();
    EXPECT_EQ(g.mean, mean);
    EXPECT_TRUE(g.std.array().square().matrix().isApprox(var, 1e-15));
  }
}

TEST(GaussianMixture, VarianceFormulasAgree) {
  // The header's Σ_i w_i (σ_i² + μ_i²) − E² against the implementation, on well-scaled inputs.
  Rng rng(34);
  const GaussianMixture mix{RandomWeights(5, rng), RandomComponents(5, 3, rng)};
  const Eigen::VectorXd mean = mix.Mean();
  Eigen::VectorXd second = Eigen::VectorXd::Zero(3);
  for (int i = 0; i < 5; ++i)
    second +=
        mix.weights(i) *
        (mix.components[i].std.array().square() + mix.components[i].mean.array().square()).matrix();
  EXPECT_TRUE(mix.Variance().isApprox(second - mean.cwiseProduct(mean), 1e-12));
}

TEST(GaussianMixture, LogDensityMatchesDirectSumAndStaysFiniteInTheTails) {
  Rng rng(35);
  const GaussianMixture mix{RandomWeights(3, rng), RandomComponents(3, 2, rng)};
  const auto direct = [&](const Eigen::VectorXd& a) {
    double p = 0.0;
    for (int i = 0; i < 3; ++i) {
      double density = mix.weights(i);
      for (Eigen::Index j = 0; j < 2; ++j) {
        const DiagGaussian& c = mix.components[i];
        const double z = (a(j) - c.mean(j)) / c.std(j);
        density *= std::exp(-0.5 * z * z) / (c.std(j) * std::sqrt(2.0 * std::numbers::pi));
      }
      p += density;
    }
    return std::log(p);
  };
  for (int p = 0; p < 100; ++p) {
    const Eigen::VectorXd a = 2.0 * Eigen::VectorXd::NullaryExpr(2, [&] { return rng.Normal(); });
    EXPECT_NEAR(mix.LogDensity(a), direct(a), 1e-12 * (1.0 + std::abs(direct(a))));
  }
  // Far away the direct sum underflows to log 0 = −∞; log-sum-exp stays finite and equals the
  // largest log-term up to log(1 + small).
  const Eigen::VectorXd far = Eigen::VectorXd::Constant(2, 300.0);
  EXPECT_EQ(direct(far), -std::numeric_limits<double>::infinity());
  const double log_density = mix.LogDensity(far);
  EXPECT_TRUE(std::isfinite(log_density));
  double best = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const GaussianMixture single{Eigen::VectorXd::Ones(1), {mix.components[i]}};
    best = std::max(best, std::log(mix.weights(i)) + single.LogDensity(far));
  }
  EXPECT_GE(log_density, best);
  EXPECT_LE(log_density, best + std::log(3.0));
}

TEST(GaussianMixture, DensityIntegratesToOne) {
  Rng rng(36);
  boost::math::quadrature::tanh_sinh<double> integrator;
  for (int trial = 0; trial < 5; ++trial) {
    const GaussianMixture mix{RandomWeights(3, rng), RandomComponents(3, 1, rng)};
    const double total = integrator.integrate(
        [&](double x) { return std::exp(mix.LogDensity(Eigen::VectorXd::Constant(1, x))); }, -60.0,
        60.0, 1e-12);
    EXPECT_NEAR(total, 1.0, 1e-10);
  }
}

TEST(GaussianMixture, MixtureIsAtLeastAsWideAsTheBarycentre) {
  // Var_mix = Σ w_i σ_i² + Σ w_i (μ_i − E)² ≥ (Σ w_i σ_i)² = σ_hist² (Jensen): the two history
  // forms differ, with equality iff all components coincide (then ε_t of (22) is 0).
  Rng rng(37);
  for (int trial = 0; trial < 100; ++trial) {
    const std::vector<DiagGaussian> c = RandomComponents(3, 2, rng);
    const Eigen::VectorXd w = RandomWeights(3, rng);
    const GaussianMixture mix{w, c};
    const DiagGaussian b = GaussianBarycenter(c, w);
    EXPECT_TRUE(mix.Mean().isApprox(b.mean, 1e-14));
    EXPECT_TRUE((mix.Variance().array() > b.std.array().square()).all());
  }
  const DiagGaussian g = GaussianBarycenterRandomGaussian(2, rng);
  const std::vector<DiagGaussian> same(3, g);
  const Eigen::VectorXd w = RandomWeights(3, rng);
  const DiagGaussian b = GaussianBarycenter(same, w);
  const DiagGaussian m = GaussianMixture{w, same}.MomentMatched();
  EXPECT_LT(std::sqrt(GaussianW2Squared(b, g)), 1e-15);
  EXPECT_LT(std::sqrt(GaussianW2Squared(m, g)), 1e-15);
}

TEST(GaussianMixture, AggregateHistoryReturnsTheRequestedForm) {
  Rng rng(38);
  const std::vector<DiagGaussian> c = RandomComponents(3, 2, rng);
  const Eigen::VectorXd w = RandomWeights(3, rng);
  const GaussianMixture bary = AggregateHistory(c, w, HistoryForm::kBarycenter);
  ASSERT_EQ(bary.components.size(), 1u);
  EXPECT_EQ(bary.weights, Eigen::VectorXd::Ones(1));
  EXPECT_EQ(bary.components[0].mean, GaussianBarycenter(c, w).mean);
  EXPECT_EQ(bary.components[0].std, GaussianBarycenter(c, w).std);
  const GaussianMixture mix = AggregateHistory(c, w, HistoryForm::kMixture);
  EXPECT_EQ(mix.weights, w);
  ASSERT_EQ(mix.components.size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(mix.components[i].mean, c[i].mean);
  for (HistoryForm f : {HistoryForm::kBarycenter, HistoryForm::kMixture})
    EXPECT_EQ(ParseHistoryForm(ToString(f)), f);
  EXPECT_STREQ(ToString(HistoryForm::kBarycenter), "barycenter");
  EXPECT_STREQ(ToString(HistoryForm::kMixture), "mixture");
}

TEST(GaussianMixture, BadInputThrowsNamingField) {
  Rng rng(39);
  const std::vector<DiagGaussian> c = RandomComponents(2, 2, rng);
  const auto message = [](auto&& call) {
    try {
      call();
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  const auto starts = [](const std::string& what, const std::string& field) {
    return what.rfind(field + ":", 0) == 0;
  };
  const Eigen::Vector2d half(0.5, 0.5);
  // Weights must be a probability vector (sum 1 within 1e-9).
  std::string what = message([&] { GaussianBarycenter(c, Eigen::Vector2d(0.5, 0.6)); });
  EXPECT_TRUE(starts(what, "weights")) << what;
  EXPECT_NE(what.find("1.1"), std::string::npos) << what;
  EXPECT_EQ(message([&] {
              GaussianBarycenter(c, Eigen::Vector2d(0.5, 0.5 + 2e-9));
            }).rfind("weights:", 0),
            0u);
  EXPECT_EQ(message([&] { GaussianBarycenter(c, Eigen::Vector2d(0.5, 0.5 + 5e-10)); }), "no throw");
  what = message([&] { GaussianBarycenter(c, Eigen::Vector2d(1.5, -0.5)); });
  EXPECT_TRUE(starts(what, "weights")) << what;
  EXPECT_NE(what.find("-0.5"), std::string::npos) << what;
  what = message([&] { GaussianBarycenter(c, Eigen::Vector2d(std::nan(""), 1.0)); });
  EXPECT_TRUE(starts(what, "weights")) << what;
  EXPECT_NE(what.find("nan"), std::string::npos) << what;
  EXPECT_TRUE(starts(message([&] { GaussianBarycenter(c, Eigen::VectorXd::Ones(1)); }), "weights"));
  EXPECT_TRUE(starts(message([&] { GaussianBarycenter({}, Eigen::VectorXd()); }), "components"));
  std::vector<DiagGaussian> ragged = c;
  ragged[1] = GaussianBarycenterRandomGaussian(3, rng);
  EXPECT_TRUE(starts(message([&] { GaussianBarycenter(ragged, half); }), "components[1].mean"));
  std::vector<DiagGaussian> bad = c;
  bad[0].std(1) = 0.0;
  EXPECT_TRUE(starts(message([&] { GaussianBarycenter(bad, half); }), "components[0].std"));
  EXPECT_TRUE(starts(message([&] { AggregateHistory(bad, half, HistoryForm::kMixture); }),
                     "components[0].std"));
  EXPECT_TRUE(starts(message([&] {
                       GaussianMixture{Eigen::Vector2d(0.9, 0.9), c}.Mean();
                     }),
                     "mixture.weights"));
  EXPECT_TRUE(starts(message([&] {
                       GaussianMixture{half, bad}.Variance();
                     }),
                     "mixture.components[0].std"));
  const GaussianMixture mix{half, c};
  EXPECT_TRUE(starts(message([&] { mix.LogDensity(Eigen::VectorXd::Zero(3)); }), "a"));
  EXPECT_TRUE(starts(message([&] { mix.LogDensity(Eigen::Vector2d(0.0, std::nan(""))); }), "a"));
  what = message([] { ParseHistoryForm("average", "prox.history"); });
  EXPECT_TRUE(starts(what, "prox.history")) << what;
  EXPECT_NE(what.find("average"), std::string::npos) << what;
}

// RapidCheck: the barycentre is invariant under a joint permutation of components and weights.
RC_GTEST_PROP(GaussianBarycenterLaws, BarycentreIsPermutationInvariant, ()) {
  const int n = *rc::gen::inRange(1, 7);
  Rng rng(*rc::gen::inRange(0, 1000000));
  const std::vector<DiagGaussian> c = RandomComponents(n, 2, rng);
  const Eigen::VectorXd w = RandomWeights(n, rng);
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  const std::vector<int> perm = *rc::gen::exec([&] {
    std::vector<int> p = order;
    for (int i = n - 1; i > 0; --i) std::swap(p[i], p[*rc::gen::inRange(0, i + 1)]);
    return p;
  });
  std::vector<DiagGaussian> cp;
  Eigen::VectorXd wp(n);
  for (int i = 0; i < n; ++i) {
    cp.push_back(c[perm[i]]);
    wp(i) = w(perm[i]);
  }
  const DiagGaussian b = GaussianBarycenter(c, w), bp = GaussianBarycenter(cp, wp);
  RC_ASSERT((b.mean - bp.mean).lpNorm<Eigen::Infinity>() <= 1e-14 * (1.0 + b.mean.norm()));
  RC_ASSERT((b.std - bp.std).lpNorm<Eigen::Infinity>() <= 1e-14 * b.std.norm());
}

}  // namespace
}  // namespace mnemo
