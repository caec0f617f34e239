// The AVX-512F instance of the blocked GEMM (gemm_blocked_impl.h): a 32×12 micro-kernel, 24 zmm
// accumulators, two 16-float loads of op(A) and twelve broadcasts of op(B) per step of the inner
// dimension (the register tile of BLIS's Skylake-X sgemm kernel). Compiled for AVX-512 by function
// attribute only; includes no Eigen (see gemm_kernels.h).
#include <algorithm>
#include <cstddef>
#include <cstdlib>

#include "agents/nn/gemm_kernels.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

namespace mnemo::nn::gemm_internal {
namespace {

#define MNEMO_GEMM_TARGET __attribute__((target("avx512f,avx2,fma")))
#define MNEMO_GEMM_SIMD __attribute__((target("avx512f,avx2,fma"), always_inline)) static inline

struct Simd {
  using V = __m512;
  static constexpr int kWidth = 16;
  MNEMO_GEMM_SIMD V Zero() { return _mm512_setzero_ps(); }
  MNEMO_GEMM_SIMD V Set1(float x) { return _mm512_set1_ps(x); }
  MNEMO_GEMM_SIMD V Load(const float* p) { return _mm512_loadu_ps(p); }
  MNEMO_GEMM_SIMD void Store(float* p, V v) { _mm512_storeu_ps(p, v); }
  MNEMO_GEMM_SIMD __mmask16 First(int n) { return static_cast<__mmask16>((1u << n) - 1u); }
  // Masked-off lanes are neither read nor written (no fault past the end of a column).
  MNEMO_GEMM_SIMD V LoadFirst(const float* p, int n) { return _mm512_maskz_loadu_ps(First(n), p); }
  MNEMO_GEMM_SIMD void StoreFirst(float* p, V v, int n) { _mm512_mask_storeu_ps(p, First(n), v); }
  MNEMO_GEMM_SIMD V Add(V a, V b) { return _mm512_add_ps(a, b); }
  MNEMO_GEMM_SIMD V Fma(V a, V b, V acc) { return _mm512_fmadd_ps(a, b, acc); }
  MNEMO_GEMM_SIMD float Sum(V v) {
    // Through memory (GCC 12's own reductions trip -Wmaybe-uninitialized), in a fixed order:
    // the two 256-bit halves, then the 128-bit halves, then pairs, so deterministic.
    alignas(64) float lanes[16];
    _mm512_store_ps(lanes, v);
    const __m256 q = _mm256_add_ps(_mm256_load_ps(lanes), _mm256_load_ps(lanes + 8));
    const __m128 s = _mm_add_ps(_mm256_castps256_ps128(q), _mm256_extractf128_ps(q, 1));
    const __m128 t = _mm_add_ps(s, _mm_movehl_ps(s, s));
    return _mm_cvtss_f32(_mm_add_ss(t, _mm_shuffle_ps(t, t, 0x55)));
  }
};

constexpr int kMrVectors = 2;
constexpr int kNr = 12;

#include "agents/nn/gemm_blocked_impl.h"

#undef MNEMO_GEMM_SIMD
#undef MNEMO_GEMM_TARGET

}  // namespace

__attribute__((target("avx512f,avx2,fma"))) void GemmAvx512(const GemmArgs& args,
                                                            float* pack_a,
                                                            float* pack_b) {
  if (args.m == 1 || args.n == 1) return Gemv(args, pack_b);
  BlockedGemm(args, ChooseBlocking(Isa::kAvx512, args.m, args.n, args.k), pack_a, pack_b);
}

}  // namespace mnemo::nn::gemm_internal

#else  // not x86-64 GCC/Clang: never selected (CpuSupports is false)

namespace mnemo::nn::gemm_internal {
void GemmAvx512(const GemmArgs&, float*, float*) {
  std::abort();
}
}  // namespace mnemo::nn::gemm_internal

#endif
