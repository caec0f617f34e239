// State similarity κ(s, s_i) for experience retrieval (Appendix F; eq. 19, 59, 60, 61).
//
//   kEuclidean        κ = −‖s − s_i‖²                                               (eq. 59)
//   kInverseDistance  κ = 1 / (‖s − s_i‖ + ε)                                      (eq. 60)
//   kCosine           κ = ⟨s, s_i⟩ / (‖s‖ ‖s_i‖ + ε)                 (the cos of eq. 19)
//   kMixed            κ = α cos(s, s_i) + (1 − α)(1 − ‖s − s_i‖ / (max(‖s‖, ‖s_i‖) + ε))  (eq. 19)
//   kAttention        κ = ⟨W_q s, W_k s_i⟩ / √d   with fixed projections W_q, W_k ∈ R^{d×d_s} (eq.
//   61)
//
// ε > 0 keeps every kernel finite at zero vectors and at duplicates (s = s_i): no NaN, ever.
// Euclidean, inverse-distance, cosine and mixed are symmetric in (s, s_i); attention is symmetric
// only when W_q = W_k. Default: kMixed with α = 0.5, ε = 1e-8 — the similarity of Alg. 3 line 14
// and (B3), the one the theory assumes.
#pragma once

#include <Eigen/Core>
#include <string_view>

namespace mnemo {

enum class SimilarityKernel { kMixed, kCosine, kEuclidean, kInverseDistance, kAttention };

// Provenance of the defaults: the kernel is the paper's (eq. 19, Alg. 3 line 14, (B3)); the paper
// gives no value for α (eq. 19 and Alg. 3 line 1 only say α ∈ (0, 1)) nor for ε (eq. 19, 60:
// "ε > 0").
struct SimilarityOptions {
  /// κ. Default kMixed: from the paper (eq. 19; Alg. 3 line 14 and (B3) use it).
  SimilarityKernel kernel = SimilarityKernel::kMixed;
  /// α ∈ [0, 1], the cosine share of the mixed kernel. Default 0.5: ours (the midpoint of the
  /// paper's α ∈ (0, 1), eq. 19; the paper states no value).
  double alpha = 0.5;
  /// ε > 0 of eq. 19 / 60 and of the cosine denominator. Default 1e-8: ours (a stabiliser far
  /// below the state scale; the paper states only ε > 0).
  double eps = 1e-8;
  Eigen::MatrixXd w_query;  ///< W_q (d × d_s), attention only
  Eigen::MatrixXd w_key;    ///< W_k (d × d_s), attention only

  // Throws InvalidArgument naming the field (alpha, eps, w_query, w_key).
  void Validate() const;
};

// κ(s, s_i). Throws InvalidArgument on mismatched dimensions or non-finite input, and when finite
// input overflows (e.g. ‖s − s_i‖² of entries near 1e160), so that κ is always finite.
double Similarity(const Eigen::VectorXd& s,
                  const Eigen::VectorXd& s_i,
                  const SimilarityOptions& options = {});

// κ(query, keys.row(i)) for every row i of `keys` (m × d_s). An empty `keys` gives an empty vector.
Eigen::VectorXd SimilarityScores(const Eigen::VectorXd& query,
                                 const Eigen::MatrixXd& keys,
                                 const SimilarityOptions& options = {});

const char* ToString(SimilarityKernel kernel);
// Parses "mixed", "cosine", "euclidean", "inverse_distance", "attention"; throws InvalidArgument
// naming `field` and listing the valid names otherwise.
SimilarityKernel ParseSimilarityKernel(std::string_view name, std::string_view field = "kernel");

}  // namespace mnemo
