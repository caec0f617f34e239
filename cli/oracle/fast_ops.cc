// `mnemo oracle --backend fast`: the ops that agents/mnemo's batched float32 kernels implement,
// each answered by the kernel with a batch of one (docs/oracle-conformance.md, "The fast backend").
//
// Every handler reads and checks its fields with the readers ops.cc uses (op_readers.h: same
// fields, defaults from the same reference Options structs, same messages), then rounds the inputs
// to float, calls the kernel, and widens its float outputs to double. So an invalid request is
// ok:false like the reference's, and a valid one differs from the reference by the kernels' float
// storage only (measured by `mnemo oracle conform`).
//
//   similarity      RetrieveBatch (k = all, RetrievalDetail::kNeighbours), scores put back in key
//                   order
//   retrieve        RetrieveBatch (kNeighbours): indices, scores, weights, ∇_hist as the aggregate
//   fuse_gradient   FuseGradientBatch (β from AdaptiveGateBatch's eq. 10 inside, or a fixed β)
//   perturb_action  PerturbActionBatch
//   gaussian_prox   AlignGaussianBatch (forward closed form / reverse root find) with π_hist =
//                   (mean_hist, std_hist) as a barycentre history and π_θ = the anchor;
//                   kl_term is the kernel's KL diagnostic of that direction, w2_squared and
//                   objective are formed in double from the kernel's float minimiser.
//
// Left out, because no kernel of agents/mnemo computes them on their own (the agents need them
// only inside other steps): gaussian_w2, gaussian_kl (the alignment's diagnostics are between π_θ
// and π^align only), gaussian_barycenter (RetrieveHistoryBatch takes its weights from retrieval,
// not from the request), sinkhorn (no standalone batched Sinkhorn), categorical_fuse
// (Alg3CategoricalFuseBatch returns neither the plan nor Sinkhorn's message) and
// gaussian_sample_fuse (Alg3GaussianSampleFuseBatch draws its samples from an Rng; the op takes
// explicit samples). AlignCategoricalBatch (eq. 15's exact categorical prox) has no oracle op.
#include "cli/oracle/fast_ops.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "agents/mnemo/batched_alignment.h"
#include "agents/mnemo/batched_fusion.h"
#include "agents/mnemo/batched_retrieval.h"
#include "agents/mnemo/gradient_memory.h"
#include "cli/oracle/op_readers.h"
#include "cli/oracle/oracle.h"
#include "core/errors.h"
#include "reference/gaussian_prox.h"
#include "reference/gradient_fusion.h"
#include "reference/perturbed_action.h"
#include "reference/retrieval.h"
#include "reference/state_similarity.h"

namespace mnemo::oracle {
namespace {

// The kernels' float32 results, widened back for the response.
Json FloatsToJson(const Eigen::Ref<const Eigen::VectorXf>& v) {
  return ToJson(Eigen::VectorXd(v.cast<double>()));
}

// ---------------------------------------------------------------------------------------------
// Retrieval through RetrieveBatch with one query: the trace's rows become a GradientMemory of
// capacity m (FIFO, filled in row order, so the logical index of an item is its row).

struct FastRetrieval {
  std::vector<std::size_t> indices;
  Eigen::VectorXd scores, weights, aggregate;
};

FastRetrieval RetrieveOne(const Eigen::VectorXd& query,
                          const Eigen::MatrixXd& keys,
                          const Eigen::MatrixXd& values,
                          const RetrievalOptions& options) {
  const Eigen::Index m = keys.rows();
  const Eigen::Index state_dim = query.size();
  const Eigen::Index value_dim = values.cols();
  // GradientMemory needs positive dimensions; a 0-dimensional value (or state) is carried as one
  // zero entry and dropped again from the answer.
  const Eigen::Index memory_state_dim = std::max<Eigen::Index>(state_dim, 1);
  const Eigen::Index memory_value_dim = std::max<Eigen::Index>(value_dim, 1);
  EvolutionTraceOptions trace;
  trace.capacity = static_cast<std::size_t>(std::max<Eigen::Index>(m, 1));
  batched::GradientMemory memory(memory_state_dim, memory_value_dim, trace);
  Eigen::MatrixXf states = Eigen::MatrixXf::Zero(memory_state_dim, m);
  Eigen::MatrixXf gradients = Eigen::MatrixXf::Zero(memory_value_dim, m);
  if (state_dim > 0) states = keys.transpose().cast<float>();
  if (value_dim > 0) gradients = values.transpose().cast<float>();
  if (m > 0) memory.Insert(states, gradients);

  Eigen::MatrixXf queries = Eigen::MatrixXf::Zero(memory_state_dim, 1);
  if (state_dim > 0) queries.col(0) = query.cast<float>();
  batched::RetrievalWorkspace workspace;
  batched::BatchRetrieval out;
  batched::RetrieveBatch(memory, queries, options, workspace, out,
                         batched::RetrievalDetail::kNeighbours);

  FastRetrieval result;
  const Eigen::Index count = out.empty ? 0 : out.count(0);
  result.indices.reserve(static_cast<std::size_t>(count));
  result.scores.resize(count);
  result.weights.resize(count);
  for (Eigen::Index r = 0; r < count; ++r) {
    result.indices.push_back(static_cast<std::size_t>(out.indices(r, 0)));
    result.scores(r) = out.scores(r, 0);
    result.weights(r) = out.weights(r, 0);
  }
  result.aggregate = out.grad_hist.col(0).head(value_dim).cast<double>();
  return result;
}

// ---------------------------------------------------------------------------------------------
// Handlers.

Json FastSimilarity(const Json& request) {
  const Eigen::VectorXd query = ReadVector(request, "query");
  RetrievalOptions options;
  options.similarity = ReadSimilarityOptions(request, query.size());
  options.k = 0;  // every item: its score comes back with it
  options.Validate();
  const Eigen::MatrixXd keys = ReadKeys(request, query.size());
  RequireAttentionWithinLimits(options.similarity, keys.rows());
  const FastRetrieval retrieved =
      RetrieveOne(query, keys, Eigen::MatrixXd::Zero(keys.rows(), 1), options);
  Eigen::VectorXd scores = Eigen::VectorXd::Zero(keys.rows());
  for (std::size_t r = 0; r < retrieved.indices.size(); ++r)
    scores(static_cast<Eigen::Index>(retrieved.indices[r])) =
        retrieved.scores(static_cast<Eigen::Index>(r));
  Json response = Json::object();
  response["scores"] = ToJson(scores);
  return response;
}

Json FastRetrieve(const Json& request) {
  const RetrievalRequest r = ReadRetrievalRequest(request);
  const FastRetrieval result = RetrieveOne(r.query, r.keys, r.values, r.options);
  Json response = Json::object();
  response["indices"] = ToJson(result.indices);
  response["scores"] = ToJson(result.scores);
  response["weights"] = ToJson(result.weights);
  response["aggregate"] = ToJson(result.aggregate);
  return response;
}

Json FastFuseGradient(const Json& request) {
  GradientFusionOptions options;
  options.form = ParseFusionForm(ReadString(request, "form", ToString(options.form)), "form");
  options.alpha = ReadDouble(request, "alpha", options.alpha);
  options.eps = ReadDouble(request, "eps", options.eps);
  options.beta = ReadOptionalDouble(request, "beta");
  options.Validate();

  const Eigen::VectorXd grad = ReadVector(request, "grad");
  const Eigen::VectorXd grad_hist = ReadVector(request, "grad_hist");
  RequireSizeOf(grad_hist, grad.size(), "grad_hist", "the size of grad");
  const Eigen::VectorXd grad_all_prev =
      ReadVector(request, "grad_all_prev", Eigen::VectorXd::Zero(grad.size()));
  RequireSizeOf(grad_all_prev, grad.size(), "grad_all_prev", "the size of grad");

  const Eigen::MatrixXf g = grad.cast<float>();
  const Eigen::MatrixXf h = grad_hist.cast<float>();
  const Eigen::MatrixXf prev = grad_all_prev.cast<float>();
  Eigen::MatrixXf fused(grad.size(), 1);
  Eigen::VectorXf beta(1);
  batched::FuseGradientBatch(g, h, prev, options, fused, beta);
  Json response = Json::object();
  response["beta"] = static_cast<double>(beta(0));
  response["fused"] = FloatsToJson(fused.col(0));
  return response;
}

Json FastPerturbAction(const Json& request) {
  PerturbationSchedule schedule;
  schedule.lambda_min = ReadDouble(request, "lambda_min", schedule.lambda_min);
  schedule.lambda_max = ReadDouble(request, "lambda_max", schedule.lambda_max);
  schedule.t_max = ReadDouble(request, "t_max", schedule.t_max);
  schedule.eps = ReadDouble(request, "eps", schedule.eps);
  schedule.Validate();
  const double t = ReadDouble(request, "t");

  const Eigen::VectorXd action = ReadVector(request, "action");
  const Eigen::VectorXd direction = ReadVector(request, "direction");
  RequireSizeOf(direction, action.size(), "direction", "the size of action");

  const Eigen::MatrixXf a = action.cast<float>();
  const Eigen::MatrixXf d = direction.cast<float>();
  Eigen::MatrixXf perturbed(action.size(), 1);
  const double lambda = batched::PerturbActionBatch(a, d, t, schedule, perturbed);
  Json response = Json::object();
  response["lambda"] = lambda;
  response["action"] = FloatsToJson(perturbed.col(0));
  return response;
}

Json FastGaussianProx(const Json& request) {
  const DiagGaussian hist = ReadGaussian(request, "mean_hist", "std_hist");
  const DiagGaussian anchor = ReadGaussian(request, "mean_anchor", "std_anchor");
  RequireSizeOf(anchor.mean, hist.mean.size(), "mean_anchor", "the size of mean_hist");
  const double rho = ReadDouble(request, "rho");
  RequirePositive(rho, "rho");
  batched::AlignmentOptions options;
  options.rho = rho;
  options.kl = ParseProxKL(ReadString(request, "kl", ToString(ProxKL::kForward)), "kl");

  // π_hist as the barycentre history of one query; π_θ = the anchor.
  batched::HistoryBatch history;
  history.kind = batched::PolicyKind::kDiagGaussian;
  history.form = HistoryForm::kBarycenter;
  history.mean = hist.mean.cast<float>();
  history.std = hist.std.cast<float>();
  history.empty = false;
  const Eigen::MatrixXf mean_theta = anchor.mean.cast<float>();
  const Eigen::MatrixXf std_theta = anchor.std.cast<float>();
  batched::AlignmentWorkspace workspace;
  batched::AlignmentBatch out;
  batched::AlignGaussianBatch(history, mean_theta, std_theta, options, workspace, out);
  if (out.failures > 0)
    throw NonFiniteOutput("std", "std: no minimiser found (the kernel's root find failed)");

  const Eigen::VectorXd mean = out.mean.col(0).cast<double>();
  const Eigen::VectorXd std = out.std.col(0).cast<double>();
  const Eigen::VectorXd hist_mean = history.mean.col(0).cast<double>();
  const Eigen::VectorXd hist_std = history.std.col(0).cast<double>();
  const double w2_squared = (mean - hist_mean).squaredNorm() + (std - hist_std).squaredNorm();
  const double kl_term = options.kl == ProxKL::kForward
                             ? static_cast<double>(out.kl_align_theta(0))   // KL(π ‖ anchor)
                             : static_cast<double>(out.kl_theta_align(0));  // KL(anchor ‖ π)
  Json response = Json::object();
  response["mean"] = ToJson(mean);
  response["std"] = ToJson(std);
  response["objective"] = w2_squared + rho * kl_term;
  response["w2_squared"] = w2_squared;
  response["kl_term"] = kl_term;
  return response;
}

Json ListFastOps(const Json& /*request*/);

constexpr std::array kFastOps = {
    Op{"similarity", "kernel alpha eps query keys [w_query w_key]", "scores", FastSimilarity},
    Op{"retrieve", "query keys values kernel alpha eps weighting temperature k | k_min k_max",
       "indices scores weights aggregate", FastRetrieve},
    Op{"fuse_gradient", "form grad grad_hist grad_all_prev alpha eps [beta]", "beta fused",
       FastFuseGradient},
    Op{"perturb_action", "action direction t lambda_min lambda_max t_max eps", "lambda action",
       FastPerturbAction},
    Op{"gaussian_prox", "mean_hist std_hist mean_anchor std_anchor rho kl",
       "mean std objective w2_squared kl_term", FastGaussianProx},
    Op{"ops", "(none)", "ops version mnemo_version backend", ListFastOps},
};

Json ListFastOps(const Json& /*request*/) {
  Json names = Json::array();
  for (const Op& op : kFastOps) names.push_back(std::string(op.name));
  Json response = Json::object();
  response["ops"] = std::move(names);
  response["version"] = std::string(kProtocolVersion);
  response["mnemo_version"] = std::string(MnemoVersion());
  response["backend"] = "fast";
  return response;
}

}  // namespace

std::span<const Op> FastOps() {
  return kFastOps;
}

std::span<const Op> Ops(Backend backend) {
  return backend == Backend::kFast ? FastOps() : Ops();
}

const Op* FindOp(std::string_view name, Backend backend) {
  for (const Op& op : Ops(backend))
    if (op.name == name) return &op;
  return nullptr;
}

std::string OpNames(Backend backend) {
  std::string names;
  for (const Op& op : Ops(backend)) {
    if (!names.empty()) names += ", ";
    names += op.name;
  }
  return names;
}

}  // namespace mnemo::oracle
