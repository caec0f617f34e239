// Audit of the abstract's claim about the stochastic-policy operator:
//   "in the stochastic case we prove that the Wasserstein–KL alignment operator is a
//    pseudo-contraction that preserves the optimal Bellman fixed point".
// The operator is App. C's Φ_η = (1 − η)T + ηM_π (M_π the Wasserstein–KL prox toward the memory
// ν, T the policy-update operator of (B6) with fixed point π*). "Preserves the fixed point" is read
// as an operator property, Φ_η π* = π* (for η = 1 this is M_π[π*] = π*), for each KL direction;
// "pseudo-contraction" as Lemma C.2's modulus (1 − η)γ_T + η/(1 + λ). Also reported, not part of
// the verdict: the iteration-level reading (π_{t+1} = Φ_{η_t}π_t → π* for η_t → 0, Theorem C.3)
// and the consistent memory ν = π*.
//
// Why Φ_η π* ≠ π* for ν ≠ π*: W̄₂(Φ_η π*, π*) = η W̄₂(M_π[π*], π*) (interpolation reading), and
// M_π[π*] = π* would need the gradient of W₂²(·, ν) + λ KL at π' = π* to vanish; the KL term is
// stationary there (its minimum), so it would need ∇W₂²(π*, ν) = 2(π* − ν) = 0 in (μ, σ).
//
// Tabular readings (issue 15), on random finite MDPs (S·A from 4 to 32, 80 deep; γ up to 0.99) with
// T = soft policy iteration (τ = 0.1) or exact policy iteration and M_π the categorical prox of
// theory/categorical_memory_operator.h (W₂² = c·TV on the action set, solved exactly): Φ_η π* = π*
// for constant η and ν ≠ π* (with the bias and value loss of the limit π_η), greedy-action flips
// under a memory on the worst action (smallest η, and a shrunk witness: the smallest MDP that
// flips), memories built from the agent's own iterates (an EMA at the same state; the same EMA
// retrieved across states with eq. 58's kernel), and decaying η_t → 0 (rate, Σ η_t = ∞ or not).
// They draw from their own stream (claim_seed::kFixedPointTabular).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "core/rng.h"
#include "reference/gaussian_prox.h"
#include "theory/appendix_c_common.h"
#include "theory/categorical_memory_operator.h"
#include "theory/claim.h"
#include "theory/claim_seed.h"
#include "theory/gaussian_policy_family.h"
#include "theory/memory_operator.h"
#include "theory/tabular_mdp.h"

namespace mnemo::theory {
namespace {

using appendix_c::OneState;
using appendix_c::PolicyJson;
using appendix_c::Violates;

// "Φπ* = π*" is violated when W̄₂(Φπ*, π*) exceeds this fraction of the policies' scale
// (1 + W̄₂(ν, π*)): the prox is accurate to ~1e-15 relative.
constexpr double kFixedPointTolerance = 1e-9;

struct FixedPointCase {
  GaussianPolicyTable target;  // π*
  double gamma_t;              // γ_T
  GaussianPolicyTable memory;  // ν
  double lambda, eta;
};

double FixedPointGap(const FixedPointCase& c, ProxKL direction, GaussianPolicyTable* phi_star) {
  const JointOperator phi{TargetContraction(c.target, c.gamma_t), c.memory, c.lambda, direction};
  *phi_star = phi.Apply(c.target, c.eta);       // Φ_η π*
  return StateAveragedW2(*phi_star, c.target);  // W̄₂(Φ_η π*, π*)
}

std::vector<FixedPointCase> BuildFixedPointCases(const AuditContext& context, Rng& rng) {
  std::vector<FixedPointCase> cases;
  const int n = context.Cases(40, 400);
  for (const double lambda : appendix_c::kLambdaGrid)
    for (int k = 0; k < n; ++k) {
      FixedPointCase c{RandomGaussianPolicyTable(3, 2, rng), 0.99 * rng.Uniform01(),
                       RandomGaussianPolicyTable(3, 2, rng), lambda, 1.0 - rng.Uniform01()};
      if (k == 0) c.eta = 1.0;  // Φ_1 = M_π: M_π[π*] = π*?
      if (k == 1) {
        // A memory close to π* (ν = π* + 1e-3 noise): the gap is small but still η·O(1e-3).
        c.memory = c.target;
        for (Eigen::Index s = 0; s < 3; ++s)
          for (Eigen::Index j = 0; j < 2; ++j) c.memory.mean(s, j) += 1e-3 * rng.Normal();
      }
      cases.push_back(std::move(c));
    }
  return cases;
}

ReadingReport AuditOperatorReading(ProxKL direction, const std::vector<FixedPointCase>& cases) {
  ReadingReport r;
  r.name = fmt::format("Φ_η π* = π* for constant η ∈ (0, 1], ν ≠ π*, {} KL ({})",
                       ToString(direction), direction == ProxKL::kReverse ? "App. C" : "eq. 15");
  int violations = 0;
  double least_gap = std::numeric_limits<double>::infinity();
  // The clean case first: π* = N(0, 1), ν = N(1, 1), γ_T = 0.8, λ = 1, η = 0.5 (forward: M_π[π*]
  // = N(2/3, 1), so W̄₂(Φπ*, π*) = 1/3 exactly), then the random ones.
  std::vector<FixedPointCase> all = {{OneState(0.0, 1.0), 0.8, OneState(1.0, 1.0), 1.0, 0.5}};
  all.insert(all.end(), cases.begin(), cases.end());
  for (const FixedPointCase& c : all) {
    GaussianPolicyTable phi_star;
    const double gap = FixedPointGap(c, direction, &phi_star);
    const double scale = 1.0 + StateAveragedW2(c.memory, c.target);
    least_gap = std::min(least_gap, gap / scale);
    if (gap > kFixedPointTolerance * scale) {
      ++violations;
      if (!r.counterexample) {
        Witness w;
        w.values = {{"kl", ToString(direction)},
                    {"lambda_prox", c.lambda},
                    {"gamma_T", c.gamma_t},
                    {"eta", c.eta},
                    {"eps_retrieval", 0.0},
                    {"state_distribution", "uniform"},
                    {"pi_star", PolicyJson(c.target)},
                    {"memory_nu", PolicyJson(c.memory)},
                    {"Phi_pi_star", PolicyJson(phi_star)},
                    {"tolerance", kFixedPointTolerance * scale}};
        w.lhs = gap;
        w.rhs = 0.0;
        w.relation = "=";
        w.note =
            "lhs = W̄₂(Φ_η π*, π*) with Φ_η π* = (1−η)Tπ* + ηM_π[π*] = (1−η)π* + ηM_π[π*] in the "
            "parameters; the claim needs 0 (Tπ* = π*)";
        r.counterexample = w;
      }
    }
  }
  r.verdict = violations > 0 ? Verdict::kRefuted : Verdict::kHolds;
  r.evidence = fmt::format(
      "clean case + {} random (π*, ν, λ, η), 3 states x 2-D (η = 1, i.e. M_π alone, and ν within "
      "1e-3 of π* included): {} have W̄₂(Φ_η π*, π*) > {:g}·(1 + W̄₂(ν, π*)); least gap/(1 + "
      "W̄₂(ν,π*)) = "
      "{:.3g}",
      cases.size(), violations, kFixedPointTolerance, least_gap);
  return r;
}

// Lemma C.2's modulus on the clean mean-shift instance (also audited in claim_c2.cc).
ReadingReport AuditPseudoContraction() {
  ReadingReport r;
  r.name = "pseudo-contraction with Lemma C.2's modulus (1−η)γ_T + η/(1+λ), reverse KL";
  const double gamma_t = 0.5, lambda = 10.0, eta = 0.5;
  const JointOperator phi{TargetContraction(OneState(0.0, 1.0), gamma_t), OneState(0.5, 0.7),
                          lambda, ProxKL::kReverse};
  const GaussianPolicyTable pi = OneState(0.0, 1.0), pi_prime = OneState(1.0, 1.0);
  const double lhs = StateAveragedW2(phi.Apply(pi, eta), phi.Apply(pi_prime, eta));
  const double rhs = ((1.0 - eta) * gamma_t + eta / (1.0 + lambda)) * StateAveragedW2(pi, pi_prime);
  r.verdict = Violates(lhs, rhs) ? Verdict::kRefuted : Verdict::kHolds;
  if (r.verdict == Verdict::kRefuted) {
    Witness w;
    w.values = {{"kl", "reverse"},
                {"lambda_prox", lambda},
                {"gamma_T", gamma_t},
                {"eta", eta},
                {"pi_star", PolicyJson(phi.policy_operator.target())},
                {"memory_nu", PolicyJson(phi.memory)},
                {"pi", PolicyJson(pi)},
                {"pi_prime", PolicyJson(pi_prime)}};
    w.lhs = lhs;
    w.rhs = rhs;
    w.relation = "<=";
    w.note = "lhs = W̄₂(Φπ, Φπ') (interpolation reading); rhs = [(1−η)γ_T + η/(1+λ)] W̄₂(π, π')";
    r.counterexample = w;
  }
  r.evidence = fmt::format(
      "π = N(0,1), π' = N(1,1), ν = N(0.5,0.7²), γ_T = 0.5, λ = 10, η = 0.5: "
      "W̄₂(Φπ,Φπ') = {:.6g} vs bound {:.6g}",
      lhs, rhs);
  return r;
}

// Not in the verdict: the memory consistent with π* (ν = π*) keeps π* fixed, both KL.
ReadingReport AuditConsistentMemory(const std::vector<FixedPointCase>& cases) {
  ReadingReport r;
  r.name = "consistent memory ν = π*: Φ_η π* = π* (both KL)";
  double worst = 0.0;
  for (const ProxKL direction : {ProxKL::kReverse, ProxKL::kForward})
    for (const FixedPointCase& c : cases) {
      FixedPointCase consistent = c;
      consistent.memory = c.target;  // ν = π*
      GaussianPolicyTable phi_star;
      worst = std::max(worst, FixedPointGap(consistent, direction, &phi_star));
    }
  r.verdict = worst <= kFixedPointTolerance ? Verdict::kHolds : Verdict::kRefuted;
  r.evidence = fmt::format("{} cases x 2 KL: max W̄₂(Φ_η π*, π*) = {:.3g}", cases.size(), worst);
  return r;
}

// Not in the verdict: the iteration-level reading (Theorem C.3) and the Θ(η) offset of the fixed
// point of Φ_η for constant η.
ReadingReport AuditAsymptotic(const AuditContext& context, Rng& rng) {
  ReadingReport r;
  r.name = "iteration-level: π_{t+1} = Φ_{η_t}π_t → π* (η_t = (t+1)^-0.7), reverse KL";
  const JointOperator phi{TargetContraction(RandomGaussianPolicyTable(3, 2, rng), 0.8),
                          RandomGaussianPolicyTable(3, 2, rng), 1.0, ProxKL::kReverse};
  const GaussianPolicyTable pi0 = RandomGaussianPolicyTable(3, 2, rng, 3.0, 2.0);
  const int steps = context.Cases(10000, 100000);
  const JointIterationTrace diminishing = IterateJointOperator(
      phi, pi0, [](int t) { return std::pow(t + 1.0, -0.7); }, steps);
  const double b =
      *std::max_element(diminishing.memory_distance.begin(), diminishing.memory_distance.end());
  // e_T ≤ U_T with U_{t+1} = (1 − η_t)γ_T U_t + η_t B (the triangle-inequality recursion).
  double u = diminishing.error[0];
  for (int t = 0; t < steps; ++t) u = (1.0 - diminishing.eta[t]) * 0.8 * u + diminishing.eta[t] * b;
  // Constant η = 0.1: the limit of Φ_η stays at a positive distance from π*.
  const JointIterationTrace constant = IterateJointOperator(
      phi, pi0, [](int) { return 0.1; }, 400);
  const bool converges = !Violates(diminishing.error.back(), u);
  r.verdict = converges ? Verdict::kHolds : Verdict::kRefuted;
  r.evidence = fmt::format(
      "{} steps: e_0 = {:.4g} → e_T = {:.4g} ≤ U_T = {:.4g} (→ 0 as η_t → 0); with constant η = "
      "0.1 the iterates settle at W̄₂ = {:.4g} from π*",
      steps, diminishing.error[0], diminishing.error.back(), u, constant.error.back());
  return r;
}

// --- Tabular readings (issue 15): random finite MDPs, T = soft or exact policy iteration, M_π the
// categorical prox of theory/categorical_memory_operator.h (W₂² = c·TV on the action set, c = 1).

// "Φ_η π* = π*" (and "the limit is π*") counts as violated above this max_s TV: T's fixed point is
// polished to ~1e-15 and M_π is exact to round-off.
constexpr double kTabularTolerance = 1e-9;
constexpr double kTabularTemperature = 0.1;  // τ of soft PI
constexpr int kTabularLimitSteps = 3000;     // cap on the iterations to the limit π_η
constexpr double kTabularStopTol = 1e-14;    // max_s TV between iterates at the limit

struct TabularCase {
  TabularMdp mdp;
  Eigen::MatrixXd memory;  // ν (fixed) or ν_0
};

// The sizes (S, A) and discounts of the sweep: S·A from 4 to 32 (to 80 at the deep depth), γ up
// to 0.99.
std::vector<TabularCase> BuildTabularCases(const AuditContext& context, Rng& rng) {
  std::vector<TabularCase> cases;
  const int per = context.Cases(1, 3);
  for (const auto& [S, A] : {std::pair{2, 2}, {4, 3}, {8, 4}, {16, 5}})
    for (const double gamma : {0.5, 0.9, 0.99})
      for (int k = 0; k < per; ++k) {
        if (S == 16 && context.depth == Depth::kDefault) continue;  // (16, 5): deep only
        TabularCase c{RandomTabularMdp(S, A, gamma, rng), {}};
        c.memory = RandomPolicy(c.mdp, rng);  // ν ≠ π* (Dirichlet rows)
        cases.push_back(std::move(c));
      }
  return cases;
}

nlohmann::json FixedPointMdpJson(const TabularMdp& mdp) {
  return {{"S", mdp.S},
          {"A", mdp.A},
          {"gamma", mdp.gamma},
          {"P", appendix_c::MatrixJson(mdp.P)},
          {"r", appendix_c::MatrixJson(mdp.r)},
          {"P_layout", "row s*A + a is P(.|s, a)"}};
}

TabularJointOperator MakeTabularPhi(const TabularMdp& mdp,
                                    TabularPolicyUpdate update,
                                    double lambda,
                                    CategoricalKL direction) {
  TabularJointOperator phi;
  phi.mdp = mdp;
  phi.update = update;
  phi.temperature = kTabularTemperature;
  phi.memory_options.lambda_prox = lambda;
  phi.memory_options.cost = 1.0;
  phi.memory_options.direction = direction;
  return phi;
}

// The limit π_η of π_{t+1} = Φ_η π_t from π_0 = π* with the fixed memory ν.
TabularMixingTrace TabularLimit(const TabularJointOperator& phi,
                                const Eigen::MatrixXd& pi_star,
                                const Eigen::MatrixXd& memory,
                                double eta) {
  TabularMemory fixed;
  fixed.initial = memory;
  return IterateTabularMixing(
      phi, pi_star, pi_star, fixed, [eta](int) { return eta; }, kTabularLimitSteps,
      kTabularStopTol);
}

double TabularValueLoss(const TabularJointOperator& phi,
                        const Eigen::MatrixXd& pi_star,
                        const Eigen::MatrixXd& pi) {
  return (phi.Value(pi_star) - phi.Value(pi)).cwiseAbs().maxCoeff();  // ‖V* − V^π‖∞
}

Witness TabularFixedPointWitness(const TabularJointOperator& phi,
                                 const Eigen::MatrixXd& pi_star,
                                 const Eigen::MatrixXd& memory,
                                 double eta,
                                 const Eigen::MatrixXd& phi_star,
                                 const TabularMixingTrace& limit,
                                 double gap) {
  Witness w;
  w.values = {{"mdp", FixedPointMdpJson(phi.mdp)},
              {"policy_update", ToString(phi.update)},
              {"temperature", phi.temperature},
              {"kl", ToString(phi.memory_options.direction)},
              {"lambda_prox", phi.memory_options.lambda_prox},
              {"transport_cost_c", phi.memory_options.cost},
              {"eta", eta},
              {"memory_nu", appendix_c::MatrixJson(memory)},
              {"pi_star", appendix_c::MatrixJson(pi_star)},
              {"Phi_pi_star", appendix_c::MatrixJson(phi_star)},
              {"limit_pi_eta", appendix_c::MatrixJson(limit.last)},
              {"limit_steps", limit.steps},
              {"bias_max_tv", limit.error.back()},
              {"value_loss", TabularValueLoss(phi, pi_star, limit.last)},
              {"tolerance", kTabularTolerance}};
  w.lhs = gap;
  w.rhs = 0.0;
  w.relation = "=";
  w.note =
      "lhs = max_s TV(Φ_η π*(·|s), π*(·|s)) with Φ_η π* = (1−η)Tπ* + ηM_π[π*] = (1−η)π* + "
      "ηM_π[π*] (mixture per state), M_π[π*](·|s) = argmin_p c·TV(p, ν(·|s)) + λ KL(π*(·|s) ‖ p) "
      "(reverse) or + λ KL(p ‖ π*(·|s)) (forward); the claim needs 0. bias_max_tv and value_loss "
      "(‖V* − V^{π_η}‖∞ in T's own value, soft for soft-PI) are those of the limit π_η of Φ_η from "
      "π_0 = π*";
  return w;
}

// Constant mixing, fixed ν ≠ π*: Φ_η π* = π*? and the bias and value loss of the limit π_η.
ReadingReport AuditTabularConstantMixing(const AuditContext& context,
                                         const std::vector<TabularCase>& cases,
                                         TabularPolicyUpdate update,
                                         CategoricalKL direction) {
  ReadingReport r;
  r.name = fmt::format(
      "tabular: Φ_η π* = π* for constant η, ν ≠ π*, T = {}{}, categorical M_π, {} KL ({})",
      ToString(update),
      update == TabularPolicyUpdate::kSoftPolicyIteration
          ? fmt::format(" (τ = {:g})", kTabularTemperature)
          : std::string(),
      ToString(direction), direction == CategoricalKL::kReverse ? "App. C" : "eq. 15");
  int n = 0, violations = 0, preserved = 0, unconverged = 0, limits = 0;
  double max_bias = 0.0, max_loss = 0.0, min_gap = std::numeric_limits<double>::infinity();
  double max_formula_error = 0.0;  // exact PI: |gap − η max_s(1 − min(1, max(ν_a*, λ/c)))|
  int preserved_high_lambda = 0, high_lambda = 0;
  for (const TabularCase& c : cases) {
    const Eigen::MatrixXd pi_star = MakeTabularPhi(c.mdp, update, 1.0, direction).FixedPointOfT();
    for (const double lambda : appendix_c::kLambdaGrid) {
      const TabularJointOperator phi = MakeTabularPhi(c.mdp, update, lambda, direction);
      for (const double eta : {0.1, 0.5, 1.0}) {
        ++n;
        const Eigen::MatrixXd phi_star = phi.Apply(pi_star, c.memory, eta);  // Φ_η π*
        const double gap = MaxStateTV(phi_star, pi_star);
        if (update == TabularPolicyUpdate::kExactPolicyIteration) {
          // (R2): TV(M[δ_a*], δ_a*) = 1 − min(1, max(ν_a*, λ/c)) per state, times η.
          double predicted = 0.0;
          for (Eigen::Index s = 0; s < c.mdp.S; ++s) {
            Eigen::Index a_star = 0;
            pi_star.row(s).maxCoeff(&a_star);
            predicted = std::max(predicted,
                                 1.0 - std::min(1.0, std::max(c.memory(s, a_star), lambda / 1.0)));
          }
          max_formula_error = std::max(max_formula_error, std::abs(gap - eta * predicted));
          if (lambda >= 1.0) {
            ++high_lambda;
            if (gap <= kTabularTolerance) ++preserved_high_lambda;
          }
        }
        min_gap = std::min(min_gap, gap);
        if (gap <= kTabularTolerance) ++preserved;
        TabularMixingTrace limit;
        // Φ_1 = M_π alone has no T, so no "limit near π*" to speak of; at the default depth the
        // limits are computed for λ ∈ {0.1, 10} only (the gaps for all λ).
        const bool with_limit =
            eta < 1.0 && (context.depth == Depth::kDeep || lambda == 0.1 || lambda == 10.0);
        if (with_limit) {
          limit = TabularLimit(phi, pi_star, c.memory, eta);
          ++limits;
          if (limit.last_step > 1e-10) ++unconverged;
          max_bias = std::max(max_bias, limit.error.back());
          max_loss = std::max(max_loss, TabularValueLoss(phi, pi_star, limit.last));
        }
        if (gap > kTabularTolerance) {
          ++violations;
          // The witness: the first violation on the smallest MDP, at η < 1 (so it has a limit).
          if (!r.counterexample && with_limit)
            r.counterexample =
                TabularFixedPointWitness(phi, pi_star, c.memory, eta, phi_star, limit, gap);
        }
      }
    }
  }
  r.verdict = violations > 0 ? Verdict::kRefuted : Verdict::kHolds;
  r.evidence = fmt::format(
      "{} cases ({} random MDPs, S·A from 4 to {}, γ ∈ {{0.5, 0.9, 0.99}}; λ ∈ {{0.01, …, 100}}; "
      "η ∈ {{0.1, 0.5, 1}}): {} have max_s TV(Φ_η π*, π*) > {:g}, {} keep π* (least gap {:.3g}); "
      "{} limits π_η of Φ_η from π* (η < 1): max bias max_s TV(π_η, π*) = {:.4g}, max value loss "
      "‖V* − V^{{π_η}}‖∞ = {:.4g}{}",
      n, cases.size(), context.depth == Depth::kDeep ? 80 : 32, violations, kTabularTolerance,
      preserved, min_gap, limits, max_bias, max_loss,
      unconverged > 0 ? fmt::format(", {} limits not converged", unconverged) : std::string());
  if (update == TabularPolicyUpdate::kExactPolicyIteration)
    r.evidence += fmt::format(
        "; π* deterministic: gap = η·max_s(1 − min(1, max(ν(a*|s), λ/c))) (eq. R2) to {:.2g}, "
        "and π* is kept in {}/{} cases with λ ≥ c = 1",
        max_formula_error, preserved_high_lambda, high_lambda);
  return r;
}

// ν concentrated on the worst action b(s) = argmin_a Q*(s, a): ν = (1 − δ)δ_b + δ·uniform.
Eigen::MatrixXd BadActionMemory(const TabularMdp& mdp, double spread) {
  const Eigen::MatrixXd q_star = PolicyIteration(mdp).Q;
  Eigen::MatrixXd nu = Eigen::MatrixXd::Constant(mdp.S, mdp.A, spread / double(mdp.A));
  for (Eigen::Index s = 0; s < mdp.S; ++s) {
    Eigen::Index worst = 0;
    q_star.row(s).minCoeff(&worst);
    nu(s, worst) += 1.0 - spread;
  }
  return nu;
}

// The states where argmax_a π(a|s) differs from argmax_a π*(a|s) (lowest index on ties).
std::vector<int> FlippedStates(const Eigen::MatrixXd& pi, const Eigen::MatrixXd& pi_star) {
  const Eigen::VectorXi a = GreedyActions(pi), a_star = GreedyActions(pi_star);
  std::vector<int> flipped;
  for (Eigen::Index s = 0; s < pi.rows(); ++s)
    if (a(s) != a_star(s)) flipped.push_back(static_cast<int>(s));
  return flipped;
}

struct FlipResult {
  bool found = false;
  double eta = 1.0, lambda = 0.0;
  TabularPolicyUpdate update = TabularPolicyUpdate::kExactPolicyIteration;
  std::vector<int> states;
  double value_loss = 0.0, greedy_value_loss = 0.0;
  Eigen::MatrixXd pi_star, memory, limit;
};

// The smallest η on the grid 0.05, 0.1, …, 0.95 whose limit flips a greedy action, refined by
// bisection between the last grid point without a flip and the first with one (flips need not be
// monotone in η, so this is the smallest flip η found, to 1e-3).
FlipResult SmallestFlip(const TabularMdp& mdp,
                        TabularPolicyUpdate update,
                        double lambda,
                        const Eigen::MatrixXd& memory) {
  FlipResult out;
  const TabularJointOperator phi = MakeTabularPhi(mdp, update, lambda, CategoricalKL::kReverse);
  const Eigen::MatrixXd pi_star = phi.FixedPointOfT();
  const auto flips = [&](double eta, TabularMixingTrace* limit) {
    *limit = TabularLimit(phi, pi_star, memory, eta);
    return !FlippedStates(limit->last, pi_star).empty();
  };
  TabularMixingTrace limit;
  double lo = 0.0;
  for (int k = 1; k <= 19; ++k) {
    const double eta = 0.05 * k;
    if (!flips(eta, &limit)) {
      lo = eta;
      continue;
    }
    double hi = eta;
    while (hi - lo > 1e-3) {
      const double mid = 0.5 * (lo + hi);
      TabularMixingTrace trial;
      (flips(mid, &trial) ? hi : lo) = mid;
    }
    flips(hi, &limit);
    out.found = true;
    out.eta = hi;
    out.lambda = lambda;
    out.update = update;
    out.states = FlippedStates(limit.last, pi_star);
    out.value_loss = TabularValueLoss(phi, pi_star, limit.last);
    out.greedy_value_loss = (EvaluatePolicy(mdp, PolicyIteration(mdp).pi) -
                             EvaluatePolicy(mdp, GreedyPolicy(limit.last)))
                                .cwiseAbs()
                                .maxCoeff();
    out.pi_star = pi_star;
    out.memory = memory;
    out.limit = limit.last;
    return out;
  }
  return out;
}

Witness FlipWitness(const TabularMdp& mdp, const FlipResult& f) {
  Witness w;
  w.values = {{"mdp", FixedPointMdpJson(mdp)},
              {"policy_update", ToString(f.update)},
              {"temperature", kTabularTemperature},
              {"kl", "reverse"},
              {"lambda_prox", f.lambda},
              {"transport_cost_c", 1.0},
              {"eta", f.eta},
              {"memory_nu", appendix_c::MatrixJson(f.memory)},
              {"pi_star", appendix_c::MatrixJson(f.pi_star)},
              {"limit_pi_eta", appendix_c::MatrixJson(f.limit)},
              {"flipped_states", f.states},
              {"value_loss", f.value_loss},
              {"greedy_value_loss", f.greedy_value_loss}};
  w.lhs = static_cast<double>(f.states.size());
  w.rhs = 0.0;
  w.relation = "=";
  w.note =
      "lhs = number of states s with argmax_a π_η(a|s) ≠ argmax_a π*(a|s), π_η the limit of "
      "π_{t+1} = (1−η)Tπ_t + ηM_π[π_t] from π_0 = π* (memory ν on the worst action of Q*); "
      "preserving π* would need 0. value_loss = ‖V* − V^{π_η}‖∞ (T's own value); "
      "greedy_value_loss = ‖V* − V^{greedy(π_η)}‖∞ (hard values)";
  return w;
}

// Greedy-action flips with a memory on a bad action; and the shrunk witness (smallest S·A).
ReadingReport AuditTabularFlips(const AuditContext& context, Rng& rng) {
  ReadingReport r;
  r.name =
      "tabular: greedy actions of the limit π_η = π*'s under a memory on the worst action (reverse "
      "KL, soft and exact PI)";
  FlipResult smallest;
  int searched = 0, with_flip = 0;
  const int per = context.Cases(1, 3);
  std::vector<TabularMdp> mdps;
  for (const auto& [S, A] : {std::pair{4, 3}, {8, 4}})
    for (const double gamma : {0.9, 0.99})
      for (int k = 0; k < per; ++k) mdps.push_back(RandomTabularMdp(S, A, gamma, rng));
  TabularMdp smallest_mdp;
  for (const TabularMdp& mdp : mdps) {
    const Eigen::MatrixXd nu = BadActionMemory(mdp, 0.02);
    for (const TabularPolicyUpdate update :
         {TabularPolicyUpdate::kSoftPolicyIteration, TabularPolicyUpdate::kExactPolicyIteration})
      for (const double lambda : {0.1, 1.0, 10.0}) {
        ++searched;
        const FlipResult f = SmallestFlip(mdp, update, lambda, nu);
        if (!f.found) continue;
        ++with_flip;
        if (!smallest.found || f.eta < smallest.eta) {
          smallest = f;
          smallest_mdp = mdp;
        }
      }
  }
  // The shrunk witness: the first (S, A) in increasing S·A (then S) with a flip, γ = 0.9.
  FlipResult shrunk;
  TabularMdp shrunk_mdp;
  for (const auto& [S, A] : {std::pair{1, 2}, {2, 2}, {1, 3}, {3, 2}, {2, 3}}) {
    for (int k = 0; k < 3 && !shrunk.found; ++k) {
      const TabularMdp mdp = RandomTabularMdp(S, A, 0.9, rng);
      for (const TabularPolicyUpdate update :
           {TabularPolicyUpdate::kExactPolicyIteration, TabularPolicyUpdate::kSoftPolicyIteration})
        for (const double lambda : {0.1, 1.0, 10.0}) {
          const FlipResult f = SmallestFlip(mdp, update, lambda, BadActionMemory(mdp, 0.02));
          if (f.found && (!shrunk.found || f.eta < shrunk.eta)) {
            shrunk = f;
            shrunk_mdp = mdp;
          }
        }
    }
    if (shrunk.found) break;
  }
  r.verdict = smallest.found || shrunk.found ? Verdict::kRefuted : Verdict::kHolds;
  if (shrunk.found) r.counterexample = FlipWitness(shrunk_mdp, shrunk);
  r.evidence = fmt::format(
      "{} (MDP, T, λ) searched (S·A ∈ {{12, 32}}, γ ∈ {{0.9, 0.99}}, λ ∈ {{0.1, 1, 10}}, η on a "
      "0.05 grid refined to 1e-3): {} flip a greedy action",
      searched, with_flip);
  if (smallest.found)
    r.evidence += fmt::format(
        "; smallest flip η = {:.4g} ({}, λ = {:g}, S = {}, A = {}, γ = {:g}: {} state(s) flipped, "
        "value loss {:.4g}, greedy value loss {:.4g})",
        smallest.eta, ToString(smallest.update), smallest.lambda, smallest_mdp.S, smallest_mdp.A,
        smallest_mdp.gamma, smallest.states.size(), smallest.value_loss,
        smallest.greedy_value_loss);
  if (shrunk.found)
    r.evidence += fmt::format(
        "; shrunk witness: S = {}, A = {} ({}, λ = {:g}) flips at η = {:.4g}, value loss {:.4g}",
        shrunk_mdp.S, shrunk_mdp.A, ToString(shrunk.update), shrunk.lambda, shrunk.eta,
        shrunk.value_loss);
  return r;
}

// Memories built from the agent's own iterates: the EMA at the same state (π* kept), and the
// same EMA retrieved across states with eq. 58's kernel (π* not kept).
ReadingReport AuditTabularEmaMemory(const AuditContext& context,
                                    const std::vector<TabularCase>& cases,
                                    bool smoothed,
                                    Rng& rng) {
  ReadingReport r;
  r.name = smoothed
               ? "tabular: EMA memory of the iterates retrieved across states (eq. 58, κ_Euc): "
                 "the limit is π* (soft PI, reverse KL)"
               : "tabular: EMA memory of the agent's own iterates at the same state: the limit "
                 "is π* for every constant η < 1 (soft PI, reverse KL)";
  const double beta = 0.2, kernel_temperature = 0.5;
  int n = 0, kept = 0, unconverged = 0;
  double worst_bias = 0.0, least_bias = std::numeric_limits<double>::infinity(), worst_loss = 0.0;
  double worst_operator_gap = 0.0;  // max_s TV(Φ_η π*, π*) with ν = π* (EMA) or Wπ* (smoothed)
  for (const TabularCase& c : cases) {
    const Eigen::MatrixXd features = [&] {
      Eigen::MatrixXd x(c.mdp.S, 2);
      for (Eigen::Index s = 0; s < c.mdp.S; ++s)
        for (int j = 0; j < 2; ++j) x(s, j) = rng.Normal();  // x_s ~ N(0, I₂)
      return x;
    }();
    TabularMemory memory;
    memory.kind = smoothed ? TabularMemory::Kind::kSmoothedEma : TabularMemory::Kind::kEma;
    memory.initial = c.memory;
    memory.beta = beta;
    if (smoothed) memory.kernel = SimilarityKernel(features, kernel_temperature);
    const Eigen::MatrixXd pi_star = MakeTabularPhi(c.mdp, TabularPolicyUpdate::kSoftPolicyIteration,
                                                   1.0, CategoricalKL::kReverse)
                                        .FixedPointOfT();
    for (const double lambda : {0.1, 1.0, 10.0}) {
      if (context.depth == Depth::kDefault && lambda != 1.0) continue;  // λ = 1 only by default
      const TabularJointOperator phi = MakeTabularPhi(
          c.mdp, TabularPolicyUpdate::kSoftPolicyIteration, lambda, CategoricalKL::kReverse);
      const Eigen::MatrixXd consistent = smoothed ? Eigen::MatrixXd(memory.kernel * pi_star)
                                                  : pi_star;  // the memory at (π*, e = π*)
      for (const double eta : {0.1, 0.5, 0.9}) {
        ++n;
        worst_operator_gap =
            std::max(worst_operator_gap, MaxStateTV(phi.Apply(pi_star, consistent, eta), pi_star));
        const TabularMixingTrace trace = IterateTabularMixing(
            phi, pi_star, pi_star, memory, [eta](int) { return eta; }, kTabularLimitSteps,
            kTabularStopTol);
        if (trace.last_step > 1e-10) ++unconverged;
        const double bias = trace.error.back();
        worst_bias = std::max(worst_bias, bias);
        least_bias = std::min(least_bias, bias);
        worst_loss = std::max(worst_loss, TabularValueLoss(phi, pi_star, trace.last));
        if (bias <= kTabularTolerance) {
          ++kept;
        } else if (!r.counterexample) {
          Witness w = TabularFixedPointWitness(
              phi, pi_star, consistent, eta, phi.Apply(pi_star, consistent, eta), trace,
              MaxStateTV(phi.Apply(pi_star, consistent, eta), pi_star));
          w.values["memory_kind"] = smoothed ? "EMA retrieved across states" : "EMA";
          w.values["ema_beta"] = beta;
          w.values["ema_initial"] = appendix_c::MatrixJson(c.memory);
          if (smoothed) {
            w.values["state_features"] = appendix_c::MatrixJson(features);
            w.values["kernel_temperature"] = kernel_temperature;
            w.values["kernel_W"] = appendix_c::MatrixJson(memory.kernel);
          }
          w.note +=
              "; here memory_nu = the memory at the joint fixed point candidate (π*, e = π*): ν = "
              "Wπ*, W(s, s') = exp(−‖x_s − x_s'‖²/τ_r)/Σ_j exp(−‖x_s − x_j‖²/τ_r) (eq. 58–59); "
              "the EMA is e_{t+1} = (1−β)e_t + βπ_{t+1}, e_0 = ema_initial, ν_t = W e_t";
          r.counterexample = w;
        }
      }
    }
  }
  const bool all_kept = kept == n && unconverged == 0 && worst_operator_gap <= kTabularTolerance;
  r.verdict = all_kept ? Verdict::kHolds : Verdict::kRefuted;
  r.evidence = fmt::format(
      "{} runs ({} MDPs, λ ∈ {}, η ∈ {{0.1, 0.5, 0.9}}, β = {:g}, ν_0 ≠ π*, π_0 = π*, "
      "≤ {} steps): limit = π* (max_s TV ≤ {:g}) in {}; max_s TV(π_T, π*) from {:.3g} to {:.3g}; "
      "max value loss {:.4g}; max_s TV(Φ_η π*, π*) at the memory's fixed point {} = {:.3g}{}",
      n, cases.size(), context.depth == Depth::kDeep ? "{0.1, 1, 10}" : "{1}", beta,
      kTabularLimitSteps, kTabularTolerance, kept, least_bias, worst_bias, worst_loss,
      smoothed ? "ν = Wπ*" : "ν = π*", worst_operator_gap,
      unconverged > 0 ? fmt::format("; {} runs not converged", unconverged) : std::string());
  return r;
}

// Decaying mixing η_t = (t+1)^-p, p ∈ {0.5, 1, 2} (p = 2: Σ η_t < ∞), fixed ν ≠ π*. Prediction:
// e_{t+1} = max_s TV(π_{t+1}, π*) = η_t B* (1 + o(1)), B* = max_s TV(M_π[π*](·|s), π*(·|s)),
// because Tπ_t − π* = O(e_t²) (soft PI is Newton's method, DT(π*) = 0) or = 0 (exact PI, once the
// greedy policy is π*'s): so π_{t+1} − π* = η_t(M_π[π_t] − π*) + O(e_t²).
ReadingReport AuditTabularDecaying(const AuditContext& context, Rng& rng) {
  ReadingReport r;
  r.name =
      "tabular: decaying mixing η_t = (t+1)^-p → 0 converges to π* with e_t ~ η_t B*, also for Σ "
      "η_t < ∞ (reverse KL, soft and exact PI)";
  const int steps = context.Cases(1000, 10000);
  std::string table;
  bool ok = true;
  for (const TabularPolicyUpdate update :
       {TabularPolicyUpdate::kSoftPolicyIteration, TabularPolicyUpdate::kExactPolicyIteration}) {
    const TabularMdp mdp = RandomTabularMdp(8, 4, 0.99, rng);
    const Eigen::MatrixXd nu = RandomPolicy(mdp, rng);
    const double lambda = 0.5;  // < c, so that B* > 0 also for exact PI (eq. R2)
    const TabularJointOperator phi = MakeTabularPhi(mdp, update, lambda, CategoricalKL::kReverse);
    const Eigen::MatrixXd pi_star = phi.FixedPointOfT();
    const double b_star =
        MaxStateTV(CategoricalMemoryOperator(pi_star, nu, phi.memory_options), pi_star);
    TabularMemory fixed;
    fixed.initial = nu;
    for (const double p : {0.5, 1.0, 2.0}) {
      const auto eta = [p](int t) { return std::pow(t + 1.0, -p); };
      const TabularMixingTrace trace =
          IterateTabularMixing(phi, pi_star, UniformPolicy(mdp), fixed, eta, steps);
      const double e_last = trace.error.back(), ratio = e_last / eta(steps - 1);
      // The ratio approaches B*: its relative deviation is ≤ 10% at T and either ≤ 1e-3 or
      // shrinking (≤ 0.75 × the deviation at T/4; the o(1) term is O(e_t), i.e. O(η_t)).
      const double dev = std::abs(ratio - b_star) / b_star;
      const double dev_quarter =
          std::abs(trace.error[steps / 4] / eta(steps / 4 - 1) - b_star) / b_star;
      const bool matches = dev <= 0.1 && (dev <= 1e-3 || dev <= 0.75 * dev_quarter);
      ok = ok && matches && e_last < trace.error.front();
      table += fmt::format("{}{} p={:g}: e_0 = {:.3g}, e_T = {:.3g}, e_T/η_{{T−1}} = {:.5g}",
                           table.empty() ? "" : "; ", ToString(update), p, trace.error.front(),
                           e_last, ratio);
    }
    table += fmt::format(" (B* = {:.5g})", b_star);
  }
  r.verdict = ok ? Verdict::kHolds : Verdict::kRefuted;
  r.evidence = fmt::format(
      "S = 8, A = 4, γ = 0.99, λ = 0.5, {} steps from the uniform policy; holds iff for every p "
      "e_T/η_{{T−1}} is within 10% of B* = max_s TV(M_π[π*], π*) and approaching it (deviation "
      "≤ 1e-3 or ≤ 0.75 × the one at T/4): {}",
      steps, table);
  return r;
}

ClaimReport AuditFixedPoint(const AuditContext& context) {
  Rng rng(context.seed + claim_seed::kFixedPoint);
  ClaimReport report;
  report.id = "fixed-point";
  report.title = "Abstract: the Wasserstein–KL operator is a pseudo-contraction preserving π*";
  report.statement =
      "In the stochastic case we prove that the Wasserstein–KL alignment operator is a "
      "pseudo-contraction that preserves the optimal Bellman fixed point (abstract; App. C).";
  const std::vector<FixedPointCase> cases = BuildFixedPointCases(context, rng);
  ReadingReport reverse = AuditOperatorReading(ProxKL::kReverse, cases);
  ReadingReport forward = AuditOperatorReading(ProxKL::kForward, cases);
  ReadingReport pseudo = AuditPseudoContraction();
  ReadingReport consistent = AuditConsistentMemory(cases);
  ReadingReport asymptotic = AuditAsymptotic(context, rng);

  // The tabular readings (own stream, so the Gaussian ones above are unchanged).
  Rng tabular_rng(context.seed + claim_seed::kFixedPointTabular);

  const std::vector<TabularCase> tabular_cases = BuildTabularCases(context, tabular_rng);
  ReadingReport tab_soft_reverse = AuditTabularConstantMixing(
      context, tabular_cases, TabularPolicyUpdate::kSoftPolicyIteration, CategoricalKL::kReverse);
  ReadingReport tab_soft_forward = AuditTabularConstantMixing(
      context, tabular_cases, TabularPolicyUpdate::kSoftPolicyIteration, CategoricalKL::kForward);
  ReadingReport tab_exact = AuditTabularConstantMixing(
      context, tabular_cases, TabularPolicyUpdate::kExactPolicyIteration, CategoricalKL::kReverse);
  ReadingReport tab_flips = AuditTabularFlips(context, tabular_rng);
  ReadingReport tab_ema = AuditTabularEmaMemory(context, tabular_cases, false, tabular_rng);
  ReadingReport tab_smoothed = AuditTabularEmaMemory(context, tabular_cases, true, tabular_rng);
  ReadingReport tab_decaying = AuditTabularDecaying(context, tabular_rng);

  // The operator-level readings are the claim; the other two are reported for the correction.
  report.verdict = appendix_c::CombineReadings({reverse.verdict, forward.verdict, pseudo.verdict,
                                                tab_soft_reverse.verdict, tab_soft_forward.verdict,
                                                tab_exact.verdict, tab_flips.verdict});
  report.counterexample = reverse.counterexample ? reverse.counterexample : forward.counterexample;
  report.evidence = fmt::format(
      "W̄₂(Φ_η π*, π*) on {} random (π*, ν ≠ π*, λ, η) per KL: reverse {}, forward {}; Lemma C.2 "
      "modulus: {}; consistent memory ν = π*: {}; iteration with η_t → 0: {}",
      cases.size(), ToString(reverse.verdict), ToString(forward.verdict), ToString(pseudo.verdict),
      ToString(consistent.verdict), ToString(asymptotic.verdict));
  report.evidence += fmt::format(
      "; tabular (random MDPs, categorical M_π): Φ_η π* = π* soft PI reverse {}, forward {}, exact "
      "PI {}; greedy flips: {}; EMA memory at the same state: {}; EMA across states: {}; η_t → 0: "
      "{}",
      ToString(tab_soft_reverse.verdict), ToString(tab_soft_forward.verdict),
      ToString(tab_exact.verdict), ToString(tab_flips.verdict), ToString(tab_ema.verdict),
      ToString(tab_smoothed.verdict), ToString(tab_decaying.verdict));
  if (report.verdict != Verdict::kHolds)
    report.corrected_statement =
        "π* (the fixed point of T) is a fixed point of Φ_η = (1−η)T + ηM_π, η > 0, iff M_π[π*] = "
        "π*, i.e. iff the memory is consistent, ν(·|s) = π*(·|s) for d-a.e. s (both KL "
        "directions); otherwise W̄₂(Φ_η π*, π*) = η W̄₂(M_π[π*], π*) > 0 and the fixed point of "
        "Φ_η lies at distance Θ(η) from π*. With diminishing η_t → 0 the iterates still converge "
        "to π* (Theorem C.3, corrected proof). Φ_η is Lipschitz with (1−η)γ_T + ηL_M (L_M the "
        "true modulus of M_π, Lemma C.1's correction), not (1−η)γ_T + η/(1+λ). Tabular (finite "
        "actions, W₂² = c·TV): π* is a fixed point of Φ_η iff M_π[π*] = π*, i.e. for an interior "
        "π* (soft PI) iff ν = π*, and for a deterministic π* (exact PI) under App. C's reverse KL "
        "iff λ ≥ c or ν(a*|s) = 1 (M_π[δ_a](a) = min(1, max(ν_a, λ/c))); a memory made of the "
        "agent's own iterates at the same state (an EMA of π_t(·|s)) keeps π* for every constant "
        "η < 1, the same memory retrieved across states does not; with η_t → 0 the iterates reach "
        "π* with max_s TV(π_t, π*) ~ η_t max_s TV(M_π[π*], π*), and Σ η_t = ∞ is not needed.";
  report.tests = {"properties/fixed_point_prop.cc", "tests/theory/claim_fixed_point_test.cc",
                  "properties/tabular_fixed_point_prop.cc",
                  "tests/theory/claim_fixed_point_tabular_test.cc",
                  "tests/theory/categorical_memory_tabular_test.cc"};
  report.readings = {
      std::move(reverse),          std::move(forward),      std::move(pseudo),
      std::move(consistent),       std::move(asymptotic),   std::move(tab_soft_reverse),
      std::move(tab_soft_forward), std::move(tab_exact),    std::move(tab_flips),
      std::move(tab_ema),          std::move(tab_smoothed), std::move(tab_decaying)};
  return report;
}

}  // namespace

MNEMO_REGISTER_CLAIM("fixed-point", AuditFixedPoint);

}  // namespace mnemo::theory
