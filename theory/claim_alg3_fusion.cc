// Claim alg3-fusion — §4.2 after eq. 15: "In practice, the Wasserstein term is approximated by
// entropic optimal transport computed on samples" (eq. 16), and Alg. 3 lines 16–32 compute the
// fused policy π_t^fuse used in the ratio: that is, π^fuse approximates the alignment
//   π_t^align ∈ argmin_π W_2²(π, π_t^hist) + ρ KL(π ‖ π_θt)                                (eq. 15)
// (for a finite action space W_2² is OT with the cost C of line 22).
//
// Alg. 3: P* = Sinkhorn(p_t or 1/n, p_hist or 1/n, C, ε) (line 24), then
//   Gaussian (lines 27–28): μ̃ = mean(P*ᵀA), σ̃ = std(P*ᵀA), A the samples of π_t;
//   categorical (line 30):  p̃ = normalise(P*ᵀ p_t).
// Neither uses ρ, and P* couples π_t with π_hist — it evaluates the transport between the two
// inputs, not the minimisation over π of eq. 15.
//
// Readings (proofs_notes/alg3-fusion.md):
//   G1 line 27 as written, Ã = P*ᵀA: mean(Ã) = mean(A)/n exactly (each row carries mass 1/n), so
//      μ̃ leaves the interval [m_h, m_a] that holds π^align's mean for every ρ;
//   G2 the barycentric map, Ã = n P*ᵀA (target samples mapped back onto the source): mean(Ã) =
//      mean(A) — π^fuse ≈ π_t, no move toward π^hist (the ρ → ∞ end of eq. 15);
//   G3 the source pushed onto the target, Ã = n P* B: mean(Ã) = mean(B) — π^fuse ≈ π^hist
//      (the ρ → 0 end), the anchor ignored;
//   C1 line 30 as written vs the exact categorical eq. 15 (theory/categorical_prox.h): p̃ is off
//      the path {p^align(ρ) : ρ > 0}, at every ε tried down to 0.01;
//   X  the corrected categorical alignment (clip formula, KKT) is the minimiser (NLopt oracle).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"
#include "reference/categorical_fusion.h"
#include "reference/gaussian_barycenter.h"
#include "reference/gaussian_prox.h"
#include "reference/gaussian_sample_fusion.h"
#include "reference/sinkhorn.h"
#include "theory/categorical_prox.h"
#include "theory/claim.h"
#include "theory/claim_sampling.h"
#include "theory/claim_seed.h"

namespace mnemo::theory {
namespace {

nlohmann::json MatrixJson(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    rows.push_back(claim_sampling::VectorJson(m.row(i).transpose()));
  return rows;
}

Eigen::VectorXd Dirichlet(Rng& rng, int n) {
  Eigen::VectorXd p(n);
  for (int i = 0; i < n; ++i) p(i) = -std::log1p(-rng.Uniform01());  // Exp(1)
  return p / p.sum();
}

// ---------------------------------------------------------------------------------------------
// Gaussian readings G1–G3.

struct GaussianCase {
  DiagGaussian current, hist;  // π_t, π_hist (the barycentre of line 18)
  double rho;
  double epsilon_ot;
  Eigen::MatrixXd source, target;  // A ~ π_t, B ~ π_hist (line 19)
};

GaussianCase DrawGaussianCase(Rng& rng, int d, int n) {
  GaussianCase g;
  g.current = {Eigen::VectorXd(d), Eigen::VectorXd(d)};
  for (int j = 0; j < d; ++j) {
    // Means away from 0 so that the as-written shrinkage toward 0 is visible against [m_h, m_a].
    g.current.mean(j) = (rng.Uniform01() < 0.5 ? -1.0 : 1.0) * (3.0 + 5.0 * rng.Uniform01());
    g.current.std(j) = claim_sampling::PowerOfTenUniform(rng, -0.5, 0.5);
  }
  // π_hist: the barycentre (line 18) of three retrieved Gaussians near π_t, weights w_i.
  std::vector<DiagGaussian> retrieved;
  for (int i = 0; i < 3; ++i) {
    DiagGaussian r{Eigen::VectorXd(d), Eigen::VectorXd(d)};
    for (int j = 0; j < d; ++j) {
      r.mean(j) = g.current.mean(j) + 3.0 * rng.Normal();
      r.std(j) = claim_sampling::PowerOfTenUniform(rng, -0.5, 0.5);
    }
    retrieved.push_back(r);
  }
  g.hist = GaussianBarycenter(retrieved, Dirichlet(rng, 3));
  g.rho = g.current.std(0) * g.current.std(0) * claim_sampling::PowerOfTenUniform(rng, -1, 1);
  g.source = SampleDiagGaussian(g.current.mean, g.current.std, n, rng);  // {a_p} ~ π_t
  g.target = SampleDiagGaussian(g.hist.mean, g.hist.std, n, rng);        // {b_q} ~ π_hist
  double mean_cost = 0.0;  // mean of C_pq = ‖a_p − b_q‖², to set ε on the scale of the costs
  for (int p = 0; p < n; ++p)
    for (int q = 0; q < n; ++q) mean_cost += (g.source.row(p) - g.target.row(q)).squaredNorm();
  mean_cost /= double(n) * n;
  g.epsilon_ot = 0.05 * mean_cost;
  return g;
}

struct GaussianReadingTally {
  ReadingReport report;
  double worst_margin = -std::numeric_limits<double>::infinity();  // max (lhs − band)
  std::vector<double> fractions;  // the fused mean's fraction of the way from π_t toward π_hist

  double MedianFraction() const {
    std::vector<double> f = fractions;
    std::nth_element(f.begin(), f.begin() + f.size() / 2, f.end());
    return f[f.size() / 2];
  }
};

ClaimReport AuditAlg3Fusion(const AuditContext& ctx) {
  ClaimReport report;
  report.id = "alg3-fusion";
  report.title = "Alg. 3 lines 16–32: the Sinkhorn fusion computes the alignment of eq. 15";
  report.statement =
      "\"In practice, the Wasserstein term [of eq. 15] is approximated by entropic optimal "
      "transport computed on samples\": Alg. 3 computes P* by Sinkhorn (line 24) and fuses — "
      "Gaussian: transport the source samples A via P*ᵀ, μ̃ = mean(P*ᵀA), σ̃ = std(P*ᵀA) (lines "
      "27–28); categorical: p̃ = P*ᵀp_t normalised (line 30) — and uses π^fuse in the ratio "
      "(line 32) as π_t^align ∈ argmin_π W_2²(π, π_t^hist) + ρ KL(π ‖ π_θt) (eq. 15).";
  report.tests = {"properties/alg3_fusion_gaussian_prop.cc",
                  "properties/alg3_fusion_categorical_crosscheck_prop.cc",
                  "tests/theory/claim_alg3_fusion_test.cc"};

  // ---- Gaussian: G1, G2, G3 on the same samples and plan.
  Rng grng(ctx.seed + claim_seed::kAlg3Fusion + 1);
  const int n_gauss = ctx.Cases(12, 60);
  const int n_samples = ctx.Cases(96, 256);
  GaussianReadingTally g1, g2, g3;
  g1.report.name = "G1 line 27 as written: Ã = P*ᵀA (uniform 1/n marginals)";
  g2.report.name = "G2 barycentric map onto the source: Ã = n P*ᵀA";
  g3.report.name = "G3 source pushed onto the target: Ã = n P* B";
  double worst_shrink = 0.0;  // max |n μ̃/mean(A) − 1| under G1
  double worst_identity = 0.0;  // |mean(P*ᵀA) − mean(A)/n| and |mean(nP*ᵀA) − mean(A)|, relative
  bool all_converged = true;
  for (int k = 0; k < n_gauss; ++k) {
    const int d = k % 2 == 0 ? 1 : 2;
    const GaussianCase c = DrawGaussianCase(grng, d, n_samples);
    const double nd = n_samples;
    GaussianSampleFusionOptions opt;
    opt.sinkhorn.epsilon = c.epsilon_ot;
    opt.sinkhorn.tol = 1e-9;
    opt.sinkhorn.max_iter = 200000;
    opt.transport = SampleTransport::kAsWritten;
    const GaussianSampleFusionResult as_written = GaussianSampleFuse(c.source, c.target, opt);
    all_converged = all_converged && as_written.sinkhorn.converged;
    // G2 from the same plan: Ã = n P*ᵀA. The reference's kBarycentricProjection (which runs
    // Sinkhorn again) is checked against it on the first instance.
    GaussianSampleFusionResult bary;
    bary.transported = nd * (as_written.sinkhorn.plan.transpose() * c.source);
    bary.fused.mean = bary.transported.colwise().mean().transpose();
    bary.fused.std = ((bary.transported.rowwise() - bary.fused.mean.transpose())
                          .array()
                          .square()
                          .colwise()
                          .mean())
                         .sqrt()
                         .transpose();
    if (k == 0) {
      opt.transport = SampleTransport::kBarycentricProjection;
      const GaussianSampleFusionResult ref = GaussianSampleFuse(c.source, c.target, opt);
      MNEMO_CHECK((ref.fused.mean - bary.fused.mean).lpNorm<Eigen::Infinity>() <=
                      1e-12 * (1.0 + bary.fused.mean.lpNorm<Eigen::Infinity>()) &&
                  (ref.fused.std - bary.fused.std).lpNorm<Eigen::Infinity>() <=
                      1e-12 * (1.0 + bary.fused.std.lpNorm<Eigen::Infinity>()))
          << "kBarycentricProjection differs from n P*ᵀA on the same samples";
    }
    // G3: row p of n P* B, the conditional mean of the targets coupled with a_p.
    const Eigen::MatrixXd pushed = nd * (as_written.sinkhorn.plan * c.target);
    const Eigen::VectorXd pushed_mean = pushed.colwise().mean().transpose();

    // π^align(ρ) of eq. 15 (forward, closed form).
    const DiagGaussian align = GaussianProx(c.hist, c.current, c.rho, ProxKL::kForward).minimiser;
    const Eigen::VectorXd mean_a = c.source.colwise().mean().transpose();
    const Eigen::VectorXd mean_b = c.target.colwise().mean().transpose();
    for (int j = 0; j < d; ++j) {
      const double scale = std::max(std::abs(mean_a(j)), 1.0);
      worst_shrink =
          std::max(worst_shrink, std::abs(nd * as_written.fused.mean(j) / mean_a(j) - 1.0));
      worst_identity = std::max({worst_identity,
                                 std::abs(as_written.fused.mean(j) - mean_a(j) / nd) * nd / scale,
                                 std::abs(bary.fused.mean(j) - mean_a(j)) / scale});
    }
    // Sampling allowance of any n-sample estimate of a mean: 6 standard errors of the wider input.
    const double band =
        6.0 * std::max(c.current.std.maxCoeff(), c.hist.std.maxCoeff()) / std::sqrt(nd);

    const auto record = [&](GaussianReadingTally& t, const Eigen::VectorXd& fused_mean,
                            const Eigen::VectorXd& fused_std, bool any_rho) {
      for (int j = 0; j < d; ++j) {
        const double m_a = c.current.mean(j), m_h = c.hist.mean(j);
        double lhs;     // distance of μ̃_j from π^align's mean
        if (any_rho) {  // … for every ρ > 0: the interval between m_h and m_a
          lhs = std::max(
              {0.0, std::min(m_a, m_h) - fused_mean(j), fused_mean(j) - std::max(m_a, m_h)});
        } else {  // … at the instance's ρ
          lhs = std::abs(fused_mean(j) - align.mean(j));
        }
        t.fractions.push_back((fused_mean(j) - m_a) / (m_h - m_a));
        const double margin = lhs - band;
        if (margin > t.worst_margin) {
          t.worst_margin = margin;
          if (margin > 0.0) {
            t.report.verdict = Verdict::kRefuted;
            Witness w;
            w.values = {{"pi_t_mean", claim_sampling::VectorJson(c.current.mean)},
                        {"pi_t_std", claim_sampling::VectorJson(c.current.std)},
                        {"pi_hist_mean", claim_sampling::VectorJson(c.hist.mean)},
                        {"pi_hist_std", claim_sampling::VectorJson(c.hist.std)},
                        {"rho", c.rho},
                        {"epsilon_ot", c.epsilon_ot},
                        {"n", n_samples},
                        {"coordinate", j},
                        {"fused_mean", claim_sampling::VectorJson(fused_mean)},
                        {"fused_std", claim_sampling::VectorJson(fused_std)},
                        {"align_mean", claim_sampling::VectorJson(align.mean)},
                        {"align_std", claim_sampling::VectorJson(align.std)},
                        {"mean_A", claim_sampling::VectorJson(mean_a)},
                        {"mean_B", claim_sampling::VectorJson(mean_b)},
                        {"A", MatrixJson(c.source)},
                        {"B", MatrixJson(c.target)},
                        {"sinkhorn_tol", opt.sinkhorn.tol},
                        {"sinkhorn_max_iter", opt.sinkhorn.max_iter}};
            w.lhs = lhs;
            w.rhs = band;
            w.relation = "<=";
            w.note = any_rho
                         ? "distance of the fused mean from [min(m_h, m_a), max(m_h, m_a)], which "
                           "holds pi_align's mean for every rho > 0, <= 6 sd/sqrt(n)"
                         : "|fused mean - pi_align(rho) mean| <= 6 sd/sqrt(n) (sampling allowance)";
            t.report.counterexample = w;
          }
        }
      }
    };
    record(g1, as_written.fused.mean, as_written.fused.std, /*any_rho=*/true);
    record(g2, bary.fused.mean, bary.fused.std, /*any_rho=*/false);
    Eigen::VectorXd pushed_std(d);
    for (int j = 0; j < d; ++j)
      pushed_std(j) = std::sqrt((pushed.col(j).array() - pushed_mean(j)).square().mean());
    record(g3, pushed_mean, pushed_std, /*any_rho=*/false);
  }
  g1.report.evidence = fmt::format(
      "{} instances (n = {}, ε = 0.05·mean C, Sinkhorn converged: {}): μ̃ = mean(P*ᵀA) = "
      "mean(A)/n (max |n μ̃/mean(A) − 1| = {:.2g}); worst distance of μ̃ from [m_h, m_a] (which "
      "holds π^align's mean for every ρ) minus 6sd/√n = {:.3g}",
      n_gauss, n_samples, all_converged ? "yes" : "NO", worst_shrink, g1.worst_margin);
  g2.report.evidence = fmt::format(
      "{} instances: mean(nP*ᵀA) = mean(A) (max relative error of both identities {:.2g}); worst "
      "|μ̃ − m*(ρ)| − 6sd/√n = {:.3g}; median fraction "
      "toward π_hist {:.3f} (≈ 0: π^fuse ≈ π_t, the ρ → ∞ end)",
      n_gauss, worst_identity, g2.worst_margin, g2.MedianFraction());
  g3.report.evidence = fmt::format(
      "{} instances: mean(nP*B) = mean(B); worst |μ̃ − m*(ρ)| − 6sd/√n = {:.3g}; median fraction "
      "toward π_hist {:.3f} (≈ 1: π^fuse ≈ π_hist, the ρ → 0 end)",
      n_gauss, g3.worst_margin, g3.MedianFraction());

  // ---- Categorical: C1 (line 30 as written) and X (the corrected alignment).
  Rng crng(ctx.seed + claim_seed::kAlg3Fusion + 2);
  const int n_cat_cases = ctx.Cases(30, 600);
  const std::vector<double> epsilons = {0.1, 0.03, 0.01};
  // Sinkhorn's stopping rule, the index tolerance of the path test and the violation threshold.
  constexpr double kCatSinkhornTol = 1e-13;
  constexpr int kCatSinkhornMaxIter = 1000000;
  constexpr double kCatIndexTol = 1e-7;
  constexpr double kCatPathTol = 1e-6;
  ReadingReport c1{"C1 line 30 as written: p̃ = normalise(P*ᵀp_t), JS cost of line 22",
                   Verdict::kHolds, "", std::nullopt};
  ReadingReport x{"X corrected: exact categorical eq. 15, p_i = clip(q_i, Z a r_i, Z r_i/a)",
                  Verdict::kHolds, "", std::nullopt};
  double c1_min_violation = std::numeric_limits<double>::infinity();  // at the smallest ε
  double c1_best_violation = 0.0, c1_mean_l1 = 0.0;
  double x_worst_gap = -std::numeric_limits<double>::infinity();
  bool cat_converged = true;
  for (int k = 0; k < n_cat_cases; ++k) {
    const int n_cat = 3 + static_cast<int>(crng.Uniform01() * 4.0);  // 3..6 actions
    // r = p_t (floored away from 0), q = p_hist = Σ_i w_i p_i over 3 retrieved items (line 21).
    Eigen::VectorXd r =
        0.9 * Dirichlet(crng, n_cat) + 0.1 * Eigen::VectorXd::Constant(n_cat, 1.0 / n_cat);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(n_cat);
    const Eigen::VectorXd w = Dirichlet(crng, 3);
    for (int i = 0; i < 3; ++i) q += w(i) * Dirichlet(crng, n_cat);
    const double rho = claim_sampling::PowerOfTenUniform(crng, -1, 1);
    const CategoricalProxResult exact = CategoricalProx(q, r, rho);

    std::vector<double> violations;
    Eigen::VectorXd fused_smallest;
    for (const double eps : epsilons) {
      SinkhornOptions so;
      so.epsilon = eps;
      so.tol = kCatSinkhornTol;
      so.max_iter = kCatSinkhornMaxIter;
      const CategoricalFusionResult fused = CategoricalFuse(r, q, so);  // line 30
      cat_converged = cat_converged && fused.sinkhorn.converged;
      violations.push_back(CategoricalProxPathViolation(fused.fused, q, r, kCatIndexTol).violation);
      fused_smallest = fused.fused;
    }
    const double v = violations.back();
    c1_min_violation = std::min(c1_min_violation, v);
    c1_mean_l1 += (fused_smallest - exact.p).lpNorm<1>() / n_cat_cases;
    if (v > kCatPathTol && v > c1_best_violation) {
      c1_best_violation = v;
      c1.verdict = Verdict::kRefuted;
      Witness wit;
      wit.values = {{"p_t", claim_sampling::VectorJson(r)},
                    {"p_hist", claim_sampling::VectorJson(q)},
                    {"epsilons", epsilons},
                    {"path_violation_per_epsilon", violations},
                    {"fused_at_smallest_epsilon", claim_sampling::VectorJson(fused_smallest)},
                    {"rho", rho},
                    {"align_at_rho", claim_sampling::VectorJson(exact.p)},
                    {"l1_fused_vs_align_at_rho", (fused_smallest - exact.p).lpNorm<1>()},
                    {"sinkhorn_tol", kCatSinkhornTol},
                    {"sinkhorn_max_iter", kCatSinkhornMaxIter},
                    {"index_tol", kCatIndexTol},
                    {"path_tolerance", kCatPathTol}};
      wit.lhs = v;
      wit.rhs = 0.0;
      wit.relation = "=";
      wit.note =
          "path violation of p~ (0 iff p~ = argmin OT_C(p, p_hist) + rho KL(p||p_t) for some rho "
          "> 0: p~_i/p_t,i constant on {p~ > p_hist} and on {p~ < p_hist}); tolerance 1e-6";
      c1.counterexample = wit;
    }
    // X: the clip formula against NLopt (a few cases: SBPLX is slow).
    if (k < ctx.Cases(8, 200)) {
      const Eigen::VectorXd oracle =
          NloptCategoricalProx(q, r, rho, std::numbers::ln2, 4, 1000u + k);
      const double f_oracle = CategoricalProxObjective(oracle, q, r, rho);
      const double tol = 1e-12 * std::max(f_oracle, 1e-300) + 1e-15;
      const double gap = (exact.objective - f_oracle) / tol;
      x_worst_gap = std::max(x_worst_gap, gap);
      if (gap > 1.0 && !x.counterexample) {
        x.verdict = Verdict::kRefuted;
        Witness wit;
        wit.values = {{"p_t", claim_sampling::VectorJson(r)},
                      {"p_hist", claim_sampling::VectorJson(q)},
                      {"rho", rho},
                      {"kkt", claim_sampling::VectorJson(exact.p)},
                      {"oracle", claim_sampling::VectorJson(oracle)}};
        wit.lhs = exact.objective;
        wit.rhs = f_oracle + tol;
        wit.note = "objective at the clip formula <= best NLopt value + tol";
        x.counterexample = wit;
      }
    }
  }
  c1.evidence = fmt::format(
      "{} instances (3–6 actions), ε ∈ {{0.1, 0.03, 0.01}} (Sinkhorn converged: {}): path "
      "violation of p̃ at ε = 0.01 ≥ {:.3g}, largest {:.3g} (0 on the path of eq. 15; tol 1e-6); "
      "mean ‖p̃ − p^align(ρ)‖₁ = {:.3g}; line 30 does not use ρ",
      n_cat_cases, cat_converged ? "yes" : "NO", c1_min_violation, c1_best_violation, c1_mean_l1);
  x.evidence = fmt::format(
      "{} instances: worst (f_clip − f_NLopt)/tol = {:.3g} (≤ 1: the clip formula is the "
      "minimiser)",
      ctx.Cases(8, 200), x_worst_gap);

  report.readings = {g1.report, g2.report, g3.report, c1, x};
  int refuted = 0;
  for (int i = 0; i < 4; ++i)
    if (report.readings[i].verdict == Verdict::kRefuted) ++refuted;
  if (refuted == 4) {
    report.verdict = Verdict::kRefuted;
  } else if (refuted > 0) {
    report.verdict = Verdict::kHoldsWithCorrection;
  } else {
    report.verdict = Verdict::kHolds;
  }
  if (refuted > 0) {
    for (int i = 0; i < 4; ++i)
      if (report.readings[i].counterexample && report.readings[i].verdict == Verdict::kRefuted) {
        report.counterexample = report.readings[i].counterexample;
        break;
      }
    report.corrected_statement =
        "Compute π_t^align of eq. 15 directly; no sampling or Sinkhorn is needed. Diagonal "
        "Gaussians (π_hist the barycentre of line 18): per coordinate m* = (2σ_t² m_h + ρ μ_t)/"
        "(2σ_t² + ρ), σ* = (σ_h + √(σ_h² + (2 + ρ/σ_t²)ρ))/(2 + ρ/σ_t²). Categorical with "
        "line 22's cost (OT_C = log 2 · TV): p_i = clip(p_hist,i, Z a p_t,i, Z p_t,i/a), a = "
        "2^{−1/(2ρ)}, Z > 0 such that Σ p_i = 1. A Sinkhorn plan between π_t and π_hist only "
        "evaluates their transport; the fusions of lines 27–28 (mean shrunk by n; or ≈ π_t, or ≈ "
        "π_hist under the barycentric readings) and line 30 do not depend on ρ and are not "
        "eq. 15's minimiser.";
  }
  report.evidence = fmt::format(
      "G1 {} (mean(P*ᵀA) = mean(A)/n, outside [m_h, m_a] by up to {:.3g} beyond 6sd/√n), G2 {} "
      "(≈ π_t: median fraction toward π_hist {:.2f}), G3 {} (≈ π_hist: {:.2f}), C1 {} (off eq. "
      "15's path by "
      "≥ {:.3g} in {} cases at ε = 0.01), X {} (clip formula = NLopt minimiser)",
      ToString(g1.report.verdict), g1.worst_margin, ToString(g2.report.verdict),
      g2.MedianFraction(), ToString(g3.report.verdict), g3.MedianFraction(), ToString(c1.verdict),
      c1_min_violation, n_cat_cases, ToString(x.verdict));
  return report;
}

}  // namespace

MNEMO_REGISTER_CLAIM("alg3-fusion", AuditAlg3Fusion);

}  // namespace mnemo::theory
