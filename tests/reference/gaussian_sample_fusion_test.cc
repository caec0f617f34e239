// Alg. 3's Gaussian sample fusion (lines 17–19, 24, 26–28) as written, and the barycentric reading.
//
// What the algebra implies (and the tests check), with P* ∈ U(1/n, 1/n):
//   kAsWritten, Ã = P*ᵀA:      mean(Ã) = (1/n) 1ᵀP*ᵀA = (1/n)(P*1)ᵀA = mean(A)/n,
//                              std(Ã) = std(n P*ᵀA)/n ≤ std(A)/n (law of total variance);
//   kBarycentricProjection:    mean(n P*ᵀA) = mean(A) exactly — the source mean, not μ_hist;
//                              as ε → 0, n P*ᵀA is a permutation of A's rows (std(A) too);
//   both: C_pq = ‖a_p − (b_q + c)‖² differs from ‖a_p − b_q‖² by a row term plus a column term,
//         so P* and the fused Gaussian do not depend on a translation c of the target samples —
//         with shared noise, the output does not depend on μ_hist at all.
#include "reference/gaussian_sample_fusion.h"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <numeric>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"
#include "tests/support/testing.h"

namespace mnemo {
namespace {

using ::mnemo::testing::DoubleInRange;

const bool kGaussianSampleFusionRapidCheckSeed = [] {
  return setenv("RC_PARAMS", "seed=2728", 0) == 0;
}();

Eigen::MatrixXd Normals(
    Eigen::Index n, Eigen::Index d, Rng& rng, double scale = 1.0, double shift = 0.0) {
  Eigen::MatrixXd x(n, d);
  for (Eigen::Index p = 0; p < n; ++p)
    for (Eigen::Index j = 0; j < d; ++j) x(p, j) = shift + scale * rng.Normal();
  return x;
}

GaussianSampleFusionOptions GaussianSampleFusionTestOptions(double epsilon,
                                                            SampleTransport transport,
                                                            int ddof = 0) {
  GaussianSampleFusionOptions o;
  o.sinkhorn.epsilon = epsilon;
  o.sinkhorn.tol = 1e-13;
  o.sinkhorn.max_iter = 1000000;
  o.transport = transport;
  o.ddof = ddof;
  return o;
}

Eigen::VectorXd ColumnStd(const Eigen::MatrixXd& x, int ddof) {
  const Eigen::RowVectorXd mean = x.colwise().mean();
  return ((x.rowwise() - mean).array().square().colwise().sum() /
          static_cast<double>(x.rows() - ddof))
      .sqrt()
      .transpose();
}

TEST(GaussianSampleFusion, TransportedIsPlanTransposeTimesSource) {
  Rng rng(201);
  const Eigen::MatrixXd a = Normals(7, 3, rng), b = Normals(7, 3, rng, 2.0, 1.0);
  const GaussianSampleFusionResult r =
      GaussianSampleFuse(a, b, GaussianSampleFusionTestOptions(0.5, SampleTransport::kAsWritten));
  ASSERT_TRUE(r.sinkhorn.converged) << r.sinkhorn.message;
  // Line 19: C_pq = ‖a_p − b_q‖², marginals 1/n; recompute the plan from that instance.
  Eigen::MatrixXd cost(7, 7);
  for (int p = 0; p < 7; ++p)
    for (int q = 0; q < 7; ++q) cost(p, q) = (a.row(p) - b.row(q)).squaredNorm();
  SinkhornOptions so = GaussianSampleFusionTestOptions(0.5, SampleTransport::kAsWritten).sinkhorn;
  const Eigen::VectorXd w = Eigen::VectorXd::Constant(7, 1.0 / 7.0);
  const SinkhornResult ref = Sinkhorn(w, w, cost, so);
  EXPECT_LE((ref.plan - r.sinkhorn.plan).lpNorm<Eigen::Infinity>(), 1e-15);
  EXPECT_LE((r.transported - r.sinkhorn.plan.transpose() * a).lpNorm<Eigen::Infinity>(), 1e-15);
  EXPECT_LE((r.fused.mean - r.transported.colwise().mean().transpose()).lpNorm<Eigen::Infinity>(),
            1e-15);
  EXPECT_LE((r.fused.std - ColumnStd(r.transported, 0)).lpNorm<Eigen::Infinity>(), 1e-15);
}

TEST(GaussianSampleFusion, GaussianSampleFusionMeanShrinksByN) {
  // mean(P*ᵀA) = (P*1)ᵀA / n = mean(A)/n, up to ‖P*1 − 1/n‖₁ max|A| / n ≤ tol max|A| / n.
  Rng rng(202);
  for (Eigen::Index n : {2, 5, 16, 40}) {
    const Eigen::MatrixXd a = Normals(n, 2, rng, 1.0, 3.0), b = Normals(n, 2, rng, 0.5, -1.0);
    const GaussianSampleFusionResult r =
        GaussianSampleFuse(a, b, GaussianSampleFusionTestOptions(0.5, SampleTransport::kAsWritten));
    ASSERT_TRUE(r.sinkhorn.converged) << r.sinkhorn.message;
    const Eigen::VectorXd expected = a.colwise().mean().transpose() / static_cast<double>(n);
    EXPECT_LE((r.fused.mean - expected).lpNorm<Eigen::Infinity>(),
              1e-13 * a.cwiseAbs().maxCoeff() + 1e-15)
        << "n " << n;
    // Nowhere near either the source mean (~3) or the target mean (~−1) once n is large.
    if (n >= 16) {
      EXPECT_LT(r.fused.mean.cwiseAbs().maxCoeff(), 0.5);
    }
  }
}

TEST(GaussianSampleFusion, AsWrittenStdIsBarycentricStdOverN) {
  Rng rng(203);
  for (int ddof : {0, 1}) {
    const Eigen::Index n = 9;
    const Eigen::MatrixXd a = Normals(n, 3, rng), b = Normals(n, 3, rng, 1.5);
    const auto w = GaussianSampleFuse(
        a, b, GaussianSampleFusionTestOptions(1.0, SampleTransport::kAsWritten, ddof));
    const auto bary = GaussianSampleFuse(
        a, b, GaussianSampleFusionTestOptions(1.0, SampleTransport::kBarycentricProjection, ddof));
    ASSERT_TRUE(w.sinkhorn.converged && bary.sinkhorn.converged);
    EXPECT_LE((w.fused.std * static_cast<double>(n) - bary.fused.std).lpNorm<Eigen::Infinity>(),
              1e-13);
    EXPECT_LE((w.transported * static_cast<double>(n) - bary.transported).lpNorm<Eigen::Infinity>(),
              1e-13);
  }
}

TEST(GaussianSampleFusion, FusedStdIsAtMostSourceStd) {
  // Law of total variance under the coupling P*: T_q = E[A | q] has Var(T) ≤ Var(A) (weights 1/n).
  Rng rng(204);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Index n = 4 + trial;
    const Eigen::MatrixXd a = Normals(n, 2, rng), b = Normals(n, 2, rng, 1.5);
    for (double eps : {5.0, 2.0, 1.0}) {
      const auto bary = GaussianSampleFuse(
          a, b, GaussianSampleFusionTestOptions(eps, SampleTransport::kBarycentricProjection));
      const auto w = GaussianSampleFuse(
          a, b, GaussianSampleFusionTestOptions(eps, SampleTransport::kAsWritten));
      ASSERT_TRUE(bary.sinkhorn.converged) << bary.sinkhorn.message;
      const Eigen::VectorXd source_std = ColumnStd(a, 0);
      for (Eigen::Index j = 0; j < 2; ++j) {
        EXPECT_LE(bary.fused.std(j), source_std(j) + 1e-12);
        EXPECT_LE(w.fused.std(j), source_std(j) / static_cast<double>(n) + 1e-12);
      }
    }
  }
}

TEST(GaussianSampleFusion, BarycentricProjectionPreservesSourceMean) {
  // mean(n P*ᵀA) = (P*1)ᵀA = mean(A): the fused mean is the current policy's sample mean.
  Rng rng(205);
  for (Eigen::Index n : {2, 6, 20}) {
    const Eigen::MatrixXd a = Normals(n, 3, rng, 1.0, 2.0), b = Normals(n, 3, rng, 1.0, -4.0);
    for (double eps : {10.0, 1.0, 0.5}) {
      const auto r = GaussianSampleFuse(
          a, b, GaussianSampleFusionTestOptions(eps, SampleTransport::kBarycentricProjection));
      ASSERT_TRUE(r.sinkhorn.converged) << r.sinkhorn.message;
      EXPECT_LE((r.fused.mean - a.colwise().mean().transpose()).lpNorm<Eigen::Infinity>(),
                1e-12 * a.cwiseAbs().maxCoeff());
    }
  }
}

TEST(GaussianSampleFusion, BarycentricProjectionTendsToAPermutationOfSourceAsEpsilonShrinks) {
  // 1-D: as ε → 0, P* → the monotone matching / n, so row q of n P*ᵀA tends to the source sample
  // of the same rank as b_q, and std(n P*ᵀA) rises to std(A) (from below, by total variance).
  // Sinkhorn needs ~e^{Δ/ε} sweeps as the plan approaches a permutation (188k at ε = 0.2 here),
  // so the test follows the trend on ε ∈ {1, 0.5, 0.3}.
  const Eigen::Index n = 6;
  Eigen::MatrixXd a(n, 1), b(n, 1);
  a << 3.0, -1.0, 0.0, 5.0, 2.0, 1.0;
  b << 7.0, 9.0, 4.0, 5.0, 8.0, 6.0;
  std::vector<Eigen::Index> ra(n), rb(n);
  std::iota(ra.begin(), ra.end(), 0);
  std::iota(rb.begin(), rb.end(), 0);
  std::sort(ra.begin(), ra.end(), [&](auto x, auto y) { return a(x, 0) < a(y, 0); });
  std::sort(rb.begin(), rb.end(), [&](auto x, auto y) { return b(x, 0) < b(y, 0); });
  const double source_std = ColumnStd(a, 0)(0);
  double previous_deviation = INFINITY, previous_std = 0.0;
  for (double eps : {1.0, 0.5, 0.3}) {
    const auto r = GaussianSampleFuse(
        a, b, GaussianSampleFusionTestOptions(eps, SampleTransport::kBarycentricProjection));
    ASSERT_TRUE(r.sinkhorn.converged) << r.sinkhorn.message;
    double deviation = 0.0;  // max_k |(n P*ᵀA)_{rb[k]} − a_{ra[k]}|
    for (Eigen::Index k = 0; k < n; ++k)
      deviation = std::max(deviation, std::abs(r.transported(rb[k], 0) - a(ra[k], 0)));
    EXPECT_LT(deviation, previous_deviation) << "eps " << eps;
    EXPECT_GT(r.fused.std(0), previous_std) << "eps " << eps;
    EXPECT_LE(r.fused.std(0), source_std) << "eps " << eps;
    EXPECT_NEAR(r.fused.mean(0), a.mean(), 1e-12);
    previous_deviation = deviation;
    previous_std = r.fused.std(0);
  }
  EXPECT_LT(previous_deviation, 0.05);                 // 0.034 at ε = 0.3
  EXPECT_GT(previous_std, source_std * (1.0 - 1e-2));  // 1.9603 vs 1.9720
}

TEST(GaussianSampleFusion, FusedIsIndependentOfHistMean) {
  // Translating the target samples adds −2⟨a_p, c⟩ + (2⟨b_q, c⟩ + ‖c‖²) to C_pq: a row term plus a
  // column term, which leaves P* unchanged. The sampling overload draws B = μ_hist + σ_hist Z, so
  // with one seed the fused Gaussian is the same for every μ_hist.
  for (SampleTransport t : {SampleTransport::kAsWritten, SampleTransport::kBarycentricProjection}) {
    DiagGaussian current{Eigen::Vector2d(0.3, -0.2), Eigen::Vector2d(0.5, 1.0)};
    DiagGaussian hist_near{Eigen::Vector2d(0.4, 0.0), Eigen::Vector2d(0.7, 0.6)};
    // (Means of order 40 make C_pq ~ 10³, and rounding in f_i + g_j − C_ij then floors the
    // marginal error near 3e-13, above the tol of 1e-13 used here.)
    DiagGaussian hist_far{Eigen::Vector2d(10.0, -6.0), Eigen::Vector2d(0.7, 0.6)};
    Rng rng1(207), rng2(207);
    const auto near =
        GaussianSampleFuse(current, hist_near, 12, rng1, GaussianSampleFusionTestOptions(0.5, t));
    const auto far =
        GaussianSampleFuse(current, hist_far, 12, rng2, GaussianSampleFusionTestOptions(0.5, t));
    ASSERT_TRUE(near.sinkhorn.converged) << near.sinkhorn.message;
    ASSERT_TRUE(far.sinkhorn.converged) << far.sinkhorn.message;
    EXPECT_LE((near.sinkhorn.plan - far.sinkhorn.plan).lpNorm<Eigen::Infinity>(), 1e-12);
    EXPECT_LE((near.fused.mean - far.fused.mean).lpNorm<Eigen::Infinity>(), 1e-11);
    EXPECT_LE((near.fused.std - far.fused.std).lpNorm<Eigen::Infinity>(), 1e-11);
  }
}

TEST(GaussianSampleFusion, DdofOneIsTheSampleStd) {
  Rng rng(208);
  const Eigen::Index n = 8;
  const Eigen::MatrixXd a = Normals(n, 2, rng), b = Normals(n, 2, rng);
  for (SampleTransport t : {SampleTransport::kAsWritten, SampleTransport::kBarycentricProjection}) {
    const auto pop = GaussianSampleFuse(a, b, GaussianSampleFusionTestOptions(0.4, t, 0));
    const auto sample = GaussianSampleFuse(a, b, GaussianSampleFusionTestOptions(0.4, t, 1));
    EXPECT_LE((sample.fused.std - pop.fused.std * std::sqrt(8.0 / 7.0)).lpNorm<Eigen::Infinity>(),
              1e-15);
    EXPECT_EQ(pop.fused.mean, sample.fused.mean);
  }
  EXPECT_EQ(GaussianSampleFusionOptions{}.ddof, 0);
  EXPECT_EQ(GaussianSampleFusionOptions{}.transport, SampleTransport::kAsWritten);
}

TEST(GaussianSampleFusion, SamplingOverloadDrawsSourceThenTarget) {
  DiagGaussian current{Eigen::Vector3d(0.1, 0.2, 0.3), Eigen::Vector3d(1.0, 0.5, 0.25)};
  DiagGaussian hist{Eigen::Vector3d(-1.0, 0.0, 1.0), Eigen::Vector3d(0.3, 0.3, 0.3)};
  Rng rng(209), replay(209);
  const auto r = GaussianSampleFuse(
      current, hist, 10, rng, GaussianSampleFusionTestOptions(0.2, SampleTransport::kAsWritten));
  const Eigen::MatrixXd a = SampleDiagGaussian(current.mean, current.std, 10, replay);
  const Eigen::MatrixXd b = SampleDiagGaussian(hist.mean, hist.std, 10, replay);
  const auto explicit_samples =
      GaussianSampleFuse(a, b, GaussianSampleFusionTestOptions(0.2, SampleTransport::kAsWritten));
  EXPECT_EQ(r.transported, explicit_samples.transported);  // bit-identical
  EXPECT_EQ(r.fused.mean, explicit_samples.fused.mean);
  EXPECT_EQ(r.fused.std, explicit_samples.fused.std);
  EXPECT_EQ(rng(), replay());  // the same stream position afterwards
}

TEST(GaussianSampleFusion, BadInputThrowsNamingField) {
  auto message = [](auto&& call) -> std::string {
    try {
      call();
    } catch (const InvalidArgument& e) {
      return e.what();
    }
    return "(no throw)";
  };
  auto starts_with = [](const std::string& s, const std::string& prefix) {
    return s.rfind(prefix, 0) == 0;
  };
  Rng samples(210);
  const Eigen::MatrixXd a = Normals(4, 2, samples), b = Normals(4, 2, samples);
  const auto ok = GaussianSampleFusionTestOptions(0.5, SampleTransport::kAsWritten);
  EXPECT_PRED2(starts_with, message([&] { GaussianSampleFuse(a.topRows(1), b.topRows(1), ok); }),
               "source:");
  EXPECT_PRED2(starts_with, message([&] { GaussianSampleFuse(a, b.topRows(3), ok); }), "target:");
  EXPECT_PRED2(starts_with, message([&] { GaussianSampleFuse(a, b.leftCols(1), ok); }), "target:");
  Eigen::MatrixXd bad = a;
  bad(2, 1) = NAN;
  EXPECT_PRED2(starts_with, message([&] { GaussianSampleFuse(bad, b, ok); }), "source:");
  EXPECT_PRED2(starts_with, message([&] { GaussianSampleFuse(a, bad, ok); }), "target:");
  auto o = ok;
  o.ddof = 2;
  EXPECT_PRED2(starts_with, message([&] { GaussianSampleFuse(a, b, o); }), "ddof:");
  o = ok;
  o.sinkhorn.epsilon = 0.0;
  EXPECT_PRED2(starts_with, message([&] { GaussianSampleFuse(a, b, o); }), "epsilon:");
  DiagGaussian g{Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(1.0, 1.0)};
  Rng rng(1);
  EXPECT_PRED2(starts_with, message([&] { GaussianSampleFuse(g, g, 1, rng, ok); }), "n:");
  DiagGaussian bad_std{Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(1.0, -1.0)};
  EXPECT_PRED2(starts_with, message([&] { GaussianSampleFuse(bad_std, g, 5, rng, ok); }),
               "current");
  EXPECT_PRED2(starts_with, message([&] { GaussianSampleFuse(g, bad_std, 5, rng, ok); }), "hist");
  DiagGaussian other_dim{Eigen::Vector3d(0.0, 0.0, 0.0), Eigen::Vector3d(1.0, 1.0, 1.0)};
  EXPECT_NE(message([&] { GaussianSampleFuse(g, other_dim, 5, rng, ok); }), "(no throw)");
}

// The outcome is reported, never hidden: σ̃_j = 0 (a constant source column: every row of Ã is
// Σ_p P*_pq · 0 = 0) makes `valid` false and the message names the coordinate; an explicit
// std_floor raises it and says so in `floored`.
TEST(GaussianSampleFusion, ZeroStdIsReportedOrFlooredOnRequest) {
  Rng rng(41);
  Eigen::MatrixXd a = Normals(6, 2, rng), b = Normals(6, 2, rng);
  a.col(1).setZero();
  auto options = GaussianSampleFusionTestOptions(0.5, SampleTransport::kBarycentricProjection);
  const GaussianSampleFusionResult bare = GaussianSampleFuse(a, b, options);
  EXPECT_TRUE(bare.converged) << bare.sinkhorn.message;
  EXPECT_FALSE(bare.valid);
  EXPECT_FALSE(bare.ok());
  EXPECT_EQ(bare.fused.std(1), 0.0);
  EXPECT_EQ(bare.floored, 0);
  EXPECT_NE(bare.message.find("coordinate 1"), std::string::npos) << bare.message;
  EXPECT_THROW(bare.fused.Validate(), InvalidArgument);  // what `valid` = false stands for
  options.std_floor = 1e-3;
  const GaussianSampleFusionResult floored = GaussianSampleFuse(a, b, options);
  EXPECT_TRUE(floored.ok()) << floored.message;
  EXPECT_TRUE(floored.message.empty());
  EXPECT_EQ(floored.floored, 1);
  EXPECT_EQ(floored.fused.std(1), 1e-3);
  EXPECT_EQ(floored.fused.std(0), bare.fused.std(0));  // above the floor: unchanged
  EXPECT_NO_THROW(floored.fused.Validate());
  options.std_floor = -1.0;
  EXPECT_THROW(GaussianSampleFuse(a, b, options), InvalidArgument);
}

// A plan without mass (plain domain: K = exp(−C/ε) underflows to 0 everywhere, so the first sweep
// fails) gives Ã = 0: neither converged nor valid, and the message says both.
TEST(GaussianSampleFusion, FailedSinkhornIsReported) {
  Rng rng(42);
  const Eigen::MatrixXd a = Normals(4, 1, rng), b = Normals(4, 1, rng, 1.0, 100.0);
  GaussianSampleFusionOptions options =
      GaussianSampleFusionTestOptions(1e-3, SampleTransport::kAsWritten);
  options.sinkhorn.domain = SinkhornDomain::kPlain;
  const GaussianSampleFusionResult r = GaussianSampleFuse(a, b, options);
  EXPECT_FALSE(r.converged);
  EXPECT_FALSE(r.valid);
  EXPECT_TRUE(r.sinkhorn.plan.isZero(0.0));
  EXPECT_NE(r.message.find("not a valid Gaussian"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("Sinkhorn did not converge"), std::string::npos) << r.message;
  // One sweep in the log domain: a valid Gaussian from an unconverged plan.
  options.sinkhorn.domain = SinkhornDomain::kLog;
  options.sinkhorn.epsilon = 0.5;
  options.sinkhorn.max_iter = 1;
  const GaussianSampleFusionResult one = GaussianSampleFuse(a, b, options);
  EXPECT_TRUE(one.valid) << one.message;
  EXPECT_FALSE(one.converged);
  EXPECT_NE(one.message.find("did not converge"), std::string::npos) << one.message;
}

// Squared distances that overflow are bad input, named, not an inf cost passed on to Sinkhorn.
TEST(GaussianSampleFusion, OverflowingDistancesThrowNamingTarget) {
  Eigen::MatrixXd a(2, 1), b(2, 1);
  a << 1e200, -1e200;
  b << 0.0, 1.0;
  EXPECT_THROW(GaussianSampleFuse(a, b), InvalidArgument);
  try {
    GaussianSampleFuse(a, b);
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("target:", 0), 0u) << e.what();
  }
}

// ---- RapidCheck laws -------------------------------------------------------------------------

Eigen::MatrixXd DrawSamples(int n, int d) {
  const auto w = *rc::gen::container<std::vector<double>>(n * d, DoubleInRange(-2.0, 2.0));
  return Eigen::Map<const Eigen::MatrixXd>(w.data(), n, d);
}

// ε as a fraction of the largest squared distance: Sinkhorn needs ~e^{Δ/2ε} sweeps when a 2-cycle
// of the cost gains Δ, so ε is kept comparable to the cost scale.
double DrawEpsilon(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  double max_cost = 0.0;
  for (Eigen::Index p = 0; p < a.rows(); ++p)
    for (Eigen::Index q = 0; q < b.rows(); ++q)
      max_cost = std::max(max_cost, (a.row(p) - b.row(q)).squaredNorm());
  return (0.01 + max_cost) * *DoubleInRange(0.25, 2.0);
}

RC_GTEST_PROP(GaussianSampleFusionLaws, MeansAreSourceMeanOverNAndSourceMean, ()) {
  const int n = *rc::gen::inRange(2, 12);
  const int d = *rc::gen::inRange(1, 4);
  const Eigen::MatrixXd a = DrawSamples(n, d), b = DrawSamples(n, d);
  const double eps = DrawEpsilon(a, b);
  const auto w =
      GaussianSampleFuse(a, b, GaussianSampleFusionTestOptions(eps, SampleTransport::kAsWritten));
  const auto bary = GaussianSampleFuse(
      a, b, GaussianSampleFusionTestOptions(eps, SampleTransport::kBarycentricProjection));
  RC_ASSERT(w.sinkhorn.converged);
  RC_ASSERT(bary.sinkhorn.converged);
  const Eigen::VectorXd source_mean = a.colwise().mean().transpose();
  RC_ASSERT((w.fused.mean - source_mean / static_cast<double>(n)).lpNorm<Eigen::Infinity>() <=
            1e-12);
  RC_ASSERT((bary.fused.mean - source_mean).lpNorm<Eigen::Infinity>() <= 1e-12);
}

RC_GTEST_PROP(GaussianSampleFusionLaws, TargetTranslationDoesNotChangeTheFusion, ()) {
  const int n = *rc::gen::inRange(2, 10);
  const int d = *rc::gen::inRange(1, 4);
  const Eigen::MatrixXd a = DrawSamples(n, d), b = DrawSamples(n, d);
  const auto shift = *rc::gen::container<std::vector<double>>(d, DoubleInRange(-5.0, 5.0));
  const Eigen::RowVectorXd c = Eigen::Map<const Eigen::RowVectorXd>(shift.data(), d);
  const Eigen::MatrixXd moved = b.rowwise() + c;
  const double eps = DrawEpsilon(a, b);  // the plan of b + c equals that of b: one ε for both
  const auto r0 =
      GaussianSampleFuse(a, b, GaussianSampleFusionTestOptions(eps, SampleTransport::kAsWritten));
  const auto r1 = GaussianSampleFuse(
      a, moved, GaussianSampleFusionTestOptions(eps, SampleTransport::kAsWritten));
  RC_ASSERT(r0.sinkhorn.converged);
  RC_ASSERT(r1.sinkhorn.converged);
  RC_ASSERT((r0.sinkhorn.plan - r1.sinkhorn.plan).lpNorm<Eigen::Infinity>() <= 1e-11);
  RC_ASSERT((r0.fused.mean - r1.fused.mean).lpNorm<Eigen::Infinity>() <= 1e-11);
}

}  // namespace
}  // namespace mnemo
