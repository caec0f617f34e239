// The request readers the oracle's op handlers share (ops.cc for the reference backend,
// fast_ops.cc for the fast one), so that both check a request alike and answer a bad one with the
// same message: shape checks that name the field and the field it must agree with, a diagonal
// Gaussian from two vector fields, κ's options and the trace's keys. Each throws
// mnemo::InvalidArgument naming the field (json_io.h's readers underneath).
#pragma once

#include <Eigen/Core>
#include <string_view>

#include "cli/oracle/json_io.h"
#include "reference/diag_gaussian.h"
#include "reference/retrieval.h"
#include "reference/state_similarity.h"

namespace mnemo::oracle {

// Eigen's own size checks are assertions (compiled out in release builds), so sizes are checked
// before any reference call: "<field>: has size 2, expected 3 (<reason>)".
void RequireSizeOf(const Eigen::VectorXd& v,
                   Eigen::Index expected,
                   std::string_view field,
                   std::string_view reason);
void RequireRows(const Eigen::MatrixXd& m,
                 Eigen::Index expected,
                 std::string_view field,
                 std::string_view reason);
void RequireCols(const Eigen::MatrixXd& m,
                 Eigen::Index expected,
                 std::string_view field,
                 std::string_view reason);

// A diagonal Gaussian from two vector fields; std entries must be > 0.
DiagGaussian ReadGaussian(const Json& request,
                          std::string_view mean_field,
                          std::string_view std_field);

// κ's options (state_similarity.h). `state_dim` is d_s, the size of the query.
SimilarityOptions ReadSimilarityOptions(const Json& request, Eigen::Index state_dim);

// The attention kernel's work, m·d·d_s for m keys (W_k is d × d_s), within its limit
// (kMaxAttentionWork).
void RequireAttentionWithinLimits(const SimilarityOptions& options, Eigen::Index keys);

// retrieve's options (retrieval.h): κ's, `weighting`, `temperature`, and `k` or `k_min`/`k_max`
// (giving k together with k_max, or k_min without k_max, is an error: the reference would silently
// ignore one of them).
RetrievalOptions ReadRetrievalOptions(const Json& request, Eigen::Index state_dim);

// retrieve's whole request: the query, the options, the keys and one value row per key (the
// attention work limit checked).
struct RetrievalRequest {
  Eigen::VectorXd query;
  RetrievalOptions options;
  Eigen::MatrixXd keys, values;
};
RetrievalRequest ReadRetrievalRequest(const Json& request);

// The trace's keys s_1..s_m as rows; an empty array is an empty trace of the query's dimension.
Eigen::MatrixXd ReadKeys(const Json& request, Eigen::Index state_dim);

}  // namespace mnemo::oracle
