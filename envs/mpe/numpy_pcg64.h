// numpy's Generator(PCG64(SeedSequence(seed))) stream, as gymnasium.utils.seeding.np_random(seed)
// builds it and PettingZoo's MPE draws from it (specs/mpe-mappo.md §A9: PettingZoo's RNG is a
// per-env np_random Generator). Bit-exact with numpy 1.24 (checked against numpy in
// tests/envs/mpe_numpy_pcg64_test.cc):
//   SeedSequence(s): s split into 32-bit words (low first; s = 0 is one word 0), hashed into a
//     pool of four 32-bit words (numpy's hashmix / mix constants), generate_state(4, uint64)
//     hashes the pool out again.
//   PCG64: state words w0..w3 → initstate = w0·2^64 + w1, initseq = w2·2^64 + w3;
//     inc = 2·initseq + 1, state = 0, step, state += initstate, step (pcg_setseq_128_srandom_r);
//     each output steps state ← state·M + inc, then XSL-RR of the new state.
//   RandomDouble() = (next64 >> 11) / 2^53 (Generator.random); uniform(a, b) = a + (b − a)·that.
#pragma once

#include <cstdint>

namespace mnemo::envs::mpe {

class NumpyPcg64 {
 public:
  explicit NumpyPcg64(std::uint64_t seed = 0) { Seed(seed); }

  void Seed(std::uint64_t seed);
  std::uint64_t NextUint64();
  double RandomDouble();

 private:
  __extension__ typedef unsigned __int128 Uint128;
  Uint128 state_ = 0, inc_ = 0;
};

}  // namespace mnemo::envs::mpe
