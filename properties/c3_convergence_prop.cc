// Theorem C.3 (App. C) and remarks (i), (iv): π_{t+1} = Φ_{η_t}π_t with Φ_η = (1−η)T + ηM_π (the
// parameter interpolation), T the fixture's contraction toward π* (modulus γ_T), M_π the prox
// toward a fixed memory ν ≠ π* anchored at π_t (ε_t = 0).
//
// The conclusion holds; the proof's step "Lemma C.2 with Tπ* = π*" does not (Φπ* ≠ π*,
// deterministic test). The corrected proof is the recursion
//   e_{t+1} ≤ (1−η_t)γ_T e_t + η_t W̄₂(M_π[π_t], π*) ≤ … ≤ U_t → 0,   e_t = W̄₂(π_t, π*),
// checked as a property on random instances (γ_T near 1, λ from 1e-2 to 1e2, both KL).
// Remark (i): for constant η the limit π_η satisfies r = η B_η/(1 − (1−η)γ_T) exactly, r =
// W̄₂(π_η, π*), B_η = W̄₂(M[π_η], π*) — an O(η) neighbourhood. Remark (iv) is refuted: KL-proximal
// PI fixes every deterministic policy.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <iomanip>
#include <limits>

#include "core/rng.h"
#include "properties/generators.h"
#include "theory/gaussian_policy_family.h"
#include "theory/memory_operator.h"
#include "theory/tabular_mdp.h"

namespace mnemo::theory {
namespace {

using properties::DoubleInRange;
using properties::IntInRange;

const bool kC3ConvergenceRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=4713", /*overwrite=*/0) == 0;
}();

// A seed for the instance's Rng, uniform at every size (gen::inRange is size-scaled).
rc::Gen<std::uint64_t> SeedGen() {
  return rc::gen::resize(rc::kNominalSize, rc::gen::inRange<std::uint64_t>(0, 1u << 30));
}

using ::mnemo::properties::PowerOfTenInRange;

TEST(C3ProofStep, JointOperatorMovesTheFixedPointOfT) {
  // W̄₂(Φ_η π*, π*) = η W̄₂(M_π[π*], π*) > 0 although Tπ* = π*: the proof's inequality
  // W̄₂(Φπ*, π*) ≤ ρ W̄₂(π*, π*) = 0 fails.
  Rng rng(31);
  for (const ProxKL dir : {ProxKL::kReverse, ProxKL::kForward}) {
    const GaussianPolicyTable target = RandomGaussianPolicyTable(3, 2, rng);
    const JointOperator phi{TargetContraction(target, 0.8), RandomGaussianPolicyTable(3, 2, rng),
                            1.0, dir};
    EXPECT_EQ(StateAveragedW2(phi.policy_operator.Apply(target), target), 0.0);  // Tπ* = π*
    const double memory_pull =
        StateAveragedW2(MemoryOperator(target, phi.memory, 1.0, dir), target);
    for (const double eta : {1.0, 0.5, 0.01}) {
      const double gap = StateAveragedW2(phi.Apply(target, eta), target);
      EXPECT_NEAR(gap, eta * memory_pull, 1e-14 * (1.0 + memory_pull)) << ToString(dir);
      EXPECT_GT(gap, 1e-4 * eta) << ToString(dir);
    }
  }
}

TEST(C3RemarkFour, KlProximalPolicyIterationFixesDistinctDeterministicPolicies) {
  // Two fixed points ⇒ d(Tπ₁, Tπ₂) = d(π₁, π₂) in every metric ⇒ no modulus γ_T < 1.
  Rng rng(32);
  const TabularMdp mdp = RandomTabularMdp(4, 3, 0.9, rng);
  const Eigen::MatrixXd pi1 = DeterministicPolicy(mdp, Eigen::VectorXi::Zero(4));
  const Eigen::MatrixXd pi2 = DeterministicPolicy(mdp, Eigen::VectorXi::Constant(4, 2));
  for (const double step : {0.1, 1.0, 10.0}) {
    EXPECT_EQ((KlProximalStep(mdp, pi1, step) - pi1).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ((KlProximalStep(mdp, pi2, step) - pi2).cwiseAbs().maxCoeff(), 0.0);
  }
  EXPECT_GT((pi1 - pi2).cwiseAbs().sum(), 0.0);
}

// The corrected proof of Theorem C.3 on random instances: the triangle-inequality recursion holds
// at every step and e_T ≤ U_T, U_{t+1} = (1−η_t)γ_T U_t + η_t B, B = max_t W̄₂(M[π_t], π*). With
// η_t → 0, U_t → 0 (so does e_t) whatever the memory and the KL direction.
RC_GTEST_PROP(C3Convergence, DiminishingStepIteratesObeyTheCorrectedRecursion, ()) {
  const std::uint64_t seed = *SeedGen();
  const double gamma_t = *rc::gen::oneOf(DoubleInRange(0.0, 0.9), DoubleInRange(0.99, 0.999));
  const double lambda = *PowerOfTenInRange(-2.0, 2.0), exponent = *DoubleInRange(0.51, 1.0);
  const ProxKL dir = *rc::gen::element(ProxKL::kReverse, ProxKL::kForward);
  RC_LOG() << std::setprecision(17) << "seed=" << seed << " gamma_T=" << gamma_t
           << " lambda=" << lambda << " exponent=" << exponent << " kl=" << ToString(dir);
  Rng rng(seed);
  const JointOperator phi{TargetContraction(RandomGaussianPolicyTable(2, 1, rng), gamma_t),
                          RandomGaussianPolicyTable(2, 1, rng, 2.0, 0.5), lambda, dir};
  const GaussianPolicyTable pi0 = RandomGaussianPolicyTable(2, 1, rng, 3.0, 2.0);
  const int steps = 400;
  const JointIterationTrace trace = IterateJointOperator(
      phi, pi0, [exponent](int t) { return std::pow(t + 1.0, -exponent); }, steps);
  const double b = *std::max_element(trace.memory_distance.begin(), trace.memory_distance.end());
  // e_t is a W̄₂ of parameter differences: known to ~eps · (1 + |parameters|) in absolute terms.
  double scale = 1.0;
  for (const GaussianPolicyTable* p : {&pi0, &phi.memory, &phi.policy_operator.target()})
    scale = std::max({scale, 1.0 + p->mean.cwiseAbs().maxCoeff(), 1.0 + p->std.maxCoeff()});
  const double round_off = 64.0 * std::numeric_limits<double>::epsilon() * scale;
  double u = trace.error[0];
  for (int t = 0; t < steps; ++t) {
    const double rhs =
        (1.0 - trace.eta[t]) * gamma_t * trace.error[t] + trace.eta[t] * trace.memory_distance[t];
    RC_ASSERT(trace.error[t + 1] <= rhs * (1.0 + 1e-12) + round_off);
    u = (1.0 - trace.eta[t]) * gamma_t * u + trace.eta[t] * b;
    RC_ASSERT(trace.error[t + 1] <= u * (1.0 + 1e-12) + round_off);
  }
}

// Remark (i): with constant η the iterates converge to π_η with r(η) = η B_η/(1 − (1−η)γ_T)
// (an identity at the fixed point), so r(η)/η ≤ B_η/(1 − γ_T).
RC_GTEST_PROP(C3Convergence, ConstantStepLimitSitsAtDistanceOrderEta, ()) {
  const std::uint64_t seed = *SeedGen();
  const double gamma_t = *DoubleInRange(0.0, 0.9), eta = *PowerOfTenInRange(-2.0, -0.3);
  const ProxKL dir = *rc::gen::element(ProxKL::kReverse, ProxKL::kForward);
  RC_LOG() << std::setprecision(17) << "seed=" << seed << " gamma_T=" << gamma_t << " eta=" << eta
           << " kl=" << ToString(dir);
  Rng rng(seed);
  const JointOperator phi{TargetContraction(RandomGaussianPolicyTable(2, 1, rng), gamma_t),
                          RandomGaussianPolicyTable(2, 1, rng, 2.0, 0.5), 1.0, dir};
  const JointIterationTrace trace = IterateJointOperator(
      phi, RandomGaussianPolicyTable(2, 1, rng), [eta](int) { return eta; }, 3000);
  const GaussianPolicyTable& limit = trace.last;
  // Remark (i) claims linear convergence: after 3000 steps the iterate is a fixed point.
  RC_ASSERT(StateAveragedW2(phi.Apply(limit, eta), limit) < 1e-12);
  const GaussianPolicyTable& target = phi.policy_operator.target();
  const double r = StateAveragedW2(limit, target);
  const double b = StateAveragedW2(MemoryOperator(limit, phi.memory, 1.0, dir), target);
  RC_ASSERT(std::abs(r - eta * b / (1.0 - (1.0 - eta) * gamma_t)) <= 1e-10 * (1.0 + r));
  RC_ASSERT(r / eta <= b / (1.0 - gamma_t) * (1.0 + 1e-10) + 1e-12);
}

}  // namespace
}  // namespace mnemo::theory
