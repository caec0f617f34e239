// The per-item loops of batched retrieval's phase 1 (batched_retrieval.h) that run over the whole
// memory for every query: the distance kernels' score intervals, chunk maxima, and the collection
// of values at or above a threshold. Plain loops over contiguous floats compiled once per x86-64
// ISA level (GCC target_clones, as agents/nn/elementwise.h, with -ffp-contract=off), because the
// project is built for the baseline ISA and these passes were most of a Mnemo query's cost.
#pragma once

#include <cstddef>
#include <cstdint>

namespace mnemo::batched::selection {

// The euclidean / inverse-distance interval of every item i < n (batched_retrieval.cc's
// ScoreIntervals documents the bound): with D̃_i = nq + k_sq_i − 2 s_i,
//   lo_i = −D̃_i − g (qn + k_norm_i)²,  hi_i = −D̃_i + g (qn + k_norm_i)².
void EuclideanIntervals(const float* s,
                        const float* k_sq,
                        const float* k_norm,
                        std::size_t n,
                        float nq,
                        float qn,
                        float g,
                        float* lo,
                        float* hi);

// out_j = max of the group {x_i : i ≡ j (mod groups)} for j < groups, 1 <= groups <= n: strided
// groups, so that the update is element-wise over contiguous runs (vectorised).
void GroupMaxima(const float* x, std::size_t n, std::size_t groups, float* out);

// Appends every x_i >= threshold (in index order) to out, resp. its index i; returns how many.
// out must hold n entries (entries past the returned count may be overwritten). With AVX-512 a
// block of 16 is one compare and one compress-store; otherwise blocks without a hit are skipped
// after one vectorised test and the others are collected without branches.
std::size_t CollectAtLeast(const float* x, std::size_t n, float threshold, float* out);
std::size_t CollectIndicesAtLeast(const float* x,
                                  std::size_t n,
                                  float threshold,
                                  std::uint32_t* out);

// The collectors' portable path (what CollectAtLeast / CollectIndicesAtLeast run without
// AVX-512), callable on any CPU so that tests compare both paths.
std::size_t CollectAtLeastPortable(const float* x, std::size_t n, float threshold, float* out);
std::size_t CollectIndicesAtLeastPortable(const float* x,
                                          std::size_t n,
                                          float threshold,
                                          std::uint32_t* out);

// The k-th largest of x[0, n) (1 <= k <= n; ties counted with their multiplicity, as
// std::nth_element with std::greater would place it); x may be permuted. Up to kRankCountMax
// values by counting ranks (#{x_j > x_i} < k <= #{x_j >= x_i}, vectorised comparisons without
// branches: the selection in phase 1 runs over a few dozen values per query, where introselect's
// unpredictable branches cost more than n² comparisons); above that std::nth_element.
float KthLargest(float* x, std::size_t n, std::size_t k);
inline constexpr std::size_t kRankCountMax = 256;

}  // namespace mnemo::batched::selection
