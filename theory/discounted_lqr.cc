#include "theory/discounted_lqr.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string_view>

#include "core/errors.h"
#include "theory/lqr.h"
#include "theory/matrix_checks.h"

namespace mnemo::theory {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// G = [[A − BK, Bc], [0, 1]]: the closed loop on z = (x, 1).
MatrixXd AugmentedClosedLoop(const DiscountedLqr& lqr, const AffinePolicy& policy) {
  const Index n = lqr.n();
  MatrixXd G = MatrixXd::Zero(n + 1, n + 1);
  G.topLeftCorner(n, n) = lqr.A - lqr.B * policy.K;
  G.topRightCorner(n, 1) = lqr.B * policy.c;
  G(n, n) = 1.0;
  return G;
}

// Z₀ = E z₀ z₀ᵀ.
MatrixXd InitialSecondMoment(const DiscountedLqr& lqr) {
  const Index n = lqr.n();
  MatrixXd Z0(n + 1, n + 1);
  Z0.topLeftCorner(n, n) = lqr.x0_cov + lqr.x0_mean * lqr.x0_mean.transpose();
  Z0.topRightCorner(n, 1) = lqr.x0_mean;
  Z0.bottomLeftCorner(1, n) = lqr.x0_mean.transpose();
  Z0(n, n) = 1.0;
  return Z0;
}

}  // namespace

void DiscountedLqr::Validate() const {
  RequireNonEmpty(A.rows(), "A");
  const Index n = A.rows();
  RequireShape(A, n, n, "A");
  if (B.rows() != n) ThrowInvalid("B", fmt::format("has {} rows, expected n = {}", B.rows(), n));
  RequireNonEmpty(B.cols(), "B");
  RequireShape(B, n, B.cols(), "B");
  RequireShape(Q, n, n, "Q");
  RequireShape(R, B.cols(), B.cols(), "R");
  RequireShape(x0_mean, n, 1, "x0_mean");
  RequireShape(x0_cov, n, n, "x0_cov");
  RequireSymmetricDefinite(Q, /*strict=*/false, "Q");
  RequireSymmetricDefinite(R, /*strict=*/true, "R");
  RequireSymmetricDefinite(x0_cov, /*strict=*/false, "x0_cov");
  if (!std::isfinite(gamma) || !(gamma > 0.0) || !(gamma < 1.0))
    ThrowInvalid("gamma", fmt::format("must be in (0, 1) (got {})", FormatNumber(gamma)));
}

void RequireDiscountedStable(const DiscountedLqr& lqr, const AffinePolicy& policy) {
  lqr.Validate();
  RequireShape(policy.K, lqr.m(), lqr.n(), "K");
  RequireShape(policy.c, lqr.m(), 1, "c");
  const double rho = SpectralRadius(lqr.A - lqr.B * policy.K);
  if (!(std::sqrt(lqr.gamma) * rho < 1.0))
    ThrowInvalid("K", fmt::format("sqrt(gamma) * spectral radius of A - B K is {} >= 1",
                                  FormatNumber(std::sqrt(lqr.gamma) * rho)));
}

double DiscountedReturn(const DiscountedLqr& lqr, const AffinePolicy& policy) {
  RequireDiscountedStable(lqr, policy);
  const Index n = lqr.n();
  const MatrixXd G = AugmentedClosedLoop(lqr, policy);
  MatrixXd L(lqr.m(), n + 1);  // u = L z
  L << -policy.K, policy.c;
  MatrixXd Cz = L.transpose() * lqr.R * L;  // C_z = diag(Q, 0) + Lᵀ R L
  Cz.topLeftCorner(n, n) += lqr.Q;
  // P_z = C_z + (√γ G)ᵀ P_z (√γ G): X = F X Fᵀ + C with F = √γ Gᵀ.
  const MatrixXd Pz = SolveDiscreteLyapunov(std::sqrt(lqr.gamma) * G.transpose(), Cz);
  return -(Pz * InitialSecondMoment(lqr)).trace();  // J = −tr(P_z Z₀)
}

Visitation DiscountedVisitation(const DiscountedLqr& lqr, const AffinePolicy& policy) {
  RequireDiscountedStable(lqr, policy);
  const Index n = lqr.n();
  const MatrixXd G = AugmentedClosedLoop(lqr, policy);
  // S = (1 − γ) Z₀ + (√γ G) S (√γ G)ᵀ.
  const MatrixXd S =
      SolveDiscreteLyapunov(std::sqrt(lqr.gamma) * G, (1.0 - lqr.gamma) * InitialSecondMoment(lqr));
  return {S.topRightCorner(n, 1), S.topLeftCorner(n, n)};
}

LinearPolicyCritic CriticOfLinearPolicy(const DiscountedLqr& lqr, const MatrixXd& K) {
  RequireDiscountedStable(lqr, {K, VectorXd::Zero(lqr.m())});
  const MatrixXd F = lqr.A - lqr.B * K;
  LinearPolicyCritic critic;
  // P = Q + KᵀRK + γ Fᵀ P F.
  critic.P = SolveDiscreteLyapunov(std::sqrt(lqr.gamma) * F.transpose(),
                                   lqr.Q + K.transpose() * lqr.R * K);
  critic.H = lqr.R + lqr.gamma * lqr.B.transpose() * critic.P * lqr.B;  // H = R + γ BᵀPB
  critic.H = 0.5 * (critic.H + critic.H.transpose()).eval();
  critic.E = critic.H * K - lqr.gamma * lqr.B.transpose() * critic.P * lqr.A;  // E = HK − γBᵀPA
  critic.l_q = 2.0 * Eigen::SelfAdjointEigenSolver<MatrixXd>(critic.H, Eigen::EigenvaluesOnly)
                         .eigenvalues()
                         .maxCoeff();  // L_Q = 2 λ_max(H)
  return critic;
}

double LinearPolicyQ(const DiscountedLqr& lqr,
                     const LinearPolicyCritic& critic,
                     const VectorXd& x,
                     const VectorXd& u) {
  const VectorXd next = lqr.A * x + lqr.B * u;
  // Q^π(x, u) = −[xᵀQx + uᵀRu + γ x'ᵀ P x'],  x' = Ax + Bu.
  return -(x.dot(lqr.Q * x) + u.dot(lqr.R * u) + lqr.gamma * next.dot(critic.P * next));
}

}  // namespace mnemo::theory
