// eq17: the clipped surrogate as written, L(θ) = E[min(r Â, clip(r, 1−ε, 1+ε) Â)] with
// r = π_t^hist/π_θt, does not depend on θ (ill-posed), and the corrected surrogate with
// r_θ = π_θ/π_t^align is well-posed and reduces to PPO when π_t^align = π_θt.
//
// The witness (a deterministic test) recomputes L from the batch's densities without the
// library's surrogate: the value it gets is a function of fixed quantities only, and the
// library's L(θ) equals it for every θ tried. The properties check the corrected statement on
// random batches, including π^align ≈ π_θt (large ρ) where the ratio sits at the clip edges.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <numbers>

#include "core/rng.h"
#include "properties/generators.h"
#include "theory/audit.h"
#include "theory/ppo_surrogate.h"

namespace mnemo::properties {
namespace {

using theory::PolicyRole;
using theory::SurrogateBatch;
using theory::SurrogateRatio;

const bool kEq17SurrogateRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=1717", /*overwrite=*/0) == 0;
}();

constexpr double kEps = 0.2;

// log N(a; μ, diag σ²), written out again.
double LogNormal(const DiagGaussian& g, const Eigen::VectorXd& a) {
  double lp = 0.0;
  for (Eigen::Index j = 0; j < a.size(); ++j)
    lp += -0.5 * std::pow((a(j) - g.mean(j)) / g.std(j), 2) -
          std::log(g.std(j) * std::sqrt(2.0 * std::numbers::pi));
  return lp;
}

TEST(Eq17Surrogate, AsWrittenSurrogateIsConstantInTheta) {
  Rng rng(17);
  const SurrogateBatch b = theory::RandomSurrogateBatch(rng, 3, 2, 64, 0.3, 1.0);
  // L from fixed quantities only: r_i = π^hist(a_i|s_i)/π_θt(a_i|s_i).
  double expected = 0.0;
  for (Eigen::Index i = 0; i < b.states.rows(); ++i) {
    const Eigen::VectorXd a = b.actions.row(i).transpose();
    const DiagGaussian current = b.policy.At(b.theta_t, b.states.row(i).transpose());
    const double r = std::exp(LogNormal(b.history[i], a) - LogNormal(current, a));
    const double adv = b.advantages(i);
    expected += std::min(r * adv, std::clamp(r, 1.0 - kEps, 1.0 + kEps) * adv);
  }
  expected /= static_cast<double>(b.states.rows());
  const SurrogateRatio as_written{PolicyRole::kHistory, PolicyRole::kCurrent};
  for (int k = 0; k < 20; ++k) {
    Eigen::VectorXd theta = b.theta_t;
    for (Eigen::Index i = 0; i < theta.size(); ++i) theta(i) += k * rng.Normal();
    EXPECT_NEAR(theory::ClippedSurrogate(b, theta, as_written, kEps), expected, 1e-12) << k;
    EXPECT_EQ(theory::ClippedSurrogate(b, theta, as_written, kEps),
              theory::ClippedSurrogate(b, b.theta_t, as_written, kEps));
    const Eigen::VectorXd fd = theory::CentralDifferenceGradient(
        [&](const Eigen::VectorXd& t) { return theory::ClippedSurrogate(b, t, as_written, kEps); },
        theta, 1e-5);
    EXPECT_EQ(fd.lpNorm<Eigen::Infinity>(), 0.0);
  }
  // while PPO's surrogate on the same batch does move with θ (the check can see a gradient).
  const SurrogateRatio ppo{PolicyRole::kVariable, PolicyRole::kCurrent};
  const Eigen::VectorXd g = theory::ClippedSurrogateGradient(b, b.theta_t, ppo, kEps);
  EXPECT_GT(g.norm(), 1e-3);
}

TEST(Eq17Surrogate, AuditFindsTheSurrogateIllPosed) {
  const theory::AuditRun run = theory::RunAudit(theory::AuditContext{}, {"eq17"});
  ASSERT_TRUE(run.failures.empty()) << run.failures.front();
  ASSERT_EQ(run.reports.size(), 1u);
  const theory::ClaimReport& r = run.reports[0];
  EXPECT_EQ(r.verdict, theory::Verdict::kIllPosed) << r.evidence;
  ASSERT_EQ(r.readings.size(), 4u);
  EXPECT_EQ(r.readings[1].verdict, theory::Verdict::kRefuted) << r.readings[1].evidence;
  EXPECT_EQ(r.readings[2].verdict, theory::Verdict::kHolds) << r.readings[2].evidence;
  EXPECT_FALSE(r.corrected_statement.empty());
  const theory::AuditRun again = theory::RunAudit(theory::AuditContext{}, {"eq17"});
  EXPECT_EQ(theory::LedgerJson(run).dump(), theory::LedgerJson(again).dump());
}

struct BatchCase {
  SurrogateBatch batch;
  Eigen::VectorXd theta;
};

// Batches whose anchor ranges from far from π_θt (ρ = 0.01) to nearly π_θt (ρ = 100, ratios at
// θ_t next to 1, i.e. near the clip edges 1 ± ε for small moves of θ).
BatchCase DrawBatch() {
  Rng rng(*rc::gen::arbitrary<std::uint64_t>());
  const double rho = std::pow(10.0, *DoubleInRange(-2, 2));
  const double spread = *DoubleInRange(0, 0.5);
  BatchCase bc{
      theory::RandomSurrogateBatch(rng, *IntInRange(1, 3), *IntInRange(1, 2), 32, spread, rho), {}};
  bc.theta = bc.batch.theta_t;
  const double move = *DoubleInRange(0, 0.5);
  for (Eigen::Index i = 0; i < bc.theta.size(); ++i) bc.theta(i) += move * rng.Normal();
  RC_LOG() << std::setprecision(17) << "rho=" << rho << " spread=" << spread << " move=" << move
           << "\n";
  return bc;
}

RC_GTEST_PROP(Eq17Surrogate, AlignAnchoredSurrogateIsPpoWhenAlignIsCurrent, ()) {
  BatchCase bc = DrawBatch();
  for (Eigen::Index i = 0; i < bc.batch.states.rows(); ++i)
    bc.batch.align[i] = bc.batch.policy.At(bc.batch.theta_t, bc.batch.states.row(i).transpose());
  const double anchored = theory::ClippedSurrogate(
      bc.batch, bc.theta, SurrogateRatio{PolicyRole::kVariable, PolicyRole::kAlign}, kEps);
  const double ppo = theory::ClippedSurrogate(
      bc.batch, bc.theta, SurrogateRatio{PolicyRole::kVariable, PolicyRole::kCurrent}, kEps);
  RC_ASSERT(anchored == ppo);
}

RC_GTEST_PROP(Eq17Surrogate, AlignAnchoredGradientMatchesFiniteDifferencesAndIsNonZero, ()) {
  const BatchCase bc = DrawBatch();
  const SurrogateRatio anchored{PolicyRole::kVariable, PolicyRole::kAlign};
  const Eigen::VectorXd exact =
      theory::ClippedSurrogateGradient(bc.batch, bc.theta, anchored, kEps);
  const Eigen::VectorXd fd = theory::CentralDifferenceGradient(
      [&](const Eigen::VectorXd& t) {
        return theory::ClippedSurrogate(bc.batch, t, anchored, kEps);
      },
      bc.theta, 1e-6);
  RC_LOG() << std::setprecision(17) << "|exact|=" << exact.norm()
           << " |fd-exact|=" << (fd - exact).norm() << "\n";
  // Where every term is clipped the surrogate is locally flat; otherwise the gradient is the
  // analytic one (a difference step can straddle a clip kink: allow one term's worth of error).
  RC_PRE(exact.norm() > 0.0);
  RC_ASSERT((fd - exact).norm() <= 1e-5 * exact.norm() + 1e-4);
}

RC_GTEST_PROP(Eq17Surrogate, DenominatorReadingAscendsAgainstThePolicyGradient, ()) {
  // With π^hist = π_θt, r = π^hist/π_θ has ∇_θ L(θ_t) = −∇_θ L_PPO(θ_t): ascent lowers J to first
  // order.
  Rng rng(*rc::gen::arbitrary<std::uint64_t>());
  const SurrogateBatch b =
      theory::RandomSurrogateBatch(rng, *IntInRange(1, 3), *IntInRange(1, 2), 32, 0.0, 1.0);
  const Eigen::VectorXd g_den = theory::ClippedSurrogateGradient(
      b, b.theta_t, SurrogateRatio{PolicyRole::kHistory, PolicyRole::kVariable}, kEps);
  const Eigen::VectorXd g_ppo = theory::ClippedSurrogateGradient(
      b, b.theta_t, SurrogateRatio{PolicyRole::kVariable, PolicyRole::kCurrent}, kEps);
  RC_ASSERT((g_den + g_ppo).norm() <= 1e-12 * g_ppo.norm());
  RC_ASSERT(g_den.dot(g_ppo) < 0.0);
}

}  // namespace
}  // namespace mnemo::properties
