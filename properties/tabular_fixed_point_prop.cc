// The tabular readings of the fixed-point claim and of Lemma C.1 (issue 15): random finite MDPs,
// T = soft or exact policy iteration, M_π the categorical prox of
// theory/categorical_memory_operator.h (W₂² = c·TV, App. C's reverse KL unless stated).
//
// Properties (each the defining relation of a reading, or its corrected statement):
//   * M_π is the exact minimiser: its objective is ≤ that of any other point of the simplex;
//   * Φ_η π* = π* iff the memory is consistent: max_s TV(Φ_η π*, π*) = η max_s TV(M_π[π*], π*),
//     0 for ν = π*, > 0 for ν ≠ π* (interior π*, soft PI, both KL directions);
//   * a deterministic π* (exact PI) is kept iff λ ≥ c (eq. R2), with the gap in closed form;
//   * an EMA memory of the iterates at the same state leads back to π*; retrieved across states
//     it moves π* iff Wπ* ≠ π*;
//   * decaying η_t with exact PI: e_{t+1} = η_t TV(M_π[π_t], π*) whenever T keeps π*'s greedy
//     policy, so e_t → 0 at the rate of η_t, summable or not;
//   * C.1, two actions: on the piece p₁ > ν₁, p₁ − x = −(c/λ)p₁(1 − p₁) (local modulus
//     1/(1 + (c/λ)(1 − 2p₁)), not 1/(1 + λ)).
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <iomanip>
#include <numbers>

#include "core/rng.h"
#include "properties/generators.h"
#include "theory/categorical_memory_operator.h"
#include "theory/tabular_mdp.h"

namespace mnemo::theory {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using properties::DoubleInRange;
using properties::IntInRange;
using properties::PowerOfTenInRange;

const bool kTabularFixedPointRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=1515", /*overwrite=*/0) == 0;
}();

VectorXd TabularPropDirichlet(Eigen::Index n, Rng& rng) {
  VectorXd p(n);
  for (Eigen::Index i = 0; i < n; ++i) p(i) = -std::log1p(-rng.Uniform01());
  return p / p.sum();
}

TabularJointOperator TabularPropPhi(const TabularMdp& mdp,
                                    TabularPolicyUpdate update,
                                    double lambda,
                                    CategoricalKL direction = CategoricalKL::kReverse,
                                    double cost = 1.0) {
  TabularJointOperator phi;
  phi.mdp = mdp;
  phi.update = update;
  phi.temperature = 0.1;
  phi.memory_options.lambda_prox = lambda;
  phi.memory_options.cost = cost;
  phi.memory_options.direction = direction;
  return phi;
}

RC_GTEST_PROP(TabularFixedPoint, CategoricalMemoryStepIsTheExactMinimiser, ()) {
  const std::uint64_t seed =
      *rc::gen::resize(rc::kNominalSize, rc::gen::inRange<std::uint64_t>(0, 1u << 30));
  const int n = *IntInRange(2, 6);
  const double lambda = *PowerOfTenInRange(-2.0, 2.0);
  const double cost = *rc::gen::element(1.0, std::numbers::ln2);
  const CategoricalKL dir = *rc::gen::element(CategoricalKL::kReverse, CategoricalKL::kForward);
  const int zeros = dir == CategoricalKL::kReverse ? *IntInRange(0, n - 1) : 0;
  RC_LOG() << std::setprecision(17) << "seed=" << seed << " n=" << n << " lambda=" << lambda
           << " cost=" << cost << " kl=" << ToString(dir) << " zeros=" << zeros;
  Rng rng(seed);
  VectorXd pi = TabularPropDirichlet(n, rng);
  for (int k = 0; k < zeros; ++k) pi(k) = 0.0;  // an anchor on a face of the simplex
  pi /= pi.sum();
  const VectorXd nu = TabularPropDirichlet(n, rng);
  CategoricalMemoryOptions o;
  o.lambda_prox = lambda;
  o.cost = cost;
  o.direction = dir;
  const VectorXd p = CategoricalMemoryStep(pi, nu, o);
  RC_ASSERT(std::abs(p.sum() - 1.0) <= 1e-12);
  RC_ASSERT(p.minCoeff() >= 0.0);
  const double f = CategoricalMemoryObjective(p, pi, nu, o);
  RC_ASSERT(std::isfinite(f));
  // Against other points of the simplex: toward random points, vertices, ν and π, near and far.
  for (int k = 0; k < 40; ++k) {
    VectorXd d = TabularPropDirichlet(n, rng);
    if (k % 4 == 1) d = nu;
    if (k % 4 == 2) d = pi;
    if (k % 4 == 3) {
      d.setZero();
      d(static_cast<Eigen::Index>(rng.Below(static_cast<std::uint64_t>(n)))) = 1.0;
    }
    const double t = std::pow(10.0, -6.0 * rng.Uniform01());
    const VectorXd q = (1.0 - t) * p + t * d;
    RC_ASSERT(f <= CategoricalMemoryObjective(q, pi, nu, o) + 1e-13 * (1.0 + std::abs(f)));
  }
}

RC_GTEST_PROP(TabularFixedPoint, SoftPiStarIsFixedExactlyWhenTheMemoryIsConsistent, ()) {
  const std::uint64_t seed =
      *rc::gen::resize(rc::kNominalSize, rc::gen::inRange<std::uint64_t>(0, 1u << 30));
  const int S = *IntInRange(1, 6), A = *IntInRange(2, 4);
  const double gamma = *DoubleInRange(0.0, 0.99);
  const double lambda = *PowerOfTenInRange(-2.0, 2.0), eta = *DoubleInRange(1e-3, 1.0);
  const double offset = *rc::gen::oneOf(rc::gen::just(0.0), PowerOfTenInRange(-6.0, 0.0));
  const CategoricalKL dir = *rc::gen::element(CategoricalKL::kReverse, CategoricalKL::kForward);
  RC_LOG() << std::setprecision(17) << "seed=" << seed << " S=" << S << " A=" << A
           << " gamma=" << gamma << " lambda=" << lambda << " eta=" << eta << " offset=" << offset
           << " kl=" << ToString(dir);
  Rng rng(seed);
  const TabularJointOperator phi = TabularPropPhi(
      RandomTabularMdp(S, A, gamma, rng), TabularPolicyUpdate::kSoftPolicyIteration, lambda, dir);
  const MatrixXd pi_star = phi.FixedPointOfT();
  const MatrixXd nu = (1.0 - offset) * pi_star + offset * RandomPolicy(phi.mdp, rng);
  const double gap = MaxStateTV(phi.Apply(pi_star, nu, eta), pi_star);
  const double pull =
      MaxStateTV(CategoricalMemoryOperator(pi_star, nu, phi.memory_options), pi_star);
  // Φ_η π* − π* = (1 − η)(Tπ* − π*) + η(M[π*] − π*), and Tπ* = π* to round-off.
  RC_ASSERT(std::abs(gap - eta * pull) <= 1e-12);
  if (offset == 0.0) {
    RC_ASSERT(gap <= 1e-12);
  } else {
    RC_ASSERT(pull > 0.0);
  }
}

RC_GTEST_PROP(TabularFixedPoint, DeterministicPiStarIsKeptIffLambdaAtLeastTheCost, ()) {
  const std::uint64_t seed =
      *rc::gen::resize(rc::kNominalSize, rc::gen::inRange<std::uint64_t>(0, 1u << 30));
  const int S = *IntInRange(1, 8), A = *IntInRange(2, 5);
  const double gamma = *DoubleInRange(0.0, 0.99);
  const double lambda = *PowerOfTenInRange(-2.0, 1.0), eta = *DoubleInRange(1e-3, 1.0);
  const double cost = *rc::gen::element(1.0, std::numbers::ln2);
  RC_LOG() << std::setprecision(17) << "seed=" << seed << " S=" << S << " A=" << A
           << " gamma=" << gamma << " lambda=" << lambda << " eta=" << eta << " cost=" << cost;
  Rng rng(seed);
  const TabularJointOperator phi =
      TabularPropPhi(RandomTabularMdp(S, A, gamma, rng), TabularPolicyUpdate::kExactPolicyIteration,
                     lambda, CategoricalKL::kReverse, cost);
  const MatrixXd pi_star = phi.FixedPointOfT();
  const MatrixXd nu = RandomPolicy(phi.mdp, rng);  // ν(a*|s) < 1 almost surely
  const double gap = MaxStateTV(phi.Apply(pi_star, nu, eta), pi_star);
  double predicted = 0.0;  // (R2): TV(M[δ_a*], δ_a*) = 1 − min(1, max(ν_a*, λ/c))
  for (Eigen::Index s = 0; s < S; ++s) {
    Eigen::Index a = 0;
    pi_star.row(s).maxCoeff(&a);
    predicted = std::max(predicted, 1.0 - std::min(1.0, std::max(nu(s, a), lambda / cost)));
  }
  RC_ASSERT(std::abs(gap - eta * predicted) <= 1e-14);
  RC_ASSERT((gap <= 1e-15) == (lambda >= cost));
}

RC_GTEST_PROP(TabularFixedPoint, EmaMemoryLeadsBackToPiStarAcrossStatesItMovesIt, ()) {
  const std::uint64_t seed =
      *rc::gen::resize(rc::kNominalSize, rc::gen::inRange<std::uint64_t>(0, 1u << 30));
  const int S = *IntInRange(2, 5), A = *IntInRange(2, 4);
  const double gamma = *DoubleInRange(0.0, 0.95);
  const double lambda = *PowerOfTenInRange(-1.0, 1.0), eta = *DoubleInRange(0.05, 0.9);
  const double beta = *DoubleInRange(0.1, 1.0);
  RC_LOG() << std::setprecision(17) << "seed=" << seed << " S=" << S << " A=" << A
           << " gamma=" << gamma << " lambda=" << lambda << " eta=" << eta << " beta=" << beta;
  Rng rng(seed);
  const TabularJointOperator phi = TabularPropPhi(
      RandomTabularMdp(S, A, gamma, rng), TabularPolicyUpdate::kSoftPolicyIteration, lambda);
  const MatrixXd pi_star = phi.FixedPointOfT();
  TabularMemory ema;
  ema.kind = TabularMemory::Kind::kEma;
  ema.initial = RandomPolicy(phi.mdp, rng);
  ema.beta = beta;
  const TabularMixingTrace trace = IterateTabularMixing(
      phi, pi_star, pi_star, ema, [eta](int) { return eta; }, 4000, 1e-14);
  RC_ASSERT(trace.last_step <= 1e-10);
  RC_ASSERT(trace.error.back() <= 1e-9);
  // Retrieved across states: (π*, e = π*) is a fixed point iff Wπ* = π*.
  MatrixXd features(S, 2);
  for (Eigen::Index s = 0; s < S; ++s)
    for (int j = 0; j < 2; ++j) features(s, j) = rng.Normal();
  const MatrixXd w = SimilarityKernel(features, 0.5);
  const MatrixXd retrieved = w * pi_star;
  const double gap = MaxStateTV(phi.Apply(pi_star, retrieved, eta), pi_star);
  if (MaxStateTV(retrieved, pi_star) > 1e-12) {
    RC_ASSERT(gap > 0.0);
  }
}

RC_GTEST_PROP(TabularFixedPoint, DecayingMixingErrorIsEtaTimesTheMemoryPull, ()) {
  const std::uint64_t seed =
      *rc::gen::resize(rc::kNominalSize, rc::gen::inRange<std::uint64_t>(0, 1u << 30));
  const int S = *IntInRange(1, 6), A = *IntInRange(2, 4);
  const double gamma = *DoubleInRange(0.0, 0.99);
  const double lambda = *PowerOfTenInRange(-2.0, 1.0), exponent = *DoubleInRange(0.3, 2.0);
  RC_LOG() << std::setprecision(17) << "seed=" << seed << " S=" << S << " A=" << A
           << " gamma=" << gamma << " lambda=" << lambda << " p=" << exponent;
  Rng rng(seed);
  const TabularJointOperator phi = TabularPropPhi(
      RandomTabularMdp(S, A, gamma, rng), TabularPolicyUpdate::kExactPolicyIteration, lambda);
  const MatrixXd pi_star = phi.FixedPointOfT();
  const MatrixXd nu = RandomPolicy(phi.mdp, rng);
  MatrixXd pi = pi_star;
  int checked = 0;
  for (int t = 0; t < 200; ++t) {
    const double eta = std::pow(t + 1.0, -exponent);
    const bool greedy_kept = MaxStateTV(phi.PolicyUpdate(pi), pi_star) == 0.0;
    const double pull = MaxStateTV(CategoricalMemoryOperator(pi, nu, phi.memory_options), pi_star);
    pi = phi.Apply(pi, nu, eta);
    if (!greedy_kept) continue;
    ++checked;
    // π_{t+1} = (1 − η_t)δ_{a*} + η_t M[π_t], so TV(π_{t+1}, π*) = η_t TV(M[π_t], π*) per state.
    RC_ASSERT(std::abs(MaxStateTV(pi, pi_star) - eta * pull) <= 1e-14);
  }
  RC_TAG(checked == 200 ? "greedy kept throughout" : "greedy changed at some step");
}

RC_GTEST_PROP(TabularFixedPoint, TwoActionModulusIsNotOneOverOnePlusLambda, ()) {
  const double nu1 = *DoubleInRange(0.01, 0.99), x = *DoubleInRange(0.01, 0.99);
  const double lambda = *PowerOfTenInRange(-1.5, 1.5);
  const double cost = *rc::gen::element(1.0, std::numbers::ln2);
  RC_LOG() << std::setprecision(17) << "nu1=" << nu1 << " x=" << x << " lambda=" << lambda
           << " cost=" << cost;
  CategoricalMemoryOptions o;
  o.lambda_prox = lambda;
  o.cost = cost;
  const VectorXd nu = (VectorXd(2) << nu1, 1.0 - nu1).finished();
  const VectorXd p = CategoricalMemoryStep((VectorXd(2) << x, 1.0 - x).finished(), nu, o);
  RC_PRE(p(0) > nu1 + 1e-9);  // the piece I+ = {1}, I− = {2}
  // Stationarity on the piece: p₁ − x = −(c/λ)p₁(1 − p₁).
  RC_ASSERT(std::abs(p(0) - x + (cost / lambda) * p(0) * (1.0 - p(0))) <= 1e-13);
}

}  // namespace
}  // namespace mnemo::theory
