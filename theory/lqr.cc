#include "theory/lqr.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <string_view>

#include "core/errors.h"
#include "theory/matrix_checks.h"

namespace mnemo::theory {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;

}  // namespace

void Lqr::Validate() const {
  RequireNonEmpty(A.rows(), "A");
  const Index n = A.rows();
  RequireShape(A, n, n, "A");
  if (B.rows() != n) ThrowInvalid("B", fmt::format("has {} rows, expected n = {}", B.rows(), n));
  RequireNonEmpty(B.cols(), "B");
  RequireShape(B, n, B.cols(), "B");
  RequireShape(Q, n, n, "Q");
  RequireShape(R, B.cols(), B.cols(), "R");
  RequireShape(Sigma0, n, n, "Sigma0");
  RequireSymmetricDefinite(Q, /*strict=*/false, "Q");
  RequireSymmetricDefinite(R, /*strict=*/true, "R");
  RequireSymmetricDefinite(Sigma0, /*strict=*/false, "Sigma0");
}

double SpectralRadius(const MatrixXd& M) {
  RequireNonEmpty(M.rows(), "M");
  RequireShape(M, M.rows(), M.rows(), "M");
  return Eigen::EigenSolver<MatrixXd>(M, /*computeEigenvectors=*/false)
      .eigenvalues()
      .cwiseAbs()
      .maxCoeff();  // ρ(M) = max_i |λ_i(M)|
}

MatrixXd ClosedLoop(const Lqr& lqr, const MatrixXd& K) {
  lqr.Validate();
  RequireShape(K, lqr.m(), lqr.n(), "K");
  return lqr.A - lqr.B * K;  // A − BK
}

void RequireStabilising(const Lqr& lqr, const MatrixXd& K) {
  const double rho = SpectralRadius(ClosedLoop(lqr, K));
  if (!(rho < 1.0))
    ThrowInvalid("K", fmt::format("not stabilising: spectral radius of A - B K is {} >= 1",
                                  FormatNumber(rho)));
}

MatrixXd SolveDiscreteLyapunov(const MatrixXd& F, const MatrixXd& C) {
  RequireNonEmpty(F.rows(), "F");
  const Index n = F.rows();
  RequireShape(F, n, n, "F");
  RequireShape(C, n, n, "C");
  const double rho = SpectralRadius(F);
  if (!(rho < 1.0))
    ThrowInvalid("F", fmt::format("spectral radius {} >= 1: X = F X F^T + C has no (PSD) "
                                  "solution as a convergent series",
                                  FormatNumber(rho)));
  // vec(F X Fᵀ) = (F ⊗ F) vec X (column-major vec): M(i + n j, k + n l) = F(i, k) F(j, l).
  MatrixXd M = MatrixXd::Identity(n * n, n * n);
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < n; ++i)
      for (Index l = 0; l < n; ++l)
        for (Index k = 0; k < n; ++k) M(i + n * j, k + n * l) -= F(i, k) * F(j, l);  // I − F ⊗ F
  const Eigen::VectorXd vecC = Eigen::Map<const Eigen::VectorXd>(C.data(), n * n);
  // I − F ⊗ F is invertible iff no λ_i λ_j = 1, guaranteed by ρ(F) < 1.
  const Eigen::VectorXd vecX = M.partialPivLu().solve(vecC);  // vec X = (I − F ⊗ F)^{-1} vec C
  MatrixXd X = Eigen::Map<const MatrixXd>(vecX.data(), n, n);
  if (MaxAbs(C - C.transpose()) <= 1e-12 * std::max(1.0, MaxAbs(C)))
    X = 0.5 * (X + X.transpose()).eval();  // X is symmetric when C is; remove round-off asymmetry
  MNEMO_CHECK(X.allFinite()) << "Lyapunov solve produced a non-finite entry";
  return X;
}

MatrixXd LqrValueMatrix(const Lqr& lqr, const MatrixXd& K) {
  RequireStabilising(lqr, K);
  const MatrixXd F = lqr.A - lqr.B * K;  // A − BK
  // P_K = (A − BK)ᵀ P_K (A − BK) + Q + KᵀRK: Stein equation with F = (A − BK)ᵀ.
  return SolveDiscreteLyapunov(F.transpose(), lqr.Q + K.transpose() * lqr.R * K);
}

MatrixXd LqrStateCovariance(const Lqr& lqr, const MatrixXd& K) {
  RequireStabilising(lqr, K);
  const MatrixXd F = lqr.A - lqr.B * K;         // A − BK
  return SolveDiscreteLyapunov(F, lqr.Sigma0);  // Σ_K = Σ₀ + (A − BK) Σ_K (A − BK)ᵀ
}

double LqrCost(const Lqr& lqr, const MatrixXd& K) {
  return (LqrValueMatrix(lqr, K) * lqr.Sigma0).trace();  // C(K) = tr(P_K Σ₀)
}

MatrixXd LqrGradient(const Lqr& lqr, const MatrixXd& K) {
  const MatrixXd P = LqrValueMatrix(lqr, K);          // P_K
  const MatrixXd Sigma = LqrStateCovariance(lqr, K);  // Σ_K
  const MatrixXd E = (lqr.R + lqr.B.transpose() * P * lqr.B) * K -
                     lqr.B.transpose() * P * lqr.A;  // E_K = (R + BᵀP_KB)K − BᵀP_KA
  return 2.0 * E * Sigma;                            // ∇C(K) = 2 E_K Σ_K
}

MatrixXd RiccatiResidual(const Lqr& lqr, const MatrixXd& P) {
  lqr.Validate();
  RequireShape(P, lqr.n(), lqr.n(), "P");
  const MatrixXd& A = lqr.A;
  const MatrixXd& B = lqr.B;
  const MatrixXd G = lqr.R + B.transpose() * P * B;  // R + BᵀPB ≻ 0 for P ⪰ 0
  const MatrixXd BtPA = B.transpose() * P * A;       // BᵀPA
  // Ric(P) = Q + AᵀPA − AᵀPB (R + BᵀPB)^{-1} BᵀPA − P.
  return lqr.Q + A.transpose() * P * A - BtPA.transpose() * G.ldlt().solve(BtPA) - P;
}

void RiccatiOptions::Validate() const {
  RequirePositive(tol, "tol");
  if (max_iterations < 1)
    ThrowInvalid("max_iterations", fmt::format("must be >= 1 (got {})", max_iterations));
}

RiccatiResult SolveRiccati(const Lqr& lqr, const RiccatiOptions& options) {
  lqr.Validate();
  options.Validate();
  RiccatiResult result;
  MatrixXd P = lqr.Q;  // P_0 = Q
  bool tolerance_met = false;
  for (int k = 0; k < options.max_iterations; ++k) {
    const MatrixXd P_next = P + RiccatiResidual(lqr, P);  // P_{k+1} = Riccati map of P_k
    const double step = MaxAbs(P_next - P);
    P = 0.5 * (P_next + P_next.transpose());  // keep P exactly symmetric
    result.iterations = k + 1;
    if (!P.allFinite()) break;  // diverged (not stabilisable): reported, not thrown
    if (step <= options.tol * (1.0 + MaxAbs(P))) {
      tolerance_met = true;
      break;
    }
  }
  result.P = P;
  if (!P.allFinite()) return result;                         // converged stays false
  const MatrixXd G = lqr.R + lqr.B.transpose() * P * lqr.B;  // R + BᵀPB
  result.K = G.ldlt().solve(lqr.B.transpose() * P * lqr.A);  // K* = (R + BᵀPB)^{-1}BᵀPA
  result.residual = MaxAbs(RiccatiResidual(lqr, P)) / (1.0 + MaxAbs(P));  // ‖Ric(P)‖ relative
  result.spectral_radius = SpectralRadius(lqr.A - lqr.B * result.K);      // ρ(A − BK*)
  result.converged = tolerance_met && result.spectral_radius < 1.0;
  if (result.spectral_radius < 1.0) result.cost = (P * lqr.Sigma0).trace();  // C(K*) = tr(PΣ₀)
  return result;
}

void ScalarLqr::Validate() const {
  RequireFinite(a, "a");
  RequireFinite(b, "b");
  if (b == 0.0) ThrowInvalid("b", "must be non-zero (got 0)");
  RequireNonNegative(q, "q");
  RequirePositive(r, "r");
  RequireNonNegative(sigma0, "sigma0");
}

Lqr ScalarLqr::AsMatrix() const {
  Validate();
  Lqr lqr;
  lqr.A = MatrixXd::Constant(1, 1, a);
  lqr.B = MatrixXd::Constant(1, 1, b);
  lqr.Q = MatrixXd::Constant(1, 1, q);
  lqr.R = MatrixXd::Constant(1, 1, r);
  lqr.Sigma0 = MatrixXd::Constant(1, 1, sigma0);
  return lqr;
}

namespace {
// ā = a − b k, with the stability precondition |ā| < 1.
double StableClosedLoop(const ScalarLqr& lqr, double k) {
  lqr.Validate();
  RequireFinite(k, "k");
  const double a_cl = lqr.a - lqr.b * k;  // ā = a − b k
  if (!(std::abs(a_cl) < 1.0))
    ThrowInvalid("k",
                 fmt::format("not stabilising: |a - b k| = {} >= 1", FormatNumber(std::abs(a_cl))));
  return a_cl;
}
}  // namespace

double ScalarLqrCost(const ScalarLqr& lqr, double k) {
  const double a_cl = StableClosedLoop(lqr, k);
  return lqr.sigma0 * (lqr.q + lqr.r * k * k) / (1.0 - a_cl * a_cl);  // C = σ₀(q + rk²)/(1 − ā²)
}

double ScalarLqrGradient(const ScalarLqr& lqr, double k) {
  const double a_cl = StableClosedLoop(lqr, k);
  const double d = 1.0 - a_cl * a_cl;  // 1 − ā²; d/dk (1 − ā²) = 2 b ā
  // C'(k) = σ₀ [2rk (1 − ā²) − (q + rk²) · 2bā] / (1 − ā²)²  (quotient rule).
  return 2.0 * lqr.sigma0 * (lqr.r * k * d - lqr.b * a_cl * (lqr.q + lqr.r * k * k)) / (d * d);
}

double ScalarRiccatiP(const ScalarLqr& lqr) {
  lqr.Validate();
  const double b2 = lqr.b * lqr.b;
  const double beta = lqr.r - lqr.q * b2 - lqr.a * lqr.a * lqr.r;  // linear coefficient
  // Positive root of b²p² + βp − qr = 0 (product of roots −qr/b² ≤ 0, so one root is ≥ 0).
  const double disc = std::sqrt(beta * beta + 4.0 * b2 * lqr.q * lqr.r);
  // Cancellation-free form: if β > 0 use p = 2qr / (β + √disc), else (−β + √disc)/(2b²).
  return beta > 0.0 ? 2.0 * lqr.q * lqr.r / (beta + disc) : (-beta + disc) / (2.0 * b2);
}

double ScalarOptimalGain(const ScalarLqr& lqr) {
  const double p = ScalarRiccatiP(lqr);
  return lqr.a * lqr.b * p / (lqr.r + lqr.b * lqr.b * p);  // k* = a b p* / (r + b² p*)
}

}  // namespace mnemo::theory
