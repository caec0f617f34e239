#include "theory/categorical_prox.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <random>
#include <stdexcept>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"

namespace mnemo::theory {
namespace {

// p_i(log Z) = clip(q_i, Z a r_i, Z r_i / a), in logs (a may underflow).
Eigen::VectorXd ClippedPoint(const Eigen::VectorXd& q,
                             const Eigen::VectorXd& log_r,
                             double log_a,
                             double log_z) {
  Eigen::VectorXd p(q.size());
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const double lower = std::exp(log_z + log_a + log_r(i));  // Z a r_i
    const double upper = std::exp(log_z - log_a + log_r(i));  // Z r_i / a
    p(i) = std::clamp(q(i), lower, upper);
  }
  return p;
}

double LogSumExp(double x, double y) {
  if (x == -std::numeric_limits<double>::infinity()) return y;
  if (y == -std::numeric_limits<double>::infinity()) return x;
  const double m = std::max(x, y);
  return m + std::log(std::exp(x - m) + std::exp(y - m));
}

struct CategoricalOracleData {
  const Eigen::VectorXd* q;
  const Eigen::VectorXd* r;
  double rho, c;
  Eigen::VectorXd best;
  double best_f = std::numeric_limits<double>::infinity();
};

Eigen::VectorXd Softmax(const std::vector<double>& x) {
  Eigen::VectorXd p(x.size());
  const double m = *std::max_element(x.begin(), x.end());
  for (std::size_t i = 0; i < x.size(); ++i) p(i) = std::exp(x[i] - m);
  return p / p.sum();
}

double CategoricalOracleObjective(const std::vector<double>& x,
                                  std::vector<double>& /*grad*/,
                                  void* data) {
  CategoricalOracleData& d = *static_cast<CategoricalOracleData*>(data);
  const Eigen::VectorXd p = Softmax(x);
  const double f = CategoricalProxObjective(p, *d.q, *d.r, d.rho, d.c);
  if (f < d.best_f) {
    d.best_f = f;
    d.best = p;
  }
  return f;
}

}  // namespace

CategoricalProxResult CategoricalProx(const Eigen::VectorXd& q,
                                      const Eigen::VectorXd& r,
                                      double rho,
                                      double c) {
  RequireProbabilityVector(q, "q");
  RequireProbabilityVector(r, "r");
  RequireSize(r.size(), q.size(), "r");
  RequireAllPositive(r, "r");
  RequirePositive(rho, "rho");
  RequirePositive(c, "c");
  const Eigen::VectorXd log_r = r.array().log();
  const double log_a = -c / (2.0 * rho);  // a = e^{−c/(2ρ)}
  // S(Z) = Σ p_i(Z) is non-decreasing, S(a) ≤ Σ Z r_i/a = 1 and S(1/a) ≥ Σ Z a r_i = 1: bisect
  // log Z on [log a, −log a].
  double lo = log_a, hi = -log_a;
  for (int it = 0; it < 200 && hi - lo > 1e-15 * std::max(1.0, std::abs(lo) + std::abs(hi)); ++it) {
    const double mid = 0.5 * (lo + hi);
    (ClippedPoint(q, log_r, log_a, mid).sum() < 1.0 ? lo : hi) = mid;
  }
  double log_z = 0.5 * (lo + hi);
  // On the linear piece that holds log Z: p_i = Z a r_i (i ∈ A), Z r_i/a (i ∈ B), q_i (else), so
  // Σ p = 1 gives Z = (1 − Σ_C q) / (a Σ_A r + Σ_B r / a), solved in logs.
  double sum_c = 0.0, log_den = -std::numeric_limits<double>::infinity();
  double sum_a = 0.0, sum_b = 0.0;
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const double lower = std::exp(log_z + log_a + log_r(i));
    const double upper = std::exp(log_z - log_a + log_r(i));
    if (lower > q(i)) {
      sum_a += r(i);
    } else if (upper < q(i)) {
      sum_b += r(i);
    } else {
      sum_c += q(i);
    }
  }
  if (sum_a > 0.0) log_den = LogSumExp(log_den, std::log(sum_a) + log_a);
  if (sum_b > 0.0) log_den = LogSumExp(log_den, std::log(sum_b) - log_a);
  if (std::isfinite(log_den) && 1.0 - sum_c > 0.0) {
    const double exact = std::log(1.0 - sum_c) - log_den;
    // Keep it if it stays on the same piece (it does unless the bisection sat on a breakpoint).
    const Eigen::VectorXd p_exact = ClippedPoint(q, log_r, log_a, exact);
    if (std::abs(p_exact.sum() - 1.0) <= std::abs(ClippedPoint(q, log_r, log_a, log_z).sum() - 1.0))
      log_z = exact;
  }
  CategoricalProxResult result;
  result.log_z = log_z;
  result.p = ClippedPoint(q, log_r, log_a, log_z);
  result.objective = CategoricalProxObjective(result.p, q, r, rho, c);
  return result;
}

double CategoricalProxObjective(const Eigen::VectorXd& p,
                                const Eigen::VectorXd& q,
                                const Eigen::VectorXd& r,
                                double rho,
                                double c) {
  long double tv = 0.0L, kl = 0.0L;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    tv += std::fabs(static_cast<long double>(p(i)) - q(i));  // ‖p − q‖₁
    if (p(i) > 0.0) kl += p(i) * std::log(static_cast<long double>(p(i)) / r(i));  // p log(p/r)
  }
  return static_cast<double>(0.5L * c * tv + rho * kl);
}

Eigen::VectorXd NloptCategoricalProx(const Eigen::VectorXd& q,
                                     const Eigen::VectorXd& r,
                                     double rho,
                                     double c,
                                     int starts,
                                     unsigned seed) {
  const auto n = static_cast<unsigned>(q.size());
  CategoricalOracleData data{&q, &r, rho, c, q, std::numeric_limits<double>::infinity()};
  Rng rng(seed);
  std::vector<std::vector<double>> x0;
  std::vector<double> from_q(n), from_r(n), mid(n);
  for (unsigned i = 0; i < n; ++i) {
    from_q[i] = std::log(std::max(q(i), 1e-300));
    from_r[i] = std::log(r(i));
    mid[i] = 0.5 * (from_q[i] + from_r[i]);
  }
  x0 = {from_q, from_r, mid};
  for (int k = 0; k < starts; ++k) {
    std::vector<double> x(n);
    for (unsigned i = 0; i < n; ++i) x[i] = 3.0 * rng.Normal();
    x0.push_back(x);
  }
  for (const auto& start : x0) {
    for (int round = 0; round < 3; ++round) {  // restarts from the best: SBPLX stalls at kinks
      nlopt::opt opt(nlopt::LN_SBPLX, n);
      opt.set_min_objective(CategoricalOracleObjective, &data);
      opt.set_xtol_rel(1e-14);
      opt.set_ftol_abs(1e-17);
      opt.set_maxeval(20000);
      opt.set_initial_step(round == 0 ? 0.5 : 1e-3);
      std::vector<double> x = start;
      if (round > 0)
        for (unsigned i = 0; i < n; ++i) x[i] = std::log(std::max(data.best(i), 1e-300));
      double f = 0.0;
      try {
        opt.optimize(x, f);
      } catch (const nlopt::roundoff_limited&) {
      } catch (const std::runtime_error&) {
      }
    }
  }
  return data.best;
}

PathMembership CategoricalProxPathViolation(const Eigen::VectorXd& p,
                                            const Eigen::VectorXd& q,
                                            const Eigen::VectorXd& r,
                                            double index_tol) {
  PathMembership out;
  double above_min = std::numeric_limits<double>::infinity(), above_max = -above_min;
  double below_min = above_min, below_max = -above_min;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    if (p(i) <= index_tol || std::abs(p(i) - q(i)) <= index_tol) continue;
    const double log_ratio = std::log(p(i) / r(i));  // log(p_i / r_i)
    if (p(i) > q(i)) {                               // i ∈ I+: p_i = Z a r_i on the path
      ++out.above;
      above_min = std::min(above_min, log_ratio);
      above_max = std::max(above_max, log_ratio);
    } else {  // i ∈ I−: p_i = Z r_i / a on the path
      ++out.below;
      below_min = std::min(below_min, log_ratio);
      below_max = std::max(below_max, log_ratio);
    }
  }
  if (out.above > 0) out.violation = std::max(out.violation, above_max - above_min);
  if (out.below > 0) out.violation = std::max(out.violation, below_max - below_min);
  if (out.above > 0 && out.below > 0)
    out.violation = std::max(out.violation, above_max - below_min);
  return out;
}

}  // namespace mnemo::theory
