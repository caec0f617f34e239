// The witnesses of alg3-fusion, recomputed by hand from a Sinkhorn plan (reference/sinkhorn.h),
// independently of the checker, and the audit's report.
//
// G1/G2: A ~ N(5, 1), B ~ N(3, 1), n = 64, ρ = 1. Eq. 15's π^align has mean in [3, 5] for every
//   ρ, = (2·3 + 5)/3 = 11/3 at ρ = 1. Line 27 as written gives mean(P*ᵀA) = mean(A)/64 ≈ 0.08;
//   the barycentric reading gives mean(A) ≈ 5. Both miss by more than 6 sd/√n = 0.75.
// C1: p_t = (0.4, 0.3, 0.2, 0.1), p_hist = (0.1, 0.2, 0.3, 0.4), ε = 0.01. Line 30 gives
//   p̃ ≈ (0.1333, 0.2, 0.2583, 0.4083): p̃_0 > q_0 and p̃_3 > q_3 with p̃_0/r_0 ≈ 1/3 but
//   p̃_3/r_3 ≈ 4.08. Any minimiser of OT_C(p, q) + ρ KL(p ‖ r) has p_i = Z a r_i for every i with
//   p_i > q_i (KKT, theory/categorical_prox.h), one ratio for all of them — so p̃ is the
//   alignment of eq. 15 for no ρ > 0.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/rng.h"
#include "reference/categorical_fusion.h"
#include "reference/gaussian_sample_fusion.h"
#include "reference/sinkhorn.h"
#include "theory/audit.h"

namespace mnemo::theory {
namespace {

struct GaussianWitness {
  Eigen::MatrixXd a, b, plan;
};

GaussianWitness MakeGaussianWitness() {
  Rng rng(64);
  GaussianWitness w;
  w.a = SampleDiagGaussian(Eigen::VectorXd::Constant(1, 5.0), Eigen::VectorXd::Ones(1), 64, rng);
  w.b = SampleDiagGaussian(Eigen::VectorXd::Constant(1, 3.0), Eigen::VectorXd::Ones(1), 64, rng);
  Eigen::MatrixXd cost(64, 64);
  for (int p = 0; p < 64; ++p)
    for (int q = 0; q < 64; ++q) cost(p, q) = (w.a.row(p) - w.b.row(q)).squaredNorm();  // line 19
  SinkhornOptions o;
  o.epsilon = 0.5;
  o.tol = 1e-12;
  o.max_iter = 1000000;
  const Eigen::VectorXd uniform = Eigen::VectorXd::Constant(64, 1.0 / 64);
  const SinkhornResult s = Sinkhorn(uniform, uniform, cost, o);  // line 24
  EXPECT_TRUE(s.converged) << s.message;
  w.plan = s.plan;
  return w;
}

TEST(Alg3FusionWitness, AsWrittenGaussianMeanIsOutsideEveryAlignmentMean) {
  const GaussianWitness w = MakeGaussianWitness();
  double fused_mean = 0.0;  // mean over q of (P*ᵀA)_q = Σ_p P*_pq a_p (line 27–28)
  for (int q = 0; q < 64; ++q)
    for (int p = 0; p < 64; ++p) fused_mean += w.plan(p, q) * w.a(p, 0) / 64.0;
  const double band = 6.0 / std::sqrt(64.0);
  EXPECT_GT(3.0 - fused_mean, band) << "fused mean " << fused_mean;  // [3, 5] holds m*(ρ), all ρ
  EXPECT_NEAR(fused_mean, w.a.mean() / 64.0, 1e-10);
  // The reference operator computes the same thing.
  GaussianSampleFusionOptions opt;
  opt.sinkhorn.epsilon = 0.5;
  opt.sinkhorn.tol = 1e-12;
  opt.sinkhorn.max_iter = 1000000;
  EXPECT_NEAR(GaussianSampleFuse(w.a, w.b, opt).fused.mean(0), fused_mean, 1e-12);
}

TEST(Alg3FusionWitness, BarycentricGaussianMeanStaysAtTheCurrentPolicy) {
  const GaussianWitness w = MakeGaussianWitness();
  double fused_mean = 0.0;  // mean over q of n Σ_p P*_pq a_p
  for (int q = 0; q < 64; ++q)
    for (int p = 0; p < 64; ++p) fused_mean += w.plan(p, q) * w.a(p, 0);
  const double align_mean = (2.0 * 1.0 * 3.0 + 1.0 * 5.0) / (2.0 * 1.0 + 1.0);  // m*(ρ = 1)
  EXPECT_GT(std::abs(fused_mean - align_mean), 6.0 / std::sqrt(64.0)) << fused_mean;
  EXPECT_NEAR(fused_mean, w.a.mean(), 1e-9);
}

TEST(Alg3FusionWitness, CategoricalLine30IsOffTheAlignmentPath) {
  const Eigen::Vector4d r(0.4, 0.3, 0.2, 0.1), q(0.1, 0.2, 0.3, 0.4);
  Eigen::Matrix4d cost = Eigen::Matrix4d::Constant(std::numbers::ln2);  // line 22
  cost.diagonal().setZero();
  SinkhornOptions o;
  o.epsilon = 0.01;
  o.tol = 1e-13;
  o.max_iter = 1000000;
  const SinkhornResult s = Sinkhorn(r, q, cost, o);  // P* ∈ U(p_t, p_hist), line 24
  ASSERT_TRUE(s.converged) << s.message;
  Eigen::Vector4d fused = s.plan.transpose() * r;  // P*ᵀ p_t, line 30
  fused /= fused.sum();
  ASSERT_GT(fused(0), q(0) + 1e-3);
  ASSERT_GT(fused(3), q(3) + 1e-3);
  EXPECT_GT((fused(3) / r(3)) / (fused(0) / r(0)), 10.0) << fused.transpose();
  EXPECT_LE((CategoricalFuse(r, q, o).fused - fused).lpNorm<Eigen::Infinity>(), 1e-12);
}

TEST(Alg3FusionAudit, VerdictIsRefutedForEveryReadingOfTheFusion) {
  const AuditRun run = RunAudit(AuditContext{}, {"alg3-fusion"});
  ASSERT_TRUE(run.failures.empty()) << run.failures.front();
  ASSERT_EQ(run.reports.size(), 1u);
  const ClaimReport& r = run.reports[0];
  EXPECT_EQ(r.verdict, Verdict::kRefuted) << r.evidence;
  ASSERT_EQ(r.readings.size(), 5u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(r.readings[i].verdict, Verdict::kRefuted) << r.readings[i].evidence;
    EXPECT_TRUE(r.readings[i].counterexample.has_value());
  }
  EXPECT_EQ(r.readings[4].verdict, Verdict::kHolds) << r.readings[4].evidence;
  EXPECT_FALSE(r.corrected_statement.empty());
  const AuditRun again = RunAudit(AuditContext{}, {"alg3-fusion"});
  EXPECT_EQ(LedgerJson(run).dump(), LedgerJson(again).dump());
}

}  // namespace
}  // namespace mnemo::theory
