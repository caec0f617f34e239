// Audit of Lemma C.1 (App. C, "Contractivity of M_π up to retrieval error") and remark (ii), as
// the paper states them:
//   Under (B2)–(B5), for any two policies π, π',
//     W̄₂(M_π[π], M_π[π']) ≤ γ_M W̄₂(π, π') + c₁ ε_t,   γ_M = 1/(1 + λ) < 1,
//   M_π[π](·|s) ∈ argmin_{π'(·|s) ∈ G(A)} W₂²(π'(·|s), ν_t(·|s)) + λ KL(π(·|s) ‖ π'(·|s)).
//   Remark (ii): "larger λ makes M_π more contractive".
//
// The memory ν is one fixed Gaussian per state, so the aggregated distribution equals the ideal
// barycentre of the retrieved set (ν_t = B_t, ε_t = 0 in eq. 22) and the bound reads
// W̄₂(M[π], M[π']) ≤ W̄₂(π, π')/(1 + λ) whatever c₁ is. The anchor π varies, ν does not.
//
// Readings: the reverse KL of App. C (as written) and the forward KL of eq. 15; for the reverse,
// also anchors straddling a tie of its two local minima (reference/gaussian_prox.h); remark (ii).
// The corrected statement (the true local modulus ‖J v‖ from the anchor Jacobian J of
// theory/memory_operator.h) is checked against finite differences of the reference prox.
#include <fmt/format.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "core/rng.h"
#include "reference/gaussian_prox.h"
#include "reference/gaussian_w2.h"
#include "theory/appendix_c_common.h"
#include "theory/claim.h"
#include "theory/claim_seed.h"
#include "theory/gaussian_policy_family.h"
#include "theory/memory_operator.h"

namespace mnemo::theory {
namespace {

using appendix_c::OneState;
using appendix_c::PolicyJson;
using appendix_c::RelativeExcess;
using appendix_c::Violates;

struct PairCase {
  GaussianPolicyTable memory;    // ν
  GaussianPolicyTable pi;        // π (anchor)
  GaussianPolicyTable pi_prime;  // π' (anchor)
  double lambda = 1.0;           // λ
  std::string family;            // how the case was built
};

struct PairValue {
  double lhs = 0.0, rhs = 0.0;
  GaussianPolicyTable m_pi, m_pi_prime;
};

PairValue EvaluateC1(const PairCase& c, ProxKL direction) {
  PairValue v;
  v.m_pi = MemoryOperator(c.pi, c.memory, c.lambda, direction);              // M_π[π]
  v.m_pi_prime = MemoryOperator(c.pi_prime, c.memory, c.lambda, direction);  // M_π[π']
  v.lhs = StateAveragedW2(v.m_pi, v.m_pi_prime);                 // W̄₂(M[π], M[π'])
  v.rhs = StateAveragedW2(c.pi, c.pi_prime) / (1.0 + c.lambda);  // γ_M W̄₂(π, π') + c₁ · 0
  return v;
}

Witness MakeC1Witness(const PairCase& c, ProxKL direction, const PairValue& v) {
  Witness w;
  w.values = {{"kl", ToString(direction)},
              {"lambda_prox", c.lambda},
              {"gamma_M", 1.0 / (1.0 + c.lambda)},
              {"eps_retrieval", 0.0},
              {"state_distribution", "uniform"},
              {"memory_nu", PolicyJson(c.memory)},
              {"pi", PolicyJson(c.pi)},
              {"pi_prime", PolicyJson(c.pi_prime)},
              {"M_pi", PolicyJson(v.m_pi)},
              {"M_pi_prime", PolicyJson(v.m_pi_prime)},
              {"family", c.family}};
  w.lhs = v.lhs;
  w.rhs = v.rhs;
  w.relation = "<=";
  w.note =
      "lhs = W̄₂(M_π[π], M_π[π']); rhs = W̄₂(π, π')/(1 + λ) + c₁ε_t with ε_t = 0 (ν is one fixed "
      "Gaussian per state, so ν_t = B_t); W₂² = Δμ² + Δσ² per coordinate";
  return w;
}

// The clean instance: ν = N(0.5, 0.7²), π = N(0, 1), π' = N(1, 1), λ = 10 (a mean shift).
PairCase CleanCase() {
  return {OneState(0.5, 0.7), OneState(0.0, 1.0), OneState(1.0, 1.0), 10.0, "clean mean shift"};
}

std::vector<PairCase> BuildC1Cases(const AuditContext& context, Rng& rng) {
  std::vector<PairCase> cases;
  for (const double lambda : appendix_c::kLambdaGrid) {
    // Mean shifts of the anchor (a = λ/(2s² + λ) → 1 as s → 0).
    for (const double s : {1.0, 0.1, 0.01})
      cases.push_back({OneState(0.5, 0.7), OneState(0.0, s), OneState(1.0, s), lambda,
                       fmt::format("mean shift, anchor std {}", s)});
    // Std shifts of a narrow anchor under a wide memory (the forward prox expands them).
    cases.push_back({OneState(0.0, 10.0), OneState(0.0, 0.1), OneState(0.0, 0.11), lambda,
                     "std shift, wide memory"});
    // Random 3-state, 2-D tables; π' = π perturbed at scale h ∈ [1e-5, 1].
    const int n = context.Cases(200, 2000);
    for (int k = 0; k < n; ++k) {
      const double mem_scale = std::pow(10.0, 2.0 * rng.Uniform01() - 1.5);
      const double pi_scale = std::pow(10.0, 2.0 * rng.Uniform01() - 1.5);
      PairCase c{RandomGaussianPolicyTable(3, 2, rng, 2.0, mem_scale),
                 RandomGaussianPolicyTable(3, 2, rng, 2.0, pi_scale),
                 {},
                 lambda,
                 "random"};
      const double h = std::pow(10.0, 5.0 * rng.Uniform01() - 5.0);
      c.pi_prime = c.pi;
      for (Eigen::Index s = 0; s < 3; ++s)
        for (Eigen::Index j = 0; j < 2; ++j) {
          c.pi_prime.mean(s, j) += h * rng.Normal();           // μ' = μ + h z
          c.pi_prime.std(s, j) *= std::exp(h * rng.Normal());  // σ' = σ e^{h z'} > 0
        }
      cases.push_back(std::move(c));
    }
  }
  return cases;
}

// One KL reading: every case, the worst ratio lhs/rhs, and a witness (the clean case if it
// violates the bound, otherwise the worst case found).
ReadingReport AuditDirection(ProxKL direction,
                             const std::vector<PairCase>& cases,
                             double* worst_ratio_out) {
  ReadingReport r;
  r.name = direction == ProxKL::kReverse ? "reverse KL(π ‖ π') (App. C as written)"
                                         : "forward KL(π' ‖ π) (eq. 15)";
  int violations = 0;
  double worst_ratio = 0.0, worst_excess = -std::numeric_limits<double>::infinity();
  std::size_t worst = 0;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const PairValue v = EvaluateC1(cases[i], direction);
    const double scale =
        appendix_c::ParameterScale({&cases[i].pi, &cases[i].pi_prime, &v.m_pi, &v.m_pi_prime});
    if (appendix_c::ViolatesWithFloor(v.lhs, v.rhs, scale)) ++violations;
    const double excess = RelativeExcess(v.lhs, v.rhs);
    if (excess > worst_excess) {
      worst_excess = excess;
      worst_ratio = v.lhs / v.rhs;
      worst = i;
    }
  }
  const PairCase clean = CleanCase();
  const PairValue clean_value = EvaluateC1(clean, direction);
  if (Violates(clean_value.lhs, clean_value.rhs)) {
    ++violations;
    r.counterexample = MakeC1Witness(clean, direction, clean_value);
  } else if (violations > 0) {
    r.counterexample = MakeC1Witness(cases[worst], direction, EvaluateC1(cases[worst], direction));
  }
  r.verdict = violations > 0 ? Verdict::kRefuted : Verdict::kHolds;
  *worst_ratio_out = worst_ratio;
  r.evidence = fmt::format(
      "{} anchor pairs (λ ∈ {{0.01, 0.1, 1, 10, 100}}, mean/std shifts and random 3-state 2-D "
      "tables): {} violate W̄₂(M[π],M[π']) ≤ W̄₂(π,π')/(1+λ) by > {:g} relative; worst ratio "
      "lhs/rhs = {:.6g} ({}, λ = {:g}); clean case λ = 10: {:.6g} vs {:.6g}",
      cases.size() + 1, violations, appendix_c::kRelativeTolerance, worst_ratio,
      cases[worst].family, cases[worst].lambda, clean_value.lhs, clean_value.rhs);
  return r;
}

// Reverse prox of hist N(0, 0.03²) with anchor N(m_a, 0.15²), λ = 44: the global minimiser jumps
// between a narrow branch (s* ≈ 0.15) and a wide one (s* > 1) as m_a crosses about −16.82
// (reference/gaussian_prox.h). Bisection on m_a brackets the tie to 2e-9.
ReadingReport AuditTie() {
  ReadingReport r;
  r.name = "reverse KL: anchors straddling a tie of the two local minima";
  const double lambda = 44.0, anchor_std = 0.15;
  const GaussianPolicyTable memory = OneState(0.0, 0.03);
  const auto prox = [&](double m_a) {
    return MemoryOperator(OneState(m_a, anchor_std), memory, lambda, ProxKL::kReverse);
  };
  double lo = -16.8, hi = -16.84;  // lo: narrow branch; hi: wide branch
  if (!(prox(lo).std(0, 0) < 1.0 && prox(hi).std(0, 0) > 1.0)) {
    r.verdict = Verdict::kHolds;
    r.evidence = "no change of branch found between the anchor means -16.8 and -16.84";
    return r;
  }
  for (int it = 0; it < 60 && std::abs(hi - lo) > 2e-9; ++it) {
    const double mid = 0.5 * (lo + hi);
    (prox(mid).std(0, 0) < 1.0 ? lo : hi) = mid;
  }
  const GaussianPolicyTable pi = OneState(lo, anchor_std), pi_prime = OneState(hi, anchor_std);
  const PairCase c{memory, pi, pi_prime, lambda, "tie of the reverse prox"};
  const PairValue v = EvaluateC1(c, ProxKL::kReverse);
  const double anchor_gap = StateAveragedW2(pi, pi_prime);
  r.verdict = Violates(v.lhs, v.rhs) ? Verdict::kRefuted : Verdict::kHolds;
  if (r.verdict == Verdict::kRefuted) {
    r.counterexample = MakeC1Witness(c, ProxKL::kReverse, v);
    r.counterexample->note +=
        "; the two anchors differ by < 2e-9 in mean and straddle the tie between the narrow and "
        "the wide local minimum, so M_π is discontinuous in the anchor: no finite γ_M exists";
  }
  r.evidence = fmt::format(
      "bisection on the anchor mean: W̄₂(π,π') = {:.3g} but W̄₂(M[π],M[π']) = {:.6g} (prox "
      "stds {:.4g} and {:.4g}): ratio {:.3g}, against γ_M = 1/(1+λ) = {:.4g}",
      anchor_gap, v.lhs, v.m_pi.std(0, 0), v.m_pi_prime.std(0, 0), v.lhs / anchor_gap,
      1.0 / (1.0 + lambda));
  return r;
}

// Remark (ii): the local modulus of a mean shift of the anchor N(0, 1) under ν = N(0.5, 0.7²),
// h = 1e-6, for increasing λ. "More contractive" means a modulus that does not increase.
ReadingReport AuditRemarkTwo() {
  ReadingReport r;
  r.name = "remark (ii): larger λ makes M_π more contractive (γ_M = 1/(1+λ) decreasing)";
  const double h = 1e-6;
  const std::vector<double> lambdas = {0.1, 1.0, 10.0, 100.0, 1000.0};
  std::string table;
  bool refuted = false;
  for (const ProxKL direction : {ProxKL::kReverse, ProxKL::kForward}) {
    std::vector<double> modulus;
    for (const double lambda : lambdas) {
      const PairCase c{OneState(0.5, 0.7), OneState(0.0, 1.0), OneState(h, 1.0), lambda, ""};
      const PairValue v = EvaluateC1(c, direction);
      modulus.push_back(v.lhs / h);  // W₂(M[π], M[π'])/W₂(π, π')
    }
    table += fmt::format("{}{}: {:.6g}", table.empty() ? "" : "; ", ToString(direction),
                         fmt::join(modulus, ", "));
    for (std::size_t k = 0; k + 1 < lambdas.size(); ++k) {
      // Claimed: modulus(λ_{k+1}) ≤ modulus(λ_k).
      if (!refuted && Violates(modulus[k + 1], modulus[k])) {
        refuted = true;
        Witness w;
        w.values = {{"kl", ToString(direction)},
                    {"memory_nu", {{"mean", 0.5}, {"std", 0.7}}},
                    {"anchor", {{"mean", 0.0}, {"std", 1.0}}},
                    {"mean_shift_h", h},
                    {"lambda_small", lambdas[k]},
                    {"lambda_large", lambdas[k + 1]},
                    {"modulus_small_lambda", modulus[k]},
                    {"modulus_large_lambda", modulus[k + 1]}};
        w.lhs = modulus[k + 1];
        w.rhs = modulus[k];
        w.relation = "<=";
        w.note =
            "local modulus W₂(M[N(h,1)], M[N(0,1)])/h at the larger λ (lhs) and at the smaller λ "
            "(rhs): it increases with λ (towards 1, since M_π → the anchor as λ → ∞)";
        r.counterexample = w;
      }
    }
  }
  r.verdict = refuted ? Verdict::kRefuted : Verdict::kHolds;
  r.evidence = fmt::format("mean-shift modulus at λ = 0.1, 1, 10, 100, 1000 — {}", table);
  return r;
}

// The corrected statement: the local modulus in the direction v is ‖J v‖ with the anchor Jacobian
// J (closed form forward, implicit function theorem reverse); checked against central finite
// differences of the reference prox, and its supremum over the sample reported.
ReadingReport AuditCorrected(const AuditContext& context, Rng& rng) {
  ReadingReport r;
  r.name = "corrected: local modulus = ‖J v‖ (anchor Jacobian of theory/memory_operator.h)";
  const int n = context.Cases(1000, 10000);
  double worst_discrepancy = 0.0, sup_modulus[2] = {0.0, 0.0};
  int above_gamma[2] = {0, 0}, above_one[2] = {0, 0};
  for (int k = 0; k < n; ++k) {
    const double m_h = 2.0 * rng.Normal(), m_a = 2.0 * rng.Normal();
    const double s_h = std::pow(10.0, 2.5 * rng.Uniform01() - 1.5);
    const double s_a = std::pow(10.0, 2.5 * rng.Uniform01() - 1.5);
    const double lambda = std::pow(10.0, 4.0 * rng.Uniform01() - 2.0);
    const double theta = 2.0 * std::numbers::pi * rng.Uniform01();
    const Eigen::Vector2d dir(std::cos(theta), std::sin(theta));  // unit v in (m_a, s_a)
    const double h = 1e-6 * s_a;
    for (const ProxKL direction : {ProxKL::kReverse, ProxKL::kForward}) {
      const int d = direction == ProxKL::kReverse ? 0 : 1;
      const auto prox = [&](double sign) {
        return MemoryOperator(OneState(m_a + sign * h * dir(0), s_a + sign * h * dir(1)),
                              OneState(m_h, s_h), lambda, direction);
      };
      const GaussianPolicyTable plus = prox(1.0), minus = prox(-1.0);
      const Eigen::Vector2d fd((plus.mean(0, 0) - minus.mean(0, 0)) / (2.0 * h),
                               (plus.std(0, 0) - minus.std(0, 0)) / (2.0 * h));  // central FD
      const Eigen::Matrix2d jac = ProxAnchorJacobian(m_h, s_h, m_a, s_a, lambda, direction);
      const Eigen::Vector2d jv = jac * dir;                       // J v
      const double norm_j = jac.jacobiSvd().singularValues()(0);  // ‖J‖₂
      worst_discrepancy = std::max(worst_discrepancy, (fd - jv).norm() / std::max(1.0, norm_j));
      sup_modulus[d] = std::max(sup_modulus[d], norm_j);
      if (jv.norm() > (1.0 + 1e-9) / (1.0 + lambda)) ++above_gamma[d];
      if (norm_j > 1.0) ++above_one[d];
    }
  }
  // Agreement to 1e-5 (relative to max(1, ‖J‖)): h = 1e-6 s_a makes the truncation error O(h²)
  // and the rounding error ~1e-15 |m|/h ≲ 1e-7.
  r.verdict = worst_discrepancy < 1e-5 ? Verdict::kHolds : Verdict::kRefuted;
  r.evidence = fmt::format(
      "{} random 1-D instances (λ ∈ [0.01, 100], stds ∈ [0.03, 10]): ‖FD − J v‖/max(1, ‖J‖) ≤ "
      "{:.2g}; ‖J v‖ > 1/(1+λ) in {} (reverse) / {} (forward) cases; ‖J‖ > 1 in {} / {}; sup ‖J‖ = "
      "{:.4g} (reverse), {:.4g} (forward)",
      n, worst_discrepancy, above_gamma[0], above_gamma[1], above_one[0], above_one[1],
      sup_modulus[0], sup_modulus[1]);
  return r;
}

ClaimReport AuditC1(const AuditContext& context) {
  Rng rng(context.seed + claim_seed::kC1);
  ClaimReport report;
  report.id = "C.1";
  report.title = "Lemma C.1: M_π contracts with γ_M = 1/(1+λ) up to the retrieval error";
  report.statement =
      "Under (B2)–(B5), for any two policies π, π': W̄₂(M_π[π], M_π[π']) ≤ γ_M W̄₂(π, π') + c₁ε_t, "
      "γ_M = 1/(1+λ) < 1, with M_π(·|s) ∈ argmin_{π'} W₂²(π'(·|s), ν_t(·|s)) + λ KL(π_t(·|s) ‖ "
      "π'(·|s)); remark (ii): larger λ makes M_π more contractive.";
  const std::vector<PairCase> cases = BuildC1Cases(context, rng);
  double worst_reverse = 0.0, worst_forward = 0.0;
  ReadingReport reverse = AuditDirection(ProxKL::kReverse, cases, &worst_reverse);
  ReadingReport forward = AuditDirection(ProxKL::kForward, cases, &worst_forward);
  ReadingReport tie = AuditTie();
  ReadingReport remark = AuditRemarkTwo();
  ReadingReport corrected = AuditCorrected(context, rng);

  report.verdict = appendix_c::CombineReadings({reverse.verdict, forward.verdict});
  report.counterexample = reverse.counterexample ? reverse.counterexample : forward.counterexample;
  report.evidence = fmt::format(
      "M_π on {} anchor pairs per KL direction, ν fixed (ε_t = 0): worst W̄₂(M[π],M[π']) / "
      "(W̄₂(π,π')/(1+λ)) = {:.4g} (reverse, {}), {:.4g} (forward, {}); a tie of the reverse prox: "
      "{}; remark (ii): {}; corrected modulus ‖J v‖ vs finite differences: {}",
      cases.size() + 1, worst_reverse, ToString(reverse.verdict), worst_forward,
      ToString(forward.verdict), ToString(tie.verdict), ToString(remark.verdict),
      ToString(corrected.verdict));
  if (report.verdict != Verdict::kHolds)
    report.corrected_statement =
        "No γ_M < 1 exists for any λ > 0. With ν fixed, per state and coordinate the anchor map "
        "(m_a, s_a) ↦ (m*, s*) has Jacobian J: forward (eq. 15) J = [[a, b], [0, e]], a = "
        "λ/(2s_a²+λ), b = 4λs_a(m_h−m_a)/(2s_a²+λ)², e = 2λx³/((2s_a²+λ)x²+λ), x = s*/s_a; reverse "
        "(App. C) J = −H⁻¹C (implicit function theorem) off the ties where M_π jumps. Hence "
        "W̄₂(M_π[π], M_π[π']) ≤ L_M W̄₂(π, π') with L_M = sup ‖J‖₂ over a convex set of anchors "
        "(and free of ties, reverse); L_M ≥ λ/(2σ_min²+λ) (exact for mean shifts with a common std "
        "σ, forward), which exceeds 1/(1+λ) iff λ > √2 σ_min and tends to 1 as λ → ∞ (remark (ii) "
        "is reversed); L_M can exceed 1 (std direction); the reverse M_π is not Lipschitz on any "
        "set containing a tie.";
  report.tests = {"properties/c1_anchor_modulus_prop.cc", "tests/theory/claim_c1_test.cc"};
  report.readings = {std::move(reverse), std::move(forward), std::move(tie), std::move(remark),
                     std::move(corrected)};
  return report;
}

}  // namespace

MNEMO_REGISTER_CLAIM("C.1", AuditC1);

}  // namespace mnemo::theory
