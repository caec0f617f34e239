// Audit of Theorem C.3 (App. C, "Almost sure convergence under diminishing stepsizes") and
// remarks (i) and (iv), as the paper states them:
//   Let π_{t+1} = Φ_{η_t} π_t, η_t ∈ (0, 1], under (B1)–(B6), Σ η_t = ∞, Σ η_t² < ∞,
//   Σ η_t ε_t < ∞. Then there is a unique fixed point π* of T with lim W̄₂(π_t, π*) = 0 a.s.
//   Proof: "By Lemma C.2 with Tπ* = π*, W̄₂(π_{t+1}, π*) ≤ ρ_t W̄₂(π_t, π*) + c₁η_tε_t", ρ_t =
//   (1 − η_t)γ_T + η_tγ_M.
//   (i) With constant η, Lemma C.2 yields linear convergence to an O(η + ε̄) neighbourhood.
//   (iv) If T is a KL-proximal policy improvement, KL-contractivity with (B5) gives γ_T < 1.
//
// Fixtures: T the contraction toward π* with modulus γ_T (theory/gaussian_policy_family.h), M_π
// the prox toward a fixed memory ν ≠ π* (ε_t = 0) anchored at π_t, Φ_η the parameter
// interpolation (theory/memory_operator.h); η_t = (t + 1)^-0.7. The proof's step needs
// Φπ* = π*, i.e. M_π[π*] = π*, false for ν ≠ π*; the conclusion survives because the
// memory's pull is O(η_t): by the triangle inequality
//   e_{t+1} ≤ (1 − η_t)γ_T e_t + η_t W̄₂(M_π[π_t], π*),   e_t = W̄₂(π_t, π*),
// so e_t → 0 whenever η_t → 0 and W̄₂(M_π[π_t], π*) stays bounded.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "core/rng.h"
#include "reference/gaussian_prox.h"
#include "theory/appendix_c_common.h"
#include "theory/claim.h"
#include "theory/claim_seed.h"
#include "theory/gaussian_policy_family.h"
#include "theory/memory_operator.h"
#include "theory/tabular_mdp.h"

namespace mnemo::theory {
namespace {

using appendix_c::PolicyJson;
using appendix_c::Violates;

constexpr double kGammaT = 0.8;      // γ_T of the fixture's T
constexpr double kLambdaProx = 1.0;  // λ of M_π

struct Setup {
  JointOperator phi;
  GaussianPolicyTable pi0;
};

Setup MakeSetup(Rng& rng, ProxKL direction) {
  Setup s{{TargetContraction(RandomGaussianPolicyTable(3, 2, rng), kGammaT),
           RandomGaussianPolicyTable(3, 2, rng, 1.0, 0.5), kLambdaProx, direction},
          RandomGaussianPolicyTable(3, 2, rng, 3.0, 2.0)};
  return s;
}

// The diminishing-step reading: iterate, check the triangle-inequality recursion at every step and
// the bound U_t (U_0 = e_0, U_{t+1} = (1 − η_t)γ_T U_t + η_t B, B = max_t W̄₂(M[π_t], π*)), and
// report the tail of e_t/η_t. Verdict: holds iff the recursion never fails, e_T ≤ U_T and the
// error has decreased by the factor U_T/e_0 predicted for η_t → 0.
ReadingReport AuditDiminishing(const AuditContext& context,
                               Rng& rng,
                               ProxKL direction,
                               double exponent) {
  ReadingReport r;
  r.name = fmt::format("parameter interpolation, {} KL, η_t = (t+1)^-{:g}{}", ToString(direction),
                       exponent, exponent <= 0.5 ? " (Σ η_t² = ∞: beyond the theorem)" : "");
  const Setup setup = MakeSetup(rng, direction);
  const int steps = context.Cases(10000, 100000);
  const auto eta = [exponent](int t) { return std::pow(t + 1.0, -exponent); };
  const JointIterationTrace trace = IterateJointOperator(setup.phi, setup.pi0, eta, steps);
  const double b = *std::max_element(trace.memory_distance.begin(), trace.memory_distance.end());
  const double scale = appendix_c::ParameterScale(
      {&setup.pi0, &setup.phi.memory, &setup.phi.policy_operator.target()});
  int recursion_failures = 0;
  double u = trace.error[0], tail_ratio = 0.0;
  for (int t = 0; t < steps; ++t) {
    // e_{t+1} ≤ (1 − η_t)γ_T e_t + η_t W̄₂(M[π_t], π*).
    const double rhs =
        (1.0 - trace.eta[t]) * kGammaT * trace.error[t] + trace.eta[t] * trace.memory_distance[t];
    // The errors are W̄₂ of parameter differences: rounding floor ~eps · (1 + |parameters|).
    if (appendix_c::ViolatesWithFloor(trace.error[t + 1], rhs, scale)) ++recursion_failures;
    u = (1.0 - trace.eta[t]) * kGammaT * u + trace.eta[t] * b;  // U_{t+1}
    if (t + 1 >= steps / 2) tail_ratio = std::max(tail_ratio, trace.error[t + 1] / eta(t + 1));
  }
  const double e_last = trace.error.back();
  const bool bounded = !Violates(e_last, u);
  r.verdict = recursion_failures == 0 && bounded ? Verdict::kHolds : Verdict::kRefuted;
  r.evidence = fmt::format(
      "{} steps, 3 states x 2-D, γ_T = {:g}, λ = {:g}: e_0 = {:.4g} → e_T = {:.4g} (bound U_T = "
      "{:.4g}, B = max W̄₂(M[π_t],π*) = {:.4g}); e_t/η_t ≤ {:.4g} on the second half (e_t = "
      "O(η_t) → 0); triangle-inequality recursion failed at {} steps",
      steps, kGammaT, kLambdaProx, trace.error[0], e_last, u, b, tail_ratio, recursion_failures);
  return r;
}

// The proof's step: "Lemma C.2 with Tπ* = π*" gives W̄₂(Φ_η π, π*) ≤ ρ W̄₂(π, π*) (ε_t = 0). At
// π = π* the right side is 0 but Φ_η π* = (1 − η)π* + ηM_π[π*] ≠ π*.
ReadingReport AuditProofStep(Rng& rng) {
  ReadingReport r;
  r.name = "proof step (not the statement): Φ_η π* = π*, i.e. W̄₂(Φπ_t, π*) ≤ ρ_t W̄₂(π_t, π*)";
  const Setup setup = MakeSetup(rng, ProxKL::kReverse);
  const GaussianPolicyTable& target = setup.phi.policy_operator.target();
  const double eta = 0.5;
  const GaussianPolicyTable phi_star = setup.phi.Apply(target, eta);  // Φ_η π*
  const double lhs = StateAveragedW2(phi_star, target);               // W̄₂(Φ_η π*, π*)
  const double rho = (1.0 - eta) * kGammaT + eta / (1.0 + kLambdaProx);
  const double rhs = rho * StateAveragedW2(target, target);  // ρ · 0
  r.verdict = Violates(lhs, rhs) ? Verdict::kRefuted : Verdict::kHolds;
  if (r.verdict == Verdict::kRefuted) {
    Witness w;
    w.values = {{"kl", "reverse"},
                {"gamma_T", kGammaT},
                {"lambda_prox", kLambdaProx},
                {"eta", eta},
                {"eps_retrieval", 0.0},
                {"state_distribution", "uniform"},
                {"pi_star", PolicyJson(target)},
                {"memory_nu", PolicyJson(setup.phi.memory)},
                {"Phi_pi_star", PolicyJson(phi_star)}};
    w.lhs = lhs;
    w.rhs = rhs;
    w.relation = "<=";
    w.note =
        "lhs = W̄₂(Φ_η π*, π*) = η W̄₂(M_π[π*], π*) > 0 (ν ≠ π*); rhs = ρ W̄₂(π*, π*) + c₁ηε_t = 0";
    r.counterexample = w;
  }
  r.evidence = fmt::format(
      "at π_t = π* (3 states x 2-D, η = {:g}): W̄₂(Φ_η π*, π*) = {:.6g} > 0 = ρ_t · 0; the "
      "conclusion survives through e_{{t+1}} ≤ γ_T e_t + η_t W̄₂(M[π_t], π*)",
      eta, lhs);
  return r;
}

// Reading with Φ a mixture: Φπ leaves the Gaussian class Π of (B2) (non-zero excess kurtosis),
// so π_{t+1} = Φπ_t is not in the domain of T: the iteration is not defined by (B2)–(B6).
ReadingReport AuditMixtureReading(Rng& rng) {
  ReadingReport r;
  r.name = "mixture of T and M_π: the iterate leaves the Gaussian class (B2)";
  const Setup setup = MakeSetup(rng, ProxKL::kReverse);
  const double eta = 0.5;
  const GaussianPolicyTable t_pi = setup.phi.policy_operator.Apply(setup.pi0);
  const GaussianPolicyTable m_pi =
      MemoryOperator(setup.pi0, setup.phi.memory, kLambdaProx, ProxKL::kReverse);
  // Excess kurtosis of (1 − η)N(μ_T, σ_T²) + ηN(μ_M, σ_M²), state 0, coordinate 0.
  const double w[2] = {1.0 - eta, eta};
  const double mu[2] = {t_pi.mean(0, 0), m_pi.mean(0, 0)};
  const double sd[2] = {t_pi.std(0, 0), m_pi.std(0, 0)};
  const double mean = w[0] * mu[0] + w[1] * mu[1];
  double m2 = 0.0, m4 = 0.0;
  for (int i = 0; i < 2; ++i) {
    const double d = mu[i] - mean, v = sd[i] * sd[i];
    m2 += w[i] * (d * d + v);                                      // E(X − mean)²
    m4 += w[i] * (d * d * d * d + 6.0 * d * d * v + 3.0 * v * v);  // E(X − mean)⁴
  }
  const double excess_kurtosis = m4 / (m2 * m2) - 3.0;
  r.verdict = std::abs(excess_kurtosis) > 1e-6 ? Verdict::kIllPosed : Verdict::kHolds;
  r.evidence = fmt::format(
      "Φ_η π_0(·|s=0) with η = 0.5 has excess kurtosis {:.4g} ≠ 0, so it is not Gaussian and "
      "T (defined on Π by (B6)) cannot be applied to it; reading (a) of Lemma C.2 does not define "
      "the iteration",
      excess_kurtosis);
  return r;
}

// Remark (i): constant η. Iterate Φ_η to its fixed point π_η; the radius r(η) = W̄₂(π_η, π*)
// satisfies r ≤ (1 − η)γ_T r + η W̄₂(M[π_η], π*), so r(η) ≤ η B_η/(1 − (1 − η)γ_T) = O(η).
ReadingReport AuditConstantStep(const AuditContext& context, Rng& rng) {
  ReadingReport r;
  r.name = "remark (i): constant η converges linearly to an O(η) neighbourhood (ε̄ = 0)";
  const Setup setup = MakeSetup(rng, ProxKL::kReverse);
  const int steps = context.Cases(400, 2000);
  std::string table;
  bool ok = true;
  for (const double eta : {0.4, 0.2, 0.1, 0.05}) {
    const JointIterationTrace trace = IterateJointOperator(
        setup.phi, setup.pi0, [eta](int) { return eta; }, steps);
    const GaussianPolicyTable& last = trace.last;
    const GaussianPolicyTable next = setup.phi.Apply(last, eta);
    const double step_size = StateAveragedW2(next, last);  // W̄₂(Φπ_T, π_T): 0 at the fixed point
    const double radius = trace.error.back();              // r(η)
    const double b =
        StateAveragedW2(MemoryOperator(last, setup.phi.memory, kLambdaProx, ProxKL::kReverse),
                        setup.phi.policy_operator.target());
    // At the fixed point π_η − π* = (1−η)γ_T(π_η − π*) + η(M[π_η] − π*) in the parameters, so
    // r = η B_η/(1 − (1−η)γ_T) exactly, and r/η ≤ B_η/(1 − γ_T): O(η) as long as B_η is bounded.
    const double identity = eta * b / (1.0 - (1.0 - eta) * kGammaT);
    const double o_eta_bound = b / (1.0 - kGammaT);
    // Linear rate: distance to the limit after 20 and after 40 steps.
    const double d20 = std::abs(trace.error[20] - radius), d40 = std::abs(trace.error[40] - radius);
    const double rate = d20 > 0.0 ? std::pow(d40 / d20, 1.0 / 20.0) : 0.0;
    ok = ok && step_size < 1e-12 && !Violates(radius, identity) && !Violates(identity, radius) &&
         !Violates(radius / eta, o_eta_bound) && radius > 0.0;
    table += fmt::format("{}η={:g}: r={:.4g}, r/η={:.4g} ≤ B_η/(1−γ_T)={:.4g}, rate≈{:.3g}",
                         table.empty() ? "" : "; ", eta, radius, radius / eta, o_eta_bound, rate);
  }
  const double limit =
      StateAveragedW2(MemoryOperator(setup.phi.policy_operator.target(), setup.phi.memory,
                                     kLambdaProx, ProxKL::kReverse),
                      setup.phi.policy_operator.target()) /
      (1.0 - kGammaT);
  table += fmt::format("; r/η → W̄₂(M[π*],π*)/(1−γ_T) = {:.4g} as η → 0", limit);
  r.verdict = ok ? Verdict::kHolds : Verdict::kRefuted;
  r.evidence = fmt::format("{} steps per η, reverse KL, γ_T = {:g}, λ = {:g}: {}", steps, kGammaT,
                           kLambdaProx, table);
  return r;
}

// Remark (iv): KL-proximal PI (theory/tabular_mdp.h) fixes every deterministic policy, so it has
// several fixed points and the ratio d(Tπ₁, Tπ₂)/d(π₁, π₂) = 1 in every metric d: no γ_T < 1.
ReadingReport AuditRemarkFour(Rng& rng) {
  ReadingReport r;
  r.name = "remark (iv): KL-proximal policy improvement has γ_T < 1";
  const TabularMdp mdp = RandomTabularMdp(4, 3, 0.9, rng);
  const double eta_kl = 1.0;  // the inverse step 1/η of T_η (any η > 0)
  const Eigen::VectorXi a1 = Eigen::VectorXi::Zero(4), a2 = Eigen::VectorXi::Constant(4, 2);
  const Eigen::MatrixXd pi1 = DeterministicPolicy(mdp, a1), pi2 = DeterministicPolicy(mdp, a2);
  const Eigen::MatrixXd t1 = KlProximalStep(mdp, pi1, eta_kl),
                        t2 = KlProximalStep(mdp, pi2, eta_kl);
  const double d_pi = (pi1 - pi2).cwiseAbs().sum();  // ℓ₁ (any metric gives ratio 1 here)
  const double d_t = (t1 - t2).cwiseAbs().sum();
  const double fixed_residual =
      std::max((t1 - pi1).cwiseAbs().maxCoeff(), (t2 - pi2).cwiseAbs().maxCoeff());
  const double ratio = d_t / d_pi;
  // γ_T < 1 requires ratio ≤ γ_T < 1; refuted when the ratio is 1 up to round-off.
  r.verdict = ratio > 1.0 - 1e-12 ? Verdict::kRefuted : Verdict::kHolds;
  if (r.verdict == Verdict::kRefuted) {
    Witness w;
    w.values = {{"mdp",
                 {{"S", mdp.S},
                  {"A", mdp.A},
                  {"gamma", mdp.gamma},
                  {"P", appendix_c::MatrixJson(mdp.P)},
                  {"r", appendix_c::MatrixJson(mdp.r)}}},
                {"pi1_matrix", appendix_c::MatrixJson(pi1)},
                {"pi2_matrix", appendix_c::MatrixJson(pi2)},
                {"kl_step_eta", eta_kl},
                {"pi1", "deterministic, action 0 in every state"},
                {"pi2", "deterministic, action 2 in every state"},
                {"fixed_point_residual", fixed_residual},
                {"l1_distance_pi", d_pi},
                {"l1_distance_T_pi", d_t}};
    w.lhs = ratio;
    w.rhs = 1.0;
    w.relation = "<";
    w.note =
        "lhs = d(T_η π₁, T_η π₂)/d(π₁, π₂) for two deterministic policies, both fixed by T_η; γ_T "
        "< 1 needs lhs ≤ γ_T < 1 (the ratio is 1 in every metric)";
    r.counterexample = w;
  }
  r.evidence = fmt::format(
      "tabular KL-proximal PI (S=4, A=3): two deterministic policies are fixed points (residual "
      "{:.2g}); contraction ratio {:.6g}",
      fixed_residual, ratio);
  return r;
}

ClaimReport AuditC3(const AuditContext& context) {
  Rng rng(context.seed + claim_seed::kC3);
  ClaimReport report;
  report.id = "C.3";
  report.title = "Theorem C.3: π_{t+1} = Φ_{η_t}π_t converges to the fixed point π* of T";
  report.statement =
      "Let π_{t+1} = Φ_{η_t}π_t with η_t ∈ (0, 1]. Assume (B1)–(B6), Σ η_t = ∞, Σ η_t² < ∞, Σ "
      "η_tε_t < ∞. Then there exists a unique fixed point π* of T such that lim W̄₂(π_t, π*) = 0 "
      "a.s. (proof via Lemma C.2 with Tπ* = π*). Remarks (i): constant η gives linear convergence "
      "to an O(η + ε̄) neighbourhood; (iv): a KL-proximal T has γ_T < 1.";
  ReadingReport reverse = AuditDiminishing(context, rng, ProxKL::kReverse, 0.7);
  ReadingReport forward = AuditDiminishing(context, rng, ProxKL::kForward, 0.7);
  ReadingReport beyond = AuditDiminishing(context, rng, ProxKL::kReverse, 0.4);
  ReadingReport mixture = AuditMixtureReading(rng);
  ReadingReport proof = AuditProofStep(rng);
  ReadingReport remark1 = AuditConstantStep(context, rng);
  ReadingReport remark4 = AuditRemarkFour(rng);

  // The theorem in the readings where the iteration is defined (the mixture one is not), and the
  // remarks (i) and (iv) that accompany it. The proof step is reported but is not the statement.
  report.verdict = appendix_c::CombineReadings(
      {reverse.verdict, forward.verdict, remark1.verdict, remark4.verdict});
  if (remark4.counterexample) report.counterexample = remark4.counterexample;
  report.evidence = fmt::format(
      "Φ_η_t iterated (η_t = (t+1)^-0.7, ν ≠ π*, ε_t = 0): reverse {}, forward {} (e_t = O(η_t)); "
      "also for η_t = (t+1)^-0.4: {}; mixture reading: {}; proof step Φπ* = π*: {}; remark (i): "
      "{}; remark (iv): {}",
      ToString(reverse.verdict), ToString(forward.verdict), ToString(beyond.verdict),
      ToString(mixture.verdict), ToString(proof.verdict), ToString(remark1.verdict),
      ToString(remark4.verdict));
  if (report.verdict != Verdict::kHolds)
    report.corrected_statement =
        "The conclusion holds (with Φ_η the parameter interpolation, the only reading in which the "
        "iteration stays in (B2)), but the proof's step Φπ* = π* is false unless M_π[π*] = π* (ν = "
        "π*). Valid proof: e_{t+1} ≤ (1−η_t)γ_T e_t + η_t W̄₂(M_π[π_t], π*) ≤ γ_T e_t + η_t B, so "
        "e_t → 0 (indeed e_t = O(η_t)) for any η_t → 0 with bounded memory pull B; neither Σ η_t = "
        "∞ "
        "nor Σ η_t² < ∞ nor a Lipschitz M_π is needed. Remark (iv) is false for KL-proximal PI "
        "(every deterministic policy is a fixed point, so no γ_T < 1).";
  report.tests = {"properties/c3_convergence_prop.cc", "tests/theory/claim_c3_test.cc"};
  report.readings = {std::move(reverse), std::move(forward), std::move(beyond), std::move(mixture),
                     std::move(proof),   std::move(remark1), std::move(remark4)};
  return report;
}

}  // namespace

MNEMO_REGISTER_CLAIM("C.3", AuditC3);

}  // namespace mnemo::theory
