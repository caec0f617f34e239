// Batched retrieval of ∇_hist (Alg. 2 line 13; eq. 14, 19–21, 58–61) for a whole minibatch of query
// states against the whole gradient memory, in float32 storage. The formulas, the k rules, the
// weightings and the tie-breaking are reference/retrieval.h's and reference/state_similarity.h's
// (RetrievalOptions is reused as is and documents the defaults):
//   κ_i = κ(s, s_i) (mixed, cosine, euclidean, inverse_distance, attention);
//   I_k(s) = the k highest κ_i, ties by the lower logical index (GradientMemory: 0 = oldest),
//            k from NeighbourCount (fixed k, all items for k = 0, or the adaptive k of eq. 20);
//   w_i over I_k(s) (softmax eq. 58, median_softmax eq. 21, exp_distance Alg. 3 line 15,
//            inverse_distance eq. 60), exponentials shifted by their maximum;
//   ∇_hist(s) = Σ_{i∈I_k(s)} w_i ∇_i (eq. 14, 58).
//
// Layout: queries are d_s × B (one state per column, as agents/nn's minibatches), the memory's keys
// are M × d_s, so all scores are ONE product S = K Q (M × B, nn::Gemm, no transposition) and each
// query's M scores are a contiguous column — the array the per-query selection runs over. ∇_hist is
// d_a × B, the layout of the actor's action-gradient input.
//
// How (two phases, so that the product's speed does not cost the reference's accuracy):
//   1. Selection, when k < m: S = K Q in float. From S, ‖q‖², ‖k‖² (dot kernels: qᵀk; distance
//      kernels: ‖q‖² + ‖k‖² − 2 qᵀk) every item gets an interval [lo_i, hi_i] that provably holds
//      its κ_i: the float error of a d-term dot product is at most γ_d ‖q‖ ‖k‖ (γ_d = d u/(1 − d
//      u), u = 2⁻²⁴), taken twice over. L = the k-th largest lo_i (selected among the few lo_i
//      above the k-th largest chunk maximum, a lower bound of it); the candidates are the items
//      with hi_i ≥ L, a superset of the true I_k(s) (k items have κ ≥ L, every other item has
//      κ ≤ hi < L). Why not just use S: ‖q‖² + ‖k‖² − 2 qᵀk cancels
//      near duplicates — with ‖q‖ = 3 and d = 11 its error is ~3e-5 in ‖q − k‖², i.e. 5e-3 in
//      ‖q − k‖ — and the nearest items are exactly the ones retrieval keeps.
//   2. Rescoring: the candidates' κ_i and ‖s − s_i‖ are recomputed directly, in double, from the
//      float-stored keys (the reference's formulas), then ordered by (κ desc, logical index asc)
//      with std::nth_element + std::sort over a preallocated buffer. When k = m there is no
//      selection and phase 1 is skipped: every item is rescored (dimension-major, vectorised over
//      the items) and ranked only for RetrievalDetail::kNeighbours.
//   Weights and ∇_hist are then computed in double and stored as float.
// Consequence: the retrieved indices are the reference's whenever its scores are separated by more
// than the double rounding of κ (~1e-15 relative), and the outputs differ from the reference on the
// same (float-representable) inputs by float rounding of the output only.
//
// Empty memory: ∇_hist = 0, count = 0, distances 0, `empty` = true (the reference's empty trace;
// the gate then gives β = σ(0) = 1/2, clipped, as adaptive_gate.h defines).
//
// Allocation: none after the first call with a given memory capacity, batch size and detail level
// (RetrievalWorkspace and BatchRetrieval grow once). nn::Gemm is allocation-free.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "agents/mnemo/gradient_memory.h"
#include "agents/nn/gemm.h"
#include "reference/retrieval.h"

namespace mnemo::batched {

enum class RetrievalDetail {
  kSummary,     ///< ∇_hist and the per-query diagnostics
  kNeighbours,  ///< also the indices, scores and weights of every I_k(s)
};

// The outputs of RetrieveBatch for B queries; column / entry b belongs to query b.
struct BatchRetrieval {
  Eigen::MatrixXf grad_hist;         ///< d_a × B, ∇_hist(s_b) (zero if the memory is empty)
  Eigen::VectorXi count;             ///< |I_k(s_b)|
  Eigen::VectorXi candidates;        ///< items rescored in phase 2 (≥ count; m when k = m)
  Eigen::VectorXf nearest_distance;  ///< min_{i∈I_k} ‖s_b − s_i‖ (0 if empty)
  Eigen::VectorXf mean_distance;     ///< Σ_{i∈I_k} w_i ‖s_b − s_i‖ (0 if empty)
  bool empty = true;                 ///< the memory had no items
  // kNeighbours only: k_cap × B, k_cap = NeighbourCount(capacity); rows ≥ count(b) are −1 / 0.
  Eigen::MatrixXi indices;  ///< logical indices of I_k(s_b), by decreasing κ, ties by index
  Eigen::MatrixXd scores;   ///< κ_i, as rescored (double)
  Eigen::MatrixXd weights;  ///< w_i (double)
};

// The rescored data of one candidate.
struct RetrievalCandidate {
  double score = 0.0;     // κ_i
  double distance = 0.0;  // ‖s − s_i‖
  std::uint32_t logical = 0;
  std::uint32_t slot = 0;
};

// Scratch for RetrieveBatch; grows on first use, then reused. The members are RetrieveBatch's
// (public only to keep the struct plain); callers just keep one workspace per call site.
struct RetrievalWorkspace {
  // Sizes everything for a memory of `capacity` items, `batch` queries and k_cap neighbours.
  void Reserve(Eigen::Index capacity,
               Eigen::Index state_dim,
               Eigen::Index batch,
               std::size_t k_cap);

  Eigen::MatrixXf scores;           // M × kBlock, S = K Q for one block of queries
  Eigen::MatrixXf gemm_queries;     // d_s × B, Q (attention: the float W_kᵀ W_q q / √d)
  Eigen::MatrixXd query;            // d_s × B, the queries in double
  Eigen::MatrixXd attention;        // d_s × B, W_kᵀ W_q q / √d in double (attention only)
  Eigen::VectorXd projected;        // d_p, W_q q (attention only)
  Eigen::ArrayXf lo, hi, tmp;       // M, the interval holding κ_i (and scratch)
  std::vector<float> chunk_max;     // M, phase 1's group maxima of lo, then the lo above them
  std::vector<std::uint32_t> hits;  // M, the slots with hi ≥ L (phase 1's candidates)
  std::vector<RetrievalCandidate> candidates;   // M
  Eigen::VectorXd score, dist;                  // M, κ_i and ‖s − s_i‖ of the selected items
  Eigen::VectorXd weights, exponents, scratch;  // M
  nn::GemmWorkspace gemm;
};

// Retrieves ∇_hist for every column of `queries` (d_s × B, B ≥ 1) from `memory` with the
// reference's `options`. Throws InvalidArgument naming the field on bad options, sizes (queries
// rows must be the memory's state_dim, and W_q's columns for attention) or non-finite / too large
// queries (kMaxSquaredNorm).
void RetrieveBatch(const GradientMemory& memory,
                   const Eigen::Ref<const Eigen::MatrixXf>& queries,
                   const RetrievalOptions& options,
                   RetrievalWorkspace& workspace,
                   BatchRetrieval& out,
                   RetrievalDetail detail = RetrievalDetail::kSummary);

}  // namespace mnemo::batched
