// Audit of Lemma C.2 (App. C, "Pseudo-contraction of Φ_η"), as the paper states it:
//   Φ_η = (1 − η) T + η M_π; under (B2)–(B6),
//     W̄₂(Φ_η π, Φ_η π') ≤ [(1 − η) γ_T + η γ_M] W̄₂(π, π') + c₁ η ε_t,   γ_M = 1/(1 + λ),
//   proved "by convexity of W̄₂ and contractivity of T and M_π".
//
// T is the fixture's contraction toward π* with exact modulus γ_T = c (W̄₂(Tπ, Tπ') = c W̄₂(π, π'),
// theory/gaussian_policy_family.h); ν is one fixed Gaussian per state, so ε_t = 0.
//
// Readings of "(1 − η)T + ηM_π" (theory/memory_operator.h), each with both KL directions:
//   interpolation  of the Gaussian parameters (the W₂ geodesic of commuting Gaussians): W̄₂ is
//                  then Euclidean in (μ, σ) and the triangle inequality gives the bound with the
//                  TRUE moduli, so the stated γ_M inherits Lemma C.1's failure;
//   mixture        of the two distributions: W₂ is not convex under mixtures (W₂² is), so the
//                  proof's first step fails even where C.1's bound holds; refutations use the
//                  rigorous Gelbrich lower bound of theory/gaussian_mixture_w2.h.
// The corrected statements (triangle inequality; joint convexity of W₂²) are checked too.
#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/rng.h"
#include "reference/gaussian_prox.h"
#include "theory/appendix_c_common.h"
#include "theory/claim.h"
#include "theory/claim_seed.h"
#include "theory/gaussian_mixture_w2.h"
#include "theory/gaussian_policy_family.h"
#include "theory/memory_operator.h"

namespace mnemo::theory {
namespace {

using appendix_c::OneState;
using appendix_c::PolicyJson;
using appendix_c::RelativeExcess;
using appendix_c::Violates;

struct PhiCase {
  GaussianPolicyTable target;  // π*, the fixed point of T
  double gamma_t = 0.5;        // γ_T = c
  GaussianPolicyTable memory;  // ν
  GaussianPolicyTable pi, pi_prime;
  double lambda = 1.0;  // λ
  double eta = 0.5;     // η
  std::string family;
};

// The pieces of Φ_η at π and π'.
struct PhiParts {
  GaussianPolicyTable t_pi, t_pi_prime, m_pi, m_pi_prime;
  double w2_pi = 0.0;  // W̄₂(π, π')
  double w2_m = 0.0;   // W̄₂(M[π], M[π'])
};

PhiParts Parts(const PhiCase& c, ProxKL direction) {
  const TargetContraction t(c.target, c.gamma_t);
  PhiParts p;
  p.t_pi = t.Apply(c.pi);                                                    // Tπ
  p.t_pi_prime = t.Apply(c.pi_prime);                                        // Tπ'
  p.m_pi = MemoryOperator(c.pi, c.memory, c.lambda, direction);              // M_π[π]
  p.m_pi_prime = MemoryOperator(c.pi_prime, c.memory, c.lambda, direction);  // M_π[π']
  p.w2_pi = StateAveragedW2(c.pi, c.pi_prime);
  p.w2_m = StateAveragedW2(p.m_pi, p.m_pi_prime);
  return p;
}

// 1 + the largest parameter of the policies involved (rounding floor of the comparisons).
double C2Scale(const PhiCase& c, const PhiParts& p) {
  return appendix_c::ParameterScale(
      {&c.pi, &c.pi_prime, &p.t_pi, &p.t_pi_prime, &p.m_pi, &p.m_pi_prime});
}

// [(1 − η)γ_T + η/(1 + λ)] W̄₂(π, π') (+ c₁ηε_t = 0): the lemma's right-hand side.
double StatedBound(const PhiCase& c, const PhiParts& p) {
  return ((1.0 - c.eta) * c.gamma_t + c.eta / (1.0 + c.lambda)) * p.w2_pi;
}

// Interpolation reading: W̄₂((1−η)Tπ + ηM[π], (1−η)Tπ' + ηM[π']) in the parameters.
double InterpolationLhs(const PhiCase& c, const PhiParts& p) {
  return StateAveragedW2(InterpolatePolicies(p.t_pi, p.m_pi, c.eta),
                         InterpolatePolicies(p.t_pi_prime, p.m_pi_prime, c.eta));
}

// Mixture reading (1-D actions): per state the mixtures (1−η)Tπ(·|s) + ηM[π](·|s).
GaussianMixture1D MixtureAt(const GaussianPolicyTable& t,
                            const GaussianPolicyTable& m,
                            Eigen::Index s,
                            double eta) {
  return TwoComponentMixture(t.mean(s, 0), t.std(s, 0), m.mean(s, 0), m.std(s, 0), eta);
}
// Σ_s d_s (Gelbrich lower bound of W₂²) with d uniform: a rigorous lower bound of W̄₂²(Φπ, Φπ').
double MixtureLhsLowerBound(const PhiCase& c, const PhiParts& p) {
  double sum = 0.0;
  for (Eigen::Index s = 0; s < c.pi.num_states(); ++s)
    sum += GelbrichW2SquaredLowerBound(MixtureAt(p.t_pi, p.m_pi, s, c.eta),
                                       MixtureAt(p.t_pi_prime, p.m_pi_prime, s, c.eta));
  return std::sqrt(sum / static_cast<double>(c.pi.num_states()));
}
// The same by quadrature of the quantile functions (theory/gaussian_mixture_w2.h).
double MixtureLhsQuadrature(const PhiCase& c, const PhiParts& p) {
  double sum = 0.0;
  for (Eigen::Index s = 0; s < c.pi.num_states(); ++s)
    sum += MixtureW2Squared(MixtureAt(p.t_pi, p.m_pi, s, c.eta),
                            MixtureAt(p.t_pi_prime, p.m_pi_prime, s, c.eta));
  return std::sqrt(sum / static_cast<double>(c.pi.num_states()));
}

Witness MakeC2Witness(
    const PhiCase& c, ProxKL direction, const PhiParts& p, bool mixture, double lhs, double rhs) {
  Witness w;
  w.values = {{"reading", mixture ? "mixture" : "interpolation"},
              {"kl", ToString(direction)},
              {"lambda_prox", c.lambda},
              {"gamma_M", 1.0 / (1.0 + c.lambda)},
              {"gamma_T", c.gamma_t},
              {"eta", c.eta},
              {"eps_retrieval", 0.0},
              {"state_distribution", "uniform"},
              {"target_pi_star", PolicyJson(c.target)},
              {"memory_nu", PolicyJson(c.memory)},
              {"pi", PolicyJson(c.pi)},
              {"pi_prime", PolicyJson(c.pi_prime)},
              {"T_pi", PolicyJson(p.t_pi)},
              {"T_pi_prime", PolicyJson(p.t_pi_prime)},
              {"M_pi", PolicyJson(p.m_pi)},
              {"M_pi_prime", PolicyJson(p.m_pi_prime)},
              {"W2bar_pi_pi_prime", p.w2_pi},
              {"W2bar_M_pi_M_pi_prime", p.w2_m},
              {"lemma_C1_bound_on_this_pair", p.w2_pi / (1.0 + c.lambda)},
              {"family", c.family}};
  if (mixture) w.values["lhs_by_quadrature"] = MixtureLhsQuadrature(c, p);
  w.lhs = lhs;
  w.rhs = rhs;
  w.relation = "<=";
  w.note =
      mixture ? "lhs = Gelbrich lower bound of W̄₂(Φπ, Φπ') for the mixtures Φπ(·|s) = (1−η)Tπ(·|s) "
                "+ ηM[π](·|s) (closed form from the first two moments; the quadrature value is "
                "lhs_by_quadrature); rhs = [(1−η)γ_T + η/(1+λ)] W̄₂(π, π')"
              : "lhs = W̄₂(Φπ, Φπ') with Φπ = (1−η)Tπ + ηM[π] in the parameters (μ, σ); rhs = "
                "[(1−η)γ_T + η/(1+λ)] W̄₂(π, π')";
  return w;
}

// Clean witnesses (one state, 1-D).
//   interpolation: π* = N(0, 1), γ_T = 0.5, ν = N(0.5, 0.7²), π = N(0, 1), π' = N(1, 1), λ = 10,
//                  η = 0.5 (M moves mean shifts by ≈ λ/(2 + λ), far above 1/(1 + λ));
//   mixture:       π* = ν = N(0, 10²), γ_T = 0.9, π = π*, π' = N(1000, 10²), λ = 10, η = 0.5
//                  (here C.1's bound holds on the pair, yet Φπ' is a bimodal mixture W₂-far from
//                  Φπ = π*).
PhiCase CleanInterpolationCase() {
  return {OneState(0.0, 1.0),
          0.5,
          OneState(0.5, 0.7),
          OneState(0.0, 1.0),
          OneState(1.0, 1.0),
          10.0,
          0.5,
          "clean mean shift"};
}
PhiCase CleanMixtureCase() {
  return {OneState(0.0, 10.0),
          0.9,
          OneState(0.0, 10.0),
          OneState(0.0, 10.0),
          OneState(1000.0, 10.0),
          10.0,
          0.5,
          "separated components"};
}

std::vector<PhiCase> BuildC2Cases(const AuditContext& context, Rng& rng, Eigen::Index action_dim) {
  std::vector<PhiCase> cases;
  const int n = context.Cases(60, 600);
  for (const double lambda : appendix_c::kLambdaGrid)
    for (int k = 0; k < n; ++k) {
      const double scale = std::pow(10.0, 3.0 * rng.Uniform01() - 1.5);  // overall length scale
      PhiCase c;
      c.target = RandomGaussianPolicyTable(3, action_dim, rng, 2.0 * scale, scale);
      c.gamma_t = 0.99 * rng.Uniform01();
      c.memory = RandomGaussianPolicyTable(3, action_dim, rng, 2.0 * scale, scale);
      c.pi = RandomGaussianPolicyTable(3, action_dim, rng, 2.0 * scale, scale);
      // π' near π (h small: local moduli) or far (h ~ 1).
      const double h = scale * std::pow(10.0, 4.0 * rng.Uniform01() - 4.0);
      c.pi_prime = c.pi;
      for (Eigen::Index s = 0; s < 3; ++s)
        for (Eigen::Index j = 0; j < action_dim; ++j) {
          c.pi_prime.mean(s, j) += 10.0 * h * rng.Normal();
          c.pi_prime.std(s, j) *= std::exp(h / scale * rng.Normal());
        }
      c.lambda = lambda;
      c.eta = 1.0 - rng.Uniform01();  // η ∈ (0, 1]
      c.family = "random";
      cases.push_back(std::move(c));
    }
  return cases;
}

ReadingReport AuditReading(ProxKL direction,
                           bool mixture,
                           const std::vector<PhiCase>& cases,
                           double* worst_ratio_out) {
  ReadingReport r;
  r.name = fmt::format("{} of T and M_π, {} KL ({}), γ_M = 1/(1+λ)",
                       mixture ? "mixture" : "parameter interpolation", ToString(direction),
                       direction == ProxKL::kReverse ? "App. C" : "eq. 15");
  const auto lhs_of = [&](const PhiCase& c, const PhiParts& p) {
    return mixture ? MixtureLhsLowerBound(c, p) : InterpolationLhs(c, p);
  };
  int violations = 0;
  double worst_ratio = 0.0, worst_excess = -std::numeric_limits<double>::infinity();
  for (const PhiCase& c : cases) {
    const PhiParts p = Parts(c, direction);
    const double lhs = lhs_of(c, p), rhs = StatedBound(c, p);
    if (appendix_c::ViolatesWithFloor(lhs, rhs, C2Scale(c, p))) ++violations;
    if (RelativeExcess(lhs, rhs) > worst_excess) {
      worst_excess = RelativeExcess(lhs, rhs);
      worst_ratio = lhs / rhs;
    }
  }
  const PhiCase clean = mixture ? CleanMixtureCase() : CleanInterpolationCase();
  const PhiParts p = Parts(clean, direction);
  const double lhs = lhs_of(clean, p), rhs = StatedBound(clean, p);
  const bool c1_holds_on_pair = !Violates(p.w2_m, p.w2_pi / (1.0 + clean.lambda));
  if (Violates(lhs, rhs)) {
    ++violations;
    r.counterexample = MakeC2Witness(clean, direction, p, mixture, lhs, rhs);
  }
  r.verdict = violations > 0 ? Verdict::kRefuted : Verdict::kHolds;
  *worst_ratio_out = worst_ratio;
  r.evidence = fmt::format(
      "{} cases (λ ∈ {{0.01 … 100}}, γ_T ∈ [0, 0.99), η ∈ (0, 1]{}): {} violate the bound by > "
      "{:g} relative, worst lhs/rhs = {:.6g}; clean case ({}): lhs {:.6g} vs rhs {:.6g}, with "
      "Lemma C.1's bound {} on that pair",
      cases.size() + 1, mixture ? ", lhs = Gelbrich lower bound" : "", violations,
      appendix_c::kRelativeTolerance, worst_ratio, clean.family, lhs, rhs,
      c1_holds_on_pair ? "holding" : "failing");
  return r;
}

// Corrected, interpolation: W̄₂(Φπ, Φπ') ≤ (1−η) γ_T W̄₂(π, π') + η W̄₂(M[π], M[π']) (triangle
// inequality in the Euclidean parameters, W̄₂(Tπ, Tπ') = γ_T W̄₂(π, π')).
ReadingReport AuditCorrectedInterpolation(const std::vector<PhiCase>& cases) {
  ReadingReport r;
  r.name = "corrected (interpolation): ≤ (1−η)γ_T W̄₂(π,π') + η W̄₂(M[π],M[π']), both KL";
  int violations = 0, checked = 0;
  double tightest = -std::numeric_limits<double>::infinity();
  for (const ProxKL direction : {ProxKL::kReverse, ProxKL::kForward})
    for (const PhiCase& c : cases) {
      const PhiParts p = Parts(c, direction);
      const double lhs = InterpolationLhs(c, p);
      const double rhs = (1.0 - c.eta) * c.gamma_t * p.w2_pi + c.eta * p.w2_m;
      ++checked;
      if (appendix_c::ViolatesWithFloor(lhs, rhs, C2Scale(c, p))) ++violations;
      tightest = std::max(tightest, RelativeExcess(lhs, rhs));
    }
  r.verdict = violations > 0 ? Verdict::kRefuted : Verdict::kHolds;
  r.evidence = fmt::format("{} cases: {} violations; tightest (lhs − rhs)/max = {:.3g}", checked,
                           violations, tightest);
  return r;
}

// Corrected, mixture (1-D): W̄₂²(Φπ, Φπ') ≤ (1−η) W̄₂²(Tπ, Tπ') + η W̄₂²(M[π], M[π']) (joint
// convexity of W₂²), so the modulus is √((1−η)γ_T² + η L_M²), not (1−η)γ_T + ηL_M.
ReadingReport AuditCorrectedMixture(const AuditContext& context, Rng& rng) {
  ReadingReport r;
  r.name = "corrected (mixture): W̄₂² ≤ (1−η)W̄₂²(Tπ,Tπ') + η W̄₂²(M[π],M[π']), both KL";
  const int n = context.Cases(40, 400);
  int violations = 0, checked = 0, below_gelbrich = 0;
  double tightest = -std::numeric_limits<double>::infinity(), worst_ratio_stated = 0.0;
  std::vector<PhiCase> cases;
  for (int k = 0; k < n; ++k) {
    // One state; narrow components far apart make the convexity bound nearly tight.
    const double spread = std::pow(10.0, 3.0 * rng.Uniform01() - 2.0);
    PhiCase c{OneState(0.0, spread),
              0.99 * rng.Uniform01(),
              OneState(rng.Normal(), spread * std::exp(rng.Normal())),
              OneState(rng.Normal(), spread * std::exp(0.5 * rng.Normal())),
              OneState(0.0, 1.0),
              std::pow(10.0, 4.0 * rng.Uniform01() - 2.0),
              1.0 - rng.Uniform01(),
              "random 1-D"};
    c.pi_prime = OneState(c.pi.mean(0, 0) + 10.0 * rng.Normal(),
                          c.pi.std(0, 0) * std::exp(0.5 * rng.Normal()));
    cases.push_back(std::move(c));
  }
  cases.push_back(CleanMixtureCase());
  for (const ProxKL direction : {ProxKL::kReverse, ProxKL::kForward})
    for (const PhiCase& c : cases) {
      const PhiParts p = Parts(c, direction);
      const double w2_phi = MixtureLhsQuadrature(c, p);  // W̄₂(Φπ, Φπ') by quadrature
      const double w2_t = StateAveragedW2(p.t_pi, p.t_pi_prime);
      const double lhs = w2_phi * w2_phi;
      const double rhs = (1.0 - c.eta) * w2_t * w2_t + c.eta * p.w2_m * p.w2_m;
      ++checked;
      if (Violates(lhs, rhs)) ++violations;
      if (Violates(MixtureLhsLowerBound(c, p), w2_phi)) ++below_gelbrich;  // sanity of quadrature
      tightest = std::max(tightest, RelativeExcess(lhs, rhs));
      worst_ratio_stated = std::max(worst_ratio_stated, w2_phi / StatedBound(c, p));
    }
  r.verdict = violations + below_gelbrich > 0 ? Verdict::kRefuted : Verdict::kHolds;
  r.evidence = fmt::format(
      "{} 1-D cases, W₂ of mixtures by quantile quadrature: {} violations of the convexity bound "
      "(tightest (lhs − rhs)/max = {:.3g}), {} quadratures below the Gelbrich bound; the stated "
      "(1−η)γ_T + η/(1+λ) bound is exceeded up to {:.4g}×",
      checked, violations, tightest, below_gelbrich, worst_ratio_stated);
  return r;
}

ClaimReport AuditC2(const AuditContext& context) {
  Rng rng(context.seed + claim_seed::kC2);
  ClaimReport report;
  report.id = "C.2";
  report.title = "Lemma C.2: Φ_η = (1−η)T + ηM_π is a pseudo-contraction";
  report.statement =
      "Let Φ_η = (1−η)T + ηM_π. Under (B2)–(B6), W̄₂(Φ_η π, Φ_η π') ≤ [(1−η)γ_T + ηγ_M] W̄₂(π, π') "
      "+ c₁ηε_t (with γ_M = 1/(1+λ) from Lemma C.1); proof: convexity of W̄₂ and contractivity of "
      "T and M_π.";
  const std::vector<PhiCase> cases_2d = BuildC2Cases(context, rng, 2);
  const std::vector<PhiCase> cases_1d = BuildC2Cases(context, rng, 1);
  double worst[4] = {0.0, 0.0, 0.0, 0.0};
  ReadingReport interp_rev = AuditReading(ProxKL::kReverse, false, cases_2d, &worst[0]);
  ReadingReport interp_fwd = AuditReading(ProxKL::kForward, false, cases_2d, &worst[1]);
  ReadingReport mix_rev = AuditReading(ProxKL::kReverse, true, cases_1d, &worst[2]);
  ReadingReport mix_fwd = AuditReading(ProxKL::kForward, true, cases_1d, &worst[3]);
  ReadingReport corrected_interp = AuditCorrectedInterpolation(cases_2d);
  ReadingReport corrected_mix = AuditCorrectedMixture(context, rng);

  report.verdict = appendix_c::CombineReadings(
      {interp_rev.verdict, interp_fwd.verdict, mix_rev.verdict, mix_fwd.verdict});
  for (const ReadingReport* r : {&interp_rev, &mix_rev, &interp_fwd, &mix_fwd})
    if (!report.counterexample && r->counterexample) report.counterexample = r->counterexample;
  report.evidence = fmt::format(
      "Φ_η on {} pairs per reading (T with exact modulus γ_T, ν fixed so ε_t = 0), worst lhs / "
      "[(1−η)γ_T + η/(1+λ)]W̄₂: interpolation {:.4g} (reverse, {}) / {:.4g} (forward, {}); mixture "
      "{:.4g} (reverse, {}) / {:.4g} (forward, {}) with lhs = rigorous Gelbrich lower bound; "
      "corrected bounds: interpolation {}, mixture {}",
      cases_2d.size() + 1, worst[0], ToString(interp_rev.verdict), worst[1],
      ToString(interp_fwd.verdict), worst[2], ToString(mix_rev.verdict), worst[3],
      ToString(mix_fwd.verdict), ToString(corrected_interp.verdict),
      ToString(corrected_mix.verdict));
  if (report.verdict != Verdict::kHolds)
    report.corrected_statement =
        "Read Φ_η π as the interpolation (1−η)(μ,σ)_{Tπ} + η(μ,σ)_{M[π]} (the W₂ geodesic of "
        "commuting Gaussians, which stays in (B2)): W̄₂(Φ_η π, Φ_η π') ≤ (1−η)γ_T W̄₂(π, π') + η "
        "W̄₂(M_π[π], M_π[π']) ≤ [(1−η)γ_T + ηL_M] W̄₂(π, π') with L_M the true anchor modulus of "
        "Lemma C.1's correction (not 1/(1+λ); infinite across ties for the reverse KL, where only "
        "the first inequality holds). Read as a mixture, W₂ is not convex: the valid bound is "
        "W̄₂²(Φ_η π, Φ_η π') ≤ (1−η)W̄₂²(Tπ, Tπ') + ηW̄₂²(M[π], M[π']), i.e. modulus "
        "√((1−η)γ_T² + ηL_M²) ≥ (1−η)γ_T + ηL_M, and Φ_η π leaves the Gaussian class.";
  report.tests = {"properties/c2_joint_operator_prop.cc", "tests/theory/claim_c2_test.cc"};
  report.readings = {std::move(interp_rev), std::move(interp_fwd),       std::move(mix_rev),
                     std::move(mix_fwd),    std::move(corrected_interp), std::move(corrected_mix)};
  return report;
}

}  // namespace

MNEMO_REGISTER_CLAIM("C.2", AuditC2);

}  // namespace mnemo::theory
