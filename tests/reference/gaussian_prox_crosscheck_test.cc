// Cross-check of the Wasserstein–KL prox (eq. 15 forward, App. C reverse) against two general
// optimisers used as oracles: NLopt LD_LBFGS with a hand-written gradient, and Ceres'
// GradientProblemSolver with automatic differentiation. Both minimise the same objective,
//   Σ_j (m_j − m_h,j)² + (s_j − s_h,j)² + ρ KL_j,   over x = (m_1, log s_1, …, m_d, log s_d),
// written here independently of the library. The closed form (forward) and the root find
// (reverse, global) must be at least as good as the optimisers, and agree with them on the
// minimiser; the optimisers are multi-started in the reverse direction, which is not convex.
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <stdexcept>
#include <vector>

#include "core/rng.h"
#include "reference/gaussian_prox.h"

namespace mnemo {
namespace {

// One coordinate's data: π^hist = N(m_h, s_h²), π_anchor = N(m_a, s_a²).
struct Coord {
  double m_h, s_h, m_a, s_a;
};

struct Problem {
  std::vector<Coord> coords;
  double rho;
  ProxKL direction;

  DiagGaussian Hist() const {
    DiagGaussian g{Eigen::VectorXd(Dim()), Eigen::VectorXd(Dim())};
    for (int j = 0; j < Dim(); ++j) {
      g.mean(j) = coords[j].m_h;
      g.std(j) = coords[j].s_h;
    }
    return g;
  }
  DiagGaussian Anchor() const {
    DiagGaussian g{Eigen::VectorXd(Dim()), Eigen::VectorXd(Dim())};
    for (int j = 0; j < Dim(); ++j) {
      g.mean(j) = coords[j].m_a;
      g.std(j) = coords[j].s_a;
    }
    return g;
  }
  int Dim() const { return static_cast<int>(coords.size()); }
};

// The objective in (m, t = log s), for double and for ceres::Jet.
template <typename T>
T ObjectiveT(const Problem& p, const T* x) {
  using std::exp;
  using std::log;
  T f(0.0);
  for (int j = 0; j < p.Dim(); ++j) {
    const Coord& c = p.coords[j];
    const T m = x[2 * j], t = x[2 * j + 1], s = exp(t);
    const T w2 = (m - c.m_h) * (m - c.m_h) + (s - c.s_h) * (s - c.s_h);  // W_2² term
    T kl;
    if (p.direction == ProxKL::kForward) {  // KL(π ‖ anchor)
      kl = log(c.s_a) - t + (s * s + (m - c.m_a) * (m - c.m_a)) / (2.0 * c.s_a * c.s_a) - 0.5;
    } else {  // KL(anchor ‖ π)
      kl = t - log(c.s_a) + (c.s_a * c.s_a + (c.m_a - m) * (c.m_a - m)) / (2.0 * s * s) - 0.5;
    }
    f += w2 + p.rho * kl;
  }
  return f;
}

// The gradient by hand, for NLopt: ∂f/∂m and ∂f/∂t = s ∂f/∂s.
void GradientByHand(const Problem& p, const double* x, double* grad) {
  for (int j = 0; j < p.Dim(); ++j) {
    const Coord& c = p.coords[j];
    const double m = x[2 * j], s = std::exp(x[2 * j + 1]);
    double dkl_dm, dkl_ds;
    if (p.direction == ProxKL::kForward) {
      dkl_dm = (m - c.m_a) / (c.s_a * c.s_a);
      dkl_ds = -1.0 / s + s / (c.s_a * c.s_a);
    } else {
      dkl_dm = (m - c.m_a) / (s * s);
      dkl_ds = 1.0 / s - (c.s_a * c.s_a + (m - c.m_a) * (m - c.m_a)) / (s * s * s);
    }
    grad[2 * j] = 2.0 * (m - c.m_h) + p.rho * dkl_dm;
    grad[2 * j + 1] = s * (2.0 * (s - c.s_h) + p.rho * dkl_ds);
  }
}

struct Solution {
  std::vector<double> x;
  double f = std::numeric_limits<double>::infinity();
};

// NLopt's view of a Problem: the objective and gradient, and the best point evaluated so far
// (LBFGS's line search can step to huge log s where f overflows, which NLopt reports as a generic
// failure; the best evaluated point is then still a valid answer of the oracle).
struct NloptData {
  const Problem* p;
  Solution best;
};

double NloptObjective(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  NloptData& d = *static_cast<NloptData*>(data);
  if (!grad.empty()) GradientByHand(*d.p, x.data(), grad.data());
  const double f = ObjectiveT(*d.p, x.data());
  if (f < d.best.f) d.best = {x, f};
  return f;
}

Solution SolveNlopt(const Problem& p, std::vector<double> x) {
  nlopt::opt opt(nlopt::LD_LBFGS, static_cast<unsigned>(x.size()));
  NloptData data{&p, {}};
  opt.set_min_objective(NloptObjective, &data);
  opt.set_xtol_rel(1e-14);
  opt.set_ftol_rel(1e-16);
  opt.set_maxeval(20000);
  double f = 0.0;
  try {
    opt.optimize(x, f);
  } catch (const nlopt::roundoff_limited&) {
    // Tolerances below what rounding allows: the best point is kept (libraries.md §4).
  } catch (const std::runtime_error&) {
    // NLOPT_FAILURE, e.g. after an overflowing line-search step: the best point is kept.
  }
  return data.best;
}

template <int N>
struct CeresFunctor {
  const Problem* p;
  template <typename T>
  bool operator()(const T* x, T* cost) const {
    cost[0] = ObjectiveT(*p, x);
    return true;
  }
};

template <int N>
Solution SolveCeres(const Problem& p, std::vector<double> x) {
  ceres::GradientProblem problem(
      new ceres::AutoDiffFirstOrderFunction<CeresFunctor<N>, N>(new CeresFunctor<N>{&p}));
  ceres::GradientProblemSolver::Options options;
  options.function_tolerance = 1e-15;
  options.gradient_tolerance = 1e-12;
  options.parameter_tolerance = 1e-14;
  options.max_num_iterations = 500;
  options.logging_type = ceres::SILENT;
  ceres::GradientProblemSolver::Summary summary;
  ceres::Solve(options, problem, x.data(), &summary);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  return {x, ObjectiveT(p, x.data())};
}

template <int N>
Solution SolveCeresChecked(const Problem& p, const std::vector<double>& x0) {
  static_assert(N % 2 == 0);
  EXPECT_EQ(static_cast<int>(x0.size()), N);
  return SolveCeres<N>(p, x0);
}

Solution Better(Solution a, const Solution& b) {
  return b.f < a.f ? b : a;
}

std::vector<double> Start(const Problem& p, const std::vector<std::pair<double, double>>& ms) {
  std::vector<double> x;
  for (int j = 0; j < p.Dim(); ++j) {
    x.push_back(ms[j].first);
    x.push_back(std::log(ms[j].second));
  }
  return x;
}

// Starts: hist, anchor, the two cross pairings, and a geometric sweep of s at the hist mean
// (m*(s) lies between m_h and m_a, so s is the variable whose basins matter).
std::vector<std::vector<double>> Starts(const Problem& p, int sweep) {
  std::vector<std::vector<double>> starts;
  const auto per = [&](auto pick) {
    std::vector<std::pair<double, double>> ms;
    for (const Coord& c : p.coords) ms.push_back(pick(c));
    return Start(p, ms);
  };
  starts.push_back(per([](const Coord& c) { return std::pair{c.m_h, c.s_h}; }));
  starts.push_back(per([](const Coord& c) { return std::pair{c.m_a, c.s_a}; }));
  starts.push_back(per([](const Coord& c) { return std::pair{c.m_h, c.s_a}; }));
  starts.push_back(per([](const Coord& c) { return std::pair{c.m_a, c.s_h}; }));
  for (int k = 0; k < sweep; ++k) {
    const double u = (k + 0.5) / sweep;
    starts.push_back(per([&](const Coord& c) {
      const double lo = 0.5 * std::min(c.s_h, c.s_a);
      const double hi = 2.0 * (std::max(c.s_h, c.s_a) + std::abs(c.m_h - c.m_a) + 1.0);
      return std::pair{0.5 * (c.m_h + c.m_a), lo * std::pow(hi / lo, u)};
    }));
  }
  return starts;
}

Coord RandomCoord(Rng& rng, double mean_spread) {
  return {mean_spread * rng.Normal(), std::pow(10.0, 3.0 * rng.Uniform01() - 2.0),
          mean_spread * rng.Normal(), std::pow(10.0, 3.0 * rng.Uniform01() - 2.0)};
}

double GaussianProxCrosscheckRandomRho(Rng& rng) {
  return std::pow(10.0, 4.0 * rng.Uniform01() - 2.0);
}

// Compares the library's answer with an oracle's: objective no worse (up to rounding of f) and,
// when `agree`, the same minimiser in (m, s) to 1e-6 (relative to the scale of s).
void ExpectMatches(const Problem& p,
                   const GaussianProxResult& r,
                   const Solution& oracle,
                   const char* name,
                   bool agree) {
  // The library's objective at its own π*, recomputed by this file's formula.
  std::vector<double> x_ref;
  for (int j = 0; j < p.Dim(); ++j) {
    x_ref.push_back(r.minimiser.mean(j));
    x_ref.push_back(std::log(r.minimiser.std(j)));
  }
  const double f_ref = ObjectiveT(p, x_ref.data());
  EXPECT_NEAR(f_ref, r.objective, 1e-12 * (1.0 + std::abs(f_ref)));
  EXPECT_LE(f_ref, oracle.f + 1e-13 * (1.0 + std::abs(oracle.f)))
      << name << " " << ToString(p.direction) << " rho " << p.rho;
  if (!agree) return;
  for (int j = 0; j < p.Dim(); ++j) {
    const double s = r.minimiser.std(j), s_oracle = std::exp(oracle.x[2 * j + 1]);
    EXPECT_NEAR(r.minimiser.mean(j), oracle.x[2 * j], 1e-6 * std::max(1.0, s))
        << name << " " << ToString(p.direction) << " coordinate " << j << " rho " << p.rho;
    EXPECT_NEAR(s, s_oracle, 1e-6 * std::max(1.0, s))
        << name << " " << ToString(p.direction) << " coordinate " << j << " rho " << p.rho;
  }
}

TEST(GaussianProxCrosscheck, HandGradientMatchesAutodiff) {
  Rng rng(51);
  for (ProxKL dir : {ProxKL::kForward, ProxKL::kReverse}) {
    for (int trial = 0; trial < 50; ++trial) {
      const Problem p{{RandomCoord(rng, 2.0), RandomCoord(rng, 2.0)},
                      GaussianProxCrosscheckRandomRho(rng),
                      dir};
      std::array<double, 4> x{rng.Normal(), rng.Normal(), rng.Normal(), rng.Normal()};
      std::array<ceres::Jet<double, 4>, 4> xj;
      for (int k = 0; k < 4; ++k) xj[k] = ceres::Jet<double, 4>(x[k], k);
      const ceres::Jet<double, 4> fj = ObjectiveT(p, xj.data());
      std::array<double, 4> grad;
      GradientByHand(p, x.data(), grad.data());
      for (int k = 0; k < 4; ++k) EXPECT_NEAR(grad[k], fj.v[k], 1e-10 * (1.0 + std::abs(fj.v[k])));
    }
  }
}

TEST(GaussianProxCrosscheck, ForwardClosedFormMatchesOptimisers) {
  Rng rng(52);
  for (int trial = 0; trial < 200; ++trial) {
    Problem p{{}, GaussianProxCrosscheckRandomRho(rng), ProxKL::kForward};
    for (int j = 0; j < 3; ++j) p.coords.push_back(RandomCoord(rng, 2.0));
    const GaussianProxResult r = GaussianProx(p.Hist(), p.Anchor(), p.rho, p.direction);
    // Strictly convex: one start (the history) is enough.
    const std::vector<double> x0 = Starts(p, 0).front();
    ExpectMatches(p, r, SolveNlopt(p, x0), "nlopt", true);
    ExpectMatches(p, r, SolveCeresChecked<6>(p, x0), "ceres", true);
  }
}

// Multi-started oracles for one reverse instance; returns the best of all starts.
template <int N>
std::pair<Solution, Solution> MultiStart(const Problem& p, int sweep) {
  Solution best_nlopt, best_ceres;
  for (const std::vector<double>& x0 : Starts(p, sweep)) {
    best_nlopt = Better(best_nlopt, SolveNlopt(p, x0));
    best_ceres = Better(best_ceres, SolveCeresChecked<N>(p, x0));
  }
  return {best_nlopt, best_ceres};
}

TEST(GaussianProxCrosscheck, ReverseRootFindMatchesMultiStartedOptimisers) {
  Rng rng(53);
  int disagreements_resolved_in_our_favour = 0;
  for (int trial = 0; trial < 300; ++trial) {
    // Means spread widely so that many instances have two local minima (δ = m_h − m_a large).
    const Problem p{{RandomCoord(rng, trial % 2 == 0 ? 2.0 : 8.0)},
                    GaussianProxCrosscheckRandomRho(rng),
                    ProxKL::kReverse};
    const GaussianProxResult r = GaussianProx(p.Hist(), p.Anchor(), p.rho, p.direction);
    const auto [nlopt_best, ceres_best] = MultiStart<2>(p, 8);
    ExpectMatches(p, r, nlopt_best, "nlopt", true);
    ExpectMatches(p, r, ceres_best, "ceres", true);
    // Single local runs from the history or the anchor: never better than the root find.
    for (const std::vector<double>& x0 : Starts(p, 0)) {
      const Solution local = SolveNlopt(p, x0);
      ExpectMatches(p, r, local, "nlopt single start", false);
      if (local.f > r.objective + 1e-6 * (1.0 + r.objective))
        ++disagreements_resolved_in_our_favour;
    }
  }
  // Some single-start local searches end in the wrong basin: the multi-start is necessary.
  EXPECT_GT(disagreements_resolved_in_our_favour, 0);
}

TEST(GaussianProxCrosscheck, ReverseRootFindIsNoWorseInSeveralDimensions) {
  // In d = 3 the optimisers' starts cover only some of the basin combinations, so only "no worse"
  // is asserted; where an oracle reaches our objective it must also reach our minimiser.
  Rng rng(54);
  for (int trial = 0; trial < 60; ++trial) {
    Problem p{{}, GaussianProxCrosscheckRandomRho(rng), ProxKL::kReverse};
    for (int j = 0; j < 3; ++j) p.coords.push_back(RandomCoord(rng, 4.0));
    const GaussianProxResult r = GaussianProx(p.Hist(), p.Anchor(), p.rho, p.direction);
    const auto [nlopt_best, ceres_best] = MultiStart<6>(p, 6);
    for (const Solution* s : {&nlopt_best, &ceres_best}) {
      const bool same_basin = s->f <= r.objective + 1e-9 * (1.0 + r.objective);
      ExpectMatches(p, r, *s, s == &nlopt_best ? "nlopt" : "ceres", same_basin);
    }
  }
}

}  // namespace
}  // namespace mnemo
