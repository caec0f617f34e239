// Claim E — App. E, "Non-equivalence to any Adam-style momentum" (eq. 51–55), as the paper states
// it. For a single-sample update,
//   g_t = J_π(s_t)ᵀ h_t,   g̃_t = J_π(s_t)ᵀ[(1 − λ_t) h_t + λ_t Σ_{i≤m_t} w_i(s_t) h_i]     (51)
// with 0 ≤ λ_t ≤ 1 and attention weights w_i(s_t) (eq. 43). Suppose scalars α_{t,i}, depending on t
// but not on the data {(s_i, h_i)}, give g̃_t = Σ_i α_{t,i} g_i for all sequences (52). Comparing
// coefficients (54): "Unless J_π(s_i) = J_π(s_t) for all i with w_i(s_t) > 0 (55) and the weights
// w_i(s_t) are independent of s_t, this system has no solution valid for all trajectories."
//
// The check (J convention of notation.md: J_π is d_θ × d_a, the direction is J_π h): for t ≤ 6
// and N = 8 random sequences at once, stack eq. 52 into G α = b (G's column i holds J_π(s_i) h_i
// of every sequence, b holds g̃_t) and compute min_α ‖Gα − b‖/‖b‖ with a certified lower bound
// (theory/momentum_system.h). A solution exists when an explicit α reproduces b to 1e-12
// (relative); none exists when the certified lower bound exceeds 1e-8. Memory = the t items
// including the current one (m_t = t, so that eq. 54's case i = t applies). Policy π_θ(s) = b +
// ε W tanh(Us) (J_π state-dependent iff ε > 0); weights by reference/retrieval.h (attention kernel
// eq. 61, softmax eq. 58); states carry a constant last coordinate, so a query that reads only it
// gives weights that depend on the keys s_i but not on s_t.
//
// Instance classes (J: ε > 0 or ε = 0; w: attention / uniform / key-only; λ):
//   generic      ε > 0, attention, λ ∈ (0, 1]       (55) fails, w depends on s_t
//   J-only       ε > 0, uniform,   λ ∈ (0, 1]       (55) fails, w independent of the data
//   w-only       ε = 0, attention, λ ∈ (0, 1]       (55) holds, w depends on s_t
//   lambda=0     ε > 0, attention, λ = 0            (55) fails, w depends on s_t
//   exceptional  ε = 0, uniform,   λ ∈ (0, 1]       (55) holds, w independent of the data
//   key-only     ε = 0, key-only,  λ ∈ (0, 1]       (55) holds, w independent of s_t (not of s_i)
//   lambda(s)    ε = 0, uniform,   λ = σ(aᵀ s_t)    (55) holds, w independent, λ state-dependent
// The claim concerns LINEAR schemes g̃ = Σ α g_i with fixed α (Adam's first moment is one, with
// α_{t,i} = (1−β₁)β₁^{t−i}); Adam's normalisation m/√v is nonlinear and is not covered.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/rng.h"
#include "reference/adaptive_gate.h"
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

constexpr double kExistTol = 1e-12;  // an explicit α reproduces g̃ to this relative residual
constexpr double kAbsentTol = 1e-8;  // certified lower bound above this: no α exists
constexpr Index kEStateDim = 3;      // 2 random coordinates and a constant 1
constexpr Index kActionDim = 2;
constexpr Index kHidden = 3;
constexpr int kSequences = 8;

enum class WeightModel { kAttention, kUniform, kKeyOnly };
enum class LambdaModel { kConstant, kZero, kStateDependent };

struct InstanceClass {
  const char* name;
  bool state_dependent_jacobian;  // ε > 0
  WeightModel weights;
  LambdaModel lambda;
  bool paper_condition;      // (55) and w independent of s_t, as the paper states the exception
  bool corrected_condition;  // λ = 0, or [J constant, w independent of all data, λ constant]
};

const std::vector<InstanceClass>& Classes() {
  static const std::vector<InstanceClass> classes = {
      {"generic", true, WeightModel::kAttention, LambdaModel::kConstant, false, false},
      {"J-only", true, WeightModel::kUniform, LambdaModel::kConstant, false, false},
      {"w-only", false, WeightModel::kAttention, LambdaModel::kConstant, false, false},
      {"lambda=0", true, WeightModel::kAttention, LambdaModel::kZero, false, true},
      {"exceptional", false, WeightModel::kUniform, LambdaModel::kConstant, true, true},
      {"key-only", false, WeightModel::kKeyOnly, LambdaModel::kConstant, true, false},
      {"lambda(s)", false, WeightModel::kUniform, LambdaModel::kStateDependent, true, false},
  };
  return classes;
}

struct EInstance {
  const InstanceClass* cls = nullptr;
  TanhPolicy policy;
  RetrievalOptions retrieval;
  double lambda = 0.0;    // λ_t (constant models)
  VectorXd lambda_slope;  // a of λ(s_t) = σ(aᵀ s_t)
  int t = 2;
  std::vector<MatrixXd> states;  // per sequence, t × d_s (row i = s_{i+1})
  std::vector<MatrixXd> grads;   // per sequence, t × d_a (row i = h_{i+1})
};

struct EOutcome {
  MatrixXd G;                     // stacked eq. 52: column i = J_π(s_i) h_i over all sequences
  VectorXd b;                     // stacked g̃_t (eq. 51)
  VectorXd candidate;             // the α the coefficient comparison (54) suggests
  double candidate_residual = 0;  // ‖G α_cand − b‖ / ‖b‖
  LeastSquaresCertificate ls;
  double jacobian_spread = 0;  // max_{n,i} ‖J_π(s_i) − J_π(s_t)‖_F: (55) violated if > 0
  bool exists = false;
  bool absent = false;
};

// A random instance of `cls`, near the boundary of the exception: ε down to 0.03 (J nearly
// constant), τ up to 30 (weights nearly uniform), λ down to 0.01.
EInstance RandomEInstance(const InstanceClass& cls, Rng& rng) {
  EInstance inst;
  inst.cls = &cls;
  inst.policy.U = claim_sampling::RandomMatrix(kHidden, kEStateDim, rng);
  inst.policy.action_dim = kActionDim;
  inst.policy.epsilon =
      cls.state_dependent_jacobian ? claim_sampling::LogUniform(0.03, 1.0, rng) : 0.0;
  SimilarityOptions& sim = inst.retrieval.similarity;
  sim.kernel = SimilarityKernel::kAttention;
  const Index d_proj = 2;
  sim.w_key = claim_sampling::RandomMatrix(d_proj, kEStateDim, rng);
  switch (cls.weights) {
    case WeightModel::kAttention:
      sim.w_query = claim_sampling::RandomMatrix(d_proj, kEStateDim, rng);  // q(s_t) = W_q s_t
      break;
    case WeightModel::kUniform:
      sim.w_query = MatrixXd::Zero(d_proj, kEStateDim);  // κ ≡ 0: w_i = 1/m_t
      break;
    case WeightModel::kKeyOnly:
      // q reads only the constant coordinate: q(s_t) is the same for every s_t.
      sim.w_query = MatrixXd::Zero(d_proj, kEStateDim);
      sim.w_query.col(kEStateDim - 1) = claim_sampling::RandomMatrix(d_proj, 1, rng);
      break;
  }
  inst.retrieval.weighting = Weighting::kSoftmax;
  inst.retrieval.temperature = claim_sampling::LogUniform(0.3, 30.0, rng);
  inst.retrieval.k = 0;  // all m_t items
  switch (cls.lambda) {
    case LambdaModel::kConstant:
      inst.lambda = rng.Uniform01() < 0.2 ? 1.0 : claim_sampling::LogUniform(0.01, 1.0, rng);
      break;
    case LambdaModel::kZero:
      inst.lambda = 0.0;
      break;
    case LambdaModel::kStateDependent:
      inst.lambda_slope = claim_sampling::RandomMatrix(kEStateDim, 1, rng);
      break;
  }
  inst.t = 2 + static_cast<int>(rng.Uniform01() * 5);  // 2..6
  for (int n = 0; n < kSequences; ++n) {
    MatrixXd s = claim_sampling::RandomMatrix(inst.t, kEStateDim, rng);
    s.col(kEStateDim - 1).setOnes();
    inst.states.push_back(s);
    inst.grads.push_back(claim_sampling::RandomMatrix(inst.t, kActionDim, rng));
  }
  return inst;
}

double LambdaAt(const EInstance& inst, const VectorXd& s_t) {
  if (inst.cls->lambda == LambdaModel::kStateDependent)
    return Sigmoid(inst.lambda_slope.dot(s_t));  // λ_t = σ(aᵀ s_t) ∈ (0, 1)
  return inst.lambda;
}

// Retrieval weights w_i(s_t) over the t items, in item order.
VectorXd WeightsInItemOrder(const EInstance& inst, const MatrixXd& states, const MatrixXd& grads) {
  const VectorXd s_t = states.row(inst.t - 1).transpose();
  const RetrievalResult r = Retrieve(s_t, states, grads, inst.retrieval);
  VectorXd w = VectorXd::Zero(inst.t);
  for (std::size_t j = 0; j < r.indices.size(); ++j) w(r.indices[j]) = r.weights(j);
  return w;
}

EOutcome Solve(const EInstance& inst) {
  const Index dt = inst.policy.ParamDim();
  const int t = inst.t;
  EOutcome out;
  out.G = MatrixXd::Zero(dt * kSequences, t);
  out.b = VectorXd::Zero(dt * kSequences);
  for (int n = 0; n < kSequences; ++n) {
    const MatrixXd& S = inst.states[n];
    const MatrixXd& H = inst.grads[n];
    const VectorXd s_t = S.row(t - 1).transpose();
    const MatrixXd J_t = inst.policy.Jacobian(s_t);
    for (int i = 0; i < t; ++i) {
      const MatrixXd J_i = inst.policy.Jacobian(S.row(i).transpose());
      out.G.block(n * dt, i, dt, 1) = J_i * H.row(i).transpose();  // g_i = J_π(s_i) h_i
      out.jacobian_spread = std::max(out.jacobian_spread, (J_i - J_t).norm());
    }
    // h_t^hist = Σ_i w_i(s_t) h_i (eq. 44, by reference Retrieve).
    const VectorXd s_query = s_t;
    const VectorXd h_hist = Retrieve(s_query, S, H, inst.retrieval).aggregate;
    const double lam = LambdaAt(inst, s_t);
    const VectorXd h_all = (1.0 - lam) * H.row(t - 1).transpose() + lam * h_hist;  // eq. 45
    out.b.segment(n * dt, dt) = J_t * h_all;  // g̃_t = J_π(s_t) h_t^all (eq. 51)
  }
  // Coefficient comparison (54) on the first sequence: α_{t,i} = λ w_i + (1 − λ) 1[i = t].
  const VectorXd w0 = WeightsInItemOrder(inst, inst.states[0], inst.grads[0]);
  const double lam0 = LambdaAt(inst, inst.states[0].row(t - 1).transpose());
  out.candidate = lam0 * w0;
  out.candidate(t - 1) += 1.0 - lam0;
  out.candidate_residual = (out.G * out.candidate - out.b).norm() / out.b.norm();
  out.ls = MinimalResidual(out.G, out.b);
  out.exists = std::min(out.candidate_residual, out.ls.relative_residual) <= kExistTol;
  out.absent = out.ls.certified_lower > kAbsentTol;
  return out;
}

nlohmann::json EInstanceJson(const EInstance& inst, const EOutcome& out) {
  nlohmann::json states = nlohmann::json::array(), grads = nlohmann::json::array();
  for (int n = 0; n < kSequences; ++n) {
    states.push_back(MatrixJson(inst.states[n]));
    grads.push_back(MatrixJson(inst.grads[n]));
  }
  nlohmann::json v = {
      {"class", inst.cls->name},
      {"policy", "pi_theta(s) = b + epsilon W tanh(U s), theta = (b, vec W) column-major"},
      {"U", MatrixJson(inst.policy.U)},
      {"epsilon", inst.policy.epsilon},
      {"weights", "softmax_i(<W_q s_t, W_k s_i> / sqrt(d) / tau) over the t items (eq. 58, 61)"},
      {"W_q", MatrixJson(inst.retrieval.similarity.w_query)},
      {"W_k", MatrixJson(inst.retrieval.similarity.w_key)},
      {"tau", inst.retrieval.temperature},
      {"t", inst.t},
      {"states", states},
      {"h", grads},
      {"alpha", VectorJson(out.candidate)},
      {"max_jacobian_spread", out.jacobian_spread},
      {"ls_relative_residual", out.ls.relative_residual},
      {"certified_lower_bound", out.ls.certified_lower}};
  if (inst.cls->lambda == LambdaModel::kStateDependent)
    v["lambda_slope"] = VectorJson(inst.lambda_slope);
  else
    v["lambda"] = inst.lambda;
  return v;
}

struct ClassSummary {
  int cases = 0, exists = 0, absent = 0;
  double min_certified = std::numeric_limits<double>::infinity();  // over cases
  double max_exist_residual = 0.0;  // max over cases of min(candidate, LS) residual
  std::optional<Witness> first_exists, first_absent;
};

ClaimReport AuditE(const AuditContext& ctx) {
  ClaimReport report;
  report.id = "E";
  report.title = "App. E: Mnemo-G is not reproducible by any (linear) Adam-style momentum";
  report.statement =
      "For g_t = J_pi(s_t)^T h_t and g~_t = J_pi(s_t)^T[(1 - lambda_t) h_t + lambda_t sum_i "
      "w_i(s_t) h_i] (eq. 51, 0 <= lambda_t <= 1), suppose scalars alpha_{t,i} depending on t but "
      "not on {h_i, s_i} give g~_t = sum_i alpha_{t,i} g_i for all sequences (eq. 52). Unless "
      "J_pi(s_i) = J_pi(s_t) for all i with w_i(s_t) > 0 (eq. 55) and the weights w_i(s_t) are "
      "independent of s_t, this system has no solution valid for all trajectories; hence no "
      "Adam-style momentum on {g_i} reproduces the Mnemo-G update.";
  report.tests = {"properties/e_momentum_prop.cc", "tests/theory/claim_e_test.cc"};

  Rng rng(ctx.seed + claim_seed::kE);
  const int per_class = ctx.Cases(500, 20000);
  std::vector<ClassSummary> summary(Classes().size());
  for (std::size_t c = 0; c < Classes().size(); ++c) {
    const InstanceClass& cls = Classes()[c];
    for (int k = 0; k < per_class; ++k) {
      const EInstance inst = RandomEInstance(cls, rng);
      const EOutcome out = Solve(inst);
      ClassSummary& s = summary[c];
      ++s.cases;
      s.min_certified = std::min(s.min_certified, out.ls.certified_lower);
      s.max_exist_residual = std::max(s.max_exist_residual,
                                      std::min(out.candidate_residual, out.ls.relative_residual));
      if (out.exists) {
        ++s.exists;
        if (!s.first_exists) {
          Witness w;
          w.values = EInstanceJson(inst, out);
          w.lhs = std::min(out.candidate_residual, out.ls.relative_residual);
          w.rhs = 0.0;
          w.relation = ">";
          w.note = fmt::format(
              "lhs = |G alpha - b|/|b| for the alpha shown (the claim: every alpha leaves a "
              "positive residual); here (55) {} (max |J(s_i) - J(s_t)|_F = {:.3g}) and the "
              "weights {} s_t",
              out.jacobian_spread > 0 ? "fails" : "holds", out.jacobian_spread,
              cls.weights == WeightModel::kAttention ? "depend on" : "do not depend on");
          s.first_exists = w;
        }
      }
      if (out.absent) {
        ++s.absent;
        if (!s.first_absent) {
          Witness w;
          w.values = EInstanceJson(inst, out);
          w.lhs = out.ls.certified_lower;
          w.rhs = kAbsentTol;
          w.relation = "<=";
          w.note =
              "lhs = certified lower bound on min_alpha |G alpha - b|/|b| (the converse claims a "
              "solution, i.e. lhs = 0): no data-independent alpha reproduces g~_t although (55) "
              "holds and the weights do not depend on s_t";
          s.first_absent = w;
        }
      }
    }
  }
  const auto idx = [](const char* name) {
    for (std::size_t c = 0; c < Classes().size(); ++c)
      if (std::string(Classes()[c].name) == name) return c;
    return Classes().size();
  };

  // Reading 1: necessity for λ_t ∈ (0, 1]: classes where the paper's condition fails, λ > 0.
  ReadingReport nec_pos;
  nec_pos.name = "necessity, lambda_t in (0, 1]: a solution implies (55) and s_t-independent w";
  {
    int cases = 0, absent = 0, exists = 0;
    double min_cert = std::numeric_limits<double>::infinity();
    for (const char* name : {"generic", "J-only", "w-only"}) {
      const ClassSummary& s = summary[idx(name)];
      cases += s.cases;
      absent += s.absent;
      exists += s.exists;
      min_cert = std::min(min_cert, s.min_certified);
      if (s.first_exists && !nec_pos.counterexample) nec_pos.counterexample = s.first_exists;
    }
    nec_pos.verdict =
        exists > 0 ? Verdict::kRefuted : (absent == cases ? Verdict::kHolds : Verdict::kIllPosed);
    nec_pos.evidence = fmt::format(
        "{} instances (generic, J-only, w-only; t in [2,6], 8 sequences): no alpha in {} "
        "(min certified relative residual {:.3e}), solution in {}",
        cases, absent, min_cert, exists);
  }
  // Reading 2: necessity as stated, λ_t ∈ [0, 1]: adds the boundary λ = 0.
  ReadingReport nec_all;
  nec_all.name = "necessity as stated, lambda_t in [0, 1] (includes the boundary lambda_t = 0)";
  {
    const ClassSummary& s = summary[idx("lambda=0")];
    nec_all.counterexample = s.first_exists ? s.first_exists : nec_pos.counterexample;
    nec_all.verdict = (s.exists > 0 || nec_pos.verdict == Verdict::kRefuted) ? Verdict::kRefuted
                                                                             : nec_pos.verdict;
    nec_all.evidence = fmt::format(
        "lambda_t = 0 with state-dependent J and attention weights: alpha = e_t reproduces "
        "g~_t in {}/{} instances (max residual {:.1e}) although (55) fails",
        s.exists, s.cases, s.max_exist_residual);
  }
  // Reading 3: the converse the "unless" suggests — (55) and s_t-independent w give a solution.
  ReadingReport converse;
  converse.name =
      "converse: (55) and s_t-independent weights imply a solution (the paper's exception)";
  {
    const ClassSummary& ex = summary[idx("exceptional")];
    const ClassSummary& ko = summary[idx("key-only")];
    const ClassSummary& ls = summary[idx("lambda(s)")];
    const bool fails = ko.absent > 0 || ls.absent > 0;
    converse.verdict =
        fails ? Verdict::kRefuted : (ex.exists == ex.cases ? Verdict::kHolds : Verdict::kIllPosed);
    converse.counterexample = ko.first_absent ? ko.first_absent : ls.first_absent;
    converse.evidence = fmt::format(
        "solution in {}/{} exceptional instances (J constant, uniform w, max residual {:.1e}); "
        "none in {}/{} key-only-weight instances (min certified {:.3e}) and {}/{} with "
        "state-dependent lambda (min certified {:.3e})",
        ex.exists, ex.cases, ex.max_exist_residual, ko.absent, ko.cases, ko.min_certified,
        ls.absent, ls.cases, ls.min_certified);
  }
  // Reading 4: the corrected characterisation, on every class.
  ReadingReport corrected;
  corrected.name =
      "corrected: a solution exists iff lambda_t = 0, or J_pi constant, w independent of ALL "
      "data and lambda_t constant";
  {
    int agree = 0, total = 0;
    for (std::size_t c = 0; c < Classes().size(); ++c) {
      const ClassSummary& s = summary[c];
      total += s.cases;
      agree += Classes()[c].corrected_condition ? s.exists : s.absent;
    }
    corrected.verdict = agree == total ? Verdict::kHolds : Verdict::kRefuted;
    corrected.evidence =
        fmt::format("{}/{} instances over 7 classes match the characterisation", agree, total);
  }

  if (nec_pos.verdict == Verdict::kRefuted)
    report.verdict = Verdict::kRefuted;
  else if (nec_all.verdict == Verdict::kRefuted || converse.verdict == Verdict::kRefuted)
    report.verdict =
        corrected.verdict == Verdict::kHolds ? Verdict::kHoldsWithCorrection : Verdict::kRefuted;
  else if (nec_pos.verdict == Verdict::kHolds && corrected.verdict == Verdict::kHolds)
    report.verdict = Verdict::kHolds;
  else
    report.verdict = Verdict::kIllPosed;  // inconclusive certificates: no verdict from numbers
  report.counterexample = nec_all.counterexample ? nec_all.counterexample : converse.counterexample;
  const ClassSummary& ko = summary[idx("key-only")];
  report.evidence = fmt::format(
      "{} certified LS systems over 7 classes: lambda>0 with (55) or s_t-independence failing "
      "-> no alpha (min certified rel. residual {:.2e}); lambda=0 -> alpha=e_t exact; "
      "exceptional -> solution (res {:.0e}); key-only weights -> none (min {:.2e})",
      per_class * static_cast<int>(Classes().size()),
      std::min({summary[idx("generic")].min_certified, summary[idx("J-only")].min_certified,
                summary[idx("w-only")].min_certified}),
      summary[idx("exceptional")].max_exist_residual, ko.min_certified);
  report.corrected_statement =
      "For t >= 2, weights w_i > 0 and h_i free: data-independent alpha_{t,i} with g~_t = sum_i "
      "alpha_{t,i} g_i for all sequences exist iff lambda_t = 0 (alpha = e_t), or lambda_t is a "
      "data-independent constant in (0, 1], J_pi(s) is the same for every state, and the weights "
      "w_i do not depend on the data at all (neither on s_t nor on the keys s_i); then alpha_{t,i} "
      "= lambda_t w_i + (1 - lambda_t) 1[i = t]. So for lambda_t in (0, 1] the paper's conditions "
      "(55) and s_t-independence are necessary but not sufficient. This concerns linear schemes "
      "only; Adam's normalisation m/sqrt(v) is nonlinear and is not covered.";
  report.readings = {nec_pos, nec_all, converse, corrected};
  return report;
}

}  // namespace

MNEMO_REGISTER_CLAIM("E", AuditE);

}  // namespace mnemo::theory
