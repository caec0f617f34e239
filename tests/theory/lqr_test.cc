// Defining properties of the LQR fixture: Lyapunov and Riccati equations hold on substitution,
// K* minimises C, the closed-form gradient matches finite differences and vanishes at K*.
#include "theory/lqr.h"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "core/errors.h"
#include "core/rng.h"

namespace mnemo::theory {
namespace {

// Fixed RapidCheck seed unless RC_PARAMS is already set (deep mode locally).
const bool kLqrRcSeeded = [] { return setenv("RC_PARAMS", "seed=5202", /*overwrite=*/0) == 0; }();

using Eigen::MatrixXd;

MatrixXd LqrRandomMatrix(Eigen::Index rows, Eigen::Index cols, Rng& rng) {
  MatrixXd m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = rng.Normal();
  return m;
}

// MᵀM + floor·I: symmetric positive definite.
MatrixXd RandomSpd(Eigen::Index n, double floor, Rng& rng) {
  const MatrixXd M = LqrRandomMatrix(n, n, rng);
  return M.transpose() * M + floor * MatrixXd::Identity(n, n);
}

// A random LQR: A = 1.2 G/√n (often open-loop unstable), B Gaussian (controllable a.s.),
// Q, R, Σ₀ ≻ 0 (so (A, Q^{1/2}) is observable).
Lqr RandomLqr(Eigen::Index n, Eigen::Index m, Rng& rng) {
  Lqr lqr;
  lqr.A = 1.2 / std::sqrt(static_cast<double>(n)) * LqrRandomMatrix(n, n, rng);
  lqr.B = LqrRandomMatrix(n, m, rng);
  lqr.Q = RandomSpd(n, 0.1, rng);
  lqr.R = RandomSpd(m, 0.1, rng);
  lqr.Sigma0 = RandomSpd(n, 0.1, rng);
  return lqr;
}

struct LqrInstance {
  Lqr lqr;
  Rng rng;
};

LqrInstance LqrDrawInstance() {
  const auto n = *rc::gen::inRange<int>(1, 6);
  const auto m = *rc::gen::inRange<int>(1, 4);
  Rng rng(*rc::gen::arbitrary<std::uint64_t>());
  Lqr lqr = RandomLqr(n, m, rng);
  return {std::move(lqr), rng};
}

double MaxAbs(const MatrixXd& M) {
  return M.cwiseAbs().maxCoeff();
}

// The 2-norm condition number of the vectorised Lyapunov operator I − F ⊗ F. Solving X = FXFᵀ + C
// loses up to log10 of it in digits; nearly uncontrollable random systems (huge K*, highly
// non-normal A − BK*) reach 1e8 and more, where no double-precision solver can meet the
// tolerances below. The properties are stated on the well-conditioned instances.
double LyapunovCondition(const MatrixXd& F) {
  const Eigen::Index n = F.rows();
  MatrixXd M = MatrixXd::Identity(n * n, n * n);
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index l = 0; l < n; ++l)
        for (Eigen::Index k = 0; k < n; ++k) M(i + n * j, k + n * l) -= F(i, k) * F(j, l);
  const Eigen::JacobiSVD<MatrixXd> svd(M);
  return svd.singularValues()(0) / svd.singularValues()(n * n - 1);
}
constexpr double kMaxCondition = 1e3;

bool WellConditioned(const Lqr& lqr, const MatrixXd& K) {
  const MatrixXd F = lqr.A - lqr.B * K;
  return SpectralRadius(F) < 0.9 && LyapunovCondition(F) < kMaxCondition;
}

// K* + s Δ for a random direction Δ (unit max-entry), with s halved until A − BK is well inside
// the stable set (ρ < 0.9) and well-conditioned.
MatrixXd StabilisingPerturbation(const Lqr& lqr, const MatrixXd& K, double s, Rng& rng) {
  MatrixXd delta = LqrRandomMatrix(K.rows(), K.cols(), rng);
  delta /= MaxAbs(delta);
  for (int i = 0; i < 60; ++i, s *= 0.5) {
    const MatrixXd candidate = K + s * delta;
    if (WellConditioned(lqr, candidate)) return candidate;
  }
  return K;
}

RC_GTEST_PROP(LqrLaws, RiccatiSolutionHasZeroResidual, ()) {
  auto [lqr, rng] = LqrDrawInstance();
  const RiccatiResult sol = SolveRiccati(lqr);
  // About 1 random instance in 3000 is nearly uncontrollable (a controllability singular value
  // ~1e-3): the iteration then stalls (reported as converged = false, see
  // RiccatiReportsNonStabilisingFixedPoint) or ends with cond(I − F ⊗ F) ~ 1e10+.
  RC_PRE(sol.converged && WellConditioned(lqr, sol.K));
  RC_ASSERT(sol.residual <= 1e-10);
  RC_ASSERT(sol.spectral_radius < 1.0);
  // P = P_{K*}: the Riccati solution is the value matrix of its own greedy gain.
  const MatrixXd P_K = LqrValueMatrix(lqr, sol.K);
  RC_ASSERT(MaxAbs(P_K - sol.P) <= 1e-8 * (1.0 + MaxAbs(sol.P)));
  RC_ASSERT(std::abs(LqrCost(lqr, sol.K) - sol.cost) <= 1e-8 * (1.0 + sol.cost));
}

RC_GTEST_PROP(LqrLaws, OptimalGainMinimisesCostAmongPerturbedStabilisingGains, ()) {
  auto [lqr, rng] = LqrDrawInstance();
  const RiccatiResult sol = SolveRiccati(lqr);
  RC_PRE(sol.converged && WellConditioned(lqr, sol.K));
  const double scale = *rc::gen::inRange<int>(1, 100) / 100.0;  // perturbation size ∈ (0, 1)
  const MatrixXd K = StabilisingPerturbation(lqr, sol.K, scale, rng);
  // C(K) − C(K*) = tr(Σ_K (K − K*)ᵀ(R + BᵀP*B)(K − K*)) ≥ 0 (Fazel et al. 2018, Lemma 12).
  const MatrixXd D = K - sol.K;
  const MatrixXd G = lqr.R + lqr.B.transpose() * sol.P * lqr.B;
  const double predicted_gap = (LqrStateCovariance(lqr, K) * D.transpose() * G * D).trace();
  const double gap = LqrCost(lqr, K) - sol.cost;
  RC_ASSERT(gap >= -1e-9 * (1.0 + sol.cost));
  RC_ASSERT(std::abs(gap - predicted_gap) <= 1e-7 * (1.0 + sol.cost));
}

RC_GTEST_PROP(LqrLaws, GradientMatchesCentralFiniteDifferences, ()) {
  auto [lqr, rng] = LqrDrawInstance();
  const RiccatiResult sol = SolveRiccati(lqr);
  RC_PRE(sol.converged && WellConditioned(lqr, sol.K));
  const MatrixXd K = StabilisingPerturbation(lqr, sol.K, 0.5, rng);
  const MatrixXd grad = LqrGradient(lqr, K);
  // Central differences: error O(h² C''') + O(ε_mach C / h); h = 1e-5 balances both at ~1e-8·C.
  const double h = 1e-5;
  const double cost = LqrCost(lqr, K);
  for (Eigen::Index i = 0; i < K.rows(); ++i)
    for (Eigen::Index j = 0; j < K.cols(); ++j) {
      MatrixXd Kp = K, Km = K;
      Kp(i, j) += h;
      Km(i, j) -= h;
      const double fd = (LqrCost(lqr, Kp) - LqrCost(lqr, Km)) / (2.0 * h);
      RC_ASSERT(std::abs(fd - grad(i, j)) <= 1e-5 * (1.0 + std::abs(grad(i, j)) + cost));
    }
}

RC_GTEST_PROP(LqrLaws, GradientVanishesAtOptimalGain, ()) {
  auto [lqr, rng] = LqrDrawInstance();
  const RiccatiResult sol = SolveRiccati(lqr);
  RC_PRE(sol.converged && WellConditioned(lqr, sol.K));
  const MatrixXd grad = LqrGradient(lqr, sol.K);
  // ‖∇C(K*)‖ is round-off: E_{K*} = 0 up to the Riccati tolerance, times ‖Σ_{K*}‖.
  const double scale = 1.0 + MaxAbs(LqrStateCovariance(lqr, sol.K)) * (1.0 + MaxAbs(sol.P));
  RC_ASSERT(MaxAbs(grad) <= 1e-9 * scale);
  // ...and is not small elsewhere: a perturbed gain has a non-zero gradient.
  const MatrixXd K = StabilisingPerturbation(lqr, sol.K, 0.3, rng);
  RC_PRE(MaxAbs(K - sol.K) > 1e-3);
  RC_ASSERT(MaxAbs(LqrGradient(lqr, K)) > 1e3 * MaxAbs(grad));
}

RC_GTEST_PROP(LqrLaws, ValueAndCovarianceFormsOfCostAgree, ()) {
  auto [lqr, rng] = LqrDrawInstance();
  const RiccatiResult sol = SolveRiccati(lqr);
  RC_PRE(sol.converged && WellConditioned(lqr, sol.K));
  const MatrixXd K = StabilisingPerturbation(lqr, sol.K, 0.5, rng);
  const MatrixXd Sigma = LqrStateCovariance(lqr, K);
  const MatrixXd F = lqr.A - lqr.B * K;
  // Σ_K satisfies its Lyapunov equation on substitution, and is symmetric ⪰ Σ₀.
  RC_ASSERT(MaxAbs(Sigma - (lqr.Sigma0 + F * Sigma * F.transpose())) <=
            1e-9 * (1.0 + MaxAbs(Sigma)));
  const double lambda_min =
      Eigen::SelfAdjointEigenSolver<MatrixXd>(Sigma - lqr.Sigma0).eigenvalues().minCoeff();
  RC_ASSERT(lambda_min >= -1e-9 * (1.0 + MaxAbs(Sigma)));
  // tr(P_K Σ₀) = tr((Q + KᵀRK) Σ_K).
  const double by_covariance = ((lqr.Q + K.transpose() * lqr.R * K) * Sigma).trace();
  RC_ASSERT(std::abs(LqrCost(lqr, K) - by_covariance) <= 1e-9 * (1.0 + by_covariance));
}

// The total cost of a noise-free rollout from x₀ equals x₀ᵀ P_K x₀ (the meaning of P_K).
TEST(Lqr, ValueMatrixIsTotalCostOfRollout) {
  Rng rng(3);
  const Lqr lqr = RandomLqr(3, 2, rng);
  const RiccatiResult sol = SolveRiccati(lqr);
  ASSERT_TRUE(sol.converged);
  const MatrixXd K = sol.K;
  Eigen::VectorXd x = LqrRandomMatrix(3, 1, rng);
  const double predicted = x.dot(LqrValueMatrix(lqr, K) * x);
  double total = 0.0;
  for (int t = 0; t < 5000; ++t) {
    const Eigen::VectorXd u = -K * x;
    total += x.dot(lqr.Q * x) + u.dot(lqr.R * u);  // c_t = xᵀQx + uᵀRu
    x = lqr.A * x + lqr.B * u;
  }
  ASSERT_LT(x.norm(), 1e-12);  // the tail is negligible
  EXPECT_NEAR(total, predicted, 1e-10 * predicted);
}

TEST(Lqr, UnstableGainIsRejectedWithClearError) {
  Lqr lqr;
  lqr.A = (MatrixXd(2, 2) << 1.1, 0.0, 0.0, 0.5).finished();  // open-loop unstable
  lqr.B = MatrixXd::Identity(2, 2);
  lqr.Q = MatrixXd::Identity(2, 2);
  lqr.R = MatrixXd::Identity(2, 2);
  lqr.Sigma0 = MatrixXd::Identity(2, 2);
  const MatrixXd K = MatrixXd::Zero(2, 2);  // ρ(A − BK) = 1.1
  EXPECT_THROW(LqrCost(lqr, K), InvalidArgument);
  EXPECT_THROW(LqrGradient(lqr, K), InvalidArgument);
  try {
    LqrValueMatrix(lqr, K);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("K:"), std::string::npos) << what;
    EXPECT_NE(what.find("spectral radius"), std::string::npos) << what;
    EXPECT_NE(what.find("1.1"), std::string::npos) << what;
  }
  // A marginally stable K (ρ = 1 exactly) is rejected too.
  const MatrixXd K_marginal = (MatrixXd(2, 2) << 0.1, 0.0, 0.0, 0.0).finished();
  EXPECT_THROW(LqrCost(lqr, K_marginal), InvalidArgument);
  // Same for the scalar closed form.
  EXPECT_THROW(ScalarLqrCost(ScalarLqr{1.1, 1.0, 1.0, 1.0, 1.0}, 0.0), InvalidArgument);
}

TEST(Lqr, ValidateRejectsMalformedProblems) {
  Rng rng(4);
  const Lqr good = RandomLqr(2, 1, rng);
  Lqr bad = good;
  bad.R(0, 0) = 0.0;  // R must be ≻ 0
  EXPECT_THROW(bad.Validate(), InvalidArgument);
  bad = good;
  bad.Q(0, 1) += 1.0;  // asymmetric
  EXPECT_THROW(bad.Validate(), InvalidArgument);
  bad = good;
  bad.B.resize(3, 1);
  EXPECT_THROW(bad.Validate(), InvalidArgument);
  EXPECT_THROW(LqrCost(good, MatrixXd::Zero(2, 2)), InvalidArgument);  // K must be m × n
}

TEST(Lqr, LyapunovSolutionSatisfiesEquationForNonSymmetricRightHandSide) {
  Rng rng(5);
  MatrixXd F = LqrRandomMatrix(4, 4, rng);
  F *= 0.9 / SpectralRadius(F);
  const MatrixXd C = LqrRandomMatrix(4, 4, rng);
  const MatrixXd X = SolveDiscreteLyapunov(F, C);
  EXPECT_LE(MaxAbs(X - F * X * F.transpose() - C), 1e-11 * (1.0 + MaxAbs(X)));
  EXPECT_THROW(SolveDiscreteLyapunov(F / 0.9 * 1.01, C), InvalidArgument);
}

TEST(Lqr, ScalarClosedFormsMatchMatrixCode) {
  for (const ScalarLqr& s :
       {ScalarLqr{1.2, 0.7, 2.0, 0.5, 1.5}, ScalarLqr{0.5, -2.0, 1.0, 3.0, 1.0},
        ScalarLqr{-1.5, 1.0, 0.1, 1.0, 2.0}}) {
    const Lqr lqr = s.AsMatrix();
    const RiccatiResult sol = SolveRiccati(lqr);
    ASSERT_TRUE(sol.converged);
    const double p = ScalarRiccatiP(s);
    const double k = ScalarOptimalGain(s);
    EXPECT_NEAR(p, sol.P(0, 0), 1e-9 * (1.0 + p));
    EXPECT_NEAR(k, sol.K(0, 0), 1e-9 * (1.0 + std::abs(k)));
    // p* solves the scalar DARE on substitution.
    const double dare =
        s.q + s.a * s.a * p - s.a * s.a * s.b * s.b * p * p / (s.r + s.b * s.b * p) - p;
    EXPECT_NEAR(dare, 0.0, 1e-12 * (1.0 + p));
    EXPECT_NEAR(ScalarLqrGradient(s, k), 0.0, 1e-9 * (1.0 + p));  // C'(k*) = 0
    for (double dk : {-0.05, 0.03}) {
      const double k1 = k + dk;
      MatrixXd K1(1, 1);
      K1(0, 0) = k1;
      EXPECT_NEAR(ScalarLqrCost(s, k1), LqrCost(lqr, K1), 1e-11 * LqrCost(lqr, K1));
      EXPECT_NEAR(ScalarLqrGradient(s, k1), LqrGradient(lqr, K1)(0, 0),
                  1e-10 * (1.0 + std::abs(ScalarLqrGradient(s, k1))));
      EXPECT_GT(ScalarLqrCost(s, k1), ScalarLqrCost(s, k));
    }
  }
}

// Q = 0 with an unstable A: P_0 = Q = 0 is a fixed point of the Riccati map but gives K = 0, which
// does not stabilise. The solver reports this instead of returning a wrong "optimum".
TEST(Lqr, RiccatiReportsNonStabilisingFixedPoint) {
  const ScalarLqr s{2.0, 1.0, 0.0, 1.0, 1.0};
  const RiccatiResult sol = SolveRiccati(s.AsMatrix());
  EXPECT_FALSE(sol.converged);
  EXPECT_GE(sol.spectral_radius, 1.0);
  // The stabilising root of the scalar DARE is p* = r(a² − 1)/b² = 3, k* = a b p*/(r + b² p*).
  EXPECT_NEAR(ScalarRiccatiP(s), 3.0, 1e-12);
  EXPECT_NEAR(ScalarOptimalGain(s), 1.5, 1e-12);
}

}  // namespace
}  // namespace mnemo::theory
