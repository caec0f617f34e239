// A 2-D convolution layer (valid padding, stride 1, square k×k kernel, no dilation, no groups)
// as functions on whole minibatches in the nn layout (features × batch, one column per sample;
// layers.h). It is PyTorch's nn.Conv2d(C, F, k) — a cross-correlation, not a flipped
// convolution:
//
//   y[f, i, j] = b[f] + Σ_c Σ_u Σ_v W[f, c, u, v] · x[c, i + u, j + v],
//   i ∈ [0, H − k], j ∈ [0, W − k]                    (output OH × OW = (H − k + 1) × (W − k + 1))
//
// with nn.Conv2d's weight layout F × C × k × k and bias F. The MinAtar torso (Young & Tian 2019;
// shared/specs/minatar.md §8.1) is C×10×10 → 16 filters, 3×3 → 16×8×8 = 1024 features.
//
// Column layout (what one sample's column holds):
//   input   x(c, r, q)  at index (r·W + q)·C + c     — (row, col, channel), channel fastest
//   output  y(f, i, j)  at index (i·OW + j)·F + f    — (row, col, filter), filter fastest
// The input order is the one envs/minatar flattens its observation in (docs/minatar.md: the
// reference's state() grid [y][x][channel], index (10·y + x)·C + c), so an observation column is
// read as it comes, with no transpose; PyTorch's channels-first (C, H, W) tensor of the same grid
// is `obs.reshape(H, W, C).permute(2, 0, 1)`. The output keeps the same (row, col, channel) order;
// the dense layer after it sees a fixed permutation of torch's flatten() order, which changes
// nothing the network can represent (the next layer's columns are permuted alike).
//
// Weight storage: the F × (C·k·k) matrix that torch's weight.view(F, −1) is, column-major like a
// Linear W (column index p = (c·k + u)·k + v, torch's row-major flattening of C × k × k), so
// torch.nn.init.orthogonal_ on the conv weight (which also works on that view) is InitOrthogonal
// on this matrix (init.h).
//
// Computation (im2col): the patches of every sample form P = (C·k·k) × (B·OH·OW), column b·OH·OW +
// i·OW + j holding x[·, i + u, j + v] in the weight's column order. Then the layer is a Linear on
// that matrix, so the three products go through nn::Gemm (layers.h):
//   forward   Z = W P + b 1ᵀ           (F × B·OH·OW: the same bytes as y, F·OH·OW × B)
//   backward  dL/dW = δ Pᵀ,  dL/db = δ 1 (sums over samples AND positions),
//             dL/dP = Wᵀ δ, then dL/dx = col2im(dL/dP): each patch entry added back to its pixel.
#pragma once

#include <Eigen/Core>
#include <string_view>

#include "agents/nn/gemm.h"

namespace mnemo::nn {

struct Conv2dShape {
  int channels = 0;  // C, >= 1
  int height = 0;    // H, >= kernel
  int width = 0;     // W, >= kernel
  int filters = 0;   // F, >= 1
  int kernel = 0;    // k, >= 1

  int out_height() const { return height - kernel + 1; }               // OH
  int out_width() const { return width - kernel + 1; }                 // OW
  int positions() const { return out_height() * out_width(); }         // OH·OW
  int input_size() const { return channels * height * width; }         // rows of x
  int output_size() const { return filters * positions(); }            // rows of y
  int patch_size() const { return channels * kernel * kernel; }        // rows of P, cols of W
  int num_params() const { return filters * patch_size() + filters; }  // W then b

  // Throws InvalidArgument("<field>.<member>: … (got <value>)").
  void Validate(std::string_view field = "conv") const;
  bool operator==(const Conv2dShape&) const = default;
};

// P = im2col(x): x is input_size × B, P is patch_size × (B·positions), column-major and
// contiguous (MNEMO_CHECK).
void Im2Col(const Conv2dShape& s,
            const Eigen::Ref<const Eigen::MatrixXf>& x,
            Eigen::Ref<Eigen::MatrixXf> patches);
// dx = col2im(dP): every entry of dP added onto the input pixel it was copied from (dx is
// overwritten, input_size × B).
void Col2Im(const Conv2dShape& s,
            const Eigen::Ref<const Eigen::MatrixXf>& dpatches,
            Eigen::Ref<Eigen::MatrixXf> dx);

// y = conv(x): w F × patch_size, b F, x input_size × B, `patches` the im2col workspace (patch_size
// × B·positions, filled here and kept for Conv2dParamGrad), y output_size × B (contiguous).
void Conv2dForward(const Conv2dShape& s,
                   const Eigen::Ref<const Eigen::MatrixXf>& w,
                   const Eigen::Ref<const Eigen::VectorXf>& b,
                   const Eigen::Ref<const Eigen::MatrixXf>& x,
                   Eigen::Ref<Eigen::MatrixXf> patches,
                   Eigen::Ref<Eigen::MatrixXf> y,
                   GemmWorkspace& ws);
// For δ = dL/dy (output_size × B) and the forward's patches: dW (=|+=) δ Pᵀ, db (=|+=) δ 1 with
// `ones` a vector of B·positions ones.
void Conv2dParamGrad(const Conv2dShape& s,
                     const Eigen::Ref<const Eigen::MatrixXf>& delta,
                     const Eigen::Ref<const Eigen::MatrixXf>& patches,
                     const Eigen::Ref<const Eigen::VectorXf>& ones,
                     bool accumulate,
                     Eigen::Ref<Eigen::MatrixXf> dw,
                     Eigen::Ref<Eigen::VectorXf> db,
                     GemmWorkspace& ws);
// dx = col2im(Wᵀ δ), with `dpatches` (patch_size × B·positions) as the workspace.
void Conv2dInputGrad(const Conv2dShape& s,
                     const Eigen::Ref<const Eigen::MatrixXf>& w,
                     const Eigen::Ref<const Eigen::MatrixXf>& delta,
                     Eigen::Ref<Eigen::MatrixXf> dpatches,
                     Eigen::Ref<Eigen::MatrixXf> dx,
                     GemmWorkspace& ws);

}  // namespace mnemo::nn
