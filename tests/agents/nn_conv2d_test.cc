// agents/nn/conv2d and the Mlp's conv input stage: the forward against a direct nested-loop
// cross-correlation written from nn.Conv2d's definition (conv2d.h), the backward against Ceres
// Jets and central differences of that loop, the column layout against what a MinAtar
// observation means, the Mlp with a conv stage (forward, backward, ranged passes, init, save /
// load, validation), and PPO's `minatar_conv` network option.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "agents/nn/conv2d.h"
#include "agents/nn/init.h"
#include "agents/nn/mlp.h"
#include "agents/ppo/ppo.h"
#include "core/errors.h"
#include "core/rng.h"
#include "envs/registry.h"
#include "tests/agents/allocation_counting.h"

namespace mnemo::nn {
namespace {

template <typename T>
using ConvMat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;

// y[f, i, j] = b[f] + Σ_{c,u,v} W[f, c, u, v] x[c, i + u, j + v] with plain loops and the
// documented indices: W[f, c, u, v] at w_flat[f + F·((c·k + u)·k + v)] (the F × C·k·k matrix,
// column-major), x[c, r, q] at row (r·W + q)·C + c, y[f, i, j] at row (i·OW + j)·F + f.
template <typename T>
ConvMat<T> ConvNestedLoop(const Conv2dShape& s,
                          const std::vector<T>& w_flat,
                          const std::vector<T>& b,
                          const ConvMat<T>& x) {
  const int C = s.channels, W = s.width, k = s.kernel, F = s.filters;
  const int OH = s.out_height(), OW = s.out_width();
  ConvMat<T> y(s.output_size(), x.cols());
  for (Eigen::Index n = 0; n < x.cols(); ++n)
    for (int f = 0; f < F; ++f)
      for (int i = 0; i < OH; ++i)
        for (int j = 0; j < OW; ++j) {
          T acc = b[f];
          for (int c = 0; c < C; ++c)
            for (int u = 0; u < k; ++u)
              for (int v = 0; v < k; ++v)
                acc +=
                    w_flat[f + F * ((c * k + u) * k + v)] * x(((i + u) * W + (j + v)) * C + c, n);
          y((i * OW + j) * F + f, n) = acc;
        }
  return y;
}

Conv2dShape ConvRandomShape(Rng& rng) {
  Conv2dShape s;
  s.channels = 1 + static_cast<int>(rng.Below(3));
  s.kernel = 1 + static_cast<int>(rng.Below(3));
  s.height = s.kernel + static_cast<int>(rng.Below(4));
  s.width = s.kernel + static_cast<int>(rng.Below(4));
  s.filters = 1 + static_cast<int>(rng.Below(3));
  return s;
}

struct ConvCase {
  Conv2dShape s;
  Eigen::MatrixXf w;   // F × C·k·k
  Eigen::VectorXf b;   // F
  Eigen::MatrixXf x;   // input_size × B
  Eigen::MatrixXf dy;  // output_size × B: L = Σ dy ⊙ y
};

ConvCase ConvRandomCase(Rng& rng) {
  ConvCase c;
  c.s = ConvRandomShape(rng);
  const Eigen::Index batch = 1 + static_cast<Eigen::Index>(rng.Below(3));
  auto fill = [&](auto& m) {
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.Normal());
  };
  c.w.resize(c.s.filters, c.s.patch_size());
  c.b.resize(c.s.filters);
  c.x.resize(c.s.input_size(), batch);
  c.dy.resize(c.s.output_size(), batch);
  fill(c.w);
  fill(c.b);
  fill(c.x);
  fill(c.dy);
  return c;
}

// [dL/dW; dL/db; dL/dx] from conv2d.cc.
std::vector<double> ConvAnalyticGradient(const ConvCase& c) {
  const Eigen::Index bp = c.x.cols() * c.s.positions();
  Eigen::MatrixXf patches(c.s.patch_size(), bp), dpatches(c.s.patch_size(), bp);
  Eigen::MatrixXf y(c.s.output_size(), c.x.cols()), dx(c.s.input_size(), c.x.cols());
  Eigen::MatrixXf dw(c.s.filters, c.s.patch_size());
  Eigen::VectorXf db(c.s.filters);
  const Eigen::VectorXf ones = Eigen::VectorXf::Ones(bp);
  GemmWorkspace ws;
  Conv2dForward(c.s, c.w, c.b, c.x, patches, y, ws);
  Conv2dParamGrad(c.s, c.dy, patches, ones, /*accumulate=*/false, dw, db, ws);
  Conv2dInputGrad(c.s, c.w, c.dy, dpatches, dx, ws);
  std::vector<double> g(dw.data(), dw.data() + dw.size());
  g.insert(g.end(), db.data(), db.data() + db.size());
  g.insert(g.end(), dx.data(), dx.data() + dx.size());
  return g;
}

std::vector<double> ConvVariables(const ConvCase& c) {
  std::vector<double> v(c.w.data(), c.w.data() + c.w.size());
  v.insert(v.end(), c.b.data(), c.b.data() + c.b.size());
  v.insert(v.end(), c.x.data(), c.x.data() + c.x.size());
  return v;
}

// L = Σ dy ⊙ conv(x) of the nested loop, with vars = [W; b; x].
template <typename T>
T ConvLoss(const ConvCase& c, const std::vector<T>& vars) {
  const std::size_t nw = static_cast<std::size_t>(c.w.size());
  const std::size_t nb = static_cast<std::size_t>(c.b.size());
  const std::vector<T> w(vars.begin(), vars.begin() + static_cast<std::ptrdiff_t>(nw));
  const std::vector<T> b(vars.begin() + static_cast<std::ptrdiff_t>(nw),
                         vars.begin() + static_cast<std::ptrdiff_t>(nw + nb));
  ConvMat<T> x(c.x.rows(), c.x.cols());
  for (Eigen::Index i = 0; i < x.size(); ++i)
    x.data()[i] = vars[nw + nb + static_cast<std::size_t>(i)];
  const ConvMat<T> y = ConvNestedLoop<T>(c.s, w, b, x);
  T loss(0);
  for (Eigen::Index i = 0; i < y.size(); ++i) loss += T(c.dy.data()[i]) * y.data()[i];
  return loss;
}

// Float analytic vs double oracle: sums of at most C·k·k·B·OH·OW ≈ a few hundred O(1) terms in
// float stay under ~1e-5 relative; 1e-4 (absolute + relative) still catches any wrong term (O(1)).
void ConvExpectNear(const std::vector<double>& analytic,
                    const std::vector<double>& oracle,
                    const std::string& what) {
  ASSERT_EQ(analytic.size(), oracle.size());
  for (std::size_t i = 0; i < analytic.size(); ++i)
    EXPECT_NEAR(analytic[i], oracle[i], 1e-4 * (1.0 + std::abs(oracle[i])))
        << what << ", variable " << i;
}

TEST(Conv2d, ForwardMatchesNestedLoopCrossCorrelation) {
  Rng rng(1301);
  for (int trial = 0; trial < 30; ++trial) {
    const ConvCase c = ConvRandomCase(rng);
    Eigen::MatrixXf patches(c.s.patch_size(), c.x.cols() * c.s.positions());
    Eigen::MatrixXf y(c.s.output_size(), c.x.cols());
    GemmWorkspace ws;
    Conv2dForward(c.s, c.w, c.b, c.x, patches, y, ws);
    const std::vector<double> w(c.w.data(), c.w.data() + c.w.size());
    const std::vector<double> b(c.b.data(), c.b.data() + c.b.size());
    const ConvMat<double> expected = ConvNestedLoop<double>(c.s, w, b, c.x.cast<double>());
    for (Eigen::Index i = 0; i < y.size(); ++i)
      EXPECT_NEAR(y.data()[i], expected.data()[i], 1e-5 * (1.0 + std::abs(expected.data()[i])))
          << "trial " << trial << ", entry " << i;
  }
}

TEST(Conv2d, BackwardMatchesCeresJets) {
  Rng rng(1302);
  constexpr int kChunk = 8;
  using Jet = ceres::Jet<double, kChunk>;
  for (int trial = 0; trial < 20; ++trial) {
    const ConvCase c = ConvRandomCase(rng);
    const std::vector<double> analytic = ConvAnalyticGradient(c);
    const std::vector<double> vars = ConvVariables(c);
    std::vector<double> jet_grad(vars.size());
    for (std::size_t start = 0; start < vars.size(); start += kChunk) {
      std::vector<Jet> jv(vars.size());
      for (std::size_t i = 0; i < vars.size(); ++i) {
        jv[i] = Jet(vars[i]);
        if (i >= start && i < start + kChunk) jv[i].v[static_cast<int>(i - start)] = 1.0;
      }
      const Jet loss = ConvLoss<Jet>(c, jv);
      for (std::size_t k = 0; k < kChunk && start + k < vars.size(); ++k)
        jet_grad[start + k] = loss.v[static_cast<int>(k)];
    }
    ConvExpectNear(analytic, jet_grad, "trial " + std::to_string(trial));
  }
}

TEST(Conv2d, BackwardMatchesCentralDifferences) {
  Rng rng(1303);
  const double h = 1e-6;  // L is linear in each variable: the difference is exact up to rounding
  for (int trial = 0; trial < 20; ++trial) {
    const ConvCase c = ConvRandomCase(rng);
    const std::vector<double> analytic = ConvAnalyticGradient(c);
    std::vector<double> vars = ConvVariables(c);
    std::vector<double> fd(vars.size());
    for (std::size_t i = 0; i < vars.size(); ++i) {
      const double v0 = vars[i];
      vars[i] = v0 + h;
      const double up = ConvLoss<double>(c, vars);
      vars[i] = v0 - h;
      const double down = ConvLoss<double>(c, vars);
      vars[i] = v0;
      fd[i] = (up - down) / (2.0 * h);
    }
    ConvExpectNear(analytic, fd, "trial " + std::to_string(trial));
  }
}

// The (row, col, channel) reading of a column is the one envs/minatar writes: on Breakout's first
// frame (breakout.h: paddle at row 9, column 4; bricks fill rows 1–3), a filter that takes the
// paddle channel at the kernel's centre tap sees it at output (8, 3) only, and one that takes the
// brick channel at tap (0, 0) sees rows 1–3 exactly.
TEST(Conv2d, ReadsAMinAtarObservationAsRowColumnChannel) {
  auto env = envs::Make("MinAtar/Breakout-v1");
  const Eigen::VectorXf obs = env->Reset(7).cast<float>();
  const Conv2dShape s{4, 10, 10, 2, 3};
  ASSERT_EQ(obs.size(), s.input_size());
  Eigen::MatrixXf w = Eigen::MatrixXf::Zero(s.filters, s.patch_size());
  const int k = s.kernel;
  w(0, (0 * k + 1) * k + 1) = 1.0f;  // W[0, paddle, 1, 1]
  w(1, (3 * k + 0) * k + 0) = 1.0f;  // W[1, brick, 0, 0]
  const Eigen::VectorXf b = Eigen::VectorXf::Zero(s.filters);
  Eigen::MatrixXf patches(s.patch_size(), s.positions()), y(s.output_size(), 1);
  GemmWorkspace ws;
  Conv2dForward(s, w, b, obs, patches, y, ws);
  for (int i = 0; i < s.out_height(); ++i)
    for (int j = 0; j < s.out_width(); ++j) {
      const int at = (i * s.out_width() + j) * s.filters;
      EXPECT_EQ(y(at + 0, 0), (i == 8 && j == 3) ? 1.0f : 0.0f) << "paddle at " << i << "," << j;
      EXPECT_EQ(y(at + 1, 0), (i >= 1 && i <= 3) ? 1.0f : 0.0f) << "brick at " << i << "," << j;
    }
}

TEST(Conv2d, ShapeValidationNamesFieldAndValue) {
  Conv2dShape s{4, 10, 10, 16, 3};
  EXPECT_NO_THROW(s.Validate());
  EXPECT_EQ(s.output_size(), 1024);  // the MinAtar torso: 16×8×8
  s.height = 2;
  try {
    s.Validate("net.conv");
    FAIL() << "height 2 < kernel 3 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("net.conv.height"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("got 2"), std::string::npos) << e.what();
  }
  s = {0, 10, 10, 16, 3};
  EXPECT_THROW(s.Validate(), InvalidArgument);
}

// --- the Mlp's conv stage ---

MlpOptions ConvMlpOptions(Rng& rng, Activation act) {
  MlpOptions o;
  o.conv = ConvRandomShape(rng);
  o.input_dim = o.conv->input_size();
  o.hidden = {1 + static_cast<int>(rng.Below(4))};
  o.output_dim = 1 + static_cast<int>(rng.Below(3));
  o.activation = act;
  return o;
}

// The conv Mlp's function from the nested loop and plain loops over the Linear layers (θ in the
// flat layout: conv W, conv b, then W_l column-major and b_l).
template <typename T>
ConvMat<T> ConvMlpForward(const Mlp& net, const std::vector<T>& theta, const ConvMat<T>& x) {
  using std::tanh;
  const Conv2dShape& s = *net.conv();
  const std::size_t nw = static_cast<std::size_t>(s.filters) * s.patch_size();
  const std::vector<T> w(theta.begin(), theta.begin() + static_cast<std::ptrdiff_t>(nw));
  const std::vector<T> b(theta.begin() + static_cast<std::ptrdiff_t>(nw),
                         theta.begin() + static_cast<std::ptrdiff_t>(nw + s.filters));
  ConvMat<T> h = ConvNestedLoop<T>(s, w, b, x);
  auto act = [&](T& v) {
    if (net.options().activation == Activation::kTanh) v = tanh(v);
    if (net.options().activation == Activation::kRelu) v = v > T(0) ? v : T(0);
  };
  for (Eigen::Index i = 0; i < h.size(); ++i) act(h.data()[i]);
  std::size_t offset = nw + s.filters;
  for (int l = 0; l < net.num_layers(); ++l) {
    const int in = net.layer_in(l), out = net.layer_out(l);
    const std::size_t w0 = offset, b0 = offset + static_cast<std::size_t>(in) * out;
    offset = b0 + out;
    ConvMat<T> z(out, h.cols());
    for (Eigen::Index n = 0; n < h.cols(); ++n)
      for (int i = 0; i < out; ++i) {
        T acc = theta[b0 + i];
        for (int j = 0; j < in; ++j)
          acc += theta[w0 + static_cast<std::size_t>(j) * out + i] * h(j, n);
        z(i, n) = acc;
        if (l + 1 < net.num_layers()) act(z(i, n));
      }
    h = z;
  }
  return h;
}

TEST(ConvMlp, ForwardMatchesConvThenLinearLayers) {
  Rng rng(1304);
  for (int trial = 0; trial < 20; ++trial) {
    Mlp net(ConvMlpOptions(rng, trial % 2 ? Activation::kRelu : Activation::kTanh));
    InitPyTorchDefault(net, rng);
    Eigen::MatrixXf x(net.input_dim(), 1 + static_cast<Eigen::Index>(rng.Below(4)));
    for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = static_cast<float>(rng.Normal());
    const Eigen::MatrixXf y = net.Forward(x);
    const std::vector<double> theta(net.params().data(), net.params().data() + net.num_params());
    const ConvMat<double> expected = ConvMlpForward<double>(net, theta, x.cast<double>());
    for (Eigen::Index i = 0; i < y.size(); ++i)
      EXPECT_NEAR(y.data()[i], expected.data()[i], 1e-5 * (1.0 + std::abs(expected.data()[i])))
          << "trial " << trial;
  }
}

// Tanh: smooth, so central differences need no kink avoidance.
TEST(ConvMlp, BackwardMatchesCentralDifferences) {
  Rng rng(1305);
  const double h = 1e-6;
  for (int trial = 0; trial < 15; ++trial) {
    Mlp net(ConvMlpOptions(rng, Activation::kTanh));
    InitPyTorchDefault(net, rng);
    net.params() *= 1.5f;
    const Eigen::Index batch = 1 + static_cast<Eigen::Index>(rng.Below(3));
    Eigen::MatrixXf x(net.input_dim(), batch), dy(net.output_dim(), batch);
    for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = static_cast<float>(rng.Normal());
    for (Eigen::Index i = 0; i < dy.size(); ++i) dy.data()[i] = static_cast<float>(rng.Normal());
    net.Forward(x);
    net.Backward(dy, ParamGrad::kOverwrite, /*want_input_grad=*/true);
    std::vector<double> analytic(net.grads().data(), net.grads().data() + net.num_params());
    analytic.insert(analytic.end(), net.input_grad().data(),
                    net.input_grad().data() + net.input_grad().size());
    std::vector<double> vars(net.params().data(), net.params().data() + net.num_params());
    vars.insert(vars.end(), x.data(), x.data() + x.size());
    const std::size_t np = static_cast<std::size_t>(net.num_params());
    auto loss = [&](const std::vector<double>& v) {
      const std::vector<double> theta(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(np));
      ConvMat<double> xv(x.rows(), x.cols());
      for (Eigen::Index i = 0; i < xv.size(); ++i)
        xv.data()[i] = v[np + static_cast<std::size_t>(i)];
      const ConvMat<double> y = ConvMlpForward<double>(net, theta, xv);
      double l = 0.0;
      for (Eigen::Index i = 0; i < y.size(); ++i) l += dy.data()[i] * y.data()[i];
      return l;
    };
    std::vector<double> fd(vars.size());
    for (std::size_t i = 0; i < vars.size(); ++i) {
      const double v0 = vars[i];
      vars[i] = v0 + h;
      const double up = loss(vars);
      vars[i] = v0 - h;
      const double down = loss(vars);
      vars[i] = v0;
      fd[i] = (up - down) / (2.0 * h);
    }
    ConvExpectNear(analytic, fd, "trial " + std::to_string(trial));
  }
}

// The MinAtar conv (4×10×10 → 1024; then 8 units, smaller than the torso's 128 to stay quick):
// ranged two-part passes give the whole passes' bits on every GEMM path (mlp.h; column split on
// a multiple of 16 as in nn_mlp_test.cc), and kAccumulate adds onto what is there.
TEST(ConvMlp, RangedPassesAndAccumulateAtMinAtarSize) {
  const GemmPath active = ActiveGemmPath();
  Rng rng(1306);
  MlpOptions o;
  o.conv = Conv2dShape{4, 10, 10, 16, 3};
  o.input_dim = 400;
  o.hidden = {8};
  o.output_dim = 3;
  Mlp whole(o);
  InitPyTorchDefault(whole, rng);
  Mlp split = whole;
  const Eigen::Index batch = 37, cut = 16;
  Eigen::MatrixXf x(400, batch), dy(3, batch);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = rng.Uniform01() < 0.2 ? 1.0f : 0.0f;
  for (Eigen::Index i = 0; i < dy.size(); ++i) dy.data()[i] = static_cast<float>(rng.Normal());
  auto same = [](const Eigen::Ref<const Eigen::MatrixXf>& a,
                 const Eigen::Ref<const Eigen::MatrixXf>& b) {
    return a.rows() == b.rows() && a.cols() == b.cols() &&
           std::memcmp(a.data(), b.data(), sizeof(float) * a.size()) == 0;
  };
  for (const GemmPath path : SupportedGemmPaths()) {
    SetGemmPath(path);
    const std::string label(GemmPathName(path));
    const Eigen::MatrixXf y = whole.Forward(x);
    whole.Backward(dy, ParamGrad::kOverwrite, true);
    GemmWorkspace other;
    split.PrepareBatch(batch);
    split.ForwardColumns(x, cut, batch, other);
    split.ForwardColumns(x, 0, cut, split.workspace());
    split.BackwardColumns(dy, 0, cut, true, split.workspace());
    split.BackwardColumns(dy, cut, batch, true, other);
    split.ParamGradPart(1, 2, ParamGrad::kOverwrite, other);
    split.ParamGradPart(0, 2, ParamGrad::kOverwrite, split.workspace());
    EXPECT_TRUE(same(split.output(), y)) << label;
    EXPECT_TRUE(same(split.grads(), whole.grads())) << label;
    EXPECT_TRUE(same(split.input_grad(), whole.input_grad())) << label;
    EXPECT_GT(whole.conv_weight_grad().norm(), 0.0f) << label;  // the conv is trained at all
    const Eigen::VectorXf once = whole.grads();
    whole.Backward(dy, ParamGrad::kAccumulate);
    EXPECT_TRUE(whole.grads().isApprox(2.0f * once, 1e-6f)) << label;
  }
  SetGemmPath(active);
}

// mlp.h's allocation contract holds with a conv stage: after one pass at a batch size, Forward
// and Backward (with dL/dx) at that size or smaller do not touch the heap.
TEST(ConvMlp, ForwardBackwardDoNotAllocateAfterTheFirst) {
  if (!mnemo::testing::kAllocationCountingAvailable)
    GTEST_SKIP() << "malloc cannot be counted under this build";
  Rng rng(1311);
  MlpOptions o;
  o.conv = Conv2dShape{4, 10, 10, 16, 3};
  o.input_dim = 400;
  o.hidden = {8};
  o.output_dim = 3;
  Mlp net(o);
  InitPyTorchDefault(net, rng);
  Eigen::MatrixXf x = Eigen::MatrixXf::Ones(400, 32), dy = Eigen::MatrixXf::Ones(3, 32);
  net.Forward(x);
  net.Backward(dy, ParamGrad::kOverwrite, true);
  const long n = mnemo::testing::CountAllocations([&] {
    for (int rep = 0; rep < 2; ++rep) {
      net.Forward(x);
      net.Backward(dy, ParamGrad::kAccumulate, true);
      net.Forward(x.leftCols(5));
      net.Backward(dy.leftCols(5), ParamGrad::kOverwrite, false);
    }
  });
  EXPECT_EQ(n, 0);
}

TEST(ConvMlp, OrthogonalInitGivesOrthonormalConvRows) {
  Rng rng(1307);
  MlpOptions o;
  o.conv = Conv2dShape{4, 10, 10, 16, 3};  // W_c: 16 × 36, wide: W Wᵀ = gain² I
  o.input_dim = 400;
  o.hidden = {4};
  o.output_dim = 3;
  Mlp net(o);
  net.params().setConstant(7.0f);
  InitOrthogonal(net, 2.0, 0.01, 0.0f, rng);
  const Eigen::MatrixXf wwt = net.conv_weight() * net.conv_weight().transpose();
  EXPECT_TRUE(wwt.isApprox(4.0f * Eigen::MatrixXf::Identity(16, 16), 1e-5f)) << wwt;
  EXPECT_TRUE((net.conv_bias().array() == 0.0f).all());
}

TEST(ConvMlp, SaveLoadRoundTripAndArchitectureChecks) {
  Rng rng(1308);
  MlpOptions o;
  o.conv = Conv2dShape{2, 5, 5, 3, 3};
  o.input_dim = 50;
  o.hidden = {4};
  o.output_dim = 2;
  Mlp a(o), b(o);
  InitPyTorchDefault(a, rng);
  std::stringstream buf;
  a.Save(buf);
  b.Load(buf);
  EXPECT_TRUE((a.params().array() == b.params().array()).all());
  // Another kernel: same input, other architecture.
  MlpOptions other = o;
  other.conv->kernel = 2;
  Mlp c(other);
  std::stringstream buf2;
  a.Save(buf2);
  try {
    c.Load(buf2);
    FAIL() << "a 3x3 conv loaded into a 2x2 one";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("mlp.conv.kernel"), std::string::npos) << e.what();
  }
  EXPECT_THROW(c.RequireSameArchitecture(a, "net"), InvalidArgument);
  // A plain MLP of the same widths refuses the conv record.
  MlpOptions plain = o;
  plain.conv.reset();
  Mlp d(plain);
  std::stringstream buf3;
  a.Save(buf3);
  EXPECT_THROW(d.Load(buf3), InvalidArgument);
  // input_dim must be the conv's C·H·W.
  MlpOptions bad = o;
  bad.input_dim = 49;
  try {
    Mlp e(bad);
    FAIL() << "input_dim 49 accepted for a 2×5×5 conv";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("mlp.input_dim"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("got 49"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mnemo::nn

namespace mnemo::agents {
namespace {

TEST(PpoMinAtarConv, BuildsTheTorsoForBothNetworks) {
  Rng rng(1309);
  PPOOptions o = PPOOptions::GymnaxMinAtar();
  EXPECT_EQ(o.network, PpoNetwork::kMinAtarConv);
  EXPECT_EQ(o.actor_hidden, std::vector<int>{128});
  // Narrower hidden layers and a small rollout than the preset's, to keep the test quick.
  o.actor_hidden = {8};
  o.critic_hidden = {6};
  o.num_envs = 2;
  o.num_steps = 8;
  o.num_minibatches = 2;
  PPO ppo(400, 3, PolicyKind::kCategorical, o, rng);
  for (const nn::Mlp* net : {&ppo.actor(), &ppo.critic()}) {
    ASSERT_NE(net->conv(), nullptr);
    EXPECT_EQ(*net->conv(), (nn::Conv2dShape{4, 10, 10, 16, 3}));
    EXPECT_EQ(net->layer_in(0), 1024);
  }
  EXPECT_EQ(ppo.actor().layer_out(0), 8);
  EXPECT_EQ(ppo.critic().layer_out(0), 6);
  EXPECT_EQ(ppo.actor().output_dim(), 3);
  EXPECT_EQ(ppo.critic().output_dim(), 1);
}

TEST(PpoMinAtarConv, RefusesAnObservationThatIsNotAGrid) {
  Rng rng(1310);
  PPOOptions o = PPOOptions::GymnaxMinAtar();
  try {
    PPO ppo(17, 2, PolicyKind::kCategorical, o, rng);
    FAIL() << "minatar_conv accepted obs_dim 17";
  } catch (const InvalidArgument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("ppo.network"), std::string::npos) << m;
    EXPECT_NE(m.find("minatar_conv"), std::string::npos) << m;
    EXPECT_NE(m.find("17"), std::string::npos) << m;
  }
  EXPECT_EQ(ParsePpoNetwork("minatar_conv", "ppo.network"), PpoNetwork::kMinAtarConv);
  EXPECT_THROW(ParsePpoNetwork("cnn", "ppo.network"), InvalidArgument);
}

}  // namespace
}  // namespace mnemo::agents
