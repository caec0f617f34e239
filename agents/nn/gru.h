// A one-layer GRU in float32 with backpropagation through time: torch.nn.GRU's cell (PyTorch
// documentation, torch.nn.GRU, "for each element in the input sequence, each layer computes"):
//   r_t = σ(W_ir x_t + b_ir + W_hr h + b_hr)                 reset gate
//   z_t = σ(W_iz x_t + b_iz + W_hz h + b_hz)                 update gate
//   n_t = tanh(W_in x_t + b_in + r_t ⊙ (W_hn h + b_hn))      candidate (r multiplies b_hn too)
//   h_t = (1 − z_t) ⊙ n_t + z_t ⊙ h
// with h = m_t ⊙ h_{t−1}: the incoming hidden state is multiplied by the episode mask m_t ∈ {0, 1}
// BEFORE step t, as MAPPO's RNNLayer does inside a chunk (specs/mpe-mappo.md B2, B7). The output
// of step t is h_t itself (torch's `output`); LayerNorm and heads follow elsewhere.
//
// Layout (agents/nn, layers.h): features × batch, one column per sample. A sequence batch of B
// independent rows over T steps is an in × (T·B) matrix whose column t·B + b is step t of row b;
// masks are T × B (mask(t, b)); the outputs are H × (T·B) in the same order.
//
// Parameters θ live in ONE flat float vector (with dL/dθ in a vector of the same shape), in the
// order of torch's named_parameters(): weight_ih (3H × in, row blocks r | z | n), weight_hh
// (3H × H, same blocks), bias_ih (3H), bias_hh (3H). Each matrix is stored column-major, as the
// Mlp's weights (torch's weight_ih_l0 is row-major: loading it here is a transposing copy).
// torch's parameter count for GRU(64 → 64): 192·64 + 192·64 + 2·192 = 24,960.
//
// Backward is BPTT through the last Forward, with the derivatives taken from the stored gates
// (gru.cc lists them). dL/dθ sums over every step and row; the reset mask stops the gradient at
// a reset exactly as it stops the state.
//
// Allocation: the buffers grow to the largest T·B (and B) seen and are then reused; Gemm's
// workspace grows once per new shape. So after a first Forward (and Backward) of each shape,
// further calls of those shapes — the rollout's one-step calls (T = 1) interleaved with the
// training's chunk calls (T = L) — do not touch the heap (tests/agents/nn_gru_test.cc).
#pragma once

#include <Eigen/Core>
#include <string_view>

#include "agents/nn/gemm.h"
#include "agents/nn/layers.h"
#include "agents/nn/mlp.h"  // ParamGrad
#include "core/rng.h"

namespace mnemo::nn {

struct GruOptions {
  int input_dim = 0;   // required, >= 1 (MAPPO: 64, the base's output)
  int hidden_dim = 0;  // required, >= 1 (MAPPO: hidden_size 64)

  // Throws InvalidArgument("<field>.<member>: …") naming the value.
  void Validate(std::string_view field = "gru") const;
};

class Gru {
 public:
  // Validates the options; parameters and gradients start at zero (InitGruOrthogonal below).
  explicit Gru(GruOptions options);

  const GruOptions& options() const { return options_; }
  int input_dim() const { return options_.input_dim; }
  int hidden_dim() const { return options_.hidden_dim; }
  Eigen::Index num_params() const { return params_.size(); }

  // The flat θ and dL/dθ, and views of the four tensors inside them.
  Eigen::Map<Eigen::VectorXf> params() { return {params_.data(), params_.size()}; }
  Eigen::Map<const Eigen::VectorXf> params() const { return {params_.data(), params_.size()}; }
  Eigen::Map<Eigen::VectorXf> grads() { return {grads_.data(), grads_.size()}; }
  Eigen::Map<const Eigen::VectorXf> grads() const { return {grads_.data(), grads_.size()}; }
  MatrixMap weight_ih() { return {params_.data(), 3 * hidden_dim(), input_dim()}; }
  ConstMatrixMap weight_ih() const { return {params_.data(), 3 * hidden_dim(), input_dim()}; }
  MatrixMap weight_hh() { return {params_.data() + whh_offset_, 3 * hidden_dim(), hidden_dim()}; }
  ConstMatrixMap weight_hh() const {
    return {params_.data() + whh_offset_, 3 * hidden_dim(), hidden_dim()};
  }
  Eigen::Map<Eigen::VectorXf> bias_ih() { return {params_.data() + bih_offset_, 3 * hidden_dim()}; }
  Eigen::Map<const Eigen::VectorXf> bias_ih() const {
    return {params_.data() + bih_offset_, 3 * hidden_dim()};
  }
  Eigen::Map<Eigen::VectorXf> bias_hh() { return {params_.data() + bhh_offset_, 3 * hidden_dim()}; }
  Eigen::Map<const Eigen::VectorXf> bias_hh() const {
    return {params_.data() + bhh_offset_, 3 * hidden_dim()};
  }
  MatrixMap weight_ih_grad() { return {grads_.data(), 3 * hidden_dim(), input_dim()}; }
  MatrixMap weight_hh_grad() {
    return {grads_.data() + whh_offset_, 3 * hidden_dim(), hidden_dim()};
  }
  Eigen::Map<Eigen::VectorXf> bias_ih_grad() {
    return {grads_.data() + bih_offset_, 3 * hidden_dim()};
  }
  Eigen::Map<Eigen::VectorXf> bias_hh_grad() {
    return {grads_.data() + bhh_offset_, 3 * hidden_dim()};
  }
  void ZeroGrad() { grads_.setZero(); }

  // Runs T = x.cols() / B steps for B = h0.cols() rows: x is in × (T·B), h0 is H × B, masks is
  // T × B. Returns the outputs h_t, H × (T·B) (valid until the next Forward). h0 may be the
  // previous call's final_state() (the rollout's carried state): it is copied first. Shapes are
  // checked (MNEMO_CHECK); B >= 1 and T >= 1. Inputs that are not plain column-major float matrices
  // (expressions) are evaluated into a temporary by Eigen::Ref: pass matrices, Maps or blocks.
  ConstMatrixMap Forward(const Eigen::Ref<const Eigen::MatrixXf>& x,
                         const Eigen::Ref<const Eigen::MatrixXf>& h0,
                         const Eigen::Ref<const Eigen::MatrixXf>& masks);
  // The last Forward's outputs, and its final state h_{T−1} (H × B; the last B output columns).
  // A Map (not a MatrixXf) so that alternating batch sizes never reallocate it.
  ConstMatrixMap output() const { return {out_.data(), hidden_dim(), steps_ * batch_}; }
  ConstMatrixMap final_state() const {
    const Eigen::Index first = steps_ == 0 ? 0 : (steps_ - 1) * batch_ * hidden_dim();
    return {out_.data() + first, hidden_dim(), batch_};
  }
  int steps() const { return static_cast<int>(steps_); }  // T of the last Forward
  int batch() const { return static_cast<int>(batch_); }  // B of the last Forward

  // BPTT through the last Forward for L with dL/d(outputs) = dy (H × (T·B)) and dL/d(final state)
  // = dh_final (H × B, or 0 columns for zero; it adds to dy's last step, since the final state is
  // that output). dL/dθ goes into grads() as `param_grad` says; dL/dx and dL/dh0 into
  // input_grad() and initial_state_grad() (dL/dx only when `want_input_grad`).
  void Backward(const Eigen::Ref<const Eigen::MatrixXf>& dy,
                const Eigen::Ref<const Eigen::MatrixXf>& dh_final,
                ParamGrad param_grad = ParamGrad::kOverwrite,
                bool want_input_grad = true);
  // dL/dx of the last Backward that asked for it, in × (T·B).
  ConstMatrixMap input_grad() const { return {dx_.data(), input_dim(), steps_ * batch_}; }
  // dL/dh0 for the h0 passed to Forward, H × B: the mask of step 0 is applied (a row with
  // mask(0, b) = 0 gets a zero column).
  ConstMatrixMap initial_state_grad() const { return {dh_.data(), hidden_dim(), batch_}; }

 private:
  void EnsureCapacity(Eigen::Index steps, Eigen::Index batch);

  GruOptions options_;
  Eigen::Index whh_offset_ = 0, bih_offset_ = 0, bhh_offset_ = 0;
  Eigen::VectorXf params_, grads_;

  // Workspaces sized for `capacity_` columns (T·B) and `batch_capacity_` rows, viewed at the last
  // Forward's shape.
  Eigen::Index capacity_ = 0, batch_capacity_ = 0;
  Eigen::Index steps_ = 0, batch_ = 0;
  Eigen::VectorXf x_;      // copy of the input, in × TB (for dL/dW_ih = δ_i xᵀ)
  Eigen::VectorXf h0_;     // copy of h0, H × B
  Eigen::VectorXf masks_;  // copy of the masks, column t·B + b (the Forward's order)
  Eigen::VectorXf gates_;  // r | z | n of every step, 3H × TB
  Eigen::VectorXf hn_;     // W_hn h + b_hn of every step, H × TB (dL/dr needs it)
  Eigen::VectorXf hm_;     // m_t ⊙ h_{t−1}, the state entering each step, H × TB
  Eigen::VectorXf out_;    // h_t, H × TB
  Eigen::VectorXf gh_;     // W_hh h + b_hh of one step, 3H × B
  Eigen::VectorXf dgi_;    // dL/d(W_i· x + b_i·) for r | z | n, 3H × TB
  Eigen::VectorXf dgh_;    // dL/d(W_h· h + b_h·) for r | z | n, 3H × TB
  Eigen::VectorXf dh_;     // running dL/dh_t, then dL/dh0; H × B
  Eigen::VectorXf dhm_;    // dL/d(m_t ⊙ h_{t−1}) of one step, H × B
  Eigen::VectorXf dx_;     // dL/dx, in × TB
  Eigen::VectorXf ones_;   // 1 (TB), for the bias sums
  GemmWorkspace gemm_;
};

// MAPPO's GRU initialisation (specs/mpe-mappo.md B2, from the authors' RNNLayer): weight_ih and
// weight_hh each ONE orthogonal matrix (3H × in and 3H × H, torch.nn.init.orthogonal_ on the whole
// tensor, gain 1; init.h), every bias 0. Draws weight_ih first, then weight_hh.
void InitGruOrthogonal(Gru& gru, Rng& rng);

}  // namespace mnemo::nn
