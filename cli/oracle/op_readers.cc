#include "cli/oracle/op_readers.h"

#include <fmt/format.h>

#include "core/errors.h"

namespace mnemo::oracle {

void RequireSizeOf(const Eigen::VectorXd& v,
                   Eigen::Index expected,
                   std::string_view field,
                   std::string_view reason) {
  if (v.size() != expected)
    ThrowInvalid(field, fmt::format("has size {}, expected {} ({})", v.size(), expected, reason));
}

void RequireRows(const Eigen::MatrixXd& m,
                 Eigen::Index expected,
                 std::string_view field,
                 std::string_view reason) {
  if (m.rows() != expected)
    ThrowInvalid(field, fmt::format("has {} rows, expected {} ({})", m.rows(), expected, reason));
}

void RequireCols(const Eigen::MatrixXd& m,
                 Eigen::Index expected,
                 std::string_view field,
                 std::string_view reason) {
  if (m.cols() != expected)
    ThrowInvalid(field,
                 fmt::format("rows have {} entries, expected {} ({})", m.cols(), expected, reason));
}

// A diagonal Gaussian from two vector fields; std entries must be > 0.
DiagGaussian ReadGaussian(const Json& request,
                          std::string_view mean_field,
                          std::string_view std_field) {
  DiagGaussian g{.mean = ReadVector(request, mean_field), .std = ReadVector(request, std_field)};
  RequireNonEmpty(g.mean.size(), mean_field);
  RequireSizeOf(g.std, g.mean.size(), std_field, fmt::format("the size of {}", mean_field));
  RequireAllPositive(g.std, std_field);
  return g;
}

// κ's options (state_similarity.h). `state_dim` is d_s, the size of the query.
SimilarityOptions ReadSimilarityOptions(const Json& request, Eigen::Index state_dim) {
  SimilarityOptions options;  // defaults: mixed, α = 0.5, ε = 1e-8
  options.kernel =
      ParseSimilarityKernel(ReadString(request, "kernel", ToString(options.kernel)), "kernel");
  options.alpha = ReadDouble(request, "alpha", options.alpha);
  options.eps = ReadDouble(request, "eps", options.eps);
  if (options.kernel == SimilarityKernel::kAttention) {
    // eq. 61: W_q, W_k ∈ R^{d×d_s}, one d for both.
    options.w_query = ReadMatrix(request, "w_query");
    options.w_key = ReadMatrix(request, "w_key");
    RequireNonEmpty(options.w_query.rows(), "w_query");
    RequireCols(options.w_query, state_dim, "w_query", "the size of query");
    RequireRows(options.w_key, options.w_query.rows(), "w_key", "the rows of w_query");
    RequireCols(options.w_key, state_dim, "w_key", "the size of query");
  }
  options.Validate();
  return options;
}

// The attention kernel's work, m·d·d_s for m keys (W_k is d × d_s), within its limit.
void RequireAttentionWithinLimits(const SimilarityOptions& options, Eigen::Index keys) {
  if (options.kernel != SimilarityKernel::kAttention) return;
  const double work = static_cast<double>(keys) * static_cast<double>(options.w_key.rows()) *
                      static_cast<double>(options.w_key.cols());
  if (work > kMaxAttentionWork)
    ThrowInvalid("keys", fmt::format("{} keys through a {} x {} w_key are {} products, more than "
                                     "the limit {}",
                                     keys, options.w_key.rows(), options.w_key.cols(),
                                     FormatDouble(work), FormatDouble(kMaxAttentionWork)));
}

// The trace's keys s_1..s_m as rows; an empty array is an empty trace of the query's dimension.
Eigen::MatrixXd ReadKeys(const Json& request, Eigen::Index state_dim) {
  Eigen::MatrixXd keys = ReadMatrix(request, "keys");
  if (keys.rows() == 0) return Eigen::MatrixXd(0, state_dim);
  RequireCols(keys, state_dim, "keys", "the size of query");
  return keys;
}

RetrievalOptions ReadRetrievalOptions(const Json& request, Eigen::Index state_dim) {
  RetrievalOptions options;  // defaults: softmax, τ = 1, k = 0 (all)
  options.similarity = ReadSimilarityOptions(request, state_dim);
  options.weighting =
      ParseWeighting(ReadString(request, "weighting", ToString(options.weighting)), "weighting");
  options.temperature = ReadDouble(request, "temperature", options.temperature);
  options.k = ReadCount(request, "k", options.k);
  options.k_min = ReadCount(request, "k_min", options.k_min);
  options.k_max = ReadCount(request, "k_max", options.k_max);
  // The reference silently ignores k when k_max > 0, and k_min without k_max; a request that
  // sets them is more likely a mistake than an intent, so say so.
  if (options.k > 0 && options.k_max > 0)
    ThrowInvalid("k", fmt::format("give either k or k_min/k_max, not both (got k = {}, k_max = {})",
                                  options.k, options.k_max));
  if (options.k_min > 0 && options.k_max == 0)
    ThrowInvalid("k_min",
                 fmt::format("requires k_max > 0 (got k_min = {}, k_max = 0)", options.k_min));
  options.Validate();
  return options;
}

RetrievalRequest ReadRetrievalRequest(const Json& request) {
  RetrievalRequest r;
  r.query = ReadVector(request, "query");
  r.options = ReadRetrievalOptions(request, r.query.size());
  r.keys = ReadKeys(request, r.query.size());
  RequireAttentionWithinLimits(r.options.similarity, r.keys.rows());
  r.values = ReadMatrix(request, "values");
  if (r.keys.rows() > 0 || r.values.rows() > 0)
    RequireRows(r.values, r.keys.rows(), "values", "one per row of keys");
  return r;
}

}  // namespace mnemo::oracle
