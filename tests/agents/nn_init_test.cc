// agents/nn/init: the PyTorch-default bounds and moments, and orthogonality WᵀW = gain² I with
// the sign convention of torch.nn.init.orthogonal_ (Qᵀ G upper triangular with diag > 0).
#include <gtest/gtest.h>

#include <cmath>

#include "agents/nn/init.h"
#include "core/errors.h"

namespace mnemo::nn {
namespace {

MlpOptions Options(int in, std::vector<int> hidden, int out) {
  MlpOptions o;
  o.input_dim = in;
  o.hidden = std::move(hidden);
  o.output_dim = out;
  return o;
}

TEST(Init, PyTorchDefaultDrawsUniformWithinOneOverSqrtFanIn) {
  Mlp net(Options(14, {256, 256}, 1));
  Rng rng(1);
  InitPyTorchDefault(net, rng);
  for (int l = 0; l < net.num_layers(); ++l) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(net.layer_in(l)));
    const auto w = net.weight(l);
    const auto b = net.bias(l);
    EXPECT_LE(w.cwiseAbs().maxCoeff(), bound) << "layer " << l;
    EXPECT_LE(b.cwiseAbs().maxCoeff(), bound) << "layer " << l;
    if (w.size() >= 3000) {
      // U(−a, a): mean 0, variance a²/3, max |w| → a. With n draws the sample variance's
      // standard error is a²·√(4/45n) ≈ 0.3 a²/√n: 5 of those is the tolerance.
      const double n = static_cast<double>(w.size());
      const double mean = w.cast<double>().mean();
      const double var = w.cast<double>().array().square().mean() - mean * mean;
      EXPECT_NEAR(mean, 0.0, 5.0 * bound / std::sqrt(3.0 * n));
      EXPECT_NEAR(var, bound * bound / 3.0, 5.0 * 0.3 * bound * bound / std::sqrt(n));
      EXPECT_GT(w.cwiseAbs().maxCoeff(), 0.99 * bound);
    }
  }
}

TEST(Init, SameSeedSameParametersOtherSeedOther) {
  Mlp a(Options(3, {8}, 2)), b(Options(3, {8}, 2)), c(Options(3, {8}, 2));
  Rng ra(7), rb(7), rc(8);
  InitPyTorchDefault(a, ra);
  InitPyTorchDefault(b, rb);
  InitPyTorchDefault(c, rc);
  EXPECT_TRUE((a.params().array() == b.params().array()).all());
  EXPECT_FALSE((a.params().array() == c.params().array()).all());
  // W is drawn in row-major order first, then b: the first draw is W(0, 0).
  Rng again(7);
  const double bound = 1.0 / std::sqrt(3.0);
  EXPECT_EQ(a.weight(0)(0, 0), static_cast<float>(again.Uniform(-bound, bound)));
  EXPECT_EQ(a.weight(0)(0, 1), static_cast<float>(again.Uniform(-bound, bound)));
}

// Checks W = gain·Q with Q from the QR of the Gaussian G drawn by the same Rng stream.
void CheckOrthogonal(int rows, int cols, double gain, std::uint64_t seed) {
  Eigen::MatrixXf w(rows, cols);
  Rng rng(seed);
  InitOrthogonal(w, gain, rng);
  const Eigen::MatrixXd wd = w.cast<double>();
  const double tol = 1e-5 * gain * gain * std::max(rows, cols);  // float rounding of Q
  if (rows >= cols) {
    const Eigen::MatrixXd wtw = wd.transpose() * wd;  // WᵀW = gain² I
    EXPECT_LT((wtw - gain * gain * Eigen::MatrixXd::Identity(cols, cols)).norm(), tol)
        << rows << "×" << cols;
  } else {
    const Eigen::MatrixXd wwt = wd * wd.transpose();  // WWᵀ = gain² I
    EXPECT_LT((wwt - gain * gain * Eigen::MatrixXd::Identity(rows, rows)).norm(), tol)
        << rows << "×" << cols;
  }
  // The sign fix: with G re-drawn (row-major, as documented) and made tall, R = Qᵀ G is upper
  // triangular with a positive diagonal.
  Rng redraw(seed);
  Eigen::MatrixXd g(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) g(i, j) = redraw.Normal();
  Eigen::MatrixXd q = wd / gain;
  if (rows < cols) {
    g.transposeInPlace();
    q.transposeInPlace();
  }
  const Eigen::MatrixXd r = q.transpose() * g;
  for (Eigen::Index j = 0; j < r.cols(); ++j) {
    EXPECT_GT(r(j, j), 0.0) << "diag(R) sign, column " << j;
    for (Eigen::Index i = j + 1; i < r.rows(); ++i)
      EXPECT_NEAR(r(i, j), 0.0, 1e-4) << i << "," << j;
  }
}

TEST(Init, OrthogonalHasOrthonormalColumnsOrRowsTimesGain) {
  CheckOrthogonal(64, 64, std::sqrt(2.0), 1);  // square
  CheckOrthogonal(256, 14, 1.0, 2);            // tall
  CheckOrthogonal(3, 64, 0.01, 3);             // wide: orthonormal rows
  CheckOrthogonal(1, 1, 2.0, 4);
}

TEST(Init, OrthogonalNetworkUsesHiddenAndOutputGainsAndConstantBias) {
  Mlp net(Options(4, {32, 16}, 2));
  Rng rng(5);
  InitOrthogonal(net, std::sqrt(2.0), 0.01, 0.25f, rng);
  for (int l = 0; l < net.num_layers(); ++l) {
    const double gain = l + 1 < net.num_layers() ? std::sqrt(2.0) : 0.01;
    const Eigen::MatrixXd w = net.weight(l).cast<double>();
    const Eigen::MatrixXd gram = w.rows() >= w.cols() ? Eigen::MatrixXd(w.transpose() * w)
                                                      : Eigen::MatrixXd(w * w.transpose());
    EXPECT_LT((gram - gain * gain * Eigen::MatrixXd::Identity(gram.rows(), gram.cols())).norm(),
              1e-4 * gain * gain)
        << "layer " << l;
    EXPECT_TRUE((net.bias(l).array() == 0.25f).all());
  }
  Eigen::MatrixXf w(2, 2);
  EXPECT_THROW(InitOrthogonal(w, -1.0, rng), InvalidArgument);
  EXPECT_THROW(InitOrthogonal(net, 1.0, std::nan(""), 0.0f, rng), InvalidArgument);
}

}  // namespace
}  // namespace mnemo::nn
