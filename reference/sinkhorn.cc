#include "reference/sinkhorn.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/errors.h"

namespace mnemo {

void SinkhornOptions::Validate() const {
  RequirePositive(epsilon, "epsilon");
  if (max_iter < 1) ThrowInvalid("max_iter", fmt::format("must be >= 1 (got {})", max_iter));
  RequirePositive(tol, "tol");
}

const char* ToString(SinkhornDomain domain) {
  switch (domain) {
    case SinkhornDomain::kLog:
      return "log";
    case SinkhornDomain::kPlain:
      return "plain";
  }
  MNEMO_CHECK(false) << "unknown SinkhornDomain " << static_cast<int>(domain);
  return "";
}

SinkhornDomain ParseSinkhornDomain(std::string_view name, std::string_view field) {
  if (name == "log") return SinkhornDomain::kLog;
  if (name == "plain") return SinkhornDomain::kPlain;
  ThrowInvalid(field, fmt::format("must be \"log\" or \"plain\" (got \"{}\")", name));
}

namespace {

// ‖P1 − a‖₁ + ‖Pᵀ1 − b‖₁, the stopping quantity of sinkhorn.h.
double MarginalError(const Eigen::MatrixXd& plan,
                     const Eigen::VectorXd& a,
                     const Eigen::VectorXd& b) {
  const double row_error = (plan.rowwise().sum() - a).lpNorm<1>();              // ‖P1 − a‖₁
  const double col_error = (plan.colwise().sum().transpose() - b).lpNorm<1>();  // ‖Pᵀ1 − b‖₁
  return row_error + col_error;
}

// Fills transport_cost, objective and marginal_error from result.plan.
void Summarise(const Eigen::VectorXd& a,
               const Eigen::VectorXd& b,
               const Eigen::MatrixXd& cost,
               double epsilon,
               SinkhornResult& result) {
  const Eigen::MatrixXd& plan = result.plan;
  result.transport_cost = cost.cwiseProduct(plan).sum();  // ⟨C, P⟩
  double neg_entropy = 0.0;                               // Σ P (log P − 1), 0 log 0 = 0
  for (Eigen::Index j = 0; j < plan.cols(); ++j)
    for (Eigen::Index i = 0; i < plan.rows(); ++i)
      if (plan(i, j) > 0.0) neg_entropy += plan(i, j) * (std::log(plan(i, j)) - 1.0);
  result.objective = result.transport_cost + epsilon * neg_entropy;  // eq. 16 with −H
  result.marginal_error = MarginalError(plan, a, b);
}

std::string ConvergedMessage(const SinkhornResult& r, double tol) {
  return fmt::format("converged: marginal error {} <= tol {} after {} iterations",
                     FormatNumber(r.marginal_error), FormatNumber(tol), r.iterations);
}

std::string CapMessage(const SinkhornResult& r, const SinkhornOptions& o) {
  return fmt::format("not converged: reached max_iter = {} with marginal error {} > tol {}",
                     o.max_iter, FormatNumber(r.marginal_error), FormatNumber(o.tol));
}

// Plain domain, Alg. 3 line 24 exactly: u = a ⊘ (K v), then v = b ⊘ (Kᵀ u), from v = 1.
SinkhornResult SinkhornPlain(const Eigen::VectorXd& a,
                             const Eigen::VectorXd& b,
                             const Eigen::MatrixXd& cost,
                             const SinkhornOptions& options) {
  const Eigen::Index n = a.size();
  const Eigen::Index m = b.size();
  const double eps = options.epsilon;
  SinkhornResult result;
  result.plan = Eigen::MatrixXd::Zero(n, m);  // returned as is if the first sweep fails
  result.f = Eigen::VectorXd::Zero(n);
  result.g = Eigen::VectorXd::Zero(m);

  // K = exp(−C/ε), entry by entry with std::exp: Eigen 3.4's vectorised exp clamps its argument
  // near −708.4 and returns 5.6e-309 instead of underflowing to 0, which would hide the underflow
  // and silently flatten the plan.
  const Eigen::MatrixXd kernel =
      (-cost / eps).unaryExpr([](double x) { return std::exp(x); });  // K = exp(−C/ε)
  if (!kernel.allFinite()) {
    Summarise(a, b, cost, eps, result);
    result.message = fmt::format(
        "plain-domain overflow: K = exp(-C/epsilon) is not finite (min cost {}, "
        "epsilon {}); use the log domain",
        FormatNumber(cost.minCoeff()), FormatNumber(eps));
    return result;
  }

  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd v = Eigen::VectorXd::Ones(m);  // v = 1 (start)
  for (int it = 1; it <= options.max_iter; ++it) {
    const Eigen::VectorXd kv = kernel * v;  // K v
    Eigen::VectorXd u_next(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      if (a(i) == 0.0) {
        u_next(i) = 0.0;  // u_i = a_i / (K v)_i = 0: a zero row of P
        continue;
      }
      u_next(i) = a(i) / kv(i);  // u = a ⊘ (K v)
      if (!(std::isfinite(u_next(i)) && u_next(i) > 0.0)) {
        Summarise(a, b, cost, eps, result);
        result.message = fmt::format(
            "plain-domain underflow at iteration {}: (K v)[{}] = {} for a[{}] = {} > 0 "
            "(epsilon {} too small for exp(-C/epsilon)); use the log domain",
            it, i, FormatNumber(kv(i)), i, FormatNumber(a(i)), FormatNumber(eps));
        return result;
      }
    }
    const Eigen::VectorXd ktu = kernel.transpose() * u_next;  // Kᵀ u
    Eigen::VectorXd v_next(m);
    for (Eigen::Index j = 0; j < m; ++j) {
      if (b(j) == 0.0) {
        v_next(j) = 0.0;  // v_j = b_j / (Kᵀ u)_j = 0: a zero column of P
        continue;
      }
      v_next(j) = b(j) / ktu(j);  // v = b ⊘ (Kᵀ u)
      if (!(std::isfinite(v_next(j)) && v_next(j) > 0.0)) {
        Summarise(a, b, cost, eps, result);
        result.message = fmt::format(
            "plain-domain underflow at iteration {}: (K^T u)[{}] = {} for b[{}] = {} > 0 "
            "(epsilon {} too small for exp(-C/epsilon)); use the log domain",
            it, j, FormatNumber(ktu(j)), j, FormatNumber(b(j)), FormatNumber(eps));
        return result;
      }
    }
    const Eigen::MatrixXd plan = u_next.asDiagonal() * kernel * v_next.asDiagonal();  // P
    if (!plan.allFinite()) {
      Summarise(a, b, cost, eps, result);
      result.message = fmt::format(
          "plain-domain overflow at iteration {}: diag(u) K diag(v) is not finite; use the log "
          "domain",
          it);
      return result;
    }
    u = u_next;
    v = v_next;
    result.plan = plan;
    result.iterations = it;
    for (Eigen::Index i = 0; i < n; ++i)
      result.f(i) = a(i) > 0.0 ? eps * std::log(u(i)) : 0.0;  // f = ε log u
    for (Eigen::Index j = 0; j < m; ++j)
      result.g(j) = b(j) > 0.0 ? eps * std::log(v(j)) : 0.0;  // g = ε log v
    result.marginal_error = MarginalError(plan, a, b);
    if (result.marginal_error <= options.tol) {
      result.converged = true;
      break;
    }
  }
  Summarise(a, b, cost, eps, result);
  result.message =
      result.converged ? ConvergedMessage(result, options.tol) : CapMessage(result, options);
  return result;
}

// Log domain: f = ε log u, g = ε log v, updated by log-sum-exp; inactive entries (zero marginal,
// potential −∞) are tracked by masks rather than by infinities.
SinkhornResult SinkhornLog(const Eigen::VectorXd& a,
                           const Eigen::VectorXd& b,
                           const Eigen::MatrixXd& cost,
                           const SinkhornOptions& options) {
  const Eigen::Index n = a.size();
  const Eigen::Index m = b.size();
  const double eps = options.epsilon;
  const double kNegInf = -std::numeric_limits<double>::infinity();
  SinkhornResult result;
  result.plan = Eigen::MatrixXd::Zero(n, m);
  result.f = Eigen::VectorXd::Zero(n);
  result.g = Eigen::VectorXd::Zero(m);

  std::vector<bool> f_active(n);
  for (Eigen::Index i = 0; i < n; ++i) f_active[i] = a(i) > 0.0;
  std::vector<bool> g_active(m, true);  // v = 1, g = 0 everywhere at the start
  Eigen::VectorXd f = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(m);  // g = ε log v = 0 (start)

  for (int it = 1; it <= options.max_iter; ++it) {
    Eigen::VectorXd f_next = f;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!f_active[i]) continue;
      double max_term = kNegInf;  // max_j (g_j − C_ij)/ε, for a stable LSE
      for (Eigen::Index j = 0; j < m; ++j)
        if (g_active[j]) max_term = std::max(max_term, (g(j) - cost(i, j)) / eps);
      double sum = 0.0;  // Σ_j exp((g_j − C_ij)/ε − max)
      for (Eigen::Index j = 0; j < m; ++j)
        if (g_active[j]) sum += std::exp((g(j) - cost(i, j)) / eps - max_term);
      // f_i = ε log a_i − ε LSE_j((g_j − C_ij)/ε)
      f_next(i) = eps * std::log(a(i)) - eps * (max_term + std::log(sum));
      if (!std::isfinite(f_next(i))) {
        Summarise(a, b, cost, eps, result);
        result.message = fmt::format(
            "log-domain potential f[{}] is not finite at iteration {} (epsilon {} too small "
            "for the cost scale)",
            i, it, FormatNumber(eps));
        return result;
      }
    }
    Eigen::VectorXd g_next(m);
    for (Eigen::Index j = 0; j < m; ++j) {
      if (b(j) == 0.0) {
        g_next(j) = 0.0;  // g_j = −∞ (inactive)
        continue;
      }
      double max_term = kNegInf;  // max_i (f_i − C_ij)/ε
      for (Eigen::Index i = 0; i < n; ++i)
        if (f_active[i]) max_term = std::max(max_term, (f_next(i) - cost(i, j)) / eps);
      double sum = 0.0;  // Σ_i exp((f_i − C_ij)/ε − max)
      for (Eigen::Index i = 0; i < n; ++i)
        if (f_active[i]) sum += std::exp((f_next(i) - cost(i, j)) / eps - max_term);
      // g_j = ε log b_j − ε LSE_i((f_i − C_ij)/ε)
      g_next(j) = eps * std::log(b(j)) - eps * (max_term + std::log(sum));
      if (!std::isfinite(g_next(j))) {
        Summarise(a, b, cost, eps, result);
        result.message = fmt::format(
            "log-domain potential g[{}] is not finite at iteration {} (epsilon {} too small "
            "for the cost scale)",
            j, it, FormatNumber(eps));
        return result;
      }
    }
    f = f_next;
    g = g_next;
    for (Eigen::Index j = 0; j < m; ++j) g_active[j] = b(j) > 0.0;
    Eigen::MatrixXd plan = Eigen::MatrixXd::Zero(n, m);
    for (Eigen::Index j = 0; j < m; ++j)
      for (Eigen::Index i = 0; i < n; ++i)
        if (f_active[i] && g_active[j])
          plan(i, j) = std::exp((f(i) + g(j) - cost(i, j)) / eps);  // P_ij = e^{(f_i+g_j−C_ij)/ε}
    if (!plan.allFinite()) {
      // The potentials are finite but f_i + g_j − C_ij exceeds ≈ 709.78 ε somewhere (a cost far
      // below the others at a tiny ε): keep the last complete sweep, as the plain domain does.
      Summarise(a, b, cost, eps, result);
      result.message = fmt::format(
          "log-domain overflow at iteration {}: exp((f + g - C)/epsilon) is not finite (epsilon "
          "{} too small for the cost scale)",
          it, FormatNumber(eps));
      return result;
    }
    result.plan = plan;
    result.iterations = it;
    for (Eigen::Index i = 0; i < n; ++i) result.f(i) = f_active[i] ? f(i) : 0.0;
    for (Eigen::Index j = 0; j < m; ++j) result.g(j) = g_active[j] ? g(j) : 0.0;
    result.marginal_error = MarginalError(plan, a, b);
    if (result.marginal_error <= options.tol) {
      result.converged = true;
      break;
    }
  }
  Summarise(a, b, cost, eps, result);
  result.message =
      result.converged ? ConvergedMessage(result, options.tol) : CapMessage(result, options);
  return result;
}

}  // namespace

SinkhornResult Sinkhorn(const Eigen::VectorXd& a,
                        const Eigen::VectorXd& b,
                        const Eigen::MatrixXd& cost,
                        const SinkhornOptions& options) {
  RequireProbabilityVector(a, "a");
  RequireProbabilityVector(b, "b");
  if (cost.rows() != a.size() || cost.cols() != b.size())
    ThrowInvalid("cost", fmt::format("has shape {}x{}, expected {}x{} (size of a x size of b)",
                                     cost.rows(), cost.cols(), a.size(), b.size()));
  RequireFinite(cost, "cost");
  options.Validate();
  return options.domain == SinkhornDomain::kPlain ? SinkhornPlain(a, b, cost, options)
                                                  : SinkhornLog(a, b, cost, options);
}

}  // namespace mnemo
