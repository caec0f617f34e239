// The per-claim random streams of the audit: claim X's checker draws from
// Rng(AuditContext::seed + offset) (and offset + k for its k-th further stream), so that the
// claims are independent of one another and of the order `mnemo audit` runs them in. One table,
// so that no two claims share a stream by accident (checked below).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace mnemo::theory::claim_seed {

inline constexpr std::uint64_t kAlg3Fusion = 0xA1653;
inline constexpr std::uint64_t kB1 = 0xB1B1;
inline constexpr std::uint64_t kB2 = 0xB2B2;
inline constexpr std::uint64_t kB3 = 0xB3B3;
inline constexpr std::uint64_t kB4 = 0xB4B4;
inline constexpr std::uint64_t kB5 = 0xB5;
inline constexpr std::uint64_t kC1 = 0xC1;
inline constexpr std::uint64_t kC2 = 0xC2;
inline constexpr std::uint64_t kC3 = 0xC3;
inline constexpr std::uint64_t kE = 0xE5E5;
inline constexpr std::uint64_t kEq15ClosedForm = 0xE15C105ED;
inline constexpr std::uint64_t kEq17 = 0xE17;
inline constexpr std::uint64_t kFixedPoint = 0xF1;
// The tabular readings of fixed-point and C.1 (issue 15): own streams, so that the Gaussian
// readings' draws are unchanged.
inline constexpr std::uint64_t kFixedPointTabular = 0xF1AB;
inline constexpr std::uint64_t kC1Tabular = 0xC1AB;
inline constexpr std::uint64_t kFusionForms = 0xF0F0;

namespace internal {
// Each claim's streams, [offset, offset + count): the checkers use offset + 0 … offset + count − 1.
struct Streams {
  std::uint64_t offset, count;
};
inline constexpr std::array<Streams, 16> kAll = {{{kAlg3Fusion, 3},
                                                  {kB1, 1},
                                                  {kB2, 1},
                                                  {kB3, 2},
                                                  {kB4, 1},
                                                  {kB5, 1},
                                                  {kC1, 1},
                                                  {kC2, 1},
                                                  {kC3, 1},
                                                  {kE, 1},
                                                  {kEq15ClosedForm, 6},
                                                  {kEq17, 1},
                                                  {kFixedPoint, 1},
                                                  {kFusionForms, 2},
                                                  {kFixedPointTabular, 1},
                                                  {kC1Tabular, 1}}};
constexpr bool StreamsDisjoint() {
  for (std::size_t i = 0; i < kAll.size(); ++i)
    for (std::size_t j = 0; j < kAll.size(); ++j)
      if (i != j && kAll[i].offset <= kAll[j].offset &&
          kAll[j].offset < kAll[i].offset + kAll[i].count)
        return false;
  return true;
}
}  // namespace internal
static_assert(internal::StreamsDisjoint(), "two claims' random streams overlap");

}  // namespace mnemo::theory::claim_seed
