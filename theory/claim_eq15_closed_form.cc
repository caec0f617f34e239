// Claim eq15-closed-form — the Conclusion: Mnemo-π "performs distributional alignment in
// Wasserstein space, combining state-conditioned retrieval with KL-regularized barycentric
// interpolation, yielding closed-form updates for diagonal Gaussians", for the alignment
//   π_t^align ∈ argmin_{π ∈ P(A)} W_2²(π, π_t^hist) + ρ KL(π ‖ π_θt)                  (eq. 15)
// and App. C's memory operator
//   M_π ∈ argmin_{π' ∈ G(A)} W_2²(π', ν_t) + λ KL(π_t ‖ π')                          (App. C)
// with π^hist the barycentre of Alg. 3 line 18 (a diagonal Gaussian) or the mixture of eq. 14.
//
// Readings, each audited separately (proofs_notes/eq15-closed-form.md):
//   A  eq. 15 (forward KL) over diagonal Gaussians: closed form per coordinate,
//        m* = (2 s_a² m_h + ρ m_a)/(2 s_a² + ρ),  s* the positive root of
//        (2 + ρ/s_a²) s² − 2 s_h s − ρ = 0 (reference/gaussian_prox.h) — vs NLopt multi-start;
//   B  eq. 15 over all of P(R^d): the Gaussian of A is the minimiser — no transport-map
//        perturbation T* + δh lowers the objective;
//   C  App. C (reverse KL): the profiled stationarity condition is a degree-8 polynomial; for a
//        rational instance its Galois group is S_8 (Dedekind), so the minimiser is not an
//        expression in radicals — no closed form; the reference uses a bracketed root find;
//   D  eq. 15 with the mixture π^hist of eq. 14: the minimiser over P(R) is not Gaussian;
//   E  the barycentre of Alg. 3 line 18 (μ = Σ w μ_i, σ = Σ w σ_i): closed form — vs NLopt.
#include <fmt/format.h>

#include <algorithm>
#include <boost/math/special_functions/erf.hpp>
#include <boost/math/tools/roots.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlopt.hpp>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/rng.h"
#include "reference/gaussian_barycenter.h"
#include "reference/gaussian_prox.h"
#include "reference/gaussian_w2.h"
#include "theory/claim.h"
#include "theory/claim_sampling.h"
#include "theory/claim_seed.h"
#include "theory/poly_mod_p.h"
#include "theory/prox_oracle.h"

namespace mnemo::theory {
namespace {

const char* kTestFiles[] = {
    "properties/eq15_closed_form_forward_crosscheck_prop.cc",
    "properties/eq15_closed_form_all_distributions_prop.cc",
    "properties/eq15_closed_form_reverse_crosscheck_prop.cc",
    "tests/theory/claim_eq15_closed_form_test.cc",
};

nlohmann::json CoordinateJson(const ProxCoordinate& c) {
  return {{"m_h", c.m_h}, {"s_h", c.s_h}, {"m_a", c.m_a}, {"s_a", c.s_a}, {"rho", c.rho}};
}

// ---------------------------------------------------------------------------------------------
// Reading A: forward KL over diagonal Gaussians, closed form vs NLopt.

// One instance of eq. 15 near the edges of its domain: stds over 8 decades, ρ over 16 (absolute
// or relative to s_a²), equal means / nearly equal stds (minimum value ≈ 0) a fifth of the time.
struct ProxInstance {
  DiagGaussian hist, anchor;
  double rho;
};

ProxInstance DrawExtremeInstance(Rng& rng, int d) {
  ProxInstance in{
      {Eigen::VectorXd(d), Eigen::VectorXd(d)}, {Eigen::VectorXd(d), Eigen::VectorXd(d)}, 0.0};
  const double s_ref = claim_sampling::PowerOfTenUniform(rng, -4, 4);
  in.rho = rng.Uniform01() < 0.5 ? claim_sampling::PowerOfTenUniform(rng, -8, 8)
                                 : s_ref * s_ref * claim_sampling::PowerOfTenUniform(rng, -8, 8);
  for (int j = 0; j < d; ++j) {
    const double s_a = j == 0 ? s_ref : claim_sampling::PowerOfTenUniform(rng, -4, 4);
    const double s_h = rng.Uniform01() < 0.2 ? s_a * (1.0 + 1e-6 * (2.0 * rng.Uniform01() - 1.0))
                                             : claim_sampling::PowerOfTenUniform(rng, -4, 4);
    const double scale = std::max(s_a, s_h) * claim_sampling::PowerOfTenUniform(rng, -2, 2);
    const double m_a = scale * rng.Normal();
    const double m_h = rng.Uniform01() < 0.2 ? m_a : m_a + scale * rng.Normal();
    in.anchor.mean(j) = m_a;
    in.anchor.std(j) = s_a;
    in.hist.mean(j) = m_h;
    in.hist.std(j) = s_h;
  }
  return in;
}

ReadingReport ForwardOverGaussians(const AuditContext& ctx) {
  Rng rng(ctx.seed + claim_seed::kEq15ClosedForm + 1);
  const int n_instances = ctx.Cases(600, 20000);
  ReadingReport rep{"A: eq. 15 (forward KL(π‖π_θt)) over diagonal Gaussians, closed form",
                    Verdict::kHolds, "", std::nullopt};
  double worst_ratio = -std::numeric_limits<double>::infinity();  // (f_closed − f_oracle)/tol
  double worst_stationarity = 0.0;  // relative residual of the quadratic in s* and of ∂f/∂m
  double worst_disagreement = 0.0;  // max relative |Δm|, |Δs| vs the oracle (information)
  double witness_ratio = -std::numeric_limits<double>::infinity();
  int coordinates = 0;
  for (int k = 0; k < n_instances; ++k) {
    const int d = 1 + static_cast<int>(rng.Uniform01() * 3.0);
    const ProxInstance in = DrawExtremeInstance(rng, d);
    const GaussianProxResult closed = GaussianProx(in.hist, in.anchor, in.rho, ProxKL::kForward);
    for (int j = 0; j < d; ++j, ++coordinates) {
      const ProxCoordinate c{in.hist.mean(j), in.hist.std(j), in.anchor.mean(j), in.anchor.std(j),
                             in.rho};
      const double m = closed.minimiser.mean(j), s = closed.minimiser.std(j);
      const long double f_closed = ProxCoordinateObjective(c, m, s, ProxKL::kForward);
      const ProxOracleResult oracle = NloptProxCoordinate(c, ProxKL::kForward, 4);
      // Rounding of (m*, s*) costs ½ eᵀHe with e ~ ulps and H ≤ diag(2 + ρ/s_a², 2 + ρ/s_a² +
      // ρ/s²); f itself is a sum of non-negative terms (relative error ~ ulps).
      const double eps = std::numeric_limits<double>::epsilon();
      const double size = std::abs(c.m_h) + std::abs(c.m_a) + c.s_h + c.s_a;
      const double curvature = 2.0 + c.rho / (c.s_a * c.s_a) + c.rho / (s * s);
      const double tol = 1e-12 * static_cast<double>(oracle.objective) +
                         64.0 * eps * eps * size * size * curvature;
      const double ratio = static_cast<double>(f_closed - oracle.objective) / tol;
      // Stationarity: (2 + ρ/s_a²) s² − 2 s_h s − ρ = 0 and 2(m − m_h) + ρ(m − m_a)/s_a² = 0.
      const long double ls = s, k2 = 2.0L + static_cast<long double>(c.rho) / (c.s_a * c.s_a);
      const long double quad = k2 * ls * ls - 2.0L * c.s_h * ls - c.rho;
      const long double quad_scale = k2 * ls * ls + 2.0L * c.s_h * ls + c.rho;
      const long double dm = 2.0L * (m - static_cast<long double>(c.m_h)) +
                             c.rho * (m - static_cast<long double>(c.m_a)) / (c.s_a * c.s_a);
      const long double dm_scale =
          2.0L * (std::fabs(static_cast<long double>(m)) + std::fabs(c.m_h)) +
          c.rho * (std::fabs(static_cast<long double>(m)) + std::fabs(c.m_a)) / (c.s_a * c.s_a);
      const double stationarity = static_cast<double>(
          std::max(std::fabs(quad) / quad_scale, dm_scale > 0 ? std::fabs(dm) / dm_scale : 0.0L));
      worst_stationarity = std::max(worst_stationarity, stationarity);
      worst_disagreement =
          std::max({worst_disagreement, std::abs(oracle.s - s) / s,
                    std::abs(oracle.m - m) / std::max(std::abs(m), std::max(c.s_h, c.s_a))});
      const bool violated = ratio > 1.0 || stationarity > 1e-12;
      if (ratio > worst_ratio) worst_ratio = ratio;
      if (violated && ratio > witness_ratio) {
        witness_ratio = ratio;
        rep.verdict = Verdict::kRefuted;
        Witness w;
        w.values = CoordinateJson(c);
        w.values["closed_form"] = {{"m", m}, {"s", s}};
        w.values["oracle"] = {{"m", oracle.m}, {"s", oracle.s}};
        w.values["ratio"] = ratio;
        w.values["stationarity"] = stationarity;
        w.lhs = static_cast<double>(f_closed);
        w.rhs = static_cast<double>(oracle.objective) + tol;
        w.relation = "<=";
        w.note = "f(closed form) <= f(best NLopt point) + tol, f = W2^2 + rho KL(pi||anchor)";
        rep.counterexample = w;
      }
    }
  }
  rep.evidence = fmt::format(
      "{} coordinates (σ ∈ [1e-4, 1e4], ρ ∈ [1e-8, 1e8] abs. or ×s_a²) vs NLopt LBFGS+BOBYQA "
      "multi-start: worst (f_closed − f_oracle)/tol = {:.3g}, worst stationarity residual {:.2g}, "
      "worst |Δ(m, s)| vs oracle {:.2g}",
      coordinates, worst_ratio, worst_stationarity, worst_disagreement);
  return rep;
}

// ---------------------------------------------------------------------------------------------
// Reading B: the Gaussian of A minimises eq. 15 over all of P(R^d).

ReadingReport ForwardOverAllDistributions(const AuditContext& ctx) {
  Rng rng(ctx.seed + claim_seed::kEq15ClosedForm + 2);
  const int n_cases = ctx.Cases(400, 10000);
  ReadingReport rep{"B: eq. 15 over all of P(A) (not only Gaussians): the minimiser is Gaussian",
                    Verdict::kHolds, "", std::nullopt};
  double worst = std::numeric_limits<double>::infinity();  // min of change/scale
  double worst_first = 0.0;                                // max |first variation| / scale
  for (int k = 0; k < n_cases; ++k) {
    const int d = rng.Uniform01() < 0.5 ? 1 : 2;
    DiagGaussian hist{Eigen::VectorXd(d), Eigen::VectorXd(d)}, anchor = hist;
    for (int j = 0; j < d; ++j) {
      anchor.std(j) = claim_sampling::PowerOfTenUniform(rng, -1, 1);
      hist.std(j) = claim_sampling::PowerOfTenUniform(rng, -1, 1);
      anchor.mean(j) = 2.0 * rng.Normal();
      hist.mean(j) = 2.0 * rng.Normal();
    }
    const double rho =
        anchor.std(0) * anchor.std(0) * claim_sampling::PowerOfTenUniform(rng, -3, 3);
    const DiagGaussian optimum = GaussianProx(hist, anchor, rho, ProxKL::kForward).minimiser;
    MapPerturbation h;
    h.components.resize(d);
    for (int j = 0; j < d; ++j)
      for (int t = 0; t < 3; ++t) {
        SineTerm term;
        term.amplitude = optimum.std(j) * rng.Normal();
        term.frequency = Eigen::VectorXd(d);
        for (int l = 0; l < d; ++l) term.frequency(l) = 4.0 * rng.Uniform01() - 2.0;  // ω ∈ [−2, 2]
        term.phase = 2.0 * std::numbers::pi * rng.Uniform01();
        h.components[j].push_back(term);
      }
    // δ up to 0.95 of the largest step for which T* + δh is still a diffeomorphism.
    const double lipschitz = MapPerturbationLipschitzBound(h, hist, optimum);
    const double delta = claim_sampling::PowerOfTenUniform(rng, -4, std::log10(0.95)) / lipschitz;
    const MapObjectiveChange change =
        TransportMapObjectiveChange(hist, anchor, rho, optimum, h, delta, 40);
    const double tol = 1e-11 * change.scale;
    worst = std::min(worst, change.change / change.scale);
    worst_first = std::max(worst_first, std::abs(change.first_variation) / change.scale);
    if (change.change < -tol && !rep.counterexample) {
      rep.verdict = Verdict::kRefuted;
      Witness w;
      w.values = {{"hist_mean", std::vector<double>(hist.mean.data(), hist.mean.data() + d)},
                  {"hist_std", std::vector<double>(hist.std.data(), hist.std.data() + d)},
                  {"anchor_mean", std::vector<double>(anchor.mean.data(), anchor.mean.data() + d)},
                  {"anchor_std", std::vector<double>(anchor.std.data(), anchor.std.data() + d)},
                  {"rho", rho},
                  {"delta", delta}};
      nlohmann::json comps = nlohmann::json::array();
      for (const auto& terms : h.components) {
        nlohmann::json list = nlohmann::json::array();
        for (const SineTerm& t : terms)
          list.push_back(
              {{"amplitude", t.amplitude},
               {"frequency", std::vector<double>(t.frequency.data(), t.frequency.data() + d)},
               {"phase", t.phase}});
        comps.push_back(list);
      }
      w.values["perturbation"] = comps;
      w.lhs = change.change;
      w.rhs = -tol;
      w.relation = ">=";
      w.note = "F(T* + delta h) - F(T*) >= 0 (40-point Gauss-Hermite per axis)";
      rep.counterexample = w;
    }
  }
  rep.evidence = fmt::format(
      "{} smooth non-separable perturbations T* + δh (d ∈ {{1, 2}}, δ up to 0.95 of the "
      "diffeomorphism bound) of the optimal map to the closed-form Gaussian: min ΔF/scale = "
      "{:.3g} (≥ 0 required), max |first variation|/scale = {:.2g}",
      n_cases, worst, worst_first);
  return rep;
}

// ---------------------------------------------------------------------------------------------
// Reading C: App. C's reverse KL — no closed form in radicals.

ReadingReport ReverseAppendixC(const AuditContext& ctx) {
  ReadingReport rep{"C: App. C's M_π (reverse KL(π_t‖π')) over diagonal Gaussians", Verdict::kHolds,
                    "", std::nullopt};
  // The rational instance (m_h, s_h, m_a, s_a, λ) = (1, 1, 0, 1, 1): δ = 1.
  const std::int64_t delta = 1, s_h = 1, s_a = 1, rho = 1;
  const IntPoly poly = ReverseStationarityPolynomial<std::int64_t>(delta, s_h, s_a, rho);
  const GaloisSymmetricEvidence galois = ProveGaloisGroupSymmetric(poly, 20000);
  // The reference's (global) reverse minimiser must be a root of that polynomial.
  const DiagGaussian hist{Eigen::VectorXd::Constant(1, 1.0), Eigen::VectorXd::Constant(1, 1.0)};
  const DiagGaussian anchor{Eigen::VectorXd::Constant(1, 0.0), Eigen::VectorXd::Constant(1, 1.0)};
  const GaussianProxResult rev = GaussianProx(hist, anchor, 1.0, ProxKL::kReverse);
  const long double s_star = rev.minimiser.std(0);
  long double value = 0.0L, scale = 0.0L, power = 1.0L;
  for (std::int64_t coefficient : poly) {  // P(s*) and Σ |c_k| s*^k
    value += coefficient * power;
    scale += std::fabs(static_cast<long double>(coefficient)) * power;
    power *= s_star;
  }
  const double residual = static_cast<double>(std::fabs(value) / scale);

  // The root find is global on random instances (NLopt multi-start oracle), information only.
  Rng rng(ctx.seed + claim_seed::kEq15ClosedForm + 3);
  const int n_cross = ctx.Cases(200, 5000);
  double worst_gap = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < n_cross; ++k) {
    const ProxCoordinate c{2.0 * rng.Normal(), claim_sampling::PowerOfTenUniform(rng, -2, 1),
                           2.0 * rng.Normal(), claim_sampling::PowerOfTenUniform(rng, -2, 1),
                           claim_sampling::PowerOfTenUniform(rng, -2, 2)};
    const DiagGaussian h1{Eigen::VectorXd::Constant(1, c.m_h), Eigen::VectorXd::Constant(1, c.s_h)};
    const DiagGaussian a1{Eigen::VectorXd::Constant(1, c.m_a), Eigen::VectorXd::Constant(1, c.s_a)};
    const GaussianProxResult r = GaussianProx(h1, a1, c.rho, ProxKL::kReverse);
    const long double f_ref =
        ProxCoordinateObjective(c, r.minimiser.mean(0), r.minimiser.std(0), ProxKL::kReverse);
    const ProxOracleResult o = NloptProxCoordinate(c, ProxKL::kReverse, 12);
    worst_gap = std::max(worst_gap, static_cast<double>((f_ref - o.objective) / o.objective));
  }

  if (galois.proved) {
    rep.verdict = Verdict::kRefuted;
    Witness w;
    w.values = {{"m_h", 1}, {"s_h", 1}, {"m_a", 0}, {"s_a", 1}, {"lambda", 1}};
    w.values["polynomial_ascending"] = poly;
    w.values["polynomial"] = "s^3 (2s^2 + lambda)^2 g'(s), coefficients ascending in s";
    w.values["dedekind_patterns"] = {{"irreducible_mod", galois.irreducible_prime},
                                     {"seven_one_mod", galois.long_cycle_prime},
                                     {"transposition_mod", galois.transposition_prime},
                                     {"transposition_pattern", galois.transposition_pattern}};
    w.values["reference_minimiser"] = {{"m", rev.minimiser.mean(0)}, {"s", rev.minimiser.std(0)}};
    w.values["relative_residual_P_at_s_star"] = residual;
    w.lhs = galois.degree;
    w.rhs = 4;
    w.relation = "<=";
    w.note =
        "s* is a root of an irreducible degree-8 polynomial with Galois group S_8; a root is an "
        "expression in radicals only if its group is solvable, and S_n is solvable iff n <= 4";
    rep.counterexample = w;
  }
  rep.evidence = fmt::format(
      "profiled stationarity P(s) = s³(2s²+λ)² g'(s) has degree 8; at (m_h,s_h,m_a,s_a,λ) = "
      "(1,1,0,1,1) Dedekind patterns {} ⇒ Gal = S_8 {}; reference root find's s* = {:.17g} "
      "(|P(s*)|/Σ|c_k s*^k| = {:.2g}); root find vs NLopt on {} random instances: worst "
      "(f_ref − f_oracle)/f_oracle = {:.2g}; δ = 0 reduces to the quartic 2s⁴ − 2s_h s³ + λs² − "
      "λs_a² (radicals)",
      galois.Describe(), galois.proved ? "(not solvable: no radical formula)" : "NOT proved",
      static_cast<double>(s_star), residual, n_cross, worst_gap);
  return rep;
}

// ---------------------------------------------------------------------------------------------
// Reading D: eq. 14's mixture history. If π* = N(m, s²) minimised eq. 15 over P(R), its
// Euler–Lagrange equation 2(x − T(x)) + ρ ∂_x log(π*/π_θt)(x) = 0, T the monotone map from π*
// to π^hist, would make T affine (the log-density ratio of two Gaussians has an affine
// derivative), so π^hist = T#π* would be Gaussian. T(x) = Q(Φ((x − m)/s)) with Q the mixture's
// quantile: a non-zero second difference of z ↦ Q(Φ(z)) rules out every Gaussian π*.

double StandardNormalCdf(double x) {
  return 0.5 * boost::math::erfc(-x / std::numbers::sqrt2);
}

double MixtureQuantile(const GaussianMixture& mix, double u) {
  namespace bt = boost::math::tools;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const DiagGaussian& g : mix.components) {
    lo = std::min(lo, g.mean(0) - 40.0 * g.std(0));
    hi = std::max(hi, g.mean(0) + 40.0 * g.std(0));
  }
  const auto cdf_minus_u = [&](double y) {
    double f = 0.0;
    for (std::size_t i = 0; i < mix.components.size(); ++i)
      f += mix.weights(i) *
           StandardNormalCdf((y - mix.components[i].mean(0)) / mix.components[i].std(0));
    return f - u;
  };
  std::uintmax_t it = 200;
  const auto [a, b] = bt::toms748_solve(cdf_minus_u, lo, hi, bt::eps_tolerance<double>(52), it);
  return 0.5 * (a + b);
}

ReadingReport MixtureHistory(const AuditContext& ctx) {
  Rng rng(ctx.seed + claim_seed::kEq15ClosedForm + 4);
  const int n_cases = ctx.Cases(40, 1000);
  ReadingReport rep{"D: eq. 15 with π^hist the mixture of eq. 14 (not the barycentre)",
                    Verdict::kHolds, "", std::nullopt};
  double best_ratio = 0.0;
  for (int k = 0; k < n_cases; ++k) {
    const int n_comp = rng.Uniform01() < 0.5 ? 2 : 3;
    GaussianMixture mix;
    mix.weights = Eigen::VectorXd(n_comp);
    for (int i = 0; i < n_comp; ++i) {
      mix.components.push_back(
          {Eigen::VectorXd::Constant(1, 2.0 * rng.Normal()),
           Eigen::VectorXd::Constant(1, claim_sampling::PowerOfTenUniform(rng, -0.5, 0.5))});
      mix.weights(i) = -std::log1p(-rng.Uniform01());  // Dirichlet(1, …, 1)
    }
    mix.weights /= mix.weights.sum();
    std::vector<double> q;  // Q(Φ(z)), z = −2, …, 2
    for (int z = -2; z <= 2; ++z) q.push_back(MixtureQuantile(mix, StandardNormalCdf(z)));
    for (int c = 1; c <= 3; ++c) {
      const double second = q[c + 1] - 2.0 * q[c] + q[c - 1];  // Δ² (Q∘Φ) at z = c − 2, step 1
      const double tol =
          1e-9 * (std::abs(q[c + 1]) + 2.0 * std::abs(q[c]) + std::abs(q[c - 1])) + 1e-12;
      const double ratio = std::abs(second) / tol;
      if (ratio > 1.0 && ratio > best_ratio) {
        best_ratio = ratio;
        rep.verdict = Verdict::kRefuted;
        Witness w;
        nlohmann::json comps = nlohmann::json::array();
        for (int i = 0; i < n_comp; ++i)
          comps.push_back({{"weight", mix.weights(i)},
                           {"mean", mix.components[i].mean(0)},
                           {"std", mix.components[i].std(0)}});
        w.values = {{"mixture", comps},
                    {"z", c - 2},
                    {"Q(Phi(z-1))", q[c - 1]},
                    {"Q(Phi(z))", q[c]},
                    {"Q(Phi(z+1))", q[c + 1]}};
        w.lhs = second;
        w.rhs = 0.0;
        w.relation = "=";
        w.note =
            "a Gaussian minimiser over P(R) needs the monotone map T = Q o Phi((x-m)/s) to be "
            "affine (Euler-Lagrange), i.e. a zero second difference of Q o Phi";
        rep.counterexample = w;
      }
    }
  }
  rep.evidence = fmt::format(
      "{} random 2–3 component mixtures: the Euler–Lagrange equation of eq. 15 over P(R) forces "
      "a Gaussian minimiser to be an affine image of π^hist; largest |Δ²(Q∘Φ)|/tol = {:.3g} "
      "(> 1 ⇒ no Gaussian minimiser, no closed form)",
      n_cases, best_ratio);
  return rep;
}

// ---------------------------------------------------------------------------------------------
// Reading E: the barycentre of Alg. 3 line 18 is the closed-form minimiser of Σ w_i W_2²(π, π_i).

struct BarycentreData {
  const std::vector<DiagGaussian>* components;
  const Eigen::VectorXd* weights;
  double best = std::numeric_limits<double>::infinity();
};

double BarycentreObjective(const std::vector<double>& x,
                           std::vector<double>& /*grad*/,
                           void* data) {
  auto& d = *static_cast<BarycentreData*>(data);
  const Eigen::Index dim = d.components->front().dim();
  DiagGaussian pi{Eigen::VectorXd(dim), Eigen::VectorXd(dim)};
  for (Eigen::Index j = 0; j < dim; ++j) {
    pi.mean(j) = x[2 * j];
    pi.std(j) = std::exp(x[2 * j + 1]);
  }
  double f = 0.0;  // Σ_i w_i W_2²(π, π_i), reference closed-form W_2
  for (std::size_t i = 0; i < d.components->size(); ++i)
    f += (*d.weights)(i)*GaussianW2Squared(pi, (*d.components)[i]);
  d.best = std::min(d.best, f);
  return f;
}

ReadingReport BarycentreClosedForm(const AuditContext& ctx) {
  Rng rng(ctx.seed + claim_seed::kEq15ClosedForm + 5);
  const int n_cases = ctx.Cases(40, 1000);
  ReadingReport rep{"E: the history barycentre of Alg. 3 line 18 (μ = Σwμ_i, σ = Σwσ_i)",
                    Verdict::kHolds, "", std::nullopt};
  double worst = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < n_cases; ++k) {
    const int dim = 1 + static_cast<int>(rng.Uniform01() * 2.0);
    const int n_comp = 2 + static_cast<int>(rng.Uniform01() * 4.0);
    std::vector<DiagGaussian> comps;
    Eigen::VectorXd w(n_comp);
    for (int i = 0; i < n_comp; ++i) {
      DiagGaussian g{Eigen::VectorXd(dim), Eigen::VectorXd(dim)};
      for (int j = 0; j < dim; ++j) {
        g.mean(j) = 3.0 * rng.Normal();
        g.std(j) = claim_sampling::PowerOfTenUniform(rng, -2, 2);
      }
      comps.push_back(g);
      w(i) = -std::log1p(-rng.Uniform01());
    }
    w /= w.sum();
    const DiagGaussian bary = GaussianBarycenter(comps, w);
    BarycentreData data{&comps, &w};
    std::vector<double> x(2 * dim), unused;
    for (int j = 0; j < dim; ++j) {
      x[2 * j] = bary.mean(j);
      x[2 * j + 1] = std::log(bary.std(j));
    }
    const double f_closed = BarycentreObjective(x, unused, &data);
    for (int start = 0; start < 3; ++start) {
      std::vector<double> x0(2 * dim);
      for (int j = 0; j < dim; ++j) {
        x0[2 * j] = comps[start % n_comp].mean(j);
        x0[2 * j + 1] = std::log(comps[start % n_comp].std(j));
      }
      nlopt::opt opt(nlopt::LN_BOBYQA, 2 * dim);
      opt.set_min_objective(BarycentreObjective, &data);
      opt.set_xtol_rel(1e-14);
      opt.set_maxeval(20000);
      double f = 0.0;
      try {
        opt.optimize(x0, f);
      } catch (const std::exception&) {
      }
    }
    const double tol = 1e-12 * std::max(data.best, 1e-300);
    const double gap = (f_closed - data.best) / tol;
    worst = std::max(worst, gap);
    if (gap > 1.0 && !rep.counterexample) {
      rep.verdict = Verdict::kRefuted;
      Witness wit;
      wit.values = {{"instance", k}};
      wit.lhs = f_closed;
      wit.rhs = data.best + tol;
      wit.note = "sum_i w_i W2^2(barycentre, pi_i) <= best NLopt value + tol";
      rep.counterexample = wit;
    }
  }
  rep.evidence = fmt::format(
      "{} random sets of 2–5 diagonal Gaussians: worst (f_closed − f_NLopt)/tol = {:.3g}", n_cases,
      worst);
  return rep;
}

ClaimReport AuditEq15ClosedForm(const AuditContext& ctx) {
  ClaimReport report;
  report.id = "eq15-closed-form";
  report.title =
      "Conclusion / §4.2 eq. 15, App. C: closed-form alignment updates for diagonal Gaussians";
  report.statement =
      "Mnemo-π \"performs distributional alignment in Wasserstein space, combining "
      "state-conditioned retrieval with KL-regularized barycentric interpolation, yielding "
      "closed-form updates for diagonal Gaussians\" (Conclusion), for π_t^align ∈ argmin_{π ∈ "
      "P(A)} W_2²(π, π_t^hist) + ρ KL(π ‖ π_θt) (eq. 15) and App. C's M_π ∈ argmin_{π' ∈ G(A)} "
      "W_2²(π', ν_t) + λ KL(π_t ‖ π').";
  for (const char* t : kTestFiles) report.tests.push_back(t);
  report.readings = {ForwardOverGaussians(ctx), ForwardOverAllDistributions(ctx),
                     ReverseAppendixC(ctx), MixtureHistory(ctx), BarycentreClosedForm(ctx)};
  const auto& r = report.readings;
  const bool forward_ok = r[0].verdict == Verdict::kHolds && r[1].verdict == Verdict::kHolds &&
                          r[4].verdict == Verdict::kHolds;
  const bool others_fail = r[2].verdict != Verdict::kHolds || r[3].verdict != Verdict::kHolds;
  if (!forward_ok) {
    report.verdict = Verdict::kRefuted;
    for (const auto& reading : r)
      if (reading.verdict != Verdict::kHolds && reading.counterexample) {
        report.counterexample = reading.counterexample;
        break;
      }
  } else if (others_fail) {
    report.verdict = Verdict::kHoldsWithCorrection;
    report.counterexample =
        r[2].verdict != Verdict::kHolds ? r[2].counterexample : r[3].counterexample;
    report.corrected_statement =
        "With π_t^hist the barycentre N(Σ w_i μ_i, diag(Σ w_i σ_i)²) (Alg. 3 line 18), eq. 15 "
        "(forward KL(π ‖ π_θt)) has the closed-form minimiser over all of P(A), per coordinate "
        "m* = (2σ_a² m_h + ρ m_a)/(2σ_a² + ρ), σ* = (σ_h + √(σ_h² + (2 + ρ/σ_a²)ρ))/(2 + ρ/σ_a²). "
        "App. C's M_π (reverse KL(π_t ‖ π')) has no closed form: its minimiser solves the "
        "degree-8 equation s³(2s²+λ)² g'(s) = 0, not solvable by radicals in general (Galois "
        "group S_8 at (1,1,0,1,1)); it needs a 1-D root find (radicals only when m_h = m_a: a "
        "quartic), and its objective is not jointly convex (two local minima can compete). "
        "With the mixture π^hist of eq. 14 the minimiser of eq. 15 is not Gaussian.";
  } else {
    report.verdict = Verdict::kHolds;
  }
  report.evidence = fmt::format(
      "A {} (closed form = NLopt minimiser), B {} (no map perturbation improves it), C {} (S_8: "
      "no radicals), D {} (mixture ⇒ non-Gaussian), E {} (barycentre closed form); details per "
      "reading",
      ToString(r[0].verdict), ToString(r[1].verdict), ToString(r[2].verdict),
      ToString(r[3].verdict), ToString(r[4].verdict));
  return report;
}

}  // namespace

MNEMO_REGISTER_CLAIM("eq15-closed-form", AuditEq15ClosedForm);

}  // namespace mnemo::theory
