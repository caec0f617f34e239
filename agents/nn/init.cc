#include "agents/nn/init.h"

#include <Eigen/QR>
#include <cmath>

#include "core/errors.h"

namespace mnemo::nn {

void InitLinearPyTorchDefault(Eigen::Ref<Eigen::MatrixXf> w,
                              Eigen::Ref<Eigen::VectorXf> b,
                              Rng& rng) {
  MNEMO_CHECK(b.size() == w.rows()) << "bias size differs from the weight's rows";
  const double bound = 1.0 / std::sqrt(static_cast<double>(w.cols()));  // 1/√fan_in
  for (Eigen::Index i = 0; i < w.rows(); ++i)
    for (Eigen::Index j = 0; j < w.cols(); ++j)
      w(i, j) = static_cast<float>(rng.Uniform(-bound, bound));  // W_ij ~ U(±1/√fan_in)
  for (Eigen::Index i = 0; i < b.size(); ++i)
    b(i) = static_cast<float>(rng.Uniform(-bound, bound));  // b_i ~ U(±1/√fan_in)
}

void InitOrthogonal(Eigen::Ref<Eigen::MatrixXf> w, double gain, Rng& rng) {
  RequireNonNegative(gain, "orthogonal.gain");
  const Eigen::Index rows = w.rows();
  const Eigen::Index cols = w.cols();
  // G ~ N(0,1)^{rows×cols}, drawn in row-major order.
  Eigen::MatrixXd g(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i)
    for (Eigen::Index j = 0; j < cols; ++j) g(i, j) = rng.Normal();
  const bool wide = rows < cols;
  if (wide) g.transposeInPlace();  // QR of the tall cols×rows matrix
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(g);
  // Thin Q (tall×short) and the signs of diag(R).
  Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(g.rows(), g.cols());
  for (Eigen::Index j = 0; j < g.cols(); ++j)
    if (qr.matrixQR()(j, j) < 0.0) q.col(j) = -q.col(j);  // Q ← Q diag(sign R_jj)
  if (wide) q.transposeInPlace();
  w = (gain * q).cast<float>();  // W = gain · Q
}

void InitPyTorchDefault(Mlp& net, Rng& rng) {
  // nn.Conv2d.reset_parameters is nn.Linear's on the F × (C·k·k) view: fan_in = C·k·k
  if (net.conv()) InitLinearPyTorchDefault(net.conv_weight(), net.conv_bias(), rng);
  for (int l = 0; l < net.num_layers(); ++l)
    InitLinearPyTorchDefault(net.weight(l), net.bias(l), rng);
}

void InitOrthogonal(Mlp& net, double hidden_gain, double output_gain, float bias, Rng& rng) {
  RequireNonNegative(hidden_gain, "orthogonal.hidden_gain");
  RequireNonNegative(output_gain, "orthogonal.output_gain");
  RequireFinite(bias, "orthogonal.bias");
  if (net.conv()) {  // the conv stage is a hidden layer: orthogonal_ on its F × (C·k·k) view
    InitOrthogonal(net.conv_weight(), hidden_gain, rng);
    net.conv_bias().setConstant(bias);
  }
  for (int l = 0; l < net.num_layers(); ++l) {
    InitOrthogonal(net.weight(l), l + 1 < net.num_layers() ? hidden_gain : output_gain, rng);
    net.bias(l).setConstant(bias);
  }
}

}  // namespace mnemo::nn
