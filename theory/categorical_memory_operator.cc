#include "theory/categorical_memory_operator.h"

#include <fmt/format.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <stdexcept>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"
#include "theory/categorical_prox.h"
#include "theory/matrix_checks.h"

namespace mnemo::theory {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// (R1) at u = μ − h > 0 (u rather than μ: no cancellation in μ − h when the upper clip is large):
// p_a = clip(ν_a, λπ_a/(u + c), λπ_a/u) on the support of π, 0 elsewhere.
VectorXd ReverseClipped(const VectorXd& pi, const VectorXd& nu, double lambda, double c, double u) {
  VectorXd p = VectorXd::Zero(pi.size());
  for (Index a = 0; a < pi.size(); ++a)
    if (pi(a) > 0.0) {
      const double lower = lambda * pi(a) / (u + c);  // λπ_a/(μ + h)
      const double upper = lambda * pi(a) / u;        // λπ_a/(μ − h)
      p(a) = std::clamp(nu(a), lower, upper);
    }
  return p;
}

// argmin_p c·TV(p, ν) + λ KL(π ‖ p), exactly (header, (R1)–(R2)).
VectorXd ReverseStep(const VectorXd& pi, const VectorXd& nu, double lambda, double c) {
  const Index n = pi.size();
  // μ = h: p_a = max(ν_a, λπ_a/c) on the support; feasible iff S₀ ≤ 1.
  double s0 = 0.0, off_mass = 0.0;
  for (Index a = 0; a < n; ++a) {
    if (pi(a) > 0.0)
      s0 += std::max(nu(a), lambda * pi(a) / c);  // S₀ = Σ_{π>0} max(ν_a, λπ_a/c)
    else
      off_mass += nu(a);  // Σ_{π=0} ν_a ≥ 1 − S₀
  }
  if (s0 <= 1.0) {
    VectorXd p(n);
    const double rest = 1.0 - s0;  // mass left for the off-support actions, in [0, off_mass]
    for (Index a = 0; a < n; ++a)
      p(a) = pi(a) > 0.0 ? std::max(nu(a), lambda * pi(a) / c)
                         : (off_mass > 0.0 ? rest * nu(a) / off_mass : 0.0);  // ∝ ν off support
    return p;
  }
  // μ > h: Σ p(u) is continuous and non-increasing in u = μ − h, → S₀ > 1 as u → 0 and = λ/u
  // once every clip is the upper one. Its breakpoints are t_a = λπ_a/ν_a − c (the lower clip of a
  // turns off) and t_a + c (the upper clip turns on), a on the support with ν_a > 0; the piece that
  // holds the root lies between the last breakpoint with Σ p > 1 and the first with Σ p ≤ 1.
  std::vector<double> breaks;
  for (Index a = 0; a < n; ++a)
    if (pi(a) > 0.0 && nu(a) > 0.0) {
      const double t = lambda * pi(a) / nu(a) - c;
      if (t > 0.0) breaks.push_back(t);
      breaks.push_back(t + c);  // > 0
    }
  std::sort(breaks.begin(), breaks.end());
  double piece_lo = 0.0, piece_hi = std::numeric_limits<double>::infinity();
  for (const double b : breaks) {
    if (ReverseClipped(pi, nu, lambda, c, b).sum() <= 1.0) {
      piece_hi = b;
      break;
    }
    piece_lo = b;
  }
  if (piece_hi == piece_lo) return ReverseClipped(pi, nu, lambda, c, piece_hi);
  // Classify at an interior point of the piece: A/(u + c) + B/u + C₀ = 1 there, with A = λΣ_{I+}π,
  // B = λΣ_{I−}π, C₀ = Σ_{I0}ν, i.e. D u² + (Dc − A − B) u − Bc = 0 with D = 1 − C₀.
  const double probe = std::isfinite(piece_hi) ? 0.5 * (piece_lo + piece_hi) : 2.0 * piece_lo + 1.0;
  double big_a = 0.0, big_b = 0.0, c0 = 0.0;
  for (Index a = 0; a < n; ++a) {
    if (!(pi(a) > 0.0)) continue;
    const double lower = lambda * pi(a) / (probe + c), upper = lambda * pi(a) / probe;
    if (lower > nu(a))
      big_a += lambda * pi(a);  // a ∈ I+: p_a = λπ_a/(μ + h)
    else if (upper < nu(a))
      big_b += lambda * pi(a);  // a ∈ I−: p_a = λπ_a/(μ − h)
    else
      c0 += nu(a);  // a ∈ I0: p_a = ν_a
  }
  const double d = 1.0 - c0;
  double u = probe;
  if (big_a + big_b > 0.0 && d > 0.0) {
    const double b1 = d * c - big_a - big_b;  // the linear coefficient
    const double disc = std::sqrt(b1 * b1 + 4.0 * d * big_b * c);
    u = b1 > 0.0 ? 2.0 * big_b * c / (b1 + disc) : (-b1 + disc) / (2.0 * d);  // positive root
    u = std::clamp(u, piece_lo, piece_hi);  // on the piece up to round-off
  }
  return ReverseClipped(pi, nu, lambda, c, u);
}

struct MemoryOracleData {
  const VectorXd* anchor;
  const VectorXd* memory;
  const CategoricalMemoryOptions* options;
  VectorXd best;
  double best_f = std::numeric_limits<double>::infinity();
};

VectorXd SoftmaxOf(const std::vector<double>& x) {
  VectorXd p(static_cast<Index>(x.size()));
  const double m = *std::max_element(x.begin(), x.end());
  for (std::size_t i = 0; i < x.size(); ++i) p(static_cast<Index>(i)) = std::exp(x[i] - m);
  return p / p.sum();
}

double MemoryOracleObjective(const std::vector<double>& x,
                             std::vector<double>& /*grad*/,
                             void* raw) {
  MemoryOracleData& d = *static_cast<MemoryOracleData*>(raw);
  const VectorXd p = SoftmaxOf(x);
  const double f = CategoricalMemoryObjective(p, *d.anchor, *d.memory, *d.options);
  if (f < d.best_f) {
    d.best_f = f;
    d.best = p;
  }
  return std::isfinite(f) ? f : std::numeric_limits<double>::max();
}

// Q^π (τ = 0) or Q^π_τ of a validated MDP and policy, without re-validating them (the iterations
// below apply T thousands of times): V = (I − γP_π)^{-1}(r_π + τH(π)), Q = r + γ P V.
MatrixXd UncheckedPolicyQ(const TabularMdp& mdp, const MatrixXd& pi, double temperature) {
  MatrixXd p_pi = MatrixXd::Zero(mdp.S, mdp.S);
  VectorXd r_pi = VectorXd::Zero(mdp.S);
  for (Index s = 0; s < mdp.S; ++s)
    for (Index a = 0; a < mdp.A; ++a) {
      p_pi.row(s) += pi(s, a) * mdp.P.row(mdp.Row(s, a));  // P_π(s, ·) = Σ_a π(a|s) P(·|s, a)
      r_pi(s) += pi(s, a) * mdp.r(s, a);                   // r_π(s) = Σ_a π(a|s) r(s, a)
      if (temperature > 0.0 && pi(s, a) > 0.0)
        r_pi(s) -= temperature * pi(s, a) * std::log(pi(s, a));  // + τ H(π)(s)
    }
  const MatrixXd system = MatrixXd::Identity(mdp.S, mdp.S) - mdp.gamma * p_pi;  // I − γ P_π
  const VectorXd v = system.partialPivLu().solve(r_pi);
  MNEMO_CHECK(v.allFinite()) << "policy evaluation produced a non-finite value";
  const VectorXd pv = mdp.P * v;  // (P V)(s·A + a) = Σ_{s'} P(s'|s, a) V(s')
  MatrixXd q(mdp.S, mdp.A);
  for (Index s = 0; s < mdp.S; ++s)
    for (Index a = 0; a < mdp.A; ++a) q(s, a) = mdp.r(s, a) + mdp.gamma * pv(mdp.Row(s, a));
  return q;
}

void RequireSameSize(const VectorXd& anchor, const VectorXd& memory) {
  RequireNonEmpty(anchor.size(), "anchor");
  RequireProbabilityVector(anchor, "anchor");
  RequireSize(memory.size(), anchor.size(), "memory");
  RequireProbabilityVector(memory, "memory");
}

}  // namespace

const char* ToString(CategoricalKL direction) {
  return direction == CategoricalKL::kReverse ? "reverse" : "forward";
}

const char* ToString(TabularPolicyUpdate update) {
  return update == TabularPolicyUpdate::kSoftPolicyIteration ? "soft-PI" : "exact-PI";
}

void CategoricalMemoryOptions::Validate() const {
  RequirePositive(lambda_prox, "lambda_prox");
  RequirePositive(cost, "cost");
}

double CategoricalMemoryObjective(const VectorXd& p,
                                  const VectorXd& anchor,
                                  const VectorXd& memory,
                                  const CategoricalMemoryOptions& options) {
  long double tv = 0.0L, kl = 0.0L;
  for (Index a = 0; a < p.size(); ++a) {
    tv += std::fabs(static_cast<long double>(p(a)) - memory(a));  // ‖p − ν‖₁
    if (options.direction == CategoricalKL::kReverse) {
      if (anchor(a) > 0.0) {
        if (!(p(a) > 0.0)) return std::numeric_limits<double>::infinity();
        kl += anchor(a) * std::log(static_cast<long double>(anchor(a)) / p(a));  // π log(π/p)
      }
    } else if (p(a) > 0.0) {
      if (!(anchor(a) > 0.0)) return std::numeric_limits<double>::infinity();
      kl += p(a) * std::log(static_cast<long double>(p(a)) / anchor(a));  // p log(p/π)
    }
  }
  return static_cast<double>(0.5L * options.cost * tv + options.lambda_prox * kl);
}

VectorXd CategoricalMemoryStep(const VectorXd& anchor,
                               const VectorXd& memory,
                               const CategoricalMemoryOptions& options) {
  options.Validate();
  RequireSameSize(anchor, memory);
  if (options.direction == CategoricalKL::kForward) {
    if (!(anchor.minCoeff() > 0.0))
      ThrowInvalid("anchor", fmt::format("must be > 0 for the forward KL (eq. 15) (min {})",
                                         FormatNumber(anchor.minCoeff())));
    return CategoricalProx(memory, anchor, options.lambda_prox, options.cost).p;  // eq. 15
  }
  return ReverseStep(anchor, memory, options.lambda_prox, options.cost);  // App. C, (R1)–(R2)
}

MatrixXd CategoricalMemoryOperator(const MatrixXd& anchor,
                                   const MatrixXd& memory,
                                   const CategoricalMemoryOptions& options) {
  RequireShape(memory, anchor.rows(), anchor.cols(), "memory");
  MatrixXd out(anchor.rows(), anchor.cols());
  for (Index s = 0; s < anchor.rows(); ++s)  // M_π[π](·|s), state by state
    out.row(s) =
        CategoricalMemoryStep(anchor.row(s).transpose(), memory.row(s).transpose(), options)
            .transpose();
  return out;
}

VectorXd NloptCategoricalMemoryStep(const VectorXd& anchor,
                                    const VectorXd& memory,
                                    const CategoricalMemoryOptions& options,
                                    int starts,
                                    unsigned seed) {
  options.Validate();
  RequireSameSize(anchor, memory);
  const auto n = static_cast<unsigned>(anchor.size());
  MemoryOracleData data{&anchor, &memory, &options, memory,
                        std::numeric_limits<double>::infinity()};
  data.best_f = CategoricalMemoryObjective(memory, anchor, memory, options);
  std::vector<std::vector<double>> x0;
  std::vector<double> from_nu(n), from_pi(n), mid(n);
  for (unsigned i = 0; i < n; ++i) {
    from_nu[i] = std::log(std::max(memory(i), 1e-300));
    from_pi[i] = std::log(std::max(anchor(i), 1e-300));
    mid[i] = std::log(0.5 * (memory(i) + anchor(i)) + 1e-300);
  }
  x0 = {from_nu, from_pi, mid};
  Rng rng(seed);
  for (int k = 0; k < starts; ++k) {
    std::vector<double> x(n);
    for (unsigned i = 0; i < n; ++i) x[i] = 3.0 * rng.Normal();
    x0.push_back(x);
  }
  for (const auto& start : x0)
    for (int round = 0; round < 3; ++round) {  // restarts from the best: SBPLX stalls at kinks
      nlopt::opt opt(nlopt::LN_SBPLX, n);
      opt.set_min_objective(MemoryOracleObjective, &data);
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
  return data.best;
}

double TotalVariation(const VectorXd& p, const VectorXd& q) {
  RequireSize(q.size(), p.size(), "q");
  return 0.5 * (p - q).cwiseAbs().sum();  // TV = ½‖p − q‖₁
}

double ActionW1(const VectorXd& p, const VectorXd& q) {
  RequireSize(q.size(), p.size(), "q");
  double cdf_gap = 0.0, w1 = 0.0;
  for (Index k = 0; k + 1 < p.size(); ++k) {
    cdf_gap += p(k) - q(k);   // F_p(k) − F_q(k)
    w1 += std::abs(cdf_gap);  // W₁ = Σ_k |F_p(k) − F_q(k)| (unit spacing)
  }
  return w1;
}

double MaxStateTV(const MatrixXd& pi, const MatrixXd& pi_prime) {
  RequireShape(pi_prime, pi.rows(), pi.cols(), "pi_prime");
  return 0.5 * (pi - pi_prime).cwiseAbs().rowwise().sum().maxCoeff();  // max_s TV
}

void TabularJointOperator::Validate() const {
  mdp.Validate();
  RequirePositive(temperature, "temperature");
  memory_options.Validate();
}

MatrixXd TabularJointOperator::PolicyUpdate(const MatrixXd& pi) const {
  ValidatePolicy(mdp, pi);
  return update == TabularPolicyUpdate::kSoftPolicyIteration
             ? SoftmaxPolicy(UncheckedPolicyQ(mdp, pi, temperature), temperature)  // softmax(Q_τ/τ)
             : GreedyPolicy(UncheckedPolicyQ(mdp, pi, 0.0));                       // greedy(Q^π)
}

MatrixXd TabularJointOperator::FixedPointOfT() const {
  Validate();
  if (update == TabularPolicyUpdate::kExactPolicyIteration) return PolicyIteration(mdp).pi;
  // Soft PI to a certified 1e-9 (a tighter tolerance can sit below the round-off of Q ~ 1/(1−γ)),
  // then polished: soft PI is Newton's method, so a few more steps of T reach its fixed point to
  // round-off; stop when a step no longer shrinks.
  DpOptions options;
  options.tol = 1e-9;
  options.max_iterations = 1000;
  MatrixXd pi = SoftPolicyIteration(mdp, temperature, options).pi;
  double last = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 50; ++k) {
    const MatrixXd next = PolicyUpdate(pi);
    const double step = MaxStateTV(next, pi);
    if (step >= last) break;  // at round-off
    pi = next;
    last = step;
  }
  return pi;
}

MatrixXd TabularJointOperator::Apply(const MatrixXd& pi, const MatrixXd& memory, double eta) const {
  RequireInRange(eta, 0.0, 1.0, "eta");
  const MatrixXd t_pi = PolicyUpdate(pi);                                       // Tπ
  const MatrixXd m_pi = CategoricalMemoryOperator(pi, memory, memory_options);  // M_π[π]
  return (1.0 - eta) * t_pi + eta * m_pi;  // Φ_η π = (1 − η)Tπ + ηM_π[π] (mixture per state)
}

Eigen::VectorXd TabularJointOperator::Value(const MatrixXd& pi) const {
  return update == TabularPolicyUpdate::kSoftPolicyIteration
             ? EvaluateSoftPolicy(mdp, pi, temperature)  // V^π_τ
             : EvaluatePolicy(mdp, pi);                  // V^π
}

MatrixXd SimilarityKernel(const MatrixXd& features, double temperature) {
  RequirePositive(temperature, "temperature");
  RequireFinite(features, "features");
  const Index n = features.rows();
  MatrixXd w(n, n);
  for (Index s = 0; s < n; ++s) {
    for (Index j = 0; j < n;
         ++j)  // κ_Euc(s, j)/τ_r = −‖x_s − x_j‖²/τ_r (eq. 59); max is 0 at j = s
      w(s, j) = std::exp(-(features.row(s) - features.row(j)).squaredNorm() / temperature);
    w.row(s) /= w.row(s).sum();  // eq. 58's softmax over the stored states
  }
  return w;
}

TabularMixingTrace IterateTabularMixing(const TabularJointOperator& phi,
                                        const MatrixXd& pi_star,
                                        const MatrixXd& pi0,
                                        const TabularMemory& memory,
                                        const std::function<double(int)>& eta_schedule,
                                        int steps,
                                        double stop_tol) {
  phi.Validate();
  ValidatePolicy(phi.mdp, pi0, "pi0");
  ValidatePolicy(phi.mdp, memory.initial, "memory.initial");
  if (steps < 0) ThrowInvalid("steps", fmt::format("must be >= 0 (got {})", steps));
  const bool smoothed = memory.kind == TabularMemory::Kind::kSmoothedEma;
  if (memory.kind != TabularMemory::Kind::kFixed) RequireInRange(memory.beta, 0.0, 1.0, "beta");
  if (smoothed) RequireShape(memory.kernel, phi.mdp.S, phi.mdp.S, "kernel");
  TabularMixingTrace trace;
  MatrixXd pi = pi0, ema = memory.initial;
  MatrixXd nu = smoothed ? MatrixXd(memory.kernel * ema) : ema;  // ν_0
  trace.error.push_back(MaxStateTV(pi, pi_star));
  for (int t = 0; t < steps; ++t) {
    const double eta = eta_schedule(t);
    const MatrixXd next = phi.Apply(pi, nu, eta);  // π_{t+1} = Φ_{η_t} π_t with memory ν_t
    trace.eta.push_back(eta);
    trace.last_step = MaxStateTV(next, pi);
    pi = next;
    double memory_step = 0.0;
    if (memory.kind != TabularMemory::Kind::kFixed) {
      const MatrixXd ema_next = (1.0 - memory.beta) * ema + memory.beta * pi;  // e_{t+1}
      memory_step = MaxStateTV(ema_next, ema);
      ema = ema_next;
      nu = smoothed ? MatrixXd(memory.kernel * ema) : ema;  // ν_{t+1} = W e_{t+1} or e_{t+1}
    }
    trace.error.push_back(MaxStateTV(pi, pi_star));
    trace.steps = t + 1;
    if (stop_tol > 0.0 && trace.last_step <= stop_tol && memory_step <= stop_tol) break;
  }
  trace.last = pi;
  trace.memory = nu;
  return trace;
}

}  // namespace mnemo::theory
