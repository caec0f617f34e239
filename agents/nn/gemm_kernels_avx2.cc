// The AVX2 + FMA instance of the blocked GEMM (gemm_blocked_impl.h): a 16×6 micro-kernel, 12 ymm
// accumulators, two 8-float loads of op(A) and six broadcasts of op(B) per step of the inner
// dimension (the register tile of BLIS's Haswell sgemm kernel), 15 of the 16 ymm registers.
// Compiled for AVX2 by function attribute only; includes no Eigen (see gemm_kernels.h).
#include <algorithm>
#include <cstddef>
#include <cstdlib>

#include "agents/nn/gemm_kernels.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>

namespace mnemo::nn::gemm_internal {
namespace {

#define MNEMO_GEMM_TARGET __attribute__((target("avx2,fma")))
#define MNEMO_GEMM_SIMD __attribute__((target("avx2,fma"), always_inline)) static inline

struct Simd {
  using V = __m256;
  static constexpr int kWidth = 8;
  MNEMO_GEMM_SIMD V Zero() { return _mm256_setzero_ps(); }
  MNEMO_GEMM_SIMD V Set1(float x) { return _mm256_set1_ps(x); }
  MNEMO_GEMM_SIMD V Load(const float* p) { return _mm256_loadu_ps(p); }
  MNEMO_GEMM_SIMD void Store(float* p, V v) { _mm256_storeu_ps(p, v); }
  MNEMO_GEMM_SIMD __m256i First(int n) {
    return _mm256_cmpgt_epi32(_mm256_set1_epi32(n), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  }
  // Masked-off lanes are neither read nor written (no fault past the end of a column).
  MNEMO_GEMM_SIMD V LoadFirst(const float* p, int n) { return _mm256_maskload_ps(p, First(n)); }
  MNEMO_GEMM_SIMD void StoreFirst(float* p, V v, int n) { _mm256_maskstore_ps(p, First(n), v); }
  MNEMO_GEMM_SIMD V Add(V a, V b) { return _mm256_add_ps(a, b); }
  MNEMO_GEMM_SIMD V Fma(V a, V b, V acc) { return _mm256_fmadd_ps(a, b, acc); }
  MNEMO_GEMM_SIMD float Sum(V v) {
    // ((v0 + v4) + (v2 + v6)) + ((v1 + v5) + (v3 + v7)): a fixed order, so deterministic.
    const __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    const __m128 t = _mm_add_ps(s, _mm_movehl_ps(s, s));
    return _mm_cvtss_f32(_mm_add_ss(t, _mm_shuffle_ps(t, t, 0x55)));
  }
};

constexpr int kMrVectors = 2;
constexpr int kNr = 6;

#include "agents/nn/gemm_blocked_impl.h"

#undef MNEMO_GEMM_SIMD
#undef MNEMO_GEMM_TARGET

}  // namespace

__attribute__((target("avx2,fma"))) void GemmAvx2(const GemmArgs& args,
                                                  float* pack_a,
                                                  float* pack_b) {
  if (args.m == 1 || args.n == 1) return Gemv(args, pack_b);
  BlockedGemm(args, ChooseBlocking(Isa::kAvx2, args.m, args.n, args.k), pack_a, pack_b);
}

}  // namespace mnemo::nn::gemm_internal

#else  // not x86-64 GCC/Clang: never selected (CpuSupports is false)

namespace mnemo::nn::gemm_internal {
void GemmAvx2(const GemmArgs&, float*, float*) {
  std::abort();
}
}  // namespace mnemo::nn::gemm_internal

#endif
