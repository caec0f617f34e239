#include "agents/mnemo/selection_loops.h"

#include <algorithm>
#include <cstdint>

#include "agents/nn/isa_clones.h"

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

}  // namespace

// Both collectors: blocks of 16 without a hit are skipped after one vectorised test; the hits
// are appended in index order.
MNEMO_ISA_CLONES std::size_t CollectAtLeast(const float* __restrict x,
                                            std::size_t n,
                                            float threshold,
                                            float* __restrict out) {
  std::size_t count = 0, i0 = 0;
  for (; i0 + 16 <= n; i0 += 16) {
    if (!AnyAtLeast16(x + i0, threshold)) continue;
    for (std::size_t i = i0; i < i0 + 16; ++i)
      if (x[i] >= threshold) out[count++] = x[i];
  }
  for (std::size_t i = i0; i < n; ++i)
    if (x[i] >= threshold) out[count++] = x[i];
  return count;
}

MNEMO_ISA_CLONES std::size_t CollectIndicesAtLeast(const float* __restrict x,
                                                   std::size_t n,
                                                   float threshold,
                                                   std::uint32_t* __restrict out) {
  std::size_t count = 0, i0 = 0;
  for (; i0 + 16 <= n; i0 += 16) {
    if (!AnyAtLeast16(x + i0, threshold)) continue;
    for (std::size_t i = i0; i < i0 + 16; ++i)
      if (x[i] >= threshold) out[count++] = static_cast<std::uint32_t>(i);
  }
  for (std::size_t i = i0; i < n; ++i)
    if (x[i] >= threshold) out[count++] = static_cast<std::uint32_t>(i);
  return count;
}

}  // namespace mnemo::batched::selection
