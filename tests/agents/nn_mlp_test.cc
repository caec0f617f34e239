// agents/nn/mlp: the hand-written backward pass against two oracles on random shapes — Ceres Jets
// (forward-mode autodiff of an independent, loop-based forward templated on the scalar) and
// central differences of that forward in double — plus the forward itself, the ParamGrad modes,
// the head's bounds and the options' validation.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "agents/nn/elementwise.h"
#include "agents/nn/init.h"
#include "agents/nn/mlp.h"
#include "core/errors.h"
#include "core/rng.h"
#include "tests/support/testing.h"

namespace mnemo::nn {
namespace {

using ::mnemo::testing::ExpectThrowsNaming;

template <typename T>
using Mat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;

double ScalarPart(double v) {
  return v;
}
template <int N>
double ScalarPart(const ceres::Jet<double, N>& v) {
  return v.a;
}

// The network's function y = f(θ, x), written with plain loops from the equations in layers.h and
// nothing of mlp.cc: θ in the flat layout (W_l column-major, then b_l). `min_abs_z` receives the
// smallest |pre-activation| of the ReLU layers (for kink avoidance).
template <typename T>
Mat<T> GenericForward(const Mlp& net,
                      const std::vector<T>& theta,
                      const Mat<T>& x,
                      double* min_abs_z = nullptr) {
  using std::tanh;
  const MlpOptions& o = net.options();
  Mat<T> h = x;
  std::size_t offset = 0;
  if (min_abs_z) *min_abs_z = 1e300;
  for (int l = 0; l < net.num_layers(); ++l) {
    const int in = net.layer_in(l);
    const int out = net.layer_out(l);
    const std::size_t w0 = offset;
    const std::size_t b0 = offset + static_cast<std::size_t>(in) * out;
    offset = b0 + out;
    Mat<T> z(out, h.cols());
    for (Eigen::Index s = 0; s < h.cols(); ++s)
      for (int i = 0; i < out; ++i) {
        T acc = theta[b0 + i];  // z_i = b_i + Σ_j W_ij h_j
        for (int j = 0; j < in; ++j)
          acc += theta[w0 + static_cast<std::size_t>(j) * out + i] * h(j, s);
        z(i, s) = acc;
      }
    const bool last = l + 1 == net.num_layers();
    for (Eigen::Index s = 0; s < z.cols(); ++s)
      for (int i = 0; i < out; ++i) {
        T& v = z(i, s);
        if (!last) {
          if (o.activation == Activation::kRelu) {
            if (min_abs_z) *min_abs_z = std::min(*min_abs_z, std::abs(ScalarPart(v)));
            v = v > T(0) ? v : T(0);
          } else if (o.activation == Activation::kLeakyRelu) {
            if (min_abs_z) *min_abs_z = std::min(*min_abs_z, std::abs(ScalarPart(v)));
            v = v > T(0) ? v : T(0.01) * v;  // torch's default negative slope
          } else if (o.activation == Activation::kTanh) {
            v = tanh(v);
          }
        } else if (o.head == OutputHead::kTanh) {
          v = tanh(v);
        } else if (o.head == OutputHead::kScaledTanh) {
          // a = low + (tanh z + 1)/2 (high − low): the head's other form, on purpose
          const double lo = o.action_low[i];
          const double hi = o.action_high[i];
          v = T(lo) + (tanh(v) + T(1)) * T(0.5 * (hi - lo));
        }
      }
    h = z;
  }
  return h;
}

// A random architecture with small random sizes, initialised with the PyTorch default.
MlpOptions RandomOptions(Rng& rng) {
  MlpOptions o;
  o.input_dim = 1 + static_cast<int>(rng.Below(5));
  o.output_dim = 1 + static_cast<int>(rng.Below(3));
  o.hidden.resize(rng.Below(4));  // 0 to 3 hidden layers
  for (int& w : o.hidden) w = 1 + static_cast<int>(rng.Below(6));
  const Activation acts[] = {Activation::kRelu, Activation::kTanh, Activation::kIdentity,
                             Activation::kLeakyRelu};
  o.activation = acts[rng.Below(4)];
  const OutputHead heads[] = {OutputHead::kIdentity, OutputHead::kTanh, OutputHead::kScaledTanh};
  o.head = heads[rng.Below(3)];
  if (o.head == OutputHead::kScaledTanh)
    for (int i = 0; i < o.output_dim; ++i) {
      const double lo = rng.Uniform(-3.0, 1.0);
      o.action_low.push_back(static_cast<float>(lo));
      o.action_high.push_back(static_cast<float>(lo + rng.Uniform(0.1, 4.0)));
    }
  return o;
}

struct Case {
  MlpOptions options;
  Eigen::MatrixXf x;   // input_dim × B
  Eigen::MatrixXf dy;  // output_dim × B: L = Σ dy ⊙ y, so dL/dy = dy
};

// A random case whose ReLU pre-activations stay at least 1e-3 away from the kink.
Case RandomCase(Mlp& net, Rng& rng) {
  InitPyTorchDefault(net, rng);
  // Larger weights than the default make the deeper layers matter: scale θ up a little.
  net.params() *= 1.5f;
  const Eigen::Index batch = 1 + static_cast<Eigen::Index>(rng.Below(5));
  std::vector<double> theta(net.params().data(), net.params().data() + net.num_params());
  for (int attempt = 0;; ++attempt) {
    Mat<double> x(net.input_dim(), batch);
    for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = static_cast<float>(rng.Normal());
    double min_abs_z = 0.0;
    GenericForward<double>(net, theta, x, &min_abs_z);
    if (min_abs_z > 1e-3 || attempt == 50) {
      MNEMO_CHECK(attempt < 50) << "could not keep clear of the ReLU kink";
      Case c{net.options(), x.cast<float>(), Eigen::MatrixXf(net.output_dim(), batch)};
      for (Eigen::Index i = 0; i < c.dy.size(); ++i)
        c.dy.data()[i] = static_cast<float>(rng.Normal());
      return c;
    }
  }
}

// The analytic gradient [dL/dθ; dL/dx] of L = Σ dy ⊙ y from Mlp::Backward.
std::vector<double> AnalyticGradient(Mlp& net, const Case& c) {
  net.Forward(c.x);
  net.Backward(c.dy, ParamGrad::kOverwrite, /*want_input_grad=*/true);
  std::vector<double> g(net.grads().data(), net.grads().data() + net.num_params());
  const auto dx = net.input_grad();
  g.insert(g.end(), dx.data(), dx.data() + dx.size());
  return g;
}

// L(θ, x) in scalar type T from the generic forward; `vars` = [θ; x] (x column-major).
template <typename T>
T Loss(const Mlp& net, const Case& c, const std::vector<T>& vars) {
  const std::size_t p = static_cast<std::size_t>(net.num_params());
  std::vector<T> theta(vars.begin(), vars.begin() + static_cast<std::ptrdiff_t>(p));
  Mat<T> x(c.x.rows(), c.x.cols());
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = vars[p + static_cast<std::size_t>(i)];
  const Mat<T> y = GenericForward<T>(net, theta, x);
  T loss(0);
  for (Eigen::Index i = 0; i < y.size(); ++i) loss += T(c.dy.data()[i]) * y.data()[i];
  return loss;
}

std::vector<double> Variables(const Mlp& net, const Case& c) {
  std::vector<double> v(net.params().data(), net.params().data() + net.num_params());
  v.insert(v.end(), c.x.data(), c.x.data() + c.x.size());
  return v;
}

// Float backward vs a double oracle: float rounding over a few dozen terms of size ~1 stays well
// under 1e-5; 1e-4 (absolute + relative) leaves margin and still catches any wrong term.
void ExpectGradientsNear(const std::vector<double>& analytic,
                         const std::vector<double>& oracle,
                         const std::string& what) {
  ASSERT_EQ(analytic.size(), oracle.size());
  for (std::size_t i = 0; i < analytic.size(); ++i)
    EXPECT_NEAR(analytic[i], oracle[i], 1e-4 * (1.0 + std::abs(oracle[i])))
        << what << ", variable " << i;
}

TEST(Mlp, BackwardMatchesCeresJetsOnRandomShapes) {
  Rng rng(20240610);
  constexpr int kChunk = 8;
  using Jet = ceres::Jet<double, kChunk>;
  for (int trial = 0; trial < 40; ++trial) {
    Mlp net(RandomOptions(rng));
    const Case c = RandomCase(net, rng);
    const std::vector<double> analytic = AnalyticGradient(net, c);
    const std::vector<double> vars = Variables(net, c);
    // Forward mode, kChunk unit directions at a time: L.v[k] = ∂L/∂vars[start + k].
    std::vector<double> jet_grad(vars.size());
    for (std::size_t start = 0; start < vars.size(); start += kChunk) {
      std::vector<Jet> jv(vars.size());
      for (std::size_t i = 0; i < vars.size(); ++i) {
        jv[i] = Jet(vars[i]);
        if (i >= start && i < start + kChunk) jv[i].v[static_cast<int>(i - start)] = 1.0;
      }
      const Jet loss = Loss<Jet>(net, c, jv);
      for (std::size_t k = 0; k < kChunk && start + k < vars.size(); ++k)
        jet_grad[start + k] = loss.v[static_cast<int>(k)];
    }
    ExpectGradientsNear(analytic, jet_grad, "trial " + std::to_string(trial));
  }
}

TEST(Mlp, BackwardMatchesCentralDifferencesInDouble) {
  Rng rng(77);
  const double h = 1e-6;  // ReLU pre-activations are >= 1e-3 from the kink, far beyond h·|∂z|
  for (int trial = 0; trial < 40; ++trial) {
    Mlp net(RandomOptions(rng));
    const Case c = RandomCase(net, rng);
    const std::vector<double> analytic = AnalyticGradient(net, c);
    std::vector<double> vars = Variables(net, c);
    std::vector<double> fd(vars.size());
    for (std::size_t i = 0; i < vars.size(); ++i) {
      const double v0 = vars[i];
      vars[i] = v0 + h;
      const double up = Loss<double>(net, c, vars);
      vars[i] = v0 - h;
      const double down = Loss<double>(net, c, vars);
      vars[i] = v0;
      fd[i] = (up - down) / (2.0 * h);  // (L(v+h) − L(v−h)) / 2h, error O(h²) + O(ε/h)
    }
    ExpectGradientsNear(analytic, fd, "trial " + std::to_string(trial));
  }
}

TEST(Mlp, ForwardMatchesGenericForward) {
  Rng rng(5);
  for (int trial = 0; trial < 40; ++trial) {
    Mlp net(RandomOptions(rng));
    const Case c = RandomCase(net, rng);
    const Eigen::MatrixXf y = net.Forward(c.x);
    const std::vector<double> theta(net.params().data(), net.params().data() + net.num_params());
    const Mat<double> expected = GenericForward<double>(net, theta, c.x.cast<double>());
    ASSERT_EQ(y.rows(), expected.rows());
    ASSERT_EQ(y.cols(), expected.cols());
    for (Eigen::Index i = 0; i < y.size(); ++i)
      EXPECT_NEAR(y.data()[i], expected.data()[i], 1e-5 * (1.0 + std::abs(expected.data()[i])));
  }
}

// The 256-wide shapes go through the blocked GEMM path (several kc/mc panels): check them too.
TEST(Mlp, WideNetworkBackwardMatchesCentralDifferencesOnSampledCoordinates) {
  Rng rng(9);
  MlpOptions o;
  o.input_dim = 14;
  o.hidden = {256, 256};
  o.output_dim = 1;
  o.activation = Activation::kTanh;  // smooth: no kink to step over
  Mlp net(o);
  InitPyTorchDefault(net, rng);
  Case c{o, Eigen::MatrixXf(14, 37), Eigen::MatrixXf(1, 37)};
  for (Eigen::Index i = 0; i < c.x.size(); ++i) c.x.data()[i] = static_cast<float>(rng.Normal());
  for (Eigen::Index i = 0; i < c.dy.size(); ++i) c.dy.data()[i] = static_cast<float>(rng.Normal());
  const std::vector<double> analytic = AnalyticGradient(net, c);
  std::vector<double> vars = Variables(net, c);
  const double h = 1e-5;
  for (int s = 0; s < 60; ++s) {
    const std::size_t i = rng.Below(vars.size());
    const double v0 = vars[i];
    vars[i] = v0 + h;
    const double up = Loss<double>(net, c, vars);
    vars[i] = v0 - h;
    const double down = Loss<double>(net, c, vars);
    vars[i] = v0;
    const double fd = (up - down) / (2.0 * h);
    EXPECT_NEAR(analytic[i], fd, 1e-4 * (1.0 + std::abs(fd))) << "variable " << i;
  }
}

TEST(Mlp, AccumulateAddsAndSkipLeavesParameterGradientsUntouched) {
  Rng rng(11);
  Mlp net(RandomOptions(rng));
  const Case c = RandomCase(net, rng);
  net.Forward(c.x);
  net.Backward(c.dy, ParamGrad::kOverwrite, true);
  const Eigen::VectorXf once = net.grads();
  const Eigen::MatrixXf dx_once = net.input_grad();
  net.Backward(c.dy, ParamGrad::kAccumulate, false);
  EXPECT_TRUE(net.grads().isApprox(2.0f * once, 1e-6f));  // g + g
  net.grads().setConstant(7.0f);
  net.Backward(c.dy, ParamGrad::kSkip, true);
  EXPECT_TRUE((net.grads().array() == 7.0f).all());        // untouched
  EXPECT_TRUE(net.input_grad().isApprox(dx_once, 1e-6f));  // dL/dx still computed
}

TEST(Mlp, BatchColumnsAreIndependentSamples) {
  Rng rng(12);
  MlpOptions o = RandomOptions(rng);
  Mlp net(o);
  InitPyTorchDefault(net, rng);
  Eigen::MatrixXf x(o.input_dim, 9);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = static_cast<float>(rng.Normal());
  const Eigen::MatrixXf y = net.Forward(x);
  for (Eigen::Index s = 0; s < x.cols(); ++s) {
    const Eigen::MatrixXf ys = net.Forward(x.col(s));  // a batch of one, after a batch of nine
    EXPECT_TRUE(ys.col(0).isApprox(y.col(s), 1e-5f)) << "sample " << s;
  }
}

// The two-thread passes (Mlp::ForwardColumns / BackwardColumns / ParamGradPart, used by
// TD3Options::threads = 2) give the bits of Forward and Backward, on every GEMM path, for every
// activation and head, with off-centre column splits and layers wide enough for a row split.
bool SameBits(const Eigen::Ref<const Eigen::MatrixXf>& a,
              const Eigen::Ref<const Eigen::MatrixXf>& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index j = 0; j < a.cols(); ++j)
    for (Eigen::Index i = 0; i < a.rows(); ++i)
      if (std::memcmp(a.col(j).data() + i, b.col(j).data() + i, sizeof(float)) != 0) return false;
  return true;
}

TEST(Mlp, SplitPassesGiveTheBitsOfForwardAndBackward) {
  const GemmPath active = ActiveGemmPath();
  Rng rng(14);
  for (const GemmPath path : SupportedGemmPaths()) {
    SetGemmPath(path);
    for (int trial = 0; trial < 8; ++trial) {
      MlpOptions o = RandomOptions(rng);
      o.hidden = {64 + static_cast<int>(rng.Below(100)), 16 + static_cast<int>(rng.Below(100))};
      Mlp whole(o);
      InitPyTorchDefault(whole, rng);
      Mlp split = whole;
      const Eigen::Index b = 33 + static_cast<Eigen::Index>(rng.Below(200));
      const Eigen::Index c = 16 * (1 + static_cast<Eigen::Index>(rng.Below(b / 16)));  // < b
      Eigen::MatrixXf x(o.input_dim, b), dy(o.output_dim, b);
      for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = static_cast<float>(rng.Normal());
      for (Eigen::Index i = 0; i < dy.size(); ++i) dy.data()[i] = static_cast<float>(rng.Normal());
      const std::string label = std::string(GemmPathName(path)) + ", trial " +
                                std::to_string(trial) + ", batch " + std::to_string(b) +
                                ", split " + std::to_string(c);
      for (ParamGrad mode : {ParamGrad::kOverwrite, ParamGrad::kAccumulate}) {
        whole.grads().setConstant(0.25f);
        split.grads().setConstant(0.25f);
        const Eigen::MatrixXf y = whole.Forward(x);
        whole.Backward(dy, mode, /*want_input_grad=*/true);
        GemmWorkspace other;
        split.PrepareBatch(b);
        split.ForwardColumns(x, c, b, other);  // the second range first: order does not matter
        split.ForwardColumns(x, 0, c, split.workspace());
        split.BackwardColumns(dy, 0, c, true, split.workspace());
        split.BackwardColumns(dy, c, b, true, other);
        split.ParamGradPart(1, 2, mode, other);
        split.ParamGradPart(0, 2, mode, split.workspace());
        EXPECT_TRUE(SameBits(split.output(), y)) << label;
        EXPECT_TRUE(SameBits(split.grads(), whole.grads())) << label;
        EXPECT_TRUE(SameBits(split.input_grad(), whole.input_grad())) << label;
      }
    }
  }
  SetGemmPath(active);
}

TEST(Mlp, PartRowsCoverEachLayerOnceAndKeepNarrowLayersWhole) {
  for (Eigen::Index rows : {1, 3, 63, 64, 80, 256, 300, 401})
    for (int parts : {1, 2, 3}) {
      Eigen::Index next = 0;
      for (int p = 0; p < parts; ++p) {
        const auto [r0, r1] = Mlp::PartRows(rows, p, parts);
        EXPECT_EQ(r0, next) << rows << " rows, part " << p << " of " << parts;
        EXPECT_LE(r0, r1);
        if (rows < Mlp::kMinSplitRows && p > 0) {
          EXPECT_EQ(r0, r1);  // a narrow layer goes whole to part 0
        }
        if (rows >= Mlp::kMinSplitRows && parts > 1) {
          EXPECT_LT(r0, r1);
        }
        if (rows >= Mlp::kMinSplitRows && p + 1 < parts) {
          EXPECT_EQ(r1 % 16, 0);
        }
        next = r1;
      }
      EXPECT_EQ(next, rows);
    }
}

// elementwise::Tanh (the hidden tanh activation) against the double tanh: within 4 ulp on a
// dense grid of [−12, 12] and at the edges of its two branches; odd; bounded by 1; ±∞ → ±1,
// ±0 → ±0, NaN → NaN.
TEST(Activations, TanhIsWithinFourUlpOfTheExactValue) {
  std::vector<float> x;
  for (int i = -1200000; i <= 1200000; ++i) x.push_back(static_cast<float>(i) * 1e-5f);
  for (float edge : {0.55f, 10.0f, 1e-30f, 1e-5f, 9.01f})
    for (int k = -3; k <= 3; ++k) {
      x.push_back(std::nextafter(edge, k < 0 ? 0.0f : 100.0f));
      x.push_back(-std::nextafter(edge, k < 0 ? 0.0f : 100.0f));
    }
  std::vector<float> t = x;
  elementwise::Tanh(t.data(), t.size());
  double worst_ulp = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double exact = std::tanh(static_cast<double>(x[i]));
    const float rounded = static_cast<float>(exact);
    const double ulp = std::nextafter(std::fabs(rounded), 2.0f) - std::fabs(rounded);
    const double err = std::fabs(static_cast<double>(t[i]) - exact) / ulp;
    worst_ulp = std::max(worst_ulp, err);
    ASSERT_LE(err, 4.0) << "x = " << x[i] << ": " << t[i] << " vs " << exact;
    ASSERT_LE(std::fabs(t[i]), 1.0f);
  }
  std::printf("elementwise::Tanh: worst error %.2f ulp over %zu points\n", worst_ulp, x.size());
  float odd[2] = {0.8f, -0.8f};
  elementwise::Tanh(odd, 2);
  EXPECT_EQ(odd[0], -odd[1]);
  float special[5] = {INFINITY, -INFINITY, 0.0f, -0.0f, NAN};
  elementwise::Tanh(special, 5);
  EXPECT_EQ(special[0], 1.0f);
  EXPECT_EQ(special[1], -1.0f);
  EXPECT_EQ(special[2], 0.0f);
  EXPECT_TRUE(std::signbit(special[3]) && special[3] == 0.0f);
  EXPECT_TRUE(std::isnan(special[4]));
}

TEST(Mlp, ScaledTanhHeadStaysWithinTheActionBounds) {
  MlpOptions o;
  o.input_dim = 2;
  o.hidden = {3};
  o.output_dim = 2;
  o.head = OutputHead::kScaledTanh;
  o.action_low = {-2.0f, 0.1f};
  o.action_high = {2.0f, 0.7f};
  Mlp net(o);
  Rng rng(3);
  InitPyTorchDefault(net, rng);
  net.params() *= 50.0f;  // saturate tanh
  Eigen::MatrixXf x(2, 200);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = static_cast<float>(10.0 * rng.Normal());
  const Eigen::MatrixXf a = net.Forward(x);
  for (Eigen::Index s = 0; s < a.cols(); ++s)
    for (int i = 0; i < 2; ++i) {
      EXPECT_GE(a(i, s), o.action_low[i]);
      EXPECT_LE(a(i, s), o.action_high[i]);
    }
  // Zero weights: tanh 0 = 0, so a = the centre (high + low)/2.
  net.params().setZero();
  const Eigen::MatrixXf centre = net.Forward(x.leftCols(1));
  EXPECT_FLOAT_EQ(centre(0, 0), 0.0f);
  EXPECT_FLOAT_EQ(centre(1, 0), 0.4f);
}

TEST(Mlp, CopyParamsAndArchitectureChecks) {
  MlpOptions o;
  o.input_dim = 3;
  o.hidden = {4, 5};
  o.output_dim = 1;
  Mlp a(o), b(o);
  Rng rng(1);
  InitPyTorchDefault(a, rng);
  b.CopyParamsFrom(a);
  EXPECT_TRUE((b.params().array() == a.params().array()).all());
  MlpOptions other = o;
  other.hidden = {4, 6};
  Mlp c(other);
  EXPECT_THROW(c.CopyParamsFrom(a), InvalidArgument);
  // Parameter count: Σ out·in + out.
  EXPECT_EQ(a.num_params(), 4 * 3 + 4 + 5 * 4 + 5 + 1 * 5 + 1);
}

TEST(Mlp, BadOptionsThrowNamingTheField) {
  MlpOptions o;
  o.input_dim = 3;
  o.output_dim = 1;
  EXPECT_NO_THROW(o.Validate());
  MlpOptions bad = o;
  bad.input_dim = 0;
  ExpectThrowsNaming([&] { Mlp net(bad); }, "mlp.input_dim", "got 0");
  bad = o;
  bad.output_dim = -2;
  ExpectThrowsNaming([&] { bad.Validate("critic"); }, "critic.output_dim", "got -2");
  bad = o;
  bad.hidden = {256, 0};
  ExpectThrowsNaming([&] { bad.Validate(); }, "mlp.hidden[1]", "got 0");
  bad = o;
  bad.head = OutputHead::kScaledTanh;
  ExpectThrowsNaming([&] { bad.Validate(); }, "mlp.action_low", "size 0");
  bad.action_low = {1.0f};
  bad.action_high = {1.0f};
  ExpectThrowsNaming([&] { bad.Validate(); }, "mlp.action_high[0]", "got 1");
  bad.action_high = {std::nanf("")};
  ExpectThrowsNaming([&] { bad.Validate(); }, "mlp.action_high[0]", "nan");
  bad = o;
  bad.action_low = {0.0f};
  ExpectThrowsNaming([&] { bad.Validate(); }, "mlp.action_low", "identity");
  ExpectThrowsNaming([] { ParseActivation("gelu", "critic.activation"); }, "critic.activation",
                     "gelu");
  EXPECT_EQ(ParseActivation("tanh", "a"), Activation::kTanh);
  EXPECT_EQ(ParseActivation("leaky_relu", "a"), Activation::kLeakyRelu);
  EXPECT_EQ(ParseOutputHead("scaled_tanh", "h"), OutputHead::kScaledTanh);
}

// torch.nn.LeakyReLU(): h = z for z > 0 and 0.01 z otherwise; the gradient is 1 or 0.01.
TEST(Activations, LeakyReluIsTorchsWithSlopeOneHundredth) {
  Eigen::MatrixXf h(2, 3);
  h << -2.0f, 0.0f, 3.0f, -0.5f, 1e-3f, -1e-3f;
  const Eigen::MatrixXf z = h;
  ActivateInPlace(Activation::kLeakyRelu, h);
  for (Eigen::Index i = 0; i < z.size(); ++i)
    EXPECT_EQ(h(i), z(i) > 0.0f ? z(i) : 0.01f * z(i)) << "entry " << i;
  Eigen::MatrixXf g = Eigen::MatrixXf::Constant(2, 3, 2.0f);
  ActivationBackwardInPlace(Activation::kLeakyRelu, h, g);
  for (Eigen::Index i = 0; i < z.size(); ++i)
    EXPECT_EQ(g(i), z(i) > 0.0f ? 2.0f : 0.02f) << "entry " << i;
}

}  // namespace
}  // namespace mnemo::nn
