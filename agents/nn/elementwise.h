// The element-wise loops of the update step that are not matrix products: Adam's moment and
// parameter update, ReLU, tanh, LeakyReLU's backward mask, Polyak averaging. Written as plain loops
// over contiguous floats and compiled once per x86-64 ISA level (GCC's target_clones: AVX-512F,
// AVX2, baseline), picked at load time, because the project is built for the baseline ISA (SSE2)
// and these loops were a quarter of a small (64-64) TD3 update there.
//
// Every operation is an IEEE add, multiply, divide or square root, each correctly rounded, in the
// order the comments give (no fused multiply–add: elementwise.cc is compiled with
// -ffp-contract=off, agents/CMakeLists.txt, since GCC would otherwise fuse a·b + c in the AVX
// clones), so every ISA level gives the same bits as the scalar loop and as the Eigen expressions
// these loops replaced.
#pragma once

#include <cstddef>

namespace mnemo::nn::elementwise {

// Adam (torch.optim.Adam's order, adam.h): for each i,
//   m ← m β₁ + (1 − β₁) g;  v ← v β₂ + ((1 − β₂) g) g;  θ ← θ + (−s m) / (√v / √c₂ + ε).
void AdamUpdate(float* theta,
                const float* g,
                float* m,
                float* v,
                std::size_t n,
                float b1,
                float one_minus_b1,
                float b2,
                float one_minus_b2,
                float neg_step,
                float c2_sqrt,
                float eps);

// h ← h if h > 0 else +0 (NaN → +0), i.e. x86's max(h, 0).
void Relu(float* h, std::size_t n);

// target ← τ source + (1 − τ) target.
void Polyak(float* target, const float* source, std::size_t n, float tau, float one_minus_tau);

// h ← tanh h, within 4 ulp of the exact value (tests/agents/nn_mlp_test.cc measures it against
// the double tanh on a dense grid), odd, |tanh| <= 1, tanh(±∞) = ±1, NaN stays NaN. Branch-free so
// that it vectorises (the scalar tanh of libm was a third of a 64-64 PPO update): for |x| < 0.55
// the Taylor series of tanh x / x in x² up to x¹⁶ (truncation < 1e-8); otherwise
// (1 − e)/(1 + e) with e = exp(−2|x|) (|x| clamped to 10, where tanh is 1 in float), exp by
// 2ⁿ · p(r), r = y − n ln 2 (two-part ln 2), p the degree-7 Taylor polynomial (|r| <= ln2/2,
// truncation < 1e-8); the sign put back with copysign. Same operations on every ISA level, so
// the same bits.
void Tanh(float* h, std::size_t n);

// g ← g ⊙ (1 − h ⊙ h): tanh's backward pass from its output h.
void TanhBackward(const float* h, float* g, std::size_t n);

// g ← g ⊙ (1 if h > 0 else slope): LeakyReLU's backward pass from its output h (sign h = sign z).
void MaskLeaky(const float* h, float* g, std::size_t n, float slope);

}  // namespace mnemo::nn::elementwise
