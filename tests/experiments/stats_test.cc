// experiments/stats.h: IQM, stratified bootstrap, probability of improvement, Welch's t-test and
// performance profiles, checked against hand calculations from their definitions and against the
// properties that define them.
#include "experiments/stats.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "core/rng.h"
#include "tests/support/testing.h"

namespace {

using mnemo::Rng;
using mnemo::experiments::BootstrapOptions;
using mnemo::experiments::Interval;
using mnemo::experiments::TaskScores;
namespace ex = mnemo::experiments;

std::vector<double> StatsNormalSample(int n, double mean, Rng& rng) {
  std::vector<double> v(static_cast<std::size_t>(n));
  for (double& x : v) x = mean + rng.Normal();
  return v;
}

TEST(ExperimentStats, InterquartileMeanOfKnownSets) {
  // n = 8: ⌊8/4⌋ = 2 cut from each end, the mean of 3, 4, 5, 6.
  EXPECT_DOUBLE_EQ(ex::InterquartileMean({8, 1, 7, 2, 6, 3, 5, 4}), 4.5);
  // An outlier in the top quarter does not move it.
  EXPECT_DOUBLE_EQ(ex::InterquartileMean({1, 2, 3, 4, 5, 6, 7, 1000}), 4.5);
  // n = 4: one cut from each end.
  EXPECT_DOUBLE_EQ(ex::InterquartileMean({100, 1, 3, 2}), 2.5);
  // n = 5: ⌊5/4⌋ = 1 from each end.
  EXPECT_DOUBLE_EQ(ex::InterquartileMean({-50, 1, 2, 3, 50}), 2.0);
  // n < 4 trims nothing: the mean.
  EXPECT_DOUBLE_EQ(ex::InterquartileMean({1, 2, 9}), 4.0);
  mnemo::testing::ExpectThrowsNaming([] { ex::InterquartileMean({}); }, "scores");
}

TEST(ExperimentStats, MeanAndSampleStdByHand) {
  EXPECT_DOUBLE_EQ(ex::Mean({1, 2, 3, 4}), 2.5);
  EXPECT_DOUBLE_EQ(ex::SampleStd({1, 2, 3, 4}), std::sqrt(5.0 / 3.0));  // Σ(x−x̄)² = 5, n−1 = 3
  EXPECT_DOUBLE_EQ(ex::SampleStd({7}), 0.0);
}

TEST(ExperimentStats, WelchMatchesTheFormulaByHand) {
  // x̄ = 2.5, s_x² = 5/3, n = 4; ȳ = 6, s_y² = 10, k = 5.
  const ex::WelchResult r = ex::WelchTTest({1, 2, 3, 4}, {2, 4, 6, 8, 10});
  const double vx = (5.0 / 3.0) / 4.0, vy = 10.0 / 5.0;
  ASSERT_TRUE(r.defined);
  EXPECT_NEAR(r.t, (2.5 - 6.0) / std::sqrt(vx + vy), 1e-12);
  EXPECT_NEAR(r.df, (vx + vy) * (vx + vy) / (vx * vx / 3.0 + vy * vy / 4.0), 1e-12);
  EXPECT_NEAR(r.t, -2.2514, 1e-4);  // -3.5 / √2.41667
  EXPECT_NEAR(r.df, 5.5208, 1e-4);  // 5.84028 / 1.05787
  EXPECT_GT(r.p, 0.05);
  EXPECT_LT(r.p, 0.10);
}

TEST(ExperimentStats, WelchPValueMatchesClosedFormStudentT) {
  // n = k = 2 with equal variances gives ν = 2 exactly, where P(T > t) = ½(1 − t/√(t² + 2)):
  // two-sided p = 1 − |t|/√(t² + 2). x = {0, 2}, y = {3, 5}: s² = 2 each, t = −3/√2.
  const ex::WelchResult r = ex::WelchTTest({0, 2}, {3, 5});
  ASSERT_TRUE(r.defined);
  EXPECT_NEAR(r.df, 2.0, 1e-12);
  EXPECT_NEAR(r.t, -3.0 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(r.p, 1.0 - std::fabs(r.t) / std::sqrt(r.t * r.t + 2.0), 1e-12);
  // Scaling y's spread to equal x's keeps ν = 2; swapping the samples flips t, keeps p.
  const ex::WelchResult s = ex::WelchTTest({3, 5}, {0, 2});
  EXPECT_DOUBLE_EQ(s.t, -r.t);
  EXPECT_DOUBLE_EQ(s.p, r.p);
}

TEST(ExperimentStats, WelchWithoutVarianceIsUndefinedAndNeedsTwoValues) {
  const ex::WelchResult r = ex::WelchTTest({1, 1, 1}, {2, 2});
  EXPECT_FALSE(r.defined);
  EXPECT_TRUE(std::isnan(r.p));
  mnemo::testing::ExpectThrowsNaming([] { ex::WelchTTest({1}, {1, 2}); }, "x", "got 1");
  mnemo::testing::ExpectThrowsNaming([] { ex::WelchTTest({1, 2}, {}); }, "y", "got 0");
}

TEST(ExperimentStats, ProbabilityOfImprovementByHand) {
  // Separated samples: every x beats every y.
  EXPECT_DOUBLE_EQ(ex::ProbabilityOfImprovement({{10, 11, 12}}, {{1, 2, 3}}), 1.0);
  EXPECT_DOUBLE_EQ(ex::ProbabilityOfImprovement({{1, 2, 3}}, {{10, 11, 12}}), 0.0);
  // x = {4, 5}, y = {4}: S(4,4) = ½, S(5,4) = 1, mean 3/4.
  EXPECT_DOUBLE_EQ(ex::ProbabilityOfImprovement({{4, 5}}, {{4}}), 0.75);
  // x = {3, 5}, y = {2, 4, 4}: 3 beats 2 only, 5 beats all three: 4/6.
  EXPECT_DOUBLE_EQ(ex::ProbabilityOfImprovement({{3, 5}}, {{2, 4, 4}}), 4.0 / 6.0);
  // A sample against itself: ½ (ties count ½, the rest pair up).
  EXPECT_DOUBLE_EQ(ex::ProbabilityOfImprovement({{1, 2, 7}}, {{1, 2, 7}}), 0.5);
  // The mean over tasks: 1 on the first, 0 on the second.
  EXPECT_DOUBLE_EQ(ex::ProbabilityOfImprovement({{5}, {0}}, {{1}, {9}}), 0.5);
  // P(X > Y) + P(Y > X) = 1.
  const TaskScores a = {{1, 4, 4, 9}, {0.5, 2}}, b = {{2, 4, 8}, {1, 1, 3}};
  EXPECT_DOUBLE_EQ(ex::ProbabilityOfImprovement(a, b) + ex::ProbabilityOfImprovement(b, a), 1.0);
  mnemo::testing::ExpectThrowsNaming([] { ex::ProbabilityOfImprovement({{1}}, {{1}, {2}}); }, "y");
}

TEST(ExperimentStats, ProbabilityOfImprovementIntervalOfSeparatedSamplesIsOne) {
  Rng rng(3);
  const Interval ci = ex::ProbabilityOfImprovementInterval(
      {{10, 11, 12}, {5, 6}}, {{1, 2, 3}, {0, 1}}, BootstrapOptions{}, rng);
  EXPECT_DOUBLE_EQ(ci.lo, 1.0);
  EXPECT_DOUBLE_EQ(ci.hi, 1.0);
  // Overlapping samples: the interval holds the estimate and straddles ½.
  Rng rng2(3);
  const TaskScores x = {{1, 3, 5, 7}}, y = {{2, 4, 6, 8}};
  const Interval wide = ex::ProbabilityOfImprovementInterval(x, y, BootstrapOptions{}, rng2);
  const double p = ex::ProbabilityOfImprovement(x, y);
  EXPECT_LE(wide.lo, p);
  EXPECT_GE(wide.hi, p);
  EXPECT_LT(wide.lo, 0.5);
  EXPECT_GT(wide.hi, 0.5);
}

TEST(ExperimentStats, StratifiedBootstrapResamplesWithinEachTask) {
  // Task 0's runs are all < 10 and task 1's all >= 100: a replicate that mixed the strata would
  // put a large value into task 0 or change a task's size.
  const TaskScores scores = {{1, 2, 3}, {100, 200}};
  Rng rng(11);
  int bad = 0;
  auto check = [&bad](const TaskScores& s) {
    if (s.size() != 2 || s[0].size() != 3 || s[1].size() != 2) ++bad;
    for (double v : s[0]) bad += v >= 10 ? 1 : 0;
    for (double v : s[1]) bad += v < 100 ? 1 : 0;
    return s[0][0];
  };
  BootstrapOptions options;
  options.resamples = 300;
  const Interval ci = ex::StratifiedBootstrapInterval(scores, check, options, rng);
  EXPECT_EQ(bad, 0);
  EXPECT_GE(ci.lo, 1.0);
  EXPECT_LE(ci.hi, 3.0);
}

TEST(ExperimentStats, BootstrapIntervalContainsEstimateAndShrinksWithRuns) {
  Rng data(5);
  TaskScores small = {StatsNormalSample(8, 0.0, data), StatsNormalSample(8, 3.0, data)};
  TaskScores large = {StatsNormalSample(200, 0.0, data), StatsNormalSample(200, 3.0, data)};
  Rng a(1), b(1);
  BootstrapOptions options;
  options.resamples = 500;
  const Interval ci_small = ex::AggregateIqmInterval(small, options, a);
  const Interval ci_large = ex::AggregateIqmInterval(large, options, b);
  EXPECT_LE(ci_small.lo, ex::AggregateIqm(small));
  EXPECT_GE(ci_small.hi, ex::AggregateIqm(small));
  EXPECT_LE(ci_large.lo, ex::AggregateIqm(large));
  EXPECT_GE(ci_large.hi, ex::AggregateIqm(large));
  // The width falls like 1/√n: 25 times the runs, about a fifth of the width.
  EXPECT_LT(ci_large.hi - ci_large.lo, 0.4 * (ci_small.hi - ci_small.lo));
  EXPECT_GT(ci_large.hi - ci_large.lo, 0.0);
}

TEST(ExperimentStats, BootstrapIsDeterministicUnderAFixedSeed) {
  const TaskScores scores = {{1, 5, 2, 8}, {3, 3, 9}};
  // Record every replicate: the same seed gives the same sequence, another seed another one.
  auto replicates = [&scores](std::uint64_t seed) {
    std::vector<double> seen;
    Rng rng(seed);
    BootstrapOptions options;
    options.resamples = 200;
    ex::StratifiedBootstrapInterval(
        scores,
        [&seen](const TaskScores& s) {
          seen.push_back(s[0][0] + 10 * s[0][1] + 100 * s[1][0] + 1000 * s[1][2]);
          return ex::AggregateIqm(s);
        },
        options, rng);
    return seen;
  };
  EXPECT_EQ(replicates(42), replicates(42));
  EXPECT_NE(replicates(42), replicates(43));
  Rng a(42), b(42);
  const Interval x = ex::AggregateIqmInterval(scores, BootstrapOptions{}, a);
  const Interval y = ex::AggregateIqmInterval(scores, BootstrapOptions{}, b);
  EXPECT_EQ(x.lo, y.lo);
  EXPECT_EQ(x.hi, y.hi);
}

TEST(ExperimentStats, BootstrapOfConstantScoresIsAPoint) {
  Rng rng(9);
  const Interval ci = ex::AggregateIqmInterval({{4, 4}, {4, 4, 4}}, BootstrapOptions{}, rng);
  EXPECT_DOUBLE_EQ(ci.lo, 4.0);
  EXPECT_DOUBLE_EQ(ci.hi, 4.0);
}

TEST(ExperimentStats, BootstrapOptionsRejectBadValues) {
  BootstrapOptions o;
  o.resamples = 0;
  mnemo::testing::ExpectThrowsNaming([&] { o.Validate(); }, "bootstrap.resamples", "got 0");
  o = BootstrapOptions{};
  o.confidence = 1.0;
  mnemo::testing::ExpectThrowsNaming([&] { o.Validate(); }, "bootstrap.confidence", "got 1");
  Rng rng(1);
  mnemo::testing::ExpectThrowsNaming(
      [&] {
        ex::AggregateIqmInterval({{1}, {}}, BootstrapOptions{}, rng);
      },
      "scores", "task 1");
}

TEST(ExperimentStats, PerformanceProfileCountsRunsStrictlyAbove) {
  const std::vector<double> f = ex::PerformanceProfile({0.1, 0.5, 0.9}, {0.0, 0.1, 0.5, 0.95, 1.0});
  ASSERT_EQ(f.size(), 5u);
  EXPECT_DOUBLE_EQ(f[0], 1.0);
  EXPECT_DOUBLE_EQ(f[1], 2.0 / 3.0);  // 0.1 is not > 0.1
  EXPECT_DOUBLE_EQ(f[2], 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(f[3], 0.0);
  EXPECT_DOUBLE_EQ(f[4], 0.0);
  // Non-increasing in τ.
  Rng rng(2);
  const std::vector<double> runs = StatsNormalSample(50, 0.0, rng);
  std::vector<double> taus;
  for (int i = -30; i <= 30; ++i) taus.push_back(i / 10.0);
  const std::vector<double> g = ex::PerformanceProfile(runs, taus);
  for (std::size_t i = 1; i < g.size(); ++i) EXPECT_LE(g[i], g[i - 1]);
}

TEST(ExperimentStats, MeanIntervalIsStudentT) {
  // n = 2: ν = 1 (Cauchy), t_{0.975,1} = tan(π (0.975 − ½)); x = {0, 2}: s/√n = 1.
  const Interval ci = ex::MeanInterval({0, 2}, 0.95);
  const double q = std::tan(std::numbers::pi * 0.475);
  EXPECT_NEAR(ci.lo, 1.0 - q, 1e-9);
  EXPECT_NEAR(ci.hi, 1.0 + q, 1e-9);
  const Interval one = ex::MeanInterval({3}, 0.95);
  EXPECT_EQ(one.lo, 3.0);
  EXPECT_EQ(one.hi, 3.0);
}

}  // namespace
