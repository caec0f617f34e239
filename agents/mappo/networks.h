// The MAPPO networks (specs/mpe-mappo.md §B1–§B2): the MLP variant (`mappo`), the authors' MLPBase
// followed by a linear head, and the recurrent one (`rmappo`, below), in float32 with a
// hand-written backward pass.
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
// Recurrent variant (`rmappo`, §B2; options.recurrent): the base (above, without the head) is
// followed by the authors' RNNLayer, a one-layer GRU(h → h) (agents/nn/gru.h: the incoming hidden
// state multiplied by the episode mask before every step) and LayerNorm(h) on the GRU's output
// features only (the carried state is the raw GRU state), then the head:
//
//   x_t ─ base ─ GRU(h → h; h_{t−1}·m_t) ─ LayerNorm(h) ─ Linear(h→out) ─ y_t
//
// θ in torch's named_parameters order of R_Actor / R_Critic: base, rnn.rnn (weight_ih 3h×h,
// weight_hh 3h×h, bias_ih, bias_hh: nn::Gru's own flat layout), rnn.norm (γ, β), head. Spread:
// actor 5,993 − 325 + 24,960 + 128 + 325 = 31,081, critic 33,197 (§B2). The GRU's θ lives in the
// flat vector like every other parameter; an nn::Gru works on a copy refreshed at every Forward
// (and its dL/dθ is copied back after Backward), so Adam, clipping and save/load stay single loops
// over params()/grads(). Init (InitOrthogonal): the base's layers, then the GRU (nn::
// InitGruOrthogonal: weight_ih, weight_hh orthogonal gain 1, biases 0), rnn.norm γ = 1, β = 0,
// then the head — the construction order of base, rnn, act in the authors' R_Actor.
// Sequences: Forward(x, h0, masks) over T steps × B rows in the Gru's layout (column t·B + b is
// step t of row b); the rollout calls it with T = 1, training with T = data_chunk_length.
//
// Allocation: workspaces grow to the largest batch seen and are then viewed at the current batch,
// so Forward and Backward do not allocate once that batch has been through both.
#pragma once

#include <Eigen/Core>
#include <iosfwd>
#include <optional>
#include <string_view>
#include <vector>

#include "agents/nn/gemm.h"
#include "agents/nn/gru.h"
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
  bool recurrent = false;    // GRU(h → h) + LayerNorm(h) between the base and the head (rmappo)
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

  bool recurrent() const { return options_.recurrent; }
  int hidden_size() const { return options_.hidden_size; }

  // y = f(x) for x: input_dim × B (B >= 1); valid until the next Forward. The MLP variant only
  // (InvalidArgument "mappo.network.recurrent" for a recurrent net, which needs hidden states).
  nn::ConstMatrixMap Forward(const Eigen::Ref<const Eigen::MatrixXf>& x);
  // The recurrent variant: x is input_dim × (T·B) (column t·B + b = step t of row b), h0 the
  // carried GRU states (hidden_size × B), masks T × B (nn/gru.h). Returns y, output_dim × (T·B).
  // InvalidArgument "mappo.network.input" on a shape mismatch, "mappo.network.recurrent" for an
  // MLP net.
  nn::ConstMatrixMap Forward(const Eigen::Ref<const Eigen::MatrixXf>& x,
                             const Eigen::Ref<const Eigen::MatrixXf>& h0,
                             const Eigen::Ref<const Eigen::MatrixXf>& masks);
  // The GRU state after the last recurrent Forward's final step (hidden_size × B).
  nn::ConstMatrixMap final_state() const;
  nn::ConstMatrixMap output() const { return {out_.data(), output_dim(), batch_}; }
  // dL/dθ into grads() (overwritten) for dy = dL/dy of the last Forward (output_dim × columns);
  // recurrent: BPTT through the whole sequence of the last Forward (not into h0).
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
  void ForwardBase(const Eigen::Ref<const Eigen::MatrixXf>& x);  // the blocks, into y_.back()
  nn::ConstMatrixMap ForwardHead(const float* top);              // the head on h × batch_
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
  Eigen::Index gru_ = 0, rn_gamma_ = 0, rn_beta_ = 0;  // recurrent: GRU θ, rnn.norm γ, β
  Eigen::VectorXf params_, grads_;
  std::optional<nn::Gru> gru_net_;  // works on a copy of params_[gru_, …) (see the top)

  Eigen::Index capacity_ = 0, batch_ = 0;
  Eigen::VectorXf in_, in_hat_, in_r_;              // normalised input (the first block's input)
  std::vector<Eigen::VectorXf> act_, hat_, r_, y_;  // per block: act(z), x̂, 1/σ, LN output
  Eigen::VectorXf rn_hat_, rn_r_, rn_y_;            // rnn.norm: x̂, 1/σ, output (h × columns)
  Eigen::MatrixXf no_dh_;                           // h × 0: no gradient into the final state
  Eigen::VectorXf out_, delta_, delta2_, ones_;
  nn::GemmWorkspace gemm_;
};

}  // namespace mnemo::agents
