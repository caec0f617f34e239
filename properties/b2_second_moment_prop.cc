// Lemma B.2 (App. B.2): the second moment of d = (1 − β)ĝ + βḡ.
//
// E‖d‖² is computed from explicit discrete laws of (ξ, ζ) — sums over the atoms of independent
// Rademacher signs, in exact rational arithmetic — independently of the checker:
//   coordinatewise:  ξ_j = p_j z₁ⱼ,  ζ_j = q_j (ρ z₁ⱼ + ρ' z₂ⱼ),  ρ = ±(1 − t²)/(1 + t²),
//                    ρ' = 2t/(1 + t²) = √(1 − ρ²)   (Corr(ξ_j, ζ_j) = ρ for every j);
//   general:         ξ = X ε₁,  ζ = Y ε₁ + Z ε₂  (any covariance; vector correlation
//                    ρ = tr(XᵀY)/√(E‖ξ‖² E‖ζ‖²)).
// RE (equalities): (B.2a) holds with equality; the braces (B.2b), χ ≤ 1 hold. Under (A2)'s bounds
// (RV) and with coordinatewise correlation and anisotropy (RC) the statement fails for ρ < 0
// (deterministic witnesses below); the corrected bound with χ⁺ = χ(β, κ, max(ρ, 0)) holds.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <vector>

#include "properties/app_b_generators.h"
#include "properties/generators.h"
#include "theory/app_b_moments.h"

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

const bool kB2SecondMomentRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=46082", /*overwrite=*/0) == 0;
}();

std::vector<Rational> DrawDyadicVector(int d, double lo, double hi) {
  std::vector<Rational> v;
  for (int j = 0; j < d; ++j) v.push_back(Exact(*DoubleInRange(lo, hi, 1 << 12)));
  return v;
}

Rational SquaredNorm(const std::vector<Rational>& v) {
  Rational s(0);
  for (const Rational& x : v) s += x * x;
  return s;
}

// E‖d‖² for the coordinatewise law, by summing each coordinate's four atoms (the coordinates are
// independent, and E‖d‖² = Σ_j E d_j²).
Rational SecondMomentCoordinatewise(const std::vector<Rational>& g,
                                    const std::vector<Rational>& b,
                                    const Rational& beta,
                                    const std::vector<Rational>& p,
                                    const std::vector<Rational>& q,
                                    const Correlation& c) {
  Rational total(0);
  for (std::size_t j = 0; j < g.size(); ++j) {
    for (int z1 : {-1, 1}) {
      for (int z2 : {-1, 1}) {
        const Rational g_hat = g[j] + p[j] * z1;                                     // ĝ = g + ξ
        const Rational g_bar = g[j] + b[j] + q[j] * (c.rho * z1 + c.rho_perp * z2);  // ḡ
        const Rational d = (1 - beta) * g_hat + beta * g_bar;
        total += d * d / 4;
      }
    }
  }
  return total;
}

// E‖d‖² for the general law ξ = Xε₁, ζ = Yε₁ + Zε₂ (d ≤ 2, X, Y, Z d × d), over all 4^d atoms.
Rational SecondMomentGeneral(const std::vector<Rational>& g,
                             const std::vector<Rational>& b,
                             const Rational& beta,
                             const std::vector<std::vector<Rational>>& X,
                             const std::vector<std::vector<Rational>>& Y,
                             const std::vector<std::vector<Rational>>& Z) {
  const int d = static_cast<int>(g.size());
  const int atoms = 1 << (2 * d);
  Rational total(0);
  for (int mask = 0; mask < atoms; ++mask) {
    std::vector<int> e1(d), e2(d);
    for (int k = 0; k < d; ++k) {
      e1[k] = (mask >> k) & 1 ? 1 : -1;
      e2[k] = (mask >> (d + k)) & 1 ? 1 : -1;
    }
    Rational sq(0);
    for (int i = 0; i < d; ++i) {
      Rational xi(0), zeta(0);
      for (int k = 0; k < d; ++k) {
        xi += X[i][k] * e1[k];
        zeta += Y[i][k] * e1[k] + Z[i][k] * e2[k];
      }
      const Rational di = (1 - beta) * (g[i] + xi) + beta * (g[i] + b[i] + zeta);
      sq += di * di;
    }
    total += sq / atoms;
  }
  return total;
}

// A power of two c with c² · current ≤ target (exactly), for rescaling to meet a variance bound;
// 0 when target = 0 < current (κ = 0 forces ζ = 0).
Rational DyadicScaleBelow(const Rational& current, const Rational& target) {
  if (current == 0) return Rational(1);
  if (target == 0) return Rational(0);
  const double ratio = std::sqrt(app_b::ToDouble(target / current));
  int e = 0;
  std::frexp(ratio, &e);
  Rational c = Exact(std::ldexp(1.0, e - 1));
  while (c * c * current > target) c /= 2;
  return c;
}

RC_GTEST_PROP(LemmaB2, EqualityReadingMeetsBoundWithEquality, ()) {
  const int d = *properties::IntInRange(1, 3);
  const double beta = *BetaGen();
  const double sqrt_kappa = *SqrtKappaGen();
  const double t = *CorrelationParamGen();
  const bool negative = *rc::gen::arbitrary<bool>();
  RC_LOG() << std::setprecision(17) << "d=" << d << " beta=" << beta << " sqrt_kappa=" << sqrt_kappa
           << " t=" << t << " negative=" << negative;
  const std::vector<Rational> g = DrawDyadicVector(d, -2.0, 2.0), b = DrawDyadicVector(d, -1, 1);
  std::vector<Rational> p = DrawDyadicVector(d, 1.0 / 64, 1.0), q;
  const Rational be = Exact(beta), r = Exact(sqrt_kappa);
  for (const Rational& pj : p) q.push_back(r * pj);  // std ζ_j = √κ std ξ_j
  const Correlation c = MakeCorrelation(t, negative);
  const Rational sigma2 = SquaredNorm(p);  // σ² = E‖ξ‖², tight
  std::vector<Rational> mean;
  for (int j = 0; j < d; ++j) mean.push_back(g[j] + be * b[j]);  // (1 − β)g + β(g + b)
  const Rational lhs = SecondMomentCoordinatewise(g, b, be, p, q, c);
  RC_ASSERT(lhs == SquaredNorm(mean) + Chi(be, r, c.rho) * sigma2);  // (B.2a), with equality
}

RC_GTEST_PROP(LemmaB2, BracesHold, ()) {
  const int d = *properties::IntInRange(1, 4);
  const double beta = *BetaGen();
  const double sqrt_kappa = *SqrtKappaGen();
  const double rho = *rc::gen::oneOf(rc::gen::just(-1.0), rc::gen::just(1.0),
                                     DoubleInRange(-1.0, 1.0, kDyadicSteps));
  const bool tight = *rc::gen::arbitrary<bool>();  // g = βb and B = ‖b‖: (B.2b) with equality
  RC_LOG() << std::setprecision(17) << "d=" << d << " beta=" << beta << " sqrt_kappa=" << sqrt_kappa
           << " rho=" << rho << " tight=" << tight;
  const Rational be = Exact(beta);
  const std::vector<Rational> b = DrawDyadicVector(d, -1.0, 1.0);
  std::vector<Rational> g = DrawDyadicVector(d, -2.0, 2.0);
  if (tight) {
    for (int j = 0; j < d; ++j) g[j] = be * b[j];
  }
  const Rational B2 = tight ? SquaredNorm(b) : SquaredNorm(b) + Exact(*DoubleInRange(0, 1, 1 << 8));
  std::vector<Rational> mean;
  for (int j = 0; j < d; ++j) mean.push_back(g[j] + be * b[j]);
  RC_ASSERT(SquaredNorm(mean) <= 2 * SquaredNorm(g) + 2 * be * be * B2);  // (B.2b)
  RC_ASSERT(Chi(be, Exact(sqrt_kappa), Exact(rho)) <= 1);                 // (B.2c)
}

// Corrected (B.2a) for general laws under (A2)'s bounds, vector correlation.
RC_GTEST_PROP(LemmaB2, CorrectedBoundHoldsForGeneralLawsUnderBounds, ()) {
  const int d = *properties::IntInRange(1, 2);
  const double beta = *BetaGen();
  const double sqrt_kappa = *SqrtKappaGen();
  const int shape = *properties::IntInRange(0, 2);  // 0 general, 1 ζ ∝ −ξ (ρ = −1), 2 ζ ∝ ξ
  const bool tight_xi = *rc::gen::arbitrary<bool>();
  RC_LOG() << std::setprecision(17) << "d=" << d << " beta=" << beta << " sqrt_kappa=" << sqrt_kappa
           << " shape=" << shape << " tight_xi=" << tight_xi;
  const Rational be = Exact(beta), r = Exact(sqrt_kappa);
  const std::vector<Rational> g = DrawDyadicVector(d, -2.0, 2.0), b = DrawDyadicVector(d, -1, 1);
  std::vector<std::vector<Rational>> X(d), Y(d), Z(d);
  for (int i = 0; i < d; ++i) {
    X[i] = DrawDyadicVector(d, -1.0, 1.0);
    Y[i] = DrawDyadicVector(d, -1.0, 1.0);
    Z[i] = DrawDyadicVector(d, -1.0, 1.0);
    if (shape > 0) {
      for (int k = 0; k < d; ++k) {
        Y[i][k] = shape == 1 ? Rational(-X[i][k]) : X[i][k];
        Z[i][k] = 0;
      }
    }
  }
  Rational A(0), Bz(0), C(0);  // E‖ξ‖², E‖ζ‖², E⟨ξ, ζ⟩
  for (int i = 0; i < d; ++i)
    for (int k = 0; k < d; ++k) {
      A += X[i][k] * X[i][k];
      Bz += Y[i][k] * Y[i][k] + Z[i][k] * Z[i][k];
      C += X[i][k] * Y[i][k];
    }
  RC_PRE(A > 0);
  const Rational sigma2 = tight_xi ? A : Rational(A * 2);  // σ² ≥ E‖ξ‖²
  // Rescale ζ so that E‖ζ‖² ≤ κσ² (a power-of-two factor keeps everything dyadic).
  const Rational c = DyadicScaleBelow(Bz, r * r * sigma2);
  for (int i = 0; i < d; ++i)
    for (int k = 0; k < d; ++k) {
      Y[i][k] *= c;
      Z[i][k] *= c;
    }
  Bz *= c * c;
  C *= c;
  RC_ASSERT(Bz <= r * r * sigma2);
  std::vector<Rational> mean;
  for (int j = 0; j < d; ++j) mean.push_back(g[j] + be * b[j]);
  const Rational lhs = SecondMomentGeneral(g, b, be, X, Y, Z);
  // Claim: lhs ≤ ‖g + βb‖² + [(1 − β)² + β²κ]σ² + 2β(1 − β)√κ σ² ρ⁺, ρ⁺ = max(C, 0)/√(A Bz).
  const Rational k = lhs - SquaredNorm(mean) - ((1 - be) * (1 - be) + be * be * r * r) * sigma2;
  const Rational w = 2 * be * (1 - be) * r * sigma2;  // coefficient of ρ⁺
  if (C <= 0 || Bz == 0) {
    RC_ASSERT(k <= 0);
  } else if (k > 0) {
    RC_ASSERT(k * k * A * Bz <= w * w * C * C);  // k ≤ w C/√(A Bz), squared (both sides ≥ 0)
  }
}

// Corrected (B.2a) for coordinatewise-correlated laws under (A2)'s bounds, any anisotropy.
RC_GTEST_PROP(LemmaB2, CorrectedBoundHoldsForCoordinatewiseLawsUnderBounds, ()) {
  const int d = *properties::IntInRange(1, 3);
  const double beta = *BetaGen();
  const double sqrt_kappa = *SqrtKappaGen();
  const double t = *CorrelationParamGen();
  const bool negative = *rc::gen::arbitrary<bool>();
  RC_LOG() << std::setprecision(17) << "d=" << d << " beta=" << beta << " sqrt_kappa=" << sqrt_kappa
           << " t=" << t << " negative=" << negative;
  const Rational be = Exact(beta), r = Exact(sqrt_kappa);
  const std::vector<Rational> g = DrawDyadicVector(d, -2.0, 2.0), b = DrawDyadicVector(d, -1, 1);
  const std::vector<Rational> p = DrawDyadicVector(d, 1.0 / 64, 1.0);
  std::vector<Rational> q = DrawDyadicVector(d, 1.0 / 64, 1.0);
  const Rational sigma2 = SquaredNorm(p);  // E‖ξ‖² = σ²
  const Rational c = DyadicScaleBelow(SquaredNorm(q), r * r * sigma2);
  for (Rational& x : q) x *= c;  // E‖ζ‖² ≤ κσ²
  const Correlation corr = MakeCorrelation(t, negative);
  std::vector<Rational> mean;
  for (int j = 0; j < d; ++j) mean.push_back(g[j] + be * b[j]);
  const Rational lhs = SecondMomentCoordinatewise(g, b, be, p, q, corr);
  RC_ASSERT(lhs <= SquaredNorm(mean) + ChiPlus(be, r, corr.rho) * sigma2);
  const Rational up = 1 - be + be * r;
  RC_ASSERT(ChiPlus(be, r, corr.rho) <= up * up);
  RC_ASSERT(up * up <= 1);
}

// RV witness: β = 7/8, √κ = 3/4, ρ = −1, σ² = 1, E ξ² = 1/64 ≤ σ², E ζ² = 9/16 = κσ², g = b = 0
// (d = 1, ξ = z/8, ζ = −(3/4) z).
TEST(LemmaB2, BoundsReadingWitnessViolatesBound) {
  const Rational beta(7, 8), r(3, 4);
  const Correlation minus_one{Rational(-1), Rational(0)};
  const Rational lhs = SecondMomentCoordinatewise({Rational(0)}, {Rational(0)}, beta,
                                                  {Rational(1, 8)}, {r}, minus_one);
  EXPECT_EQ(lhs, Rational(1681, 4096));  // ((1−β)/8 − β·3/4)² ≈ 0.4104
  const Rational rhs = 0 + Chi(beta, r, Rational(-1)) * 1;
  EXPECT_EQ(rhs, Rational(289, 1024));                 // (1 − β − β√κ)² ≈ 0.2822
  EXPECT_GT(lhs, rhs);                                 // (B.2a) fails
  EXPECT_LE(lhs, ChiPlus(beta, r, Rational(-1)) * 1);  // corrected: χ⁺ = (1−β)² + β²κ
}

// RC witness: d = 2, Corr(ξ_j, ζ_j) = −1 for both coordinates, E‖ξ‖² = 1 = σ², E‖ζ‖² = κ = 9/16
// (equalities), std ξ = (3/5, 4/5), std ζ = (3/4)(4/5, 3/5), β = 1/2, g = b = 0.
TEST(LemmaB2, CoordinatewiseReadingWitnessViolatesBound) {
  const Rational beta(1, 2), r(3, 4);
  const std::vector<Rational> p = {Rational(3, 5), Rational(4, 5)};
  const std::vector<Rational> q = {r * Rational(4, 5), r * Rational(3, 5)};
  ASSERT_EQ(SquaredNorm(p), 1);
  ASSERT_EQ(SquaredNorm(q), r * r);
  const Correlation minus_one{Rational(-1), Rational(0)};
  const Rational lhs = SecondMomentCoordinatewise(
      {Rational(0), Rational(0)}, {Rational(0), Rational(0)}, beta, p, q, minus_one);
  const Rational rhs = Chi(beta, r, Rational(-1));  // (1/2 − 3/8)² = 1/64
  EXPECT_EQ(rhs, Rational(1, 64));
  EXPECT_EQ(lhs, Rational(49, 1600));  // Σ_j ((1−β)p_j − βq_j)² = 0 + (2/5 − 9/40)² = 0.030625
  EXPECT_GT(lhs, rhs);
  EXPECT_LE(lhs, ChiPlus(beta, r, Rational(-1)));
}

}  // namespace
}  // namespace mnemo::theory
