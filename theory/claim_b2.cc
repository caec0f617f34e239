// Claim B.2 — Lemma B.2 (App. B.2, "Second moment of the fused direction"), as the paper states
// it:
//
//   With (A1)–(A2),
//     E[‖d_t‖² | θ_t] ≤ ‖(1 − β)g_t + β(g_t + b_t)‖²  +  χ_t(β, κ, ρ_t) σ²,               (B.2a)
//                       └──── ≤ 2‖g_t‖² + 2β²B_t² ──┘     (B.2b)  └ χ_t ≤ 1 ┘  (B.2c)
//   with χ_t = (1 − β)² + β²κ + 2β(1 − β)ρ_t√κ, b_t := E[ḡ_t | θ_t] − g_t, ‖b_t‖ ≤ B_t.
//
// Exactly, E d = g + βb and E‖d‖² = ‖g + βb‖² + tr Cov(d) with
//   tr Cov(d) = (1 − β)² E‖ξ‖² + β² E‖ζ‖² + 2β(1 − β) E⟨ξ, ζ⟩,
// so (B.2a) is the claim tr Cov(d) ≤ χσ². It is an equality when (A2)'s bounds are tight and the
// correlation is "isotropic"; with (A2)'s bounds (E‖ξ‖² ≤ σ², E‖ζ‖² ≤ κσ²) and ρ < 0 the negative
// cross term shrinks with the variances while χσ² does not.
//
// Readings, each audited on its own:
//   RE  (A2) with equalities, coordinatewise: std ζ_j = √κ std ξ_j, Corr(ξ_j, ζ_j) = ρ,
//       σ² = E‖ξ‖² (the fixture's model, B.1's "isotropic scaling");
//   RV  (A2) as written (bounds) with the vector correlation E⟨ξ, ζ⟩ = ρ √(E‖ξ‖² E‖ζ‖²);
//   RC  (A2) with equalities E‖ξ‖² = σ², E‖ζ‖² = κσ², correlation coordinatewise
//       (Corr(ξ_j, ζ_j) = ρ for every j), anisotropic covariances, d = 2.
// Corrected statement: χ_t → χ_t⁺ = χ(β, κ, max(ρ_t, 0)) (theory/app_b_moments.h), checked on all
// three families.
//
// All parameters are dyadic (or, for RC, rational points of the unit circle) and every side is
// evaluated exactly in rational arithmetic.
#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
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
using app_b::UniformInt;
using app_b::UnitCircleRational;

constexpr double kB2Tol = 1e-9;  // a violation counts only above this (the sides are exact)

enum class B2NoiseKind { kEqualities, kVectorBounds, kCoordinatewiseAnisotropic };

struct B2Instance {
  B2NoiseKind kind = B2NoiseKind::kEqualities;
  std::vector<double> g;  // g_t = ∇J(θ_t)
  std::vector<double> b;  // b_t = E[ḡ_t | θ_t] − g_t; B_t := ‖b_t‖ (the tight bound)
  double beta_mix = 0, sqrt_kappa = 0, rho_corr = 0;
  // kEqualities: std ξ_j (σ² := Σ_j std ξ_j², std ζ_j = √κ std ξ_j).
  std::vector<double> std_xi;
  // kVectorBounds: σ² = 1, (E‖ξ‖²)^{1/2} = std_xi_norm ≤ 1, (E‖ζ‖²)^{1/2} = std_zeta_norm ≤ √κ.
  double std_xi_norm = 0, std_zeta_norm = 0;
  // kCoordinatewiseAnisotropic: σ² = 1, std ξ = (cos φ₁, sin φ₁), std ζ = √κ (cos φ₂, sin φ₂),
  // φ_i = 2 arctan t_i (rational points, theory/app_b_moments.h).
  double t_xi = 0, t_zeta = 0;
};

struct B2Sides {
  Rational second_moment;  // E‖d‖² = ‖g + βb‖² + tr Cov(d)
  Rational mean_sq;        // ‖(1 − β)g + β(g + b)‖² = ‖g + βb‖²
  Rational trace_cov;      // tr Cov(d)
  Rational sigma2;         // σ²
  Rational chi, chi_plus;  // χ_t and the corrected χ_t⁺
  Rational brace;          // 2‖g‖² + 2β²B² (B.2b)
  Rational rhs() const { return mean_sq + chi * sigma2; }  // (B.2a)'s right side
  Rational rhs_corrected() const { return mean_sq + chi_plus * sigma2; }
};

B2Sides EvaluateB2(const B2Instance& in) {
  const Rational beta = Exact(in.beta_mix), r = Exact(in.sqrt_kappa), rho = Exact(in.rho_corr);
  B2Sides s;
  Rational g_sq(0), b_sq(0);
  s.mean_sq = 0;
  for (std::size_t j = 0; j < in.g.size(); ++j) {
    const Rational gj = Exact(in.g[j]), bj = Exact(in.b[j]);
    const Rational mj = gj + beta * bj;  // (E d)_j = (1 − β)g_j + β(g_j + b_j)
    s.mean_sq += mj * mj;
    g_sq += gj * gj;
    b_sq += bj * bj;  // B_t² = ‖b_t‖²
  }
  s.brace = 2 * g_sq + 2 * beta * beta * b_sq;
  s.trace_cov = 0;
  switch (in.kind) {
    case B2NoiseKind::kEqualities: {
      s.sigma2 = 0;
      for (double p : in.std_xi) {
        const Rational pj = Exact(p), qj = r * pj;  // std ζ_j = √κ std ξ_j
        s.sigma2 += pj * pj;                        // σ² = E‖ξ‖² (tight)
        s.trace_cov += FusedNoiseVariance(beta, pj * pj, qj * qj, rho * pj * qj);
      }
      break;
    }
    case B2NoiseKind::kVectorBounds: {
      s.sigma2 = 1;
      const Rational sa = Exact(in.std_xi_norm), sb = Exact(in.std_zeta_norm);
      // E‖ξ‖² = sa², E‖ζ‖² = sb², E⟨ξ, ζ⟩ = ρ sa sb (vector correlation).
      s.trace_cov = FusedNoiseVariance(beta, sa * sa, sb * sb, rho * sa * sb);
      break;
    }
    case B2NoiseKind::kCoordinatewiseAnisotropic: {
      s.sigma2 = 1;
      const auto p = UnitCircleRational(Exact(in.t_xi));    // std ξ = (cos φ₁, sin φ₁)
      const auto q = UnitCircleRational(Exact(in.t_zeta));  // std ζ / √κ = (cos φ₂, sin φ₂)
      const Rational pj[2] = {p.cos_phi, p.sin_phi};
      const Rational qj[2] = {r * q.cos_phi, r * q.sin_phi};
      // Corr(ξ_j, ζ_j) = ρ: Cov_j = ρ std ξ_j std ζ_j; Σ_j std ξ_j² = 1, Σ_j std ζ_j² = κ.
      for (int j = 0; j < 2; ++j)
        s.trace_cov += FusedNoiseVariance(beta, pj[j] * pj[j], qj[j] * qj[j], rho * pj[j] * qj[j]);
      break;
    }
  }
  s.second_moment = s.mean_sq + s.trace_cov;
  s.chi = Chi(beta, r, rho);
  s.chi_plus = ChiPlus(beta, r, rho);
  return s;
}

std::vector<double> DyadicVector(Rng& rng, int d, double lo, double hi) {
  std::vector<double> v(static_cast<std::size_t>(d));
  for (double& x : v) x = DyadicUniform(rng, lo, hi, 12);
  return v;
}

double DrawB2Beta(Rng& rng) {
  const double u = rng.Uniform01();
  if (u < 0.1) return 0.0;
  if (u < 0.2) return 1.0;
  if (u < 0.3) return DyadicUniform(rng, 0.0, 1.0 / 1024);
  if (u < 0.4) return DyadicUniform(rng, 1.0 - 1.0 / 1024, 1.0);
  return DyadicUniform(rng, 0.0, 1.0);
}

double DrawB2SqrtKappa(Rng& rng) {
  const double top = 1.0 - 1.0 / (1 << 20);  // κ < 1 strictly
  const double u = rng.Uniform01();
  if (u < 0.1) return 0.0;
  if (u < 0.4) return std::min(top, DyadicUniform(rng, 1.0 - 1.0 / 1024, 1.0));
  return std::min(top, DyadicUniform(rng, 0.0, 1.0));
}

double DrawB2Rho(Rng& rng) {
  const double u = rng.Uniform01();
  if (u < 0.15) return -1.0;
  if (u < 0.25) return 1.0;
  if (u < 0.35) return DyadicUniform(rng, -1.0, -1.0 + 1.0 / 1024);
  return DyadicUniform(rng, -1.0, 1.0);
}

B2Instance DrawInstance(B2NoiseKind kind, Rng& rng) {
  B2Instance in;
  in.kind = kind;
  const int d = kind == B2NoiseKind::kCoordinatewiseAnisotropic ? 2 : UniformInt(rng, 1, 4);
  in.beta_mix = DrawB2Beta(rng);
  in.sqrt_kappa = DrawB2SqrtKappa(rng);
  in.rho_corr = DrawB2Rho(rng);
  in.g = DyadicVector(rng, d, -2.0, 2.0);
  if (Bernoulli(rng, 0.1)) {
    // g = βb: (B.2b)'s brace is tight. β ∈ {1/4, 1/2, 1} keeps b = g/β exact.
    const double betas[3] = {0.25, 0.5, 1.0};
    in.beta_mix = betas[UniformInt(rng, 0, 2)];
    in.b.resize(in.g.size());
    for (std::size_t j = 0; j < in.g.size(); ++j) in.b[j] = in.g[j] / in.beta_mix;
  } else {
    in.b = DyadicVector(rng, d, -1.0, 1.0);
  }
  switch (kind) {
    case B2NoiseKind::kEqualities:
      in.std_xi = DyadicVector(rng, d, 0.0, 1.0);
      if (Bernoulli(rng, 0.5)) in.std_xi.assign(in.std_xi.size(), in.std_xi[0]);  // isotropic
      if (in.std_xi[0] == 0.0) in.std_xi[0] = 0.5;  // E‖ξ‖² > 0: the correlation is defined
      break;
    case B2NoiseKind::kVectorBounds: {
      // Mass at the corners: E‖ξ‖² at its smallest (1/64) or tight, E‖ζ‖² tight.
      in.std_xi_norm = Bernoulli(rng, 0.3) ? 0.125 : DyadicUniform(rng, 0.125, 1.0, 12);
      const double v = Bernoulli(rng, 0.3) ? 1.0 : DyadicUniform(rng, 0.125, 1.0, 12);
      in.std_zeta_norm = in.sqrt_kappa * v;  // E‖ζ‖² = κ v² ≤ κσ²
      break;
    }
    case B2NoiseKind::kCoordinatewiseAnisotropic:
      // t ∈ [2^-10, 1 − 2^-10]: every coordinate has positive variance.
      in.t_xi = DyadicUniform(rng, 1.0 / 1024, 1.0 - 1.0 / 1024, 12);
      in.t_zeta = DyadicUniform(rng, 1.0 / 1024, 1.0 - 1.0 / 1024, 12);
      if (in.sqrt_kappa == 0.0) in.sqrt_kappa = 0.5;  // ζ ≢ 0: its correlation is defined
      break;
  }
  return in;
}

nlohmann::json B2InstanceJson(const B2Instance& in, const B2Sides& s) {
  nlohmann::json j = {{"g", in.g},
                      {"b", in.b},
                      {"beta_mix", in.beta_mix},
                      {"sqrt_kappa", in.sqrt_kappa},
                      {"kappa_var", in.sqrt_kappa * in.sqrt_kappa},
                      {"rho_corr", in.rho_corr},
                      {"sigma2_noise", ToDouble(s.sigma2)}};
  double b_sq = 0;
  for (double x : in.b) b_sq += x * x;
  j["B2"] = b_sq;  // B_t² = ‖b_t‖² (exact: few-bit components)
  switch (in.kind) {
    case B2NoiseKind::kEqualities:
      j["noise"] = "coordinatewise equalities: std_zeta_j = sqrt_kappa std_xi_j, Corr_j = rho";
      j["std_xi"] = in.std_xi;
      break;
    case B2NoiseKind::kVectorBounds:
      j["noise"] =
          "vector moments: E|xi|^2 = std_xi_norm^2 <= sigma2, E|zeta|^2 = std_zeta_norm^2 <= "
          "kappa sigma2, E<xi,zeta> = rho std_xi_norm std_zeta_norm (e.g. xi = std_xi_norm e u, "
          "zeta = std_zeta_norm (rho e + sqrt(1-rho^2) e') u, e, e' independent Rademacher, u a "
          "unit vector)";
      j["std_xi_norm"] = in.std_xi_norm;
      j["std_zeta_norm"] = in.std_zeta_norm;
      break;
    case B2NoiseKind::kCoordinatewiseAnisotropic: {
      j["noise"] =
          "d = 2, std_xi = ((1-t_xi^2), 2 t_xi)/(1+t_xi^2), std_zeta = sqrt_kappa ((1-t_zeta^2), "
          "2 t_zeta)/(1+t_zeta^2), Corr(xi_j, zeta_j) = rho for j = 1, 2; E|xi|^2 = 1 = sigma2, "
          "E|zeta|^2 = kappa sigma2 (equalities)";
      j["t_xi"] = in.t_xi;
      j["t_zeta"] = in.t_zeta;
      const auto p = UnitCircleRational(Exact(in.t_xi));
      const auto q = UnitCircleRational(Exact(in.t_zeta));
      j["std_xi"] = {ToDouble(p.cos_phi), ToDouble(p.sin_phi)};
      j["std_zeta"] = {in.sqrt_kappa * ToDouble(q.cos_phi), in.sqrt_kappa * ToDouble(q.sin_phi)};
      break;
    }
  }
  return j;
}

bool B2Exceeds(const Rational& excess) {
  return excess > Exact(kB2Tol);
}

// One reading's run over n instances of one noise kind.
struct ReadingRun {
  int n = 0;
  int violations = 0;             // (B.2a) fails by more than kB2Tol
  int violations_rho_nonneg = 0;  // of which with ρ ≥ 0
  int equalities = 0;             // E‖d‖² = rhs exactly
  int brace_failures = 0;         // (B.2b) or (B.2c) fails
  int corrected_failures = 0;
  Rational worst_excess{0};  // max E‖d‖² − rhs
  std::optional<B2Instance> worst;
  B2Sides worst_sides;
};

ReadingRun RunB2Reading(B2NoiseKind kind, int n, Rng& rng) {
  ReadingRun run;
  run.n = n;
  bool first = true;
  for (int i = 0; i < n; ++i) {
    const B2Instance in = DrawInstance(kind, rng);
    const B2Sides s = EvaluateB2(in);
    const Rational excess = s.second_moment - s.rhs();  // (B.2a): ≤ 0 claimed
    if (excess == 0) ++run.equalities;
    if (B2Exceeds(excess)) {
      ++run.violations;
      if (in.rho_corr >= 0) ++run.violations_rho_nonneg;
    }
    if (first || excess > run.worst_excess) {
      run.worst_excess = excess;
      run.worst = in;
      run.worst_sides = s;
      first = false;
    }
    if (s.mean_sq > s.brace || s.chi > 1) ++run.brace_failures;  // (B.2b), (B.2c)
    // Corrected: E‖d‖² ≤ ‖g + βb‖² + χ⁺σ² and χ⁺ ≤ (1 − β + β√κ)² ≤ 1.
    const Rational up = 1 - Exact(in.beta_mix) + Exact(in.beta_mix) * Exact(in.sqrt_kappa);
    if (s.second_moment > s.rhs_corrected() || s.chi_plus > up * up || up * up > 1)
      ++run.corrected_failures;
  }
  return run;
}

ReadingReport B2ReadingReport(const std::string& name, const ReadingRun& run) {
  ReadingReport r;
  r.name = name;
  r.verdict =
      run.violations > 0 && B2Exceeds(run.worst_excess) ? Verdict::kRefuted : Verdict::kHolds;
  if (r.verdict == Verdict::kRefuted) {
    r.counterexample = Witness{
        B2InstanceJson(*run.worst, run.worst_sides), ToDouble(run.worst_sides.second_moment),
        ToDouble(run.worst_sides.rhs()), "<=",
        fmt::format("lhs = E|d|^2 = |g + beta b|^2 + tr Cov(d), tr Cov(d) = (1-beta)^2 E|xi|^2 + "
                    "beta^2 E|zeta|^2 + 2 beta (1-beta) E<xi,zeta> = {:.17g} (exact); rhs = |g + "
                    "beta b|^2 + chi sigma2 with chi = {:.17g}, chi sigma2 = {:.17g}",
                    ToDouble(run.worst_sides.trace_cov), ToDouble(run.worst_sides.chi),
                    ToDouble(run.worst_sides.chi * run.worst_sides.sigma2))};
  }
  r.evidence = fmt::format(
      "{} exact instances: (B.2a) fails in {} ({} with rho >= 0), equality in {}; max E|d|^2 - "
      "rhs = {:.6g} sigma^2",
      run.n, run.violations, run.violations_rho_nonneg, run.equalities,
      ToDouble(run.worst_excess / run.worst_sides.sigma2));
  return r;
}

ClaimReport AuditB2(const AuditContext& ctx) {
  Rng rng(ctx.seed + claim_seed::kB2);
  const int n = ctx.Cases(6000, 60000);

  ClaimReport report;
  report.id = "B.2";
  report.title = "Lemma B.2: second moment of the fused direction";
  report.statement =
      "With (A1)-(A2), E[|d_t|^2 | theta_t] <= |(1-beta) g_t + beta (g_t + b_t)|^2 (<= 2|g_t|^2 + "
      "2 beta^2 B_t^2) + chi_t(beta, kappa, rho_t) sigma^2, chi_t := (1-beta)^2 + beta^2 kappa + "
      "2 beta (1-beta) rho_t sqrt(kappa) <= 1, where b_t := E[g_bar_t | theta_t] - g_t and |b_t| "
      "<= B_t.";
  report.tests = {"properties/b2_second_moment_prop.cc", "tests/theory/claim_b2_test.cc"};

  const ReadingRun re = RunB2Reading(B2NoiseKind::kEqualities, n, rng);
  const ReadingRun rv = RunB2Reading(B2NoiseKind::kVectorBounds, n, rng);
  const ReadingRun rc = RunB2Reading(B2NoiseKind::kCoordinatewiseAnisotropic, n, rng);
  ReadingReport r_e = B2ReadingReport(
      "RE: (A2) with equalities, coordinatewise (std zeta_j = sqrt(kappa) std xi_j, Corr_j = "
      "rho, sigma^2 = E|xi|^2)",
      re);
  ReadingReport r_v = B2ReadingReport(
      "RV: (A2) as written, bounds (E|xi|^2 <= sigma^2, E|zeta|^2 <= kappa sigma^2), vector "
      "correlation E<xi,zeta> = rho sqrt(E|xi|^2 E|zeta|^2)",
      rv);
  ReadingReport r_c = B2ReadingReport(
      "RC: (A2) with equalities E|xi|^2 = sigma^2, E|zeta|^2 = kappa sigma^2, correlation "
      "coordinatewise Corr(xi_j, zeta_j) = rho, anisotropic, d = 2",
      rc);

  const int brace_failures = re.brace_failures + rv.brace_failures + rc.brace_failures;
  const int corrected_failures =
      re.corrected_failures + rv.corrected_failures + rc.corrected_failures;
  ReadingReport corrected;
  corrected.name =
      "corrected: chi_t -> chi_t+ = (1-beta)^2 + beta^2 kappa + 2 beta (1-beta) max(rho_t,0) "
      "sqrt(kappa) (all three noise families)";
  corrected.verdict = corrected_failures == 0 ? Verdict::kHolds : Verdict::kRefuted;
  corrected.evidence = fmt::format(
      "{} exact instances (RE, RV, RC): E|d|^2 <= |g + beta b|^2 + chi+ sigma^2 and chi+ <= "
      "(1-beta+beta sqrt(kappa))^2 <= 1 fail in {}",
      3 * n, corrected_failures);

  // The braces (B.2b) and χ ≤ 1 are statements about numbers, common to every reading.
  const bool braces_hold = brace_failures == 0;
  std::vector<Verdict> as_written = {r_e.verdict, r_v.verdict, r_c.verdict};
  if (!braces_hold) as_written.push_back(Verdict::kRefuted);
  report.verdict = app_b::CombineReadings(as_written, corrected_failures == 0);
  if (r_v.counterexample)
    report.counterexample = r_v.counterexample;
  else if (r_c.counterexample)
    report.counterexample = r_c.counterexample;
  else
    report.counterexample = r_e.counterexample;
  if (report.verdict != Verdict::kHolds) {
    report.corrected_statement =
        "With (A1)-(A2), E[|d_t|^2 | theta_t] = |g_t + beta b_t|^2 + tr Cov(d_t) <= |g_t + beta "
        "b_t|^2 + chi_t+ sigma^2 <= 2|g_t|^2 + 2 beta^2 B_t^2 + chi_t+ sigma^2, with chi_t+ := "
        "(1-beta)^2 + beta^2 kappa + 2 beta (1-beta) max(rho_t, 0) sqrt(kappa) <= (1-beta+beta "
        "sqrt(kappa))^2 <= 1 (chi_t+ = chi_t when rho_t >= 0). The paper's chi_t is valid for "
        "rho_t < 0 only when E|xi|^2 = sigma^2, E|zeta|^2 = kappa sigma^2 and E<xi,zeta> = rho_t "
        "sqrt(kappa) sigma^2 (e.g. coordinatewise ratio kappa and correlation rho_t), and then "
        "with equality.";
  }
  report.readings = {r_e, r_v, r_c, corrected};
  report.evidence = fmt::format(
      "exact rational evaluation, {} instances per reading: RE {} (equality in {}/{}); RV {} "
      "({} violations, all rho < 0: {}, max excess {:.4g} sigma^2); RC {} ({} violations); "
      "braces fail {}; corrected chi+ fails {}/{}",
      n, ToString(r_e.verdict), re.equalities, n, ToString(r_v.verdict), rv.violations,
      rv.violations_rho_nonneg == 0 ? "yes" : "no", ToDouble(rv.worst_excess),
      ToString(r_c.verdict), rc.violations, brace_failures, corrected_failures, 3 * n);
  return report;
}

MNEMO_REGISTER_CLAIM("B.2", AuditB2);

}  // namespace
}  // namespace mnemo::theory
