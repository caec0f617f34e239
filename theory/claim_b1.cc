// Claim B.1 — Lemma B.1 (App. B.2, "Exact variance factor under correlation"), as the paper
// states it:
//
//   Let κ and ρ_t be as in (A2). Then, for each coordinate (and hence for the vector under
//   isotropic scaling),
//     Var((1 − β)ĝ_t + βḡ_t) / Var(ĝ_t) = (1 − β)² + β²κ + 2β(1 − β)ρ_t√κ          (B.1a)
//                                          ∈ [(1 − β − β√κ)², 1].                        (B.1b)
//   In particular, if ρ_t ≥ 0 and κ < 1, memory fusion strictly reduces variance for any
//   β ∈ (0, 1).                                                                          (B.1c)
//
// (A2) and App. B's preamble only BOUND the noises ξ = ĝ − g and ζ = ḡ − E ḡ:
// E‖ξ‖² ≤ σ², E‖ζ‖² ≤ κσ² with κ ∈ [0, 1), and Corr(ξ, ζ) = ρ_t. The ratio in (B.1a) involves the
// ACTUAL ratio κ_t := Var ζ / Var ξ, which equals (A2)'s κ only when both bounds are tight.
//
// Readings, each audited on its own:
//   R1  (A2) with equalities, coordinatewise: Var ξ_j = s², Var ζ_j = κ s², Corr(ξ_j, ζ_j) = ρ
//       (the reading under which the factor is "exact"; also the fixture's noise model);
//   R2  (A2) as written (bounds), d = 1: Var ξ = s_ξ² ≤ σ², Var ζ = s_ζ² ≤ κσ², Corr = ρ.
// The corrected statement (κ → κ_t) is checked on both families.
//
// Every instance is drawn on a dyadic grid and both sides are evaluated exactly in rational
// arithmetic (theory/app_b_moments.h): Var(d) = (1 − β)² Var ξ + β² Var ζ + 2β(1 − β) Cov(ξ, ζ)
// with Cov = ρ std ξ std ζ is the definition of the correlation, not the lemma's formula.
#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/rng.h"
#include "theory/app_b_moments.h"
#include "theory/claim.h"
#include "theory/claim_seed.h"

namespace mnemo::theory {
namespace {

using app_b::Bernoulli;
using app_b::Chi;
using app_b::ChiPlus;
using app_b::DyadicUniform;
using app_b::Exact;
using app_b::FusedNoiseVariance;
using app_b::Rational;
using app_b::ToDouble;

// A violation counts only if it exceeds this (the sides are exact, so any positive excess is
// real; the tolerance keeps the verdict about violations that matter numerically).
constexpr double kB1Tol = 1e-9;

// One instance of the lemma's setting, per coordinate. All fields are exact doubles.
struct B1Instance {
  double beta_mix = 0;    // β
  double sqrt_kappa = 0;  // √κ of (A2), < 1
  double rho_corr = 0;    // ρ_t = Corr(ξ_j, ζ_j)
  double sigma2 = 1;      // σ² of (A2) (scale-free: both sides are ratios)
  double std_xi = 0;      // std ξ_j > 0
  double std_zeta = 0;    // std ζ_j ≥ 0
};

// Every number of the lemma on one instance, exactly.
struct B1Sides {
  Rational ratio;       // Var(d_j)/Var(ĝ_j), the left side of (B.1a)
  Rational chi;         // χ(β, κ, ρ) with (A2)'s κ, the right side of (B.1a)
  Rational lower;       // (1 − β − β√κ)², the lower end of (B.1b)
  Rational chi_actual;  // χ(β, κ_t, ρ) with √κ_t = std ζ/std ξ (corrected (B.1a))
  Rational lower_actual, upper_actual;  // (1 − β ∓ β√κ_t)² (corrected (B.1b))
  Rational var_fused;                   // Var(d_j)
  Rational chi_plus;  // χ⁺(β, κ, ρ): Var(d_j) ≤ χ⁺σ² (corrected, absolute)
};

B1Sides EvaluateB1(const B1Instance& in) {
  const Rational beta = Exact(in.beta_mix), r = Exact(in.sqrt_kappa), rho = Exact(in.rho_corr);
  const Rational s_xi = Exact(in.std_xi), s_zeta = Exact(in.std_zeta);
  const Rational var_xi = s_xi * s_xi;        // Var ĝ_j = Var ξ_j
  const Rational var_zeta = s_zeta * s_zeta;  // Var ḡ_j = Var ζ_j
  const Rational cov = rho * s_xi * s_zeta;   // Cov(ξ_j, ζ_j) = ρ std ξ std ζ
  B1Sides out;
  out.var_fused = FusedNoiseVariance(beta, var_xi, var_zeta, cov);  // Var((1 − β)ĝ + βḡ)_j
  out.ratio = out.var_fused / var_xi;
  out.chi = Chi(beta, r, rho);
  const Rational low = 1 - beta - beta * r;  // 1 − β − β√κ
  out.lower = low * low;
  const Rational r_actual = s_zeta / s_xi;  // √κ_t
  out.chi_actual = Chi(beta, r_actual, rho);
  const Rational low_a = 1 - beta - beta * r_actual, up_a = 1 - beta + beta * r_actual;
  out.lower_actual = low_a * low_a;
  out.upper_actual = up_a * up_a;
  out.chi_plus = ChiPlus(beta, r, rho);
  return out;
}

nlohmann::json B1InstanceJson(const B1Instance& in) {
  return {{"beta_mix", in.beta_mix},
          {"sqrt_kappa", in.sqrt_kappa},
          {"kappa_var", in.sqrt_kappa * in.sqrt_kappa},
          {"rho_corr", in.rho_corr},
          {"sigma2_noise", in.sigma2},
          {"std_xi", in.std_xi},
          {"std_zeta", in.std_zeta},
          {"var_xi", in.std_xi * in.std_xi},
          {"var_zeta", in.std_zeta * in.std_zeta}};
}

// β with mass at and near the ends of [0, 1].
double DrawB1Beta(Rng& rng) {
  const double u = rng.Uniform01();
  if (u < 0.1) return 0.0;
  if (u < 0.2) return 1.0;
  if (u < 0.3) return DyadicUniform(rng, 0.0, 1.0 / 1024);
  if (u < 0.4) return DyadicUniform(rng, 1.0 - 1.0 / 1024, 1.0);
  return DyadicUniform(rng, 0.0, 1.0);
}

// √κ ∈ [0, 1) with mass at 0 and just below 1 (κ < 1 strictly, as (A2) asks).
double DrawB1SqrtKappa(Rng& rng) {
  const double u = rng.Uniform01();
  const double top = 1.0 - 1.0 / (1 << 20);
  if (u < 0.1) return 0.0;
  if (u < 0.4) return std::min(top, DyadicUniform(rng, 1.0 - 1.0 / 1024, 1.0));
  return std::min(top, DyadicUniform(rng, 0.0, 1.0));
}

// ρ ∈ [−1, 1] with mass at and near ±1.
double DrawB1Rho(Rng& rng) {
  const double u = rng.Uniform01();
  if (u < 0.1) return -1.0;
  if (u < 0.2) return 1.0;
  if (u < 0.3) return DyadicUniform(rng, -1.0, -1.0 + 1.0 / 1024);
  if (u < 0.4) return DyadicUniform(rng, 1.0 - 1.0 / 1024, 1.0);
  return DyadicUniform(rng, -1.0, 1.0);
}

// R1: Var ζ_j = κ Var ξ_j exactly (std ζ = √κ std ξ), Var ξ_j = s² with s ∈ [1/8, 1].
B1Instance DrawEqualityInstance(Rng& rng) {
  B1Instance in;
  in.beta_mix = DrawB1Beta(rng);
  in.sqrt_kappa = DrawB1SqrtKappa(rng);
  in.rho_corr = DrawB1Rho(rng);
  in.std_xi = DyadicUniform(rng, 0.125, 1.0, 12);
  in.std_zeta = in.sqrt_kappa * in.std_xi;  // exact: 20 + 15 significant bits
  in.sigma2 = in.std_xi * in.std_xi;        // σ² = Var ξ_j (tight)
  return in;
}

// R2: (A2)'s bounds only, σ² = 1: std ξ ∈ [1/8, 1], std ζ = √κ v with v ∈ [1/8, 1], mass at the
// corners (tight bounds, smallest Var ξ).
B1Instance DrawBoundInstance(Rng& rng) {
  B1Instance in;
  in.beta_mix = DrawB1Beta(rng);
  in.sqrt_kappa = DrawB1SqrtKappa(rng);
  in.rho_corr = DrawB1Rho(rng);
  in.sigma2 = 1.0;
  in.std_xi = Bernoulli(rng, 0.25) ? 0.125 : DyadicUniform(rng, 0.125, 1.0);
  const double v = Bernoulli(rng, 0.25) ? 1.0 : DyadicUniform(rng, 0.125, 1.0, 12);
  in.std_zeta = in.sqrt_kappa * v;  // Var ζ = κ v² ≤ κσ²
  return in;
}

bool B1Exceeds(const Rational& excess) {
  return excess > Exact(kB1Tol);
}

// Checks of the corrected statement on one instance; returns the number of failed checks.
int CorrectedFailures(const B1Instance& in, const B1Sides& s) {
  int failures = 0;
  if (s.ratio != s.chi_actual) ++failures;  // (B.1a) with κ_t, an identity
  if (s.ratio < s.lower_actual || s.ratio > s.upper_actual) ++failures;  // (B.1b) with κ_t
  const bool interior = in.beta_mix > 0 && in.beta_mix < 1;
  if (interior && in.std_zeta < in.std_xi && !(s.ratio < 1)) ++failures;  // κ_t < 1 ⇒ reduction
  if (s.var_fused > s.chi_plus * Exact(in.sigma2)) ++failures;  // Var(d) ≤ χ⁺σ² ((A2) bounds)
  return failures;
}

ClaimReport AuditB1(const AuditContext& ctx) {
  Rng rng(ctx.seed + claim_seed::kB1);
  const int n = ctx.Cases(10000, 100000);

  ClaimReport report;
  report.id = "B.1";
  report.title = "Lemma B.1: exact variance factor under correlation";
  report.statement =
      "Let kappa and rho_t be as in (A2). Then, for each coordinate (and hence for the vector "
      "under isotropic scaling), Var((1-beta) g_hat_t + beta g_bar_t) / Var(g_hat_t) = (1-beta)^2 "
      "+ beta^2 kappa + 2 beta (1-beta) rho_t sqrt(kappa) in [(1-beta-beta sqrt(kappa))^2, 1]. In "
      "particular, if rho_t >= 0 and kappa < 1, memory fusion strictly reduces variance for any "
      "beta in (0, 1).";
  report.tests = {"properties/b1_variance_factor_prop.cc", "tests/theory/claim_b1_test.cc"};

  int corrected_checked = 0, corrected_failed = 0;

  // --- R1: equalities --------------------------------------------------------------------------
  int r1_identity = 0, r1_interval = 0, r1_strict = 0, r1_strict_any_rho = 0, r1_interior = 0;
  double r1_min_gap_to_one = std::numeric_limits<double>::infinity();  // min 1 − χ, β ∈ (0, 1)
  std::optional<Witness> r1_witness;
  for (int i = 0; i < n; ++i) {
    const B1Instance in = DrawEqualityInstance(rng);
    const B1Sides s = EvaluateB1(in);
    const bool identity_ok = s.ratio == s.chi;                          // (B.1a)
    const bool interval_ok = s.lower <= s.chi && s.chi <= Rational(1);  // (B.1b)
    const bool interior = in.beta_mix > 0 && in.beta_mix < 1;
    if (!identity_ok) ++r1_identity;
    if (!interval_ok) ++r1_interval;
    if (interior) {
      ++r1_interior;
      if (in.rho_corr >= 0 && !(s.ratio < 1)) ++r1_strict;  // (B.1c)
      if (!(s.ratio < 1)) ++r1_strict_any_rho;              // (B.1c) without ρ ≥ 0
      r1_min_gap_to_one = std::min(r1_min_gap_to_one, ToDouble(1 - s.chi));
    }
    if ((!identity_ok || !interval_ok || (interior && in.rho_corr >= 0 && !(s.ratio < 1))) &&
        !r1_witness) {
      r1_witness = Witness{B1InstanceJson(in), ToDouble(s.ratio), ToDouble(s.chi), "=",
                           "R1: Var(d_j)/Var(g_hat_j) vs chi(beta, kappa, rho)"};
    }
    ++corrected_checked;
    if (CorrectedFailures(in, s) > 0) ++corrected_failed;
  }
  ReadingReport r1;
  r1.name =
      "R1: (A2) with equalities, per coordinate (Var zeta_j = kappa Var xi_j, Corr(xi_j, zeta_j) "
      "= rho)";
  r1.verdict = (r1_identity + r1_interval + r1_strict) == 0 ? Verdict::kHolds : Verdict::kRefuted;
  r1.counterexample = r1_witness;
  r1.evidence = fmt::format(
      "{} exact instances (beta, rho at/near the ends, kappa up to 1-2^-20): (B.1a) fails {}, "
      "(B.1b) fails {}, (B.1c) fails {}/{} with beta in (0,1); min 1-chi = {:.3g}; the ratio is "
      "< 1 for every rho (rho >= 0 is not needed): failures {}",
      n, r1_identity, r1_interval, r1_strict, r1_interior, r1_min_gap_to_one, r1_strict_any_rho);

  // --- R2: (A2)'s bounds ------------------------------------------------------------------------
  int r2_identity = 0, r2_upper = 0, r2_lower = 0, r2_strict = 0, r2_strict_cases = 0;
  Rational r2_worst_excess(0);  // max (ratio − 1) over instances meeting (B.1c)'s hypotheses
  std::optional<B1Instance> r2_worst;
  B1Sides r2_worst_sides;
  for (int i = 0; i < n; ++i) {
    const B1Instance in = DrawBoundInstance(rng);
    const B1Sides s = EvaluateB1(in);
    if (s.ratio != s.chi) ++r2_identity;
    if (B1Exceeds(s.ratio - 1)) ++r2_upper;
    if (B1Exceeds(s.lower - s.ratio)) ++r2_lower;
    const bool strict_hyp = in.beta_mix > 0 && in.beta_mix < 1 && in.rho_corr >= 0;
    if (strict_hyp) {
      ++r2_strict_cases;
      if (!(s.ratio < 1)) ++r2_strict;
      if (s.ratio - 1 > r2_worst_excess) {
        r2_worst_excess = s.ratio - 1;
        r2_worst = in;
        r2_worst_sides = s;
      }
    }
    ++corrected_checked;
    if (CorrectedFailures(in, s) > 0) ++corrected_failed;
  }
  ReadingReport r2;
  r2.name =
      "R2: (A2) as written, bounds (Var xi <= sigma^2, Var zeta <= kappa sigma^2, Corr = rho), "
      "d = 1";
  const bool r2_refuted = r2_worst && B1Exceeds(r2_worst_excess);
  r2.verdict = r2_refuted ? Verdict::kRefuted : Verdict::kHolds;
  if (r2_refuted) {
    r2.counterexample = Witness{
        B1InstanceJson(*r2_worst), ToDouble(r2_worst_sides.ratio), 1.0, "<=",
        fmt::format("lhs = Var((1-beta) g_hat + beta g_bar)/Var(g_hat) = [(1-beta)^2 var_xi + "
                    "beta^2 var_zeta + 2 beta (1-beta) rho std_xi std_zeta]/var_xi (exact); rhs = "
                    "the upper end 1 of (B.1b). rho >= 0, kappa < 1, beta in (0,1), so (B.1c) "
                    "fails too; (B.1a)'s chi = {:.17g}",
                    ToDouble(r2_worst_sides.chi))};
  }
  r2.evidence = fmt::format(
      "{} exact instances with Var xi in [1/64, 1] sigma^2: ratio != chi(kappa) in {}, ratio > 1 "
      "in {}, ratio below (1-beta-beta sqrt(kappa))^2 in {}, no strict reduction in {}/{} "
      "meeting (B.1c)'s hypotheses; worst ratio {:.6g} > 1",
      n, r2_identity, r2_upper, r2_lower, r2_strict, r2_strict_cases,
      r2_worst ? ToDouble(r2_worst_sides.ratio) : 0.0);

  // --- corrected statement
  // ------------------------------------------------------------------------
  ReadingReport corrected;
  corrected.name =
      "corrected: kappa_t := Var zeta / Var xi (actual ratio) in (B.1a)-(B.1c); Var(d) <= "
      "chi+ sigma^2 under the bounds";
  corrected.verdict = corrected_failed == 0 ? Verdict::kHolds : Verdict::kRefuted;
  corrected.evidence = fmt::format(
      "{} exact instances of R1 and R2: identity, interval, reduction for kappa_t < 1 "
      "and Var(d) <= chi+ sigma^2 fail in {}",
      corrected_checked, corrected_failed);

  report.verdict = app_b::CombineReadings({r1.verdict, r2.verdict}, corrected_failed == 0);
  report.counterexample = r2.counterexample ? r2.counterexample : r1.counterexample;
  if (report.verdict != Verdict::kHolds) {
    report.corrected_statement =
        "Let kappa_t := Var(zeta_t,j)/Var(xi_t,j) be the ACTUAL variance ratio (it equals (A2)'s "
        "kappa only if both of (A2)'s variance bounds are tight, coordinatewise) and rho_t = "
        "Corr(xi_t,j, zeta_t,j). Then Var((1-beta) g_hat_t + beta g_bar_t)_j / Var(g_hat_t)_j = "
        "(1-beta)^2 + beta^2 kappa_t + 2 beta (1-beta) rho_t sqrt(kappa_t) in [(1-beta-beta "
        "sqrt(kappa_t))^2, (1-beta+beta sqrt(kappa_t))^2]; if kappa_t < 1 the ratio is < 1 for "
        "every beta in (0,1) and every rho_t in [-1,1]. Under (A2)'s bounds alone the ratio is "
        "unbounded; only the absolute bound Var(d)_j <= chi+ sigma^2 <= (1-beta+beta "
        "sqrt(kappa))^2 sigma^2 <= sigma^2 holds, with chi+ = chi(beta, kappa, max(rho_t, 0)).";
  }
  report.readings = {r1, r2, corrected};
  report.evidence = fmt::format(
      "exact rational evaluation, {} instances per reading: R1 (equalities) {} ({} failures); R2 "
      "((A2) bounds) {}: ratio > 1 in {}/{}, worst {:.6g} with rho >= 0, kappa < 1; corrected "
      "{}/{} pass",
      n, ToString(r1.verdict), r1_identity + r1_interval + r1_strict, ToString(r2.verdict),
      r2_upper, n, r2_worst ? ToDouble(r2_worst_sides.ratio) : 0.0,
      corrected_checked - corrected_failed, corrected_checked);
  return report;
}

MNEMO_REGISTER_CLAIM("B.1", AuditB1);

}  // namespace
}  // namespace mnemo::theory
