#include "agents/mnemo/batched_alignment.h"

#include <fmt/format.h>

#include <algorithm>
#include <boost/math/tools/minima.hpp>
#include <boost/math/tools/roots.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <tuple>
#include <utility>

#include "agents/mnemo/float_checks.h"
#include "core/errors.h"
#include "reference/gaussian_kl.h"

namespace mnemo::batched {
namespace {

using Eigen::Index;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kLn2 = std::numbers::ln2;  // C_ij = JS(δ_i, δ_j) = log 2, i ≠ j (Alg. 3 line 22)

template <typename Matrix>
void EnsureSize(Matrix& x, Index rows, Index cols) {
  if (x.rows() != rows || x.cols() != cols) x.resize(rows, cols);
}
void EnsureSize(Eigen::VectorXd& x, Index n) {
  if (x.size() < n) x.resize(n);
}

void ResetDiagnostics(Index batch, AlignmentBatch& out) {
  EnsureSize(out.w2_squared, batch, 1);
  EnsureSize(out.kl_align_theta, batch, 1);
  EnsureSize(out.kl_theta_align, batch, 1);
  out.w2_squared.setZero();
  out.kl_align_theta.setZero();
  out.kl_theta_align.setZero();
  out.memory_off = false;
  out.failures = 0;
  out.first_failure = -1;
  out.sinkhorn_iterations = 0;
  out.max_marginal_error = 0.0;
}

void CountFailure(AlignmentBatch& out, Index b) {
  if (out.failures++ == 0) out.first_failure = static_cast<int>(b);
}

void RequireGaussianTheta(const HistoryBatch& history,
                          const Eigen::Ref<const Eigen::MatrixXf>& mean_theta,
                          const Eigen::Ref<const Eigen::MatrixXf>& std_theta) {
  if (history.kind != PolicyKind::kDiagGaussian)
    ThrowInvalid("history", "is categorical; a Gaussian alignment needs a Gaussian history");
  RequireNonEmpty(mean_theta.cols(), "mean_theta cols");
  RequireSize(std_theta.rows(), mean_theta.rows(), "std_theta rows");
  RequireSize(std_theta.cols(), mean_theta.cols(), "std_theta cols");
  RequireFiniteFloat(mean_theta, "mean_theta");
  RequireFiniteFloat(std_theta, "std_theta");
  for (Index b = 0; b < std_theta.cols(); ++b)
    for (Index j = 0; j < std_theta.rows(); ++j)
      if (!(std_theta(j, b) > 0.0f))
        ThrowInvalid("std_theta", fmt::format("column {} row {}: must be > 0 (got {})", b, j,
                                              FormatNumber(std_theta(j, b))));
  if (!history.empty) {
    RequireSize(history.mean.rows(), mean_theta.rows(), "history rows (mean_theta rows)");
    RequireSize(history.mean.cols(), mean_theta.cols(), "history cols (mean_theta cols)");
  }
}

// p_θ: n × B, every column a float probability vector (distribution_memory.h's tolerance).
void RequireCategoricalTheta(const HistoryBatch& history,
                             const Eigen::Ref<const Eigen::MatrixXf>& probs_theta) {
  if (history.kind != PolicyKind::kCategorical)
    ThrowInvalid("history", "is Gaussian; a categorical alignment needs a categorical history");
  RequireNonEmpty(probs_theta.cols(), "probs_theta cols");
  RequireFiniteFloat(probs_theta, "probs_theta");
  const double tol = ProbabilitySumTolerance(probs_theta.rows());
  for (Index b = 0; b < probs_theta.cols(); ++b) {
    double sum = 0.0;
    for (Index i = 0; i < probs_theta.rows(); ++i) {
      if (probs_theta(i, b) < 0.0f)
        ThrowInvalid("probs_theta", fmt::format("column {} row {}: must be >= 0 (got {})", b, i,
                                                FormatNumber(probs_theta(i, b))));
      sum += probs_theta(i, b);
    }
    if (!(std::abs(sum - 1.0) <= tol))
      ThrowInvalid("probs_theta", fmt::format("column {}: must sum to 1 within {} (got sum {})", b,
                                              FormatNumber(tol), FormatNumber(sum)));
  }
  if (!history.empty) {
    RequireSize(history.probs.rows(), probs_theta.rows(), "history rows (probs_theta rows)");
    RequireSize(history.probs.cols(), probs_theta.cols(), "history cols (probs_theta cols)");
  }
}

// Column b of a float probability matrix, renormalised in double (the reference's precondition
// |Σ − 1| <= 1e-9 on float32 input).
void Renormalised(const Eigen::Ref<const Eigen::MatrixXf>& p, Index b, Eigen::VectorXd& out) {
  const Index n = p.rows();
  double sum = 0.0;
  for (Index i = 0; i < n; ++i) sum += p(i, b);
  for (Index i = 0; i < n; ++i) out(i) = static_cast<double>(p(i, b)) / sum;
}

// π^align = π_θ, copied (empty memory or ρ = ∞).
void CopyTheta(const Eigen::Ref<const Eigen::MatrixXf>& theta, Eigen::MatrixXf& out) {
  EnsureSize(out, theta.rows(), theta.cols());
  out = theta;
}

// ---------------------------------------------------------------------------------------------
// Eq. 15, one coordinate: π = N(m, s²), π^hist = N(m_h, s_h²), π_θ = N(m_a, s_a²), ρ.

struct Coordinate {
  double m_h, s_h, m_a, s_a, rho;
};

// w_h m_h + w_a m_a with w_a = 1/(1 + t), w_h = 1/(1 + 1/t) (t = 0: m_a; t = ∞: m_h).
double ConvexCombination(double m_h, double m_a, double t) {
  return m_h / (1.0 + 1.0 / t) + m_a / (1.0 + t);
}

// Forward (eq. 15), closed form (eq15-closed-form.md A), in the cancellation-free form of
// reference/gaussian_prox.cc: m* = (2 s_a² m_h + ρ m_a)/(2 s_a² + ρ), and with α = s_h/s_a,
// β = ρ/s_a², D = α² + 2β + β², F = [1 + (α + 1)/(√D + 1 + β)]/(2 + β),
// s* = s_a + (s_h − s_a) F = s_h + (s_a − s_h)(1 − F) (the smaller weight is used).
std::pair<double, double> ForwardCoordinate(const Coordinate& c) {
  const double q = c.s_a / std::sqrt(c.rho);                      // q = s_a/√ρ
  const double m = ConvexCombination(c.m_h, c.m_a, 2.0 * q * q);  // m*, t = 2 s_a²/ρ
  using Wide = long double;
  const Wide alpha = Wide(c.s_h) / c.s_a;                                                  // α
  const Wide beta = Wide(c.rho) / (Wide(c.s_a) * c.s_a);                                   // β
  const Wide sqrt_d = std::hypot(alpha, std::sqrt(beta) * std::sqrt(2.0L + beta));         // √D
  const Wide f_weight = (1.0L + (alpha + 1.0L) / (sqrt_d + 1.0L + beta)) / (2.0L + beta);  // F
  double s;
  if (f_weight <= 0.5L) {
    s = static_cast<double>(c.s_a + (Wide(c.s_h) - c.s_a) * f_weight);  // s_a + (s_h − s_a) F
  } else {
    const Wide g_weight = beta *
                          ((1.0L + beta) * (2.0L + beta) / (sqrt_d + alpha) + alpha + 2.0L + beta) /
                          ((sqrt_d + 1.0L + beta) * (2.0L + beta));     // 1 − F
    s = static_cast<double>(c.s_h + (Wide(c.s_a) - c.s_h) * g_weight);  // s_h + (s_a − s_h)(1 − F)
  }
  return {m, s};
}

// Reverse (App. C's M_π): profile g(s) = f(m*(s), s), m*(s) = (2s² m_h + ρ m_a)/(2s² + ρ).
double ReverseProfileMean(const Coordinate& c, double s) {
  const double v = s / std::sqrt(c.rho);  // v = s/√ρ
  return ConvexCombination(c.m_h, c.m_a, 2.0 * v * v);
}

// g'(s) = 2(s − s_h) + ρ/s − ρ s_a²/s³ − 4ρδ² s/(2s² + ρ)², δ = m_h − m_a, in long double, rounded
// keeping its sign (as the reference).
double ReverseProfileSlope(const Coordinate& c, double s) {
  using Wide = long double;
  const Wide x = s;
  const Wide delta = Wide(c.m_h) - c.m_a;                           // δ
  const Wide ratio = c.s_a / x;                                     // s_a/s
  const Wide shrink = delta / (2.0L * x * x + c.rho);               // δ/(2s² + ρ)
  const Wide value = 2.0L * (x - c.s_h)                             // ∂W_2²/∂s
                     + c.rho * (1.0L - ratio) * (1.0L + ratio) / x  // ρ (1/s − s_a²/s³)
                     - 4.0L * c.rho * x * shrink * shrink;  // ρ ∂/∂s (m* − m_a)²/(2s²)
  const double rounded = static_cast<double>(value);
  if (rounded == 0.0 && value != 0.0)
    return value > 0 ? std::numeric_limits<double>::denorm_min()
                     : -std::numeric_limits<double>::denorm_min();
  return rounded;
}

// g(s) as the comparison key of candidate roots, in long double:
// (m − m_h)² + (s − s_h)² + ρ [φ(s_a/s) + ½ ((m_a − m)/s)²], φ(r) = (r² − 1)/2 − log r.
long double ReverseObjectiveKey(const Coordinate& c, double m, double s) {
  using Wide = long double;
  const Wide dm = Wide(m) - c.m_h, ds = Wide(s) - c.s_h;
  const Wide z = (Wide(c.m_a) - m) / s;
  const double u = (c.s_a - s) / s;  // r − 1
  Wide phi;
  if (std::abs(u) < 0.5) {
    phi = internal::GaussianKLCoordinate(0.0, c.s_a, 0.0, s);  // φ(r), accurate near r = 1
  } else {
    const Wide r = Wide(c.s_a) / s;
    phi = 0.5L * (r * r - 1.0L) - std::log(r);
  }
  return dm * dm + ds * ds + Wide(c.rho) * (phi + 0.5L * z * z);
}

double GridPoint(double s_lo, double s_hi, double t) {
  const double ratio = s_hi / s_lo;
  if (std::isfinite(ratio)) return s_lo * std::pow(ratio, t);
  const double log_lo = std::log2(s_lo);
  return std::exp2(log_lo + (std::log2(s_hi) - log_lo) * t);
}

// Bisection of g' on [a, b] (g'(a) < 0 <= g'(b)) down to adjacent doubles.
template <typename Slope>
bool Bisect(const Slope& slope, double& a, double& b) {
  for (int step = 0; step < 4096; ++step) {
    const double mid = a + 0.5 * (b - a);
    if (mid <= a || mid >= b) return true;
    const double value = slope(mid);
    if (std::isnan(value)) return false;
    (value < 0.0 ? a : b) = mid;
  }
  return false;
}

// The reverse coordinate by reference/gaussian_prox.cc's search (see gaussian_prox.h): brackets
// [s_lo, s_hi] holding every local minimum of g, a geometric grid of 100 points per decade (>= 64)
// with its − → + sign changes of g', a Brent search at every one-signed grid-local extremum of g'
// for a hidden pair of sign changes, TOMS 748 then bisection on each bracket, the least g. The grid
// and slopes live in the workspace (no allocation once grown). False if the numbers leave the
// range of doubles (then m, s are untouched).
bool ReverseCoordinate(const Coordinate& c, AlignmentWorkspace& ws, double& m_out, double& s_out) {
  namespace bt = boost::math::tools;
  const double delta = c.m_h - c.m_a;
  if (!std::isfinite(delta)) return false;
  const auto slope = [&c](double s) { return ReverseProfileSlope(c, s); };
  // g' < 0 on (0, s_lo]: s_lo = ½ min(s_a/√2, (ρ s_a²/4)^{1/4}).
  const double s_1 = std::min(c.s_a / std::sqrt(2.0),
                              std::sqrt(c.s_a) * std::sqrt(std::sqrt(c.rho)) / std::sqrt(2.0));
  const double s_lo = 0.5 * s_1;
  // g' > 0 on [s_hi, ∞): s_hi = 2 max(2 s_h, (ρ(s_a² + δ²))^{1/4}).
  const double k_quarter = std::sqrt(std::sqrt(c.rho)) * std::sqrt(std::hypot(c.s_a, delta));
  const double s_hi = 2.0 * std::max(2.0 * c.s_h, k_quarter);
  if (!(s_lo > 0.0) || !std::isfinite(s_hi) || !(s_lo < s_hi)) return false;
  const double slope_lo = slope(s_lo), slope_hi = slope(s_hi);
  if (!(slope_lo < 0.0 && slope_hi > 0.0)) return false;
  const double decades = std::log10(s_hi) - std::log10(s_lo);
  const int n = std::max(64, static_cast<int>(std::ceil(100.0 * decades)));
  EnsureSize(ws.grid, n);
  EnsureSize(ws.slopes, n);
  double* grid = ws.grid.data();
  double* slopes = ws.slopes.data();
  for (int k = 0; k < n; ++k) {
    grid[k] = k == 0 ? s_lo : k == n - 1 ? s_hi : GridPoint(s_lo, s_hi, double(k) / (n - 1));
    slopes[k] = k == 0 ? slope_lo : k == n - 1 ? slope_hi : slope(grid[k]);
    if (std::isnan(slopes[k])) return false;
  }
  const auto tight = [](double a, double b) {
    return std::abs(b - a) <= 4.0 * std::numeric_limits<double>::epsilon() * std::min(a, b);
  };
  double best_m = 0.0, best_s = 0.0;
  long double best_f = std::numeric_limits<long double>::infinity();
  bool failed = false;
  // One bracket [lo, hi] with g'(lo) < 0 <= g'(hi): its root, and the better end as a candidate.
  const auto solve = [&](double lo, double hi) {
    const double f_lo = slope(lo), f_hi = slope(hi);
    if (std::isfinite(f_lo) && std::isfinite(f_hi) && f_lo < 0.0 && f_hi > 0.0) {
      std::uintmax_t iters = 200;
      const auto [a, b] = bt::toms748_solve(slope, lo, hi, f_lo, f_hi, tight, iters);
      if (lo <= a && a <= b && b <= hi && slope(a) < 0.0 && slope(b) >= 0.0) {
        lo = a;
        hi = b;
      }
    }
    if (!Bisect(slope, lo, hi)) {
      failed = true;
      return;
    }
    for (const double s : {lo, hi}) {
      const double m = ReverseProfileMean(c, s);           // m*(s_r)
      const long double f = ReverseObjectiveKey(c, m, s);  // g(s_r)
      if (f < best_f) {
        best_m = m;
        best_s = s;
        best_f = f;
      }
    }
  };
  int brackets = 0;
  for (int k = 0; k + 1 < n && !failed; ++k)  // the sign changes between grid neighbours
    if (slopes[k] < 0.0 && slopes[k + 1] >= 0.0) {
      ++brackets;
      solve(grid[k], grid[k + 1]);
    }
  for (int k = 1; k + 1 < n && !failed; ++k) {  // a pair of sign changes inside one cell
    const bool positive_dip = slopes[k - 1] > 0.0 && slopes[k] > 0.0 && slopes[k + 1] > 0.0 &&
                              slopes[k] < slopes[k - 1] && slopes[k] <= slopes[k + 1];
    const bool negative_bump = slopes[k - 1] < 0.0 && slopes[k] < 0.0 && slopes[k + 1] < 0.0 &&
                               slopes[k] > slopes[k - 1] && slopes[k] >= slopes[k + 1];
    if (!positive_dip && !negative_bump) continue;
    if (!std::isfinite(slopes[k - 1]) || !std::isfinite(slopes[k + 1])) continue;
    const double sign = positive_dip ? 1.0 : -1.0;
    std::uintmax_t iters = 200;
    const auto [s_ext, value] =
        bt::brent_find_minima([&](double s) { return sign * slope(s); }, grid[k - 1], grid[k + 1],
                              std::numeric_limits<double>::digits / 2, iters);
    if (!(value < 0.0) || !(sign * slope(s_ext) < 0.0)) continue;
    ++brackets;
    if (positive_dip)
      solve(s_ext, grid[k + 1]);
    else
      solve(grid[k - 1], s_ext);
  }
  if (failed || brackets == 0 || !(best_f < std::numeric_limits<long double>::infinity()))
    return false;
  if (!(std::isfinite(best_m) && std::isfinite(best_s) && best_s > 0.0)) return false;
  m_out = best_m;
  s_out = best_s;
  return true;
}

// Σ_j KL coordinate terms and W_2² between the double π^align (m, s) of one query and π_θ.
void GaussianDiagnostics(const Eigen::VectorXd& m,
                         const Eigen::VectorXd& s,
                         const Eigen::Ref<const Eigen::MatrixXf>& mean_theta,
                         const Eigen::Ref<const Eigen::MatrixXf>& std_theta,
                         Index b,
                         AlignmentBatch& out) {
  double w2 = 0.0, kl_at = 0.0, kl_ta = 0.0;
  for (Index j = 0; j < mean_theta.rows(); ++j) {
    const double m_a = mean_theta(j, b), s_a = std_theta(j, b);
    w2 += (m(j) - m_a) * (m(j) - m_a) + (s(j) - s_a) * (s(j) - s_a);  // W_2², gaussian_w2.h
    kl_at += internal::GaussianKLCoordinate(m(j), s(j), m_a, s_a);    // KL(π^align ‖ π_θ)
    kl_ta += internal::GaussianKLCoordinate(m_a, s_a, m(j), s(j));    // KL(π_θ ‖ π^align)
  }
  out.w2_squared(b) = static_cast<float>(w2);
  out.kl_align_theta(b) = static_cast<float>(kl_at);
  out.kl_theta_align(b) = static_cast<float>(kl_ta);
}

// Between p_θ = r and π^align = p (double, n entries): OT_C = log 2 (1 − Σ min), KL both ways
// (0 log 0 = 0; +∞ when the second argument has a zero where the first has mass).
void CategoricalDiagnostics(
    const double* p, const double* r, Index n, Index b, AlignmentBatch& out) {
  double overlap = 0.0, kl_pr = 0.0, kl_rp = 0.0;
  for (Index i = 0; i < n; ++i) {
    overlap += std::min(p[i], r[i]);                                            // Σ min(p_i, r_i)
    if (p[i] > 0.0) kl_pr += r[i] > 0.0 ? p[i] * std::log(p[i] / r[i]) : kInf;  // KL(p ‖ r)
    if (r[i] > 0.0) kl_rp += p[i] > 0.0 ? r[i] * std::log(r[i] / p[i]) : kInf;  // KL(r ‖ p)
  }
  out.w2_squared(b) = static_cast<float>(kLn2 * std::max(0.0, 1.0 - overlap));  // OT_C
  out.kl_align_theta(b) = static_cast<float>(std::max(0.0, kl_pr));
  out.kl_theta_align(b) = static_cast<float>(std::max(0.0, kl_rp));
}

// ---------------------------------------------------------------------------------------------
// Sinkhorn (reference/sinkhorn.h), in double, one problem: a (n), b (m), C = ws.cost (n × m). The
// plan of the last complete sweep is left in ws.plan (0 if the first sweep fails).

struct SinkhornOutcome {
  int iterations = 0;
  double marginal_error = 0.0;
  bool converged = false;
};

double MarginalError(const Eigen::MatrixXd& plan,
                     const Eigen::VectorXd& a,
                     const Eigen::VectorXd& b,
                     Index n,
                     Index m) {
  double err = 0.0;
  for (Index i = 0; i < n; ++i) err += std::abs(plan.row(i).head(m).sum() - a(i));  // ‖P1 − a‖₁
  for (Index j = 0; j < m; ++j) err += std::abs(plan.col(j).head(n).sum() - b(j));  // ‖Pᵀ1 − b‖₁
  return err;
}

SinkhornOutcome SinkhornLog(Index n, Index m, const SinkhornOptions& o, AlignmentWorkspace& ws) {
  const double eps = o.epsilon;
  const Eigen::VectorXd& a = ws.a;
  const Eigen::VectorXd& b = ws.b;
  const Eigen::MatrixXd& cost = ws.cost;
  Eigen::MatrixXd& plan = ws.plan;
  plan.topLeftCorner(n, m).setZero();
  SinkhornOutcome out;
  double* f = ws.f.data();
  double* g = ws.g.data();
  double* f_next = ws.f_next.data();
  double* g_next = ws.g_next.data();
  for (Index i = 0; i < n; ++i) f[i] = 0.0;
  for (Index j = 0; j < m; ++j) g[j] = 0.0;  // g = ε log v = 0 (v = 1)
  bool first = true;                         // g active everywhere before the first sweep
  for (int it = 1; it <= o.max_iter; ++it) {
    for (Index i = 0; i < n; ++i) {
      f_next[i] = f[i];
      if (!(a(i) > 0.0)) continue;
      double max_term = -kInf;  // max_j (g_j − C_ij)/ε
      for (Index j = 0; j < m; ++j)
        if (first || b(j) > 0.0) max_term = std::max(max_term, (g[j] - cost(i, j)) / eps);
      double sum = 0.0;
      for (Index j = 0; j < m; ++j)
        if (first || b(j) > 0.0) sum += std::exp((g[j] - cost(i, j)) / eps - max_term);
      f_next[i] = eps * std::log(a(i)) - eps * (max_term + std::log(sum));  // f = ε log a − ε LSE
      if (!std::isfinite(f_next[i])) return out;
    }
    for (Index j = 0; j < m; ++j) {
      if (!(b(j) > 0.0)) {
        g_next[j] = 0.0;
        continue;
      }
      double max_term = -kInf;  // max_i (f_i − C_ij)/ε
      for (Index i = 0; i < n; ++i)
        if (a(i) > 0.0) max_term = std::max(max_term, (f_next[i] - cost(i, j)) / eps);
      double sum = 0.0;
      for (Index i = 0; i < n; ++i)
        if (a(i) > 0.0) sum += std::exp((f_next[i] - cost(i, j)) / eps - max_term);
      g_next[j] = eps * std::log(b(j)) - eps * (max_term + std::log(sum));  // g = ε log b − ε LSE
      if (!std::isfinite(g_next[j])) return out;
    }
    std::swap(ws.f, ws.f_next);
    std::swap(ws.g, ws.g_next);
    f = ws.f.data();
    g = ws.g.data();
    f_next = ws.f_next.data();
    g_next = ws.g_next.data();
    first = false;
    // P_ij = e^{(f_i + g_j − C_ij)/ε} on the active rows and columns; kept only if finite.
    bool finite = true;
    for (Index j = 0; j < m && finite; ++j)
      for (Index i = 0; i < n; ++i) {
        const double v =
            a(i) > 0.0 && b(j) > 0.0 ? std::exp((f[i] + g[j] - cost(i, j)) / eps) : 0.0;
        if (!std::isfinite(v)) {
          finite = false;
          break;
        }
        ws.kernel(i, j) = v;
      }
    if (!finite) return out;
    plan.topLeftCorner(n, m) = ws.kernel.topLeftCorner(n, m);
    out.iterations = it;
    out.marginal_error = MarginalError(plan, a, b, n, m);
    if (out.marginal_error <= o.tol) {
      out.converged = true;
      return out;
    }
  }
  return out;
}

SinkhornOutcome SinkhornPlain(Index n, Index m, const SinkhornOptions& o, AlignmentWorkspace& ws) {
  const double eps = o.epsilon;
  const Eigen::VectorXd& a = ws.a;
  const Eigen::VectorXd& b = ws.b;
  Eigen::MatrixXd& plan = ws.plan;
  Eigen::MatrixXd& kernel = ws.kernel;
  plan.topLeftCorner(n, m).setZero();
  SinkhornOutcome out;
  for (Index j = 0; j < m; ++j)
    for (Index i = 0; i < n; ++i) {
      kernel(i, j) = std::exp(-ws.cost(i, j) / eps);  // K = exp(−C/ε), std::exp entry by entry
      if (!std::isfinite(kernel(i, j))) return out;
    }
  double* u = ws.f_next.data();  // the sweep's u and v, committed into f and g (= u, v) if valid
  double* v = ws.g_next.data();
  for (Index j = 0; j < m; ++j) ws.g(j) = 1.0;  // v = 1 (start)
  for (int it = 1; it <= o.max_iter; ++it) {
    for (Index i = 0; i < n; ++i) {
      if (a(i) == 0.0) {
        u[i] = 0.0;
        continue;
      }
      double kv = 0.0;
      for (Index j = 0; j < m; ++j) kv += kernel(i, j) * ws.g(j);  // (K v)_i
      u[i] = a(i) / kv;                                            // u = a ⊘ K v
      if (!(std::isfinite(u[i]) && u[i] > 0.0)) return out;
    }
    for (Index j = 0; j < m; ++j) {
      if (b(j) == 0.0) {
        v[j] = 0.0;
        continue;
      }
      double ktu = 0.0;
      for (Index i = 0; i < n; ++i) ktu += kernel(i, j) * u[i];  // (Kᵀ u)_j
      v[j] = b(j) / ktu;                                         // v = b ⊘ Kᵀ u
      if (!(std::isfinite(v[j]) && v[j] > 0.0)) return out;
    }
    bool finite = true;
    for (Index j = 0; j < m && finite; ++j)
      for (Index i = 0; i < n; ++i) {
        const double p = u[i] * kernel(i, j) * v[j];  // P = diag(u) K diag(v)
        if (!std::isfinite(p)) {
          finite = false;
          break;
        }
      }
    if (!finite) return out;
    for (Index j = 0; j < m; ++j) {
      ws.g(j) = v[j];
      for (Index i = 0; i < n; ++i) plan(i, j) = u[i] * kernel(i, j) * v[j];
    }
    out.iterations = it;
    out.marginal_error = MarginalError(plan, a, b, n, m);
    if (out.marginal_error <= o.tol) {
      out.converged = true;
      return out;
    }
  }
  return out;
}

void ReserveSinkhorn(Index n, Index m, AlignmentWorkspace& ws) {
  if (ws.cost.rows() < n || ws.cost.cols() < m) {
    ws.cost.resize(n, m);
    ws.kernel.resize(n, m);
    ws.plan.resize(n, m);
  }
  const Index k = std::max(n, m);
  EnsureSize(ws.a, k);
  EnsureSize(ws.b, k);
  EnsureSize(ws.f, k);
  EnsureSize(ws.g, k);
  EnsureSize(ws.f_next, k);
  EnsureSize(ws.g_next, k);
}

SinkhornOutcome RunSinkhorn(Index n, Index m, const SinkhornOptions& o, AlignmentWorkspace& ws) {
  // The plan's leading block is what the iteration uses; keep the rest of a larger buffer out.
  return o.domain == SinkhornDomain::kLog ? SinkhornLog(n, m, o, ws) : SinkhornPlain(n, m, o, ws);
}

// ---------------------------------------------------------------------------------------------
// Eq. 15 for categorical policies, one query (q = p_hist, r = p_θ in ws.q, ws.r, n entries):
// p_i = clip(q_i, Z a r_i, Z r_i / a), a = 2^{−1/(2ρ)}, Σ p = 1, into ws.p. In t = log Z: with
// U_i = log q_i + log a − log r_i < L_i = log q_i − log a − log r_i, p_i = Z r_i / a for t <= U_i,
// q_i on [U_i, L_i], Z a r_i for t >= L_i (q_i = 0: always Z a r_i; r_i = 0: always 0). So
// S(t) = Σ p_i = e^{t + log a} Σ_A r + e^{t − log a} Σ_B r + Σ_C q is continuous, non-decreasing,
// linear in e^t between consecutive breakpoints; it is evaluated at the sorted breakpoints, and on
// the piece where it crosses 1, e^t = (1 − Σ_C q)/(a Σ_A r + Σ_B r/a) exactly.
void CategoricalProxQuery(Index n, double rho, AlignmentWorkspace& ws) {
  const double log_a = -kLn2 / (2.0 * rho);  // log a, a = e^{−c/(2ρ)}, c = log 2
  const double* q = ws.q.data();
  const double* r = ws.r.data();
  double* breaks = ws.breaks.data();
  Index nb = 0;
  for (Index i = 0; i < n; ++i) {
    if (r[i] > 0.0 && q[i] > 0.0) {
      const double base = std::log(q[i]) - std::log(r[i]);
      breaks[nb++] = base + log_a;  // U_i
      breaks[nb++] = base - log_a;  // L_i
    }
  }
  std::sort(breaks, breaks + nb);
  // The sums of the sets A, B, C at t (t on a breakpoint: A and B take their closed ends).
  const auto sums = [&](double t, double& sum_a, double& sum_b, double& sum_c) {
    sum_a = sum_b = sum_c = 0.0;
    for (Index i = 0; i < n; ++i) {
      if (!(r[i] > 0.0)) continue;  // p_i = 0
      if (!(q[i] > 0.0)) {
        sum_a += r[i];  // q_i = 0 < Z a r_i
        continue;
      }
      const double base = std::log(q[i]) - std::log(r[i]);
      if (t >= base - log_a)
        sum_a += r[i];  // Z a r_i >= q_i
      else if (t <= base + log_a)
        sum_b += r[i];  // Z r_i / a <= q_i
      else
        sum_c += q[i];
    }
  };
  const auto total = [&](double t) {
    double sa, sb, sc;
    sums(t, sa, sb, sc);
    double s = sc;
    if (sa > 0.0) s += std::exp(t + log_a + std::log(sa));
    if (sb > 0.0) s += std::exp(t - log_a + std::log(sb));
    return s;
  };
  // The piece (t_lo, t_hi] holding the root.
  Index k = 0;
  while (k < nb && total(breaks[k]) < 1.0) ++k;
  double t_lo = k > 0 ? breaks[k - 1] : -kInf;
  double t_hi = k < nb ? breaks[k] : kInf;
  // The sets inside the piece.
  const double t_mid = std::isfinite(t_lo) && std::isfinite(t_hi) ? 0.5 * (t_lo + t_hi)
                       : std::isfinite(t_hi)                      ? t_hi - 1.0
                       : std::isfinite(t_lo)                      ? t_lo + 1.0
                                                                  : 0.0;
  double sa, sb, sc;
  sums(t_mid, sa, sb, sc);
  double t = std::isfinite(t_hi) ? t_hi : -log_a;  // (degenerate piece: its end)
  const double rest = 1.0 - sc;                    // 1 − Σ_C q
  if (rest > 0.0 && (sa > 0.0 || sb > 0.0)) {
    // log(a Σ_A r + Σ_B r / a), as a log-sum-exp (a or 1/a may leave the double range).
    const double x = sa > 0.0 ? log_a + std::log(sa) : -kInf;
    const double y = sb > 0.0 ? -log_a + std::log(sb) : -kInf;
    const double mx = std::max(x, y);
    const double log_den = mx + std::log(std::exp(x - mx) + std::exp(y - mx));
    t = std::clamp(std::log(rest) - log_den, t_lo, t_hi);  // e^t = (1 − Σ_C q) / (…)
  }
  for (Index i = 0; i < n; ++i) {
    if (!(r[i] > 0.0)) {
      ws.p(i) = 0.0;
      continue;
    }
    const double lower = std::exp(t + log_a + std::log(r[i]));  // Z a r_i
    const double upper = std::exp(t - log_a + std::log(r[i]));  // Z r_i / a
    ws.p(i) = std::clamp(q[i], lower, upper);                   // p_i = clip(q_i, ·, ·)
  }
}

void ReserveCategorical(Index n, AlignmentWorkspace& ws) {
  EnsureSize(ws.p, n);
  EnsureSize(ws.q, n);
  EnsureSize(ws.r, n);
  EnsureSize(ws.breaks, 2 * n);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Options.

void AlignmentOptions::Validate(std::string_view field) const {
  const std::string f(field);
  if (!(rho > 0.0) || std::isnan(rho))
    ThrowInvalid(f + ".rho", fmt::format("must be > 0 (+inf switches the memory off) (got {})",
                                         FormatNumber(rho)));
}

void SampleFusionOptions::Validate(std::string_view field) const {
  const std::string f(field);
  try {
    fusion.Validate();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(f + ".fusion." + e.what());
  }
  if (samples < 2) ThrowInvalid(f + ".samples", fmt::format("must be >= 2 (got {})", samples));
}

// ---------------------------------------------------------------------------------------------
// Step 1: retrieval and the aggregate.

void RetrieveHistoryBatch(const DistributionMemory& memory,
                          const Eigen::Ref<const Eigen::MatrixXf>& queries,
                          const RetrievalOptions& options,
                          HistoryForm form,
                          RetrievalWorkspace& workspace,
                          HistoryBatch& out) {
  const bool gaussian = memory.kind() == PolicyKind::kDiagGaussian;
  const bool mixture = gaussian && form == HistoryForm::kMixture;
  // I_k(s_b), w_i and Σ w_i ξ_i (eq. 14, 58): [μ_hist, σ_hist] (line 18) or p_hist (line 21).
  RetrieveBatch(memory.items(), queries, options, workspace, out.retrieval,
                mixture ? RetrievalDetail::kNeighbours : RetrievalDetail::kSummary);
  out.kind = memory.kind();
  out.form = gaussian ? form : HistoryForm::kBarycenter;
  out.empty = out.retrieval.empty;
  const Index d = memory.action_dim();
  const Index batch = queries.cols();
  const Eigen::MatrixXf& agg = out.retrieval.grad_hist;
  if (!gaussian) {
    EnsureSize(out.probs, d, batch);
    out.probs = agg;  // p_hist = Σ w_i p_i (0 if empty)
    return;
  }
  EnsureSize(out.mean, d, batch);
  EnsureSize(out.std, d, batch);
  out.mean = agg.topRows(d);    // μ_hist = Σ w_i μ_i
  out.std = agg.bottomRows(d);  // σ_hist = Σ w_i σ_i (barycentre)
  if (!mixture || out.empty) return;
  // The mixture's moments: E = Σ w_i μ_i, Var = Σ w_i (σ_i² + (μ_i − E)²), in double.
  const Eigen::MatrixXf& values = memory.items().values();
  const BatchRetrieval& r = out.retrieval;
  for (Index b = 0; b < batch; ++b) {
    const Index k = r.count(b);
    for (Index j = 0; j < d; ++j) {
      double e = 0.0;
      for (Index i = 0; i < k; ++i) {
        const auto slot =
            static_cast<Index>(memory.items().Slot(static_cast<std::size_t>(r.indices(i, b))));
        e += r.weights(i, b) * static_cast<double>(values(slot, j));  // E_j
      }
      double var = 0.0;
      for (Index i = 0; i < k; ++i) {
        const auto slot =
            static_cast<Index>(memory.items().Slot(static_cast<std::size_t>(r.indices(i, b))));
        const double mu = values(slot, j), sigma = values(slot, d + j);
        var += r.weights(i, b) * (sigma * sigma + (mu - e) * (mu - e));  // Var_j
      }
      out.mean(j, b) = static_cast<float>(e);
      out.std(j, b) = static_cast<float>(std::sqrt(var));
    }
  }
}

void HistoryLogDensityBatch(const DistributionMemory& memory,
                            const HistoryBatch& history,
                            const Eigen::Ref<const Eigen::MatrixXf>& actions,
                            Eigen::VectorXf& out) {
  if (history.kind != PolicyKind::kDiagGaussian || memory.kind() != PolicyKind::kDiagGaussian)
    ThrowInvalid("history", "is categorical; give action indices");
  if (history.empty) ThrowInvalid("history", "is empty (no π_hist to evaluate)");
  const Index d = memory.action_dim();
  const Index batch = history.mean.cols();
  RequireSize(actions.rows(), d, "actions rows");
  RequireSize(actions.cols(), batch, "actions cols");
  RequireFiniteFloat(actions, "actions");
  if (out.size() != batch) out.resize(batch);
  const double half_log_2pi = 0.5 * std::log(2.0 * std::numbers::pi);
  // log N(a; μ, diag σ²) = Σ_j [−½ ((a_j − μ_j)/σ_j)² − log σ_j − ½ log 2π].
  const auto log_normal = [&](Index b, const auto& mean_of, const auto& std_of) {
    double lp = 0.0;
    for (Index j = 0; j < d; ++j) {
      const double z = (static_cast<double>(actions(j, b)) - mean_of(j)) / std_of(j);
      lp += -0.5 * z * z - std::log(std_of(j)) - half_log_2pi;
    }
    return lp;
  };
  if (history.form == HistoryForm::kBarycenter) {
    for (Index b = 0; b < batch; ++b)
      out(b) = static_cast<float>(log_normal(
          b, [&](Index j) { return static_cast<double>(history.mean(j, b)); },
          [&](Index j) { return static_cast<double>(history.std(j, b)); }));
    return;
  }
  // Mixture: log Σ_i w_i N(a; μ_i, σ_i²) by log-sum-exp over I_k(s_b).
  const BatchRetrieval& r = history.retrieval;
  const Eigen::MatrixXf& values = memory.items().values();
  for (Index b = 0; b < batch; ++b) {
    const Index k = r.count(b);
    double max_term = -kInf;
    for (int pass = 0; pass < 2; ++pass) {
      double sum = 0.0;
      for (Index i = 0; i < k; ++i) {
        const auto slot =
            static_cast<Index>(memory.items().Slot(static_cast<std::size_t>(r.indices(i, b))));
        const double w = r.weights(i, b);
        if (!(w > 0.0)) continue;
        const double term =
            std::log(w) + log_normal(
                              b, [&](Index j) { return static_cast<double>(values(slot, j)); },
                              [&](Index j) { return static_cast<double>(values(slot, d + j)); });
        if (pass == 0)
          max_term = std::max(max_term, term);
        else
          sum += std::exp(term - max_term);
      }
      if (pass == 1) out(b) = static_cast<float>(max_term + std::log(sum));
    }
  }
}

void HistoryLogDensityBatch(const HistoryBatch& history,
                            const Eigen::Ref<const Eigen::VectorXi>& actions,
                            Eigen::VectorXf& out) {
  if (history.kind != PolicyKind::kCategorical)
    ThrowInvalid("history", "is Gaussian; give actions as a d_a × B matrix");
  if (history.empty) ThrowInvalid("history", "is empty (no π_hist to evaluate)");
  const Index batch = history.probs.cols();
  RequireSize(actions.size(), batch, "actions size");
  if (out.size() != batch) out.resize(batch);
  for (Index b = 0; b < batch; ++b) {
    const int a = actions(b);
    if (a < 0 || a >= history.probs.rows())
      ThrowInvalid("actions", fmt::format("entry {}: must be in [0, {}) (got {})", b,
                                          history.probs.rows(), a));
    double sum = 0.0;
    for (Index i = 0; i < history.probs.rows(); ++i) sum += history.probs(i, b);
    out(b) = static_cast<float>(std::log(static_cast<double>(history.probs(a, b)) / sum));
  }
}

// ---------------------------------------------------------------------------------------------
// Step 2: the alignments.

void AlignGaussianBatch(const HistoryBatch& history,
                        const Eigen::Ref<const Eigen::MatrixXf>& mean_theta,
                        const Eigen::Ref<const Eigen::MatrixXf>& std_theta,
                        const AlignmentOptions& options,
                        AlignmentWorkspace& ws,
                        AlignmentBatch& out) {
  options.Validate();
  RequireGaussianTheta(history, mean_theta, std_theta);
  if (!history.empty && history.form != HistoryForm::kBarycenter)
    ThrowInvalid("history",
                 "is the mixture of eq. 14: eq. 15 has no Gaussian minimiser there "
                 "(proofs_notes/eq15-closed-form.md D); retrieve the barycentre");
  const Index d = mean_theta.rows(), batch = mean_theta.cols();
  ResetDiagnostics(batch, out);
  CopyTheta(mean_theta, out.mean);  // π^align = π_θ where nothing else is written
  CopyTheta(std_theta, out.std);
  if (history.empty || std::isinf(options.rho)) {
    out.memory_off = true;  // no memory (or ρ = ∞): π^align = π_θ exactly
    return;
  }
  EnsureSize(ws.m_star, d);
  EnsureSize(ws.s_star, d);
  for (Index b = 0; b < batch; ++b) {
    bool ok = true;
    for (Index j = 0; j < d && ok; ++j) {
      const Coordinate c{history.mean(j, b), history.std(j, b), mean_theta(j, b), std_theta(j, b),
                         options.rho};
      if (options.kl == ProxKL::kForward) {
        std::tie(ws.m_star(j), ws.s_star(j)) = ForwardCoordinate(c);  // eq. 15, closed form
        ok = std::isfinite(ws.m_star(j)) && std::isfinite(ws.s_star(j)) && ws.s_star(j) > 0.0;
      } else {
        ok = ReverseCoordinate(c, ws, ws.m_star(j), ws.s_star(j));  // App. C, root find
      }
    }
    if (!ok) {
      CountFailure(out, b);  // π_θ stays in this column
      continue;
    }
    for (Index j = 0; j < d; ++j) {
      out.mean(j, b) = static_cast<float>(ws.m_star(j));
      out.std(j, b) = static_cast<float>(ws.s_star(j));
    }
    GaussianDiagnostics(ws.m_star, ws.s_star, mean_theta, std_theta, b, out);
  }
}

void AlignCategoricalBatch(const HistoryBatch& history,
                           const Eigen::Ref<const Eigen::MatrixXf>& probs_theta,
                           const AlignmentOptions& options,
                           AlignmentWorkspace& ws,
                           AlignmentBatch& out) {
  options.Validate();
  if (options.kl != ProxKL::kForward)
    ThrowInvalid("alignment.kl",
                 "the categorical alignment is eq. 15's forward KL only (got "
                 "\"reverse\")");
  RequireCategoricalTheta(history, probs_theta);
  const Index n = probs_theta.rows(), batch = probs_theta.cols();
  ResetDiagnostics(batch, out);
  CopyTheta(probs_theta, out.probs);
  if (history.empty || std::isinf(options.rho)) {
    out.memory_off = true;
    return;
  }
  ReserveCategorical(n, ws);
  for (Index b = 0; b < batch; ++b) {
    Renormalised(history.probs, b, ws.q);  // q = p_hist
    Renormalised(probs_theta, b, ws.r);    // r = p_θ
    CategoricalProxQuery(n, options.rho, ws);
    for (Index i = 0; i < n; ++i) out.probs(i, b) = static_cast<float>(ws.p(i));
    CategoricalDiagnostics(ws.p.data(), ws.r.data(), n, b, out);
  }
}

void Alg3CategoricalFuseBatch(const HistoryBatch& history,
                              const Eigen::Ref<const Eigen::MatrixXf>& probs_theta,
                              const SinkhornOptions& sinkhorn,
                              AlignmentWorkspace& ws,
                              AlignmentBatch& out) {
  sinkhorn.Validate();
  RequireCategoricalTheta(history, probs_theta);
  const Index n = probs_theta.rows(), batch = probs_theta.cols();
  ResetDiagnostics(batch, out);
  CopyTheta(probs_theta, out.probs);
  if (history.empty) {
    out.memory_off = true;
    return;
  }
  ReserveSinkhorn(n, n, ws);
  ReserveCategorical(n, ws);
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < n; ++i) ws.cost(i, j) = i == j ? 0.0 : kLn2;  // C = JS(δ_i, δ_j), l. 22
  for (Index b = 0; b < batch; ++b) {
    Renormalised(probs_theta, b, ws.a);                         // a = p_t
    Renormalised(history.probs, b, ws.b);                       // b = p_hist
    const SinkhornOutcome s = RunSinkhorn(n, n, sinkhorn, ws);  // P* (line 24)
    out.sinkhorn_iterations = std::max(out.sinkhorn_iterations, s.iterations);
    out.max_marginal_error = std::max(out.max_marginal_error, s.marginal_error);
    double mass = 0.0;
    for (Index j = 0; j < n; ++j) {
      double t = 0.0;
      for (Index i = 0; i < n; ++i) t += ws.plan(i, j) * ws.a(i);  // (P*ᵀ p_t)_j (line 30)
      ws.p(j) = t;
      mass += t;
    }
    if (!(mass > 0.0 && std::isfinite(mass))) {
      CountFailure(out, b);  // no plan: π_θ stays
      continue;
    }
    if (!s.converged) CountFailure(out, b);  // an unconverged plan still gives a valid p̃
    for (Index j = 0; j < n; ++j) {
      ws.p(j) /= mass;  // normalise
      out.probs(j, b) = static_cast<float>(ws.p(j));
    }
    CategoricalDiagnostics(ws.p.data(), ws.a.data(), n, b, out);
  }
}

void Alg3GaussianSampleFuseBatch(const HistoryBatch& history,
                                 const Eigen::Ref<const Eigen::MatrixXf>& mean_theta,
                                 const Eigen::Ref<const Eigen::MatrixXf>& std_theta,
                                 const SampleFusionOptions& options,
                                 Rng& rng,
                                 AlignmentWorkspace& ws,
                                 AlignmentBatch& out) {
  options.Validate();
  RequireGaussianTheta(history, mean_theta, std_theta);
  if (!history.empty && history.form != HistoryForm::kBarycenter)
    ThrowInvalid("history",
                 "is the mixture of eq. 14; Alg. 3 line 19 samples the barycentre of "
                 "line 18");
  const Index d = mean_theta.rows(), batch = mean_theta.cols();
  ResetDiagnostics(batch, out);
  CopyTheta(mean_theta, out.mean);
  CopyTheta(std_theta, out.std);
  if (history.empty) {
    out.memory_off = true;
    return;
  }
  const Index n = options.samples;
  const double nd = static_cast<double>(n);
  const GaussianSampleFusionOptions& fo = options.fusion;
  ReserveSinkhorn(n, n, ws);
  if (ws.source.rows() != n || ws.source.cols() != d) {
    ws.source.resize(n, d);
    ws.target.resize(n, d);
    ws.transported.resize(n, d);
  }
  EnsureSize(ws.m_star, d);
  EnsureSize(ws.s_star, d);
  for (Index p = 0; p < n; ++p) {
    ws.a(p) = 1.0 / nd;  // uniform marginals 1/n
    ws.b(p) = 1.0 / nd;
  }
  for (Index b = 0; b < batch; ++b) {
    // {a_p} ~ π_t, then {b_q} ~ π_hist (line 19), row by row as SampleDiagGaussian.
    for (Index p = 0; p < n; ++p)
      for (Index j = 0; j < d; ++j)
        ws.source(p, j) = static_cast<double>(mean_theta(j, b)) +
                          static_cast<double>(std_theta(j, b)) * rng.Normal();
    for (Index p = 0; p < n; ++p)
      for (Index j = 0; j < d; ++j)
        ws.target(p, j) = static_cast<double>(history.mean(j, b)) +
                          static_cast<double>(history.std(j, b)) * rng.Normal();
    for (Index q = 0; q < n; ++q)
      for (Index p = 0; p < n; ++p)
        ws.cost(p, q) = (ws.source.row(p) - ws.target.row(q)).squaredNorm();  // C_pq = ‖a_p − b_q‖²
    const SinkhornOutcome s = RunSinkhorn(n, n, fo.sinkhorn, ws);             // P* (line 24)
    out.sinkhorn_iterations = std::max(out.sinkhorn_iterations, s.iterations);
    out.max_marginal_error = std::max(out.max_marginal_error, s.marginal_error);
    const double scale = fo.transport == SampleTransport::kAsWritten ? 1.0 : nd;
    ws.transported.noalias() = ws.plan.topLeftCorner(n, n).transpose() * ws.source;  // P*ᵀ A
    ws.transported *= scale;  // Ã = P*ᵀ A (line 27) or n P*ᵀ A (barycentric map)
    bool valid = true;
    for (Index j = 0; j < d; ++j) {
      const double mean = ws.transported.col(j).mean();  // μ̃_j = mean(Ã) (line 28)
      const double ss = (ws.transported.col(j).array() - mean).square().sum();
      double sd = std::sqrt(ss / (nd - fo.ddof));  // σ̃_j = std(Ã) (line 28)
      if (sd < fo.std_floor) sd = fo.std_floor;    // the caller's explicit floor
      ws.m_star(j) = mean;
      ws.s_star(j) = sd;
      if (!(std::isfinite(mean) && std::isfinite(sd) && sd > 0.0)) valid = false;
    }
    if (!valid || !s.converged) CountFailure(out, b);
    if (!valid) continue;  // σ̃ = 0: π_θ stays in this column
    for (Index j = 0; j < d; ++j) {
      out.mean(j, b) = static_cast<float>(ws.m_star(j));
      out.std(j, b) = static_cast<float>(ws.s_star(j));
    }
    GaussianDiagnostics(ws.m_star, ws.s_star, mean_theta, std_theta, b, out);
  }
}

}  // namespace mnemo::batched
