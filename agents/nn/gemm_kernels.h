// The hand-written SIMD GEMM kernels behind mnemo::nn::Gemm (gemm.h), on plain float pointers.
//
// This header and the TUs that implement it (gemm_kernels.cc, gemm_kernels_avx2.cc,
// gemm_kernels_avx512.cc) never include Eigen or any header that does: the AVX2 / AVX-512 code is
// compiled per function with GCC/Clang's __attribute__((target(...))), so that no inline template
// shared with the rest of the program (Eigen's, the standard library's) is ever instantiated with
// wider instructions than the rest of the binary (an ODR violation whose symptom would be an
// illegal instruction on an SSE2-only CPU). The binary stays portable x86-64; the kernels run only
// after __builtin_cpu_supports has said yes.
//
// The algorithm is the classic Goto/BLIS blocking (K. Goto, R. van de Geijn, "Anatomy of
// high-performance matrix multiplication", ACM TOMS 34(3), 2008; F. Van Zee, R. van de Geijn,
// "BLIS", ACM TOMS 41(3), 2015): loops nc → kc → mc over cache blocks, op(B) packed into kc×nc
// panels of NR-wide micro-panels, op(A) into mc×kc blocks of MR-tall micro-panels, and an MR×NR
// register-blocked micro-kernel of broadcast-FMA updates. See gemm_blocked_impl.h.
#pragma once

#include <cstddef>

namespace mnemo::nn::gemm_internal {

// C ← op(A) op(B) + β C, column-major, with op(A) m×k, op(B) k×n, C m×n, β ∈ {0, 1}.
struct GemmArgs {
  bool trans_a = false;
  bool trans_b = false;
  std::ptrdiff_t m = 0, n = 0, k = 0;
  const float* a = nullptr;
  std::ptrdiff_t lda = 0;  // column stride of A as stored (A is m×k, or k×m when trans_a)
  const float* b = nullptr;
  std::ptrdiff_t ldb = 0;   // column stride of B as stored (B is k×n, or n×k when trans_b)
  bool accumulate = false;  // β = 1 (else β = 0: C is overwritten, never read)
  float* c = nullptr;
  std::ptrdiff_t ldc = 0;
};

// The register tile of a micro-kernel and the cache blocks of one product.
struct Blocking {
  std::ptrdiff_t mr = 0, nr = 0;  // micro-kernel tile (fixed per instruction set)
  std::ptrdiff_t kc = 0, mc = 0, nc = 0;
  // Floats of the packing buffers: an mc×kc block of op(A), a kc×nc panel of op(B), each padded to
  // whole micro-panels.
  std::size_t pack_a_floats() const { return static_cast<std::size_t>(mc * kc); }
  std::size_t pack_b_floats() const { return static_cast<std::size_t>(kc * nc); }
};

enum class Isa { kAvx2, kAvx512 };

// The largest inner dimension done in one kc block; a longer one is split into equal blocks of
// about 256.
inline constexpr std::ptrdiff_t kMaxKc = 384;

// The blocking the kernel of `isa` uses for an m×n×k product (m, n, k >= 1). A function of the
// shape only, so that results are reproducible bit for bit.
Blocking ChooseBlocking(Isa isa, std::ptrdiff_t m, std::ptrdiff_t n, std::ptrdiff_t k);

// Whether the kernels were compiled into this binary (x86-64 with GCC or Clang) and this CPU runs
// them: AVX2 + FMA, respectively AVX-512F (+ AVX2 + FMA).
bool CpuSupports(Isa isa);

// The product, m, n, k >= 1, with packing buffers of at least ChooseBlocking(...).pack_*_floats()
// floats, 64-byte aligned. Requires CpuSupports(isa). GEMV shapes (m == 1 or n == 1) go to
// simple SIMD matrix–vector loops instead, which use pack_b (k floats) only to gather a strided
// vector operand.
void GemmAvx2(const GemmArgs& args, float* pack_a, float* pack_b);
void GemmAvx512(const GemmArgs& args, float* pack_a, float* pack_b);

}  // namespace mnemo::nn::gemm_internal
