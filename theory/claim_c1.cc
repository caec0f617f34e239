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
//
// Categorical reading (issue 15): a finite action set, W₂² = c·TV, M_π the exact categorical prox
// of theory/categorical_memory_operator.h; the modulus in TV and in the W₁ of the ordered action
// set against 1/(1+λ), both KL directions, and the corrected two-action modulus. Own stream
// (claim_seed::kC1Tabular).
#include <fmt/format.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "core/rng.h"
#include "reference/gaussian_prox.h"
#include "reference/gaussian_w2.h"
#include "theory/appendix_c_common.h"
#include "theory/categorical_memory_operator.h"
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

// --- Categorical reading (issue 15): a finite action set, W₂² = c·TV (the discrete metric, c = 1),
// M_π the exact categorical prox of theory/categorical_memory_operator.h. The distances between
// the two outputs are TV and the W₁ of the ordered action set {0, …, A−1} (ground metric |a − b|).

struct CategoricalPair {
  Eigen::VectorXd memory, pi, pi_prime;
  double lambda = 1.0;
};

struct CategoricalPairValue {
  double tv_lhs = 0.0, tv_rhs = 0.0, w1_lhs = 0.0, w1_rhs = 0.0;
  Eigen::VectorXd m_pi, m_pi_prime;
};

CategoricalMemoryOptions C1CategoricalOptions(double lambda, CategoricalKL direction) {
  CategoricalMemoryOptions o;
  o.lambda_prox = lambda;
  o.cost = 1.0;
  o.direction = direction;
  return o;
}

CategoricalPairValue EvaluateC1Categorical(const CategoricalPair& c, CategoricalKL direction) {
  const CategoricalMemoryOptions o = C1CategoricalOptions(c.lambda, direction);
  CategoricalPairValue v;
  v.m_pi = CategoricalMemoryStep(c.pi, c.memory, o);              // M_π[π]
  v.m_pi_prime = CategoricalMemoryStep(c.pi_prime, c.memory, o);  // M_π[π']
  v.tv_lhs = TotalVariation(v.m_pi, v.m_pi_prime);
  v.tv_rhs = TotalVariation(c.pi, c.pi_prime) / (1.0 + c.lambda);  // γ_M TV(π, π'), ε_t = 0
  v.w1_lhs = ActionW1(v.m_pi, v.m_pi_prime);
  v.w1_rhs = ActionW1(c.pi, c.pi_prime) / (1.0 + c.lambda);
  return v;
}

nlohmann::json C1VectorJson(const Eigen::VectorXd& x) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < x.size(); ++i) out.push_back(x(i));
  return out;
}

Witness C1CategoricalWitness(const CategoricalPair& c,
                             CategoricalKL direction,
                             const CategoricalPairValue& v,
                             const std::string& family) {
  Witness w;
  w.values = {{"kl", ToString(direction)},
              {"lambda_prox", c.lambda},
              {"transport_cost_c", 1.0},
              {"gamma_M", 1.0 / (1.0 + c.lambda)},
              {"eps_retrieval", 0.0},
              {"memory_nu", C1VectorJson(c.memory)},
              {"pi", C1VectorJson(c.pi)},
              {"pi_prime", C1VectorJson(c.pi_prime)},
              {"M_pi", C1VectorJson(v.m_pi)},
              {"M_pi_prime", C1VectorJson(v.m_pi_prime)},
              {"w1_lhs", v.w1_lhs},
              {"w1_rhs", v.w1_rhs},
              {"family", family}};
  w.lhs = v.tv_lhs;
  w.rhs = v.tv_rhs;
  w.relation = "<=";
  w.note =
      "one state, finite actions: lhs = TV(M_π[π], M_π[π']), rhs = TV(π, π')/(1 + λ) (ε_t = 0, ν "
      "fixed); M_π[π] = argmin_p c·TV(p, ν) + λ KL(π ‖ p) (reverse) or + λ KL(p ‖ π) (forward), "
      "W₂² = c·TV under the discrete metric; w1_lhs/w1_rhs are the same with the W₁ of the "
      "ordered action set";
  return w;
}

std::vector<CategoricalPair> BuildC1CategoricalPairs(const AuditContext& context,
                                                     Rng& rng,
                                                     bool interior) {
  std::vector<CategoricalPair> pairs;
  const auto dirichlet = [&rng](Eigen::Index n) {
    Eigen::VectorXd p(n);
    for (Eigen::Index i = 0; i < n; ++i) p(i) = -std::log1p(-rng.Uniform01());  // Exp(1)
    return Eigen::VectorXd(p / p.sum());                                        // Dir(1, …, 1)
  };
  const int n = context.Cases(100, 1000);
  for (const double lambda : appendix_c::kLambdaGrid)
    for (int k = 0; k < n; ++k) {
      const Eigen::Index a = k % 3 == 0 ? 2 : (k % 3 == 1 ? 3 : 5);
      CategoricalPair c{dirichlet(a), dirichlet(a), {}, lambda};
      if (k % 2 == 0) {  // a near-deterministic anchor: (1 − ε)δ_b + ε Dir, ε ∈ [1e-4, 1e-1]
        const double eps = std::pow(10.0, -1.0 - 3.0 * rng.Uniform01());
        Eigen::VectorXd delta = Eigen::VectorXd::Zero(a);
        delta(static_cast<Eigen::Index>(rng.Below(static_cast<std::uint64_t>(a)))) = 1.0;
        c.pi = (1.0 - eps) * delta + eps * c.pi;
      }
      const double h = std::pow(10.0, -5.0 * rng.Uniform01());  // h ∈ [1e-5, 1]
      c.pi_prime = (1.0 - h) * c.pi + h * dirichlet(a);         // π' = (1 − h)π + h q
      if (!interior && k % 10 == 0) {                           // a deterministic π'
        Eigen::Index best = 0;
        c.pi.maxCoeff(&best);
        c.pi_prime = Eigen::VectorXd::Zero(a);
        c.pi_prime(best) = 1.0;
      }
      pairs.push_back(std::move(c));
    }
  return pairs;
}

// The clean reverse witness (c = λ = 1, ν = (½, ½)): on the piece p₁ > ½, p₁ − x = −p₁(1 − p₁), so
// M[(x, 1 − x)] = (1 − √(1 − x), √(1 − x)); π = (1 − h, h), π' = (1, 0), h = 1e-4 give
// TV(M[π], M[π']) = √h = 0.01 against TV(π, π')/(1 + λ) = h/2.
CategoricalPair C1CategoricalCleanPair() {
  const double h = 1e-4;
  return {Eigen::VectorXd::Constant(2, 0.5), (Eigen::VectorXd(2) << 1.0 - h, h).finished(),
          (Eigen::VectorXd(2) << 1.0, 0.0).finished(), 1.0};
}

ReadingReport AuditC1Categorical(const AuditContext& context, Rng& rng, CategoricalKL direction) {
  ReadingReport r;
  r.name = fmt::format(
      "categorical: TV(M[π], M[π']) ≤ TV(π, π')/(1+λ) and the same in W₁, finite actions, W₂² = "
      "c·TV, {} KL ({})",
      ToString(direction), direction == CategoricalKL::kReverse ? "App. C" : "eq. 15");
  const bool interior = direction == CategoricalKL::kForward;  // eq. 15 needs π > 0
  const std::vector<CategoricalPair> pairs = BuildC1CategoricalPairs(context, rng, interior);
  int tv_violations = 0, w1_violations = 0, expansive = 0;
  double sup_tv = 0.0, sup_w1 = 0.0, worst_excess = -std::numeric_limits<double>::infinity();
  std::size_t worst = 0;
  std::string per_lambda;
  double lambda_sup = 0.0;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const CategoricalPairValue v = EvaluateC1Categorical(pairs[i], direction);
    const double scale = 1.0;  // probabilities: rounding floor ~eps
    if (appendix_c::ViolatesWithFloor(v.tv_lhs, v.tv_rhs, scale)) ++tv_violations;
    if (appendix_c::ViolatesWithFloor(v.w1_lhs, v.w1_rhs, scale)) ++w1_violations;
    const double tv_ratio =
        v.tv_lhs / std::max(v.tv_rhs * (1.0 + pairs[i].lambda), 1e-300);  // TV(M,M')/TV(π,π')
    if (tv_ratio > 1.0 + 1e-9) ++expansive;
    sup_tv = std::max(sup_tv, tv_ratio);
    sup_w1 = std::max(sup_w1, v.w1_lhs / std::max(v.w1_rhs * (1.0 + pairs[i].lambda), 1e-300));
    lambda_sup = std::max(lambda_sup, tv_ratio);
    const double excess = RelativeExcess(v.tv_lhs, v.tv_rhs);
    if (excess > worst_excess) {
      worst_excess = excess;
      worst = i;
    }
    if (i + 1 == pairs.size() || pairs[i + 1].lambda != pairs[i].lambda) {
      per_lambda += fmt::format("{}λ={:g}: {:.4g}", per_lambda.empty() ? "" : ", ", pairs[i].lambda,
                                lambda_sup);
      lambda_sup = 0.0;
    }
  }
  std::string clean_text;
  if (direction == CategoricalKL::kReverse) {
    const CategoricalPair clean = C1CategoricalCleanPair();
    const CategoricalPairValue v = EvaluateC1Categorical(clean, direction);
    clean_text = fmt::format(
        "; clean case c = λ = 1, ν = (½, ½), π = (1−h, h), π' = (1, 0), h = "
        "1e-4: TV(M[π],M[π']) = {:.6g} vs {:.6g}",
        v.tv_lhs, v.tv_rhs);
    if (Violates(v.tv_lhs, v.tv_rhs)) {
      ++tv_violations;
      r.counterexample = C1CategoricalWitness(clean, direction, v, "clean two-action case");
      r.counterexample->note +=
          "; closed form: on p₁ > ½, p₁ − x = −(c/λ)p₁(1 − p₁), so M[(1−h, h)] = (1 − √h, √h) and "
          "the ratio is 1/√h: no finite modulus at λ = c";
    }
  }
  if (!r.counterexample && tv_violations > 0)
    r.counterexample =
        C1CategoricalWitness(pairs[worst], direction,
                             EvaluateC1Categorical(pairs[worst], direction), "worst random case");
  r.verdict = tv_violations + w1_violations > 0 ? Verdict::kRefuted : Verdict::kHolds;
  r.evidence = fmt::format(
      "{} anchor pairs (A ∈ {{2, 3, 5}}, λ ∈ {{0.01, …, 100}}, {}π' = (1−h)π + hq, h ∈ [1e-5, 1], "
      "ν Dirichlet): {} violate the bound in TV, {} in W₁; sup TV(M[π],M[π'])/TV(π,π') = {:.4g} "
      "({} pairs > 1: M_π expands TV), sup in W₁ = {:.4g}; sup TV ratio per λ: {}{}",
      pairs.size(), interior ? "interior anchors, " : "near-deterministic anchors included, ",
      tv_violations, w1_violations, sup_tv, expansive, sup_w1, per_lambda, clean_text);
  return r;
}

// The corrected two-action statement: on the piece p₁ > ν₁ the local TV (= W₁) modulus of the
// reverse M_π is dp₁/dx = 1/(1 + (c/λ)(1 − 2p₁)), whose supremum over anchors x ∈ (0, 1) is
// λ/|λ − c| (approached as x → 1; ∞ at λ = c). Checked against central differences of the exact
// operator at random (ν₁, x, λ), and the supremum at x = 1 − 1e-9.
ReadingReport AuditC1CategoricalCorrected(const AuditContext& context, Rng& rng) {
  ReadingReport r;
  r.name =
      "categorical: corrected two-action modulus 1/(1 + (c/λ)(1 − 2p₁)), sup λ/|λ − c| (reverse "
      "KL)";
  const int n = context.Cases(300, 3000);
  double worst = 0.0;
  int checked = 0;
  for (int k = 0; k < n; ++k) {
    const double nu1 = rng.Uniform01(), x = 0.02 + 0.96 * rng.Uniform01();
    const double lambda = std::pow(10.0, 3.0 * rng.Uniform01() - 1.5);
    const Eigen::VectorXd nu = (Eigen::VectorXd(2) << nu1, 1.0 - nu1).finished();
    const CategoricalMemoryOptions o = C1CategoricalOptions(lambda, CategoricalKL::kReverse);
    const auto p1 = [&](double xx) {
      return CategoricalMemoryStep((Eigen::VectorXd(2) << xx, 1.0 - xx).finished(), nu, o)(0);
    };
    const double step = 1e-6, p = p1(x);
    // Only well inside the piece p₁ > ν₁ (both neighbours on it too).
    if (!(p1(x - step) > nu1 + 1e-6)) continue;
    ++checked;
    const double fd = (p1(x + step) - p1(x - step)) / (2.0 * step);
    const double formula = 1.0 / (1.0 + (1.0 / lambda) * (1.0 - 2.0 * p));
    worst = std::max(worst, std::abs(fd - formula) / std::max(1.0, std::abs(formula)));
  }
  std::string sups;
  for (const double lambda : appendix_c::kLambdaGrid) {
    const Eigen::VectorXd nu = Eigen::VectorXd::Constant(2, 0.5 * std::min(1.0, lambda));
    Eigen::VectorXd nu2 = nu;
    nu2(1) = 1.0 - nu2(0);
    const CategoricalMemoryOptions o = C1CategoricalOptions(lambda, CategoricalKL::kReverse);
    const double x = 1.0 - 1e-9;
    const double p =
        CategoricalMemoryStep((Eigen::VectorXd(2) << x, 1.0 - x).finished(), nu2, o)(0);
    sups += fmt::format("{}λ={:g}: {:.5g} (λ/|λ−c| = {:.5g}, 1/(1+λ) = {:.3g})",
                        sups.empty() ? "" : "; ", lambda,
                        1.0 / (1.0 + (1.0 / lambda) * (1.0 - 2.0 * p)),
                        lambda / std::abs(lambda - 1.0), 1.0 / (1.0 + lambda));
  }
  r.verdict = checked > n / 10 && worst < 1e-5 ? Verdict::kHolds : Verdict::kRefuted;
  r.evidence = fmt::format(
      "{} random (ν₁, x, λ ∈ [0.03, 30]) on the piece p₁ > ν₁: |FD − formula|/max(1, formula) ≤ "
      "{:.2g}; modulus at x = 1 − 1e-9 (ν₁ = min(1, λ)/2): {}",
      checked, worst, sups);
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
  // The categorical reading (own stream, so the Gaussian readings above are unchanged).
  Rng categorical_rng(context.seed + claim_seed::kC1Tabular);
  ReadingReport cat_reverse = AuditC1Categorical(context, categorical_rng, CategoricalKL::kReverse);
  ReadingReport cat_forward = AuditC1Categorical(context, categorical_rng, CategoricalKL::kForward);
  ReadingReport cat_corrected = AuditC1CategoricalCorrected(context, categorical_rng);

  report.verdict = appendix_c::CombineReadings(
      {reverse.verdict, forward.verdict, cat_reverse.verdict, cat_forward.verdict});
  report.counterexample = reverse.counterexample ? reverse.counterexample : forward.counterexample;
  report.evidence = fmt::format(
      "M_π on {} anchor pairs per KL direction, ν fixed (ε_t = 0): worst W̄₂(M[π],M[π']) / "
      "(W̄₂(π,π')/(1+λ)) = {:.4g} (reverse, {}), {:.4g} (forward, {}); a tie of the reverse prox: "
      "{}; remark (ii): {}; corrected modulus ‖J v‖ vs finite differences: {}",
      cases.size() + 1, worst_reverse, ToString(reverse.verdict), worst_forward,
      ToString(forward.verdict), ToString(tie.verdict), ToString(remark.verdict),
      ToString(corrected.verdict));
  report.evidence += fmt::format(
      "; categorical (finite actions, W₂² = c·TV): reverse {}, forward {}; corrected "
      "two-action modulus: {}",
      ToString(cat_reverse.verdict), ToString(cat_forward.verdict),
      ToString(cat_corrected.verdict));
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
        "set containing a tie. Categorical reading (finite actions, W₂² = c·TV): M_π is not a "
        "contraction in TV or W₁ either; with two actions its local modulus on the piece p₁ > ν₁ "
        "is 1/(1 + (c/λ)(1 − 2p₁)) (> 1 when p₁ > ½), with supremum λ/|λ − c| over anchors "
        "(unbounded at λ = c), which is below 1/(1+λ) only for small λ (λ < √2 − 1 at c = 1); the "
        "forward prox (eq. 15) is a shift in log-odds on its piece p₁ < ν₁ (logit p₁ = logit π₁ − "
        "c/λ, two actions), so its TV modulus p₁(1 − p₁)/(π₁(1 − π₁)) is unbounded near the "
        "simplex's boundary.";
  report.tests = {"properties/c1_anchor_modulus_prop.cc", "tests/theory/claim_c1_test.cc",
                  "properties/tabular_fixed_point_prop.cc",
                  "tests/theory/claim_fixed_point_tabular_test.cc",
                  "tests/theory/categorical_memory_tabular_test.cc"};
  report.readings = {std::move(reverse),     std::move(forward),      std::move(tie),
                     std::move(remark),      std::move(corrected),    std::move(cat_reverse),
                     std::move(cat_forward), std::move(cat_corrected)};
  return report;
}

}  // namespace

MNEMO_REGISTER_CLAIM("C.1", AuditC1);

}  // namespace mnemo::theory
