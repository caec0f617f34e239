// numpy's legacy RandomState stream (MT19937), as MinAtar draws from it
// (specs/minatar.md §1.3). Bit-exact with numpy 1.24:
//   Seed(s), s ∈ [0, 2^32 − 1]  → MT19937 init_genrand(s), the same state as std::mt19937(s).
//   RandomSample()              → ((a >> 5)·2^26 + (b >> 6)) / 2^53 from two consecutive 32-bit
//                                 outputs a, b: a double in [0, 1) (numpy's random_sample / rand).
//   RandInt(low, high)          → an integer in [low, high) (numpy's randint): with R = high − low
//   − 1,
//                                 R = 0 returns low and consumes nothing; otherwise 32-bit outputs
//                                 masked with the smallest 2^k − 1 ≥ R are drawn until one is ≤ R.
// A vector draw of n values (randint(…, size=n), rand(n)) is n scalar draws in sequence.
#pragma once

#include <cstdint>
#include <random>

namespace mnemo::envs::minatar {

class NumpyRandomState {
 public:
  static constexpr std::uint64_t kMaxSeed = 0xFFFFFFFFull;

  explicit NumpyRandomState(std::uint32_t seed = 0) : mt_(seed) {}

  // Throws InvalidArgument naming `field` if seed > 2^32 − 1 (numpy refuses it too).
  void Seed(std::uint64_t seed, const char* field = "seed");

  std::uint32_t NextUint32() { return static_cast<std::uint32_t>(mt_()); }
  double RandomSample();
  // Requires low < high and high − low ≤ 2^32 (every range MinAtar uses); InvalidArgument else.
  std::int64_t RandInt(std::int64_t low, std::int64_t high);

 private:
  std::mt19937 mt_;
};

}  // namespace mnemo::envs::minatar
