// Alg. 3's categorical fusion (lines 21–24, 29–30) as written: p̃ = P*ᵀ p / 1ᵀP*ᵀ p, with P* the
// entropic plan between p and p_hist under the point-mass Jensen–Shannon cost.
//
// What the algebra implies (and the tests check):
//   1ᵀ P*ᵀ p = (P* 1)ᵀ p = ‖p‖²                         (normaliser)
//   p uniform            ⇒ P*ᵀ p = P*ᵀ 1 / n = p_hist / n ⇒ p̃ = p_hist exactly, for every ε;
//   p_hist = p, ε → 0    ⇒ P* → diag(p)                 ⇒ p̃ → p ⊙ p / ‖p‖² (≠ p unless p is
//                                                          uniform on its support);
//   ε → ∞                ⇒ P* → p p_histᵀ               ⇒ p̃ → p_hist.
// So "fused = current when hist = current" is false as written, except for uniform p.
#include "reference/categorical_fusion.h"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <numbers>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"
#include "tests/support/testing.h"

namespace mnemo {
namespace {

using ::mnemo::testing::DoubleInRange;

const bool kCategoricalFusionRapidCheckSeed = [] {
  return setenv("RC_PARAMS", "seed=2130", 0) == 0;
}();

Eigen::VectorXd CategoricalFusionRandomSimplex(Eigen::Index n, Rng& rng, double floor = 0.05) {
  Eigen::VectorXd p(n);
  for (Eigen::Index i = 0; i < n; ++i) p(i) = floor + rng.Uniform01();
  return p / p.sum();
}

SinkhornOptions CategoricalFusionTestOptions(double epsilon,
                                             SinkhornDomain domain = SinkhornDomain::kLog,
                                             double tol = 1e-13) {
  SinkhornOptions o;
  o.epsilon = epsilon;
  o.domain = domain;
  o.tol = tol;
  o.max_iter = 100000;
  return o;
}

// KL(p ‖ q) with 0 log 0 = 0.
double Kl(const Eigen::VectorXd& p, const Eigen::VectorXd& q) {
  double kl = 0.0;
  for (Eigen::Index i = 0; i < p.size(); ++i)
    if (p(i) > 0.0) kl += p(i) * std::log(p(i) / q(i));
  return kl;
}

TEST(CategoricalFusion, JensenShannonCostMatchesTheDefinition) {
  for (Eigen::Index n : {1, 2, 5}) {
    const Eigen::MatrixXd c = JensenShannonPointMassCost(n);
    ASSERT_EQ(c.rows(), n);
    ASSERT_EQ(c.cols(), n);
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = 0; j < n; ++j) {
        const Eigen::VectorXd di = Eigen::VectorXd::Unit(n, i), dj = Eigen::VectorXd::Unit(n, j);
        const Eigen::VectorXd mix = 0.5 * (di + dj);
        const double js = 0.5 * Kl(di, mix) + 0.5 * Kl(dj, mix);  // JS(δ_i, δ_j)
        EXPECT_NEAR(c(i, j), js, 1e-15);
        EXPECT_EQ(c(i, j), i == j ? 0.0 : std::numbers::ln2);
      }
  }
}

TEST(CategoricalFusion, CategoricalFusedIsAProbabilityVector) {
  Rng rng(101);
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::Index n = 1 + trial % 8;
    const Eigen::VectorXd p = CategoricalFusionRandomSimplex(n, rng),
                          hist = CategoricalFusionRandomSimplex(n, rng);
    for (double eps : {2.0, 0.1, 0.01}) {
      for (SinkhornDomain domain : {SinkhornDomain::kLog, SinkhornDomain::kPlain}) {
        const CategoricalFusionResult r =
            CategoricalFuse(p, hist, CategoricalFusionTestOptions(eps, domain));
        ASSERT_TRUE(r.sinkhorn.converged) << r.sinkhorn.message;
        ASSERT_EQ(r.fused.size(), n);
        EXPECT_GE(r.fused.minCoeff(), 0.0);
        EXPECT_NEAR(r.fused.sum(), 1.0, 1e-14);
      }
    }
  }
}

TEST(CategoricalFusion, CategoricalFusionFollowsLine30) {
  // Recompute line 24 (u = p ⊘ Kv, v = p_hist ⊘ Kᵀu from v = 1, to a fixed sweep count) and
  // line 30 (P*ᵀ p, normalised) independently.
  Rng rng(102);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Index n = 2 + trial % 5;
    const Eigen::VectorXd p = CategoricalFusionRandomSimplex(n, rng),
                          hist = CategoricalFusionRandomSimplex(n, rng);
    const double eps = 0.2;
    const CategoricalFusionResult r = CategoricalFuse(p, hist, CategoricalFusionTestOptions(eps));
    ASSERT_TRUE(r.sinkhorn.converged) << r.sinkhorn.message;
    Eigen::MatrixXd k(n, n);
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = 0; j < n; ++j) k(i, j) = i == j ? 1.0 : std::exp(-std::log(2.0) / eps);
    Eigen::VectorXd u(n), v = Eigen::VectorXd::Ones(n);
    for (int it = 0; it < 5000; ++it) {
      u = p.cwiseQuotient(k * v);
      v = hist.cwiseQuotient(k.transpose() * u);
    }
    const Eigen::MatrixXd plan = u.asDiagonal() * k * v.asDiagonal();
    EXPECT_LE((plan - r.sinkhorn.plan).lpNorm<Eigen::Infinity>(), 1e-12);
    Eigen::VectorXd expected = Eigen::VectorXd::Zero(n);
    for (Eigen::Index j = 0; j < n; ++j)
      for (Eigen::Index i = 0; i < n; ++i) expected(j) += plan(i, j) * p(i);  // Σ_i P_ij p_i
    expected /= expected.sum();
    EXPECT_LE((r.fused - expected).lpNorm<Eigen::Infinity>(), 1e-12);
    // It is not the plan's column marginal (which is p_hist).
    EXPECT_GT((r.fused - hist).lpNorm<Eigen::Infinity>(), 1e-3);
  }
}

TEST(CategoricalFusion, NormaliserIsSquaredNormOfCurrent) {
  // 1ᵀ P*ᵀ p = Σ_i (P*1)_i p_i = Σ_i p_i² since P*1 = p.
  Rng rng(103);
  const Eigen::VectorXd p = CategoricalFusionRandomSimplex(6, rng),
                        hist = CategoricalFusionRandomSimplex(6, rng);
  const CategoricalFusionResult r = CategoricalFuse(p, hist, CategoricalFusionTestOptions(0.3));
  ASSERT_TRUE(r.sinkhorn.converged);
  EXPECT_NEAR((r.sinkhorn.plan.transpose() * p).sum(), p.squaredNorm(), 1e-13);
}

TEST(CategoricalFusion, FusedEqualsCurrentWhenHistEqualsCurrentOnlyIfCurrentIsUniform) {
  // Finding: p_hist = p does NOT give p̃ = p in general.
  const Eigen::VectorXd p = Eigen::Vector3d(0.7, 0.2, 0.1);
  for (double eps : {1.0, 0.1, 0.01}) {
    const CategoricalFusionResult r = CategoricalFuse(p, p, CategoricalFusionTestOptions(eps));
    ASSERT_TRUE(r.sinkhorn.converged) << r.sinkhorn.message;
    EXPECT_GT((r.fused - p).lpNorm<1>(), 0.05) << "eps " << eps;
    EXPECT_GT(r.fused(0), p(0)) << "self-fusion sharpens toward the mode, eps " << eps;
  }
  // Uniform p (here on a sub-support too): p̃ = p for every ε.
  for (const Eigen::VectorXd& u : {Eigen::VectorXd(Eigen::Vector4d(0.25, 0.25, 0.25, 0.25)),
                                   Eigen::VectorXd(Eigen::Vector4d(0.5, 0.0, 0.5, 0.0))}) {
    for (double eps : {1.0, 0.1, 0.01}) {
      const CategoricalFusionResult r = CategoricalFuse(u, u, CategoricalFusionTestOptions(eps));
      ASSERT_TRUE(r.sinkhorn.converged) << r.sinkhorn.message;
      EXPECT_LE((r.fused - u).lpNorm<Eigen::Infinity>(), 1e-12) << "eps " << eps;
    }
  }
}

TEST(CategoricalFusion, SelfFusionSquaresCurrentAsEpsilonShrinks) {
  // p_hist = p, ε → 0: P* → diag(p), so p̃ → p ⊙ p / ‖p‖². At ε = 0.01 the off-diagonal kernel
  // is exp(−log 2 / 0.01) ≈ 8e-31.
  Rng rng(104);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd p = CategoricalFusionRandomSimplex(5, rng);
    const CategoricalFusionResult r = CategoricalFuse(p, p, CategoricalFusionTestOptions(0.01));
    ASSERT_TRUE(r.sinkhorn.converged) << r.sinkhorn.message;
    const Eigen::VectorXd squared = p.cwiseProduct(p) / p.squaredNorm();
    EXPECT_LE((r.fused - squared).lpNorm<Eigen::Infinity>(), 1e-12);
  }
}

TEST(CategoricalFusion, UniformCurrentGivesHistExactly) {
  // p = 1/n: P*ᵀ p = P*ᵀ1 / n = p_hist / n, so p̃ = p_hist for every ε.
  Rng rng(105);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Index n = 2 + trial;
    const Eigen::VectorXd p = Eigen::VectorXd::Constant(n, 1.0 / static_cast<double>(n));
    const Eigen::VectorXd hist = CategoricalFusionRandomSimplex(n, rng);
    for (double eps : {1.0, 0.05}) {
      const CategoricalFusionResult r = CategoricalFuse(p, hist, CategoricalFusionTestOptions(eps));
      ASSERT_TRUE(r.sinkhorn.converged) << r.sinkhorn.message;
      EXPECT_LE((r.fused - hist).lpNorm<Eigen::Infinity>(), 1e-14);
    }
  }
}

TEST(CategoricalFusion, LargeEpsilonGivesHist) {
  // ε → ∞: K → 11ᵀ, P* → p p_histᵀ, p̃ → p_hist (error O(log 2 / ε)).
  Rng rng(106);
  const Eigen::VectorXd p = CategoricalFusionRandomSimplex(5, rng),
                        hist = CategoricalFusionRandomSimplex(5, rng);
  const CategoricalFusionResult r = CategoricalFuse(p, hist, CategoricalFusionTestOptions(1e6));
  ASSERT_TRUE(r.sinkhorn.converged) << r.sinkhorn.message;
  EXPECT_LE((r.fused - hist).lpNorm<Eigen::Infinity>(), 1e-5);
  EXPECT_GT((r.fused - hist).lpNorm<Eigen::Infinity>(), 0.0);
}

TEST(CategoricalFusion, ZeroEntriesStayZeroWhereHistIsZero) {
  // (P*ᵀ p)_j = Σ_i P_ij p_i = 0 wherever p_hist_j = 0 (a zero column of P*).
  const Eigen::VectorXd p = Eigen::Vector4d(0.4, 0.3, 0.2, 0.1);
  const Eigen::VectorXd hist = Eigen::Vector4d(0.5, 0.0, 0.5, 0.0);
  for (SinkhornDomain domain : {SinkhornDomain::kLog, SinkhornDomain::kPlain}) {
    const CategoricalFusionResult r =
        CategoricalFuse(p, hist, CategoricalFusionTestOptions(0.1, domain));
    ASSERT_TRUE(r.sinkhorn.converged) << r.sinkhorn.message;
    EXPECT_EQ(r.fused(1), 0.0);
    EXPECT_EQ(r.fused(3), 0.0);
    EXPECT_NEAR(r.fused.sum(), 1.0, 1e-14);
  }
}

TEST(CategoricalFusion, BadInputThrowsNamingField) {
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
  const Eigen::VectorXd p = Eigen::Vector2d(0.5, 0.5);
  EXPECT_PRED2(starts_with, message([&] { CategoricalFuse(Eigen::Vector2d(0.5, 0.4), p); }), "p:");
  EXPECT_PRED2(starts_with, message([&] { CategoricalFuse(p, Eigen::Vector2d(-0.5, 1.5)); }),
               "p_hist:");
  EXPECT_PRED2(starts_with, message([&] { CategoricalFuse(p, Eigen::Vector3d(0.2, 0.3, 0.5)); }),
               "p_hist:");
  EXPECT_PRED2(starts_with,
               message([&] { CategoricalFuse(p, p, CategoricalFusionTestOptions(-1.0)); }),
               "epsilon:");
  EXPECT_PRED2(starts_with, message([&] { JensenShannonPointMassCost(0); }), "n:");
}

// The outcome is reported, never hidden: a plan without mass (plain domain, the first sweep
// underflows: with p = (1, 0) the column j = 1 sees only K_01 = exp(−log 2/ε) = 0 for ε = 1e-4)
// gives valid = false with the zero vector and a message; an unconverged plan still gives a
// probability vector, with converged = false.
TEST(CategoricalFusion, OutcomeReportsAPlanWithoutMass) {
  const Eigen::VectorXd p = Eigen::Vector2d(1.0, 0.0), p_hist = Eigen::Vector2d(0.5, 0.5);
  const CategoricalFusionResult failed =
      CategoricalFuse(p, p_hist, CategoricalFusionTestOptions(1e-4, SinkhornDomain::kPlain));
  EXPECT_FALSE(failed.valid);
  EXPECT_FALSE(failed.converged);
  EXPECT_FALSE(failed.ok());
  EXPECT_TRUE(failed.fused.isZero(0.0));
  EXPECT_NE(failed.message.find("no mass"), std::string::npos) << failed.message;
  EXPECT_NE(failed.message.find("underflow"), std::string::npos) << failed.message;
  // The same request in the log domain has the plan [[½, ½], [0, 0]]: P*ᵀp = p_hist, p̃ = p_hist.
  // (tol 1e-9: at ε = 1e-4 rounding floors the marginal error near 4 ulp(log 2)/ε ≈ 1e-12,
  // sinkhorn.h.)
  const CategoricalFusionResult log =
      CategoricalFuse(p, p_hist, CategoricalFusionTestOptions(1e-4, SinkhornDomain::kLog, 1e-9));
  EXPECT_TRUE(log.ok()) << log.message;
  EXPECT_TRUE(log.message.empty());
  EXPECT_NEAR(log.fused(0), 0.5, 1e-12);
  EXPECT_NEAR(log.fused(1), 0.5, 1e-12);
}

TEST(CategoricalFusion, OutcomeReportsAnUnconvergedPlan) {
  Rng rng(31);
  const Eigen::VectorXd p = CategoricalFusionRandomSimplex(5, rng),
                        p_hist = CategoricalFusionRandomSimplex(5, rng);
  SinkhornOptions one_sweep = CategoricalFusionTestOptions(0.05);
  one_sweep.max_iter = 1;
  const CategoricalFusionResult r = CategoricalFuse(p, p_hist, one_sweep);
  EXPECT_TRUE(r.valid);
  EXPECT_FALSE(r.converged);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.message.find("did not converge"), std::string::npos) << r.message;
  EXPECT_TRUE((r.fused.array() >= 0.0).all());
  EXPECT_NEAR(r.fused.sum(), 1.0, 1e-14);
}

// ---- RapidCheck laws -------------------------------------------------------------------------

using ::mnemo::testing::DrawSimplex;

RC_GTEST_PROP(CategoricalFusionLaws, FusedIsAProbabilityVector, ()) {
  const int n = *rc::gen::inRange(1, 10);
  const Eigen::VectorXd p = DrawSimplex(n), hist = DrawSimplex(n);
  const double eps = *DoubleInRange(0.02, 5.0);
  const CategoricalFusionResult r = CategoricalFuse(p, hist, CategoricalFusionTestOptions(eps));
  RC_ASSERT(r.sinkhorn.converged);
  RC_ASSERT(r.fused.minCoeff() >= 0.0);
  RC_ASSERT(std::abs(r.fused.sum() - 1.0) <= 1e-14);
}

RC_GTEST_PROP(CategoricalFusionLaws, FusionIsPermutationEquivariant, ()) {
  // The JS cost is invariant under relabelling the actions, so relabelling p and p_hist
  // relabels p̃.
  const int n = *rc::gen::inRange(2, 8);
  const Eigen::VectorXd p = DrawSimplex(n), hist = DrawSimplex(n);
  const double eps = *DoubleInRange(0.05, 2.0);
  const int shift = *rc::gen::inRange(1, n);
  Eigen::VectorXd pp(n), hp(n);
  for (int i = 0; i < n; ++i) {
    pp(i) = p((i + shift) % n);
    hp(i) = hist((i + shift) % n);
  }
  const CategoricalFusionResult r = CategoricalFuse(p, hist, CategoricalFusionTestOptions(eps));
  const CategoricalFusionResult rp = CategoricalFuse(pp, hp, CategoricalFusionTestOptions(eps));
  RC_ASSERT(r.sinkhorn.converged);
  RC_ASSERT(rp.sinkhorn.converged);
  for (int i = 0; i < n; ++i) RC_ASSERT(std::abs(rp.fused(i) - r.fused((i + shift) % n)) <= 1e-12);
}

}  // namespace
}  // namespace mnemo
