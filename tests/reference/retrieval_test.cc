// Properties of retrieval from the evolution trace (Appendix F eq. 58, eq. 14, 20, 21, 60;
// Alg. 3 lines 14–15).
#include "reference/retrieval.h"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"
#include "tests/support/testing.h"

namespace mnemo {
namespace {

using ::mnemo::testing::ExpectThrowsNaming;

// RapidCheck runs with a fixed seed unless RC_PARAMS is already set (scripts/test.sh sets one).
[[maybe_unused]] const bool kRetrievalRapidCheckSeeded =
    (setenv("RC_PARAMS", "seed=20261213 max_success=100", 0), true);

const std::vector<Weighting> kAllWeightings = {Weighting::kSoftmax, Weighting::kMedianSoftmax,
                                               Weighting::kExpDistance,
                                               Weighting::kInverseDistance};

using ::mnemo::testing::RandomNormalMatrix;

Eigen::VectorXd RetrievalRandomVector(Eigen::Index d, Rng& rng) {
  return RandomNormalMatrix(d, 1, rng);
}

RetrievalOptions WithWeighting(Weighting weighting) {
  RetrievalOptions options;
  options.weighting = weighting;
  return options;
}

double MedianOf(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  const std::size_t n = x.size();
  return n % 2 == 1 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

// Scores on a 0.01 grid in [-range, range] (duplicates are likely: ties get exercised).
Eigen::VectorXd GenScores(int n, int range) {
  const auto v = *rc::gen::container<std::vector<int>>(
      static_cast<std::size_t>(n), rc::gen::inRange(-100 * range, 100 * range + 1));
  Eigen::VectorXd x(n);
  for (int i = 0; i < n; ++i) x(i) = v[static_cast<std::size_t>(i)] / 100.0;
  return x;
}

// ---------------------------------------------------------------------------------------------
// Neighbour selection I_k(s) and the adaptive k of eq. 20

TEST(Retrieval, AdaptiveKFollowsEq20) {
  const std::size_t unbounded = std::numeric_limits<std::size_t>::max();
  for (std::size_t m = 0; m <= 300; ++m) {
    // with K_min = 0 and K_max = ∞, eq. 20 is ⌊√m⌋: the r with r² <= m < (r + 1)²
    const std::size_t r = AdaptiveK(m, 0, unbounded);
    EXPECT_LE(r * r, m);
    EXPECT_GT((r + 1) * (r + 1), m);
    for (std::size_t k_min : {0, 1, 3, 8, 40})
      for (std::size_t k_max : {1, 2, 5, 8, 16, 1000}) {
        if (k_min > k_max) continue;
        const std::size_t k = AdaptiveK(m, k_min, k_max);
        EXPECT_EQ(k, std::min(m, std::min(k_max, std::max(k_min, r))))
            << "m=" << m << " k_min=" << k_min << " k_max=" << k_max;
      }
  }
}

TEST(Retrieval, AdaptiveKIsExactForLargePerfectSquares) {
  const std::size_t unbounded = std::numeric_limits<std::size_t>::max();
  for (std::size_t r : {std::size_t{94906265}, std::size_t{4294967295}, std::size_t{3037000499}}) {
    EXPECT_EQ(AdaptiveK(r * r, 0, unbounded), r);
    EXPECT_EQ(AdaptiveK(r * r - 1, 0, unbounded), r - 1);
    EXPECT_EQ(AdaptiveK(r * r + 1, 0, unbounded), r);
  }
  EXPECT_EQ(AdaptiveK(unbounded, 0, unbounded), std::size_t{4294967295});
}

TEST(Retrieval, NeighbourCountSelectsFixedOrAdaptiveK) {
  RetrievalOptions options;
  EXPECT_EQ(NeighbourCount(17, options), 17u);  // k = 0: all items
  options.k = 5;
  EXPECT_EQ(NeighbourCount(17, options), 5u);
  EXPECT_EQ(NeighbourCount(3, options), 3u);  // never more than m
  options.k_min = 2;
  options.k_max = 3;  // adaptive: k is ignored
  EXPECT_EQ(NeighbourCount(17, options), 3u);
  EXPECT_EQ(NeighbourCount(1, options), 1u);
  EXPECT_EQ(NeighbourCount(0, options), 0u);
}

RC_GTEST_PROP(Retrieval, TopKNeverExceedsTraceSize, ()) {
  Rng rng(*rc::gen::inRange(0, 1000));
  const int m = *rc::gen::inRange(0, 30);
  RetrievalOptions options;
  options.k = static_cast<std::size_t>(*rc::gen::inRange(0, 40));
  if (*rc::gen::inRange(0, 2) == 1) {
    options.k_max = static_cast<std::size_t>(*rc::gen::inRange(1, 40));
    options.k_min = static_cast<std::size_t>(*rc::gen::inRange(0, 40)) % (options.k_max + 1);
  }
  const RetrievalResult r = Retrieve(RetrievalRandomVector(3, rng), RandomNormalMatrix(m, 3, rng),
                                     RandomNormalMatrix(m, 2, rng), options);
  RC_ASSERT(r.indices.size() == NeighbourCount(static_cast<std::size_t>(m), options));
  RC_ASSERT(r.indices.size() <= static_cast<std::size_t>(m));
  RC_ASSERT(m == 0 || !r.indices.empty());
  if (options.k == 0 && options.k_max == 0)
    RC_ASSERT(r.indices.size() == static_cast<std::size_t>(m));
  RC_ASSERT(static_cast<std::size_t>(r.weights.size()) == r.indices.size());
  RC_ASSERT(static_cast<std::size_t>(r.scores.size()) == r.indices.size());
  RC_ASSERT(std::set<std::size_t>(r.indices.begin(), r.indices.end()).size() == r.indices.size());
}

TEST(Retrieval, NeighboursAreTheHighestScores) {
  Rng rng(21);
  const Eigen::MatrixXd keys = RandomNormalMatrix(40, 3, rng);
  const Eigen::MatrixXd values = RandomNormalMatrix(40, 2, rng);
  RetrievalOptions options;
  options.k = 7;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd query = RetrievalRandomVector(3, rng);
    const Eigen::VectorXd kappa = SimilarityScores(query, keys, options.similarity);
    const RetrievalResult r = Retrieve(query, keys, values, options);
    ASSERT_EQ(r.indices.size(), 7u);
    const std::set<std::size_t> chosen(r.indices.begin(), r.indices.end());
    for (std::size_t j = 0; j < 7; ++j) {
      EXPECT_EQ(r.scores(static_cast<Eigen::Index>(j)),
                kappa(static_cast<Eigen::Index>(r.indices[j])));
      if (j > 0) {
        EXPECT_GE(r.scores(static_cast<Eigen::Index>(j - 1)),
                  r.scores(static_cast<Eigen::Index>(j)));
      }
    }
    for (Eigen::Index i = 0; i < 40; ++i) {
      if (!chosen.count(static_cast<std::size_t>(i))) {
        EXPECT_LE(kappa(i), r.scores(6));
      }
    }
  }
}

TEST(Retrieval, TiesBrokenByLowerIndex) {
  // Rows 1, 3, 4 and 6 are the same state: equal scores, which the lower index wins.
  Rng rng(22);
  Eigen::MatrixXd keys = 5.0 * RandomNormalMatrix(8, 2, rng);
  const Eigen::Vector2d query(0.3, -0.2);
  const Eigen::Vector2d near = query + Eigen::Vector2d(1e-3, 0.0);
  for (Eigen::Index i : {6, 4, 3, 1}) keys.row(i) = near.transpose();
  const Eigen::MatrixXd values = RandomNormalMatrix(8, 1, rng);
  for (Weighting weighting : kAllWeightings) {
    RetrievalOptions options = WithWeighting(weighting);
    options.k = 3;
    const RetrievalResult r = Retrieve(query, keys, values, options);
    EXPECT_EQ(r.indices, (std::vector<std::size_t>{1, 3, 4})) << ToString(weighting);
    options.k = 0;
    const RetrievalResult all = Retrieve(query, keys, values, options);
    ASSERT_EQ(all.indices.size(), 8u);
    EXPECT_EQ(std::vector<std::size_t>(all.indices.begin(), all.indices.begin() + 4),
              (std::vector<std::size_t>{1, 3, 4, 6}));
  }
}

RC_GTEST_PROP(Retrieval, IndicesOrderedByScoreThenIndex, ()) {
  // Integer-valued keys in 1-D with the Euclidean kernel give many exact ties.
  const int m = *rc::gen::inRange(1, 25);
  const auto v =
      *rc::gen::container<std::vector<int>>(static_cast<std::size_t>(m), rc::gen::inRange(-3, 4));
  Eigen::MatrixXd keys(m, 1);
  for (int i = 0; i < m; ++i) keys(i, 0) = v[static_cast<std::size_t>(i)];
  RetrievalOptions options;
  options.similarity.kernel = SimilarityKernel::kEuclidean;
  options.k = static_cast<std::size_t>(*rc::gen::inRange(0, m + 1));
  const RetrievalResult r =
      Retrieve(Eigen::VectorXd::Zero(1), keys, Eigen::MatrixXd::Ones(m, 1), options);
  for (std::size_t j = 1; j < r.indices.size(); ++j) {
    const auto a = static_cast<Eigen::Index>(j - 1), b = static_cast<Eigen::Index>(j);
    RC_ASSERT(r.scores(a) > r.scores(b) ||
              (r.scores(a) == r.scores(b) && r.indices[j - 1] < r.indices[j]));
  }
}

TEST(Retrieval, RetrieveIsDeterministic) {
  Rng rng(23);
  const Eigen::MatrixXd keys = RandomNormalMatrix(50, 4, rng),
                        values = RandomNormalMatrix(50, 3, rng);
  const Eigen::VectorXd query = RetrievalRandomVector(4, rng);
  for (Weighting weighting : kAllWeightings) {
    RetrievalOptions options = WithWeighting(weighting);
    options.k_max = 10;
    const RetrievalResult a = Retrieve(query, keys, values, options);
    const RetrievalResult b = Retrieve(query, keys, values, options);
    EXPECT_EQ(a.indices, b.indices);
    EXPECT_EQ(a.weights, b.weights);
    EXPECT_EQ(a.aggregate, b.aggregate);
  }
}

// ---------------------------------------------------------------------------------------------
// Weights

RC_GTEST_PROP(Retrieval, WeightsSumToOne, ()) {
  const int n = *rc::gen::inRange(1, 30);
  RetrievalOptions options = WithWeighting(kAllWeightings[*rc::gen::inRange(0, 4)]);
  options.temperature = std::pow(10.0, *rc::gen::inRange(-30, 31) / 10.0);  // τ ∈ [1e-3, 1e3]
  const Eigen::VectorXd scores = GenScores(n, 5);
  const Eigen::VectorXd distances = GenScores(n, 5).cwiseAbs();
  const Eigen::VectorXd w = NeighbourWeights(scores, distances, options);
  RC_ASSERT(w.size() == n);
  RC_ASSERT(std::abs(w.sum() - 1.0) <= 1e-12);
  RC_ASSERT(w.minCoeff() >= 0.0);
  RC_ASSERT(w.allFinite());
}

TEST(Retrieval, ExtremeInputsGiveFiniteWeights) {
  const double big = 1e300;
  const Eigen::Vector3d scores(big, -big, 0.0);
  const Eigen::Vector3d distances(0.0, big, 1.0);
  for (Weighting weighting : kAllWeightings)
    for (double tau : {1e-300, 1e-8, 1.0, 1e300}) {
      RetrievalOptions options = WithWeighting(weighting);
      options.temperature = tau;
      options.similarity.eps = 1e-300;
      const Eigen::VectorXd w = NeighbourWeights(scores, distances, options);
      ASSERT_TRUE(w.allFinite()) << ToString(weighting) << " tau=" << tau << ": " << w.transpose();
      EXPECT_NEAR(w.sum(), 1.0, 1e-12);
      EXPECT_GE(w.minCoeff(), 0.0);
    }
}

TEST(Retrieval, SoftmaxMatchesEq58) {
  // w_i / w_j = exp((κ_i − κ_j) / τ) and Σ w = 1 determine eq. 58.
  Rng rng(24);
  for (double tau : {0.1, 1.0, 7.0}) {
    RetrievalOptions options;
    options.temperature = tau;
    const Eigen::VectorXd scores = RetrievalRandomVector(9, rng);
    const Eigen::VectorXd w = NeighbourWeights(scores, Eigen::VectorXd(), options);
    for (Eigen::Index i = 0; i < 9; ++i)
      EXPECT_NEAR(std::log(w(i) / w(0)), (scores(i) - scores(0)) / tau, 1e-12);
  }
}

TEST(Retrieval, SoftmaxInvariantToScoreShift) {
  Rng rng(25);
  for (Weighting weighting : {Weighting::kSoftmax, Weighting::kExpDistance}) {
    const RetrievalOptions options = WithWeighting(weighting);
    const Eigen::VectorXd scores = RetrievalRandomVector(12, rng);
    const Eigen::VectorXd w = NeighbourWeights(scores, Eigen::VectorXd(), options);
    for (double c : {-1e3, -2.5, 3.0, 1e3}) {
      const Eigen::VectorXd shifted = (scores.array() + c).matrix();
      EXPECT_LT(
          (NeighbourWeights(shifted, Eigen::VectorXd(), options) - w).lpNorm<Eigen::Infinity>(),
          1e-12)
          << ToString(weighting) << " c=" << c;
    }
  }
}

TEST(Retrieval, ExpDistanceEqualsSoftmaxOnSimilarity) {
  // exp(−(1 − κ_i)/τ) = e^{−1/τ} exp(κ_i/τ): the constant cancels in the normalisation.
  Rng rng(26);
  for (double tau : {0.05, 0.5, 1.0, 20.0}) {
    RetrievalOptions soft = WithWeighting(Weighting::kSoftmax);
    RetrievalOptions expd = WithWeighting(Weighting::kExpDistance);
    soft.temperature = expd.temperature = tau;
    const Eigen::VectorXd scores = RetrievalRandomVector(15, rng);
    EXPECT_LT((NeighbourWeights(scores, Eigen::VectorXd(), soft) -
               NeighbourWeights(scores, Eigen::VectorXd(), expd))
                  .lpNorm<Eigen::Infinity>(),
              1e-14);
  }
}

TEST(Retrieval, LowerTemperatureConcentratesWeight) {
  const Eigen::Vector4d scores(0.9, 0.5, 0.2, 0.89);
  double previous = 0.0;
  for (double tau : {100.0, 1.0, 0.1, 0.01, 1e-4}) {
    RetrievalOptions options;
    options.temperature = tau;
    const double w_best = NeighbourWeights(scores, Eigen::VectorXd(), options)(0);
    EXPECT_GT(w_best, previous);
    previous = w_best;
  }
  EXPECT_NEAR(previous, 1.0, 1e-12);  // τ → 0: arg-max
}

TEST(Retrieval, MedianSoftmaxMatchesEq21) {
  // d_i = 1 − κ_i; w_i / w_j = exp(−(d_i − d_j) / median(d)).
  Rng rng(27);
  const RetrievalOptions options = WithWeighting(Weighting::kMedianSoftmax);
  for (int n : {1, 2, 5, 8}) {
    Eigen::VectorXd scores(n);
    for (int i = 0; i < n; ++i) scores(i) = 0.8 * std::tanh(rng.Normal());  // d ∈ (0.2, 1.8)
    const Eigen::VectorXd d = (1.0 - scores.array()).matrix();
    const double median = MedianOf(std::vector<double>(d.data(), d.data() + n));
    const Eigen::VectorXd w = NeighbourWeights(scores, Eigen::VectorXd(), options);
    for (int i = 0; i < n; ++i)
      EXPECT_NEAR(std::log(w(i) / w(0)), -(d(i) - d(0)) / median, 1e-12) << "n=" << n;
  }
}

TEST(Retrieval, MedianOfEvenCountIsMeanOfMiddleValues) {
  // d = (0.1, 0.4, 0.2, 0.3): median 0.25, so w_0 / w_1 = exp(0.3 / 0.25). The median of the
  // lower middle value (0.2) would give exp(1.5), of the upper (0.3) exp(1).
  const Eigen::Vector4d scores(0.9, 0.6, 0.8, 0.7);
  const Eigen::VectorXd w =
      NeighbourWeights(scores, Eigen::VectorXd(), WithWeighting(Weighting::kMedianSoftmax));
  EXPECT_NEAR(w(0) / w(1), std::exp(0.3 / 0.25), 1e-12);
}

TEST(Retrieval, MedianSoftmaxIgnoresTemperature) {
  const Eigen::Vector3d scores(0.9, 0.1, -0.3);
  RetrievalOptions options = WithWeighting(Weighting::kMedianSoftmax);
  const Eigen::VectorXd w = NeighbourWeights(scores, Eigen::VectorXd(), options);
  options.temperature = 0.01;
  EXPECT_EQ(NeighbourWeights(scores, Eigen::VectorXd(), options), w);
}

RC_GTEST_PROP(Retrieval, MedianSoftmaxInvariantToScalingDistances, ()) {
  // eq. 21 depends on d only through d_i / median(d): scaling every d_i by c > 0 changes nothing
  // (as long as the median stays above its floor ε).
  const int n = *rc::gen::inRange(1, 20);
  Eigen::VectorXd d(n);
  const auto v =
      *rc::gen::container<std::vector<int>>(static_cast<std::size_t>(n), rc::gen::inRange(1, 201));
  for (int i = 0; i < n; ++i) d(i) = v[static_cast<std::size_t>(i)] / 100.0;  // d ∈ [0.01, 2]
  const double c = *rc::gen::inRange(1, 1001) / 100.0;                        // c ∈ [0.01, 10]
  const RetrievalOptions options = WithWeighting(Weighting::kMedianSoftmax);
  const Eigen::VectorXd w =
      NeighbourWeights((1.0 - d.array()).matrix(), Eigen::VectorXd(), options);
  const Eigen::VectorXd wc =
      NeighbourWeights((1.0 - c * d.array()).matrix(), Eigen::VectorXd(), options);
  RC_ASSERT((w - wc).lpNorm<Eigen::Infinity>() <= 1e-12);
}

RC_GTEST_PROP(Retrieval, MedianSoftmaxCapsBestToMedianRatioAtE, ()) {
  // For d_i >= 0: exp(−d_i/med) ∈ (0, 1], and the neighbour at the median has exp(−1), so no
  // neighbour outweighs a median one by more than e — eq. 21 cannot sharpen (it has no τ).
  const int n = *rc::gen::inRange(1, 20);
  const Eigen::VectorXd d = GenScores(n, 2).cwiseAbs();
  const RetrievalOptions options = WithWeighting(Weighting::kMedianSoftmax);
  const Eigen::VectorXd w =
      NeighbourWeights((1.0 - d.array()).matrix(), Eigen::VectorXd(), options);
  const double median = std::max(MedianOf(std::vector<double>(d.data(), d.data() + n)), 1e-8);
  const double w_at_median = std::exp(-1.0) / (-d.array() / median).exp().sum();
  RC_ASSERT(w.maxCoeff() <= std::exp(1.0) * w_at_median * (1.0 + 1e-12));
}

TEST(Retrieval, MedianFloorKeepsDuplicatesFinite) {
  // all d_i = 0 (exact duplicates under the Euclidean kernel shifted to κ = 1): median 0 → ε.
  const RetrievalOptions options = WithWeighting(Weighting::kMedianSoftmax);
  const Eigen::VectorXd w = NeighbourWeights(Eigen::VectorXd::Ones(5), Eigen::VectorXd(), options);
  ASSERT_TRUE(w.allFinite());
  EXPECT_LT((w.array() - 0.2).abs().maxCoeff(), 1e-15);
  // a majority of duplicates: the median is floored and the duplicates take all the weight
  const Eigen::VectorXd w2 =
      NeighbourWeights(Eigen::Vector3d(1.0, 1.0, 0.5), Eigen::VectorXd(), options);
  ASSERT_TRUE(w2.allFinite());
  EXPECT_NEAR(w2(0), 0.5, 1e-15);
  EXPECT_NEAR(w2(1), 0.5, 1e-15);
  EXPECT_EQ(w2(2), 0.0);  // exp(−0.5 / 1e-8) underflows to 0
}

TEST(Retrieval, MedianSoftmaxOfDuplicateStatesIsFinite) {
  // Retrieval from a trace whose states all equal the query, with the default mixed kernel.
  const Eigen::Vector3d query(0.5, -1.0, 2.0);
  const Eigen::MatrixXd keys = query.transpose().replicate(6, 1);
  const Eigen::MatrixXd values = Eigen::MatrixXd::Identity(6, 6);
  RetrievalOptions options = WithWeighting(Weighting::kMedianSoftmax);
  options.k_min = 2;
  options.k_max = 4;
  const RetrievalResult r = Retrieve(query, keys, values, options);
  ASSERT_EQ(r.indices, (std::vector<std::size_t>{0, 1}));  // k = max(2, ⌊√6⌋) = 2, lower indices
  EXPECT_TRUE(r.weights.allFinite());
  EXPECT_NEAR(r.weights(0), 0.5, 1e-15);
  EXPECT_NEAR(r.aggregate(0), 0.5, 1e-15);
  EXPECT_NEAR(r.aggregate.sum(), 1.0, 1e-15);
}

TEST(Retrieval, InverseDistanceWeightsFollowEq60) {
  // w_i (‖s − s_i‖ + ε) is the same for every neighbour, and Σ w = 1.
  Rng rng(28);
  const RetrievalOptions options = WithWeighting(Weighting::kInverseDistance);
  const Eigen::MatrixXd keys = RandomNormalMatrix(10, 3, rng),
                        values = RandomNormalMatrix(10, 2, rng);
  const Eigen::VectorXd query = RetrievalRandomVector(3, rng);
  const RetrievalResult r = Retrieve(query, keys, values, options);
  ASSERT_EQ(r.indices.size(), 10u);
  const double eps = options.similarity.eps;
  const double c0 = r.weights(0) * ((query - keys.row(r.indices[0]).transpose()).norm() + eps);
  for (std::size_t j = 0; j < 10; ++j) {
    const double dist =
        (query - keys.row(static_cast<Eigen::Index>(r.indices[j])).transpose()).norm();
    EXPECT_NEAR(r.weights(static_cast<Eigen::Index>(j)) * (dist + eps), c0, 1e-14);
  }
}

TEST(Retrieval, InverseDistanceDuplicateGetsAlmostAllWeight) {
  // A neighbour at distance 0 weighs 1/ε against 1/(d + ε): finite, and ≈ 1 − O(ε).
  RetrievalOptions options = WithWeighting(Weighting::kInverseDistance);
  for (double eps : {1e-8, 1e-300}) {
    options.similarity.eps = eps;
    const Eigen::VectorXd w =
        NeighbourWeights(Eigen::Vector3d(1, 0.5, 0.2), Eigen::Vector3d(0, 1, 2), options);
    ASSERT_TRUE(w.allFinite());
    EXPECT_NEAR(w(0), 1.0, 2 * eps);
    EXPECT_NEAR(w.sum(), 1.0, 1e-15);
  }
}

// ---------------------------------------------------------------------------------------------
// Aggregate ξ^hist(s) = Σ w_i ξ_i

TEST(Retrieval, AggregateIsWeightedSumOfSelectedValues) {
  Rng rng(29);
  const Eigen::MatrixXd keys = RandomNormalMatrix(30, 4, rng),
                        values = RandomNormalMatrix(30, 3, rng);
  for (Weighting weighting : kAllWeightings)
    for (std::size_t k : {0, 1, 6}) {
      RetrievalOptions options = WithWeighting(weighting);
      options.k = k;
      const RetrievalResult r = Retrieve(RetrievalRandomVector(4, rng), keys, values, options);
      Eigen::VectorXd expected = Eigen::VectorXd::Zero(3);
      for (std::size_t j = 0; j < r.indices.size(); ++j)
        expected += r.weights(static_cast<Eigen::Index>(j)) *
                    values.row(static_cast<Eigen::Index>(r.indices[j])).transpose();
      EXPECT_LT((r.aggregate - expected).lpNorm<Eigen::Infinity>(), 1e-14);
      EXPECT_FALSE(r.empty);
    }
}

RC_GTEST_PROP(Retrieval, AggregateIsConvexCombinationOfValues, ()) {
  // Σ w_i ξ_i with w on the simplex lies between the smallest and largest retrieved value, and
  // reproduces a constant signal exactly.
  Rng rng(*rc::gen::inRange(0, 1000));
  const int m = *rc::gen::inRange(1, 30);
  RetrievalOptions options = WithWeighting(kAllWeightings[*rc::gen::inRange(0, 4)]);
  options.similarity.kernel = static_cast<SimilarityKernel>(*rc::gen::inRange(0, 4));
  options.k = static_cast<std::size_t>(*rc::gen::inRange(0, m + 1));
  const Eigen::MatrixXd keys = RandomNormalMatrix(m, 3, rng),
                        values = RandomNormalMatrix(m, 2, rng);
  const RetrievalResult r = Retrieve(RetrievalRandomVector(3, rng), keys, values, options);
  for (Eigen::Index c = 0; c < 2; ++c) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t i : r.indices) {
      lo = std::min(lo, values(static_cast<Eigen::Index>(i), c));
      hi = std::max(hi, values(static_cast<Eigen::Index>(i), c));
    }
    RC_ASSERT(r.aggregate(c) >= lo - 1e-12);
    RC_ASSERT(r.aggregate(c) <= hi + 1e-12);
  }
  const Eigen::MatrixXd constant = Eigen::RowVector2d(0.7, -3.0).replicate(m, 1);
  const RetrievalResult rc_const = Retrieve(RetrievalRandomVector(3, rng), keys, constant, options);
  // Σ w_i ξ with Σ w_i = 1 up to m ulps: |error| <= m · 2.2e-16 · |ξ| <= 2e-14
  RC_ASSERT(std::abs(rc_const.aggregate(0) - 0.7) <= 1e-13);
  RC_ASSERT(std::abs(rc_const.aggregate(1) + 3.0) <= 1e-13);
}

TEST(Retrieval, TopKRenormalisesFullSoftmax) {
  // Appendix F: restricting eq. 58 to I_k(s) and renormalising = the full weights on I_k(s),
  // divided by their sum.
  Rng rng(30);
  const Eigen::MatrixXd keys = RandomNormalMatrix(25, 3, rng),
                        values = RandomNormalMatrix(25, 1, rng);
  const Eigen::VectorXd query = RetrievalRandomVector(3, rng);
  RetrievalOptions options;
  options.temperature = 0.3;
  const RetrievalResult all = Retrieve(query, keys, values, options);
  options.k = 5;
  const RetrievalResult top = Retrieve(query, keys, values, options);
  const double mass = all.weights.head(5).sum();  // `all` is ordered by score too
  for (Eigen::Index j = 0; j < 5; ++j) {
    EXPECT_EQ(top.indices[static_cast<std::size_t>(j)], all.indices[static_cast<std::size_t>(j)]);
    EXPECT_NEAR(top.weights(j), all.weights(j) / mass, 1e-14);
  }
}

TEST(Retrieval, SingleItemGetsAllWeight) {
  for (Weighting weighting : kAllWeightings) {
    const RetrievalResult r = Retrieve(Eigen::Vector2d(1, 2), Eigen::RowVector2d(-3, 0.5),
                                       Eigen::RowVector3d(4, 5, 6), WithWeighting(weighting));
    ASSERT_EQ(r.indices, std::vector<std::size_t>{0});
    EXPECT_EQ(r.weights(0), 1.0);
    EXPECT_EQ(r.aggregate, Eigen::Vector3d(4, 5, 6));
  }
}

TEST(Retrieval, EmptyTraceGivesZeroAggregate) {
  for (Weighting weighting : kAllWeightings)
    for (const Eigen::MatrixXd& keys : {Eigen::MatrixXd(0, 3), Eigen::MatrixXd()}) {
      RetrievalOptions options = WithWeighting(weighting);
      options.k_max = 4;
      const RetrievalResult r =
          Retrieve(Eigen::Vector3d(1, 2, 3), keys, Eigen::MatrixXd(0, 5), options);
      EXPECT_TRUE(r.empty);
      EXPECT_TRUE(r.indices.empty());
      EXPECT_EQ(r.weights.size(), 0);
      EXPECT_EQ(r.scores.size(), 0);
      ASSERT_EQ(r.aggregate.size(), 5);
      EXPECT_TRUE(r.aggregate.isZero(0.0));
    }
  EXPECT_EQ(NeighbourWeights(Eigen::VectorXd(), Eigen::VectorXd(), RetrievalOptions{}).size(), 0);
}

TEST(Retrieval, AttentionKernelRetrieves) {
  Rng rng(31);
  RetrievalOptions options;
  options.similarity.kernel = SimilarityKernel::kAttention;
  options.similarity.w_query = RandomNormalMatrix(2, 3, rng);
  options.similarity.w_key = RandomNormalMatrix(2, 3, rng);
  options.k = 4;
  const RetrievalResult r = Retrieve(RetrievalRandomVector(3, rng), RandomNormalMatrix(9, 3, rng),
                                     RandomNormalMatrix(9, 2, rng), options);
  EXPECT_EQ(r.indices.size(), 4u);
  EXPECT_NEAR(r.weights.sum(), 1.0, 1e-14);
}

// ---------------------------------------------------------------------------------------------
// Validation and names

TEST(Retrieval, BadInputThrowsNamingField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Eigen::Vector2d query(1, 2);
  const Eigen::MatrixXd keys = Eigen::MatrixXd::Ones(3, 2), values = Eigen::MatrixXd::Ones(3, 4);
  for (double tau : {0.0, -1.0, nan, std::numeric_limits<double>::infinity()}) {
    RetrievalOptions options;
    options.temperature = tau;
    ExpectThrowsNaming([&] { Retrieve(query, keys, values, options); }, "temperature");
    ExpectThrowsNaming([&] { NeighbourWeights(Eigen::Vector2d(1, 2), Eigen::VectorXd(), options); },
                       "temperature");
  }
  RetrievalOptions options;
  options.similarity.alpha = 2.0;
  ExpectThrowsNaming([&] { options.Validate(); }, "alpha");
  options = {};
  options.similarity.eps = 0.0;
  ExpectThrowsNaming([&] { Retrieve(query, keys, values, options); }, "eps");
  options = {};
  options.k_min = 5;
  options.k_max = 4;
  ExpectThrowsNaming([&] { Retrieve(query, keys, values, options); }, "k_min");
  ExpectThrowsNaming([&] { NeighbourCount(10, options); }, "k_min");
  options.k_max = 0;  // k_min is unused without k_max
  EXPECT_NO_THROW(options.Validate());
  ExpectThrowsNaming([&] { AdaptiveK(10, 5, 4); }, "k_min");
  ExpectThrowsNaming([&] { AdaptiveK(10, 0, 0); }, "k_max");
  options = {};
  options.similarity.kernel = SimilarityKernel::kAttention;
  ExpectThrowsNaming([&] { Retrieve(query, keys, values, options); }, "w_query");
  options = {};
  ExpectThrowsNaming([&] { Retrieve(query, keys, Eigen::MatrixXd::Ones(2, 4), options); },
                     "values rows");
  Eigen::MatrixXd bad = values;
  bad(2, 3) = nan;
  ExpectThrowsNaming([&] { Retrieve(query, keys, bad, options); }, "values");
  ExpectThrowsNaming([&] { Retrieve(Eigen::Vector3d(1, 2, 3), keys, values, options); },
                     "keys cols");
  ExpectThrowsNaming([&] { Retrieve(Eigen::Vector2d(nan, 2), keys, values, options); }, "query");
  ExpectThrowsNaming([&] { NeighbourWeights(Eigen::Vector2d(nan, 2), Eigen::VectorXd(), options); },
                     "scores");
  options.weighting = Weighting::kInverseDistance;
  ExpectThrowsNaming(
      [&] { NeighbourWeights(Eigen::Vector2d(1, 2), Eigen::Vector3d(1, 2, 3), options); },
      "distances");
  ExpectThrowsNaming(
      [&] { NeighbourWeights(Eigen::Vector2d(1, 2), Eigen::Vector2d(1, -2), options); },
      "distances");
}

TEST(Retrieval, ParseInvertsToString) {
  for (Weighting weighting : kAllWeightings)
    EXPECT_EQ(ParseWeighting(ToString(weighting)), weighting);
}

TEST(Retrieval, ParseRejectsOtherNamesAndListsValidOnes) {
  for (const char* bad : {"", "Softmax", "median", "exp-distance", "inverse_distance "}) {
    try {
      ParseWeighting(bad);
      ADD_FAILURE() << "'" << bad << "' was accepted";
    } catch (const InvalidArgument& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind("weighting:", 0), 0u) << what;
      for (Weighting weighting : kAllWeightings)
        EXPECT_NE(what.find(ToString(weighting)), std::string::npos) << what;
    }
  }
}

}  // namespace
}  // namespace mnemo
