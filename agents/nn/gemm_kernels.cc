// Blocking sizes and CPU detection of the SIMD GEMM kernels (gemm_kernels.h). No Eigen here.
#include "agents/nn/gemm_kernels.h"

#include <algorithm>

namespace mnemo::nn::gemm_internal {
namespace {

std::ptrdiff_t RoundUp(std::ptrdiff_t x, std::ptrdiff_t multiple) {
  return (x + multiple - 1) / multiple * multiple;
}

// Cache budgets in floats, for one core of a current x86 (this machine, AMD Zen 5: 48 KiB L1d,
// 1 MiB L2, 32 MiB L3 per 8 cores; Intel since Skylake-SP: 32–48 KiB L1d, 1–2 MiB L2):
//   * a kc×NR micro-panel of op(B) stays in L1 while the MR×kc micro-panels of op(A) stream
//     past it (kc <= 384: at most 18 KiB of B for NR = 12);
//   * the mc×kc block of op(A) stays in L2 (at most 384 KiB, well inside 1 MiB);
//   * the kc×nc panel of op(B) stays in L2/L3 (at most 2 MiB).
constexpr std::ptrdiff_t kTargetKc = 256;
constexpr std::ptrdiff_t kBlockAFloats = 96 * 1024;
constexpr std::ptrdiff_t kPanelBFloats = 512 * 1024;

}  // namespace

Blocking ChooseBlocking(Isa isa, std::ptrdiff_t m, std::ptrdiff_t n, std::ptrdiff_t k) {
  Blocking b;
  b.mr = isa == Isa::kAvx512 ? 32 : 16;
  b.nr = isa == Isa::kAvx512 ? 12 : 6;
  // kc: the whole inner dimension up to kMaxKc, else equal blocks of about kTargetKc (k = 700
  // gives 3 × 234 rather than 256 + 256 + 188).
  if (k <= kMaxKc) {
    b.kc = std::max<std::ptrdiff_t>(k, 1);
  } else {
    const std::ptrdiff_t blocks = (k + kTargetKc - 1) / kTargetKc;
    b.kc = (k + blocks - 1) / blocks;
  }
  const std::ptrdiff_t mc_max = std::max(b.mr, kBlockAFloats / b.kc / b.mr * b.mr);
  b.mc = std::min(RoundUp(std::max<std::ptrdiff_t>(m, 1), b.mr), mc_max);
  const std::ptrdiff_t nc_max = std::max(b.nr, kPanelBFloats / b.kc / b.nr * b.nr);
  b.nc = std::min(RoundUp(std::max<std::ptrdiff_t>(n, 1), b.nr), nc_max);
  return b;
}

bool CpuSupports(Isa isa) {
#if defined(__x86_64__) && defined(__GNUC__)
  // libgcc's cpu model also checks that the OS saves the AVX / AVX-512 register state (XCR0).
  __builtin_cpu_init();
  const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  if (isa == Isa::kAvx2) return avx2;
  return avx2 && __builtin_cpu_supports("avx512f");
#else
  (void)isa;
  return false;
#endif
}

}  // namespace mnemo::nn::gemm_internal
