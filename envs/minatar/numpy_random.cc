#include "envs/minatar/numpy_random.h"

#include <string>

#include "core/errors.h"

namespace mnemo::envs::minatar {

void NumpyRandomState::Seed(std::uint64_t seed, const char* field) {
  if (seed > kMaxSeed)
    ThrowInvalid(field,
                 "must be between 0 and 2^32 - 1 = 4294967295, as numpy's RandomState "
                 "requires (got " +
                     std::to_string(seed) + ")");
  mt_.seed(static_cast<std::uint32_t>(seed));
}

double NumpyRandomState::RandomSample() {
  const std::uint32_t a = NextUint32() >> 5;  // 27 bits
  const std::uint32_t b = NextUint32() >> 6;  // 26 bits
  return (static_cast<double>(a) * 67108864.0 + static_cast<double>(b)) / 9007199254740992.0;
}

std::int64_t NumpyRandomState::RandInt(std::int64_t low, std::int64_t high) {
  if (!(low < high) || static_cast<std::uint64_t>(high - low) > kMaxSeed + 1)
    ThrowInvalid("RandInt", "needs low < high and high - low <= 2^32 (got low " +
                                std::to_string(low) + ", high " + std::to_string(high) + ")");
  const std::uint32_t range = static_cast<std::uint32_t>(high - low - 1);
  if (range == 0) return low;  // no output consumed
  std::uint32_t mask = range;  // smallest 2^k − 1 ≥ range
  mask |= mask >> 1;
  mask |= mask >> 2;
  mask |= mask >> 4;
  mask |= mask >> 8;
  mask |= mask >> 16;
  std::uint32_t v;
  do {
    v = NextUint32() & mask;
  } while (v > range);
  return low + static_cast<std::int64_t>(v);
}

}  // namespace mnemo::envs::minatar
