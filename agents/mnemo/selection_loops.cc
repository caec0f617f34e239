#include "agents/mnemo/selection_loops.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>

#include "agents/nn/isa_clones.h"

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#include <immintrin.h>
#define MNEMO_SELECTION_AVX512 1
#else
#define MNEMO_SELECTION_AVX512 0
#endif

namespace mnemo::batched::selection {

MNEMO_ISA_CLONES void EuclideanIntervals(const float* __restrict s,
                                         const float* __restrict k_sq,
                                         const float* __restrict k_norm,
                                         std::size_t n,
                                         float nq,
                                         float qn,
                                         float g,
                                         float* __restrict lo,
                                         float* __restrict hi) {
  for (std::size_t i = 0; i < n; ++i) {
    const float centre = -(nq + k_sq[i] - 2.0f * s[i]);  // −D̃
    const float r = qn + k_norm[i];
    const float width = g * (r * r);
    const float upper = centre + width;
    hi[i] = upper;
    lo[i] = 2.0f * centre - upper;  // c̃ − w, as ScoreIntervals forms it
  }
}

MNEMO_ISA_CLONES void GroupMaxima(const float* __restrict x,
                                  std::size_t n,
                                  std::size_t groups,
                                  float* __restrict out) {
  for (std::size_t j = 0; j < groups; ++j) out[j] = x[j];
  std::size_t r = groups;
  for (; r + groups <= n; r += groups)
    for (std::size_t j = 0; j < groups; ++j) out[j] = x[r + j] > out[j] ? x[r + j] : out[j];
  for (std::size_t j = 0; r + j < n; ++j) out[j] = x[r + j] > out[j] ? x[r + j] : out[j];
}

namespace {

// Whether any of x[0, 16) is >= t: an OR of comparisons, which GCC vectorises; inlined into each
// ISA clone of the callers below.
inline bool AnyAtLeast16(const float* __restrict x, float t) {
  int any = 0;
  for (std::size_t j = 0; j < 16; ++j) any |= x[j] >= t ? 1 : 0;
  return any != 0;
}

// The portable collectors: a block of 16 with a hit is collected without branches (every value
// is written at out[count] and count advances by the comparison; count <= i, so the write stays
// inside out[0, n)), because the hits of phase 1 are scattered and a branch per value mispredicts.
MNEMO_ISA_CLONES std::size_t CollectValuesPortable(const float* __restrict x,
                                                   std::size_t n,
                                                   float threshold,
                                                   float* __restrict out) {
  std::size_t count = 0, i0 = 0;
  for (; i0 + 16 <= n; i0 += 16) {
    if (!AnyAtLeast16(x + i0, threshold)) continue;
    for (std::size_t i = i0; i < i0 + 16; ++i) {
      out[count] = x[i];
      count += x[i] >= threshold ? 1 : 0;
    }
  }
  for (std::size_t i = i0; i < n; ++i) {
    out[count] = x[i];
    count += x[i] >= threshold ? 1 : 0;
  }
  return count;
}

MNEMO_ISA_CLONES std::size_t CollectIndicesPortable(const float* __restrict x,
                                                    std::size_t n,
                                                    float threshold,
                                                    std::uint32_t* __restrict out) {
  std::size_t count = 0, i0 = 0;
  for (; i0 + 16 <= n; i0 += 16) {
    if (!AnyAtLeast16(x + i0, threshold)) continue;
    for (std::size_t i = i0; i < i0 + 16; ++i) {
      out[count] = static_cast<std::uint32_t>(i);
      count += x[i] >= threshold ? 1 : 0;
    }
  }
  for (std::size_t i = i0; i < n; ++i) {
    out[count] = static_cast<std::uint32_t>(i);
    count += x[i] >= threshold ? 1 : 0;
  }
  return count;
}

#if MNEMO_SELECTION_AVX512
// AVX-512F: per block of 16, one comparison into a mask and one compress-store of the hits.
__attribute__((target("avx512f"))) std::size_t CollectValuesAvx512(const float* x,
                                                                   std::size_t n,
                                                                   float threshold,
                                                                   float* out) {
  const __m512 t = _mm512_set1_ps(threshold);
  std::size_t count = 0, i = 0;
  for (; i + 16 <= n; i += 16) {
    const __mmask16 hit = _mm512_cmp_ps_mask(_mm512_loadu_ps(x + i), t, _CMP_GE_OQ);
    if (hit == 0) continue;
    _mm512_mask_compressstoreu_ps(out + count, hit, _mm512_loadu_ps(x + i));
    count += static_cast<std::size_t>(__builtin_popcount(hit));
  }
  for (; i < n; ++i)
    if (x[i] >= threshold) out[count++] = x[i];
  return count;
}

__attribute__((target("avx512f"))) std::size_t CollectIndicesAvx512(const float* x,
                                                                    std::size_t n,
                                                                    float threshold,
                                                                    std::uint32_t* out) {
  const __m512 t = _mm512_set1_ps(threshold);
  const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  std::size_t count = 0, i = 0;
  for (; i + 16 <= n; i += 16) {
    const __mmask16 hit = _mm512_cmp_ps_mask(_mm512_loadu_ps(x + i), t, _CMP_GE_OQ);
    if (hit == 0) continue;
    const __m512i index = _mm512_add_epi32(lane, _mm512_set1_epi32(static_cast<int>(i)));
    _mm512_mask_compressstoreu_epi32(out + count, hit, index);
    count += static_cast<std::size_t>(__builtin_popcount(hit));
  }
  for (; i < n; ++i)
    if (x[i] >= threshold) out[count++] = static_cast<std::uint32_t>(i);
  return count;
}

bool HasAvx512() {
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") != 0;
  }();
  return has;
}
#endif

// The rank count of KthLargest for n <= kRankCountMax: x_i is the k-th largest iff fewer than k
// values exceed it and at least k are >= it. Sixteen candidates x_i at a time against every x_j
// (one broadcast value per step, so the counts stay in vector lanes without reductions); the
// last block is padded with −∞, which never qualifies. Returns false only if no x_i qualifies (a
// NaN among the values: the caller then falls back to std::nth_element).
MNEMO_ISA_CLONES bool KthLargestByRanks(const float* __restrict x,
                                        std::size_t n,
                                        std::size_t k,
                                        float* __restrict value) {
  for (std::size_t i0 = 0; i0 < n; i0 += 16) {
    alignas(64) float v[16];
    alignas(64) std::uint32_t greater[16] = {}, at_least[16] = {};
    for (std::size_t l = 0; l < 16; ++l)
      v[l] = i0 + l < n ? x[i0 + l] : -std::numeric_limits<float>::infinity();
    for (std::size_t j = 0; j < n; ++j) {
      const float xj = x[j];
      for (std::size_t l = 0; l < 16; ++l) {
        greater[l] += xj > v[l] ? 1u : 0u;
        at_least[l] += xj >= v[l] ? 1u : 0u;
      }
    }
    for (std::size_t l = 0; l < 16 && i0 + l < n; ++l)
      if (greater[l] < k && at_least[l] >= k) {
        *value = v[l];
        return true;
      }
  }
  return false;
}

}  // namespace

std::size_t CollectAtLeast(const float* x, std::size_t n, float threshold, float* out) {
#if MNEMO_SELECTION_AVX512
  if (HasAvx512()) return CollectValuesAvx512(x, n, threshold, out);
#endif
  return CollectValuesPortable(x, n, threshold, out);
}

std::size_t CollectIndicesAtLeast(const float* x,
                                  std::size_t n,
                                  float threshold,
                                  std::uint32_t* out) {
#if MNEMO_SELECTION_AVX512
  if (HasAvx512()) return CollectIndicesAvx512(x, n, threshold, out);
#endif
  return CollectIndicesPortable(x, n, threshold, out);
}

std::size_t CollectAtLeastPortable(const float* x, std::size_t n, float threshold, float* out) {
  return CollectValuesPortable(x, n, threshold, out);
}

std::size_t CollectIndicesAtLeastPortable(const float* x,
                                          std::size_t n,
                                          float threshold,
                                          std::uint32_t* out) {
  return CollectIndicesPortable(x, n, threshold, out);
}

float KthLargest(float* x, std::size_t n, std::size_t k) {
  float value = 0.0f;
  if (n <= kRankCountMax && KthLargestByRanks(x, n, k, &value)) return value;
  std::nth_element(x, x + (k - 1), x + n, std::greater<float>());
  return x[k - 1];
}

}  // namespace mnemo::batched::selection
