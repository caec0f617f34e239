// Lemma B.1 (App. B.2): the variance factor of d = (1 − β)ĝ + βḡ.
//
// The variance of the fused direction is computed here from an explicit discrete law of (ξ, ζ)
// (four atoms, exact rational arithmetic), independently of the checker's covariance algebra:
//   ξ = s z₁,  ζ = s_ζ (ρ z₁ + ρ' z₂),  z₁, z₂ independent Rademacher signs,
// with ρ = ±(1 − t²)/(1 + t²) and ρ' = 2t/(1 + t²) = √(1 − ρ²) rational (t ∈ [0, 1]).
//   R1 (equalities, s_ζ = √κ s):  Var d / Var ĝ = χ(β, κ, ρ) exactly, χ ∈ [(1 − β − β√κ)², 1],
//                                 χ < 1 for β ∈ (0, 1) (for every ρ, not only ρ ≥ 0).
//   R2 ((A2)'s bounds): the statement as written fails (deterministic witness below); the
//                       corrected statement (κ → κ_t = s_ζ²/s², the actual ratio) holds.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <array>
#include <cstdlib>
#include <iomanip>

#include "properties/app_b_generators.h"
#include "properties/generators.h"
#include "theory/app_b_moments.h"
#include "theory/smooth_objective.h"

namespace mnemo::theory {
namespace {

using app_b::Chi;
using app_b::ChiPlus;
using app_b::Exact;
using app_b::Rational;
using properties::BetaGen;
using properties::Correlation;
using properties::CorrelationParamGen;
using properties::DoubleInRange;
using properties::kDyadicSteps;
using properties::MakeCorrelation;
using properties::SqrtKappaGen;

// Fixed RapidCheck seed unless RC_PARAMS is already set (deep mode locally).
const bool kB1VarianceFactorRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=46081", /*overwrite=*/0) == 0;
}();

// Var((1 − β)ĝ + βḡ) and Var ĝ from the four atoms of (z₁, z₂), with ĝ = g + ξ, ḡ = g + b + ζ.
struct LawVariances {
  Rational var_fused, var_g_hat;
};

LawVariances FromAtoms(const Rational& beta,
                       const Rational& s_xi,
                       const Rational& s_zeta,
                       const Correlation& c) {
  const Rational g(3, 7), b(-5, 11);  // arbitrary means: variances must not depend on them
  Rational m1(0), m2(0), h1(0), h2(0);
  for (int z1 : {-1, 1}) {
    for (int z2 : {-1, 1}) {
      const Rational xi = s_xi * z1;
      const Rational zeta = s_zeta * (c.rho * z1 + c.rho_perp * z2);
      const Rational g_hat = g + xi, g_bar = g + b + zeta;
      const Rational d = (1 - beta) * g_hat + beta * g_bar;
      m1 += d / 4;  // E d
      m2 += d * d / 4;
      h1 += g_hat / 4;
      h2 += g_hat * g_hat / 4;
    }
  }
  return {m2 - m1 * m1, h2 - h1 * h1};
}

RC_GTEST_PROP(LemmaB1, EqualityReadingVarianceRatioIsChi, ()) {
  const double beta = *BetaGen();
  const double sqrt_kappa = *SqrtKappaGen();
  const double t = *CorrelationParamGen();
  const bool negative = *rc::gen::arbitrary<bool>();
  const double s = *DoubleInRange(0.125, 2.0, 1 << 12);
  RC_LOG() << std::setprecision(17) << "beta=" << beta << " sqrt_kappa=" << sqrt_kappa << " t=" << t
           << " negative=" << negative << " std_xi=" << s;
  const Rational b = Exact(beta), r = Exact(sqrt_kappa), sx = Exact(s);
  const Correlation c = MakeCorrelation(t, negative);
  const LawVariances v = FromAtoms(b, sx, r * sx, c);  // Var ζ = κ Var ξ: (A2) with equality
  RC_ASSERT(v.var_g_hat == sx * sx);
  RC_ASSERT(v.var_fused / v.var_g_hat == Chi(b, r, c.rho));  // (B.1a), exactly
}

RC_GTEST_PROP(LemmaB1, ChiLiesInStatedIntervalAndBelowOne, ()) {
  const double beta = *BetaGen();
  const double sqrt_kappa = *SqrtKappaGen();
  const double t = *CorrelationParamGen();
  const bool negative = *rc::gen::arbitrary<bool>();
  RC_LOG() << std::setprecision(17) << "beta=" << beta << " sqrt_kappa=" << sqrt_kappa << " t=" << t
           << " negative=" << negative;
  const Rational b = Exact(beta), r = Exact(sqrt_kappa);
  const Rational rho = MakeCorrelation(t, negative).rho;
  const Rational chi = Chi(b, r, rho);
  const Rational low = 1 - b - b * r;
  RC_ASSERT(low * low <= chi);  // (B.1b), lower end
  RC_ASSERT(chi <= 1);          // (B.1b), upper end (κ < 1)
  // (B.1c) — and more: strict reduction for every ρ ∈ [−1, 1], not only ρ ≥ 0.
  if (beta > 0 && beta < 1) RC_ASSERT(chi < 1);
}

RC_GTEST_PROP(LemmaB1, CorrectedStatementUsesActualVarianceRatio, ()) {
  const double beta = *BetaGen();
  const double sqrt_kappa = *SqrtKappaGen();
  const double t = *CorrelationParamGen();
  const bool negative = *rc::gen::arbitrary<bool>();
  // (A2)'s bounds with σ² = 1: Var ξ = s² ≤ 1, Var ζ = (√κ v)² ≤ κ; mass at the corners.
  const double s = *rc::gen::oneOf(rc::gen::just(1.0 / 64), rc::gen::just(1.0),
                                   DoubleInRange(1.0 / 64, 1.0, 1 << 12));
  const double v = *rc::gen::oneOf(rc::gen::just(1.0), DoubleInRange(0.0, 1.0, 1 << 12));
  RC_LOG() << std::setprecision(17) << "beta=" << beta << " sqrt_kappa=" << sqrt_kappa << " t=" << t
           << " negative=" << negative << " std_xi=" << s << " v=" << v;
  const Rational b = Exact(beta), r = Exact(sqrt_kappa), sx = Exact(s), sz = r * Exact(v);
  const Correlation c = MakeCorrelation(t, negative);
  const LawVariances law = FromAtoms(b, sx, sz, c);
  const Rational ratio = law.var_fused / law.var_g_hat;
  const Rational r_actual = sz / sx;            // √κ_t
  RC_ASSERT(ratio == Chi(b, r_actual, c.rho));  // corrected (B.1a)
  const Rational low = 1 - b - b * r_actual, up = 1 - b + b * r_actual;
  RC_ASSERT(low * low <= ratio);
  RC_ASSERT(ratio <= up * up);                                // corrected (B.1b)
  if (beta > 0 && beta < 1 && sz < sx) RC_ASSERT(ratio < 1);  // κ_t < 1 ⇒ reduction
  RC_ASSERT(law.var_fused <= ChiPlus(b, r, c.rho));           // Var d ≤ χ⁺σ², σ² = 1
}

// The fixture's factor (theory/smooth_objective.h, used by other checks) is the lemma's χ.
RC_GTEST_PROP(LemmaB1, FixtureFactorIsChi, ()) {
  const double beta = *BetaGen();
  const double sqrt_kappa = *SqrtKappaGen();
  const double rho = *DoubleInRange(-1.0, 1.0, kDyadicSteps);
  const double chi = app_b::ToDouble(Chi(Exact(beta), Exact(sqrt_kappa), Exact(rho)));
  RC_LOG() << std::setprecision(17) << "beta=" << beta << " sqrt_kappa=" << sqrt_kappa
           << " rho=" << rho;
  // A few ulps of round-off in the fixture's double evaluation (|χ| ≤ 1).
  RC_ASSERT(std::abs(FusedVarianceFactor(beta, sqrt_kappa * sqrt_kappa, rho) - chi) <= 1e-15);
}

// A witness that (B.1a)–(B.1c) fail under (A2)'s bounds, from the four-atom law: β = 1/2,
// κ = 9/16, ρ = 3/5 ≥ 0 (t = 1/2), σ² = 1, Var ξ = 1/64 ≤ σ², Var ζ = 9/16 = κσ².
TEST(LemmaB1, BoundsReadingWitnessViolatesStatement) {
  const Rational beta(1, 2), r(3, 4), s_xi(1, 8), s_zeta(3, 4);
  const Correlation c = MakeCorrelation(0.5, false);
  ASSERT_EQ(c.rho, Rational(3, 5));
  const LawVariances law = FromAtoms(beta, s_xi, s_zeta, c);
  ASSERT_EQ(law.var_g_hat, Rational(1, 64));             // ≤ σ² = 1
  ASSERT_EQ(s_zeta * s_zeta, r * r);                     // = κσ²
  const Rational ratio = law.var_fused / law.var_g_hat;  // Var d / Var ĝ
  EXPECT_EQ(ratio, Rational(221, 20));                   // 11.05
  EXPECT_EQ(Chi(beta, r, c.rho), Rational(197, 320));    // 0.615625: (B.1a) fails
  EXPECT_GT(ratio, 1);                                   // (B.1b) and (B.1c) fail
  EXPECT_EQ(ratio, Chi(beta, s_zeta / s_xi, c.rho));     // corrected (B.1a), κ_t = 36
}

}  // namespace
}  // namespace mnemo::theory
