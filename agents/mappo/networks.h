// The MAPPO networks of the MLP variant (`mappo`, specs/mpe-mappo.md §B1–§B2): the authors'
// MLPBase followed by a linear head, in float32 with a hand-written backward pass.
//
//   x ─ LayerNorm(in) ─ [Linear(in→h) ─ act ─ LayerNorm(h)] ─ ([Linear(h→h) ─ act ─ LayerNorm(h)])
//     × hidden_layers − 1 ─ Linear(h→out) ─ y
//
// MLPBase with use_feature_normalization (the first LayerNorm, optional), layer_N = 1 (one extra
// block: two hidden layers of h = 64 in all), activation Tanh or ReLU; the actor's head gives the
// n = 5 categorical logits, the critic's the value in ValueNorm's normalised units (value_norm.h).
// LayerNorm: agents/nn/layer_norm.h; Linear and activations: agents/nn/layers.h.
//
// Parameters θ in ONE flat float vector (as nn::Mlp: Adam, clipping, save/load are single loops),
// in torch's named_parameters order: feature-norm γ, β; per hidden block W (out×in column-major),
// b, LayerNorm γ, β; head W, b. So the actor for Spread (in 18, h 64, out 5) has
// 36 + 1216 + 128 + 4160 + 128 + 325 = 5,993 parameters and the critic (in 54, out 1) 8,109
// (§B2's counts).
//
// Init (InitOrthogonal, §B2: use_orthogonal): every Linear weight orthogonal (nn::InitOrthogonal)
// with gain `hidden_gain` for the hidden layers (calculate_gain: tanh 5/3, relu √2) and
// `output_gain` for the head (actor 0.01, critic 1), biases 0, LayerNorms γ = 1, β = 0; draws
// layer by layer, first to last.
//
// Recurrent variant (`rmappo`: a GRU after the base, §B2) is not built here; the options refuse it.
//
// Allocation: workspaces grow to the largest batch seen and are then viewed at the current batch,
// so Forward and Backward do not allocate once that batch has been through both.
#pragma once

#include <Eigen/Core>
#include <iosfwd>
#include <string_view>
#include <vector>

#include "agents/nn/gemm.h"
#include "agents/nn/layers.h"
#include "core/rng.h"

namespace mnemo::agents {

struct MappoNetOptions {
  int input_dim = 0;                                  // required, >= 1
  int hidden_size = 64;                               // h, >= 1 (config hidden_size)
  int hidden_layers = 2;                              // >= 1: layer_N + 1 (config layer_N = 1)
  int output_dim = 0;                                 // required, >= 1
  nn::Activation activation = nn::Activation::kTanh;  // Spread script: Tanh (§B2, B11)
  bool feature_norm = true;  // the input LayerNorm (use_feature_normalization)
  // InvalidArgument("<field>.<member>: … (got …)").
  void Validate(std::string_view field = "mappo.network") const;
};

// The gain torch's calculate_gain gives an activation: tanh 5/3, relu √2, identity 1,
// leaky_relu √(2/(1 + 0.01²)).
double ActivationGain(nn::Activation a);

class MappoNet {
 public:
  explicit MappoNet(MappoNetOptions options);

  const MappoNetOptions& options() const { return options_; }
  int input_dim() const { return options_.input_dim; }
  int output_dim() const { return options_.output_dim; }
  Eigen::Index num_params() const { return params_.size(); }
  Eigen::Map<Eigen::VectorXf> params() { return {params_.data(), params_.size()}; }
  Eigen::Map<const Eigen::VectorXf> params() const { return {params_.data(), params_.size()}; }
  Eigen::Map<Eigen::VectorXf> grads() { return {grads_.data(), grads_.size()}; }
  Eigen::Map<const Eigen::VectorXf> grads() const { return {grads_.data(), grads_.size()}; }

  // See the top. Throws InvalidArgument if a gain is negative or not finite.
  void InitOrthogonal(double hidden_gain, double output_gain, Rng& rng);

  // y = f(x) for x: input_dim × B (B >= 1); valid until the next Forward.
  nn::ConstMatrixMap Forward(const Eigen::Ref<const Eigen::MatrixXf>& x);
  nn::ConstMatrixMap output() const { return {out_.data(), output_dim(), batch_}; }
  // dL/dθ into grads() (overwritten) for dy = dL/dy of the last Forward (output_dim × B).
  void Backward(const Eigen::Ref<const Eigen::MatrixXf>& dy);

  // θ (record tag "MNEMO-MN" v1: the architecture, then the floats); Load checks the
  // architecture (InvalidArgument naming the field) and changes nothing on error.
  void Save(std::ostream& out) const;
  void Load(std::istream& in);

 private:
  struct Block {  // offsets into params_/grads_ and sizes of one hidden block
    int in = 0, out = 0;
    Eigen::Index w = 0, b = 0, gamma = 0, beta = 0;
  };
  void EnsureCapacity(Eigen::Index batch);
  nn::MatrixMap P(Eigen::Index offset, Eigen::Index rows, Eigen::Index cols) {
    return {params_.data() + offset, rows, cols};
  }
  nn::MatrixMap G(Eigen::Index offset, Eigen::Index rows, Eigen::Index cols) {
    return {grads_.data() + offset, rows, cols};
  }
  static nn::MatrixMap View(Eigen::VectorXf& buf, Eigen::Index rows, Eigen::Index cols) {
    return {buf.data(), rows, cols};
  }

  MappoNetOptions options_;
  Eigen::Index fn_gamma_ = 0, fn_beta_ = 0;  // feature norm
  std::vector<Block> blocks_;
  Eigen::Index head_w_ = 0, head_b_ = 0;
  Eigen::VectorXf params_, grads_;

  Eigen::Index capacity_ = 0, batch_ = 0;
  Eigen::VectorXf in_, in_hat_, in_r_;              // normalised input (the first block's input)
  std::vector<Eigen::VectorXf> act_, hat_, r_, y_;  // per block: act(z), x̂, 1/σ, LN output
  Eigen::VectorXf out_, delta_, delta2_, ones_;
  nn::GemmWorkspace gemm_;
};

}  // namespace mnemo::agents
