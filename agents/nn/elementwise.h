// The element-wise loops of the update step that are not matrix products: Adam's moment and
// parameter update, ReLU, Polyak averaging. Written as plain loops over contiguous floats and
// compiled once per x86-64 ISA level (GCC's target_clones: AVX-512F, AVX2, baseline), picked at
// load time, because the project is built for the baseline ISA (SSE2) and these loops were a
// quarter of a small (64-64) TD3 update there.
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

}  // namespace mnemo::nn::elementwise
