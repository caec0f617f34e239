// Parameter initialisation, every draw from an explicit mnemo::Rng.
//
// PyTorch default (torch.nn.Linear.reset_parameters): kaiming_uniform_(W, a = √5) draws
//   W_ij ~ U(−bound, bound),  bound = gain · √(3 / fan_in),  gain = √(2 / (1 + a²)) = √(1/3),
// i.e. bound = 1/√fan_in; and b_i ~ U(−1/√fan_in, 1/√fan_in). fan_in = in.
//
// Orthogonal (torch.nn.init.orthogonal_(W, gain)): G ~ N(0, 1)^{out×in} (transposed when out < in,
// so that it is tall), G = QR, Q ← Q · diag(sign R_jj) (the sign fix makes Q Haar-distributed),
// transposed back, W = gain · Q. So WᵀW = gain² I when out >= in, WWᵀ = gain² I when out < in.
// The bias is set to a constant (CleanRL's layer_init: 0).
//
// Draw order, for reproducibility: W in row-major order (i over out, j over in: the memory order
// of torch's out×in tensor), then b; layers first to last. Uniforms are Rng::Uniform in double,
// rounded to float; the QR runs in double.
#pragma once

#include <Eigen/Core>

#include "agents/nn/mlp.h"
#include "core/rng.h"

namespace mnemo::nn {

void InitLinearPyTorchDefault(Eigen::Ref<Eigen::MatrixXf> w,
                              Eigen::Ref<Eigen::VectorXf> b,
                              Rng& rng);
// W = gain · (orthonormal columns or rows); gain finite and >= 0 (InvalidArgument otherwise).
void InitOrthogonal(Eigen::Ref<Eigen::MatrixXf> w, double gain, Rng& rng);

// A conv stage (mlp.h) counts as the first hidden layer: its F × (C·k·k) weight (torch's
// weight.view(F, −1), which is what both torch inits act on) is drawn like a Linear W, first.
//
// Every layer of `net`, first to last.
void InitPyTorchDefault(Mlp& net, Rng& rng);
// Hidden layers with `hidden_gain`, the last with `output_gain`, every bias = `bias` (CleanRL's
// PPO: √2, 0.01 for the actor / 1 for the critic, bias 0).
void InitOrthogonal(Mlp& net, double hidden_gain, double output_gain, float bias, Rng& rng);

}  // namespace mnemo::nn
