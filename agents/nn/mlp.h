// A multilayer perceptron in float32 with a hand-written backward pass:
//   x → [Conv2d → act →] Linear → act → … → Linear → act → Linear → head → y
// with an optional convolutional input stage (MlpOptions::conv, conv2d.h: the MinAtar torso is
// conv {C, 10, 10, 16 filters, 3×3} then hidden {128}), `hidden` sizes, one hidden activation (ReLU
// or Tanh) and an output head (identity for critics, tanh, or the deterministic actor's ScaledTanh
// a = c + r ⊙ tanh z onto [low, high]; layers.h has every layer's equations).
//
// Parameters θ live in ONE flat float vector, layer by layer (W_l column-major, then b_l; with a
// conv stage its F × (C·k·k) weight and F bias come first), and so do their gradients: Adam,
// clipping, Polyak averaging and save/load are single loops over it. Minibatches are column-major,
// features × batch (layers.h says why). Forward keeps the post-activation values; Backward then
// gives dL/dθ and, when asked, dL/dx (the critic's input gradient that DDPG/TD3 need for ∂Q/∂a).
//
// Allocation: the workspaces grow to the largest batch seen and are then reused, so Forward and
// Backward do not touch the heap once a batch of that size or larger has been through both
// (tests/agents/nn_alloc_test.cc checks it). An input that is not a plain column-major float
// matrix (e.g. an expression) is evaluated into a temporary by Eigen::Ref: pass a matrix, a Map or
// a block of whole columns.
#pragma once

#include <Eigen/Core>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "agents/nn/conv2d.h"
#include "agents/nn/gemm.h"
#include "agents/nn/layers.h"

namespace mnemo::nn {

struct MlpOptions {
  int input_dim = 0;                          // required, >= 1
  std::vector<int> hidden = {256, 256};       // hidden widths, each >= 1 (CleanRL's DDPG/TD3 sizes)
  int output_dim = 0;                         // required, >= 1
  Activation activation = Activation::kRelu;  // hidden activation (CleanRL's DDPG/TD3: ReLU)
  OutputHead head = OutputHead::kIdentity;    // identity (critic), tanh, scaled_tanh (actor)
  // kScaledTanh only: the action bounds, output_dim entries each, finite, low < high.
  std::vector<float> action_low;
  std::vector<float> action_high;
  // Optional convolutional input stage (default none: a plain MLP, bit for bit as before). When
  // set, x (input_dim = conv->input_size(), read in conv2d.h's (row, col, channel) order) goes
  // through the convolution and the hidden activation, and its output_size() features feed the
  // first Linear layer. num_layers(), weight(l) etc. still count the Linear layers only.
  std::optional<Conv2dShape> conv;

  // Throws InvalidArgument("<field>.<member>: …") naming the value.
  void Validate(std::string_view field = "mlp") const;
};

// Throws InvalidArgument("<field>: …") unless `hidden` names at least one hidden layer, each of
// width >= 1 (the agents' options: an actor or critic needs a hidden layer).
void RequireHiddenSizes(const std::vector<int>& hidden, const std::string& field);

// How Backward treats dL/dθ.
enum class ParamGrad {
  kSkip,  // leave grads() untouched (e.g. ∂Q/∂a through a critic that is not being trained)
  kOverwrite,   // grads() = dL/dθ
  kAccumulate,  // grads() += dL/dθ (torch's .grad semantics across several backward calls)
};

class Mlp {
 public:
  // Validates the options; parameters and gradients start at zero (see init.h).
  explicit Mlp(MlpOptions options);

  const MlpOptions& options() const { return options_; }
  int input_dim() const { return options_.input_dim; }
  int output_dim() const { return options_.output_dim; }
  int num_layers() const { return static_cast<int>(in_.size()); }  // Linear layers
  // The conv stage (nullptr without one), its W (F × C·k·k, column-major) and b inside θ, and
  // their gradients inside grads() (conv2d.h has the layout).
  const Conv2dShape* conv() const { return options_.conv ? &*options_.conv : nullptr; }
  MatrixMap conv_weight() { return ConvMap(params_); }
  ConstMatrixMap conv_weight() const { return {params_.data(), conv_rows(), conv_cols()}; }
  Eigen::Map<Eigen::VectorXf> conv_bias() {
    return {params_.data() + conv_b_offset(), conv_rows()};
  }
  MatrixMap conv_weight_grad() { return ConvMap(grads_); }
  Eigen::Map<Eigen::VectorXf> conv_bias_grad() {
    return {grads_.data() + conv_b_offset(), conv_rows()};
  }
  int layer_in(int l) const { return in_[l]; }
  int layer_out(int l) const { return out_[l]; }
  Eigen::Index num_params() const { return params_.size(); }

  // The flat θ and dL/dθ, and views of layer l's W (out×in) and b inside them.
  Eigen::Map<Eigen::VectorXf> params() { return {params_.data(), params_.size()}; }
  Eigen::Map<const Eigen::VectorXf> params() const { return {params_.data(), params_.size()}; }
  Eigen::Map<Eigen::VectorXf> grads() { return {grads_.data(), grads_.size()}; }
  Eigen::Map<const Eigen::VectorXf> grads() const { return {grads_.data(), grads_.size()}; }
  MatrixMap weight(int l) { return {params_.data() + w_offset_[l], out_[l], in_[l]}; }
  ConstMatrixMap weight(int l) const { return {params_.data() + w_offset_[l], out_[l], in_[l]}; }
  Eigen::Map<Eigen::VectorXf> bias(int l) { return {params_.data() + b_offset_[l], out_[l]}; }
  Eigen::Map<const Eigen::VectorXf> bias(int l) const {
    return {params_.data() + b_offset_[l], out_[l]};
  }
  MatrixMap weight_grad(int l) { return {grads_.data() + w_offset_[l], out_[l], in_[l]}; }
  Eigen::Map<Eigen::VectorXf> bias_grad(int l) { return {grads_.data() + b_offset_[l], out_[l]}; }
  void ZeroGrad() { grads_.setZero(); }

  // The head's c = (high + low)/2 and r = (high − low)/2 (empty unless kScaledTanh).
  const Eigen::VectorXf& action_centre() const { return centre_; }
  const Eigen::VectorXf& action_half_range() const { return half_range_; }

  // y = f(x) for x: input_dim × B (B >= 1). The result stays valid until the next Forward.
  ConstMatrixMap Forward(const Eigen::Ref<const Eigen::MatrixXf>& x);
  // The last Forward's output (output_dim × B).
  ConstMatrixMap output() const { return {act_[num_layers() - 1].data(), output_dim(), batch_}; }

  // Backpropagates dy = dL/dy (output_dim × B, the B of the last Forward) through that Forward:
  // dL/dθ into grads() as `param_grad` says, and dL/dx into input_grad() when `want_input_grad`.
  void Backward(const Eigen::Ref<const Eigen::MatrixXf>& dy,
                ParamGrad param_grad = ParamGrad::kOverwrite,
                bool want_input_grad = false);
  // dL/dx of the last Backward that asked for it (input_dim × B).
  ConstMatrixMap input_grad() const { return {dx_.data(), input_dim(), batch_}; }

  // The same passes split between two threads that share this network (TD3Options::threads = 2).
  // With a conv stage the ranged calls work the same way: im2col, the conv product and col2im are
  // per column, and the conv's dW and db go whole to part 0.
  // The samples of a minibatch are independent in the forward pass and in the backward pass down
  // to δ_l = dL/dz_l, so there each thread takes a range of COLUMNS; dL/dθ sums over the samples,
  // so there each thread takes a range of ROWS of every dW_l and db_l, each entry still summed
  // over all B samples. Each thread passes its own GemmWorkspace. On the SIMD GEMM paths a
  // product forms each entry of its result by the same sum whatever the row or column range
  // (gemm.h: the order depends on the inner dimension alone), and the element-wise steps are
  // per entry, so the split passes give Forward's and Backward's bits
  // (tests/agents/nn_mlp_test.cc).
  //   PrepareBatch(B)  once, on one thread, before the ranged calls of a batch of B samples;
  //   ForwardColumns   columns [begin, end) of Forward(x), x the whole input_dim × B;
  //   BackwardColumns  columns [begin, end) of δ_l for every layer, and of dL/dx when asked, for
  //                    dy the whole output_dim × B (after a Forward of every column);
  //   ParamGradPart    once every column's δ is in: part `part` of `parts` row ranges of every
  //                    dW_l and db_l (a layer narrower than kMinSplitRows goes whole to part 0).
  // Forward and Backward are these calls on the whole batch with the network's own workspace.
  static constexpr int kMinSplitRows = 64;
  void PrepareBatch(Eigen::Index batch);
  void ForwardColumns(const Eigen::Ref<const Eigen::MatrixXf>& x,
                      Eigen::Index begin,
                      Eigen::Index end,
                      GemmWorkspace& ws);
  void BackwardColumns(const Eigen::Ref<const Eigen::MatrixXf>& dy,
                       Eigen::Index begin,
                       Eigen::Index end,
                       bool want_input_grad,
                       GemmWorkspace& ws);
  void ParamGradPart(int part, int parts, ParamGrad param_grad, GemmWorkspace& ws);
  // The rows [first, second) of a layer with `rows` outputs that ParamGradPart(part, parts) takes.
  static std::pair<Eigen::Index, Eigen::Index> PartRows(Eigen::Index rows, int part, int parts);
  // The network's own workspace (the one Forward and Backward use).
  GemmWorkspace& workspace() { return gemm_; }

  // Copies θ from a network of the same architecture (InvalidArgument otherwise).
  void CopyParamsFrom(const Mlp& other);
  // Throws InvalidArgument("<field>.<member>: …") unless `other` has this architecture.
  void RequireSameArchitecture(const Mlp& other, std::string_view field) const;

  // θ and the architecture, in the versioned binary format of serialize.h; Load checks that the
  // stored architecture is this one (InvalidArgument naming the field) and leaves θ unchanged on
  // any error.
  void Save(std::ostream& out) const;
  void Load(std::istream& in);

 private:
  void EnsureCapacity(Eigen::Index batch);
  Eigen::Index conv_rows() const { return options_.conv ? options_.conv->filters : 0; }
  Eigen::Index conv_cols() const { return options_.conv ? options_.conv->patch_size() : 0; }
  Eigen::Index conv_b_offset() const { return conv_rows() * conv_cols(); }
  MatrixMap ConvMap(Eigen::VectorXf& v) { return {v.data(), conv_rows(), conv_cols()}; }

  MlpOptions options_;
  std::vector<int> in_, out_;                      // per Linear layer
  std::vector<Eigen::Index> w_offset_, b_offset_;  // into params_ / grads_
  Eigen::VectorXf params_, grads_;
  Eigen::VectorXf centre_, half_range_, low_, high_;  // ScaledTanh head

  // Workspaces, sized for `capacity_` samples, viewed at the current `batch_`.
  Eigen::Index capacity_ = 0;
  Eigen::Index batch_ = 0;
  Eigen::VectorXf x_;                   // copy of the input (input_dim × B)
  std::vector<Eigen::VectorXf> act_;    // post-activation of each layer; the last is y
  Eigen::VectorXf tanh_;                // ScaledTanh head: t = tanh z
  std::vector<Eigen::VectorXf> delta_;  // δ_l = dL/dz_l of each layer (out_l × B)
  Eigen::VectorXf dx_;                  // dL/dx
  Eigen::VectorXf ones_;                // 1 (B), for dL/db = δ 1
  // Conv stage only (empty otherwise).
  Eigen::VectorXf conv_patches_;   // im2col(x) (C·k·k × B·OH·OW)
  Eigen::VectorXf conv_act_;       // act(conv(x)) (F·OH·OW × B), the first Linear's input
  Eigen::VectorXf conv_delta_;     // dL/d(conv output before act)
  Eigen::VectorXf conv_dpatches_;  // dL/dP for dL/dx
  Eigen::VectorXf conv_ones_;      // 1 (B·OH·OW), for dL/db of the conv
  GemmWorkspace gemm_;
};

}  // namespace mnemo::nn
