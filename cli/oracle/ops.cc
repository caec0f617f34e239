// One handler per op. Each reads its fields, checks the shapes the reference cannot name in the
// request's own words (sizes relative to other fields), calls the reference operator and returns
// its results. Defaults come from the reference Options structs, so the oracle and the library
// cannot drift apart. Field names and defaults are documented in docs/oracle.md.
#include "cli/oracle/ops.h"

#include <fmt/format.h>

#include <array>
#include <string>
#include <vector>

#include "cli/oracle/op_readers.h"
#include "cli/oracle/oracle.h"
#include "core/errors.h"
#include "reference/adaptive_gate.h"
#include "reference/categorical_fusion.h"
#include "reference/diag_gaussian.h"
#include "reference/gaussian_barycenter.h"
#include "reference/gaussian_kl.h"
#include "reference/gaussian_prox.h"
#include "reference/gaussian_sample_fusion.h"
#include "reference/gaussian_w2.h"
#include "reference/gradient_fusion.h"
#include "reference/perturbed_action.h"
#include "reference/retrieval.h"
#include "reference/sinkhorn.h"
#include "reference/state_similarity.h"

namespace mnemo::oracle {
namespace {

// Sinkhorn's options (sinkhorn.h); defaults ε = 0.1, 1000 sweeps, tol 1e-9, log domain.
SinkhornOptions ReadSinkhornOptions(const Json& request) {
  SinkhornOptions options;
  options.epsilon = ReadDouble(request, "epsilon", options.epsilon);
  options.max_iter = ReadInt(request, "max_iter", options.max_iter);
  if (options.max_iter > kMaxSinkhornIterations)
    ThrowInvalid("max_iter", fmt::format("must be at most {}, the limit (got {})",
                                         kMaxSinkhornIterations, options.max_iter));
  options.tol = ReadDouble(request, "tol", options.tol);
  options.domain =
      ParseSinkhornDomain(ReadString(request, "domain", ToString(options.domain)), "domain");
  options.Validate();
  return options;
}

// The limits of a Sinkhorn solve with an n × m plan (docs/oracle.md, "Limits"), checked before
// the plan exists. `field` is the request field that sets its size.
void RequireSinkhornWithinLimits(Eigen::Index n,
                                 Eigen::Index m,
                                 const SinkhornOptions& options,
                                 std::string_view field) {
  const auto entries = static_cast<std::size_t>(n) * static_cast<std::size_t>(m);
  if (entries > kMaxPlanEntries)
    ThrowInvalid(field, fmt::format("the plan would have {} entries ({} x {}), more than the limit "
                                    "{}",
                                    entries, n, m, kMaxPlanEntries));
  const double work = static_cast<double>(entries) * options.max_iter;
  if (work > kMaxSinkhornWork)
    ThrowInvalid(
        "max_iter",
        fmt::format("{} sweeps of a {} x {} plan are {} entry updates, more than the "
                    "limit {}",
                    options.max_iter, n, m, FormatDouble(work), FormatDouble(kMaxSinkhornWork)));
}

// The convergence report shared by the ops that run Sinkhorn.
void AddSinkhornReport(const SinkhornResult& result, Json& response) {
  response["iterations"] = result.iterations;
  response["marginal_error"] = result.marginal_error;
  response["converged"] = result.converged;
}

// A numerical outcome that leaves no valid answer (a prox search out of the range of doubles, a
// fused Gaussian with σ̃ = 0, a plan without mass): answered ok:false with "<field>: <problem>".
// NonFiniteOutput is the oracle's type for results that cannot be printed; HandleLine answers it
// with its message verbatim, without the "internal error" of a bug.
[[noreturn]] void FailNumerically(std::string_view field, std::string_view problem) {
  throw NonFiniteOutput(std::string(field), fmt::format("{}: {}", field, problem));
}

SampleTransport ParseSampleTransport(std::string_view name, std::string_view field) {
  if (name == "as_written") return SampleTransport::kAsWritten;
  if (name == "barycentric_projection") return SampleTransport::kBarycentricProjection;
  ThrowInvalid(field, fmt::format("must be one of as_written, barycentric_projection (got {})",
                                  QuoteString(name)));
}

// ---------------------------------------------------------------------------------------------
// Handlers, in the order of docs/oracle.md.

// κ(query, keys[i]) for every key (eq. 19, 59, 60, 61).
Json Similarity(const Json& request) {
  const Eigen::VectorXd query = ReadVector(request, "query");
  const SimilarityOptions options = ReadSimilarityOptions(request, query.size());
  const Eigen::MatrixXd keys = ReadKeys(request, query.size());
  RequireAttentionWithinLimits(options, keys.rows());
  Json response = Json::object();
  response["scores"] = ToJson(SimilarityScores(query, keys, options));
  return response;
}

// Top-k neighbours, their weights and the aggregate Σ w_i ξ_i (eq. 14, 20, 21, 58, 60).
Json Retrieve(const Json& request) {
  const RetrievalRequest r = ReadRetrievalRequest(request);
  const RetrievalResult result = Retrieve(r.query, r.keys, r.values, r.options);
  Json response = Json::object();
  response["indices"] = ToJson(result.indices);
  response["scores"] = ToJson(result.scores);
  response["weights"] = ToJson(result.weights);
  response["aggregate"] = ToJson(result.aggregate);
  return response;
}

// ∇_t^all of eq. 9 (recursive) or App. B/E (convex), with β_t of eq. 10 or a fixed β.
Json FuseGradientOp(const Json& request) {
  GradientFusionOptions options;  // defaults: recursive, α = 1, ε = 1e-8, adaptive β
  options.form = ParseFusionForm(ReadString(request, "form", ToString(options.form)), "form");
  options.alpha = ReadDouble(request, "alpha", options.alpha);
  options.eps = ReadDouble(request, "eps", options.eps);
  options.beta = ReadOptionalDouble(request, "beta");
  options.Validate();

  const Eigen::VectorXd grad = ReadVector(request, "grad");
  const Eigen::VectorXd grad_hist = ReadVector(request, "grad_hist");
  RequireSizeOf(grad_hist, grad.size(), "grad_hist", "the size of grad");
  // ∇_0^all := 0 (eq. 9); unused by the convex form.
  const Eigen::VectorXd grad_all_prev =
      ReadVector(request, "grad_all_prev", Eigen::VectorXd::Zero(grad.size()));
  RequireSizeOf(grad_all_prev, grad.size(), "grad_all_prev", "the size of grad");

  const FusedGradient result = FuseGradient(grad, grad_hist, grad_all_prev, options);
  Json response = Json::object();
  response["beta"] = result.beta;
  response["fused"] = ToJson(result.fused);
  return response;
}

// λ_t and a_pert of eq. 11.
Json PerturbActionOp(const Json& request) {
  PerturbationSchedule schedule;  // defaults: λ_min = 0, λ_max = 0.1, T_max = 1, ε = 1e-8
  schedule.lambda_min = ReadDouble(request, "lambda_min", schedule.lambda_min);
  schedule.lambda_max = ReadDouble(request, "lambda_max", schedule.lambda_max);
  schedule.t_max = ReadDouble(request, "t_max", schedule.t_max);
  schedule.eps = ReadDouble(request, "eps", schedule.eps);
  schedule.Validate();
  const double t = ReadDouble(request, "t");

  const Eigen::VectorXd action = ReadVector(request, "action");
  const Eigen::VectorXd direction = ReadVector(request, "direction");
  RequireSizeOf(direction, action.size(), "direction", "the size of action");

  const PerturbedAction result = PerturbAction(action, direction, t, schedule);
  Json response = Json::object();
  response["lambda"] = result.lambda;
  response["action"] = ToJson(result.action);
  return response;
}

// The two Gaussians a, b of gaussian_w2 and gaussian_kl.
std::array<DiagGaussian, 2> ReadGaussianPair(const Json& request) {
  DiagGaussian a = ReadGaussian(request, "mean_a", "std_a");
  DiagGaussian b = ReadGaussian(request, "mean_b", "std_b");
  RequireSizeOf(b.mean, a.dim(), "mean_b", "the size of mean_a");
  return {std::move(a), std::move(b)};
}

// W_2²(a, b) in closed form.
Json GaussianW2Op(const Json& request) {
  const auto [a, b] = ReadGaussianPair(request);
  Json response = Json::object();
  response["w2_squared"] = GaussianW2Squared(a, b);
  return response;
}

// KL(a ‖ b) in closed form.
Json GaussianKLOp(const Json& request) {
  const auto [a, b] = ReadGaussianPair(request);
  Json response = Json::object();
  response["kl"] = GaussianKL(a, b);
  return response;
}

// The W_2 barycentre μ = Σ w_i μ_i, σ = Σ w_i σ_i (Alg. 3 line 18).
Json GaussianBarycenterOp(const Json& request) {
  const Eigen::MatrixXd means = ReadMatrix(request, "means");
  const Eigen::MatrixXd stds = ReadMatrix(request, "stds");
  const Eigen::VectorXd weights = ReadVector(request, "weights");
  RequireNonEmpty(means.rows(), "means");
  RequireNonEmpty(means.cols(), "means");
  RequireRows(stds, means.rows(), "stds", "one per row of means");
  RequireCols(stds, means.cols(), "stds", "the row size of means");
  RequireAllPositive(stds, "stds");
  RequireSizeOf(weights, means.rows(), "weights", "one per row of means");
  RequireProbabilityVector(weights, "weights");

  std::vector<DiagGaussian> components;
  components.reserve(static_cast<std::size_t>(means.rows()));
  for (Eigen::Index i = 0; i < means.rows(); ++i)
    components.push_back({.mean = means.row(i).transpose(), .std = stds.row(i).transpose()});

  const DiagGaussian result = GaussianBarycenter(components, weights);
  Json response = Json::object();
  response["mean"] = ToJson(result.mean);
  response["std"] = ToJson(result.std);
  return response;
}

// argmin_π W_2²(π, hist) + ρ KL(·): eq. 15 (forward) or App. C (reverse).
Json GaussianProxOp(const Json& request) {
  const DiagGaussian hist = ReadGaussian(request, "mean_hist", "std_hist");
  const DiagGaussian anchor = ReadGaussian(request, "mean_anchor", "std_anchor");
  RequireSizeOf(anchor.mean, hist.dim(), "mean_anchor", "the size of mean_hist");
  const double rho = ReadDouble(request, "rho");
  RequirePositive(rho, "rho");
  const ProxKL direction = ParseProxKL(ReadString(request, "kl", ToString(ProxKL::kForward)), "kl");

  const GaussianProxResult result = GaussianProx(hist, anchor, rho, direction);
  if (!result.converged)
    FailNumerically("std", fmt::format("no minimiser found ({})", result.message));
  Json response = Json::object();
  response["mean"] = ToJson(result.minimiser.mean);
  response["std"] = ToJson(result.minimiser.std);
  response["objective"] = result.objective;
  response["w2_squared"] = result.w2_squared;
  response["kl_term"] = result.kl;
  return response;
}

// The entropic plan of eq. 16 by Sinkhorn's iteration.
Json SinkhornOp(const Json& request) {
  const SinkhornOptions options = ReadSinkhornOptions(request);
  const Eigen::VectorXd a = ReadVector(request, "a");
  const Eigen::VectorXd b = ReadVector(request, "b");
  RequireSinkhornWithinLimits(a.size(), b.size(), options, "cost");
  const Eigen::MatrixXd cost = ReadMatrix(request, "cost");
  RequireRows(cost, a.size(), "cost", "the size of a");
  RequireCols(cost, b.size(), "cost", "the size of b");

  const SinkhornResult result = Sinkhorn(a, b, cost, options);
  Json response = Json::object();
  response["plan"] = ToJson(result.plan);
  response["transport_cost"] = result.transport_cost;
  response["objective"] = result.objective;
  AddSinkhornReport(result, response);
  response["message"] = result.message;
  return response;
}

// Alg. 3 lines 21–30: p̃ = normalised P*ᵀ p.
Json CategoricalFuseOp(const Json& request) {
  const SinkhornOptions options = ReadSinkhornOptions(request);
  const Eigen::VectorXd p = ReadVector(request, "p");
  const Eigen::VectorXd p_hist = ReadVector(request, "p_hist");
  RequireSizeOf(p_hist, p.size(), "p_hist", "the size of p");
  RequireSinkhornWithinLimits(p.size(), p.size(), options, "p");

  const CategoricalFusionResult result = CategoricalFuse(p, p_hist, options);
  if (!result.valid) FailNumerically("fused", result.message);
  Json response = Json::object();
  response["fused"] = ToJson(result.fused);
  response["plan"] = ToJson(result.sinkhorn.plan);
  AddSinkhornReport(result.sinkhorn, response);
  response["message"] = result.sinkhorn.message;
  return response;
}

// Alg. 3 lines 19, 24, 27–28 from explicit samples.
Json GaussianSampleFuseOp(const Json& request) {
  GaussianSampleFusionOptions options;  // defaults: as written, ddof 0, Sinkhorn defaults
  options.sinkhorn = ReadSinkhornOptions(request);
  options.transport =
      ParseSampleTransport(ReadString(request, "transport", "as_written"), "transport");
  options.ddof = ReadInt(request, "ddof", options.ddof);
  options.std_floor = ReadDouble(request, "std_floor", options.std_floor);
  options.Validate();

  const Eigen::MatrixXd samples_a = ReadMatrix(request, "samples_a");
  const Eigen::MatrixXd samples_b = ReadMatrix(request, "samples_b");
  // Line 28's std needs two samples; checked here so the error names the request's field.
  if (samples_a.rows() < 2)
    ThrowInvalid("samples_a",
                 fmt::format("needs at least 2 samples (rows) (got {})", samples_a.rows()));
  RequireNonEmpty(samples_a.cols(), "samples_a");
  RequireRows(samples_b, samples_a.rows(), "samples_b", "as many samples as samples_a");
  RequireCols(samples_b, samples_a.cols(), "samples_b", "the row size of samples_a");
  RequireSinkhornWithinLimits(samples_a.rows(), samples_b.rows(), options.sinkhorn, "samples_a");

  const GaussianSampleFusionResult result = GaussianSampleFuse(samples_a, samples_b, options);
  if (!result.valid) FailNumerically("std", result.message);
  Json response = Json::object();
  response["mean"] = ToJson(result.fused.mean);
  response["std"] = ToJson(result.fused.std);
  response["transported"] = ToJson(result.transported);
  response["plan"] = ToJson(result.sinkhorn.plan);
  AddSinkhornReport(result.sinkhorn, response);
  response["message"] = result.sinkhorn.message;
  response["floored"] = result.floored;
  return response;
}

// The op names and the protocol version, for clients to check what they talk to.
Json ListOps(const Json& /*request*/) {
  Json names = Json::array();
  for (const Op& op : Ops()) names.push_back(std::string(op.name));
  Json response = Json::object();
  response["ops"] = std::move(names);
  response["version"] = std::string(kProtocolVersion);
  response["mnemo_version"] = std::string(MnemoVersion());
  return response;
}

constexpr std::array kOps = {
    Op{"similarity", "kernel alpha eps query keys [w_query w_key]", "scores", Similarity},
    Op{"retrieve", "query keys values kernel alpha eps weighting temperature k | k_min k_max",
       "indices scores weights aggregate", Retrieve},
    Op{"fuse_gradient", "form grad grad_hist grad_all_prev alpha eps [beta]", "beta fused",
       FuseGradientOp},
    Op{"perturb_action", "action direction t lambda_min lambda_max t_max eps", "lambda action",
       PerturbActionOp},
    Op{"gaussian_w2", "mean_a std_a mean_b std_b", "w2_squared", GaussianW2Op},
    Op{"gaussian_kl", "mean_a std_a mean_b std_b", "kl", GaussianKLOp},
    Op{"gaussian_barycenter", "means stds weights", "mean std", GaussianBarycenterOp},
    Op{"gaussian_prox", "mean_hist std_hist mean_anchor std_anchor rho kl",
       "mean std objective w2_squared kl_term", GaussianProxOp},
    Op{"sinkhorn", "a b cost epsilon max_iter tol domain",
       "plan transport_cost objective iterations marginal_error converged message", SinkhornOp},
    Op{"categorical_fuse", "p p_hist epsilon max_iter tol domain",
       "fused plan iterations marginal_error converged message", CategoricalFuseOp},
    Op{"gaussian_sample_fuse",
       "samples_a samples_b epsilon transport ddof std_floor max_iter tol domain",
       "mean std transported plan iterations marginal_error converged message floored",
       GaussianSampleFuseOp},
    Op{"ops", "(none)", "ops version mnemo_version", ListOps},
};

}  // namespace

std::span<const Op> Ops() {
  return kOps;
}

const Op* FindOp(std::string_view name) {
  for (const Op& op : kOps)
    if (op.name == name) return &op;
  return nullptr;
}

std::string OpNames() {
  std::string names;
  for (const Op& op : kOps) {
    if (!names.empty()) names += ", ";
    names += op.name;
  }
  return names;
}

}  // namespace mnemo::oracle
