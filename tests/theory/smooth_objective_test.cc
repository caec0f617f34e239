// Defining properties of the App. B fixtures: (A1) holds with the stated L (and is tight where it
// should be), gradients and Hessians match finite differences, and the gradient-noise model has the
// moments (A2) asks for.
#include "theory/smooth_objective.h"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"
#include "tests/support/testing.h"

namespace mnemo::theory {
namespace {

// Fixed RapidCheck seed unless RC_PARAMS is already set (deep mode locally).
const bool kSmoothObjectiveRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=5303", /*overwrite=*/0) == 0;
}();

using Eigen::MatrixXd;
using Eigen::VectorXd;

using ::mnemo::testing::RandomNormalVector;

// A random quadratic with a RapidCheck-drawn spectrum (λ_i ∈ {−5, −4.9, …, 5}, any signs).
QuadraticObjective DrawQuadratic(Rng& rng) {
  const auto d = *rc::gen::inRange<int>(1, 9);
  VectorXd spectrum(d);
  for (int i = 0; i < d; ++i) spectrum(i) = *rc::gen::inRange<int>(-50, 51) / 10.0;
  return QuadraticWithSpectrum(spectrum, RandomNormalVector(d, 2.0, rng), rng);
}

LogisticObjective DrawLogistic(Rng& rng) {
  const auto n = *rc::gen::inRange<int>(1, 60);
  const auto d = *rc::gen::inRange<int>(1, 6);
  const double l2_reg = *rc::gen::inRange<int>(0, 100) / 100.0;
  return LogisticObjective(SyntheticLogisticData(n, d, rng), l2_reg);
}

// |J(θ') − J(θ) − ⟨∇J(θ), θ' − θ⟩| ≤ (L/2)‖θ' − θ‖² on a random pair (both halves of (A1)).
void CheckTwoSidedSmoothness(const SmoothObjective& J, Rng& rng) {
  const double scale = *rc::gen::inRange<int>(1, 1000) / 100.0;
  const VectorXd theta = RandomNormalVector(J.dim(), scale, rng);
  const VectorXd theta_prime = RandomNormalVector(J.dim(), scale, rng);
  const VectorXd delta = theta_prime - theta;
  const double remainder = J.Value(theta_prime) - J.Value(theta) - J.Gradient(theta).dot(delta);
  const double bound = 0.5 * J.SmoothnessConstant() * delta.squaredNorm();
  const double round_off =
      1e-12 * (1.0 + std::abs(J.Value(theta)) + std::abs(J.Value(theta_prime)));
  RC_ASSERT(std::abs(remainder) <= bound + round_off);
  // Gradient form: ‖∇J(θ') − ∇J(θ)‖ ≤ L ‖θ' − θ‖.
  RC_ASSERT((J.Gradient(theta_prime) - J.Gradient(theta)).norm() <=
            J.SmoothnessConstant() * delta.norm() + round_off);
}

RC_GTEST_PROP(SmoothObjectiveLaws, QuadraticSatisfiesA1WithSpectralNorm, ()) {
  Rng rng(*rc::gen::arbitrary<std::uint64_t>());
  CheckTwoSidedSmoothness(DrawQuadratic(rng), rng);
}

RC_GTEST_PROP(SmoothObjectiveLaws, LogisticSatisfiesA1WithItsBound, ()) {
  Rng rng(*rc::gen::arbitrary<std::uint64_t>());
  CheckTwoSidedSmoothness(DrawLogistic(rng), rng);
}

// L = max|λ| is the smallest valid constant: along the top eigenvector the remainder is exactly
// (L/2)‖Δ‖², so any L' < L violates (A1).
RC_GTEST_PROP(SmoothObjectiveLaws, QuadraticSmoothnessConstantIsSharp, ()) {
  Rng rng(*rc::gen::arbitrary<std::uint64_t>());
  const QuadraticObjective J = DrawQuadratic(rng);
  RC_PRE(J.SmoothnessConstant() > 0.0);
  const VectorXd theta = RandomNormalVector(J.dim(), 1.0, rng);
  const VectorXd delta = 1.7 * J.top_eigenvector();
  const double remainder = J.Value(theta + delta) - J.Value(theta) - J.Gradient(theta).dot(delta);
  const double bound = 0.5 * J.SmoothnessConstant() * delta.squaredNorm();
  RC_ASSERT(std::abs(std::abs(remainder) - bound) <= 1e-10 * (1.0 + bound));
  RC_ASSERT(std::abs(remainder) > 0.99 * bound);
}

RC_GTEST_PROP(SmoothObjectiveLaws, QuadraticHasRequestedSpectrumAndStationaryPoint, ()) {
  Rng rng(*rc::gen::arbitrary<std::uint64_t>());
  const auto d = *rc::gen::inRange<int>(1, 9);
  VectorXd spectrum(d);
  for (int i = 0; i < d; ++i) spectrum(i) = *rc::gen::inRange<int>(-50, 51) / 10.0;
  const QuadraticObjective J =
      QuadraticWithSpectrum(spectrum, RandomNormalVector(d, 1.0, rng), rng);
  std::sort(spectrum.data(), spectrum.data() + d);
  RC_ASSERT((J.spectrum() - spectrum).cwiseAbs().maxCoeff() <=
            1e-12 * (1.0 + J.SmoothnessConstant()));
  RC_ASSERT(J.Gradient(J.theta_star()).norm() == 0.0);
  RC_ASSERT(J.Value(J.theta_star()) == 0.0);
  // L = max_i |λ_i|.
  RC_ASSERT(std::abs(J.SmoothnessConstant() - spectrum.cwiseAbs().maxCoeff()) <=
            1e-12 * (1.0 + J.SmoothnessConstant()));
}

// Central differences: truncation O(h²·|J'''|), round-off O(ε·|J|/h); h = 1e-5 gives ~1e-10.
void CheckGradientAndHessianByFiniteDifferences(const SmoothObjective& J, const VectorXd& theta) {
  const double h = 1e-5;
  const VectorXd grad = J.Gradient(theta);
  const MatrixXd hess = J.Hessian(theta);
  const double scale = 1.0 + std::abs(J.Value(theta)) + grad.norm();
  for (Eigen::Index i = 0; i < J.dim(); ++i) {
    VectorXd plus = theta, minus = theta;
    plus(i) += h;
    minus(i) -= h;
    const double fd = (J.Value(plus) - J.Value(minus)) / (2.0 * h);  // ∂J/∂θ_i
    EXPECT_NEAR(fd, grad(i), 1e-8 * scale) << "coordinate " << i;
    const VectorXd fd_col = (J.Gradient(plus) - J.Gradient(minus)) / (2.0 * h);  // ∂∇J/∂θ_i
    EXPECT_LE((fd_col - hess.col(i)).cwiseAbs().maxCoeff(), 1e-8 * (1.0 + hess.norm()))
        << "column " << i;
  }
}

TEST(SmoothObjective, QuadraticGradientMatchesFiniteDifferences) {
  Rng rng(21);
  const VectorXd spectrum = (VectorXd(5) << -2.0, 0.0, 0.5, 3.0, 10.0).finished();
  const QuadraticObjective J =
      QuadraticWithSpectrum(spectrum, RandomNormalVector(5, 1.0, rng), rng);
  for (int trial = 0; trial < 5; ++trial)
    CheckGradientAndHessianByFiniteDifferences(J, RandomNormalVector(5, 3.0, rng));
}

TEST(SmoothObjective, LogisticGradientMatchesFiniteDifferences) {
  Rng rng(22);
  const LogisticObjective J(SyntheticLogisticData(200, 4, rng), 0.05);
  for (int trial = 0; trial < 5; ++trial)
    CheckGradientAndHessianByFiniteDifferences(J, RandomNormalVector(4, 2.0, rng));
}

// σ(0)(1 − σ(0)) = ¼, so ‖∇²J(0)‖₂ = λ_max(XᵀX)/(4n) + ℓ₂ = L: the logistic bound is attained at 0.
TEST(SmoothObjective, LogisticSmoothnessBoundIsAttainedAtOrigin) {
  Rng rng(23);
  const LogisticObjective J(SyntheticLogisticData(150, 3, rng), 0.2);
  const auto curvature = [&](const VectorXd& theta) {
    return Eigen::SelfAdjointEigenSolver<MatrixXd>(-J.Hessian(theta)).eigenvalues().maxCoeff();
  };
  EXPECT_NEAR(curvature(VectorXd::Zero(3)), J.SmoothnessConstant(), 1e-12 * J.SmoothnessConstant());
  for (int trial = 0; trial < 20; ++trial)
    EXPECT_LE(curvature(RandomNormalVector(3, 2.0, rng)), J.SmoothnessConstant() * (1.0 + 1e-12));
}

TEST(SmoothObjective, NewtonFindsTheLogisticMaximiser) {
  Rng rng(24);
  const LogisticObjective J(SyntheticLogisticData(300, 5, rng), 0.1);
  const MaximiseResult best = NewtonMaximise(J, VectorXd::Zero(5), 1e-12);
  ASSERT_TRUE(best.converged) << best.gradient_norm;
  EXPECT_LT(best.iterations, 30);
  for (int trial = 0; trial < 20; ++trial)  // concavity: the stationary point is the global max
    EXPECT_LE(J.Value(RandomNormalVector(5, 1.0, rng)), best.value);
}

// --- Gradient-noise model
// -------------------------------------------------------------------------

// Sample mean with its standard error sd/√N.
struct MeanAndError {
  double mean = 0;
  double se = 0;
};
MeanAndError Summarise(const std::vector<double>& x) {
  const double n = static_cast<double>(x.size());
  double sum = 0.0, sum_sq = 0.0;
  for (double v : x) sum += v;
  const double mean = sum / n;
  for (double v : x) sum_sq += (v - mean) * (v - mean);
  return {mean, std::sqrt(sum_sq / (n - 1.0) / n)};
}

// Monte Carlo with a fixed seed, N = 100000 draws per configuration. Every comparison allows 5
// standard errors (estimated from the same sample): a correct model fails one check with
// probability ≈ 6e-7, so the 95 checks below have a false-alarm rate < 1e-4, while the smallest
// effect tested (a 5% error in a second moment) is ≥ 15 standard errors.
TEST(GradientNoiseModel, EstimatorsHaveTheMomentsOfA2) {
  constexpr int kDraws = 100000;
  constexpr double kSe = 5.0;
  struct Config {
    double kappa, rho;
  };
  Rng rng(31);
  const VectorXd g = (VectorXd(3) << 1.0, -2.0, 0.5).finished();
  const VectorXd b = RandomBias(3, 0.7, rng);
  ASSERT_NEAR(b.norm(), 0.7, 1e-15);
  const double beta = 0.3;
  for (const Config c : {Config{0.5, 0.7}, Config{0.25, -0.4}, Config{0.9, 1.0}, Config{0.3, -1.0},
                         Config{0.6, 0.0}}) {
    GradientNoiseModel model;
    model.sigma2_noise = 2.0;
    model.kappa_var = c.kappa;
    model.rho_corr = c.rho;
    std::vector<double> xi_sq, zeta_sq, cross, d_sq;
    std::vector<std::vector<double>> g_hat(3), g_bar(3), xi_j(3), zeta_j(3);
    for (int k = 0; k < kDraws; ++k) {
      const GradientEstimates e = SampleGradientEstimates(model, g, b, rng);
      xi_sq.push_back(e.xi.squaredNorm());
      zeta_sq.push_back(e.zeta.squaredNorm());
      cross.push_back(e.xi.dot(e.zeta));
      d_sq.push_back(((1.0 - beta) * e.g_hat + beta * e.g_bar).squaredNorm());
      for (int j = 0; j < 3; ++j) {
        g_hat[j].push_back(e.g_hat(j));
        g_bar[j].push_back(e.g_bar(j));
        xi_j[j].push_back(e.xi(j));
        zeta_j[j].push_back(e.zeta(j));
      }
    }
    const double sigma2 = model.sigma2_noise;
    const auto expect_mean = [&](const std::vector<double>& x, double expected, const char* what) {
      const MeanAndError m = Summarise(x);
      EXPECT_LE(std::abs(m.mean - expected), kSe * m.se + 1e-12)
          << what << " kappa " << c.kappa << " rho " << c.rho << ": mean " << m.mean << " expected "
          << expected << " se " << m.se;
    };
    expect_mean(xi_sq, sigma2, "E|xi|^2 = sigma^2");
    expect_mean(zeta_sq, c.kappa * sigma2, "E|zeta|^2 = kappa sigma^2");
    expect_mean(cross, c.rho * std::sqrt(c.kappa) * sigma2,
                "E<xi, zeta> = rho sqrt(kappa) sigma^2");
    expect_mean(d_sq, FusedDirectionSecondMoment(model, g, b, beta), "E|d|^2 (Lemma B.2)");
    for (int j = 0; j < 3; ++j) {
      expect_mean(g_hat[j], g(j), "E g_hat = g");
      expect_mean(g_bar[j], g(j) + b(j), "E g_bar = g + b");
      // Per-coordinate Pearson correlation; its standard error is ≈ (1 − ρ²)/√N.
      const MeanAndError mx = Summarise(xi_j[j]), mz = Summarise(zeta_j[j]);
      double sxz = 0.0, sxx = 0.0, szz = 0.0;
      for (int k = 0; k < kDraws; ++k) {
        sxz += (xi_j[j][k] - mx.mean) * (zeta_j[j][k] - mz.mean);
        sxx += (xi_j[j][k] - mx.mean) * (xi_j[j][k] - mx.mean);
        szz += (zeta_j[j][k] - mz.mean) * (zeta_j[j][k] - mz.mean);
      }
      const double corr = sxz / std::sqrt(sxx * szz);
      EXPECT_LE(std::abs(corr - c.rho), kSe * (1.0 - c.rho * c.rho) / std::sqrt(kDraws) + 1e-12)
          << "Corr(xi_j, zeta_j) coordinate " << j << " kappa " << c.kappa << " rho " << c.rho;
      // Per-coordinate variances σ²/d and κσ²/d (isotropy).
      double var_xi = sxx / (kDraws - 1.0), var_zeta = szz / (kDraws - 1.0);
      // Var of a sample variance of a normal: 2s⁴/(N − 1).
      EXPECT_LE(std::abs(var_xi - sigma2 / 3.0),
                kSe * std::sqrt(2.0 / (kDraws - 1.0)) * sigma2 / 3.0);
      EXPECT_LE(std::abs(var_zeta - c.kappa * sigma2 / 3.0),
                kSe * std::sqrt(2.0 / (kDraws - 1.0)) * c.kappa * sigma2 / 3.0);
    }
  }
}

// The construction is exact, not only in distribution: ρ = ±1 gives ζ = ±√κ ξ, κ = 0 gives ζ = 0.
TEST(GradientNoiseModel, ConstructionIsExactAtTheCorners) {
  Rng rng(32);
  const VectorXd g = VectorXd::Ones(4);
  const VectorXd b = BiasWithNorm(VectorXd::Ones(4), 0.2);
  for (double rho : {-1.0, 1.0}) {
    const GradientNoiseModel model{1.5, 0.64, rho};
    const GradientEstimates e = SampleGradientEstimates(model, g, b, rng);
    EXPECT_LE((e.zeta - rho * 0.8 * e.xi).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LE((e.g_hat - g - e.xi).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LE((e.g_bar - g - b - e.zeta).cwiseAbs().maxCoeff(), 1e-15);
  }
  const GradientEstimates e0 =
      SampleGradientEstimates(GradientNoiseModel{1.0, 0.0, 0.3}, g, b, rng);
  EXPECT_EQ(e0.zeta, VectorXd::Zero(4));
  const GradientEstimates ez =
      SampleGradientEstimates(GradientNoiseModel{0.0, 0.5, 0.3}, g, b, rng);
  EXPECT_EQ(ez.g_hat, g);  // σ² = 0: the estimators are exact
}

TEST(GradientNoiseModel, SameSeedGivesSameDraws) {
  Rng a(33), b(33);
  const VectorXd g = VectorXd::Zero(3), bias = VectorXd::Zero(3);
  const GradientNoiseModel model{1.0, 0.5, 0.2};
  EXPECT_EQ(SampleGradientEstimates(model, g, bias, a).g_bar,
            SampleGradientEstimates(model, g, bias, b).g_bar);
}

TEST(GradientNoiseModel, VarianceFactorMatchesItsDefinitionAtKnownPoints) {
  EXPECT_DOUBLE_EQ(FusedVarianceFactor(0.0, 0.5, 0.3), 1.0);   // β = 0: only ĝ
  EXPECT_DOUBLE_EQ(FusedVarianceFactor(1.0, 0.5, 0.3), 0.5);   // β = 1: only ḡ, variance κσ²
  EXPECT_DOUBLE_EQ(FusedVarianceFactor(0.5, 1.0, 1.0), 1.0);   // identical noises
  EXPECT_DOUBLE_EQ(FusedVarianceFactor(0.5, 1.0, -1.0), 0.0);  // perfectly cancelling noises
}

TEST(GradientNoiseModel, ValidateNamesTheOffendingField) {
  const VectorXd g = VectorXd::Zero(2);
  Rng rng(34);
  const auto message = [&](const GradientNoiseModel& m) {
    try {
      SampleGradientEstimates(m, g, g, rng);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message({1.0, 0.5, 1.5}).find("rho_corr"), std::string::npos);
  EXPECT_NE(message({1.0, -0.5, 0.0}).find("kappa_var"), std::string::npos);
  EXPECT_NE(message({-1.0, 0.5, 0.0}).find("sigma2_noise"), std::string::npos);
  EXPECT_THROW(SampleGradientEstimates({}, g, VectorXd::Zero(3), rng), InvalidArgument);
  EXPECT_THROW(BiasWithNorm(VectorXd::Zero(2), 1.0), InvalidArgument);
  EXPECT_THROW(QuadraticObjective(MatrixXd::Identity(2, 3), VectorXd::Zero(2)), InvalidArgument);
  EXPECT_THROW(QuadraticObjective((MatrixXd(2, 2) << 1, 2, 0, 1).finished(), VectorXd::Zero(2)),
               InvalidArgument);
  LogisticData bad = SyntheticLogisticData(5, 2, rng);
  bad.y(0) = 0.0;
  EXPECT_THROW(LogisticObjective(bad, 0.1), InvalidArgument);
}

}  // namespace
}  // namespace mnemo::theory
