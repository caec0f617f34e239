// The abstract's claim: the Wasserstein–KL alignment operator Φ_η = (1−η)T + ηM_π "preserves the
// optimal Bellman fixed point" π* (Tπ* = π*).
//
// Refuted for constant η and a memory ν ≠ π* (deterministic witness below, both KL directions).
// Corrected statement (properties):
//   W̄₂(Φ_η π*, π*) = η W̄₂(M_π[π*], π*) exactly (interpolation reading), and M_π[π*] = π* iff
//   ν = π*: positive for every ν ≠ π* and every λ > 0, zero for the consistent memory ν = π*.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <iomanip>

#include "core/rng.h"
#include "properties/generators.h"
#include "reference/gaussian_prox.h"
#include "theory/gaussian_policy_family.h"
#include "theory/memory_operator.h"

namespace mnemo::theory {
namespace {

using properties::DoubleInRange;

const bool kFixedPointRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=4714", /*overwrite=*/0) == 0;
}();

using ::mnemo::properties::PowerOfTenInRange;

GaussianPolicyTable OneState(double m, double s) {
  return GaussianPolicyTable::OneDimensional(Eigen::VectorXd::Constant(1, m),
                                             Eigen::VectorXd::Constant(1, s));
}

TEST(FixedPointWitness, JointOperatorMovesPiStarForAMemoryDifferentFromIt) {
  // π* = N(0, 1), ν = N(1, 1), λ = 1, η = 0.5, γ_T = 0.8. Forward: M_π[π*] = N(m*, s*) with m* =
  // (2·1·1 + 1·0)/(2 + 1) = 2/3 and s* = 1 (s_h = s_a = 1), so W̄₂(Φπ*, π*) = 0.5 · 2/3 = 1/3.
  const JointOperator forward{TargetContraction(OneState(0.0, 1.0), 0.8), OneState(1.0, 1.0), 1.0,
                              ProxKL::kForward};
  const GaussianPolicyTable& target = forward.policy_operator.target();
  EXPECT_NEAR(StateAveragedW2(forward.Apply(target, 0.5), target), 1.0 / 3.0, 1e-15);
  const JointOperator reverse{forward.policy_operator, forward.memory, 1.0, ProxKL::kReverse};
  EXPECT_GT(StateAveragedW2(reverse.Apply(target, 0.5), target), 0.1);
}

// W̄₂(Φ_η π*, π*) = η W̄₂(M[π*], π*), and it vanishes iff ν = π*: near the boundary, ν a tiny
// perturbation of π* (1e-6 relative) still moves π*, by at least η times a positive fraction of
// W̄₂(ν, π*) (the prox's own pull toward ν).
RC_GTEST_PROP(FixedPoint, PiStarIsFixedExactlyWhenTheMemoryIsConsistent, ()) {
  const std::uint64_t seed =
      *rc::gen::resize(rc::kNominalSize, rc::gen::inRange<std::uint64_t>(0, 1u << 30));
  const double lambda = *PowerOfTenInRange(-2.0, 2.0), eta = *DoubleInRange(1e-3, 1.0);
  const double offset = *rc::gen::oneOf(rc::gen::just(0.0), PowerOfTenInRange(-6.0, 0.0));
  const ProxKL dir = *rc::gen::element(ProxKL::kReverse, ProxKL::kForward);
  RC_LOG() << std::setprecision(17) << "seed=" << seed << " lambda=" << lambda << " eta=" << eta
           << " offset=" << offset << " kl=" << ToString(dir);
  Rng rng(seed);
  const GaussianPolicyTable target = RandomGaussianPolicyTable(2, 2, rng);
  GaussianPolicyTable memory = target;  // ν = π* + offset · noise
  memory.mean += offset * Eigen::MatrixXd::Constant(2, 2, 1.0);
  memory.std *= std::exp(offset);
  const JointOperator phi{TargetContraction(target, 0.8), memory, lambda, dir};
  const double gap = StateAveragedW2(phi.Apply(target, eta), target);
  const double pull = StateAveragedW2(MemoryOperator(target, memory, lambda, dir), target);
  RC_ASSERT(std::abs(gap - eta * pull) <= 1e-14 * (1.0 + pull));
  if (offset == 0.0) {
    RC_ASSERT(gap <= 1e-14);
  } else {
    RC_ASSERT(gap > 0.0);
    RC_ASSERT(pull > 1e-3 * std::min(1.0, 1.0 / lambda) * offset);
  }
}

}  // namespace
}  // namespace mnemo::theory
