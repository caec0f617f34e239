// Claim B.4 (Lemma B.4): properties of the corrected statement (performance-difference form) and
// of the one reading in which the paper's bound holds (the frozen surrogate), on random
// discounted LQRs near the boundary: ρ(A − BK) up to 0.999, γ up to 0.999, v the top eigenvector
// of the action Hessian (where the Taylor bound is tight) or any unit vector, λ over four decades.
// The witness that the lemma as written fails is in tests/theory/claim_b4_test.cc.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <vector>

#include "properties/generators.h"
#include "theory/discounted_lqr.h"
#include "theory/lqr.h"

namespace mnemo::theory {
namespace {

const bool kB4PdlRcSeeded = [] { return setenv("RC_PARAMS", "seed=4404", /*overwrite=*/0) == 0; }();

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using properties::DoubleInRange;
using properties::DoubleVector;
using properties::IntInRange;

MatrixXd B4PdlFromVector(const std::vector<double>& x, Index rows, Index cols) {
  MatrixXd m(rows, cols);
  for (Index j = 0; j < cols; ++j)
    for (Index i = 0; i < rows; ++i) m(i, j) = x[static_cast<std::size_t>(i + rows * j)];
  return m;
}

struct Case {
  DiscountedLqr lqr;
  MatrixXd K;
  VectorXd v;
  double lambda;
};

// Draws a case; logs it at full precision so that a shrunk counterexample can be replayed.
Case B4PdlDrawCase() {
  const int n = *IntInRange(1, 3);
  const int m = *IntInRange(1, 2);
  const MatrixXd A = B4PdlFromVector(*DoubleVector(n * n, -1.0, 1.0), n, n);
  const MatrixXd B = B4PdlFromVector(*DoubleVector(n * m, -1.0, 1.0), n, m);
  const MatrixXd K = B4PdlFromVector(*DoubleVector(m * n, -1.0, 1.0), m, n);
  const MatrixXd Mq = B4PdlFromVector(*DoubleVector(n * n, -1.0, 1.0), n, n);
  const MatrixXd Mr = B4PdlFromVector(*DoubleVector(m * m, -1.0, 1.0), m, m);
  const std::vector<double> mu = *DoubleVector(n, -2.0, 2.0);
  const bool deterministic_start = *rc::gen::arbitrary<bool>();
  const MatrixXd Ms = B4PdlFromVector(*DoubleVector(n * n, -1.0, 1.0), n, n);
  const double target = *DoubleInRange(0.05, 0.999);  // ρ(A − BK)
  const double gamma = *DoubleInRange(0.5, 0.999);
  const bool top = *rc::gen::arbitrary<bool>();
  const std::vector<double> dir = *DoubleVector(m, -1.0, 1.0);
  const double log_lambda = *DoubleInRange(-4.0, 0.0);

  Case c;
  const double rho = SpectralRadius(A - B * K);
  RC_PRE(rho > 1e-3);
  c.lqr.A = A * (target / rho);  // A and K scaled together: ρ(A − BK) = target
  c.K = K * (target / rho);
  c.lqr.B = B;
  c.lqr.Q = Mq.transpose() * Mq + 0.01 * MatrixXd::Identity(n, n);
  c.lqr.R = Mr.transpose() * Mr + 0.01 * MatrixXd::Identity(m, m);
  c.lqr.gamma = gamma;
  c.lqr.x0_mean = Eigen::Map<const VectorXd>(mu.data(), n);
  c.lqr.x0_cov = deterministic_start ? MatrixXd::Zero(n, n) : MatrixXd(Ms * Ms.transpose());
  if (top) {
    const LinearPolicyCritic critic = CriticOfLinearPolicy(c.lqr, c.K);
    c.v = Eigen::SelfAdjointEigenSolver<MatrixXd>(critic.H).eigenvectors().col(m - 1);
  } else {
    c.v = Eigen::Map<const VectorXd>(dir.data(), m);
    RC_PRE(c.v.norm() > 1e-3);
    c.v.normalize();
  }
  c.lambda = std::pow(10.0, log_lambda);
  RC_LOG() << std::setprecision(17) << "A=\n"
           << c.lqr.A << "\nB=\n"
           << c.lqr.B << "\nQ=\n"
           << c.lqr.Q << "\nR=\n"
           << c.lqr.R << "\nK=\n"
           << c.K << "\ngamma=" << gamma << "\nmu0=" << c.lqr.x0_mean.transpose() << "\nSigma0=\n"
           << c.lqr.x0_cov << "\nv=" << c.v.transpose() << "\nlambda=" << c.lambda << "\n";
  return c;
}

// The sides of the corrected statement on one case.
struct Pdl {
  double delta_j;    // J(π + λv) − J(π)
  double middle;     // (1/(1−γ)) E_{d^{π+δ}}[Q^π(s, π+δ) − Q^π(s, π)]
  double bound;      // (1/(1−γ)) (λ E_{d^{π+δ}}⟨∇_aQ^π, v⟩ − (L_Q/2) λ² |v|²)
  double align_new;  // E_{d^{π+δ}}⟨∇_aQ^π(s, π(s)), v⟩
  double l_q;
  double scale;  // 1 + |J(π)| + |J(π + δ)|
};

Pdl B4PdlEvaluate(const Case& c) {
  const Index m = c.lqr.m();
  const AffinePolicy pi{c.K, VectorXd::Zero(m)}, pert{c.K, c.lambda * c.v};
  const LinearPolicyCritic critic = CriticOfLinearPolicy(c.lqr, c.K);
  const Visitation d_new = DiscountedVisitation(c.lqr, pert);
  const double j0 = DiscountedReturn(c.lqr, pi), j1 = DiscountedReturn(c.lqr, pert);
  const double g = c.lqr.gamma, lam = c.lambda;
  Pdl p;
  p.delta_j = j1 - j0;
  p.align_new = 2.0 * c.v.dot(critic.E * d_new.mean);  // ∇_aQ^π(x, π(x)) = 2 E x
  // Q^π(x, π(x) + λv) − Q^π(x, π(x)) = 2λ vᵀE x − λ² vᵀHv (exact: quadratic in the action).
  p.middle = (lam * p.align_new - lam * lam * c.v.dot(critic.H * c.v)) / (1.0 - g);
  p.bound = (lam * p.align_new - 0.5 * critic.l_q * lam * lam * c.v.squaredNorm()) / (1.0 - g);
  p.l_q = critic.l_q;
  p.scale = 1.0 + std::abs(j0) + std::abs(j1);
  RC_LOG() << std::setprecision(17) << "dJ=" << p.delta_j << " middle=" << p.middle
           << " bound=" << p.bound << "\n";
  return p;
}

// J(π') − J(π) = (1/(1−γ)) E_{d^{π'}}[Q^π(s, π'(s)) − Q^π(s, π(s))]: the identity the proof of
// Lemma B.4 replaces by an average under d^π. Two independent exact evaluations must agree.
RC_GTEST_PROP(B4Pdl, PerformanceDifferenceIdentityHolds, ()) {
  const Case c = B4PdlDrawCase();
  const Pdl p = B4PdlEvaluate(c);
  RC_ASSERT(std::abs(p.delta_j - p.middle) <= 1e-9 * p.scale);
}

// The corrected lower bound: J(π+δ) − J(π) ≥ (1/(1−γ)) E_{d^{π+δ}}[λ⟨∇_aQ^π, v⟩ − (L_Q/2)λ²|v|²].
RC_GTEST_PROP(B4Pdl, CorrectedLowerBoundHolds, ()) {
  const Case c = B4PdlDrawCase();
  const Pdl p = B4PdlEvaluate(c);
  RC_ASSERT(p.delta_j >= p.bound - 1e-9 * p.scale);
}

// The corrected sufficient condition: λ ≤ (2/L_Q) E_{d^{π+δ}}⟨∇_aQ^π, v⟩ (alignment under the NEW
// visitation) implies J(π + δ) ≥ J(π). λ is put at s times that bound: E_{d^{π+λv}}⟨∇Q, v⟩ =
// a + λ c is affine in λ (the visitation mean shifts by λγ(I − γF)^{-1}Bv), so λ = 2sa/(L_Q − 2sc).
RC_GTEST_PROP(B4Pdl, CorrectedSufficientConditionGivesImprovement, ()) {
  Case c = B4PdlDrawCase();
  const double s = *DoubleInRange(0.5, 1.0);
  const Pdl at_zero = [&] {
    Case z = c;
    z.lambda = 0.0;
    return B4PdlEvaluate(z);
  }();
  const Pdl at_one = [&] {
    Case o = c;
    o.lambda = 1.0;
    return B4PdlEvaluate(o);
  }();
  double a = at_zero.align_new;
  if (a < 0) {
    c.v = -c.v;  // point v up the gradient on average
    a = -a;
  }
  // c = d/dλ E_{d^{π+λv}}⟨∇Q, v⟩ does not change sign with v ↦ −v.
  const double slope = at_one.align_new - at_zero.align_new;
  const double denom = at_zero.l_q * c.v.squaredNorm() - 2.0 * s * slope;
  RC_PRE(a > 1e-6 && denom > 0.0);
  c.lambda = 2.0 * s * a / denom;
  const Pdl p = B4PdlEvaluate(c);
  RC_PRE(c.lambda <= 2.0 * p.align_new / (p.l_q * c.v.squaredNorm()) * (1.0 + 1e-12));
  RC_ASSERT(p.delta_j >= -1e-9 * p.scale);
}

// Reading R5 (the proof's step): with d^π and Q^π frozen, the paper's bound holds —
// E_{d^π}[Q^π(s, π+δ) − Q^π(s, π)] ≥ λ E_{d^π}⟨∇_aQ^π, v⟩ − (L_Q/2)λ²|v|², with equality when v is
// the top eigenvector of the action Hessian.
RC_GTEST_PROP(B4Surrogate, FrozenSurrogateBoundHolds, ()) {
  const Case c = B4PdlDrawCase();
  const Index m = c.lqr.m();
  const LinearPolicyCritic critic = CriticOfLinearPolicy(c.lqr, c.K);
  const Visitation d = DiscountedVisitation(c.lqr, {c.K, VectorXd::Zero(m)});
  // Average the exact Q^π difference over d^π via its moments: Q^π(x, −Kx + λv) − Q^π(x, −Kx) is
  // affine in x, so only E_{d^π}[x] enters; checked against LinearPolicyQ at the mean.
  const VectorXd xm = d.mean;
  const double surrogate = LinearPolicyQ(c.lqr, critic, xm, -c.K * xm + c.lambda * c.v) -
                           LinearPolicyQ(c.lqr, critic, xm, -c.K * xm);
  const double align = 2.0 * c.v.dot(critic.E * d.mean);
  const double rhs = c.lambda * align - 0.5 * critic.l_q * c.lambda * c.lambda * c.v.squaredNorm();
  RC_LOG() << std::setprecision(17) << "surrogate=" << surrogate << " rhs=" << rhs << "\n";
  RC_ASSERT(surrogate >= rhs - 1e-10 * (1.0 + std::abs(surrogate) + std::abs(rhs)));
}

}  // namespace
}  // namespace mnemo::theory
