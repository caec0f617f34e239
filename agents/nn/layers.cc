#include "agents/nn/layers.h"

#include "agents/nn/elementwise.h"
#include "core/errors.h"

namespace mnemo::nn {
namespace {

// g[i] ← g[i] if h[i] > 0 else 0 over n contiguous floats, branch-free with Eigen's packets
// (Eigen 3.4's select() is scalar and branches, which mispredicts on the random signs of z: it
// took a fifth of a 256-wide backward pass).
void MaskByPositive(const float* h, float* g, Eigen::Index n) {
  namespace ei = Eigen::internal;
  using Packet = ei::packet_traits<float>::type;
  constexpr Eigen::Index kSize = ei::packet_traits<float>::size;
  const Packet zero = ei::pset1<Packet>(0.0f);
  Eigen::Index i = 0;
  for (; i + kSize <= n; i += kSize) {
    const Packet positive = ei::pcmp_lt(zero, ei::ploadu<Packet>(h + i));  // all ones where h > 0
    ei::pstoreu(g + i, ei::pand(ei::ploadu<Packet>(g + i), positive));
  }
  for (; i < n; ++i) g[i] = h[i] > 0.0f ? g[i] : 0.0f;
}

}  // namespace

std::string_view ActivationName(Activation a) {
  switch (a) {
    case Activation::kIdentity:
      return "identity";
    case Activation::kRelu:
      return "relu";
    case Activation::kTanh:
      return "tanh";
    case Activation::kLeakyRelu:
      return "leaky_relu";
  }
  return "?";
}

std::string_view OutputHeadName(OutputHead h) {
  switch (h) {
    case OutputHead::kIdentity:
      return "identity";
    case OutputHead::kTanh:
      return "tanh";
    case OutputHead::kScaledTanh:
      return "scaled_tanh";
  }
  return "?";
}

Activation ParseActivation(std::string_view name, std::string_view field) {
  for (Activation a :
       {Activation::kIdentity, Activation::kRelu, Activation::kTanh, Activation::kLeakyRelu})
    if (ActivationName(a) == name) return a;
  ThrowInvalid(field, "unknown activation, expected identity, relu, tanh or leaky_relu (got " +
                          std::string(name) + ")");
}

OutputHead ParseOutputHead(std::string_view name, std::string_view field) {
  for (OutputHead h : {OutputHead::kIdentity, OutputHead::kTanh, OutputHead::kScaledTanh})
    if (OutputHeadName(h) == name) return h;
  ThrowInvalid(field, "unknown output head, expected identity, tanh or scaled_tanh (got " +
                          std::string(name) + ")");
}

void LinearForward(const Eigen::Ref<const Eigen::MatrixXf>& w,
                   const Eigen::Ref<const Eigen::VectorXf>& b,
                   const Eigen::Ref<const Eigen::MatrixXf>& x,
                   Eigen::Ref<Eigen::MatrixXf> y,
                   GemmWorkspace& ws) {
  // Y = b 1ᵀ, column by column as plain contiguous copies (vectorised; the colwise() broadcast
  // on Refs was not)
  for (Eigen::Index j = 0; j < y.cols(); ++j)
    Eigen::Map<Eigen::VectorXf>(y.col(j).data(), y.rows()) = b;
  Gemm(Trans::kNo, Trans::kNo, w, x, 1.0f, y, ws);  // Y += W X
}

void LinearParamGrad(const Eigen::Ref<const Eigen::MatrixXf>& delta,
                     const Eigen::Ref<const Eigen::MatrixXf>& x,
                     const Eigen::Ref<const Eigen::VectorXf>& ones,
                     bool accumulate,
                     Eigen::Ref<Eigen::MatrixXf> dw,
                     Eigen::Ref<Eigen::VectorXf> db,
                     GemmWorkspace& ws) {
  const float beta = accumulate ? 1.0f : 0.0f;
  Gemm(Trans::kNo, Trans::kYes, delta, x, beta, dw, ws);    // dL/dW (+)= δ Xᵀ
  Gemm(Trans::kNo, Trans::kNo, delta, ones, beta, db, ws);  // dL/db (+)= δ 1
}

void LinearInputGrad(const Eigen::Ref<const Eigen::MatrixXf>& w,
                     const Eigen::Ref<const Eigen::MatrixXf>& delta,
                     Eigen::Ref<Eigen::MatrixXf> dx,
                     GemmWorkspace& ws) {
  Gemm(Trans::kYes, Trans::kNo, w, delta, 0.0f, dx, ws);  // dL/dX = Wᵀ δ
}

void ActivateInPlace(Activation a, Eigen::Ref<Eigen::MatrixXf> h) {
  switch (a) {
    case Activation::kIdentity:
      return;
    case Activation::kRelu:  // h = max(z, 0)
      if (h.outerStride() == h.rows()) {
        elementwise::Relu(h.data(), static_cast<std::size_t>(h.size()));
      } else {
        for (Eigen::Index j = 0; j < h.cols(); ++j)
          elementwise::Relu(h.col(j).data(), static_cast<std::size_t>(h.rows()));
      }
      return;
    case Activation::kTanh:  // h = tanh z
      if (h.outerStride() == h.rows()) {
        elementwise::Tanh(h.data(), static_cast<std::size_t>(h.size()));
      } else {
        for (Eigen::Index j = 0; j < h.cols(); ++j)
          elementwise::Tanh(h.col(j).data(), static_cast<std::size_t>(h.rows()));
      }
      return;
    case Activation::kLeakyRelu:
      h = h.cwiseMax(kLeakyReluSlope * h);
      return;  // h = max(z, 0.01 z)
  }
}

void ActivationBackwardInPlace(Activation a,
                               const Eigen::Ref<const Eigen::MatrixXf>& h,
                               Eigen::Ref<Eigen::MatrixXf> g) {
  switch (a) {
    case Activation::kIdentity:
      return;
    case Activation::kRelu:  // dL/dz = dL/dh ⊙ [h > 0]
      if (h.outerStride() == h.rows() && g.outerStride() == g.rows()) {
        MaskByPositive(h.data(), g.data(), h.size());
      } else {
        for (Eigen::Index j = 0; j < h.cols(); ++j)
          MaskByPositive(h.col(j).data(), g.col(j).data(), h.rows());
      }
      return;
    case Activation::kTanh:  // dL/dz = dL/dh ⊙ (1 − h²)
      if (h.outerStride() == h.rows() && g.outerStride() == g.rows()) {
        elementwise::TanhBackward(h.data(), g.data(), static_cast<std::size_t>(h.size()));
      } else {
        for (Eigen::Index j = 0; j < h.cols(); ++j)
          elementwise::TanhBackward(h.col(j).data(), g.col(j).data(),
                                    static_cast<std::size_t>(h.rows()));
      }
      return;
    case Activation::kLeakyRelu:  // dL/dz = dL/dh ⊙ (1 if h > 0 else 0.01); sign h = sign z
      for (Eigen::Index j = 0; j < h.cols(); ++j)
        elementwise::MaskLeaky(h.col(j).data(), g.col(j).data(), static_cast<std::size_t>(h.rows()),
                               kLeakyReluSlope);
      return;
  }
}

void ScaledTanhForward(const Eigen::Ref<const Eigen::VectorXf>& centre,
                       const Eigen::Ref<const Eigen::VectorXf>& half_range,
                       const Eigen::Ref<const Eigen::VectorXf>& low,
                       const Eigen::Ref<const Eigen::VectorXf>& high,
                       Eigen::Ref<Eigen::MatrixXf> z_to_t,
                       Eigen::Ref<Eigen::MatrixXf> a) {
  z_to_t = z_to_t.array().tanh().matrix();  // t = tanh z
  // a = c + r ⊙ t, column by column
  a = (z_to_t.array().colwise() * half_range.array()).colwise() + centre.array();
  // Rounding of c + r·t can step one ulp past a bound when tanh saturates: keep a in [low, high].
  for (Eigen::Index j = 0; j < a.cols(); ++j) a.col(j) = a.col(j).cwiseMax(low).cwiseMin(high);
}

void ScaledTanhBackwardInPlace(const Eigen::Ref<const Eigen::VectorXf>& half_range,
                               const Eigen::Ref<const Eigen::MatrixXf>& t,
                               Eigen::Ref<Eigen::MatrixXf> g) {
  // dL/dz = dL/da ⊙ r ⊙ (1 − t²)
  g.array() *= (1.0f - t.array().square()).colwise() * half_range.array();
}

}  // namespace mnemo::nn
