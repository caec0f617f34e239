// Claim eq17 — §4.2: "We then use π_t^align(·|s_t) as a memory-informed reference in standard
// stochastic policy optimisation. For PPO, this yields the clipped surrogate objective
//   max_θ L(θ) = E_Bt[ min( π_t^hist(a_t|s_t)/π_θt(a_t|s_t) Â(s_t, a_t),
//                           clip(π_t^hist(a_t|s_t)/π_θt(a_t|s_t), 1 − ε, 1 + ε) Â(s_t, a_t) ) ]
//                           (17)
// where π_t^align plays the role of a conservative, experience-shaped anchor distribution."
//
// Readings (proofs_notes/eq17.md), on a linear-Gaussian policy π_θ(·|s) = N(Ws + b, diag e^{2ℓ}):
//   R1 as written, r = π_t^hist/π_θt: both are fixed at iteration t, so L does not depend on θ —
//      L(θ) is constant, ∇_θ L ≡ 0 and "max_θ" is degenerate (ill-posed);
//   R2 π_θt read as the variable, r = π_t^hist/π_θ: well-posed, but ∂r/∂θ = −r ∇log π_θ, so its
//      ascent direction is minus the policy gradient when π^hist = π_θt (refuted as a PPO
//      surrogate: ascent lowers the first-order estimate of J);
//   R3 the text's anchor, r = π_θ/π_t^align: well-posed, non-zero gradient, and exactly PPO when
//      π^align = π_θt (the corrected statement);
//   R4 PPO, r = π_θ/π_θt (control: the finite differences do see a gradient).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/rng.h"
#include "theory/claim.h"
#include "theory/claim_sampling.h"
#include "theory/claim_seed.h"
#include "theory/ppo_surrogate.h"

namespace mnemo::theory {
namespace {

constexpr double kEpsClip = 0.2;  // eps_clip, PPO's default
constexpr double kFiniteDifferenceStep = 1e-5;

// A batch of 64 samples at iteration t (theory/ppo_surrogate.h): batch 0 has π^hist = π_θt (a
// memory holding only the current policy), the others a historical θ_h = θ_t + N(0, 0.3² I).
SurrogateBatch DrawBatch(Rng& rng, int n, bool hist_is_current, double rho) {
  return RandomSurrogateBatch(rng, 3, 2, n, hist_is_current ? 0.0 : 0.3, rho);
}

Eigen::VectorXd FiniteDifference(const SurrogateBatch& b,
                                 const Eigen::VectorXd& theta,
                                 SurrogateRatio ratio) {
  return CentralDifferenceGradient(
      [&](const Eigen::VectorXd& t) { return ClippedSurrogate(b, t, ratio, kEpsClip); }, theta,
      kFiniteDifferenceStep);
}

const SurrogateRatio kAsWritten{PolicyRole::kHistory, PolicyRole::kCurrent};
const SurrogateRatio kDenominatorVariable{PolicyRole::kHistory, PolicyRole::kVariable};
const SurrogateRatio kAlignAnchor{PolicyRole::kVariable, PolicyRole::kAlign};
const SurrogateRatio kPpo{PolicyRole::kVariable, PolicyRole::kCurrent};

ClaimReport AuditEq17(const AuditContext& ctx) {
  ClaimReport report;
  report.id = "eq17";
  report.title = "§4.2 eq. 17: the clipped PPO surrogate with the memory anchor";
  report.statement =
      "max_θ L(θ) = E_Bt[min(π_t^hist(a_t|s_t)/π_θt(a_t|s_t) Â(s_t,a_t), clip(π_t^hist(a_t|s_t)/"
      "π_θt(a_t|s_t), 1−ε, 1+ε) Â(s_t,a_t))] (eq. 17), \"where π_t^align plays the role of a "
      "conservative, experience-shaped anchor distribution\".";
  report.tests = {"properties/eq17_surrogate_prop.cc"};

  Rng rng(ctx.seed + claim_seed::kEq17);
  const int n_batches = ctx.Cases(8, 100);
  const int n_thetas = ctx.Cases(12, 60);
  const int n_samples = 64;

  ReadingReport r1{"R1 as written: r = π_t^hist/π_θt (θ appears only under max_θ)", Verdict::kHolds,
                   "", std::nullopt};
  ReadingReport r2{"R2 π_θt read as the variable: r = π_t^hist/π_θ", Verdict::kHolds, "",
                   std::nullopt};
  ReadingReport r3{"R3 the anchor of the text: r = π_θ/π_t^align", Verdict::kHolds, "",
                   std::nullopt};
  ReadingReport r4{"R4 PPO (control): r = π_θ/π_θt", Verdict::kHolds, "", std::nullopt};

  double r1_range = 0.0, r1_grad = 0.0;  // max over batches of range L and |∇L|_∞
  double r4_min_grad = std::numeric_limits<double>::infinity();  // FD sees PPO's gradient
  double r2_worst_cos = 1.0;                                     // cos(∇L_R2, ∇L_PPO) at θ_t
  int r2_negative = 0;
  double r3_min_grad = std::numeric_limits<double>::infinity(), r3_ppo_gap = 0.0;
  double r3_fd_gap = 0.0, r2_fd_gap = 0.0;  // |FD − analytic| / |analytic|
  for (int k = 0; k < n_batches; ++k) {
    const bool hist_is_current = k == 0;  // memory holding only the current policy
    const double rho = std::pow(10.0, 2.0 * rng.Uniform01() - 1.0);
    const SurrogateBatch b = DrawBatch(rng, n_samples, hist_is_current, rho);

    // R1: L at θ_t and at random θ, and the finite-difference gradient at each.
    const double l_t = ClippedSurrogate(b, b.theta_t, kAsWritten, kEpsClip);
    double lo = l_t, hi = l_t;
    for (int m = 0; m <= n_thetas; ++m) {
      Eigen::VectorXd theta = b.theta_t;
      if (m > 0)
        for (int i = 0; i < theta.size(); ++i) theta(i) += rng.Normal();
      const double l = ClippedSurrogate(b, theta, kAsWritten, kEpsClip);
      lo = std::min(lo, l);
      hi = std::max(hi, l);
      r1_grad = std::max(r1_grad, FiniteDifference(b, theta, kAsWritten).lpNorm<Eigen::Infinity>());
    }
    r1_range = std::max(r1_range, hi - lo);
    if (k == 0) {
      Witness w;
      w.values = {{"theta_t", claim_sampling::VectorJson(b.theta_t)},
                  {"L_at_theta_t", l_t},
                  {"min_L_over_thetas", lo},
                  {"max_L_over_thetas", hi},
                  {"thetas_tried", n_thetas + 1}};
      w.lhs = hi - lo;
      w.rhs = 0.0;
      w.relation = ">";
      w.note = "max_theta L - min_theta L over the thetas tried; maximising needs it > 0";
      r1.counterexample = w;
    }

    // R4 (control) and R2 at θ_t.
    const Eigen::VectorXd g_ppo = FiniteDifference(b, b.theta_t, kPpo);
    r4_min_grad = std::min(r4_min_grad, g_ppo.norm());
    const Eigen::VectorXd g_r2 = FiniteDifference(b, b.theta_t, kDenominatorVariable);
    const Eigen::VectorXd g_r2_exact =
        ClippedSurrogateGradient(b, b.theta_t, kDenominatorVariable, kEpsClip);
    r2_fd_gap = std::max(r2_fd_gap, (g_r2 - g_r2_exact).norm() / g_r2_exact.norm());
    const double inner = g_r2.dot(g_ppo);
    const double cos = inner / (g_r2.norm() * g_ppo.norm());
    // Finite-difference error of each gradient: O(h²) ≲ 1e-8 of its norm here (checked against
    // the analytic gradient above), so a negative inner product beyond that is genuine.
    const double tol = 1e-6 * g_r2.norm() * g_ppo.norm();
    if (inner < -tol) ++r2_negative;
    if (cos < r2_worst_cos) {
      r2_worst_cos = cos;
      if (inner < -tol) {
        r2.verdict = Verdict::kRefuted;
        Witness w;
        w.values = {{"hist_is_current", hist_is_current},
                    {"theta_t", claim_sampling::VectorJson(b.theta_t)},
                    {"grad_L_R2", claim_sampling::VectorJson(g_r2)},
                    {"grad_L_PPO", claim_sampling::VectorJson(g_ppo)},
                    {"cos", cos},
                    {"batch_seed_note", "batch k = 0 of the eq17 stream"}};
        w.lhs = inner;
        w.rhs = 0.0;
        w.relation = ">=";
        w.note =
            "<grad L_R2, grad L_PPO> at theta_t: an ascent surrogate of PPO must not point against "
            "the policy gradient";
        r2.counterexample = w;
      }
    }

    // R3: the gradient at θ_t is non-zero, matches the analytic one, and with π^align = π_θt
    // R3 is PPO exactly.
    const Eigen::VectorXd g_r3 = FiniteDifference(b, b.theta_t, kAlignAnchor);
    const Eigen::VectorXd g_r3_exact =
        ClippedSurrogateGradient(b, b.theta_t, kAlignAnchor, kEpsClip);
    r3_min_grad = std::min(r3_min_grad, g_r3.norm());
    r3_fd_gap = std::max(r3_fd_gap, (g_r3 - g_r3_exact).norm() / g_r3_exact.norm());
    SurrogateBatch anchored_at_current = b;
    for (int i = 0; i < n_samples; ++i)
      anchored_at_current.align[i] = b.policy.At(b.theta_t, b.states.row(i).transpose());
    for (int m = 0; m < 4; ++m) {
      Eigen::VectorXd theta = b.theta_t;
      for (int i = 0; i < theta.size(); ++i) theta(i) += 0.2 * rng.Normal();
      r3_ppo_gap =
          std::max(r3_ppo_gap,
                   std::abs(ClippedSurrogate(anchored_at_current, theta, kAlignAnchor, kEpsClip) -
                            ClippedSurrogate(b, theta, kPpo, kEpsClip)));
    }
  }

  // R1 is ill-posed iff L is exactly constant with an exactly zero gradient, while the same
  // finite differences see PPO's gradient (so they could have seen one).
  const bool control_sees_gradient = r4_min_grad > 1e-6;
  r1.verdict = (r1_range == 0.0 && r1_grad == 0.0 && control_sees_gradient) ? Verdict::kIllPosed
                                                                            : Verdict::kHolds;
  if (r1.verdict != Verdict::kIllPosed) r1.counterexample.reset();
  r1.evidence = fmt::format(
      "{} batches × {} θ (θ_t and θ_t + N(0, I)): max range of L = {:.3g}, max |∇L|_∞ by central "
      "differences = {:.3g} (PPO's ‖∇L‖ on the same batches ≥ {:.3g})",
      n_batches, n_thetas + 1, r1_range, r1_grad, r4_min_grad);
  r2.evidence = fmt::format(
      "{} batches at θ_t: ⟨∇L_R2, ∇L_PPO⟩ < 0 in {}; worst cos = {:.6f} (−1 when π^hist = π_θt); "
      "FD vs analytic gradient ≤ {:.2g}",
      n_batches, r2_negative, r2_worst_cos, r2_fd_gap);
  r3.verdict = (r3_min_grad > 1e-6 && r3_ppo_gap == 0.0) ? Verdict::kHolds : Verdict::kRefuted;
  r3.evidence = fmt::format(
      "{} batches: min ‖∇L_R3(θ_t)‖ = {:.3g} (> 0), FD vs analytic ≤ {:.2g}; with π^align = π_θt, "
      "max |L_R3 − L_PPO| over random θ = {:.3g} (0 = PPO exactly)",
      n_batches, r3_min_grad, r3_fd_gap, r3_ppo_gap);
  r4.verdict = control_sees_gradient ? Verdict::kHolds : Verdict::kRefuted;
  r4.evidence = fmt::format("min ‖∇L_PPO(θ_t)‖ over {} batches = {:.3g}", n_batches, r4_min_grad);

  report.readings = {r1, r2, r3, r4};
  if (r1.verdict == Verdict::kIllPosed) {
    report.verdict = Verdict::kIllPosed;
    report.counterexample = r1.counterexample;
    report.corrected_statement =
        "Put the variable policy in the ratio and π_t^align in the denominator, as the text "
        "describes: max_θ L(θ) = E_Bt[min(r_θ Â, clip(r_θ, 1−ε, 1+ε) Â)], r_θ = "
        "π_θ(a_t|s_t)/π_t^align(a_t|s_t) (exactly PPO when π_t^align = π_θt). Equivalent intent "
        "with an unbiased ratio: PPO's r_θ = π_θ/π_θt plus a penalty −c KL(π_θ ‖ π_t^align).";
  } else {
    report.verdict = Verdict::kHolds;
  }
  report.evidence = fmt::format(
      "as written L(θ) is constant (range {:.3g}, ∇L = {:.3g} over {} θ × {} batches, while PPO's "
      "‖∇L‖ ≥ {:.3g}): ill-posed; r = π^hist/π_θ points against the policy gradient (cos {:.3f}); "
      "r = π_θ/π^align is well-posed and = PPO at π^align = π_θt",
      r1_range, r1_grad, n_thetas + 1, n_batches, r4_min_grad, r2_worst_cos);
  return report;
}

}  // namespace

MNEMO_REGISTER_CLAIM("eq17", AuditEq17);

}  // namespace mnemo::theory
