// Properties of the state-similarity kernels κ(s, s_i) (Appendix F, eq. 19, 59, 60, 61).
#include "reference/state_similarity.h"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"
#include "tests/support/testing.h"

namespace mnemo {
namespace {

using ::mnemo::testing::ExpectThrowsNaming;

// RapidCheck runs with a fixed seed unless RC_PARAMS is already set (scripts/test.sh sets one).
[[maybe_unused]] const bool kStateSimilarityRapidCheckSeeded =
    (setenv("RC_PARAMS", "seed=20261213 max_success=100", 0), true);

const std::vector<SimilarityKernel> kAllKernels = {
    SimilarityKernel::kMixed, SimilarityKernel::kCosine, SimilarityKernel::kEuclidean,
    SimilarityKernel::kInverseDistance, SimilarityKernel::kAttention};

Eigen::VectorXd StateSimilarityRandomVector(Eigen::Index d, Rng& rng) {
  Eigen::VectorXd x(d);
  for (Eigen::Index j = 0; j < d; ++j) x(j) = rng.Normal();
  return x;
}

using ::mnemo::testing::RandomNormalMatrix;

// Options for `kernel`; attention gets fixed projections W_q, W_k ∈ R^{3×d_s}.
SimilarityOptions OptionsFor(SimilarityKernel kernel, Eigen::Index d_s, std::uint64_t seed = 5) {
  SimilarityOptions options;
  options.kernel = kernel;
  if (kernel == SimilarityKernel::kAttention) {
    Rng rng(seed);
    options.w_query = RandomNormalMatrix(3, d_s, rng);
    options.w_key = RandomNormalMatrix(3, d_s, rng);
  }
  return options;
}

// A state of dimension d with entries in [-10, 10] on a 0.01 grid, the zero vector 1 time in 5.
Eigen::VectorXd GenState(int d) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(d);
  if (*rc::gen::inRange(0, 5) == 0) return x;
  const auto v = *rc::gen::container<std::vector<int>>(d, rc::gen::inRange(-1000, 1001));
  for (int j = 0; j < d; ++j) x(j) = v[static_cast<std::size_t>(j)] / 100.0;
  return x;
}

RC_GTEST_PROP(StateSimilarity, MixedKernelIsSymmetric, ()) {
  const int d = *rc::gen::inRange(1, 9);
  const Eigen::VectorXd s = GenState(d);
  const Eigen::VectorXd s_i = GenState(d);
  SimilarityOptions options;
  options.alpha = *rc::gen::inRange(0, 101) / 100.0;
  RC_ASSERT(Similarity(s, s_i, options) == Similarity(s_i, s, options));
}

RC_GTEST_PROP(StateSimilarity, MixedKernelLiesInMinusOneToOne, ()) {
  // cos ∈ [−1, 1] and ‖s − s_i‖ <= ‖s‖ + ‖s_i‖ <= 2 max(‖s‖, ‖s_i‖), so the proximity term of
  // eq. 19 is in (−1, 1] and so is the convex combination; hence d_i = 1 − sim ∈ [0, 2).
  const int d = *rc::gen::inRange(1, 9);
  const Eigen::VectorXd s = GenState(d);
  const Eigen::VectorXd s_i = GenState(d);
  SimilarityOptions options;
  options.alpha = *rc::gen::inRange(0, 101) / 100.0;
  const double sim = Similarity(s, s_i, options);
  RC_ASSERT(sim >= -1.0);
  RC_ASSERT(sim <= 1.0);
}

RC_GTEST_PROP(StateSimilarity, MixedKernelIsAffineInAlpha, ()) {
  // eq. 19: sim_α = α sim_1 + (1 − α) sim_0, with sim_1 the cosine and sim_0 the proximity term.
  const int d = *rc::gen::inRange(1, 9);
  const Eigen::VectorXd s = GenState(d);
  const Eigen::VectorXd s_i = GenState(d);
  SimilarityOptions options;
  options.alpha = 1.0;
  const double sim1 = Similarity(s, s_i, options);
  options.alpha = 0.0;
  const double sim0 = Similarity(s, s_i, options);
  options.alpha = *rc::gen::inRange(0, 101) / 100.0;
  const double sim = Similarity(s, s_i, options);
  RC_ASSERT(std::abs(sim - (options.alpha * sim1 + (1.0 - options.alpha) * sim0)) <= 1e-15);
}

TEST(StateSimilarity, MixedKernelAtAlphaOneIsCosine) {
  Rng rng(1);
  SimilarityOptions mixed;
  mixed.alpha = 1.0;
  const SimilarityOptions cosine = OptionsFor(SimilarityKernel::kCosine, 4);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd s = StateSimilarityRandomVector(4, rng),
                          s_i = StateSimilarityRandomVector(4, rng);
    EXPECT_DOUBLE_EQ(Similarity(s, s_i, mixed), Similarity(s, s_i, cosine));
  }
}

TEST(StateSimilarity, MixedKernelMatchesEq19OnOrthogonalPair) {
  // s = (3, 0), s_i = (0, 4): cos = 0, ‖s − s_i‖ = 5, max(‖s‖, ‖s_i‖) = 4.
  const Eigen::Vector2d s(3.0, 0.0), s_i(0.0, 4.0);
  SimilarityOptions options;
  options.alpha = 0.3;
  EXPECT_NEAR(Similarity(s, s_i, options), 0.7 * (1.0 - 5.0 / (4.0 + options.eps)), 1e-15);
}

TEST(StateSimilarity, SymmetricKernelsAreSymmetric) {
  Rng rng(2);
  for (SimilarityKernel kernel :
       {SimilarityKernel::kMixed, SimilarityKernel::kCosine, SimilarityKernel::kEuclidean,
        SimilarityKernel::kInverseDistance}) {
    const SimilarityOptions options = OptionsFor(kernel, 5);
    for (int trial = 0; trial < 50; ++trial) {
      const Eigen::VectorXd s = StateSimilarityRandomVector(5, rng),
                            s_i = StateSimilarityRandomVector(5, rng);
      EXPECT_EQ(Similarity(s, s_i, options), Similarity(s_i, s, options)) << ToString(kernel);
    }
  }
}

TEST(StateSimilarity, AttentionIsSymmetricWhenProjectionsAreEqual) {
  Rng rng(3);
  SimilarityOptions options = OptionsFor(SimilarityKernel::kAttention, 5);
  options.w_key = options.w_query;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd s = StateSimilarityRandomVector(5, rng),
                          s_i = StateSimilarityRandomVector(5, rng);
    EXPECT_NEAR(Similarity(s, s_i, options), Similarity(s_i, s, options), 1e-12);
  }
}

TEST(StateSimilarity, AttentionIsAsymmetricForDistinctProjections) {
  // W_q = [1 0], W_k = [0 1], d = 1: κ(s, s_i) = s_1 (s_i)_2, so κ(e1, e2) = 1 but κ(e2, e1) = 0.
  SimilarityOptions options;
  options.kernel = SimilarityKernel::kAttention;
  options.w_query = Eigen::RowVector2d(1.0, 0.0);
  options.w_key = Eigen::RowVector2d(0.0, 1.0);
  const Eigen::Vector2d e1(1.0, 0.0), e2(0.0, 1.0);
  EXPECT_DOUBLE_EQ(Similarity(e1, e2, options), 1.0);
  EXPECT_DOUBLE_EQ(Similarity(e2, e1, options), 0.0);
}

TEST(StateSimilarity, AttentionIsScaledInnerProductOfProjections) {
  // eq. 61 with W_q = W_k = I_d: κ = ⟨s, s_i⟩ / √d; and κ is bilinear.
  Rng rng(4);
  const Eigen::Index d = 4;
  SimilarityOptions options;
  options.kernel = SimilarityKernel::kAttention;
  options.w_query = Eigen::MatrixXd::Identity(d, d);
  options.w_key = Eigen::MatrixXd::Identity(d, d);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd s = StateSimilarityRandomVector(d, rng),
                          s_i = StateSimilarityRandomVector(d, rng);
    EXPECT_NEAR(Similarity(s, s_i, options), s.dot(s_i) / 2.0, 1e-14);
    EXPECT_NEAR(Similarity(-2.5 * s, s_i, options), -2.5 * Similarity(s, s_i, options), 1e-13);
  }
}

TEST(StateSimilarity, ZeroVectorsGiveFiniteScores) {
  Rng rng(6);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(3);
  const Eigen::VectorXd x = StateSimilarityRandomVector(3, rng);
  for (SimilarityKernel kernel : kAllKernels) {
    const SimilarityOptions options = OptionsFor(kernel, 3);
    for (const auto& [a, b] : std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>>{
             {zero, zero}, {zero, x}, {x, zero}, {x, x}}) {
      const double kappa = Similarity(a, b, options);
      EXPECT_TRUE(std::isfinite(kappa)) << ToString(kernel) << " gave " << kappa;
    }
  }
}

TEST(StateSimilarity, KernelsAtZeroVectorsTakeTheirLimitValues) {
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(3);
  const Eigen::Vector3d x(1.0, -2.0, 0.5);
  // mixed: cos = 0 and the proximity term is 1 − 0 / ε = 1 at (0, 0), 1 − ‖x‖ / (‖x‖ + ε) at (0, x)
  SimilarityOptions mixed;
  EXPECT_DOUBLE_EQ(Similarity(zero, zero, mixed), 1.0 - mixed.alpha);
  EXPECT_NEAR(Similarity(zero, x, mixed), (1.0 - mixed.alpha) * mixed.eps / (x.norm() + mixed.eps),
              1e-15);
  EXPECT_EQ(Similarity(zero, x, OptionsFor(SimilarityKernel::kCosine, 3)), 0.0);
  EXPECT_EQ(Similarity(zero, zero, OptionsFor(SimilarityKernel::kEuclidean, 3)), 0.0);
  const SimilarityOptions inverse = OptionsFor(SimilarityKernel::kInverseDistance, 3);
  EXPECT_DOUBLE_EQ(Similarity(x, x, inverse), 1.0 / inverse.eps);  // a duplicate: 1 / ε
}

TEST(StateSimilarity, DuplicateIsMostSimilar) {
  // κ(s, s) >= κ(s, s_i) for every kernel whose maximiser is the duplicate (all but attention).
  Rng rng(7);
  for (SimilarityKernel kernel :
       {SimilarityKernel::kMixed, SimilarityKernel::kCosine, SimilarityKernel::kEuclidean,
        SimilarityKernel::kInverseDistance}) {
    const SimilarityOptions options = OptionsFor(kernel, 4);
    for (int trial = 0; trial < 50; ++trial) {
      const Eigen::VectorXd s = StateSimilarityRandomVector(4, rng),
                            s_i = StateSimilarityRandomVector(4, rng);
      EXPECT_GE(Similarity(s, s, options), Similarity(s, s_i, options)) << ToString(kernel);
    }
  }
}

TEST(StateSimilarity, CosineOfSelfIsOneUpToEps) {
  // ⟨s, s⟩ / (‖s‖² + ε) = 1 − ε / (‖s‖² + ε): the ε of the denominator keeps it below 1.
  Rng rng(8);
  const SimilarityOptions options = OptionsFor(SimilarityKernel::kCosine, 6);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd s = 1e-3 * StateSimilarityRandomVector(6, rng);
    const double expected = 1.0 - options.eps / (s.squaredNorm() + options.eps);
    EXPECT_NEAR(Similarity(s, s, options), expected, 1e-14);
    EXPECT_LT(Similarity(s, s, options), 1.0);
  }
}

TEST(StateSimilarity, CosineInvariantToPositiveScaling) {
  // With ε → 0 the cosine is exactly scale-invariant; ε = 1e-300 removes its effect at unit scale,
  // leaving only rounding (a few ulps of the dot product and norms: 1e-14 is ~50 ulps).
  Rng rng(9);
  SimilarityOptions options = OptionsFor(SimilarityKernel::kCosine, 5);
  options.eps = 1e-300;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd s = StateSimilarityRandomVector(5, rng),
                          s_i = StateSimilarityRandomVector(5, rng);
    const double c = std::exp(3.0 * rng.Normal());
    EXPECT_NEAR(Similarity(c * s, s_i, options), Similarity(s, s_i, options), 1e-14);
    EXPECT_NEAR(Similarity(s, c * s_i, options), Similarity(s, s_i, options), 1e-14);
  }
}

TEST(StateSimilarity, MixedKernelInvariantToJointScaling) {
  // Both terms of eq. 19 are homogeneous of degree 0 in (s, s_i) when ε → 0.
  Rng rng(10);
  SimilarityOptions options;
  options.eps = 1e-300;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd s = StateSimilarityRandomVector(5, rng),
                          s_i = StateSimilarityRandomVector(5, rng);
    const double c = std::exp(3.0 * rng.Normal());
    EXPECT_NEAR(Similarity(c * s, c * s_i, options), Similarity(s, s_i, options), 1e-14);
  }
}

TEST(StateSimilarity, EuclideanIsNegativeSquaredDistanceAndTranslationInvariant) {
  Rng rng(11);
  const SimilarityOptions options = OptionsFor(SimilarityKernel::kEuclidean, 3);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd s = StateSimilarityRandomVector(3, rng),
                          delta = StateSimilarityRandomVector(3, rng),
                          t = StateSimilarityRandomVector(3, rng);
    EXPECT_NEAR(Similarity(s, s + delta, options), -delta.squaredNorm(), 1e-13);
    EXPECT_NEAR(Similarity(s + t, s + delta + t, options), Similarity(s, s + delta, options),
                1e-13);
  }
}

TEST(StateSimilarity, InverseDistanceDecreasesWithDistance) {
  const SimilarityOptions options = OptionsFor(SimilarityKernel::kInverseDistance, 2);
  const Eigen::Vector2d s(0.5, -1.0), u(0.6, 0.8);  // u a unit vector
  double previous = std::numeric_limits<double>::infinity();
  for (double r : {0.0, 1e-6, 0.1, 1.0, 10.0}) {
    const double kappa = Similarity(s, s + r * u, options);
    EXPECT_NEAR(kappa, 1.0 / (r + options.eps), 1e-9 / (r + options.eps));
    EXPECT_LT(kappa, previous);
    previous = kappa;
  }
}

TEST(StateSimilarity, ScoresAgreeWithPairwiseSimilarity) {
  Rng rng(12);
  const Eigen::VectorXd query = StateSimilarityRandomVector(4, rng);
  const Eigen::MatrixXd keys = RandomNormalMatrix(7, 4, rng);
  for (SimilarityKernel kernel : kAllKernels) {
    const SimilarityOptions options = OptionsFor(kernel, 4);
    const Eigen::VectorXd scores = SimilarityScores(query, keys, options);
    ASSERT_EQ(scores.size(), 7);
    for (Eigen::Index i = 0; i < 7; ++i)
      EXPECT_EQ(scores(i), Similarity(query, keys.row(i).transpose(), options));
  }
}

TEST(StateSimilarity, EmptyKeysGiveEmptyScores) {
  for (SimilarityKernel kernel : kAllKernels) {
    EXPECT_EQ(
        SimilarityScores(Eigen::VectorXd::Ones(4), Eigen::MatrixXd(0, 4), OptionsFor(kernel, 4))
            .size(),
        0);
  }
  EXPECT_EQ(SimilarityScores(Eigen::VectorXd::Ones(4), Eigen::MatrixXd()).size(), 0);
}

TEST(StateSimilarity, ParseInvertsToString) {
  for (SimilarityKernel kernel : kAllKernels)
    EXPECT_EQ(ParseSimilarityKernel(ToString(kernel)), kernel);
  EXPECT_STREQ(ToString(SimilarityKernel::kInverseDistance), "inverse_distance");
}

TEST(StateSimilarity, ParseRejectsOtherNamesAndListsValidOnes) {
  for (const char* bad : {"", "Mixed", "mixed ", "cos", "inverse-distance", "l2"}) {
    try {
      ParseSimilarityKernel(bad, "similarity.kernel");
      ADD_FAILURE() << "'" << bad << "' was accepted";
    } catch (const InvalidArgument& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind("similarity.kernel:", 0), 0u) << what;
      EXPECT_NE(what.find("'" + std::string(bad) + "'"), std::string::npos) << what;
      for (SimilarityKernel kernel : kAllKernels)
        EXPECT_NE(what.find(ToString(kernel)), std::string::npos) << what;
    }
  }
}

TEST(StateSimilarity, BadInputThrowsNamingField) {
  const Eigen::Vector3d s(1.0, 2.0, 3.0), s_i(0.0, 1.0, 0.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  SimilarityOptions options;
  options.alpha = -0.1;
  ExpectThrowsNaming([&] { Similarity(s, s_i, options); }, "alpha");
  options.alpha = 1.5;
  ExpectThrowsNaming([&] { Similarity(s, s_i, options); }, "alpha");
  options.alpha = nan;
  ExpectThrowsNaming([&] { options.Validate(); }, "alpha");
  options = {};
  options.eps = 0.0;
  ExpectThrowsNaming([&] { Similarity(s, s_i, options); }, "eps");
  options.eps = -1e-8;
  ExpectThrowsNaming([&] { SimilarityScores(s, Eigen::MatrixXd(0, 3), options); }, "eps");
  options = {};
  ExpectThrowsNaming([&] { Similarity(s, Eigen::Vector2d(1.0, 2.0), options); }, "s_i");
  ExpectThrowsNaming([&] { Similarity(Eigen::Vector3d(nan, 0.0, 0.0), s_i, options); }, "s");
  ExpectThrowsNaming(
      [&] {
        Similarity(s, Eigen::Vector3d(0.0, std::numeric_limits<double>::infinity(), 0.0), options);
      },
      "s_i");
  ExpectThrowsNaming([&] { SimilarityScores(s, Eigen::MatrixXd::Ones(2, 4), options); },
                     "keys cols");
  Eigen::MatrixXd bad_keys = Eigen::MatrixXd::Ones(2, 3);
  bad_keys(1, 2) = nan;
  ExpectThrowsNaming([&] { SimilarityScores(s, bad_keys, options); }, "keys");
  ExpectThrowsNaming([&] { SimilarityScores(Eigen::Vector3d(nan, 0, 0), bad_keys, options); },
                     "query");

  SimilarityOptions attention;
  attention.kernel = SimilarityKernel::kAttention;
  ExpectThrowsNaming([&] { Similarity(s, s_i, attention); }, "w_query");
  attention.w_query = Eigen::MatrixXd::Ones(2, 3);
  ExpectThrowsNaming([&] { Similarity(s, s_i, attention); }, "w_key");
  attention.w_key = Eigen::MatrixXd::Ones(4, 3);
  ExpectThrowsNaming([&] { Similarity(s, s_i, attention); }, "w_key rows");
  attention.w_key = Eigen::MatrixXd::Ones(2, 2);
  ExpectThrowsNaming([&] { Similarity(s, s_i, attention); }, "w_key cols");
  attention.w_key = Eigen::MatrixXd::Ones(2, 3);
  attention.w_key(0, 0) = nan;
  ExpectThrowsNaming([&] { Similarity(s, s_i, attention); }, "w_key");
  attention.w_key(0, 0) = 1.0;
  EXPECT_NO_THROW(Similarity(s, s_i, attention));
  ExpectThrowsNaming([&] { Similarity(Eigen::Vector2d(1, 2), Eigen::Vector2d(1, 2), attention); },
                     "s");
  ExpectThrowsNaming(
      [&] { SimilarityScores(Eigen::Vector2d(1, 2), Eigen::MatrixXd(0, 2), attention); }, "query");
}

TEST(StateSimilarity, ProjectionsAreIgnoredByOtherKernels) {
  SimilarityOptions options;  // mixed, with junk projections that attention would reject
  options.w_query = Eigen::MatrixXd::Ones(2, 7);
  EXPECT_NO_THROW(options.Validate());
}

TEST(StateSimilarity, OverflowThrowsInsteadOfReturningInf) {
  // ‖s − s_i‖² of entries 1e200 is not representable; the kernel refuses instead of returning -inf.
  const Eigen::Vector2d s(1e200, 0.0), s_i(-1e200, 0.0);
  ExpectThrowsNaming([&] { Similarity(s, s_i, OptionsFor(SimilarityKernel::kEuclidean, 2)); }, "s");
  ExpectThrowsNaming(
      [&] { SimilarityScores(s, s_i.transpose(), OptionsFor(SimilarityKernel::kCosine, 2)); },
      "keys");
}

}  // namespace
}  // namespace mnemo
