// Lemma C.1 (App. C): W̄₂(M_π[π], M_π[π']) ≤ W̄₂(π, π')/(1 + λ) + c₁ε_t, with M_π the
// Wasserstein–KL prox of reference/gaussian_prox.h anchored at π and a fixed memory ν (ε_t = 0).
//
// Refuted (both KL directions): deterministic witnesses below, recomputed from the reference prox
// and the closed forms, independently of theory/claim_c1.cc.
// Corrected statement (properties): the anchor map (m_a, s_a) ↦ (m*, s*) of one coordinate has the
// Jacobian J of theory/memory_operator.h, so W₂(M[π], M[π']) ≤ sup_segment ‖J‖ W₂(π, π');
//   forward mean shifts: the modulus is exactly λ/(2s² + λ) (> 1/(1+λ) iff λ > √2 s);
//   forward finite displacements equal the integral of J along the segment;
//   reverse: the local modulus equals ‖J v‖ (implicit function theorem) where the minimiser is
//   unique; as λ → ∞ the modulus of mean shifts tends to 1 (not to 0).
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstdlib>
#include <iomanip>

#include "properties/generators.h"
#include "reference/gaussian_prox.h"
#include "reference/gaussian_w2.h"
#include "theory/memory_operator.h"

namespace mnemo::theory {
namespace {

using properties::DoubleInRange;

const bool kC1AnchorModulusRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=4711", /*overwrite=*/0) == 0;
}();

DiagGaussian C1Gaussian1D(double m, double s) {
  return DiagGaussian{Eigen::VectorXd::Constant(1, m), Eigen::VectorXd::Constant(1, s)};
}

// (m*, s*) of one coordinate: the prox of the memory N(m_h, s_h²) anchored at N(m_a, s_a²).
Eigen::Vector2d Prox(double m_h, double s_h, double m_a, double s_a, double lambda, ProxKL dir) {
  const DiagGaussian p =
      GaussianProx(C1Gaussian1D(m_h, s_h), C1Gaussian1D(m_a, s_a), lambda, dir).minimiser;
  return {p.mean(0), p.std(0)};
}

// W₂ between the two proxes over W₂ between the two anchors (1-D: Euclidean in (m, s)).
double LipschitzRatio(double m_h,
                      double s_h,
                      const Eigen::Vector2d& a,
                      const Eigen::Vector2d& b,
                      double lambda,
                      ProxKL dir) {
  const double num = std::sqrt(GaussianW2Squared(
      GaussianProx(C1Gaussian1D(m_h, s_h), C1Gaussian1D(a(0), a(1)), lambda, dir).minimiser,
      GaussianProx(C1Gaussian1D(m_h, s_h), C1Gaussian1D(b(0), b(1)), lambda, dir).minimiser));
  return num / (a - b).norm();
}

using ::mnemo::properties::PowerOfTenInRange;

TEST(C1Witness, CleanMeanShiftViolatesGammaMForBothKlDirections) {
  // ν = N(0.5, 0.7²), π = N(0, 1), π' = N(1, 1), λ = 10: rhs = W₂(π, π')/(1 + λ) = 1/11.
  const double lambda = 10.0, rhs = 1.0 / 11.0;
  for (const ProxKL dir : {ProxKL::kReverse, ProxKL::kForward}) {
    const double lhs = LipschitzRatio(0.5, 0.7, {0.0, 1.0}, {1.0, 1.0}, lambda, dir);
    EXPECT_GT(lhs, 9.0 * rhs) << ToString(dir);  // 0.84 and 0.83 against 0.0909
  }
  // Forward: m* = (2s_a² m_h + λ m_a)/(2s_a² + λ) and s* does not depend on m_a, so the ratio is
  // λ/(2 + λ) = 5/6 exactly.
  EXPECT_NEAR(LipschitzRatio(0.5, 0.7, {0.0, 1.0}, {1.0, 1.0}, lambda, ProxKL::kForward), 5.0 / 6.0,
              1e-15);
}

TEST(C1Witness, ForwardStdShiftUnderAWideMemoryIsExpansive) {
  // ν = N(0, 10²), anchors N(0, 0.1²) and N(0, 0.11²), λ = 1e-3: the prox std moves ~8x more
  // than the anchor's (e = 2λx³/((2s_a² + λ)x² + λ) with x = s*/s_a ≈ 95).
  const double ratio = LipschitzRatio(0.0, 10.0, {0.0, 0.1}, {0.0, 0.11}, 1e-3, ProxKL::kForward);
  EXPECT_GT(ratio, 7.0);
  EXPECT_GT(ratio, 1.0 / (1.0 + 1e-3));
}

TEST(C1Witness, ReverseModulusTendsToOneNotZeroAsLambdaGrows) {
  // Remark (ii) says larger λ makes M_π more contractive; the mean-shift modulus increases.
  double previous = 0.0;
  for (const double lambda : {0.1, 1.0, 10.0, 100.0, 1000.0}) {
    const double ratio =
        LipschitzRatio(0.5, 0.7, {0.0, 1.0}, {1e-6, 1.0}, lambda, ProxKL::kReverse);
    EXPECT_GT(ratio, previous) << lambda;
    previous = ratio;
  }
  EXPECT_GT(previous, 0.99);
}

// Corrected statement, forward mean shifts: W₂(M[N(m_a, s²)], M[N(m_a + h, s²)]) = λ/(2s² + λ)|h|,
// which exceeds γ_M = 1/(1 + λ) exactly when λ² > 2s².
RC_GTEST_PROP(C1AnchorModulus, ForwardMeanShiftModulusIsLambdaOverTwoSSquaredPlusLambda, ()) {
  const double m_h = *DoubleInRange(-5.0, 5.0), s_h = *PowerOfTenInRange(-2.0, 1.0);
  const double m_a = *DoubleInRange(-5.0, 5.0), s = *PowerOfTenInRange(-3.0, 1.0);
  const double lambda = *PowerOfTenInRange(-3.0, 3.0), h = *PowerOfTenInRange(-3.0, 1.0);
  RC_LOG() << std::setprecision(17) << "m_h=" << m_h << " s_h=" << s_h << " m_a=" << m_a
           << " s=" << s << " lambda=" << lambda << " h=" << h;
  const double ratio = LipschitzRatio(m_h, s_h, {m_a, s}, {m_a + h, s}, lambda, ProxKL::kForward);
  const double a = lambda / (2.0 * s * s + lambda);
  // The two m* differ by a·h; each is accurate to ~1e-16 |m*|, so the ratio to ~1e-15 |m*|/h.
  RC_ASSERT(std::abs(ratio - a) <= 1e-12 * (1.0 + (std::abs(m_h) + std::abs(m_a)) / h));
  const double gap = lambda * lambda - 2.0 * s * s;  // a > 1/(1+λ) ⇔ λ² > 2s²
  if (std::abs(gap) > 1e-9 * (lambda * lambda + 2.0 * s * s))
    RC_ASSERT((a > 1.0 / (1.0 + lambda)) == (gap > 0.0));
}

// Corrected statement, forward: M(b) − M(a) = ∫₀¹ J(a + t(b − a)) dt (b − a) (composite 8-point
// Gauss–Legendre on 16 panels), hence W₂(M(a), M(b)) ≤ ∫₀¹ ‖J‖ dt · W₂(a, b) ≤ sup ‖J‖ W₂(a, b).
RC_GTEST_PROP(C1AnchorModulus, ForwardDisplacementIsTheIntegratedAnchorJacobian, ()) {
  const double m_h = *DoubleInRange(-5.0, 5.0), s_h = *PowerOfTenInRange(-2.0, 1.0);
  const double lambda = *PowerOfTenInRange(-3.0, 3.0);
  const Eigen::Vector2d a(*DoubleInRange(-5.0, 5.0), *PowerOfTenInRange(-1.5, 1.0));
  const Eigen::Vector2d b(a(0) + *DoubleInRange(-3.0, 3.0), a(1) * *DoubleInRange(0.5, 2.0));
  RC_LOG() << std::setprecision(17) << "m_h=" << m_h << " s_h=" << s_h << " lambda=" << lambda
           << " a=(" << a(0) << "," << a(1) << ") b=(" << b(0) << "," << b(1) << ")";
  RC_PRE((b - a).norm() > 1e-6);
  static constexpr std::array<double, 8> kNodes = {
      -0.9602898564975363, -0.7966664774136267, -0.5255324099163290, -0.1834346424956498,
      0.1834346424956498,  0.5255324099163290,  0.7966664774136267,  0.9602898564975363};
  static constexpr std::array<double, 8> kWeights = {
      0.1012285362903763, 0.2223810344533745, 0.3137066458778873, 0.3626837833783620,
      0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};
  constexpr int kPanelCount = 16;
  Eigen::Matrix2d integral = Eigen::Matrix2d::Zero();
  double integral_norm = 0.0;  // ∫₀¹ ‖J‖₂ dt
  for (int p = 0; p < kPanelCount; ++p)
    for (std::size_t k = 0; k < kNodes.size(); ++k) {
      const double t = (p + 0.5 * (kNodes[k] + 1.0)) / kPanelCount;
      const double w = 0.5 * kWeights[k] / kPanelCount;
      const Eigen::Vector2d z = a + t * (b - a);
      const Eigen::Matrix2d jac =
          ProxAnchorJacobian(m_h, s_h, z(0), z(1), lambda, ProxKL::kForward);
      integral += w * jac;
      integral_norm += w * jac.jacobiSvd().singularValues()(0);
    }
  const Eigen::Vector2d displacement = Prox(m_h, s_h, b(0), b(1), lambda, ProxKL::kForward) -
                                       Prox(m_h, s_h, a(0), a(1), lambda, ProxKL::kForward);
  const Eigen::Vector2d predicted = integral * (b - a);
  const double scale = 1.0 + std::abs(m_h) + s_h + a.norm() + b.norm();
  RC_ASSERT((displacement - predicted).norm() <= 1e-9 * scale);
  RC_ASSERT(displacement.norm() <= integral_norm * (b - a).norm() + 1e-9 * scale);
}

// The reverse objective's profile g(s) (reference/gaussian_prox.h) on a log grid: the number of
// its local minima. Used to stay off the ties where M_π jumps and the IFT does not apply.
int ProfileLocalMinima(double m_h, double s_h, double m_a, double s_a, double lambda) {
  const double delta = m_h - m_a;
  const auto g = [&](double s) {
    return lambda * delta * delta / (2.0 * s * s + lambda) + (s - s_h) * (s - s_h) +
           lambda * std::log(s / s_a) + lambda * s_a * s_a / (2.0 * s * s);
  };
  constexpr int kGrid = 4000;
  const double lo = 1e-4 * std::min(s_a, s_h), hi = 1e2 * (s_h + s_a + std::abs(delta) + lambda);
  int minima = 0;
  double prev2 = g(lo), prev1 = g(lo * std::pow(hi / lo, 1.0 / kGrid));
  for (int k = 2; k <= kGrid; ++k) {
    const double cur = g(lo * std::pow(hi / lo, double(k) / kGrid));
    if (prev1 < prev2 && prev1 <= cur) ++minima;
    prev2 = prev1;
    prev1 = cur;
  }
  return minima;
}

// Corrected statement, reverse: where the minimiser is unique, the central finite difference of
// the reference prox in a direction v agrees with J v = −H⁻¹C v to 1e-5 (relative to max(1, ‖J‖)).
RC_GTEST_PROP(C1AnchorModulus, ReverseLocalModulusIsImplicitFunctionJacobian, ()) {
  const double m_h = *DoubleInRange(-4.0, 4.0), s_h = *PowerOfTenInRange(-1.5, 1.0);
  const double m_a = *DoubleInRange(-4.0, 4.0), s_a = *PowerOfTenInRange(-1.5, 1.0);
  const double lambda = *PowerOfTenInRange(-2.0, 2.0),
               theta = *DoubleInRange(0.0, 6.283185307179586);
  RC_LOG() << std::setprecision(17) << "m_h=" << m_h << " s_h=" << s_h << " m_a=" << m_a
           << " s_a=" << s_a << " lambda=" << lambda << " theta=" << theta;
  RC_PRE(ProfileLocalMinima(m_h, s_h, m_a, s_a, lambda) == 1);
  const Eigen::Vector2d v(std::cos(theta), std::sin(theta));
  const double h = 1e-6 * s_a;
  const Eigen::Vector2d fd =
      (Prox(m_h, s_h, m_a + h * v(0), s_a + h * v(1), lambda, ProxKL::kReverse) -
       Prox(m_h, s_h, m_a - h * v(0), s_a - h * v(1), lambda, ProxKL::kReverse)) /
      (2.0 * h);
  const Eigen::Matrix2d jac = ProxAnchorJacobian(m_h, s_h, m_a, s_a, lambda, ProxKL::kReverse);
  const double norm_j = jac.jacobiSvd().singularValues()(0);
  RC_ASSERT((fd - jac * v).norm() <= 1e-5 * std::max(1.0, norm_j));
}

// As λ → ∞ both proxes tend to the anchor, so the local modulus of a mean shift tends to 1: the
// opposite of γ_M = 1/(1 + λ) → 0.
RC_GTEST_PROP(C1AnchorModulus, MeanShiftModulusTendsToOneAsLambdaGrows, ()) {
  const double m_h = *DoubleInRange(-4.0, 4.0), s_h = *PowerOfTenInRange(-1.0, 1.0);
  const double m_a = *DoubleInRange(-4.0, 4.0), s_a = *PowerOfTenInRange(-1.0, 1.0);
  RC_LOG() << std::setprecision(17) << "m_h=" << m_h << " s_h=" << s_h << " m_a=" << m_a
           << " s_a=" << s_a;
  for (const ProxKL dir : {ProxKL::kReverse, ProxKL::kForward}) {
    const Eigen::Matrix2d jac = ProxAnchorJacobian(m_h, s_h, m_a, s_a, 1e6, dir);
    RC_ASSERT(std::abs(jac(0, 0) - 1.0) < 1e-3);  // ∂m*/∂m_a → 1
    RC_ASSERT(jac.col(0).norm() > 1.0 / (1.0 + 1e6));
  }
}

}  // namespace
}  // namespace mnemo::theory
