// Claim fusion-forms — do the paper's three fusion rules describe one and the same Mnemo-G rule?
//
//   (9)   ∇_t^all = β_t ∇_{t−1}^all + (1 − β_t) ∇_t,  ∇_0^all := 0,  β_t the gate of eq. 10 on
//         (∇_t^hist, ∇_t)                                         (§4.1, Alg. 2 line 14)
//   (B)   d_t = (1 − β) ĝ_t + β ḡ_t,  β ∈ [0, 1],  ĝ_t = ∇_t, ḡ_t the historical estimator (App. B)
//   (45)  h_t^all = (1 − λ_t) h(s_t) + λ_t h_t^hist,  0 ≤ λ_t ≤ 1, possibly state/time-dependent
//         (App. E; the parameter direction is g̃_t = J_π(s_t) h_t^all, eq. 46/51)
// The theory (B.1–B.3, E) analyses (B)/(45); the algorithm (§4.1, Alg. 2) runs (9).
//
// The check runs Alg. 2's memory loop on random sequences: at step t, ∇_t^hist is retrieved from
// the items (s_i, ∇_i), i < t, stored so far (Alg. 2 line 13 before line 18; reference Retrieve,
// default mixed similarity + softmax; zero for the empty memory at t = 1), then
//   eq. 9   FuseGradient(kRecursive) with its own ∇_{t−1}^all (adaptive β_t, or a fixed β),
//   App. B  FuseGradient(kConvex) with a fixed β,
//   App. E  (1 − λ_t) ∇_t + λ_t ∇_t^hist written out here (independently of reference/),
// and compares them, with the identification β ≡ λ_t. Readings:
//   1  eq. 9 vs App. B, one fixed β                 (claimed equal)
//   2  eq. 9 vs App. E with λ_t = β_t of eq. 10     (claimed equal)
//   3  App. B vs App. E with λ_t ≡ β                (claimed equal)
//   4  eq. 9 − convex = β_t (∇_{t−1}^all − ∇_t^hist), so eq. 9 is the convex form exactly in the
//      regime ∇_{t−1}^all = ∇_t^hist (β_t > 0)     (the corrected statement, an identity)
//   5  eq. 9's implicit history: ∇_{t−1}^all = Σ_{i<t} ω_i ∇_i, ω_i = (1 − β_i) Π_{i<j<t} β_j,
//      Σ ω_i = 1 − Π_{j<t} β_j < 1: never the convex combination (Σ w_i = 1) that retrieval gives
//   6  App. B at the parameter level, ḡ_t = Σ_i w_i J_π(s_i) ∇_i (stored parameter gradients), vs
//      App. E's g̃_t = J_π(s_t) h_t^all (chain rule through the current Jacobian), β = λ_t
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/rng.h"
#include "reference/gradient_fusion.h"
#include "reference/retrieval.h"
#include "theory/claim.h"
#include "theory/claim_sampling.h"
#include "theory/claim_seed.h"
#include "theory/eigen_json.h"
#include "theory/momentum_system.h"

namespace mnemo::theory {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr Index kFusionStateDim = 3;

struct FusionSequence {
  MatrixXd states;          // T × d_s, row t−1 = s_t
  MatrixXd grads;           // T × d_a, row t−1 = ∇_t
  double alpha_gate = 1.0;  // α of eq. 10
  double beta_fixed = 0.5;  // the constant β of App. B
};

// Everything the three rules produce on one sequence, per step t = 1..T (index t−1).
struct FusionTrace {
  std::vector<VectorXd> hist;                // ∇_t^hist
  std::vector<double> beta_gate;             // β_t of eq. 10
  std::vector<VectorXd> rec_adaptive;        // eq. 9, adaptive β_t
  std::vector<VectorXd> rec_fixed;           // eq. 9, fixed β
  std::vector<VectorXd> convex_fixed;        // App. B, fixed β (reference kConvex)
  std::vector<VectorXd> app_e_gate;          // App. E with λ_t = β_t (written out)
  std::vector<VectorXd> app_e_fixed;         // App. E with λ_t = β (written out)
  std::vector<std::vector<double>> weights;  // retrieval weights over items 1..t−1 (item order)
};

FusionTrace RunFusion(const FusionSequence& seq) {
  const Index T = seq.states.rows();
  const Index da = seq.grads.cols();
  FusionTrace tr;
  GradientFusionOptions adaptive;
  adaptive.form = FusionForm::kRecursive;
  adaptive.alpha = seq.alpha_gate;
  GradientFusionOptions rec_fixed = adaptive;
  rec_fixed.beta = seq.beta_fixed;
  GradientFusionOptions convex_fixed = rec_fixed;
  convex_fixed.form = FusionForm::kConvex;
  const RetrievalOptions retrieval;  // default: mixed similarity, softmax, all items
  VectorXd prev_adaptive = VectorXd::Zero(da), prev_fixed = VectorXd::Zero(da);  // ∇_0^all = 0
  for (Index t = 1; t <= T; ++t) {
    const VectorXd s_t = seq.states.row(t - 1).transpose();
    const VectorXd g_t = seq.grads.row(t - 1).transpose();
    // ∇_t^hist from the items stored before step t (Alg. 2 line 13, then line 18).
    const RetrievalResult r =
        Retrieve(s_t, seq.states.topRows(t - 1), seq.grads.topRows(t - 1), retrieval);
    std::vector<double> w(static_cast<std::size_t>(t - 1), 0.0);
    for (std::size_t j = 0; j < r.indices.size(); ++j) w[r.indices[j]] = r.weights(j);
    const VectorXd hist = r.empty ? VectorXd::Zero(da) : r.aggregate;
    const FusedGradient f9 = FuseGradient(g_t, hist, prev_adaptive, adaptive);  // eq. 9
    const FusedGradient f9_fixed = FuseGradient(g_t, hist, prev_fixed, rec_fixed);
    const FusedGradient fb = FuseGradient(g_t, hist, prev_fixed, convex_fixed);  // App. B
    const double lam = f9.beta;  // λ_t := β_t (eq. 10)
    tr.hist.push_back(hist);
    tr.beta_gate.push_back(f9.beta);
    tr.rec_adaptive.push_back(f9.fused);
    tr.rec_fixed.push_back(f9_fixed.fused);
    tr.convex_fixed.push_back(fb.fused);
    tr.app_e_gate.push_back((1.0 - lam) * g_t + lam * hist);  // eq. 45, λ_t = β_t
    tr.app_e_fixed.push_back((1.0 - seq.beta_fixed) * g_t + seq.beta_fixed * hist);  // λ_t ≡ β
    tr.weights.push_back(w);
    prev_adaptive = f9.fused;
    prev_fixed = f9_fixed.fused;
  }
  return tr;
}

FusionSequence RandomSequence(Rng& rng) {
  FusionSequence seq;
  const Index T = 2 + static_cast<Index>(rng.Uniform01() * 19);  // 2..20
  const Index da = 1 + static_cast<Index>(rng.Uniform01() * 4);  // 1..4
  seq.states = claim_sampling::RandomMatrix(T, kFusionStateDim, rng);
  // A smooth gradient field plus noise, so that retrieved and current gradients correlate.
  const MatrixXd field = claim_sampling::RandomMatrix(kFusionStateDim, da, rng);
  seq.grads = seq.states * field + 0.5 * claim_sampling::RandomMatrix(T, da, rng);
  seq.alpha_gate = 0.5 + 4.5 * rng.Uniform01();
  // β on [0, 1] including the ends, where the forms partly coincide (β = 0: all equal ∇_t).
  const double u = rng.Uniform01();
  seq.beta_fixed = u < 0.1 ? 0.0 : (u < 0.2 ? 1.0 : rng.Uniform01());
  return seq;
}

// The canonical witness: T = 2, ∇_1 = (1, 0), ∇_2 = (0, 1), so ∇_2^hist = ∇_1 (one item, weight
// 1), β_1 = β_2 = σ(0) = 1/2 (orthogonal or empty: cosine 0) and a fixed β = 1/2.
FusionSequence CanonicalSequence() {
  FusionSequence seq;
  seq.states.resize(2, kFusionStateDim);
  seq.states << 1.0, 0.0, 0.0, 0.0, 1.0, 0.0;
  seq.grads.resize(2, 2);
  seq.grads << 1.0, 0.0, 0.0, 1.0;
  seq.alpha_gate = 1.0;
  seq.beta_fixed = 0.5;
  return seq;
}

double FusionScale(const VectorXd& a, const VectorXd& b, const VectorXd& c) {
  return a.norm() + b.norm() + c.norm();
}

nlohmann::json SequenceJson(const FusionSequence& seq) {
  return {{"states", MatrixJson(seq.states)},
          {"grads", MatrixJson(seq.grads)},
          {"alpha_gate", seq.alpha_gate},
          {"eps_gate", GradientFusionOptions{}.eps},
          {"beta_fixed", seq.beta_fixed},
          // The retrieval's numbers (RetrievalOptions' defaults), for the portable witness.
          {"similarity_alpha", RetrievalOptions{}.similarity.alpha},
          {"similarity_eps", RetrievalOptions{}.similarity.eps},
          {"temperature", RetrievalOptions{}.temperature},
          {"retrieval",
           "mixed similarity (alpha_mix 0.5, eps 1e-8), softmax tau = 1, all items "
           "i < t; empty memory at t = 1 gives grad_hist = 0"}};
}

// Compares two per-step outputs; the witness is the step with the largest relative difference
// of the first sequence that shows one (the canonical sequence comes first).
struct Comparison {
  int steps = 0, differ = 0;
  double max_rel = 0.0;
  std::optional<Witness> witness;
};

void Compare(const FusionSequence& seq,
             const FusionTrace& tr,
             const std::vector<VectorXd>& a,
             const std::vector<VectorXd>& b,
             double tol,
             const std::string& note,
             Comparison* c) {
  std::optional<std::size_t> worst;
  double worst_rel = 0.0;
  for (std::size_t t = 0; t < a.size(); ++t) {
    const VectorXd g_t = seq.grads.row(static_cast<Index>(t)).transpose();
    const double scale = 1e-300 + FusionScale(g_t, tr.hist[t], a[t]) + b[t].norm();
    const double rel = (a[t] - b[t]).norm() / scale;
    ++c->steps;
    c->max_rel = std::max(c->max_rel, rel);
    if (rel > tol) {
      ++c->differ;
      if (rel > worst_rel) {
        worst_rel = rel;
        worst = t;
      }
    }
  }
  if (worst && !c->witness) {
    const std::size_t t = *worst;
    Witness w;
    w.values = SequenceJson(seq);
    w.values["t"] = t + 1;
    w.values["grad_hist_t"] = VectorJson(tr.hist[t]);
    w.values["beta_t_gate"] = tr.beta_gate[t];
    w.values["first"] = VectorJson(a[t]);
    w.values["second"] = VectorJson(b[t]);
    w.lhs = (a[t] - b[t]).norm();
    w.rhs = 0.0;
    w.relation = "=";
    w.note = note;
    c->witness = w;
  }
}

ReadingReport FusionReport(const std::string& name,
                           const Comparison& c,
                           bool claimed_equal,
                           const std::string& what) {
  ReadingReport r;
  r.name = name;
  const bool equal = c.differ == 0;
  r.verdict = equal == claimed_equal ? Verdict::kHolds : Verdict::kRefuted;
  r.evidence = fmt::format("{}: {} steps, differ at {} (max relative difference {:.3e})", what,
                           c.steps, c.differ, c.max_rel);
  if (r.verdict == Verdict::kRefuted) r.counterexample = c.witness;
  return r;
}

ClaimReport AuditFusionForms(const AuditContext& ctx) {
  ClaimReport report;
  report.id = "fusion-forms";
  report.title = "Eq. 9-10, App. B's d_t and App. E's eq. 45: one fusion rule or three?";
  report.statement =
      "The Mnemo-G fusion of the instantaneous and the retrieved action-gradient is one rule, "
      "written as eq. 9-10 (grad_all_t = beta_t grad_all_{t-1} + (1 - beta_t) grad_t, beta_t the "
      "gate of eq. 10 on (grad_hist_t, grad_t)), as App. B's d_t = (1 - beta) g^_t + beta gbar_t "
      "(the direction Theorem B.3 analyses) and as App. E's eq. 45 h_all = (1 - lambda_t) h + "
      "lambda_t h_hist (the direction of the non-equivalence argument).";
  report.tests = {"properties/fusion_forms_prop.cc", "tests/theory/claim_fusion_forms_test.cc"};

  Rng rng(ctx.seed + claim_seed::kFusionForms);
  const int n_seq = ctx.Cases(1000, 40000);
  std::vector<FusionSequence> seqs;
  seqs.push_back(CanonicalSequence());
  while (static_cast<int>(seqs.size()) < n_seq + 1) seqs.push_back(RandomSequence(rng));

  constexpr double kDiffTol = 1e-12;  // relative: forms differ beyond round-off
  Comparison c9b, c9e, cbe;
  double identity_err = 0.0, mass_err = 0.0, min_gap = std::numeric_limits<double>::infinity();
  double min_prod = 1.0;  // min over steps of Π_{j≤t} β_j: the mass missing from eq. 9's weights
  for (const FusionSequence& seq : seqs) {
    const FusionTrace tr = RunFusion(seq);
    Compare(seq, tr, tr.rec_fixed, tr.convex_fixed, kDiffTol,
            "lhs = |eq. 9 - App. B| at step t with the same fixed beta (first = eq. 9, second "
            "= App. B); the claim of one rule needs 0",
            &c9b);
    Compare(seq, tr, tr.rec_adaptive, tr.app_e_gate, kDiffTol,
            "lhs = |eq. 9 - App. E eq. 45| at step t with lambda_t = beta_t of eq. 10 (first = "
            "eq. 9, second = eq. 45); the claim of one rule needs 0",
            &c9e);
    Compare(seq, tr, tr.convex_fixed, tr.app_e_fixed, 1e-15,
            "lhs = |App. B - App. E| with lambda_t = beta", &cbe);
    // Reading 4: eq. 9 − convex(β_t) = β_t (∇_{t−1}^all − ∇_t^hist), and eq. 9 evaluated with
    // ∇_{t−1}^all := ∇_t^hist equals the convex form.
    for (std::size_t t = 0; t < tr.hist.size(); ++t) {
      const VectorXd g_t = seq.grads.row(static_cast<Index>(t)).transpose();
      const VectorXd prev = t == 0 ? VectorXd::Zero(g_t.size()) : VectorXd(tr.rec_adaptive[t - 1]);
      const double b = tr.beta_gate[t];
      const VectorXd predicted = b * (prev - tr.hist[t]);
      const double scale = 1e-300 + FusionScale(g_t, tr.hist[t], prev);
      identity_err = std::max(identity_err,
                              ((tr.rec_adaptive[t] - tr.app_e_gate[t]) - predicted).norm() / scale);
      GradientFusionOptions o;
      o.alpha = seq.alpha_gate;
      const VectorXd in_regime = FuseGradient(g_t, tr.hist[t], tr.hist[t], o).fused;
      identity_err = std::max(identity_err, (in_regime - tr.app_e_gate[t]).norm() / scale);
      if (t >= 1) min_gap = std::min(min_gap, (prev - tr.hist[t]).norm() / scale);
    }
    // Reading 5: unroll eq. 9: ∇_{t}^all = Σ_{i≤t} ω_i ∇_i, ω_i = (1 − β_i) Π_{i<j≤t} β_j.
    const Index T = seq.grads.rows();
    for (Index t = 1; t <= T; ++t) {
      VectorXd unrolled = VectorXd::Zero(seq.grads.cols());
      double mass = 0.0;
      for (Index i = 1; i <= t; ++i) {
        double omega = 1.0 - tr.beta_gate[i - 1];
        for (Index j = i + 1; j <= t; ++j) omega *= tr.beta_gate[j - 1];
        unrolled += omega * seq.grads.row(i - 1).transpose();
        mass += omega;
      }
      double prod = 1.0;
      for (Index j = 1; j <= t; ++j) prod *= tr.beta_gate[j - 1];
      const double scale = 1e-300 + seq.grads.topRows(t).norm();
      mass_err = std::max(mass_err, (unrolled - tr.rec_adaptive[t - 1]).norm() / scale);
      mass_err = std::max(mass_err, std::abs(mass - (1.0 - prod)));
      min_prod = std::min(min_prod, prod);
    }
  }

  // Reading 6: parameter-level App. B vs App. E through the chain rule, on the Tanh policy.
  Comparison c_level;
  {
    Rng level_rng(ctx.seed + claim_seed::kFusionForms + 1);
    for (int k = 0; k < std::min(n_seq, 200) + 1; ++k) {
      const FusionSequence seq = k == 0 ? CanonicalSequence() : RandomSequence(level_rng);
      const FusionTrace tr = RunFusion(seq);
      TanhPolicy policy;
      policy.U = k == 0 ? MatrixXd::Identity(kFusionStateDim, kFusionStateDim)
                        : claim_sampling::RandomMatrix(kFusionStateDim, kFusionStateDim, level_rng);
      policy.epsilon = 1.0;
      policy.action_dim = seq.grads.cols();
      std::vector<VectorXd> chain, stored;
      for (std::size_t t = 0; t < tr.hist.size(); ++t) {
        const VectorXd s_t = seq.states.row(static_cast<Index>(t)).transpose();
        const VectorXd g_t = seq.grads.row(static_cast<Index>(t)).transpose();
        const MatrixXd J_t = policy.Jacobian(s_t);
        const double beta = seq.beta_fixed;
        chain.push_back(J_t * tr.app_e_fixed[t]);           // g̃_t = J_π(s_t) h_t^all (eq. 46)
        VectorXd gbar = VectorXd::Zero(policy.ParamDim());  // ḡ_t = Σ w_i J_π(s_i) ∇_i
        for (std::size_t i = 0; i < tr.weights[t].size(); ++i)
          gbar += tr.weights[t][i] *
                  (policy.Jacobian(seq.states.row(static_cast<Index>(i)).transpose()) *
                   seq.grads.row(static_cast<Index>(i)).transpose());
        stored.push_back((1.0 - beta) * (J_t * g_t) + beta * gbar);  // App. B d_t
      }
      // Compare in parameter space.
      for (std::size_t t = 0; t < chain.size(); ++t) {
        const double scale = 1e-300 + chain[t].norm() + stored[t].norm();
        const double rel = (chain[t] - stored[t]).norm() / scale;
        ++c_level.steps;
        c_level.max_rel = std::max(c_level.max_rel, rel);
        if (rel > kDiffTol) {
          ++c_level.differ;
          if (!c_level.witness) {
            Witness wit;
            wit.values = SequenceJson(seq);
            wit.values["policy"] =
                "pi_theta(s) = b + epsilon W tanh(U s), theta = (b, vec W) column-major";
            wit.values["U"] = MatrixJson(policy.U);
            wit.values["epsilon"] = policy.epsilon;
            wit.values["t"] = t + 1;
            wit.values["chain_rule_App_E"] = VectorJson(chain[t]);
            wit.values["stored_param_grads_App_B"] = VectorJson(stored[t]);
            wit.lhs = (chain[t] - stored[t]).norm();
            wit.rhs = 0.0;
            wit.relation = "=";
            wit.note =
                "lhs = |J(s_t)[(1-b) g_t + b sum_i w_i g_i] - [(1-b) J(s_t) g_t + b sum_i w_i "
                "J(s_i) g_i]| (parameter space, b = beta_fixed); equal only under (55)";
            c_level.witness = wit;
          }
        }
      }
    }
  }

  std::vector<ReadingReport> readings;
  readings.push_back(FusionReport("eq. 9 vs App. B d_t, one fixed beta (claimed equal)", c9b, true,
                                  "FuseGradient kRecursive vs kConvex, fixed beta"));
  readings.push_back(
      FusionReport("eq. 9 vs App. E eq. 45 with lambda_t = beta_t of eq. 10 (claimed "
                   "equal)",
                   c9e, true, "kRecursive (adaptive gate) vs (1-beta_t) g + beta_t hist"));
  readings.push_back(
      FusionReport("App. B d_t vs App. E eq. 45 with lambda_t = beta (claimed equal)", cbe, true,
                   "kConvex vs (1-lambda) g + lambda hist"));
  {
    ReadingReport r;
    r.name =
        "corrected: eq. 9 - convex = beta_t (grad_all_{t-1} - grad_hist_t); equal iff "
        "grad_all_{t-1} = grad_hist_t (beta_t > 0)";
    r.verdict = identity_err <= 1e-14 ? Verdict::kHolds : Verdict::kRefuted;
    r.evidence = fmt::format(
        "identity on every step of {} sequences: max relative error {:.1e}; min relative gap "
        "|grad_all_{{t-1}} - grad_hist_t| over t >= 2: {:.2e} (the regime is not reached)",
        seqs.size(), identity_err, min_gap);
    readings.push_back(r);
  }
  {
    ReadingReport r;
    r.name =
        "eq. 9's implicit history: grad_all_t = sum_i omega_i grad_i with sum omega_i = 1 - "
        "prod beta_j < 1 (not a retrieval average)";
    r.verdict = (mass_err <= 1e-13 && min_prod > 0.0) ? Verdict::kHolds : Verdict::kRefuted;
    r.evidence = fmt::format(
        "unrolled recursion vs eq. 9 and mass vs 1 - prod beta_j: max error {:.1e}; missing mass "
        "prod beta_j > 0 at every step (min {:.2e})",
        mass_err, min_prod);
    readings.push_back(r);
  }
  readings.push_back(FusionReport(
      "App. B at the parameter level (gbar = sum_i w_i J(s_i) grad_i) vs App. E's chain rule "
      "J(s_t) h_all (claimed equal)",
      c_level, true, "tanh policy with state-dependent Jacobian"));

  const bool forms_differ =
      readings[0].verdict == Verdict::kRefuted || readings[1].verdict == Verdict::kRefuted;
  const bool corrected_holds = readings[2].verdict == Verdict::kHolds &&
                               readings[3].verdict == Verdict::kHolds &&
                               readings[4].verdict == Verdict::kHolds;
  report.verdict =
      forms_differ ? Verdict::kRefuted : (corrected_holds ? Verdict::kHolds : Verdict::kRefuted);
  report.counterexample =
      readings[1].counterexample ? readings[1].counterexample : readings[0].counterexample;
  report.evidence = fmt::format(
      "{} Alg.-2 sequences: eq. 9 differs from the convex form (B/E) at {}/{} steps (max rel. "
      "diff {:.2f}); B = E exactly (max {:.0e}); eq. 9 - convex = beta_t(grad_all_{{t-1}} - "
      "grad_hist_t) to {:.0e}",
      seqs.size(), c9e.differ, c9e.steps, c9e.max_rel, cbe.max_rel, identity_err);
  report.corrected_statement =
      "App. B's d_t and App. E's eq. 45 are one rule, the convex form (1 - beta) grad_t + beta "
      "grad_hist_t, under lambda_t = beta (App. E allows lambda_t to vary; lambda_t = beta_t of "
      "eq. 10 is the adaptive convex form), provided App. B's gbar_t is read at the action level "
      "and pushed through the CURRENT Jacobian (gbar_t = J_pi(s_t) h_hist_t; with stored "
      "parameter gradients sum_i w_i J_pi(s_i) grad_i it differs unless (55)). Eq. 9 is a "
      "different rule: grad_all_t(eq. 9) - grad_all_t(convex) = beta_t (grad_all_{t-1} - "
      "grad_hist_t), so the two agree iff grad_all_{t-1} = grad_hist_t (eq. 10 clips beta_t >= "
      "eps > 0), e.g. for a memory that stores fused directions and returns the last one with "
      "weight 1 - not Alg. 2's memory of raw gradients, whose implicit weights under eq. 9 sum to "
      "1 - prod_j beta_j < 1. Under eq. 9 grad_hist enters only through the gate beta_t; at beta "
      "= 0 all forms reduce to grad_t.";
  report.readings = readings;
  return report;
}

}  // namespace

MNEMO_REGISTER_CLAIM("fusion-forms", AuditFusionForms);

}  // namespace mnemo::theory
