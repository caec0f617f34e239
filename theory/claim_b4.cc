// Claim B.4 — Lemma B.4 (App. B.4, "One-step policy improvement"), as the paper states it:
//
//   With δ_t(s) = λ_t v_t(s), v_t(s) = ∇_mem(s)/‖∇_mem(s)‖, and Q L_Q-smooth in the action,
//     (B.4a)  J(π + δ_t) − J(π) ≥ λ_t E_{s∼d^π}[⟨∇_a Q(s, π(s)), v_t(s)⟩]
//                                 − (L_Q/2) λ_t² E_{s∼d^π}[‖v_t(s)‖²];
//   if moreover ⟨∇_a Q(s, π(s)), v_t(s)⟩ ≥ β ‖ḡ_t(s)‖ cos θ_t(s) for all s, then
//     (B.4b)  J(π + δ_t) − J(π) ≥ λ_t β E_s[‖ḡ_t(s)‖ cos θ_t(s)] − (L_Q/2) λ_t²,
//   hence (B.4c) λ_t ≤ (2β/L_Q) E_s[‖ḡ_t(s)‖ cos θ_t(s)] is sufficient for improvement.
//   Proof (paper): Taylor in the action, "average over s".
//
// The proof treats J(π + δ) − J(π) as E_{d^π}[Q(s, π + δ) − Q(s, π)]: it ignores that changing π
// changes the visitation and the return. The exact identity is the performance-difference lemma
//   J(π') − J(π) = (1/(1−γ)) E_{s∼d^{π'}}[Q^π(s, π'(s)) − Q^π(s, π(s))]         (PDL)
// (d normalised, J = E V). The check evaluates both sides exactly on a discounted LQR
// (theory/discounted_lqr.h): linear π(x) = −Kx, a constant unit direction v (so π + λv is affine
// and J(π + λv), d^{π+λv} are exact Lyapunov solutions), Q = Q^π, L_Q = 2 λ_max(R + γBᵀPB) (exact).
//
// Readings (the paper fixes neither the normalisation of J and d nor which Q):
//   R1  J = E V^π (return), d^π normalised visitation, Q = Q^π.
//   R2  J = (1−γ) E V^π (normalised return), d^π normalised, Q = Q^π.
//   R3  J = E V^π, d^π the unnormalised occupancy Σ_t γ^t Law(x_t) (mass 1/(1−γ)).
//   R4  J(π) = E_{s∼d^π}[Q_φ(s, π(s))] as App. E eq. 32 defines it, with the critic Q_φ = Q^π of
//       the current π held fixed while d moves.
//   R5  the proof's surrogate: J(π+δ) − J(π) := E_{s∼d^π}[Q^π(s, π+δ) − Q^π(s, π)] (frozen d, Q).
// (B.4b) is checked with the hypothesis met with equality at every state: ḡ(s) := ‖∇_aQ(s)‖ v/β
// (so v = ḡ/‖ḡ‖ as the lemma defines it, θ(s) = ∠(ḡ(s), ∇_aQ(s)) and
// β‖ḡ(s)‖cos θ(s) = ⟨∇_aQ(s), v⟩); its right-hand side then equals (B.4a)'s, so (B.4a) and (B.4b)
// stand or fall together and (B.4c) is checked at λ = s·(2/L_Q) E_{d^π}⟨∇_aQ, v⟩, s ∈ [1/2, 1].
#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/rng.h"
#include "theory/claim.h"
#include "theory/claim_sampling.h"
#include "theory/claim_seed.h"
#include "theory/discounted_lqr.h"
#include "theory/eigen_json.h"
#include "theory/lqr.h"

namespace mnemo::theory {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

struct B4Instance {
  DiscountedLqr lqr;
  MatrixXd K;       ///< π(x) = −K x
  VectorXd v;       ///< unit direction, δ = λ v
  double lambda;    ///< λ_t
  double beta_mix;  ///< β of (B.4b)–(B.4c); ḡ(s) = ‖∇_aQ(s)‖ v / β
};

// Every number of the lemma on one instance, evaluated exactly.
struct B4Evaluation {
  double j_pi = 0;        // J(π) = E V^π(x₀)
  double j_pert = 0;      // J(π + δ)
  double l_q = 0;         // L_Q = 2 λ_max(H)
  double v_sq = 0;        // ‖v‖² = E_{d^π}‖v‖² (v constant)
  double v_h_v = 0;       // vᵀ H v, −2vᵀHv = ∂²_λ Q^π(x, π(x) + λv)
  double align = 0;       // E_{d^π}⟨∇_aQ^π(s, π(s)), v⟩ = 2 vᵀE E_{d^π}[x]
  double align_pert = 0;  // E_{d^{π+δ}}⟨∇_aQ^π(s, π(s)), v⟩
  double rhs = 0;         // (B.4a) right side: λ align − (L_Q/2) λ² ‖v‖²
  double surrogate = 0;   // E_{d^π}[Q^π(s, π+δ) − Q^π(s, π)] = λ align − λ² vᵀHv
  double eq32_diff = 0;   // E_{d^{π+δ}}Q^π(s, π+δ) − E_{d^π}Q^π(s, π)
  double pdl_middle = 0;  // (1/(1−γ)) E_{d^{π+δ}}[Q^π(s, π+δ) − Q^π(s, π)]
  double pdl_bound = 0;   // (1/(1−γ)) (λ align_pert − (L_Q/2) λ² ‖v‖²)
  double eval_error = 0;  // |ΔJ − pdl_middle|: two exact evaluations of one number
};

B4Evaluation EvaluateB4(const B4Instance& inst) {
  const DiscountedLqr& lqr = inst.lqr;
  const double gamma = lqr.gamma;
  const AffinePolicy pi{inst.K, VectorXd::Zero(lqr.m())};
  const AffinePolicy pert{inst.K, inst.lambda * inst.v};  // π + δ: u = −Kx + λv
  const LinearPolicyCritic critic = CriticOfLinearPolicy(lqr, inst.K);
  const Visitation d = DiscountedVisitation(lqr, pi);
  const Visitation d_pert = DiscountedVisitation(lqr, pert);
  const double lam = inst.lambda;

  B4Evaluation e;
  e.j_pi = DiscountedReturn(lqr, pi);
  e.j_pert = DiscountedReturn(lqr, pert);
  e.l_q = critic.l_q;
  e.v_sq = inst.v.squaredNorm();
  e.v_h_v = inst.v.dot(critic.H * inst.v);
  // ⟨∇_aQ^π(x, −Kx), v⟩ = 2 vᵀE x is linear in x: its mean under d is 2 vᵀE E_d[x].
  e.align = 2.0 * inst.v.dot(critic.E * d.mean);
  e.align_pert = 2.0 * inst.v.dot(critic.E * d_pert.mean);
  e.rhs = lam * e.align - 0.5 * e.l_q * lam * lam * e.v_sq;
  e.surrogate = lam * e.align - lam * lam * e.v_h_v;  // exact: Q^π is quadratic in u
  // E_d[V^π] = −tr(P E_d[xxᵀ]); Q^π(x, π(x) + λv) = V^π(x) + 2λvᵀEx − λ²vᵀHv.
  const double ev_d = -(critic.P * d.second_moment).trace();
  const double ev_d_pert = -(critic.P * d_pert.second_moment).trace();
  e.eq32_diff = (ev_d_pert + lam * e.align_pert - lam * lam * e.v_h_v) - ev_d;
  e.pdl_middle = (lam * e.align_pert - lam * lam * e.v_h_v) / (1.0 - gamma);
  e.pdl_bound = (lam * e.align_pert - 0.5 * e.l_q * lam * lam * e.v_sq) / (1.0 - gamma);
  e.eval_error = std::abs((e.j_pert - e.j_pi) - e.pdl_middle);
  return e;
}

// One relation `lhs >= rhs` of one reading on one instance.
struct Sides {
  double lhs;
  double rhs;
  double tol;  // violation only if lhs < rhs − tol
};

// Tolerance: 1e-9 relative to the magnitudes that were subtracted, plus ten times the observed
// disagreement between the two exact evaluations of ΔJ (Lyapunov return vs PDL via visitation).
double Tolerance(const B4Evaluation& e, double scale_of_lhs) {
  return 1e-9 * (1.0 + std::abs(e.j_pi) + std::abs(e.j_pert) + std::abs(e.rhs)) * scale_of_lhs +
         10.0 * e.eval_error * scale_of_lhs;
}

struct ReadingSpec {
  std::string name;
  std::function<Sides(const B4Instance&, const B4Evaluation&)> sides;
};

// (B.4a) in each reading.
std::vector<ReadingSpec> FirstDisplayReadings() {
  return {
      {"R1 (B.4a): J = E V^pi (return), d^pi normalised visitation, Q = Q^pi",
       [](const B4Instance&, const B4Evaluation& e) {
         return Sides{e.j_pert - e.j_pi, e.rhs, Tolerance(e, 1.0)};
       }},
      {"R2 (B.4a): J = (1-gamma) E V^pi (normalised return), d^pi normalised, Q = Q^pi",
       [](const B4Instance& inst, const B4Evaluation& e) {
         const double s = 1.0 - inst.lqr.gamma;
         return Sides{s * (e.j_pert - e.j_pi), e.rhs, Tolerance(e, 1.0)};
       }},
      {"R3 (B.4a): J = E V^pi, d^pi unnormalised occupancy sum_t gamma^t Law(x_t)",
       [](const B4Instance& inst, const B4Evaluation& e) {
         const double s = 1.0 / (1.0 - inst.lqr.gamma);
         return Sides{e.j_pert - e.j_pi, s * e.rhs, Tolerance(e, s)};
       }},
      {"R4 (B.4a): J(pi) = E_{d^pi} Q_phi(s, pi(s)) (eq. 32), critic Q_phi = Q^pi held fixed",
       [](const B4Instance&, const B4Evaluation& e) {
         return Sides{e.eq32_diff, e.rhs, Tolerance(e, 1.0)};
       }},
      {"R5 (B.4a): frozen surrogate E_{d^pi}[Q^pi(s, pi+delta) - Q^pi(s, pi)] (the proof's step)",
       [](const B4Instance&, const B4Evaluation& e) {
         return Sides{e.surrogate, e.rhs, 1e-12 * (1.0 + std::abs(e.surrogate) + std::abs(e.rhs))};
       }},
  };
}

// (B.4c): at λ ≤ (2/L_Q) E_{d^π}⟨∇_aQ, v⟩ the readings' J(π + δ) − J(π) should be ≥ 0.
std::vector<ReadingSpec> SufficientConditionReadings() {
  return {
      {"(B.4c) sufficient condition, J the return (R1; R2, R3 differ by a positive factor)",
       [](const B4Instance&, const B4Evaluation& e) {
         return Sides{e.j_pert - e.j_pi, 0.0, Tolerance(e, 1.0)};
       }},
      {"(B.4c) sufficient condition, J of eq. 32 with Q_phi = Q^pi fixed (R4)",
       [](const B4Instance&, const B4Evaluation& e) {
         return Sides{e.eq32_diff, 0.0, Tolerance(e, 1.0)};
       }},
  };
}

// The corrected statement (PDL form): J(π+δ) − J(π) ≥ (1/(1−γ)) E_{d^{π+δ}}[λ⟨∇_aQ^π, v⟩ −
// (L_Q/2) λ² ‖v‖²], and the PDL identity itself (checked as two inequalities).
std::vector<ReadingSpec> CorrectedReadings() {
  return {
      {"corrected (PDL lower bound): J(pi+delta) - J(pi) >= (1/(1-gamma)) E_{d^{pi+delta}}"
       "[lambda <grad_a Q^pi, v> - (L_Q/2) lambda^2 |v|^2]",
       [](const B4Instance&, const B4Evaluation& e) {
         return Sides{e.j_pert - e.j_pi, e.pdl_bound,
                      1e-9 * (1.0 + std::abs(e.j_pi) + std::abs(e.j_pert))};
       }},
  };
}

VectorXd RandomUnit(Index n, Rng& rng) {
  VectorXd v = claim_sampling::RandomMatrix(n, 1, rng);
  while (v.norm() < 1e-3) v = claim_sampling::RandomMatrix(n, 1, rng);
  return v / v.norm();
}

// A random instance near the boundary of the lemma's regime: ρ(A − BK) up to 0.99 and γ up to
// 0.995 (where d^{π+δ} and d^π differ most), v half the time the top eigenvector of H (where the
// Taylor bound of the proof is tight), λ log-uniform over four decades.
B4Instance RandomB4Instance(Rng& rng) {
  const Index n = 1 + static_cast<Index>(rng.Uniform01() * 3);  // 1..3
  const Index m = 1 + static_cast<Index>(rng.Uniform01() * 2);  // 1..2
  B4Instance inst;
  DiscountedLqr& lqr = inst.lqr;
  MatrixXd A = claim_sampling::RandomMatrix(n, n, rng) / std::sqrt(static_cast<double>(n));
  lqr.B = claim_sampling::RandomMatrix(n, m, rng);
  MatrixXd K = claim_sampling::RandomMatrix(m, n, rng) * 0.5;
  // Scale A and K together: A − BK scales by the same factor, so ρ(A − BK) hits its target.
  const double target = 0.2 + 0.79 * rng.Uniform01();
  const double rho = std::max(SpectralRadius(A - lqr.B * K), 1e-6);
  lqr.A = A * (target / rho);
  inst.K = K * (target / rho);
  const MatrixXd Mq = claim_sampling::RandomMatrix(n, n, rng);
  lqr.Q = Mq.transpose() * Mq + 0.1 * MatrixXd::Identity(n, n);
  const MatrixXd Mr = claim_sampling::RandomMatrix(m, m, rng);
  lqr.R = Mr.transpose() * Mr + 0.1 * MatrixXd::Identity(m, m);
  lqr.gamma = 1.0 - claim_sampling::LogUniform(0.005, 0.5, rng);  // γ ∈ [0.5, 0.995]
  lqr.x0_mean = claim_sampling::RandomMatrix(n, 1, rng);
  if (rng.Uniform01() < 0.5) {
    lqr.x0_cov = MatrixXd::Zero(n, n);  // deterministic start
  } else {
    const MatrixXd Ms = claim_sampling::RandomMatrix(n, n, rng);
    lqr.x0_cov = 0.5 * Ms * Ms.transpose();
  }
  if (rng.Uniform01() < 0.5) {
    const LinearPolicyCritic critic = CriticOfLinearPolicy(lqr, inst.K);
    Eigen::SelfAdjointEigenSolver<MatrixXd> eig(critic.H);
    inst.v = eig.eigenvectors().col(m - 1);  // top eigenvector: vᵀHv = L_Q/2
    if (rng.Uniform01() < 0.5) inst.v = -inst.v;
  } else {
    inst.v = RandomUnit(m, rng);
  }
  inst.lambda = claim_sampling::LogUniform(1e-4, 1.0, rng);
  inst.beta_mix = 0.05 + 0.95 * rng.Uniform01();
  return inst;
}

// The canonical witness: scalar LQR a = b = q = r = 1, γ = 0.9, k = 1/2 (under-controlled: E < 0),
// x₀ = 1; (B.4a) with the descent direction v = +1, λ = 0.1.
B4Instance CanonicalInstance() {
  B4Instance inst;
  inst.lqr.A = MatrixXd::Constant(1, 1, 1.0);
  inst.lqr.B = MatrixXd::Constant(1, 1, 1.0);
  inst.lqr.Q = MatrixXd::Constant(1, 1, 1.0);
  inst.lqr.R = MatrixXd::Constant(1, 1, 1.0);
  inst.lqr.gamma = 0.9;
  inst.lqr.x0_mean = VectorXd::Constant(1, 1.0);
  inst.lqr.x0_cov = MatrixXd::Zero(1, 1);
  inst.K = MatrixXd::Constant(1, 1, 0.5);
  inst.v = VectorXd::Constant(1, 1.0);
  inst.lambda = 0.1;
  inst.beta_mix = 0.5;
  return inst;
}

// For (B.4c): point v up the gradient on average and put λ at s times the paper's bound.
std::optional<B4Instance> AtSufficientBound(B4Instance inst, double s) {
  B4Evaluation e = EvaluateB4(inst);
  if (std::abs(e.align) < 1e-8) return std::nullopt;
  if (e.align < 0) {
    inst.v = -inst.v;
    e.align = -e.align;
  }
  // (2β/L_Q) E[‖ḡ‖ cos θ] = (2/L_Q) E_{d^π}⟨∇_aQ, v⟩ with ḡ = ‖∇_aQ‖ v/β (header comment).
  inst.lambda = s * 2.0 * e.align / (e.l_q * e.v_sq);
  return inst;
}

nlohmann::json B4InstanceJson(const B4Instance& inst, const B4Evaluation& e) {
  return {{"A", MatrixJson(inst.lqr.A)},
          {"B", MatrixJson(inst.lqr.B)},
          {"Q", MatrixJson(inst.lqr.Q)},
          {"R", MatrixJson(inst.lqr.R)},
          {"gamma", inst.lqr.gamma},
          {"x0_mean", VectorJson(inst.lqr.x0_mean)},
          {"x0_cov", MatrixJson(inst.lqr.x0_cov)},
          {"K", MatrixJson(inst.K)},
          {"v", VectorJson(inst.v)},
          {"lambda", inst.lambda},
          {"beta_mix", inst.beta_mix},
          {"policy", "pi(x) = -K x, perturbed pi(x) + lambda v; reward -(x'Qx + u'Ru)"},
          {"J_pi", e.j_pi},
          {"J_pi_plus_delta", e.j_pert},
          {"L_Q", e.l_q},
          {"vHv", e.v_h_v},
          {"E_dpi_align", e.align},
          {"E_dpert_align", e.align_pert}};
}

// Runs one reading over the instances; the witness is the first instance that violates it
// (the canonical one comes first), the worst margin is over all of them.
struct ReadingStats {
  int violations = 0;
  double worst = 0.0;  // min over cases of (lhs − rhs) / max(|lhs|, |rhs|)
};

ReadingReport RunReading(const ReadingSpec& spec,
                         const std::vector<B4Instance>& instances,
                         const std::vector<B4Evaluation>& evals,
                         const std::string& relation_note,
                         ReadingStats* stats = nullptr) {
  ReadingReport report;
  report.name = spec.name;
  int violations = 0;
  // min over cases of the normalised margin (lhs − rhs) / max(|lhs|, |rhs|).
  double worst = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < instances.size(); ++i) {
    const Sides s = spec.sides(instances[i], evals[i]);
    const double margin = s.lhs - s.rhs;
    worst = std::min(worst, margin / std::max({std::abs(s.lhs), std::abs(s.rhs), 1e-300}));
    if (margin < -s.tol) {
      ++violations;
      if (!report.counterexample) {
        Witness w;
        w.values = B4InstanceJson(instances[i], evals[i]);
        w.values["tolerance"] = s.tol;
        w.lhs = s.lhs;
        w.rhs = s.rhs;
        w.relation = ">=";
        w.note = relation_note;
        report.counterexample = w;
      }
    }
  }
  if (stats) *stats = {violations, worst};
  report.verdict = violations > 0 ? Verdict::kRefuted : Verdict::kHolds;
  report.evidence = fmt::format(
      "{} exact discounted-LQR cases: violated in {} (worst (lhs - rhs)/max(|lhs|, |rhs|) = "
      "{:.3e})",
      instances.size(), violations, worst);
  return report;
}

ClaimReport AuditB4(const AuditContext& ctx) {
  ClaimReport report;
  report.id = "B.4";
  report.title = "Lemma B.4: one-step policy improvement lower bound (deterministic policy)";
  report.statement =
      "Assume Q is L_Q-smooth in action, delta_t = lambda_t v_t, v_t = grad_mem/|grad_mem|. Then "
      "J(pi + delta_t) - J(pi) >= lambda_t E_{s~d^pi}[<grad_a Q(s, pi(s)), v_t(s)>] - (L_Q/2) "
      "lambda_t^2 E_{s~d^pi}[|v_t(s)|^2]. If moreover <grad_a Q(s, pi(s)), v_t(s)> >= beta "
      "|gbar_t(s)| cos theta_t(s) for all s, then J(pi + delta_t) - J(pi) >= lambda_t beta "
      "E_s[|gbar_t(s)| cos theta_t(s)] - (L_Q/2) lambda_t^2; hence lambda_t <= (2 beta/L_Q) "
      "E_s[|gbar_t(s)| cos theta_t(s)] is a sufficient condition for improvement.";
  report.tests = {"properties/b4_pdl_prop.cc", "tests/theory/claim_b4_test.cc"};

  Rng rng(ctx.seed + claim_seed::kB4);
  const int n_cases = ctx.Cases(2000, 50000);

  // (B.4a) instances: the canonical witness, then random ones.
  std::vector<B4Instance> first;
  first.push_back(CanonicalInstance());
  while (static_cast<int>(first.size()) < n_cases + 1) first.push_back(RandomB4Instance(rng));
  // (B.4c) instances: λ at s ∈ [1/2, 1] times the paper's sufficient bound; canonical first
  // (the canonical LQR with v flipped to the ascent direction, λ exactly at the bound).
  std::vector<B4Instance> sufficient;
  if (auto c = AtSufficientBound(CanonicalInstance(), 1.0)) sufficient.push_back(*c);
  for (std::size_t i = 1; i < first.size(); ++i) {
    const double s = rng.Uniform01() < 0.5 ? 1.0 : 0.5 + 0.5 * rng.Uniform01();
    if (auto c = AtSufficientBound(first[i], s)) sufficient.push_back(*c);
  }
  std::vector<B4Evaluation> first_eval, sufficient_eval;
  for (const B4Instance& inst : first) first_eval.push_back(EvaluateB4(inst));
  for (const B4Instance& inst : sufficient) sufficient_eval.push_back(EvaluateB4(inst));

  const std::string note_a =
      "lhs = J(pi + lambda v) - J(pi) in the reading; rhs = lambda E_{d^pi}<grad_a Q^pi, v> - "
      "(L_Q/2) lambda^2 |v|^2 (scaled by 1/(1-gamma) in R3); (B.4b) has the same two sides with "
      "gbar(s) = |grad_a Q^pi(s)| v / beta_mix";
  const std::string note_c =
      "lambda = s (2 beta/L_Q) E[|gbar| cos theta] = s (2/L_Q) E_{d^pi}<grad_a Q^pi, v>, s <= 1; "
      "lhs = J(pi + lambda v) - J(pi), rhs = 0 (improvement)";
  const std::string note_pdl =
      "lhs = J(pi + lambda v) - J(pi); rhs = (1/(1-gamma)) E_{d^{pi+delta}}[lambda <grad_a Q^pi, "
      "v> - (L_Q/2) lambda^2 |v|^2]";

  std::vector<ReadingReport> paper_readings;
  ReadingStats r1;  // R1, the leading reading, for the one-line evidence
  for (const ReadingSpec& spec : FirstDisplayReadings())
    paper_readings.push_back(
        RunReading(spec, first, first_eval, note_a, paper_readings.empty() ? &r1 : nullptr));
  for (const ReadingSpec& spec : SufficientConditionReadings())
    paper_readings.push_back(RunReading(spec, sufficient, sufficient_eval, note_c));
  std::vector<ReadingReport> corrected;
  for (const ReadingSpec& spec : CorrectedReadings()) {
    corrected.push_back(RunReading(spec, first, first_eval, note_pdl));
    const ReadingReport at_bound = RunReading(spec, sufficient, sufficient_eval, note_pdl);
    if (at_bound.verdict != Verdict::kHolds) corrected.back() = at_bound;
  }
  // The PDL identity itself (equality of two independent exact evaluations).
  double worst_identity = 0.0;
  for (const B4Evaluation& e : first_eval)
    worst_identity = std::max(
        worst_identity, e.eval_error / (1e-300 + 1.0 + std::abs(e.j_pi) + std::abs(e.j_pert)));

  // Verdict: refuted when every reading in which J is the objective of the perturbed policy
  // (R1–R4) is refuted on (B.4a); holds-with-correction when only some are; the corrected
  // statement must hold for either.
  int refuted_objective_readings = 0;
  for (int r = 0; r < 4; ++r)
    if (paper_readings[r].verdict == Verdict::kRefuted) ++refuted_objective_readings;
  const bool corrected_holds = corrected[0].verdict == Verdict::kHolds && worst_identity < 1e-9;
  if (refuted_objective_readings == 4)
    report.verdict = Verdict::kRefuted;
  else if (refuted_objective_readings > 0 || paper_readings[5].verdict == Verdict::kRefuted ||
           paper_readings[6].verdict == Verdict::kRefuted)
    report.verdict = Verdict::kHoldsWithCorrection;
  else
    report.verdict = Verdict::kHolds;
  if (report.verdict != Verdict::kHolds && !corrected_holds)
    report.verdict = Verdict::kRefuted;  // no checked correction: the claim stands refuted
  report.counterexample = paper_readings[0].counterexample;
  if (!report.counterexample)
    for (const ReadingReport& r : paper_readings)
      if (r.counterexample) {
        report.counterexample = r.counterexample;
        break;
      }

  int readings_refuted = 0;
  for (const ReadingReport& r : paper_readings)
    if (r.verdict == Verdict::kRefuted) ++readings_refuted;
  report.evidence = fmt::format(
      "{} exact discounted-LQR cases (+{} at the (B.4c) bound): the paper's bound fails in {}/{} "
      "readings (R1 violated in {}, worst (lhs-rhs)/max|side| = {:.2f}); PDL correction {} "
      "(identity rel. err {:.1e})",
      first.size(), sufficient.size(), readings_refuted, paper_readings.size(), r1.violations,
      r1.worst, corrected_holds ? "holds" : "FAILS", worst_identity);
  report.corrected_statement =
      "With J(pi) = E_{s0} V^pi(s0), d^pi the normalised discounted visitation and L_Q the "
      "action-smoothness constant of Q^pi: J(pi + delta) - J(pi) = (1/(1-gamma)) "
      "E_{s~d^{pi+delta}}[Q^pi(s, pi(s) + delta(s)) - Q^pi(s, pi(s))] >= (lambda/(1-gamma)) "
      "E_{s~d^{pi+delta}}[<grad_a Q^pi(s, pi(s)), v(s)>] - (L_Q/(2(1-gamma))) lambda^2 "
      "E_{s~d^{pi+delta}}|v(s)|^2 (performance-difference lemma + Taylor); the alignment must be "
      "averaged under the NEW visitation d^{pi+delta}, and improvement is guaranteed when "
      "lambda <= (2/L_Q) E_{d^{pi+delta}}<grad_a Q^pi, v> / E_{d^{pi+delta}}|v|^2 (e.g. when "
      "<grad_a Q^pi(s, pi(s)), v(s)> >= c > 0 at every state and lambda <= 2c/L_Q). The "
      "paper's bound with d^pi holds only for the frozen surrogate E_{d^pi}[Q^pi(s, pi + delta) "
      "- Q^pi(s, pi)] (reading R5).";
  report.readings = paper_readings;
  for (ReadingReport& r : corrected) report.readings.push_back(std::move(r));
  return report;
}

}  // namespace

MNEMO_REGISTER_CLAIM("B.4", AuditB4);

}  // namespace mnemo::theory
