// Audit of assumption (B5) (App. C, "Transport–entropy control"), as the paper states it:
//   There exists a constant c_TE > 0 (uniform in s) such that for diagonal Gaussians
//     W₂²(N(μ, Σ), N(μ', Σ')) ≤ c_TE KL(N(μ, Σ) ‖ N(μ', Σ')).
//   "(This is a standard transport inequality on sub-Gaussian families and is satisfied by
//   diagonal Gaussians with bounded moments.)"
//
// Closed forms (reference/gaussian_w2.h, gaussian_kl.h), per coordinate j:
//   W₂² = Σ_j (Δ_j² + (σ_j − σ'_j)²),  KL = Σ_j [log(σ'_j/σ_j) + (σ_j² + Δ_j²)/(2σ'_j²) − ½].
// Equal covariances σ = σ' and a mean shift Δ give W₂²/KL = 2σ'² exactly: no uniform c_TE over
// all diagonal Gaussians. Talagrand's T₂ inequality for the Gaussian reference N(μ', Σ') gives
//   W₂²(N(μ, Σ), N(μ', Σ')) ≤ 2 λ_max(Σ') KL(N(μ, Σ) ‖ N(μ', Σ')),
// per coordinate because (σ − σ')² ≤ 2σ'² log(σ'/σ) + σ² − σ'² ⇔ log r ≤ r − 1 (r = σ/σ'), tight
// for mean shifts with σ = σ'. The std that enters is the SECOND (reference) argument's.
//
// Readings: uniform over all diagonal Gaussians (as displayed); bounded moments σ'_j ≤ σ_max with
// c_TE = 2σ_max² (the parenthetical), checked in both argument orders near equality; and the
// constant built from the first argument's std instead.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "core/rng.h"
#include "reference/diag_gaussian.h"
#include "reference/gaussian_kl.h"
#include "reference/gaussian_w2.h"
#include "theory/appendix_c_common.h"
#include "theory/claim.h"
#include "theory/claim_seed.h"

namespace mnemo::theory {
namespace {

using appendix_c::RelativeExcess;
using appendix_c::Violates;

DiagGaussian B5Gaussian(const Eigen::VectorXd& mean, const Eigen::VectorXd& std) {
  return DiagGaussian{mean, std};
}
DiagGaussian Gaussian1D(double m, double s) {
  return B5Gaussian(Eigen::VectorXd::Constant(1, m), Eigen::VectorXd::Constant(1, s));
}

nlohmann::json GaussianJson(const DiagGaussian& g) {
  return {{"mean", std::vector<double>(g.mean.data(), g.mean.data() + g.dim())},
          {"std", std::vector<double>(g.std.data(), g.std.data() + g.dim())}};
}

// As displayed: for each candidate c_TE the pair N(0, s²), N(1, s²) with s² = c_TE has W₂² = 1 and
// KL = 1/(2s²), so c_TE KL = 1/2 < 1.
ReadingReport AuditUniform() {
  ReadingReport r;
  r.name = "uniform c_TE over all diagonal Gaussians (as displayed)";
  int refuted_candidates = 0;
  const std::vector<double> candidates = {1.0, 1e2, 1e4, 1e6, 1e8};
  double worst_identity_error = 0.0;
  for (const double c_te : candidates) {
    const double s = std::sqrt(c_te);
    const DiagGaussian a = Gaussian1D(0.0, s), b = Gaussian1D(1.0, s);
    const double w2 = GaussianW2Squared(a, b);  // Δ² = 1
    const double kl = GaussianKL(a, b);         // Δ²/(2s²)
    // The ratio W₂²/KL is 2s² exactly (closed forms); check the computed values agree.
    worst_identity_error = std::max(worst_identity_error, std::abs(w2 / kl / (2.0 * s * s) - 1.0));
    if (Violates(w2, c_te * kl)) {
      ++refuted_candidates;
      if (c_te == candidates.back()) {
        Witness w;
        w.values = {{"c_TE_candidate", c_te},
                    {"first", GaussianJson(a)},
                    {"second", GaussianJson(b)},
                    {"W2_squared", w2},
                    {"KL_first_second", kl}};
        w.lhs = w2;
        w.rhs = c_te * kl;
        w.relation = "<=";
        w.note =
            "lhs = W₂²(N(0,s²), N(1,s²)) = 1; rhs = c_TE KL = c_TE/(2s²) with s² = c_TE; the same "
            "construction defeats every candidate c_TE (W₂²/KL = 2s² is unbounded)";
        r.counterexample = w;
      }
    }
  }
  r.verdict = refuted_candidates == static_cast<int>(candidates.size()) ? Verdict::kRefuted
                                                                        : Verdict::kHolds;
  r.evidence = fmt::format(
      "equal stds s, unit mean shift: W₂²/KL = 2s² (computed ratios match to {:.2g}); each of "
      "the candidates c_TE = 1, 1e2, 1e4, 1e6, 1e8 is violated at s² = c_TE ({} of {})",
      worst_identity_error, refuted_candidates, candidates.size());
  return r;
}

struct Pair {
  DiagGaussian a, b;
};

// Random pairs near equality of T₂: equal covariances and a mean shift concentrated on the
// coordinate of largest σ', then perturbations of the stds of relative size 10^-k, and fully
// random pairs.
std::vector<Pair> BuildPairs(const AuditContext& context, Rng& rng) {
  std::vector<Pair> pairs;
  const int n = context.Cases(3000, 30000);
  for (int k = 0; k < n; ++k) {
    const Eigen::Index d = 1 + static_cast<Eigen::Index>(4 * rng.Uniform01());
    Eigen::VectorXd mean_b(d), std_b(d), mean_a(d), std_a(d);
    for (Eigen::Index j = 0; j < d; ++j) {
      mean_b(j) = 3.0 * rng.Normal();
      std_b(j) = std::pow(10.0, 4.0 * rng.Uniform01() - 2.0);
    }
    Eigen::Index jmax;
    std_b.maxCoeff(&jmax);
    const int kind = k % 3;
    const double perturb = std::pow(10.0, -1.0 - 8.0 * rng.Uniform01());
    for (Eigen::Index j = 0; j < d; ++j) {
      if (kind == 2) {  // fully random
        mean_a(j) = mean_b(j) + 3.0 * rng.Normal();
        std_a(j) = std::pow(10.0, 4.0 * rng.Uniform01() - 2.0);
        continue;
      }
      const double shift = j == jmax ? 1.0 : perturb;  // mostly along the largest σ'
      mean_a(j) = mean_b(j) + shift * std_b(j) * rng.Normal();
      // kind 0: equal stds (equality along jmax); kind 1: stds off by a relative 10^-k.
      std_a(j) = kind == 0 ? std_b(j) : std_b(j) * std::exp(perturb * rng.Normal());
    }
    pairs.push_back({B5Gaussian(mean_a, std_a), B5Gaussian(mean_b, std_b)});
  }
  return pairs;
}

// W₂²(a, b) ≤ 2 max_j σ_{ref,j}² KL(a ‖ b) with ref = b (`reference_second`) or ref = a (the
// constant built from the first argument's std).
struct BoundCheck {
  int violations = 0;
  double tightest = -std::numeric_limits<double>::infinity();  // max RelativeExcess
  double max_ratio = 0.0;  // max W₂²/(2 max σ_ref² KL): 1 is equality
  std::optional<Witness> witness;
};

BoundCheck CheckT2(const std::vector<Pair>& pairs, bool reference_second, bool swap_order) {
  BoundCheck out;
  for (const Pair& p0 : pairs) {
    const DiagGaussian& a = swap_order ? p0.b : p0.a;
    const DiagGaussian& b = swap_order ? p0.a : p0.b;
    const double w2 = GaussianW2Squared(a, b);  // W₂²(a, b)
    const double kl = GaussianKL(a, b);         // KL(a ‖ b)
    const double s_max = (reference_second ? b : a).std.maxCoeff();
    const double rhs = 2.0 * s_max * s_max * kl;  // 2 λ_max(Σ_ref) KL(a ‖ b)
    const double excess = RelativeExcess(w2, rhs);
    out.tightest = std::max(out.tightest, excess);
    if (rhs > 0.0) out.max_ratio = std::max(out.max_ratio, w2 / rhs);
    if (Violates(w2, rhs)) {
      ++out.violations;
      if (!out.witness) {
        Witness w;
        w.values = {{"first", GaussianJson(a)},
                    {"second", GaussianJson(b)},
                    {"std_used", reference_second ? "second argument" : "first argument"},
                    {"c_TE", 2.0 * s_max * s_max}};
        w.lhs = w2;
        w.rhs = rhs;
        w.relation = "<=";
        w.note = "lhs = W₂²(first, second); rhs = 2 max_j σ_j² KL(first ‖ second)";
        out.witness = w;
      }
    }
  }
  return out;
}

ReadingReport AuditBounded(const std::vector<Pair>& pairs, double* max_ratio) {
  ReadingReport r;
  r.name = "bounded moments: c_TE = 2 max_j σ'_j² (σ' of the reference, second argument)";
  const BoundCheck forward = CheckT2(pairs, true, false);
  const BoundCheck swapped = CheckT2(pairs, true, true);  // W₂²(b, a) ≤ 2 max σ_a² KL(b ‖ a)
  r.verdict = forward.violations + swapped.violations > 0 ? Verdict::kRefuted : Verdict::kHolds;
  *max_ratio = std::max(forward.max_ratio, swapped.max_ratio);
  if (forward.witness)
    r.counterexample = forward.witness;
  else if (swapped.witness)
    r.counterexample = swapped.witness;
  r.evidence = fmt::format(
      "{} pairs near equality (equal stds + mean shift on the largest σ', perturbed stds, random; "
      "d = 1..4), both argument orders: {} violations; max W₂²/(2σ'_max² KL) = {:.15g} (1 = "
      "equality), tightest relative excess {:.3g}",
      pairs.size(), forward.violations + swapped.violations,
      std::max(forward.max_ratio, swapped.max_ratio), std::max(forward.tightest, swapped.tightest));
  return r;
}

ReadingReport AuditFirstArgumentStd(const std::vector<Pair>& pairs) {
  ReadingReport r;
  r.name = "constant from the first argument's std: c_TE = 2 max_j σ_j²";
  BoundCheck check = CheckT2(pairs, false, false);
  // The clean witness: N(0, 0.1²) against N(0, 1): W₂² = 0.81, 2·0.01·KL = 0.036.
  const std::vector<Pair> clean = {{Gaussian1D(0.0, 0.1), Gaussian1D(0.0, 1.0)}};
  const BoundCheck clean_check = CheckT2(clean, false, false);
  if (clean_check.witness) {
    ++check.violations;
    check.witness = clean_check.witness;
  }
  r.verdict = check.violations > 0 ? Verdict::kRefuted : Verdict::kHolds;
  r.counterexample = check.witness;
  r.evidence = fmt::format(
      "{} pairs + N(0,0.1²) vs N(0,1): {} violate W₂² ≤ 2 max σ_first² KL(first ‖ second); max "
      "ratio {:.4g}",
      pairs.size() + 1, check.violations, std::max(check.max_ratio, clean_check.max_ratio));
  return r;
}

ClaimReport AuditB5(const AuditContext& context) {
  Rng rng(context.seed + claim_seed::kB5);
  ClaimReport report;
  report.id = "B5";
  report.title = "(B5): transport–entropy control W₂² ≤ c_TE KL for diagonal Gaussians";
  report.statement =
      "There exists a constant c_TE > 0 (uniform in s) such that for diagonal Gaussians "
      "W₂²(N(μ,Σ), N(μ',Σ')) ≤ c_TE KL(N(μ,Σ) ‖ N(μ',Σ')) (a standard transport inequality on "
      "sub-Gaussian families, satisfied by diagonal Gaussians with bounded moments).";
  const std::vector<Pair> pairs = BuildPairs(context, rng);
  ReadingReport uniform = AuditUniform();
  double max_ratio = 0.0;
  ReadingReport bounded = AuditBounded(pairs, &max_ratio);
  ReadingReport first_std = AuditFirstArgumentStd(pairs);
  report.verdict =
      appendix_c::CombineReadings({uniform.verdict, bounded.verdict, first_std.verdict});
  report.counterexample = uniform.counterexample;
  report.evidence = fmt::format(
      "closed-form W₂² and KL: as displayed {} (W₂²/KL = 2s², each c_TE ≤ 1e8 violated); with "
      "c_TE = 2σ'_max² {} on {} near-equality pairs x 2 orders ({}); constant from the first "
      "argument's std {}",
      ToString(uniform.verdict), ToString(bounded.verdict), pairs.size(),
      fmt::format("max W₂²/(2σ'_max² KL) = {:.15g}, 1 = equality", max_ratio),
      ToString(first_std.verdict));
  if (report.verdict != Verdict::kHolds)
    report.corrected_statement =
        "No c_TE works for all diagonal Gaussians (equal stds s and a mean shift give W₂²/KL = "
        "2s²). For N(μ', Σ') with Σ' = diag(σ'²): W₂²(N(μ,Σ), N(μ',Σ')) ≤ Σ_j 2σ'_j² KL_j ≤ 2 "
        "max_j σ'_j² KL(N(μ,Σ) ‖ N(μ',Σ')) (Talagrand's T₂ for the Gaussian reference, the second "
        "argument), with equality for a mean shift along the largest σ'_j at Σ = Σ'. So c_TE = "
        "2σ_max² holds uniformly over the class with stds ≤ σ_max (as (B2) with compact Θ gives), "
        "and is the best constant there; the std of the first argument does not control it.";
  report.tests = {"properties/b5_transport_entropy_prop.cc", "tests/theory/claim_b5_test.cc"};
  report.readings = {std::move(uniform), std::move(bounded), std::move(first_std)};
  return report;
}

}  // namespace

MNEMO_REGISTER_CLAIM("B5", AuditB5);

}  // namespace mnemo::theory
