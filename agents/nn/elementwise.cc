#include "agents/nn/elementwise.h"

#include <bit>
#include <cmath>
#include <cstdint>

#include "agents/nn/isa_clones.h"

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

namespace {

// c ? a : b by bit masks: GCC does not if-convert the float ternaries of TanhOf (a division or
// a conversion might trap), and a loop with branches does not vectorise.
inline float Select(bool c, float a, float b) {
  const std::uint32_t m = 0u - static_cast<std::uint32_t>(c);
  return std::bit_cast<float>((std::bit_cast<std::uint32_t>(a) & m) |
                              (std::bit_cast<std::uint32_t>(b) & ~m));
}

// tanh of one float (see elementwise.h); inlined into the vectorised loop.
inline float TanhOf(float x) {
  const float ax = std::fabs(x);
  // |x| < 0.55: tanh x = x (1 + x² (−1/3 + x² (2/15 + x² (−17/315 + …)))), Taylor to x¹⁷.
  const float x2 = ax * ax;
  float q = 6404582.0f / 10854718875.0f;
  q = q * x2 + (-929569.0f / 638512875.0f);
  q = q * x2 + (21844.0f / 6081075.0f);
  q = q * x2 + (-1382.0f / 155925.0f);
  q = q * x2 + (62.0f / 2835.0f);
  q = q * x2 + (-17.0f / 315.0f);
  q = q * x2 + (2.0f / 15.0f);
  q = q * x2 + (-1.0f / 3.0f);
  const float small = ax + ax * (x2 * q);
  // |x| >= 0.55: e = exp(y), y = −2 min(|x|, 10) = n ln 2 + r, n = round(y / ln 2) (y <= 0, so
  // truncating y/ln 2 − 0.5 rounds to nearest).
  const float y = -2.0f * Select(ax > 10.0f, 10.0f, ax);  // NaN stays NaN here ...
  const float y_n = Select(y >= -20.0f, y, -20.0f);       // ... but not in the integer n
  const auto n = static_cast<std::int32_t>(y_n * 1.44269504088896341f - 0.5f);
  const float nf = static_cast<float>(n);
  const float r = (y - nf * 0.693145751953125f) - nf * 1.42860676533018e-06f;  // ln 2 hi + lo
  float p = 1.0f / 5040.0f;
  p = p * r + 1.0f / 720.0f;
  p = p * r + 1.0f / 120.0f;
  p = p * r + 1.0f / 24.0f;
  p = p * r + 1.0f / 6.0f;
  p = p * r + 0.5f;
  p = p * r + 1.0f;
  p = p * r + 1.0f;
  const float scale = std::bit_cast<float>((n + 127) << 23);  // 2ⁿ, n >= −29
  const float e = p * scale;
  const float large = (1.0f - e) / (1.0f + e);
  return std::copysign(Select(ax < 0.55f, small, large), x);
}

}  // namespace

MNEMO_ISA_CLONES void Tanh(float* __restrict h, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) h[i] = TanhOf(h[i]);
}

MNEMO_ISA_CLONES void TanhBackward(const float* __restrict h, float* __restrict g, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) g[i] = g[i] * (1.0f - h[i] * h[i]);
}

MNEMO_ISA_CLONES void MaskLeaky(const float* __restrict h,
                                float* __restrict g,
                                std::size_t n,
                                float slope) {
  for (std::size_t i = 0; i < n; ++i) g[i] = h[i] > 0.0f ? g[i] : g[i] * slope;
}

}  // namespace mnemo::nn::elementwise
