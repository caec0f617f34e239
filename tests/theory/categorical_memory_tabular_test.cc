// Defining properties of the categorical memory operator M_π and of Φ_η on tabular policies
// (theory/categorical_memory_operator.h): the exact minimiser against its KKT conditions and NLopt,
// the closed forms (R2) at a deterministic anchor and for two actions, M_π[π] = π iff ν = π, the
// joint operator's fixed point with a consistent memory, and input validation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/errors.h"
#include "core/rng.h"
#include "theory/categorical_memory_operator.h"
#include "theory/categorical_prox.h"
#include "theory/tabular_mdp.h"

namespace mnemo::theory {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

VectorXd CategoricalMemoryDirichlet(Eigen::Index n, Rng& rng) {
  VectorXd p(n);
  for (Eigen::Index i = 0; i < n; ++i) p(i) = -std::log1p(-rng.Uniform01());
  return p / p.sum();
}

CategoricalMemoryOptions CategoricalMemoryOpts(double lambda,
                                               CategoricalKL direction = CategoricalKL::kReverse,
                                               double cost = 1.0) {
  CategoricalMemoryOptions o;
  o.lambda_prox = lambda;
  o.cost = cost;
  o.direction = direction;
  return o;
}

// KKT of the reverse prox (header, R1): on I+ = {p > ν} the ratio λπ_a/p_a is one constant μ + h,
// on I− = {p < ν} another, μ − h, and their difference is c; on I0 = {p = ν} the ratio lies
// between them.
TEST(CategoricalMemoryOperator, ReverseSolutionSatisfiesItsKktConditions) {
  Rng rng(1501);
  int checked_two_sided = 0;
  for (int k = 0; k < 400; ++k) {
    const Eigen::Index n = 2 + static_cast<Eigen::Index>(rng.Below(5));
    const VectorXd pi = CategoricalMemoryDirichlet(n, rng), nu = CategoricalMemoryDirichlet(n, rng);
    const double lambda = std::pow(10.0, 4.0 * rng.Uniform01() - 2.0);
    const double c = k % 2 == 0 ? 1.0 : std::log(2.0);
    const VectorXd p =
        CategoricalMemoryStep(pi, nu, CategoricalMemoryOpts(lambda, CategoricalKL::kReverse, c));
    ASSERT_NEAR(p.sum(), 1.0, 1e-12);
    ASSERT_GT(p.minCoeff(), 0.0);
    double above_lo = std::numeric_limits<double>::infinity(), above_hi = -above_lo;
    double below_lo = above_lo, below_hi = -above_lo;
    for (Eigen::Index a = 0; a < n; ++a) {
      const double ratio = lambda * pi(a) / p(a);  // μ ± h on I±
      const double gap = p(a) - nu(a);
      if (gap > 1e-12) {
        above_lo = std::min(above_lo, ratio);
        above_hi = std::max(above_hi, ratio);
      } else if (gap < -1e-12) {
        below_lo = std::min(below_lo, ratio);
        below_hi = std::max(below_hi, ratio);
      }
    }
    if (above_hi > above_lo) EXPECT_LE(above_hi - above_lo, 1e-9 * above_hi) << k;
    if (below_hi > below_lo) EXPECT_LE(below_hi - below_lo, 1e-9 * below_hi) << k;
    if (std::isfinite(above_lo) && std::isfinite(below_lo)) {
      ++checked_two_sided;
      EXPECT_NEAR(above_lo - below_lo, c, 1e-8 * (1.0 + above_lo)) << k;  // (μ + h) − (μ − h) = c
    }
  }
  EXPECT_GT(checked_two_sided, 100);
}

TEST(CategoricalMemoryOperator, ExactSolutionIsNoWorseThanNlopt) {
  Rng rng(1502);
  for (const CategoricalKL direction : {CategoricalKL::kReverse, CategoricalKL::kForward})
    for (int k = 0; k < 30; ++k) {
      const Eigen::Index n = 2 + static_cast<Eigen::Index>(rng.Below(4));
      const VectorXd pi = CategoricalMemoryDirichlet(n, rng),
                     nu = CategoricalMemoryDirichlet(n, rng);
      const CategoricalMemoryOptions o =
          CategoricalMemoryOpts(std::pow(10.0, 4.0 * rng.Uniform01() - 2.0), direction);
      const VectorXd exact = CategoricalMemoryStep(pi, nu, o);
      const VectorXd oracle = NloptCategoricalMemoryStep(pi, nu, o, 4, 77u + k);
      const double f_exact = CategoricalMemoryObjective(exact, pi, nu, o);
      const double f_oracle = CategoricalMemoryObjective(oracle, pi, nu, o);
      EXPECT_LE(f_exact, f_oracle + 1e-12 * (1.0 + std::abs(f_oracle))) << k;
      // Forward: λKL(p ‖ π) is λ-strongly convex in ‖·‖₁ (Pinsker), so the oracle's excess
      // objective bounds its distance to the exact minimiser: ‖oracle − exact‖₁² ≤ 2Δf/λ.
      if (direction == CategoricalKL::kForward) {
        const double excess = std::max(0.0, f_oracle - f_exact);
        EXPECT_LE(2.0 * TotalVariation(exact, oracle),
                  std::sqrt(2.0 * excess / o.lambda_prox) + 1e-7)
            << k;
      }
    }
}

// (R2): M_π[δ_a] = min(1, max(ν_a, λ/c)) at a, the rest in proportion to ν.
TEST(CategoricalMemoryOperator, DeterministicAnchorClosedForm) {
  Rng rng(1503);
  for (const double lambda : {0.01, 0.3, 0.7, 1.0, 1.5, 10.0})
    for (int k = 0; k < 20; ++k) {
      const VectorXd nu = CategoricalMemoryDirichlet(4, rng);
      VectorXd delta = VectorXd::Zero(4);
      const Eigen::Index a = static_cast<Eigen::Index>(rng.Below(4));
      delta(a) = 1.0;
      const VectorXd p = CategoricalMemoryStep(delta, nu, CategoricalMemoryOpts(lambda));
      const double pa = std::min(1.0, std::max(nu(a), lambda));
      EXPECT_NEAR(p(a), pa, 1e-14);
      for (Eigen::Index b = 0; b < 4; ++b)
        if (b != a) {
          EXPECT_NEAR(p(b), (1.0 - pa) * nu(b) / (1.0 - nu(a)), 1e-14);
        }
      const VectorXd oracle =
          NloptCategoricalMemoryStep(delta, nu, CategoricalMemoryOpts(lambda), 2, 5u);
      EXPECT_LE(
          CategoricalMemoryObjective(p, delta, nu, CategoricalMemoryOpts(lambda)),
          CategoricalMemoryObjective(oracle, delta, nu, CategoricalMemoryOpts(lambda)) + 1e-12);
    }
}

// Interior anchor: M_π[π] = π iff ν = π (both KL directions).
TEST(CategoricalMemoryOperator, InteriorAnchorIsFixedIffMemoryEqualsIt) {
  Rng rng(1504);
  for (const CategoricalKL direction : {CategoricalKL::kReverse, CategoricalKL::kForward})
    for (const double lambda : {0.01, 1.0, 100.0})
      for (int k = 0; k < 20; ++k) {
        const VectorXd pi = CategoricalMemoryDirichlet(5, rng);
        const CategoricalMemoryOptions o = CategoricalMemoryOpts(lambda, direction);
        EXPECT_LE(TotalVariation(CategoricalMemoryStep(pi, pi, o), pi), 1e-14);
        VectorXd nu = 0.999 * pi + 0.001 * CategoricalMemoryDirichlet(5, rng);
        EXPECT_GT(TotalVariation(CategoricalMemoryStep(pi, nu, o), pi), 0.0);
      }
}

// Two actions, reverse, on the piece p₁ > ν₁: stationarity gives p₁ − x = −(c/λ)p₁(1 − p₁)
// (x = π₁), so dp₁/dx = 1/(1 + (c/λ)(1 − 2p₁)). The clean witness of C.1's categorical reading:
// c = λ = 1, ν = (½, ½): p₁ = 1 − √(1 − x), so TV(M[π], M[π']) / TV(π, π') = 1/√h for
// π = (1 − h, h), π' = (1, 0).
TEST(CategoricalMemoryOperator, TwoActionClosedFormAndUnboundedModulus) {
  const VectorXd nu = VectorXd::Constant(2, 0.5);
  for (const double lambda : {0.5, 1.0, 3.0, 10.0})
    for (const double x : {0.8, 0.9, 0.99}) {
      const VectorXd pi = (VectorXd(2) << x, 1.0 - x).finished();
      const VectorXd p = CategoricalMemoryStep(pi, nu, CategoricalMemoryOpts(lambda));
      if (p(0) > 0.5 + 1e-12) {
        EXPECT_NEAR(p(0) - x, -(1.0 / lambda) * p(0) * (1.0 - p(0)), 1e-13) << lambda << " " << x;
      }
    }
  const double h = 1e-4;
  const VectorXd pi = (VectorXd(2) << 1.0 - h, h).finished();
  const VectorXd pi_prime = (VectorXd(2) << 1.0, 0.0).finished();
  const VectorXd m = CategoricalMemoryStep(pi, nu, CategoricalMemoryOpts(1.0));
  const VectorXd m_prime = CategoricalMemoryStep(pi_prime, nu, CategoricalMemoryOpts(1.0));
  EXPECT_NEAR(m(0), 1.0 - std::sqrt(h), 1e-13);
  EXPECT_EQ(m_prime(0), 1.0);
  EXPECT_NEAR(TotalVariation(m, m_prime) / TotalVariation(pi, pi_prime), 1.0 / std::sqrt(h), 1e-7);
}

TEST(CategoricalMemoryOperator, ForwardIsTheCategoricalProxOfEq15) {
  Rng rng(1505);
  const VectorXd pi = CategoricalMemoryDirichlet(4, rng), nu = CategoricalMemoryDirichlet(4, rng);
  const VectorXd p =
      CategoricalMemoryStep(pi, nu, CategoricalMemoryOpts(0.7, CategoricalKL::kForward));
  EXPECT_LE((p - CategoricalProx(nu, pi, 0.7, 1.0).p).cwiseAbs().maxCoeff(), 0.0);
}

TEST(CategoricalMemoryOperator, DistancesByHand) {
  const VectorXd p = (VectorXd(3) << 1.0, 0.0, 0.0).finished();
  const VectorXd q = (VectorXd(3) << 0.0, 0.0, 1.0).finished();
  EXPECT_DOUBLE_EQ(ActionW1(p, q), 2.0);  // move mass 1 over distance 2
  EXPECT_DOUBLE_EQ(TotalVariation(p, q), 1.0);
  const VectorXd r = (VectorXd(3) << 0.5, 0.5, 0.0).finished();
  EXPECT_DOUBLE_EQ(ActionW1(p, r), 0.5);
}

TEST(CategoricalMemoryOperator, RejectsBadInputNamingTheField) {
  const VectorXd pi = VectorXd::Constant(2, 0.5);
  const auto message = [&](const VectorXd& a, const VectorXd& n,
                           const CategoricalMemoryOptions& o) {
    try {
      CategoricalMemoryStep(a, n, o);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message(pi, pi, CategoricalMemoryOpts(-1.0)).find("lambda_prox"), std::string::npos);
  EXPECT_NE(message(pi, pi, CategoricalMemoryOpts(1.0, CategoricalKL::kReverse, 0.0)).find("cost"),
            std::string::npos);
  EXPECT_NE(
      message((VectorXd(2) << 0.7, 0.7).finished(), pi, CategoricalMemoryOpts(1.0)).find("anchor"),
      std::string::npos);
  EXPECT_NE(
      message(pi, VectorXd::Constant(3, 1.0 / 3.0), CategoricalMemoryOpts(1.0)).find("memory"),
      std::string::npos);
  EXPECT_NE(message((VectorXd(2) << 1.0, 0.0).finished(), pi,
                    CategoricalMemoryOpts(1.0, CategoricalKL::kForward))
                .find("anchor"),
            std::string::npos);
}

// The soft value and one soft-PI step of the fixture, and the joint operator with a consistent
// memory: Φ_η π* = π* for every η (T fixes π*, M_{π*}[π*] = π*).
TEST(TabularJointOperator, ConsistentMemoryKeepsPiStarAndSoftValueMatchesQ) {
  Rng rng(1506);
  for (const TabularPolicyUpdate update :
       {TabularPolicyUpdate::kSoftPolicyIteration, TabularPolicyUpdate::kExactPolicyIteration}) {
    TabularJointOperator phi;
    phi.mdp = RandomTabularMdp(5, 3, 0.95, rng);
    phi.update = update;
    phi.temperature = 0.2;
    const MatrixXd pi_star = phi.FixedPointOfT();
    EXPECT_LE(MaxStateTV(phi.PolicyUpdate(pi_star), pi_star), 1e-13);
    for (const double eta : {0.1, 0.5, 1.0})
      EXPECT_LE(MaxStateTV(phi.Apply(pi_star, pi_star, eta), pi_star), 1e-13);
  }
  const TabularMdp mdp = RandomTabularMdp(4, 3, 0.9, rng);
  const MatrixXd pi = RandomPolicy(mdp, rng);
  const MatrixXd q = EvaluateSoftPolicyQ(mdp, pi, 0.3);
  const Eigen::VectorXd v = EvaluateSoftPolicy(mdp, pi, 0.3);
  // V^π_τ(s) = Σ_a π(a|s)[Q^π_τ(s, a) − τ log π(a|s)].
  const Eigen::VectorXd from_q =
      pi.cwiseProduct(q - 0.3 * MatrixXd(pi.array().log())).rowwise().sum();
  EXPECT_LE((v - from_q).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LE((SoftPolicyImprovement(mdp, pi, 0.3) - SoftmaxPolicy(q, 0.3)).cwiseAbs().maxCoeff(),
            0.0);
}

// Howard's improvement step fixes the optimal policy of policy iteration and improves any other
// deterministic policy (V^{Tπ} ≥ V^π pointwise).
TEST(TabularJointOperator, GreedyImprovementFixesPiStarAndImproves) {
  Rng rng(1508);
  const TabularMdp mdp = RandomTabularMdp(6, 3, 0.9, rng);
  const MatrixXd pi_star = PolicyIteration(mdp).pi;
  EXPECT_EQ(GreedyPolicyImprovement(mdp, pi_star), pi_star);
  const MatrixXd pi = DeterministicPolicy(mdp, Eigen::VectorXi::Constant(6, 2));
  const Eigen::VectorXd gain =
      EvaluatePolicy(mdp, GreedyPolicyImprovement(mdp, pi)) - EvaluatePolicy(mdp, pi);
  EXPECT_GE(gain.minCoeff(), -1e-12);
}

// eq. 58 with κ_Euc: rows sum to 1, the diagonal carries the largest weight.
TEST(TabularJointOperator, SimilarityKernelIsRowStochasticWithDominantDiagonal) {
  Rng rng(1507);
  MatrixXd x(6, 2);
  for (Eigen::Index i = 0; i < 6; ++i)
    for (int j = 0; j < 2; ++j) x(i, j) = rng.Normal();
  const MatrixXd w = SimilarityKernel(x, 0.5);
  for (Eigen::Index s = 0; s < 6; ++s) {
    EXPECT_NEAR(w.row(s).sum(), 1.0, 1e-15);
    Eigen::Index best = 0;
    w.row(s).maxCoeff(&best);
    EXPECT_EQ(best, s);
  }
}

}  // namespace
}  // namespace mnemo::theory
