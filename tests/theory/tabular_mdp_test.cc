// Defining properties of the tabular-MDP fixture: contraction of the Bellman operators, fixed
// points, agreement of the exact solvers, the soft → hard limit and KL-proximal policy iteration.
#include "theory/tabular_mdp.h"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>

#include "core/errors.h"
#include "core/rng.h"
#include "tests/support/testing.h"

namespace mnemo::theory {
namespace {

// Fixed RapidCheck seed unless RC_PARAMS is already set (deep mode locally).
const bool kTabularMdpRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=5101", /*overwrite=*/0) == 0;
}();

using Eigen::MatrixXd;
using Eigen::VectorXd;

double SupNorm(const Eigen::MatrixXd& x) {
  return x.lpNorm<Eigen::Infinity>();
}

using ::mnemo::testing::RandomNormalVector;

MatrixXd TabularMdpRandomMatrix(Eigen::Index rows, Eigen::Index cols, double scale, Rng& rng) {
  MatrixXd m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = scale * rng.Normal();
  return m;
}

// A random instance drawn by RapidCheck: sizes, discount and a seed for the fixture's own Rng.
struct TabularMdpInstance {
  TabularMdp mdp;
  Rng rng;
};

TabularMdpInstance TabularMdpDrawInstance() {
  const auto S = *rc::gen::inRange<int>(1, 9);
  const auto A = *rc::gen::inRange<int>(1, 6);
  const double gamma = *rc::gen::inRange<int>(0, 100) / 100.0;  // γ ∈ {0, 0.01, …, 0.99}
  const auto seed = *rc::gen::arbitrary<std::uint64_t>();
  Rng rng(seed);
  TabularMdp mdp = RandomTabularMdp(S, A, gamma, rng);
  return {std::move(mdp), rng};
}

// Relative round-off slack for comparisons of values of size ≤ 1/(1 − γ) · max|r|.
constexpr double kRoundOff = 1e-12;

RC_GTEST_PROP(TabularMdpLaws, BellmanExpectationIsGammaContractionInSupNorm, ()) {
  auto [mdp, rng] = TabularMdpDrawInstance();
  const MatrixXd pi = RandomPolicy(mdp, rng);
  const VectorXd V1 = RandomNormalVector(mdp.S, 10.0, rng);
  const VectorXd V2 = RandomNormalVector(mdp.S, 10.0, rng);
  const double lhs = SupNorm(BellmanExpectationV(mdp, pi, V1) - BellmanExpectationV(mdp, pi, V2));
  const double rhs = mdp.gamma * SupNorm(V1 - V2);  // ‖T^π V1 − T^π V2‖∞ ≤ γ ‖V1 − V2‖∞
  RC_ASSERT(lhs <= rhs + kRoundOff * (1.0 + SupNorm(V1) + SupNorm(V2)));

  const MatrixXd Q1 = TabularMdpRandomMatrix(mdp.S, mdp.A, 10.0, rng);
  const MatrixXd Q2 = TabularMdpRandomMatrix(mdp.S, mdp.A, 10.0, rng);
  const double lhs_q = SupNorm(BellmanExpectationQ(mdp, pi, Q1) - BellmanExpectationQ(mdp, pi, Q2));
  RC_ASSERT(lhs_q <= mdp.gamma * SupNorm(Q1 - Q2) + kRoundOff * (1.0 + SupNorm(Q1) + SupNorm(Q2)));
}

RC_GTEST_PROP(TabularMdpLaws, BellmanOptimalityIsGammaContractionInSupNorm, ()) {
  auto [mdp, rng] = TabularMdpDrawInstance();
  const VectorXd V1 = RandomNormalVector(mdp.S, 10.0, rng);
  const VectorXd V2 = RandomNormalVector(mdp.S, 10.0, rng);
  const double lhs = SupNorm(BellmanOptimalityV(mdp, V1) - BellmanOptimalityV(mdp, V2));
  RC_ASSERT(lhs <= mdp.gamma * SupNorm(V1 - V2) + kRoundOff * (1.0 + SupNorm(V1) + SupNorm(V2)));

  const MatrixXd Q1 = TabularMdpRandomMatrix(mdp.S, mdp.A, 10.0, rng);
  const MatrixXd Q2 = TabularMdpRandomMatrix(mdp.S, mdp.A, 10.0, rng);
  const double lhs_q = SupNorm(BellmanOptimalityQ(mdp, Q1) - BellmanOptimalityQ(mdp, Q2));
  RC_ASSERT(lhs_q <= mdp.gamma * SupNorm(Q1 - Q2) + kRoundOff * (1.0 + SupNorm(Q1) + SupNorm(Q2)));
}

RC_GTEST_PROP(TabularMdpLaws, SoftBellmanOptimalityIsGammaContractionInSupNorm, ()) {
  auto [mdp, rng] = TabularMdpDrawInstance();
  const double temperature = *rc::gen::inRange<int>(1, 1000) / 100.0;  // τ ∈ [0.01, 10)
  const MatrixXd Q1 = TabularMdpRandomMatrix(mdp.S, mdp.A, 10.0, rng);
  const MatrixXd Q2 = TabularMdpRandomMatrix(mdp.S, mdp.A, 10.0, rng);
  const double lhs = SupNorm(SoftBellmanOptimalityQ(mdp, Q1, temperature) -
                             SoftBellmanOptimalityQ(mdp, Q2, temperature));
  RC_ASSERT(lhs <= mdp.gamma * SupNorm(Q1 - Q2) + kRoundOff * (1.0 + SupNorm(Q1) + SupNorm(Q2)));
}

// The modulus γ is attained: a constant shift c·1 of V is mapped to a shift γc·1 by T^π.
TEST(TabularMdp, BellmanExpectationModulusIsAttainedByConstantShifts) {
  Rng rng(11);
  const TabularMdp mdp = RandomTabularMdp(6, 3, 0.8, rng);
  const MatrixXd pi = RandomPolicy(mdp, rng);
  const VectorXd V = RandomNormalVector(mdp.S, 1.0, rng);
  const VectorXd shift = VectorXd::Constant(mdp.S, 2.5);
  const VectorXd diff = BellmanExpectationV(mdp, pi, V + shift) - BellmanExpectationV(mdp, pi, V);
  EXPECT_NEAR(SupNorm(diff), mdp.gamma * 2.5, 1e-13);
}

RC_GTEST_PROP(TabularMdpLaws, PolicyValueIsFixedPointOfBellmanExpectation, ()) {
  auto [mdp, rng] = TabularMdpDrawInstance();
  const MatrixXd pi = RandomPolicy(mdp, rng);
  const VectorXd V = EvaluatePolicy(mdp, pi);
  const MatrixXd Q = EvaluatePolicyQ(mdp, pi);
  const double scale = 1.0 + SupNorm(V);
  RC_ASSERT(SupNorm(BellmanExpectationV(mdp, pi, V) - V) <= kRoundOff * scale * mdp.S);
  RC_ASSERT(SupNorm(BellmanExpectationQ(mdp, pi, Q) - Q) <= kRoundOff * scale * mdp.S);
  // V^π(s) = Σ_a π(a|s) Q^π(s, a).
  RC_ASSERT(SupNorm(pi.cwiseProduct(Q).rowwise().sum() - V) <= kRoundOff * scale * mdp.S);
}

RC_GTEST_PROP(TabularMdpLaws, ValueIterationAndPolicyIterationAgree, ()) {
  auto [mdp, rng] = TabularMdpDrawInstance();
  DpOptions options;
  options.tol = 1e-9;
  const OptimalControlResult vi = ValueIteration(mdp, options);
  const OptimalControlResult pi = PolicyIteration(mdp, options);
  RC_ASSERT(vi.converged);
  RC_ASSERT(pi.converged);
  RC_ASSERT(vi.error_bound <= options.tol);
  // Both are within their certified bounds of the same V*.
  const double scale = 1.0 + SupNorm(pi.V);
  RC_ASSERT(SupNorm(vi.V - pi.V) <= vi.error_bound + pi.error_bound + kRoundOff * scale * mdp.S);
  // PI's answer is an exact fixed point of T* (up to round-off).
  RC_ASSERT(pi.residual <= kRoundOff * scale * mdp.S);
  // VI's greedy policy is optimal up to 2γ/(1−γ)·‖V − V*‖ (Singh–Yee); here that is ≤ 2·tol/(1−γ).
  const VectorXd V_greedy = EvaluatePolicy(mdp, vi.pi);
  RC_ASSERT((pi.V - V_greedy).maxCoeff() <=
            2.0 * vi.error_bound / (1.0 - mdp.gamma) + kRoundOff * scale * mdp.S);
}

RC_GTEST_PROP(TabularMdpLaws, OptimalPolicyIsGreedyWithRespectToQStar, ()) {
  auto [mdp, rng] = TabularMdpDrawInstance();
  const OptimalControlResult opt = PolicyIteration(mdp);
  const double scale = 1.0 + SupNorm(opt.V);
  for (Eigen::Index s = 0; s < mdp.S; ++s) {
    const double chosen = opt.Q.row(s).dot(opt.pi.row(s));  // Q*(s, π*(s))
    RC_ASSERT(chosen >= opt.Q.row(s).maxCoeff() - kRoundOff * scale * mdp.S);
    RC_ASSERT(opt.pi.row(s).maxCoeff() == 1.0);  // deterministic
  }
  // Q* = T* Q* (Bellman optimality on Q).
  RC_ASSERT(SupNorm(BellmanOptimalityQ(mdp, opt.Q) - opt.Q) <= kRoundOff * scale * mdp.S);
}

RC_GTEST_PROP(TabularMdpLaws, OptimalPolicyDominatesRandomPolicies, ()) {
  auto [mdp, rng] = TabularMdpDrawInstance();
  const OptimalControlResult opt = PolicyIteration(mdp);
  const MatrixXd pi = RandomPolicy(mdp, rng);
  const VectorXd V = EvaluatePolicy(mdp, pi);
  const double scale = 1.0 + SupNorm(opt.V);
  // V^{π*} ≥ V^π pointwise, hence J(π*) ≥ J(π) for every initial distribution μ₀.
  RC_ASSERT((V - opt.V).maxCoeff() <= kRoundOff * scale * mdp.S);
  VectorXd mu0(mdp.S);
  for (Eigen::Index s = 0; s < mdp.S; ++s) mu0(s) = -std::log1p(-rng.Uniform01());  // Exp(1)
  mu0 /= mu0.sum();  // μ₀ ~ Dirichlet(1, …, 1)
  RC_ASSERT(ExpectedReturn(mdp, opt.pi, mu0) >=
            ExpectedReturn(mdp, pi, mu0) - kRoundOff * scale * mdp.S);
}

TEST(TabularMdp, SoftPolicyIterationConvergesToSoftFixedPoint) {
  Rng rng(7);
  const TabularMdp mdp = RandomTabularMdp(7, 4, 0.9, rng);
  for (double temperature : {2.0, 0.5, 0.1}) {
    DpOptions options;
    options.tol = 1e-10;
    const SoftControlResult spi = SoftPolicyIteration(mdp, temperature, options);
    const SoftControlResult svi = SoftValueIteration(mdp, temperature, options);
    ASSERT_TRUE(spi.converged) << "tau " << temperature;
    ASSERT_TRUE(svi.converged) << "tau " << temperature;
    // Q is a fixed point of T*_τ: ‖T*_τ Q − Q‖∞ ≤ (1 − γ) tol.
    EXPECT_LE(spi.residual, (1.0 - mdp.gamma) * options.tol);
    // Two different algorithms reach the same unique fixed point.
    EXPECT_LE(SupNorm(spi.Q - svi.Q), spi.error_bound + svi.error_bound);
    // The soft-greedy policy of Q*_τ has Q*_τ as its own soft value: Q^{π*_τ}_τ = Q*_τ.
    EXPECT_LE(SupNorm(EvaluateSoftPolicyQ(mdp, spi.pi, temperature) - spi.Q),
              spi.error_bound * 2.0 + 1e-12);
    // Soft PI needs far fewer rounds than soft VI needs sweeps (it is Newton's method).
    EXPECT_LT(spi.iterations, svi.iterations);
  }
}

TEST(TabularMdp, SoftPolicyValueIsFixedPointOfSoftBellmanExpectation) {
  Rng rng(8);
  const TabularMdp mdp = RandomTabularMdp(5, 3, 0.95, rng);
  const MatrixXd pi = RandomPolicy(mdp, rng);
  const MatrixXd Q = EvaluateSoftPolicyQ(mdp, pi, 0.3);
  EXPECT_LE(SupNorm(SoftBellmanExpectationQ(mdp, pi, Q, 0.3) - Q), 1e-11);
}

// 0 ≤ V*_τ − V* ≤ τ log A / (1 − γ): soft values converge to hard values as τ → 0.
TEST(TabularMdp, SoftValuesApproachHardValuesAsTemperatureVanishes) {
  Rng rng(9);
  const TabularMdp mdp = RandomTabularMdp(8, 5, 0.9, rng);
  const OptimalControlResult hard = PolicyIteration(mdp);
  double previous_gap = std::numeric_limits<double>::infinity();
  for (double temperature : {1.0, 0.3, 0.1, 0.03, 0.01, 0.001}) {
    DpOptions options;
    options.tol = 1e-11;
    const SoftControlResult soft = SoftPolicyIteration(mdp, temperature, options);
    ASSERT_TRUE(soft.converged);
    const VectorXd gap = soft.V - hard.V;
    const double bound = temperature * std::log(static_cast<double>(mdp.A)) / (1.0 - mdp.gamma);
    EXPECT_GE(gap.minCoeff(), -1e-9) << "tau " << temperature;
    EXPECT_LE(gap.maxCoeff(), bound + 1e-9) << "tau " << temperature;
    EXPECT_LT(gap.maxCoeff(), previous_gap);
    previous_gap = gap.maxCoeff();
  }
}

RC_GTEST_PROP(TabularMdpLaws, KlProximalStepImprovesMonotonically, ()) {
  auto [mdp, rng] = TabularMdpDrawInstance();
  const double eta = *rc::gen::inRange<int>(1, 1000) / 100.0;  // η ∈ [0.01, 10)
  const MatrixXd pi = RandomPolicy(mdp, rng);
  const MatrixXd next = KlProximalStep(mdp, pi, eta);
  ValidatePolicy(mdp, next, "next");
  const VectorXd V = EvaluatePolicy(mdp, pi);
  // V^{T_η π} ≥ V^π pointwise (performance-difference lemma).
  RC_ASSERT((V - EvaluatePolicy(mdp, next)).maxCoeff() <= kRoundOff * (1.0 + SupNorm(V)) * mdp.S);
}

TEST(TabularMdp, KlProximalIterationConvergesToOptimalValue) {
  Rng rng(10);
  const TabularMdp mdp = RandomTabularMdp(6, 4, 0.9, rng);
  const OptimalControlResult opt = PolicyIteration(mdp);
  const double eta = 1.0;
  MatrixXd pi = UniformPolicy(mdp);
  double gap = SupNorm(opt.V - EvaluatePolicy(mdp, pi));
  for (int k = 1; k <= 500; ++k) {
    pi = KlProximalStep(mdp, pi, eta);
    const double next_gap = (opt.V - EvaluatePolicy(mdp, pi)).maxCoeff();
    EXPECT_LE(next_gap, gap + 1e-12) << "k " << k;  // monotone improvement
    // Sublinear rate of policy mirror descent with constant step 1/η from the uniform policy,
    // rewards in [0, 1] (Xiao 2022): V* − V^{π_k} ≤ (η log A + 1/(1 − γ)) / (k (1 − γ)).
    const double rate = (eta * std::log(4.0) + 1.0 / (1.0 - mdp.gamma)) / (k * (1.0 - mdp.gamma));
    EXPECT_LE(next_gap, rate) << "k " << k;
    gap = next_gap;
  }
  // Eventually linear (the non-optimal actions' mass decays geometrically): V^{π_k} → V*.
  EXPECT_LT(gap, 1e-10);
}

// Every deterministic policy is a fixed point of T_η, optimal or not: T_η has several fixed points
// and so cannot be a contraction in any metric (relevant to App. C, (B6) and remark (iv)).
TEST(TabularMdp, KlProximalStepFixesEveryDeterministicPolicy) {
  Rng rng(12);
  const TabularMdp mdp = RandomTabularMdp(4, 3, 0.9, rng);
  const OptimalControlResult opt = PolicyIteration(mdp);
  const Eigen::VectorXi optimal = GreedyActions(opt.pi);
  Eigen::VectorXi suboptimal = optimal;
  suboptimal(0) = (optimal(0) + 1) % 3;
  for (const Eigen::VectorXi& actions : {optimal, suboptimal}) {
    const MatrixXd pi = DeterministicPolicy(mdp, actions);
    EXPECT_EQ(KlProximalStep(mdp, pi, 0.5), pi);
  }
  EXPECT_LT(EvaluatePolicy(mdp, DeterministicPolicy(mdp, suboptimal))(0), opt.V(0));
}

TEST(TabularMdp, SoftmaxAndSoftMaximumAreConsistent) {
  Rng rng(13);
  const MatrixXd Q = TabularMdpRandomMatrix(5, 4, 30.0, rng);  // large values: stability matters
  const double tau = 0.05;
  const MatrixXd pi = SoftmaxPolicy(Q, tau);
  // τ log π(a|s) = Q(s, a) − V_τ(s), and V_τ = Σ π Q + τ H(π) (Gibbs variational principle).
  const VectorXd V = SoftMaximum(Q, tau);
  EXPECT_LE(SupNorm(pi.cwiseProduct(Q).rowwise().sum() + tau * PolicyEntropy(pi) - V), 1e-10);
  EXPECT_LE(SupNorm(pi.rowwise().sum() - VectorXd::Ones(5)), 1e-15);
}

TEST(TabularMdp, ValidateRejectsMalformedInput) {
  Rng rng(14);
  TabularMdp mdp = RandomTabularMdp(3, 2, 0.9, rng);
  TabularMdp bad = mdp;
  bad.gamma = 1.0;
  EXPECT_THROW(bad.Validate(), InvalidArgument);
  bad = mdp;
  bad.P(1, 0) += 0.1;
  EXPECT_THROW(bad.Validate(), InvalidArgument);
  bad = mdp;
  bad.r.resize(2, 2);
  EXPECT_THROW(bad.Validate(), InvalidArgument);
  MatrixXd pi = UniformPolicy(mdp);
  pi(0, 0) = 0.7;
  EXPECT_THROW(EvaluatePolicy(mdp, pi), InvalidArgument);
  EXPECT_THROW(RandomTabularMdp(0, 2, 0.9, rng), InvalidArgument);
  EXPECT_THROW(SoftMaximum(mdp.r, 0.0), InvalidArgument);
  EXPECT_THROW(KlProximalStep(mdp, UniformPolicy(mdp), -1.0), InvalidArgument);
  try {
    bad = mdp;
    bad.gamma = 1.5;
    bad.Validate();
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("gamma"), std::string::npos);
  }
}

TEST(TabularMdp, RandomMdpIsReproducibleFromSeed) {
  Rng a(42), b(42);
  const TabularMdp m1 = RandomTabularMdp(4, 3, 0.9, a);
  const TabularMdp m2 = RandomTabularMdp(4, 3, 0.9, b);
  EXPECT_EQ(m1.P, m2.P);
  EXPECT_EQ(m1.r, m2.r);
}

}  // namespace
}  // namespace mnemo::theory
