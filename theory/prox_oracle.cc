#include "theory/prox_oracle.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <numbers>
#include <stdexcept>

#include "core/errors.h"

namespace mnemo::theory {
namespace {

// h(x) = (x² − 1)/2 − log x ≥ 0 at x = num/den, = u² − u³/3 + u⁴/4 − … with u = x − 1 (series
// near 1, where the direct form cancels). u = (num − den)/den is formed from the difference, which
// is exact for nearby doubles: x − 1 would lose the digits of u that h ≈ u² needs.
long double RelativeEntropyShape(long double num, long double den) {
  const long double x = num / den;
  const long double u = (num - den) / den;
  if (std::fabs(u) < 0.1L) {
    long double sum = u * u, power = u * u;
    for (int k = 3; k <= 40; ++k) {
      power *= -u;  // (−u)^k sign folded in: term (−1)^k u^k / k
      sum += power / k;
    }
    return sum;
  }
  return 0.5L * (x * x - 1.0L) - std::log(x);
}

// The optimiser works in x = (u, t) with m = m_0 + L u and s = e^t: m_0 = (m_h + m_a)/2 and
// L = |m_h − m_a| + s_h + s_a put u on the scale of the problem (with m ~ 1e6, raw m and log s
// differ by twelve orders of magnitude and LBFGS stalls).
struct OracleData {
  ProxCoordinate c;
  ProxKL direction;
  ProxOracleResult best;
  double m0 = 0.0, length = 1.0;
  long double offset = 0.0L;  // f at the start of a run: NLopt sees f − offset, whose doubles
                              // resolve changes far below ulp(f) when f ~ 1e10
};

// f and its gradient in x = (u, t); ∂f/∂u = L ∂f/∂m, ∂f/∂t = s ∂f/∂s.
double OracleObjective(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  OracleData& d = *static_cast<OracleData*>(data);
  const ProxCoordinate& c = d.c;
  const double m = d.m0 + d.length * x[0], s = std::exp(x[1]);
  if (!grad.empty()) {
    double df_dm, df_ds;
    if (d.direction == ProxKL::kForward) {  // ∂/∂(m, s) of ρ[h(s/s_a) + (m − m_a)²/(2 s_a²)]
      df_dm = 2.0 * (m - c.m_h) + c.rho * (m - c.m_a) / (c.s_a * c.s_a);
      df_ds = 2.0 * (s - c.s_h) + c.rho * (s / (c.s_a * c.s_a) - 1.0 / s);
    } else {  // ∂/∂(m, s) of ρ[h(s_a/s) + (m − m_a)²/(2 s²)]
      df_dm = 2.0 * (m - c.m_h) + c.rho * (m - c.m_a) / (s * s);
      df_ds = 2.0 * (s - c.s_h) +
              c.rho * (1.0 / s - (c.s_a * c.s_a + (m - c.m_a) * (m - c.m_a)) / (s * s * s));
    }
    grad[0] = d.length * df_dm;
    grad[1] = s * df_ds;
  }
  ++d.best.evaluations;
  if (!std::isfinite(s) || s <= 0.0) return std::numeric_limits<double>::max();
  const long double f = ProxCoordinateObjective(c, m, s, d.direction);
  if (std::isfinite(static_cast<double>(f)) && f < d.best.objective) {
    d.best.m = m;
    d.best.s = s;
    d.best.objective = f;
  }
  return std::isfinite(static_cast<double>(f)) ? static_cast<double>(f - d.offset)
                                               : std::numeric_limits<double>::max();
}

void RunNlopt(nlopt::algorithm algorithm, std::vector<double> x, OracleData* data, double step) {
  data->offset = ProxCoordinateObjective(data->c, data->m0 + data->length * x[0], std::exp(x[1]),
                                         data->direction);
  if (!std::isfinite(static_cast<double>(data->offset))) data->offset = 0.0L;
  nlopt::opt opt(algorithm, 2);
  opt.set_min_objective(OracleObjective, data);
  opt.set_xtol_rel(1e-15);
  opt.set_ftol_rel(1e-17);
  opt.set_maxeval(3000);
  if (step > 0.0) opt.set_initial_step(step);
  double f = 0.0;
  try {
    opt.optimize(x, f);
  } catch (const nlopt::roundoff_limited&) {
    // Tolerances below rounding: the best point evaluated is kept (libraries.md §4).
  } catch (const std::runtime_error&) {
    // NLOPT_FAILURE after an overflowing line-search step: the best point is kept.
  }
}

}  // namespace

long double ProxCoordinateObjective(const ProxCoordinate& c, double m, double s, ProxKL direction) {
  const long double dm_h = static_cast<long double>(m) - c.m_h;
  const long double ds_h = static_cast<long double>(s) - c.s_h;
  const long double dm_a = static_cast<long double>(m) - c.m_a;
  const long double w2 = dm_h * dm_h + ds_h * ds_h;  // W_2²(π, π^hist), one coordinate
  long double kl;
  if (direction == ProxKL::kForward) {  // KL(π ‖ anchor) = h(s/s_a) + (m − m_a)²/(2 s_a²)
    const long double sa = c.s_a;
    kl = RelativeEntropyShape(s, sa) + dm_a * dm_a / (2.0L * sa * sa);
  } else {  // KL(anchor ‖ π) = h(s_a/s) + (m_a − m)²/(2 s²)
    const long double ss = s;
    kl = RelativeEntropyShape(c.s_a, ss) + dm_a * dm_a / (2.0L * ss * ss);
  }
  return w2 + static_cast<long double>(c.rho) * kl;
}

ProxOracleResult NloptProxCoordinate(const ProxCoordinate& c, ProxKL direction, int starts) {
  OracleData data{c, direction, {}, 0.5 * (c.m_h + c.m_a), std::abs(c.m_h - c.m_a) + c.s_h + c.s_a};
  data.best.objective = std::numeric_limits<long double>::infinity();
  const auto u = [&](double m) { return (m - data.m0) / data.length; };
  std::vector<std::vector<double>> x0 = {{u(c.m_h), std::log(c.s_h)},
                                         {u(c.m_a), std::log(c.s_a)},
                                         {u(c.m_h), std::log(c.s_a)},
                                         {u(c.m_a), std::log(c.s_h)}};
  // Geometric sweep of s at the midpoint mean: s is the variable whose basins matter (reverse).
  const double lo = 0.25 * std::min(c.s_h, c.s_a);
  const double hi = 4.0 * (std::max(c.s_h, c.s_a) + std::abs(c.m_h - c.m_a));
  for (int k = 0; k < starts; ++k) {
    const double frac = (k + 0.5) / starts;
    x0.push_back({0.0, std::log(lo) + frac * std::log(hi / lo)});
  }
  for (const auto& x : x0) RunNlopt(nlopt::LD_LBFGS, x, &data, 0.0);
  // Derivative-free polish from the best point.
  RunNlopt(nlopt::LN_BOBYQA, {u(data.best.m), std::log(data.best.s)}, &data, 1e-4);
  return data.best;
}

void GaussHermiteRule(int n, Eigen::VectorXd* nodes, Eigen::VectorXd* weights) {
  MNEMO_CHECK(n >= 1) << "n = " << n;
  // Jacobi matrix of the probabilists' Hermite polynomials: He_{k+1} = x He_k − k He_{k−1}.
  Eigen::MatrixXd jacobi = Eigen::MatrixXd::Zero(n, n);
  for (int k = 1; k < n; ++k) jacobi(k, k - 1) = jacobi(k - 1, k) = std::sqrt(double(k));
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(jacobi);
  *nodes = eig.eigenvalues();
  *weights = eig.eigenvectors().row(0).transpose().array().square();  // w_k = v_{0k}² (μ_0 = 1)
  *weights /= weights->sum();
}

double MapPerturbationLipschitzBound(const MapPerturbation& h,
                                     const DiagGaussian& hist,
                                     const DiagGaussian& optimum) {
  const Eigen::Index d = hist.dim();
  MNEMO_CHECK(static_cast<Eigen::Index>(h.components.size()) == d) << "one component per axis";
  double frob2 = 0.0;
  for (Eigen::Index j = 0; j < d; ++j) {
    for (Eigen::Index l = 0; l < d; ++l) {
      // |∂h_j/∂y_l| ≤ Σ_k |a_jk| |ω_jk,l| / s_h,l; row j of D^{−1} scales by s_h,j / s*_j.
      double bound = 0.0;
      for (const SineTerm& t : h.components[j])
        bound += std::abs(t.amplitude) * std::abs(t.frequency(l)) / hist.std(l);
      bound *= hist.std(j) / optimum.std(j);
      frob2 += bound * bound;
    }
  }
  return std::sqrt(frob2);
}

MapObjectiveChange TransportMapObjectiveChange(const DiagGaussian& hist,
                                               const DiagGaussian& anchor,
                                               double rho,
                                               const DiagGaussian& optimum,
                                               const MapPerturbation& h,
                                               double delta,
                                               int nodes) {
  const int d = static_cast<int>(hist.dim());
  MNEMO_CHECK(d >= 1 && d <= 3) << "d = " << d;
  MNEMO_CHECK(static_cast<int>(h.components.size()) == d) << "one component per axis";
  Eigen::VectorXd z1, w1;
  GaussHermiteRule(nodes, &z1, &w1);
  int total = 1;
  for (int j = 0; j < d; ++j) total *= nodes;
  MapObjectiveChange out;
  long double change = 0.0L, scale = 0.0L, first = 0.0L;
  Eigen::VectorXd z(d), y(d), t_star(d), hv(d);
  Eigen::MatrixXd dh(d, d);  // M = diag(s_h ⊘ s*) Dh(y), so DT = D (I + δ M)
  for (int idx = 0; idx < total; ++idx) {
    double weight = 1.0;
    for (int j = 0, rest = idx; j < d; ++j, rest /= nodes) {
      z(j) = z1(rest % nodes);
      weight *= w1(rest % nodes);
    }
    y = hist.mean + hist.std.cwiseProduct(z);             // Y = m_h + s_h z ~ π^hist
    t_star = optimum.mean + optimum.std.cwiseProduct(z);  // T*(Y) = m* + s* z
    for (int j = 0; j < d; ++j) {
      hv(j) = 0.0;
      dh.row(j).setZero();
      for (const SineTerm& t : h.components[j]) {
        const double arg = t.frequency.dot(z) + t.phase;
        hv(j) += t.amplitude * std::sin(arg);  // h_j(Y)
        for (int l = 0; l < d; ++l)            // ∂h_j/∂y_l
          dh(j, l) += t.amplitude * std::cos(arg) * t.frequency(l) / hist.std(l);
      }
      dh.row(j) *= hist.std(j) / optimum.std(j);  // row j of D^{−1} Dh
    }
    // log det(I + δM), exactly for d ≤ 2 (no cancellation for small δ).
    double log_det;
    if (d == 1) {
      MNEMO_CHECK(1.0 + delta * dh(0, 0) > 0.0) << "T is not increasing";
      log_det = std::log1p(delta * dh(0, 0));
    } else if (d == 2) {
      const double det_m = dh(0, 0) * dh(1, 1) - dh(0, 1) * dh(1, 0);
      const double arg = delta * dh.trace() + delta * delta * det_m;
      MNEMO_CHECK(1.0 + arg > 0.0) << "DT is singular";
      log_det = std::log1p(arg);
    } else {
      const Eigen::MatrixXd jac = Eigen::MatrixXd::Identity(d, d) + delta * dh;
      const double det = jac.determinant();
      MNEMO_CHECK(det > 0.0) << "DT is singular";
      log_det = std::log(det);
    }
    long double node_change = 0.0L, node_scale = 0.0L, node_first = 0.0L;
    for (int j = 0; j < d; ++j) {
      const long double dt = delta * hv(j);  // T − T* = δ h
      // ‖T − Y‖² − ‖T* − Y‖² = δh (2(T* − Y) + δh)
      const long double transport = dt * (2.0L * (t_star(j) - y(j)) + dt);
      // (T − m_a)² − (T* − m_a)², over 2 s_a²: the change of E[−log anchor(T(Y))]
      const long double s_a2 = anchor.std(j) * anchor.std(j);
      const long double potential = dt * (2.0L * (t_star(j) - anchor.mean(j)) + dt) / (2.0L * s_a2);
      node_change += transport + rho * potential;
      node_scale += std::fabs(transport) + rho * std::fabs(potential);
      node_first +=
          delta * hv(j) * (2.0L * (t_star(j) - y(j)) + rho * (t_star(j) - anchor.mean(j)) / s_a2);
    }
    node_change -= rho * static_cast<long double>(log_det);  // − ρ E log det(I + δM)
    node_scale += rho * std::fabs(static_cast<long double>(log_det));
    node_first -= rho * delta * dh.trace();
    change += weight * node_change;
    scale += weight * node_scale;
    first += weight * node_first;
  }
  out.change = static_cast<double>(change);
  out.scale = static_cast<double>(scale);
  out.first_variation = static_cast<double>(first);
  return out;
}

}  // namespace mnemo::theory
