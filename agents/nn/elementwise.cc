#include "agents/nn/elementwise.h"

#include <cmath>

// One clone per ISA level, dispatched by an ifunc resolver at load time (GCC on x86-64 with
// glibc); elsewhere, and in the sanitizer builds (agents/CMakeLists.txt), the plain loop.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) && \
    !defined(MNEMO_NO_ISA_CLONES)
#define MNEMO_ISA_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define MNEMO_ISA_CLONES
#endif

namespace mnemo::nn::elementwise {

MNEMO_ISA_CLONES void AdamUpdate(float* __restrict theta,
                                 const float* __restrict g,
                                 float* __restrict m,
                                 float* __restrict v,
                                 std::size_t n,
                                 float b1,
                                 float one_minus_b1,
                                 float b2,
                                 float one_minus_b2,
                                 float neg_step,
                                 float c2_sqrt,
                                 float eps) {
  for (std::size_t i = 0; i < n; ++i) {
    const float mi = m[i] * b1 + one_minus_b1 * g[i];           // m ← m β₁ + (1 − β₁) g
    const float vi = v[i] * b2 + (one_minus_b2 * g[i]) * g[i];  // v ← v β₂ + ((1 − β₂) g) g
    m[i] = mi;
    v[i] = vi;
    theta[i] += (neg_step * mi) / (std::sqrt(vi) / c2_sqrt + eps);  // θ += (−s m)/(√v/√c₂ + ε)
  }
}

MNEMO_ISA_CLONES void Relu(float* __restrict h, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) h[i] = h[i] > 0.0f ? h[i] : 0.0f;
}

MNEMO_ISA_CLONES void Polyak(float* __restrict target,
                             const float* __restrict source,
                             std::size_t n,
                             float tau,
                             float one_minus_tau) {
  for (std::size_t i = 0; i < n; ++i) target[i] = tau * source[i] + one_minus_tau * target[i];
}

}  // namespace mnemo::nn::elementwise
