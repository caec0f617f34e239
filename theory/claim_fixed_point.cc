// Audit of the abstract's claim about the stochastic-policy operator:
//   "in the stochastic case we prove that the Wasserstein–KL alignment operator is a
//    pseudo-contraction that preserves the optimal Bellman fixed point".
// The operator is App. C's Φ_η = (1 − η)T + ηM_π (M_π the Wasserstein–KL prox toward the memory
// ν, T the policy-update operator of (B6) with fixed point π*). "Preserves the fixed point" is read
// as an operator property, Φ_η π* = π* (for η = 1 this is M_π[π*] = π*), for each KL direction;
// "pseudo-contraction" as Lemma C.2's modulus (1 − η)γ_T + η/(1 + λ). Also reported, not part of
// the verdict: the iteration-level reading (π_{t+1} = Φ_{η_t}π_t → π* for η_t → 0, Theorem C.3)
// and the consistent memory ν = π*.
//
// Why Φ_η π* ≠ π* for ν ≠ π*: W̄₂(Φ_η π*, π*) = η W̄₂(M_π[π*], π*) (interpolation reading), and
// M_π[π*] = π* would need the gradient of W₂²(·, ν) + λ KL at π' = π* to vanish; the KL term is
// stationary there (its minimum), so it would need ∇W₂²(π*, ν) = 2(π* − ν) = 0 in (μ, σ).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/rng.h"
#include "reference/gaussian_prox.h"
#include "theory/appendix_c_common.h"
#include "theory/claim.h"
#include "theory/claim_seed.h"
#include "theory/gaussian_policy_family.h"
#include "theory/memory_operator.h"

namespace mnemo::theory {
namespace {

using appendix_c::OneState;
using appendix_c::PolicyJson;
using appendix_c::Violates;

// "Φπ* = π*" is violated when W̄₂(Φπ*, π*) exceeds this fraction of the policies' scale
// (1 + W̄₂(ν, π*)): the prox is accurate to ~1e-15 relative.
constexpr double kFixedPointTolerance = 1e-9;

struct FixedPointCase {
  GaussianPolicyTable target;  // π*
  double gamma_t;              // γ_T
  GaussianPolicyTable memory;  // ν
  double lambda, eta;
};

double FixedPointGap(const FixedPointCase& c, ProxKL direction, GaussianPolicyTable* phi_star) {
  const JointOperator phi{TargetContraction(c.target, c.gamma_t), c.memory, c.lambda, direction};
  *phi_star = phi.Apply(c.target, c.eta);       // Φ_η π*
  return StateAveragedW2(*phi_star, c.target);  // W̄₂(Φ_η π*, π*)
}

std::vector<FixedPointCase> BuildFixedPointCases(const AuditContext& context, Rng& rng) {
  std::vector<FixedPointCase> cases;
  const int n = context.Cases(40, 400);
  for (const double lambda : appendix_c::kLambdaGrid)
    for (int k = 0; k < n; ++k) {
      FixedPointCase c{RandomGaussianPolicyTable(3, 2, rng), 0.99 * rng.Uniform01(),
                       RandomGaussianPolicyTable(3, 2, rng), lambda, 1.0 - rng.Uniform01()};
      if (k == 0) c.eta = 1.0;  // Φ_1 = M_π: M_π[π*] = π*?
      if (k == 1) {
        // A memory close to π* (ν = π* + 1e-3 noise): the gap is small but still η·O(1e-3).
        c.memory = c.target;
        for (Eigen::Index s = 0; s < 3; ++s)
          for (Eigen::Index j = 0; j < 2; ++j) c.memory.mean(s, j) += 1e-3 * rng.Normal();
      }
      cases.push_back(std::move(c));
    }
  return cases;
}

ReadingReport AuditOperatorReading(ProxKL direction, const std::vector<FixedPointCase>& cases) {
  ReadingReport r;
  r.name = fmt::format("Φ_η π* = π* for constant η ∈ (0, 1], ν ≠ π*, {} KL ({})",
                       ToString(direction), direction == ProxKL::kReverse ? "App. C" : "eq. 15");
  int violations = 0;
  double least_gap = std::numeric_limits<double>::infinity();
  // The clean case first: π* = N(0, 1), ν = N(1, 1), γ_T = 0.8, λ = 1, η = 0.5 (forward: M_π[π*]
  // = N(2/3, 1), so W̄₂(Φπ*, π*) = 1/3 exactly), then the random ones.
  std::vector<FixedPointCase> all = {{OneState(0.0, 1.0), 0.8, OneState(1.0, 1.0), 1.0, 0.5}};
  all.insert(all.end(), cases.begin(), cases.end());
  for (const FixedPointCase& c : all) {
    GaussianPolicyTable phi_star;
    const double gap = FixedPointGap(c, direction, &phi_star);
    const double scale = 1.0 + StateAveragedW2(c.memory, c.target);
    least_gap = std::min(least_gap, gap / scale);
    if (gap > kFixedPointTolerance * scale) {
      ++violations;
      if (!r.counterexample) {
        Witness w;
        w.values = {{"kl", ToString(direction)},
                    {"lambda_prox", c.lambda},
                    {"gamma_T", c.gamma_t},
                    {"eta", c.eta},
                    {"eps_retrieval", 0.0},
                    {"state_distribution", "uniform"},
                    {"pi_star", PolicyJson(c.target)},
                    {"memory_nu", PolicyJson(c.memory)},
                    {"Phi_pi_star", PolicyJson(phi_star)},
                    {"tolerance", kFixedPointTolerance * scale}};
        w.lhs = gap;
        w.rhs = 0.0;
        w.relation = "=";
        w.note =
            "lhs = W̄₂(Φ_η π*, π*) with Φ_η π* = (1−η)Tπ* + ηM_π[π*] = (1−η)π* + ηM_π[π*] in the "
            "parameters; the claim needs 0 (Tπ* = π*)";
        r.counterexample = w;
      }
    }
  }
  r.verdict = violations > 0 ? Verdict::kRefuted : Verdict::kHolds;
  r.evidence = fmt::format(
      "clean case + {} random (π*, ν, λ, η), 3 states x 2-D (η = 1, i.e. M_π alone, and ν within "
      "1e-3 of π* included): {} have W̄₂(Φ_η π*, π*) > {:g}·(1 + W̄₂(ν, π*)); least gap/(1 + "
      "W̄₂(ν,π*)) = "
      "{:.3g}",
      cases.size(), violations, kFixedPointTolerance, least_gap);
  return r;
}

// Lemma C.2's modulus on the clean mean-shift instance (also audited in claim_c2.cc).
ReadingReport AuditPseudoContraction() {
  ReadingReport r;
  r.name = "pseudo-contraction with Lemma C.2's modulus (1−η)γ_T + η/(1+λ), reverse KL";
  const double gamma_t = 0.5, lambda = 10.0, eta = 0.5;
  const JointOperator phi{TargetContraction(OneState(0.0, 1.0), gamma_t), OneState(0.5, 0.7),
                          lambda, ProxKL::kReverse};
  const GaussianPolicyTable pi = OneState(0.0, 1.0), pi_prime = OneState(1.0, 1.0);
  const double lhs = StateAveragedW2(phi.Apply(pi, eta), phi.Apply(pi_prime, eta));
  const double rhs = ((1.0 - eta) * gamma_t + eta / (1.0 + lambda)) * StateAveragedW2(pi, pi_prime);
  r.verdict = Violates(lhs, rhs) ? Verdict::kRefuted : Verdict::kHolds;
  if (r.verdict == Verdict::kRefuted) {
    Witness w;
    w.values = {{"kl", "reverse"},
                {"lambda_prox", lambda},
                {"gamma_T", gamma_t},
                {"eta", eta},
                {"pi_star", PolicyJson(phi.policy_operator.target())},
                {"memory_nu", PolicyJson(phi.memory)},
                {"pi", PolicyJson(pi)},
                {"pi_prime", PolicyJson(pi_prime)}};
    w.lhs = lhs;
    w.rhs = rhs;
    w.relation = "<=";
    w.note = "lhs = W̄₂(Φπ, Φπ') (interpolation reading); rhs = [(1−η)γ_T + η/(1+λ)] W̄₂(π, π')";
    r.counterexample = w;
  }
  r.evidence = fmt::format(
      "π = N(0,1), π' = N(1,1), ν = N(0.5,0.7²), γ_T = 0.5, λ = 10, η = 0.5: "
      "W̄₂(Φπ,Φπ') = {:.6g} vs bound {:.6g}",
      lhs, rhs);
  return r;
}

// Not in the verdict: the memory consistent with π* (ν = π*) keeps π* fixed, both KL.
ReadingReport AuditConsistentMemory(const std::vector<FixedPointCase>& cases) {
  ReadingReport r;
  r.name = "consistent memory ν = π*: Φ_η π* = π* (both KL)";
  double worst = 0.0;
  for (const ProxKL direction : {ProxKL::kReverse, ProxKL::kForward})
    for (const FixedPointCase& c : cases) {
      FixedPointCase consistent = c;
      consistent.memory = c.target;  // ν = π*
      GaussianPolicyTable phi_star;
      worst = std::max(worst, FixedPointGap(consistent, direction, &phi_star));
    }
  r.verdict = worst <= kFixedPointTolerance ? Verdict::kHolds : Verdict::kRefuted;
  r.evidence = fmt::format("{} cases x 2 KL: max W̄₂(Φ_η π*, π*) = {:.3g}", cases.size(), worst);
  return r;
}

// Not in the verdict: the iteration-level reading (Theorem C.3) and the Θ(η) offset of the fixed
// point of Φ_η for constant η.
ReadingReport AuditAsymptotic(const AuditContext& context, Rng& rng) {
  ReadingReport r;
  r.name = "iteration-level: π_{t+1} = Φ_{η_t}π_t → π* (η_t = (t+1)^-0.7), reverse KL";
  const JointOperator phi{TargetContraction(RandomGaussianPolicyTable(3, 2, rng), 0.8),
                          RandomGaussianPolicyTable(3, 2, rng), 1.0, ProxKL::kReverse};
  const GaussianPolicyTable pi0 = RandomGaussianPolicyTable(3, 2, rng, 3.0, 2.0);
  const int steps = context.Cases(10000, 100000);
  const JointIterationTrace diminishing = IterateJointOperator(
      phi, pi0, [](int t) { return std::pow(t + 1.0, -0.7); }, steps);
  const double b =
      *std::max_element(diminishing.memory_distance.begin(), diminishing.memory_distance.end());
  // e_T ≤ U_T with U_{t+1} = (1 − η_t)γ_T U_t + η_t B (the triangle-inequality recursion).
  double u = diminishing.error[0];
  for (int t = 0; t < steps; ++t) u = (1.0 - diminishing.eta[t]) * 0.8 * u + diminishing.eta[t] * b;
  // Constant η = 0.1: the limit of Φ_η stays at a positive distance from π*.
  const JointIterationTrace constant = IterateJointOperator(
      phi, pi0, [](int) { return 0.1; }, 400);
  const bool converges = !Violates(diminishing.error.back(), u);
  r.verdict = converges ? Verdict::kHolds : Verdict::kRefuted;
  r.evidence = fmt::format(
      "{} steps: e_0 = {:.4g} → e_T = {:.4g} ≤ U_T = {:.4g} (→ 0 as η_t → 0); with constant η = "
      "0.1 the iterates settle at W̄₂ = {:.4g} from π*",
      steps, diminishing.error[0], diminishing.error.back(), u, constant.error.back());
  return r;
}

ClaimReport AuditFixedPoint(const AuditContext& context) {
  Rng rng(context.seed + claim_seed::kFixedPoint);
  ClaimReport report;
  report.id = "fixed-point";
  report.title = "Abstract: the Wasserstein–KL operator is a pseudo-contraction preserving π*";
  report.statement =
      "In the stochastic case we prove that the Wasserstein–KL alignment operator is a "
      "pseudo-contraction that preserves the optimal Bellman fixed point (abstract; App. C).";
  const std::vector<FixedPointCase> cases = BuildFixedPointCases(context, rng);
  ReadingReport reverse = AuditOperatorReading(ProxKL::kReverse, cases);
  ReadingReport forward = AuditOperatorReading(ProxKL::kForward, cases);
  ReadingReport pseudo = AuditPseudoContraction();
  ReadingReport consistent = AuditConsistentMemory(cases);
  ReadingReport asymptotic = AuditAsymptotic(context, rng);

  // The operator-level readings are the claim; the other two are reported for the correction.
  report.verdict = appendix_c::CombineReadings({reverse.verdict, forward.verdict, pseudo.verdict});
  report.counterexample = reverse.counterexample ? reverse.counterexample : forward.counterexample;
  report.evidence = fmt::format(
      "W̄₂(Φ_η π*, π*) on {} random (π*, ν ≠ π*, λ, η) per KL: reverse {}, forward {}; Lemma C.2 "
      "modulus: {}; consistent memory ν = π*: {}; iteration with η_t → 0: {}",
      cases.size(), ToString(reverse.verdict), ToString(forward.verdict), ToString(pseudo.verdict),
      ToString(consistent.verdict), ToString(asymptotic.verdict));
  if (report.verdict != Verdict::kHolds)
    report.corrected_statement =
        "π* (the fixed point of T) is a fixed point of Φ_η = (1−η)T + ηM_π, η > 0, iff M_π[π*] = "
        "π*, i.e. iff the memory is consistent, ν(·|s) = π*(·|s) for d-a.e. s (both KL "
        "directions); otherwise W̄₂(Φ_η π*, π*) = η W̄₂(M_π[π*], π*) > 0 and the fixed point of "
        "Φ_η lies at distance Θ(η) from π*. With diminishing η_t → 0 the iterates still converge "
        "to π* (Theorem C.3, corrected proof). Φ_η is Lipschitz with (1−η)γ_T + ηL_M (L_M the "
        "true modulus of M_π, Lemma C.1's correction), not (1−η)γ_T + η/(1+λ).";
  report.tests = {"properties/fixed_point_prop.cc", "tests/theory/claim_fixed_point_test.cc"};
  report.readings = {std::move(reverse), std::move(forward), std::move(pseudo),
                     std::move(consistent), std::move(asymptotic)};
  return report;
}

}  // namespace

MNEMO_REGISTER_CLAIM("fixed-point", AuditFixedPoint);

}  // namespace mnemo::theory
