// Theorem B.3 (App. B.3): min_t E‖g_t‖² ≤ 2(J(θ₀) − J*)/(ηT) + 2βG B̄ + Lη(χ̄σ² + 2β²B̄²) (18).
//
// Instances are quadratics with Rademacher noise, written here independently of the checker:
//   ξ_t = s_ξ ε_t,  ζ_t = s_ζ (ρ ε_t + ρ' ε'_t),  ρ = ±(1 − t²)/(1 + t²), ρ' = 2t/(1 + t²),
// so n_t = (1 − β)ξ_t + βζ_t = c₁ε_t + c₂ε'_t is bounded and (A1)'s G exists. For a quadratic the
// mean and variance of θ_t obey a linear recursion (checked against an enumeration of all sign
// paths below), so E‖g_t‖² and both sides of (18) are evaluated exactly in rationals.
// Deterministic tests: the statement as written fails (ascent, J* = sup J or inf J), the proof's
// descent form fails under (A2)'s bounds with ρ < 0, and the corrected form needs the two-sided L.
// Properties: the proof's descent form with (A2)'s equalities, and the corrected statement.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <limits>
#include <vector>

#include "core/rng.h"
#include "properties/generators.h"
#include "theory/app_b_moments.h"
#include "theory/smooth_objective.h"

namespace mnemo::theory {
namespace {

using app_b::Chi;
using app_b::ChiPlus;
using app_b::Exact;
using app_b::Rational;
using properties::DoubleInRange;
using properties::IntInRange;

const bool kB3ConvergenceRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=46083", /*overwrite=*/0) == 0;
}();

constexpr std::int64_t kSteps = std::int64_t(1) << 20;

Rational Abs(const Rational& x) {
  return x < 0 ? Rational(-x) : x;
}

// A one-dimensional instance: J = −½λu² maximised by ascent (orientation +1) or F = ½λu²
// minimised by descent (−1); constant bias b; Rademacher noise as in the header.
struct Instance1D {
  Rational lambda, u0, eta, beta, b, s_xi, s_zeta, rho, rho_perp, sigma2, sqrt_kappa;
  int T = 1;
  int orientation = 1;
};

struct Sides1D {
  Rational lhs;      // min_{t<T} E g_t²
  Rational opt_gap;  // ½λu₀² = sup J − J(θ₀) = F(θ₀) − inf F
  Rational G;        // a.s. bound on |g_t|, all t
  Rational Rhs(const Instance1D& in, const Rational& gap, const Rational& chi) const {
    // 2 gap/(ηT) + 2βG|b| + Lη(χσ² + 2β²b²), L = λ, B_t = |b|.
    return 2 * gap / (in.eta * in.T) + 2 * in.beta * G * Abs(in.b) +
           in.lambda * in.eta * (chi * in.sigma2 + 2 * in.beta * in.beta * in.b * in.b);
  }
};

Sides1D B3ConvergenceEvaluate(const Instance1D& in) {
  // n = (1 − β)ξ + βζ = c₁ε + c₂ε'.
  const Rational c1 = (1 - in.beta) * in.s_xi + in.beta * in.s_zeta * in.rho;
  const Rational c2 = in.beta * in.s_zeta * in.rho_perp;
  const Rational var_n = c1 * c1 + c2 * c2;
  const Rational a = 1 - in.eta * in.lambda;  // 1 − ηλ ∈ [1/2, 1]
  Rational m = in.u0, v(0);
  Sides1D s;
  for (int t = 0; t < in.T; ++t) {
    const Rational e = in.lambda * in.lambda * (m * m + v);  // E g_t² = λ²(E u_t)² + λ² Var u_t
    if (t == 0 || e < s.lhs) s.lhs = e;
    m = a * m + in.orientation * in.eta * in.beta * in.b;  // ascent u + η(−λu + βb + n); descent
    v = a * a * v + in.eta * in.eta * var_n;
  }
  s.opt_gap = in.lambda * in.u0 * in.u0 / 2;
  // g⁺ = (1 − ηλ)g − ηλ(βb + n): a convex combination, so |g_t| ≤ max(|g₀|, β|b| + |c₁| + |c₂|).
  const Rational g0 = Abs(in.lambda * in.u0), w = in.beta * Abs(in.b) + Abs(c1) + Abs(c2);
  s.G = g0 > w ? g0 : w;
  return s;
}

// E g_t² by enumerating all 4^t sign paths (exact), for the recursion check.
std::vector<Rational> EnumeratePaths(const Instance1D& in) {
  const Rational c1 = (1 - in.beta) * in.s_xi + in.beta * in.s_zeta * in.rho;
  const Rational c2 = in.beta * in.s_zeta * in.rho_perp;
  std::vector<Rational> out;
  std::vector<Rational> paths = {in.u0};  // u_t on every path, each of weight 4^{−t}
  for (int t = 0; t < in.T; ++t) {
    Rational e(0);
    for (const Rational& u : paths) e += in.lambda * in.lambda * u * u;
    out.push_back(e / static_cast<int>(paths.size()));
    std::vector<Rational> next;
    for (const Rational& u : paths) {
      for (int e1 : {-1, 1}) {
        for (int e2 : {-1, 1}) {
          const Rational n = c1 * e1 + c2 * e2;
          const Rational grad =
              in.orientation > 0 ? Rational(-in.lambda * u) : Rational(in.lambda * u);
          // θ ± η d, d = g + βb + n (g the gradient of the objective being optimised).
          next.push_back(u + in.orientation * in.eta * (grad + in.beta * in.b + n));
        }
      }
    }
    paths = std::move(next);
  }
  return out;
}

// B.3's own β and √κ: the grid and the two end points, without the extra mass near the ends that
// the B.1/B.2 generators (app_b_generators.h) add.
rc::Gen<double> B3BetaGen() {
  return rc::gen::oneOf(rc::gen::just(0.0), rc::gen::just(1.0), DoubleInRange(0.0, 1.0, kSteps));
}

rc::Gen<double> B3SqrtKappaGen() {
  return rc::gen::oneOf(rc::gen::just(0.0), rc::gen::just(1.0 - 1.0 / (1 << 20)),
                        DoubleInRange(0.0, 1.0 - 1.0 / (1 << 20), 1 << 10));
}

// Draws the shared part of an instance; s_ξ, s_ζ, σ² are set by the caller.
Instance1D DrawInstance(int orientation) {
  Instance1D in;
  in.orientation = orientation;
  const int lambda_exp = *IntInRange(-2, 2);
  in.lambda = Exact(std::ldexp(1.0, lambda_exp));  // λ = L, a power of two
  const double eta_frac =
      *rc::gen::oneOf(rc::gen::just(1.0), DoubleInRange(1.0 / 64, 1.0, 1 << 10));
  in.eta = Exact(eta_frac) / (2 * in.lambda);  // η ≤ 1/(2L), often = 1/(2L)
  in.beta = Exact(*B3BetaGen());
  in.sqrt_kappa = Exact(*B3SqrtKappaGen());
  const double t = *rc::gen::oneOf(rc::gen::just(0.0), DoubleInRange(0.0, 1.0, 1 << 12));
  const bool negative = *rc::gen::arbitrary<bool>();
  const Rational tt = Exact(t), den = 1 + tt * tt;
  in.rho = (1 - tt * tt) / den;
  if (negative) in.rho = -in.rho;
  in.rho_perp = 2 * tt / den;
  in.u0 = Exact(*DoubleInRange(-2.0, 2.0, 1 << 12));
  in.b = *rc::gen::arbitrary<bool>() ? Rational(0) : Exact(*DoubleInRange(-1.0, 1.0, 1 << 12));
  in.T = *rc::gen::oneOf(IntInRange(1, 4), IntInRange(1, 64));
  RC_LOG() << std::setprecision(17) << "orientation=" << orientation << " lambda=2^" << lambda_exp
           << " eta_frac=" << eta_frac << " beta=" << in.beta << " sqrt_kappa=" << in.sqrt_kappa
           << " t=" << t << " negative=" << negative << " u0=" << in.u0 << " b=" << in.b
           << " T=" << in.T;
  return in;
}

// Near the boundary of (18): η = 1/(2L), a long horizon and θ₀ at the stationary level of
// E u_t², so that E g_t² stays flat and the noise term of (18) is what the bound must cover.
void PlaceNearStationary(Instance1D& in) {
  const Rational c1 = (1 - in.beta) * in.s_xi + in.beta * in.s_zeta * in.rho;
  const Rational c2 = in.beta * in.s_zeta * in.rho_perp;
  in.eta = 1 / (2 * in.lambda);
  const Rational a = 1 - in.eta * in.lambda;
  // Var u_∞ = η² Var n / (1 − (1 − ηλ)²); θ₀ on a dyadic grid near its square root.
  const double v_inf = app_b::ToDouble(in.eta * in.eta * (c1 * c1 + c2 * c2) / (1 - a * a));
  const double f = *rc::gen::oneOf(rc::gen::just(1.0), DoubleInRange(0.5, 1.5, 1 << 8));
  in.u0 = Exact(std::ldexp(std::round(std::ldexp(f * std::sqrt(v_inf), 20)), -20));
  in.T = *IntInRange(16, 64);
  RC_LOG() << "near-stationary: f=" << f << " u0=" << in.u0 << " T=" << in.T;
}

// The proof's descent form, (A2) with equalities: (18) with J(θ₀) − inf J and χ.
RC_GTEST_PROP(TheoremB3, DescentBoundHoldsWithEqualityMoments, ()) {
  Instance1D in = DrawInstance(-1);
  const double s = *rc::gen::oneOf(rc::gen::just(0.0), DoubleInRange(0.0, 2.0, 1 << 12));
  in.s_xi = Exact(s);
  in.s_zeta = in.sqrt_kappa * in.s_xi;  // E ζ² = κσ²
  in.sigma2 = in.s_xi * in.s_xi;        // E ξ² = σ²
  RC_LOG() << std::setprecision(17) << "std_xi=" << s;
  if (*rc::gen::arbitrary<bool>()) PlaceNearStationary(in);
  const Sides1D sides = B3ConvergenceEvaluate(in);
  RC_ASSERT(sides.lhs <= sides.Rhs(in, sides.opt_gap, Chi(in.beta, in.sqrt_kappa, in.rho)));
}

// The corrected statement: ascent on J maximised, J* − J(θ₀), χ⁺, under (A2)'s bounds. Half the
// cases sit at the corner of (A2)'s box where the paper's χ fails: ρ = −1, E ξ² = σ²/4096,
// E ζ² = κσ², β ∈ [1/4, 3/4], κ ∈ [1/4, 1), θ₀ near the stationary level.
RC_GTEST_PROP(TheoremB3, CorrectedAscentBoundHoldsUnderBounds, ()) {
  Instance1D in = DrawInstance(+1);
  const bool corner = *rc::gen::arbitrary<bool>();
  double s = *rc::gen::oneOf(rc::gen::just(1.0 / 64), DoubleInRange(0.0, 1.0, 1 << 12));
  double v = *rc::gen::oneOf(rc::gen::just(1.0), DoubleInRange(0.0, 1.0, 1 << 12));
  if (corner) {
    s = 1.0 / 64;
    v = 1.0;
    in.rho = -1;
    in.rho_perp = 0;
    in.beta = Exact(*DoubleInRange(0.25, 0.75, 1 << 12));
    in.sqrt_kappa = Exact(*DoubleInRange(0.5, 1.0 - 1.0 / (1 << 20), 1 << 12));
  }
  in.sigma2 = 1;
  in.s_xi = Exact(s);                    // E ξ² ≤ σ²
  in.s_zeta = in.sqrt_kappa * Exact(v);  // E ζ² ≤ κσ²
  RC_LOG() << std::setprecision(17) << "corner=" << corner << " std_xi=" << s << " v=" << v
           << " beta=" << in.beta << " sqrt_kappa=" << in.sqrt_kappa << " rho=" << in.rho;
  if (corner || *rc::gen::arbitrary<bool>()) PlaceNearStationary(in);
  const Sides1D sides = B3ConvergenceEvaluate(in);
  RC_ASSERT(sides.lhs <= sides.Rhs(in, sides.opt_gap, ChiPlus(in.beta, in.sqrt_kappa, in.rho)));
}

// The checker's exactness rests on this: for a quadratic, E g_t² from the mean/variance
// recursion equals the average over all sign paths.
RC_GTEST_PROP(TheoremB3, MomentRecursionMatchesPathEnumeration, ()) {
  Instance1D in = DrawInstance(*rc::gen::element(-1, 1));
  in.T = *IntInRange(1, 5);
  in.s_xi = Exact(*DoubleInRange(0.0, 1.0, 1 << 8));
  in.s_zeta = in.sqrt_kappa * Exact(*DoubleInRange(0.0, 1.0, 1 << 8));
  in.sigma2 = 1;
  const std::vector<Rational> paths = EnumeratePaths(in);
  Instance1D prefix = in;
  for (int t = 1; t <= in.T; ++t) {
    prefix.T = t;
    // min over t' < t of the recursion's E g² equals min over the enumeration's first t values.
    const Rational min_paths = *std::min_element(paths.begin(), paths.begin() + t);
    RC_ASSERT(B3ConvergenceEvaluate(prefix).lhs == min_paths);
  }
}

// The corrected statement on the fixture's logistic objective, noise-free, with an adversarial
// bias b_t = −B g_t/‖g_t‖ and the smallest admissible G = max_{t<T} ‖g_t‖ (double; the bound
// has slack here, a violation would have to exceed 1e-9 relative).
RC_GTEST_PROP(TheoremB3, CorrectedBoundHoldsOnLogisticAscent, ()) {
  const int d = *IntInRange(1, 4);
  const int n = *IntInRange(5, 40);
  const double l2 = *DoubleInRange(0.01, 1.0);
  const double beta = *B3BetaGen();
  const double B = *DoubleInRange(0.0, 1.0);
  const double eta_frac = *rc::gen::oneOf(rc::gen::just(1.0), DoubleInRange(0.01, 1.0));
  const int T = *IntInRange(1, 100);
  const auto seed = *rc::gen::arbitrary<std::uint64_t>();
  RC_LOG() << std::setprecision(17) << "d=" << d << " n=" << n << " l2=" << l2 << " beta=" << beta
           << " B=" << B << " eta_frac=" << eta_frac << " T=" << T << " seed=" << seed;
  Rng rng(seed);
  const LogisticObjective J(SyntheticLogisticData(n, d, rng), l2);
  // opt.value ≤ sup J even if Newton stops at round-off: a smaller gap, a stricter check.
  const MaximiseResult opt = NewtonMaximise(J, Eigen::VectorXd::Zero(d));
  const double L = J.SmoothnessConstant(), eta = eta_frac / (2.0 * L);
  Eigen::VectorXd theta = opt.theta;
  for (int j = 0; j < d; ++j) theta(j) += 2.0 * rng.Normal();
  const double gap = opt.value - J.Value(theta);  // J* − J(θ₀)
  double lhs = std::numeric_limits<double>::infinity(), G = 0;
  for (int t = 0; t < T; ++t) {
    const Eigen::VectorXd g = J.Gradient(theta);
    lhs = std::min(lhs, g.squaredNorm());
    G = std::max(G, g.norm());
    const Eigen::VectorXd b = g.norm() > 0 ? Eigen::VectorXd(-B * g.normalized())
                                           : Eigen::VectorXd(Eigen::VectorXd::Zero(d));
    theta += eta * (g + beta * b);  // θ + η d, d = g + βb (σ = 0)
  }
  const double rhs =
      2.0 * gap / (eta * T) + 2.0 * beta * G * B + L * eta * (2.0 * beta * beta * B * B);
  RC_ASSERT(lhs <= rhs + 1e-9 * (lhs + rhs));
}

// --- the statement as written fails -------------------------------------------------------------

// R1: J = −½θ² (L = 1) maximised, J* = sup J = 0, θ₀ = 1, η = 1/2, T = 1, σ = B = 0.
TEST(TheoremB3, AscentWithSupJStarViolatesBound) {
  const Rational theta0(1), eta(1, 2);
  const Rational lhs = theta0 * theta0;                             // g₀² = θ₀²
  const Rational rhs = 2 * (-theta0 * theta0 / 2 - 0) / (eta * 1);  // 2(J(θ₀) − J*)/(ηT)
  EXPECT_EQ(lhs, 1);
  EXPECT_EQ(rhs, -2);
  EXPECT_GT(lhs, rhs);
}

// R2: Huber J(θ) = θ²/2 on |θ| ≤ 1 (L = 1, |J'| ≤ 1, inf J = 0) ascended from θ₀ = 1/8 with
// η = 1/2 for T = 4 steps, σ = B = 0.
TEST(TheoremB3, AscentWithInfJStarViolatesBound) {
  Rational theta(1, 8), lhs(1);
  const Rational eta(1, 2), j0 = theta * theta / 2;
  for (int t = 0; t < 4; ++t) {
    ASSERT_LE(Abs(theta), 1);  // stays in the quadratic piece: J' = θ
    lhs = std::min(lhs, Rational(theta * theta));
    theta += eta * theta;
  }
  const Rational rhs = 2 * (j0 - 0) / (eta * 4);
  EXPECT_EQ(lhs, Rational(1, 64));
  EXPECT_EQ(rhs, Rational(1, 128));
  EXPECT_GT(lhs, rhs);
}

// R3b: the proof's descent form under (A2)'s bounds with ρ = −1. F = ½θ² (L = 1), η = 1/2,
// β = 1/2, σ² = 1, κ = 9/16, E ξ² = 1/256 ≤ σ², E ζ² = 9/16 = κσ², θ₀ = 3/16, T = 8, B = 0.
// E g_t² by enumerating all 4^t sign paths.
TEST(TheoremB3, DescentUnderBoundsWithNegativeCorrelationViolatesBound) {
  Instance1D in;
  in.orientation = -1;
  in.lambda = 1;
  in.eta = Rational(1, 2);
  in.beta = Rational(1, 2);
  in.sqrt_kappa = Rational(3, 4);
  in.rho = -1;
  in.rho_perp = 0;
  in.s_xi = Rational(1, 16);
  in.s_zeta = Rational(3, 4);
  in.sigma2 = 1;
  in.u0 = Rational(3, 16);
  in.b = 0;
  in.T = 8;
  const std::vector<Rational> e_g2 = EnumeratePaths(in);
  const Rational lhs = *std::min_element(e_g2.begin(), e_g2.end());
  const Rational chi = Chi(in.beta, in.sqrt_kappa, in.rho);  // (1/2 − 3/8)² = 1/64
  const Rational rhs = 2 * (in.u0 * in.u0 / 2) / (in.eta * in.T) + 1 * in.eta * chi * in.sigma2;
  EXPECT_EQ(chi, Rational(1, 64));
  EXPECT_EQ(lhs, Rational(9, 256));  // E g_t² increases from θ₀² towards Var n/3 = 121/3072
  EXPECT_GT(lhs, rhs);               // rhs = 9/1024 + 1/128 ≈ 0.0166
  const Rational rhs_plus =
      2 * (in.u0 * in.u0 / 2) / (in.eta * in.T) + in.eta * ChiPlus(in.beta, in.sqrt_kappa, in.rho);
  EXPECT_LE(lhs, rhs_plus);  // corrected (χ⁺ = 1/4 + 9/64)
}

// R5: with the paper's one-sided (A1), the corrected ascent form still fails: J = −½θ² meets the
// one-sided inequality for every L' > 0; L' = 1/4 allows η = 2, and g_t = ±θ₀ oscillates
// (|g_t| ≤ G = 1 for all t).
TEST(TheoremB3, OneSidedSmoothnessDoesNotSupportAscent) {
  const Rational eta(2), l_one_sided(1, 4), theta0(1);
  ASSERT_LE(eta, 1 / (2 * l_one_sided));
  Rational theta = theta0, lhs(100);
  for (int t = 0; t < 3; ++t) {
    lhs = std::min(lhs, Rational(theta * theta));
    theta += eta * (-theta);  // θ + η J'(θ)
  }
  const Rational rhs = 2 * (0 - (-theta0 * theta0 / 2)) / (eta * 3);  // 2(J* − J(θ₀))/(ηT)
  EXPECT_EQ(lhs, 1);
  EXPECT_EQ(rhs, Rational(1, 6));
  EXPECT_GT(lhs, rhs);
}

}  // namespace
}  // namespace mnemo::theory
