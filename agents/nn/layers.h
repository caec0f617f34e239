// The layers of agents/nn, as functions on whole minibatches stored column-major, one column per
// sample (features × batch): a sample's features are contiguous, the same bytes as PyTorch's
// row-major (batch, features) tensor, so a replay-buffer row copies straight into a column, and
// the bias and every activation run down contiguous columns.
//
//   Linear        y = W x + b                       W: out×in, b: out (nn.Linear's convention)
//                 backward  dL/dW = δ xᵀ,  dL/db = δ 1,  dL/dx = Wᵀ δ,  δ = dL/dy
//   ReLU          h = max(z, 0)                     dL/dz = dL/dh ⊙ [h > 0]   (0 at z = 0, as
//   torch) Tanh          h = tanh z                        dL/dz = dL/dh ⊙ (1 − h²) ScaledTanh    a
//   = c + r ⊙ tanh z,  c = (high + low)/2,  r = (high − low)/2
//                 (the deterministic actor head: a ∈ [low, high], = low + (tanh z + 1)/2 ⊙ (high −
//                 low)) dL/dz = dL/da ⊙ r ⊙ (1 − t²),  t = tanh z
// Derivatives are taken from the layer's output (h, or t for the head), so a forward pass keeps
// only post-activation values.
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>

#include "agents/nn/gemm.h"

namespace mnemo::nn {

using MatrixMap = Eigen::Map<Eigen::MatrixXf>;
using ConstMatrixMap = Eigen::Map<const Eigen::MatrixXf>;

// Hidden-layer activation. kLeakyRelu is torch.nn.LeakyReLU with its default negative slope
// 0.01 (XuanCe's `leaky_relu`, which the paper's baselines use): h = z for z > 0, 0.01 z otherwise.
enum class Activation { kIdentity, kRelu, kTanh, kLeakyRelu };
inline constexpr float kLeakyReluSlope = 0.01f;
// What follows the last Linear.
enum class OutputHead { kIdentity, kTanh, kScaledTanh };

std::string_view ActivationName(Activation a);  // "identity", "relu", "tanh", "leaky_relu"
std::string_view OutputHeadName(OutputHead h);  // "identity", "tanh", "scaled_tanh"
// Inverse of the names above; throws InvalidArgument("<field>: unknown ... (got <name>)").
Activation ParseActivation(std::string_view name, std::string_view field);
OutputHead ParseOutputHead(std::string_view name, std::string_view field);

// Linear forward: Y = W X + b 1ᵀ (Y: out×B). Y must not alias X.
void LinearForward(const Eigen::Ref<const Eigen::MatrixXf>& w,
                   const Eigen::Ref<const Eigen::VectorXf>& b,
                   const Eigen::Ref<const Eigen::MatrixXf>& x,
                   Eigen::Ref<Eigen::MatrixXf> y,
                   GemmWorkspace& ws);

// Linear backward for δ = dL/dY: dW (=|+=) δ Xᵀ and db (=|+=) δ 1 when `accumulate` is false|true,
// using `ones` (a B-vector of ones) for the bias sum.
void LinearParamGrad(const Eigen::Ref<const Eigen::MatrixXf>& delta,
                     const Eigen::Ref<const Eigen::MatrixXf>& x,
                     const Eigen::Ref<const Eigen::VectorXf>& ones,
                     bool accumulate,
                     Eigen::Ref<Eigen::MatrixXf> dw,
                     Eigen::Ref<Eigen::VectorXf> db,
                     GemmWorkspace& ws);
// dX = Wᵀ δ.
void LinearInputGrad(const Eigen::Ref<const Eigen::MatrixXf>& w,
                     const Eigen::Ref<const Eigen::MatrixXf>& delta,
                     Eigen::Ref<Eigen::MatrixXf> dx,
                     GemmWorkspace& ws);

// In place: H ← act(H), and G ← G ⊙ act'(·) evaluated from the activation's output H.
void ActivateInPlace(Activation a, Eigen::Ref<Eigen::MatrixXf> h);
void ActivationBackwardInPlace(Activation a,
                               const Eigen::Ref<const Eigen::MatrixXf>& h,
                               Eigen::Ref<Eigen::MatrixXf> g);

// Actor head: T ← tanh Z (in place), A = c 1ᵀ + r ⊙ T, then A clamped into [low, high] (float
// rounding of c + r·t can pass a bound by one ulp when t = ±1; the clamp acts only there, where
// 1 − t² = 0 already). Backward G ← G ⊙ r ⊙ (1 − T²).
void ScaledTanhForward(const Eigen::Ref<const Eigen::VectorXf>& centre,
                       const Eigen::Ref<const Eigen::VectorXf>& half_range,
                       const Eigen::Ref<const Eigen::VectorXf>& low,
                       const Eigen::Ref<const Eigen::VectorXf>& high,
                       Eigen::Ref<Eigen::MatrixXf> z_to_t,
                       Eigen::Ref<Eigen::MatrixXf> a);
void ScaledTanhBackwardInPlace(const Eigen::Ref<const Eigen::VectorXf>& half_range,
                               const Eigen::Ref<const Eigen::MatrixXf>& t,
                               Eigen::Ref<Eigen::MatrixXf> g);

}  // namespace mnemo::nn
