// The per-item loops of batched retrieval's phase 1 (agents/mnemo/selection_loops.h) against
// plain references: the collectors (both the AVX-512 path, where the CPU has it, and the portable
// path) keep exactly the values >= the threshold, in index order; KthLargest equals
// std::nth_element's k-th largest, ties and sizes around the rank-count limit included.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <functional>
#include <vector>

#include "agents/mnemo/selection_loops.h"
#include "core/rng.h"

namespace mnemo::batched::selection {
namespace {

// n values, each drawn from `levels` distinct values when levels > 0 (ties), else continuous.
std::vector<float> Values(std::size_t n, int levels, Rng& rng) {
  std::vector<float> x(n);
  for (float& v : x)
    v = levels > 0 ? static_cast<float>(rng.Below(static_cast<std::uint64_t>(levels))) - 3.0f
                   : static_cast<float>(rng.Normal());
  return x;
}

float NthLargest(std::vector<float> x, std::size_t k) {
  std::nth_element(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(k - 1), x.end(),
                   std::greater<float>());
  return x[k - 1];
}

TEST(Selection, CollectorsKeepExactlyTheValuesAtLeastTheThresholdInOrder) {
  Rng rng(5);
  for (std::size_t n : {1u, 15u, 16u, 17u, 63u, 64u, 1000u, 1031u}) {
    for (int levels : {0, 4}) {
      const std::vector<float> x = Values(n, levels, rng);
      for (float threshold : {x[n / 2], x[0], 10.0f, -10.0f}) {
        std::vector<float> want_values;
        std::vector<std::uint32_t> want_indices;
        for (std::size_t i = 0; i < n; ++i)
          if (x[i] >= threshold) {
            want_values.push_back(x[i]);
            want_indices.push_back(static_cast<std::uint32_t>(i));
          }
        std::vector<float> values(n, -99.0f), portable_values(n, -99.0f);
        std::vector<std::uint32_t> indices(n, 7u), portable_indices(n, 7u);
        const std::size_t nv = CollectAtLeast(x.data(), n, threshold, values.data());
        const std::size_t ni = CollectIndicesAtLeast(x.data(), n, threshold, indices.data());
        const std::size_t pv =
            CollectAtLeastPortable(x.data(), n, threshold, portable_values.data());
        const std::size_t pi =
            CollectIndicesAtLeastPortable(x.data(), n, threshold, portable_indices.data());
        SCOPED_TRACE("n " + std::to_string(n) + " levels " + std::to_string(levels));
        ASSERT_EQ(nv, want_values.size());
        ASSERT_EQ(ni, want_indices.size());
        ASSERT_EQ(pv, want_values.size());
        ASSERT_EQ(pi, want_indices.size());
        EXPECT_EQ(std::vector<float>(values.begin(), values.begin() + nv), want_values);
        EXPECT_EQ(std::vector<float>(portable_values.begin(), portable_values.begin() + pv),
                  want_values);
        EXPECT_EQ(std::vector<std::uint32_t>(indices.begin(), indices.begin() + ni), want_indices);
        EXPECT_EQ(
            std::vector<std::uint32_t>(portable_indices.begin(), portable_indices.begin() + pi),
            want_indices);
      }
    }
  }
}

TEST(Selection, KthLargestIsNthElementsKthLargest) {
  Rng rng(9);
  for (std::size_t n : {1u, 2u, 15u, 16u, 17u, 63u, 255u, 256u, 257u, 700u}) {
    for (int levels : {0, 1, 3}) {
      const std::vector<float> x = Values(n, levels, rng);
      for (std::size_t k : {std::size_t{1}, std::min<std::size_t>(n, 16), (n + 1) / 2, n}) {
        std::vector<float> scratch = x;
        EXPECT_EQ(KthLargest(scratch.data(), n, k), NthLargest(x, k))
            << "n " << n << " levels " << levels << " k " << k;
      }
    }
  }
}

}  // namespace
}  // namespace mnemo::batched::selection
