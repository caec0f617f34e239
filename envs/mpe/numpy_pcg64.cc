#include "envs/mpe/numpy_pcg64.h"

namespace mnemo::envs::mpe {
namespace {

// numpy/random/bit_generator.pyx (SeedSequence).
constexpr std::uint32_t kPcgInitA = 0x43b0d7e5u;
constexpr std::uint32_t kPcgMultA = 0x931e8875u;
constexpr std::uint32_t kPcgInitB = 0x8b51f9ddu;
constexpr std::uint32_t kPcgMultB = 0x58f38dedu;
constexpr std::uint32_t kPcgMixMultL = 0xca01f9ddu;
constexpr std::uint32_t kPcgMixMultR = 0x4973f715u;
constexpr int kPcgXShift = 16;
constexpr int kPcgPoolSize = 4;

std::uint32_t PcgHashMix(std::uint32_t value, std::uint32_t* hash_const) {
  value ^= *hash_const;
  *hash_const *= kPcgMultA;
  value *= *hash_const;
  value ^= value >> kPcgXShift;
  return value;
}

std::uint32_t PcgMix(std::uint32_t x, std::uint32_t y) {
  std::uint32_t result = kPcgMixMultL * x - kPcgMixMultR * y;
  result ^= result >> kPcgXShift;
  return result;
}

}  // namespace

void NumpyPcg64::Seed(std::uint64_t seed) {
  // SeedSequence(seed).entropy as 32-bit words, low word first.
  std::uint32_t entropy[2] = {static_cast<std::uint32_t>(seed),
                              static_cast<std::uint32_t>(seed >> 32)};
  const int n_entropy = (seed >> 32) != 0 ? 2 : 1;
  // mix_entropy: fill the pool, then mix every word into every other.
  std::uint32_t hash_const = kPcgInitA;
  std::uint32_t pool[kPcgPoolSize];
  for (int i = 0; i < kPcgPoolSize; ++i)
    pool[i] = PcgHashMix(i < n_entropy ? entropy[i] : 0u, &hash_const);
  for (int src = 0; src < kPcgPoolSize; ++src)
    for (int dst = 0; dst < kPcgPoolSize; ++dst)
      if (src != dst) pool[dst] = PcgMix(pool[dst], PcgHashMix(pool[src], &hash_const));
  // generate_state(4, uint64): eight 32-bit words cycling over the pool, paired (low, high).
  std::uint32_t words[8];
  std::uint32_t hash_b = kPcgInitB;
  for (int i = 0; i < 8; ++i) {
    std::uint32_t v = pool[i % kPcgPoolSize];
    v ^= hash_b;
    hash_b *= kPcgMultB;
    v *= hash_b;
    v ^= v >> kPcgXShift;
    words[i] = v;
  }
  std::uint64_t w[4];
  for (int k = 0; k < 4; ++k)
    w[k] = static_cast<std::uint64_t>(words[2 * k]) |
           (static_cast<std::uint64_t>(words[2 * k + 1]) << 32);
  const Uint128 initstate = (static_cast<Uint128>(w[0]) << 64) | w[1];
  const Uint128 initseq = (static_cast<Uint128>(w[2]) << 64) | w[3];
  // pcg_setseq_128_srandom_r.
  state_ = 0;
  inc_ = (initseq << 1) | 1;
  NextUint64();
  state_ += initstate;
  NextUint64();
}

std::uint64_t NumpyPcg64::NextUint64() {
  // PCG_DEFAULT_MULTIPLIER_128 = 2549297995355413924·2^64 + 4865540595714422341.
  const Uint128 mult =
      (static_cast<Uint128>(2549297995355413924ull) << 64) | 4865540595714422341ull;
  state_ = state_ * mult + inc_;
  // XSL-RR: (high ^ low) rotated right by the top 6 bits.
  const std::uint64_t value =
      static_cast<std::uint64_t>(state_ >> 64) ^ static_cast<std::uint64_t>(state_);
  const unsigned rot = static_cast<unsigned>(state_ >> 122);
  return (value >> rot) | (value << ((64u - rot) & 63u));
}

double NumpyPcg64::RandomDouble() {
  return static_cast<double>(NextUint64() >> 11) * (1.0 / 9007199254740992.0);
}

}  // namespace mnemo::envs::mpe
