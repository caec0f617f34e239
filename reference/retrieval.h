// Retrieval of a relevance-weighted summary from the trace (Appendix F eq. 58; eq. 14, 20, 21;
// eq. 60; Alg. 3 lines 14–15).
//
// Given the query state s, keys s_1..s_m (the trace's states) and values ξ_1..ξ_m:
//   1. scores κ_i = κ(s, s_i) (state_similarity.h);
//   2. the neighbour set I_k(s): the k highest scores, ties broken by the lower index; k = m when
//      k = 0 ("all"), and k is never more than m. With k_max > 0 the adaptive k of eq. 20 is used:
//      k_t = min(K_max, max(K_min, ⌊√m⌋)), then min(k_t, m);
//   3. weights over I_k(s), summing to 1:
//      kSoftmax         w_i ∝ exp(κ_i / τ)                                       (eq. 58)
//      kMedianSoftmax   w_i ∝ exp(−d_i / max(median_{j∈I_k} d_j, ε)), d_i = 1 − κ_i   (eq. 21)
//      kExpDistance     w_i ∝ exp(−(1 − κ_i) / τ)                                 (Alg. 3 line 15)
//      kInverseDistance w_i ∝ 1 / (‖s − s_i‖ + ε)                                 (eq. 60)
//      (ε is similarity.eps throughout; the neighbours are still chosen by κ, the distances of
//      kInverseDistance are Euclidean whatever the kernel)
//      (the exponentials are evaluated after subtracting the largest exponent, so they never
//      overflow; the median of an even count is the mean of the two middle values; the median is
//      floored at ε so that duplicate neighbourhoods stay finite. With the mixed or cosine kernel
//      d_i ∈ [0, 2]; the floor acts whenever the median d is below ε, e.g. when half or more of the
//      neighbours are (near-)duplicates of s — a duplicate s_i = s ≠ 0 has d_i ≈ α ε / ‖s‖², not 0,
//      because of the ε in the cosine denominator. With the euclidean kernel d_i >= 1. With the
//      inverse-distance or attention kernel d_i can be negative; a median <= ε is then floored to
//      ε and eq. 21 becomes a near arg-max. Eq. 21 has no temperature: `temperature` is unused,
//      and the weights are invariant to scaling every d_i by c > 0 while the median stays > ε);
//   4. the aggregate ξ^hist(s) = Σ_{i∈I_k} w_i ξ_i (eq. 14, 44, 58).
// Note kExpDistance and kSoftmax give the same weights for the same κ and τ: the constant e^{−1/τ}
// cancels in the normalisation. Both are kept because the paper writes both.
//
// An empty trace (m = 0) is valid: indices and weights are empty, the aggregate is the zero vector
// of the value dimension and `empty` is true.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <string_view>
#include <vector>

#include "reference/state_similarity.h"

namespace mnemo {

enum class Weighting { kSoftmax, kMedianSoftmax, kExpDistance, kInverseDistance };

// Provenance of the defaults: the paper gives the formulas (eq. 20, 21, 58, 60, Alg. 3 lines 14–15)
// but no value for τ, k, K_min or K_max (eq. 58: "τ > 0"; Alg. 3 line 1: "neighbor count k").
struct RetrievalOptions {
  /// κ (default: mixed, α = 0.5, ε = 1e-8; state_similarity.h gives their provenance).
  SimilarityOptions similarity;
  /// Weight formula. Default kSoftmax: from the paper's general definition (App. F eq. 58); eq. 21
  /// and Alg. 3 line 15 are the paper's other forms, eq. 60 its metric variant.
  Weighting weighting = Weighting::kSoftmax;
  /// τ > 0 of eq. 58 and Alg. 3 line 15. Default 1: ours (the neutral temperature; the paper
  /// states only τ > 0).
  double temperature = 1.0;
  /// Fixed top-k; 0 = all items. Default 0: eq. 58 as written sums over all m_t items (the paper
  /// calls top-k optional, App. F); Alg. 3 uses top-k with no value of k. Ignored when k_max > 0.
  std::size_t k = 0;
  /// K_min of eq. 20 (adaptive k when k_max > 0). Default 0: ours; the paper gives no value.
  std::size_t k_min = 0;
  /// K_max of eq. 20; 0 = no adaptive k. Default 0: ours (adaptive k off, so eq. 58 applies); the
  /// paper gives no value.
  std::size_t k_max = 0;

  // Throws InvalidArgument naming the field.
  void Validate() const;
};

struct RetrievalResult {
  std::vector<std::size_t> indices;  ///< I_k(s), by decreasing score, ties by increasing index
  Eigen::VectorXd scores;            ///< κ_i for i in `indices`
  Eigen::VectorXd weights;           ///< w_i for i in `indices`; sums to 1 (empty if m = 0)
  Eigen::VectorXd aggregate;         ///< Σ w_i ξ_i (zero vector if m = 0)
  bool empty = false;                ///< true iff the trace had no items
};

// eq. 20: k_t = min(K_max, max(K_min, ⌊√m⌋)), capped at m. Throws InvalidArgument naming k_max
// when K_max = 0 and k_min when K_min > K_max.
std::size_t AdaptiveK(std::size_t m, std::size_t k_min, std::size_t k_max);

// The number of neighbours `options` selects from m items.
std::size_t NeighbourCount(std::size_t m, const RetrievalOptions& options);

// keys: m × d_s (rows are states), values: m × d_ξ (rows are signals).
// Throws InvalidArgument on bad options, mismatched sizes or non-finite input.
RetrievalResult Retrieve(const Eigen::VectorXd& query,
                         const Eigen::MatrixXd& keys,
                         const Eigen::MatrixXd& values,
                         const RetrievalOptions& options = {});

// Weights over already-selected neighbours, from their scores κ_i and their distances ‖s − s_i‖
// (distances are used by kInverseDistance only). Exposed for tests and the batched kernels.
Eigen::VectorXd NeighbourWeights(const Eigen::VectorXd& scores,
                                 const Eigen::VectorXd& distances,
                                 const RetrievalOptions& options);

const char* ToString(Weighting weighting);
// Parses "softmax", "median_softmax", "exp_distance", "inverse_distance".
Weighting ParseWeighting(std::string_view name, std::string_view field = "weighting");

}  // namespace mnemo
