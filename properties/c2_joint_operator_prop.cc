// Lemma C.2 (App. C): W̄₂(Φ_η π, Φ_η π') ≤ [(1−η)γ_T + η/(1+λ)] W̄₂(π, π') + c₁ηε_t, with
// Φ_η = (1−η)T + ηM_π, T the fixture's contraction (exact modulus γ_T), ν fixed (ε_t = 0).
//
// Refuted in both readings of "(1−η)T + ηM_π" (deterministic witnesses, recomputed here from the
// reference prox and closed forms, independently of theory/claim_c2.cc):
//   parameter interpolation — inherits Lemma C.1's failure (M moves mean shifts by λ/(2s² + λ));
//   mixture — fails even where Lemma C.1's bound holds on the pair: W₂ is not convex under
//             mixtures (lhs from the Gelbrich lower bound, a closed form).
// Corrected statements (properties):
//   interpolation: W̄₂(Φπ, Φπ') ≤ (1−η)γ_T W̄₂(π, π') + η W̄₂(M[π], M[π']) (tight for parallel
//                  displacements);
//   mixture:       W₂²(Φπ, Φπ') ≤ (1−η)W₂²(Tπ, Tπ') + ηW₂²(M[π], M[π']) (joint convexity of W₂²),
//                  and the mean-of-moduli bound fails for every η ∈ (0, 1) once the components
//                  separate.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <limits>

#include "properties/generators.h"
#include "reference/gaussian_prox.h"
#include "reference/gaussian_w2.h"
#include "theory/gaussian_mixture_w2.h"
#include "theory/gaussian_policy_family.h"
#include "theory/memory_operator.h"

namespace mnemo::theory {
namespace {

using properties::DoubleInRange;
using properties::IntInRange;

const bool kC2JointOperatorRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=4712", /*overwrite=*/0) == 0;
}();

DiagGaussian C2Gaussian1D(double m, double s) {
  return DiagGaussian{Eigen::VectorXd::Constant(1, m), Eigen::VectorXd::Constant(1, s)};
}

using ::mnemo::properties::PowerOfTenInRange;

// One state, 1-D: T(m, s) = (m* + c(m − m*), s* + c(s − s*)), M = prox of ν anchored at (m, s).
struct OneD {
  double m_star, s_star, c, m_nu, s_nu, lambda, eta;
  ProxKL dir;
  DiagGaussian T(const DiagGaussian& p) const {
    return C2Gaussian1D(m_star + c * (p.mean(0) - m_star), s_star + c * (p.std(0) - s_star));
  }
  DiagGaussian M(const DiagGaussian& p) const {
    return GaussianProx(C2Gaussian1D(m_nu, s_nu), p, lambda, dir).minimiser;
  }
};

// The mixture (1−η)N(a) + ηN(b): mean and standard deviation (closed form).
std::pair<double, double> MixtureMoments(const DiagGaussian& a, const DiagGaussian& b, double eta) {
  const double mean = (1.0 - eta) * a.mean(0) + eta * b.mean(0);
  const double da = a.mean(0) - mean, db = b.mean(0) - mean;
  const double var =
      (1.0 - eta) * (a.std(0) * a.std(0) + da * da) + eta * (b.std(0) * b.std(0) + db * db);
  return {mean, std::sqrt(var)};
}

TEST(C2Witness, InterpolationCleanCaseViolatesStatedModulus) {
  // π* = N(0, 1), γ_T = 0.5, ν = N(0.5, 0.7²), π = N(0, 1), π' = N(1, 1), λ = 10, η = 0.5.
  for (const ProxKL dir : {ProxKL::kReverse, ProxKL::kForward}) {
    const OneD op{0.0, 1.0, 0.5, 0.5, 0.7, 10.0, 0.5, dir};
    const DiagGaussian pi = C2Gaussian1D(0.0, 1.0), pi_prime = C2Gaussian1D(1.0, 1.0);
    const DiagGaussian tp = op.T(pi), tq = op.T(pi_prime), mp = op.M(pi), mq = op.M(pi_prime);
    const double dm = 0.5 * (tp.mean(0) - tq.mean(0)) + 0.5 * (mp.mean(0) - mq.mean(0));
    const double ds = 0.5 * (tp.std(0) - tq.std(0)) + 0.5 * (mp.std(0) - mq.std(0));
    const double lhs = std::hypot(dm, ds);              // W₂(Φπ, Φπ')
    const double rhs = (0.5 * 0.5 + 0.5 / 11.0) * 1.0;  // [(1−η)γ_T + η/(1+λ)] · 1
    EXPECT_GT(lhs, 2.0 * rhs) << ToString(dir);         // ≈ 0.67 against 0.295
  }
}

TEST(C2Witness, MixtureCleanCaseViolatesStatedModulusWhileLemmaC1HoldsOnThePair) {
  // π* = ν = N(0, 10²), γ_T = 0.9, π = π*, π' = N(1000, 10²), λ = 10, η = 0.5.
  for (const ProxKL dir : {ProxKL::kReverse, ProxKL::kForward}) {
    const OneD op{0.0, 10.0, 0.9, 0.0, 10.0, 10.0, 0.5, dir};
    const DiagGaussian pi = C2Gaussian1D(0.0, 10.0), pi_prime = C2Gaussian1D(1000.0, 10.0);
    const DiagGaussian tp = op.T(pi), tq = op.T(pi_prime), mp = op.M(pi), mq = op.M(pi_prime);
    // Lemma C.1's bound holds on this pair: W₂(M[π], M[π']) ≤ W₂(π, π')/(1 + λ).
    EXPECT_LE(std::sqrt(GaussianW2Squared(mp, mq)), 1000.0 / 11.0) << ToString(dir);
    // Gelbrich: W₂(p, q) ≥ √((mean_p − mean_q)² + (sd_p − sd_q)²) for any two laws.
    const auto [mean_p, sd_p] = MixtureMoments(tp, mp, 0.5);
    const auto [mean_q, sd_q] = MixtureMoments(tq, mq, 0.5);
    const double lhs_lower = std::hypot(mean_p - mean_q, sd_p - sd_q);
    const double rhs = (0.5 * 0.9 + 0.5 / 11.0) * 1000.0;  // 495.45…
    EXPECT_GT(lhs_lower, 1.2 * rhs) << ToString(dir);      // ≈ 630 against 495
  }
}

TEST(C2MixtureW2, QuadratureMatchesClosedFormForSingleGaussians) {
  for (const auto& [m1, s1, m2, s2] : {std::array<double, 4>{0.0, 1.0, 1.0, 1.0},
                                       {0.3, 0.01, -2.0, 5.0},
                                       {100.0, 3.0, 99.0, 0.2}}) {
    const double exact = (m1 - m2) * (m1 - m2) + (s1 - s2) * (s1 - s2);
    const double quad = MixtureW2Squared(TwoComponentMixture(m1, s1, 0.0, 1.0, 0.0),
                                         TwoComponentMixture(m2, s2, 0.0, 1.0, 0.0));
    EXPECT_NEAR(quad, exact, 1e-10 * (1.0 + exact));
  }
}

// A translate of a mixture is at W₂² = c² from it (the quantile shifts by c), and a mixture at 0
// from itself: exact values for genuinely two-component, separated and nested mixtures.
TEST(C2MixtureW2, TranslateIsAtSquaredShiftAndSelfAtZero) {
  for (const auto& [m_a, s_a, m_b, s_b, eta] : {std::array<double, 5>{0.0, 1.0, 8.0, 0.1, 0.3},
                                                {0.0, 2.0, 0.5, 0.01, 0.7},
                                                {-5.0, 0.05, 5.0, 0.05, 0.5},
                                                {1.0, 0.3, 1.2, 3.0, 0.02}}) {
    const GaussianMixture1D p = TwoComponentMixture(m_a, s_a, m_b, s_b, eta);
    EXPECT_NEAR(MixtureW2Squared(p, p), 0.0, 1e-12);
    for (const double c : {0.25, 3.0, -40.0}) {
      const GaussianMixture1D q = TwoComponentMixture(m_a + c, s_a, m_b + c, s_b, eta);
      EXPECT_NEAR(MixtureW2Squared(p, q), c * c, 1e-9 * c * c) << m_a << " " << s_a << " " << c;
    }
  }
}

TEST(C2MixtureW2, PointMassLimitGivesSquareRootOfOneMinusEta) {
  // (1−η)δ₀ + ηδ₀ against (1−η)δ₁ + ηδ₀: W₂ = √(1−η) > (1−η) (narrow Gaussians stand in for δ).
  const double eta = 0.3, s = 1e-6;
  const double w2 = std::sqrt(MixtureW2Squared(TwoComponentMixture(0.0, s, 0.0, s, eta),
                                               TwoComponentMixture(1.0, s, 0.0, s, eta)));
  EXPECT_NEAR(w2, std::sqrt(1.0 - eta), 1e-6);
  EXPECT_GT(w2, 1.0 - eta + 0.1);
}

// Corrected, interpolation: the triangle inequality with the true pair moduli. Near equality:
// parallel mean shifts (T and the forward prox both move the mean by a positive multiple of h).
RC_GTEST_PROP(C2JointOperator, InterpolationBoundWithTruePairModuliHolds, ()) {
  const bool parallel = *rc::gen::arbitrary<bool>();
  const ProxKL dir = *rc::gen::element(ProxKL::kReverse, ProxKL::kForward);
  const OneD op{*DoubleInRange(-3.0, 3.0),     *PowerOfTenInRange(-2.0, 1.0),
                *DoubleInRange(0.0, 0.999),    *DoubleInRange(-3.0, 3.0),
                *PowerOfTenInRange(-2.0, 1.0), *PowerOfTenInRange(-3.0, 3.0),
                *DoubleInRange(1e-3, 1.0),     dir};
  const DiagGaussian pi = C2Gaussian1D(*DoubleInRange(-3.0, 3.0), *PowerOfTenInRange(-2.0, 1.0));
  const double h = *PowerOfTenInRange(-4.0, 0.5);
  const DiagGaussian pi_prime =
      parallel ? C2Gaussian1D(pi.mean(0) + h, pi.std(0))
               : C2Gaussian1D(pi.mean(0) + h, pi.std(0) * *DoubleInRange(0.5, 2.0));
  RC_LOG() << std::setprecision(17) << "op=(" << op.m_star << "," << op.s_star << "," << op.c << ","
           << op.m_nu << "," << op.s_nu << "," << op.lambda << "," << op.eta << "," << ToString(dir)
           << ") pi=(" << pi.mean(0) << "," << pi.std(0) << ") pi'=(" << pi_prime.mean(0) << ","
           << pi_prime.std(0) << ")";
  const DiagGaussian tp = op.T(pi), tq = op.T(pi_prime), mp = op.M(pi), mq = op.M(pi_prime);
  const double eta = op.eta;
  const double dm = (1 - eta) * (tp.mean(0) - tq.mean(0)) + eta * (mp.mean(0) - mq.mean(0));
  const double ds = (1 - eta) * (tp.std(0) - tq.std(0)) + eta * (mp.std(0) - mq.std(0));
  const double lhs = std::hypot(dm, ds);  // W₂(Φπ, Φπ')
  const double w_pi = std::sqrt(GaussianW2Squared(pi, pi_prime));
  const double w_m = std::sqrt(GaussianW2Squared(mp, mq));
  const double rhs = (1 - eta) * op.c * w_pi + eta * w_m;
  // Both sides are built from differences of parameters of size ≤ scale, each rounded to a few
  // ulps: the comparison is meaningful to ~eps · scale in absolute terms.
  const double scale =
      1.0 + std::max({std::abs(pi.mean(0)), pi.std(0), std::abs(pi_prime.mean(0)), pi_prime.std(0),
                      std::abs(tp.mean(0)), std::abs(tq.mean(0)), tp.std(0), tq.std(0),
                      std::abs(mp.mean(0)), std::abs(mq.mean(0)), mp.std(0), mq.std(0)});
  RC_ASSERT(lhs <= rhs * (1.0 + 1e-12) + 64.0 * std::numeric_limits<double>::epsilon() * scale);
}

// Corrected, mixture: joint convexity of W₂² (component-wise coupling), W₂ of the mixtures by
// quantile quadrature (checked against the Gelbrich lower bound). Near equality: narrow, well
// separated components.
RC_GTEST_PROP(C2JointOperator, MixtureSatisfiesConvexityOfW2Squared, ()) {
  const ProxKL dir = *rc::gen::element(ProxKL::kReverse, ProxKL::kForward);
  const double width = *PowerOfTenInRange(-2.0, 0.5);
  const OneD op{0.0,
                width,
                *DoubleInRange(0.0, 0.999),
                *DoubleInRange(-2.0, 2.0),
                width * *DoubleInRange(0.5, 2.0),
                *PowerOfTenInRange(-2.0, 2.0),
                *DoubleInRange(0.02, 0.98),
                dir};
  const DiagGaussian pi = C2Gaussian1D(*DoubleInRange(-2.0, 2.0), width * *DoubleInRange(0.5, 2.0));
  const DiagGaussian pi_prime = C2Gaussian1D(pi.mean(0) + *DoubleInRange(-20.0, 20.0), pi.std(0));
  RC_LOG() << std::setprecision(17) << "op=(" << op.m_star << "," << op.s_star << "," << op.c << ","
           << op.m_nu << "," << op.s_nu << "," << op.lambda << "," << op.eta << "," << ToString(dir)
           << ") pi=(" << pi.mean(0) << "," << pi.std(0) << ") pi'=(" << pi_prime.mean(0) << ","
           << pi_prime.std(0) << ")";
  const DiagGaussian tp = op.T(pi), tq = op.T(pi_prime), mp = op.M(pi), mq = op.M(pi_prime);
  const GaussianMixture1D phi_p =
      TwoComponentMixture(tp.mean(0), tp.std(0), mp.mean(0), mp.std(0), op.eta);
  const GaussianMixture1D phi_q =
      TwoComponentMixture(tq.mean(0), tq.std(0), mq.mean(0), mq.std(0), op.eta);
  const double lhs = MixtureW2Squared(phi_p, phi_q);
  const double rhs =
      (1.0 - op.eta) * GaussianW2Squared(tp, tq) + op.eta * GaussianW2Squared(mp, mq);
  RC_ASSERT(lhs <= rhs * (1.0 + 1e-8));
  RC_ASSERT(GelbrichW2SquaredLowerBound(phi_p, phi_q) <= lhs * (1.0 + 1e-8));
}

// The refutation generalised: for every η ∈ (0, 1) and γ_T > 0, well separated narrow components
// give W₂(Φπ, Φπ') ≥ √((1−η)γ_T² + ηa²) D > [(1−η)γ_T + ηa] D, where a is M's own ratio on the
// pair (forward prox, λ ≪ σ², so a ≪ γ_T) and D = W₂(π, π'); lhs is the Gelbrich lower bound.
RC_GTEST_PROP(C2JointOperator, MeanOfModuliBoundFailsForSeparatedMixtures, ()) {
  const double eta = *DoubleInRange(0.05, 0.95), c = *DoubleInRange(0.3, 0.99);
  const double sigma = 1.0, lambda = 1e-2, distance = *PowerOfTenInRange(3.0, 5.0);
  RC_LOG() << std::setprecision(17) << "eta=" << eta << " c=" << c << " D=" << distance;
  const OneD op{0.0, sigma, c, 0.0, sigma, lambda, eta, ProxKL::kForward};
  const DiagGaussian pi = C2Gaussian1D(0.0, sigma), pi_prime = C2Gaussian1D(distance, sigma);
  const DiagGaussian tp = op.T(pi), tq = op.T(pi_prime), mp = op.M(pi), mq = op.M(pi_prime);
  const double a = std::sqrt(GaussianW2Squared(mp, mq)) / distance;  // M's ratio on the pair
  const auto [mean_p, sd_p] = MixtureMoments(tp, mp, eta);
  const auto [mean_q, sd_q] = MixtureMoments(tq, mq, eta);
  const double lhs_lower = std::hypot(mean_p - mean_q, sd_p - sd_q);
  RC_ASSERT(lhs_lower > ((1.0 - eta) * c + eta * a) * distance * (1.0 + 1e-3));
}

}  // namespace
}  // namespace mnemo::theory
