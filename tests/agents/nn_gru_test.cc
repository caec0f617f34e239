// agents/nn/gru: the forward pass against a plain double-precision loop of torch.nn.GRU's
// equations (gru.h), BPTT against Ceres Jets and central differences of that loop (with masks that
// reset mid-sequence and a non-zero dL/dh_T), the reset property of the mask, a closed form for
// a GRU without hidden weights, torch's parameter count, the initialisation, the ParamGrad
// modes and the no-allocation property of repeated calls.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "agents/nn/gru.h"
#include "core/errors.h"
#include "core/rng.h"
#include "tests/agents/allocation_counting.h"
#include "tests/support/testing.h"

namespace mnemo::nn {
namespace {

using ::mnemo::testing::ExpectThrowsNaming;

template <typename T>
using GruMat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;

// One random problem: a GRU with random θ (so that the biases and the reset of b_hn matter), a
// sequence batch, masks, and the loss L = Σ dy ⊙ outputs + Σ dh_final ⊙ h_{T−1}.
struct GruCase {
  int input_dim = 0, hidden_dim = 0, steps = 0, batch = 0;
  Eigen::VectorXf theta;     // the Gru's flat layout
  Eigen::MatrixXf x;         // in × T·B
  Eigen::MatrixXf h0;        // H × B
  Eigen::MatrixXf masks;     // T × B
  Eigen::MatrixXf dy;        // H × T·B
  Eigen::MatrixXf dh_final;  // H × B (or 0 columns)
};

float GruRandomFloat(Rng& rng, double scale) {
  return static_cast<float>(scale * rng.Normal());
}

GruCase GruRandomCase(int in, int hidden, int steps, int batch, Rng& rng) {
  GruCase c;
  c.input_dim = in;
  c.hidden_dim = hidden;
  c.steps = steps;
  c.batch = batch;
  Gru shape({in, hidden});
  c.theta.resize(shape.num_params());
  for (Eigen::Index i = 0; i < c.theta.size(); ++i) c.theta(i) = GruRandomFloat(rng, 0.6);
  c.x.resize(in, Eigen::Index{steps} * batch);
  for (Eigen::Index i = 0; i < c.x.size(); ++i) c.x.data()[i] = GruRandomFloat(rng, 1.0);
  c.h0.resize(hidden, batch);
  for (Eigen::Index i = 0; i < c.h0.size(); ++i) c.h0.data()[i] = GruRandomFloat(rng, 0.7);
  // Masks: mostly 1, with resets (0) at random steps including t = 0 and mid-sequence.
  c.masks = Eigen::MatrixXf::Ones(steps, batch);
  for (int t = 0; t < steps; ++t)
    for (int b = 0; b < batch; ++b)
      if (rng.Uniform01() < 0.25) c.masks(t, b) = 0.0f;
  c.dy.resize(hidden, Eigen::Index{steps} * batch);
  for (Eigen::Index i = 0; i < c.dy.size(); ++i) c.dy.data()[i] = GruRandomFloat(rng, 1.0);
  c.dh_final.resize(hidden, batch);
  for (Eigen::Index i = 0; i < c.dh_final.size(); ++i)
    c.dh_final.data()[i] = GruRandomFloat(rng, 1.0);
  return c;
}

// The equations of gru.h as plain loops on the scalar T, written from torch's documentation and
// nothing of gru.cc: θ in the flat layout (weight_ih 3H × in column-major, weight_hh 3H × H
// column-major, bias_ih, bias_hh), gate rows r | z | n. Returns the outputs H × T·B.
template <typename T>
GruMat<T> GruLoopForward(int in,
                         int hidden,
                         const std::vector<T>& theta,
                         const GruMat<T>& x,
                         const GruMat<T>& h0,
                         const Eigen::MatrixXf& masks) {
  using std::exp;
  using std::tanh;
  const int h3 = 3 * hidden;
  const std::size_t whh = static_cast<std::size_t>(h3) * in;
  const std::size_t bih = whh + static_cast<std::size_t>(h3) * hidden;
  const std::size_t bhh = bih + h3;
  auto w_ih = [&](int row, int col) { return theta[static_cast<std::size_t>(col) * h3 + row]; };
  auto w_hh = [&](int row, int col) {
    return theta[whh + static_cast<std::size_t>(col) * h3 + row];
  };
  auto sigmoid = [](const T& a) { return T(1) / (T(1) + exp(-a)); };
  const int batch = static_cast<int>(h0.cols());
  const int steps = static_cast<int>(x.cols()) / batch;
  GruMat<T> out(hidden, x.cols());
  for (int t = 0; t < steps; ++t)
    for (int b = 0; b < batch; ++b) {
      const int col = t * batch + b;
      std::vector<T> h(hidden);
      for (int i = 0; i < hidden; ++i)  // h = m_t h_{t−1}
        h[i] = T(masks(t, b)) * (t == 0 ? h0(i, b) : out(i, col - batch));
      for (int i = 0; i < hidden; ++i) {
        T gi[3], gh[3];  // W_i· x + b_i· and W_h· h + b_h· for r, z, n
        for (int g = 0; g < 3; ++g) {
          const int row = g * hidden + i;
          gi[g] = theta[bih + row];
          for (int j = 0; j < in; ++j) gi[g] += w_ih(row, j) * x(j, col);
          gh[g] = theta[bhh + row];
          for (int j = 0; j < hidden; ++j) gh[g] += w_hh(row, j) * h[j];
        }
        const T r = sigmoid(gi[0] + gh[0]);
        const T z = sigmoid(gi[1] + gh[1]);
        const T n = tanh(gi[2] + r * gh[2]);
        out(i, col) = (T(1) - z) * n + z * h[i];
      }
    }
  return out;
}

// The variables of the gradient checks, in order: θ, x, h0.
std::vector<double> GruVariables(const GruCase& c) {
  std::vector<double> v;
  for (Eigen::Index i = 0; i < c.theta.size(); ++i) v.push_back(c.theta(i));
  for (Eigen::Index i = 0; i < c.x.size(); ++i) v.push_back(c.x.data()[i]);
  for (Eigen::Index i = 0; i < c.h0.size(); ++i) v.push_back(c.h0.data()[i]);
  return v;
}

template <typename T>
T GruLoss(const GruCase& c, const std::vector<T>& vars) {
  const std::size_t p = static_cast<std::size_t>(c.theta.size());
  const std::vector<T> theta(vars.begin(), vars.begin() + static_cast<std::ptrdiff_t>(p));
  GruMat<T> x(c.x.rows(), c.x.cols());
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = vars[p + i];
  GruMat<T> h0(c.h0.rows(), c.h0.cols());
  for (Eigen::Index i = 0; i < h0.size(); ++i) h0.data()[i] = vars[p + x.size() + i];
  const GruMat<T> out = GruLoopForward<T>(c.input_dim, c.hidden_dim, theta, x, h0, c.masks);
  T loss(0);
  for (Eigen::Index i = 0; i < out.size(); ++i) loss += T(c.dy.data()[i]) * out.data()[i];
  const Eigen::Index last = out.cols() - c.batch;
  for (Eigen::Index b = 0; b < c.dh_final.cols(); ++b)
    for (Eigen::Index i = 0; i < c.dh_final.rows(); ++i)
      loss += T(c.dh_final(i, b)) * out(i, last + b);
  return loss;
}

// The Gru's gradient of the same loss, in the order of GruVariables.
std::vector<double> GruAnalyticGradient(const GruCase& c) {
  Gru gru({c.input_dim, c.hidden_dim});
  gru.params() = c.theta;
  gru.Forward(c.x, c.h0, c.masks);
  gru.Backward(c.dy, c.dh_final);
  std::vector<double> g;
  for (Eigen::Index i = 0; i < gru.grads().size(); ++i) g.push_back(gru.grads()(i));
  for (Eigen::Index i = 0; i < gru.input_grad().size(); ++i)
    g.push_back(gru.input_grad().data()[i]);
  for (Eigen::Index i = 0; i < gru.initial_state_grad().size(); ++i)
    g.push_back(gru.initial_state_grad().data()[i]);
  return g;
}

// The shapes of the gradient checks: (in, H, T, B); the second has one step, the third one row.
struct GruShape {
  int in, hidden, steps, batch;
};
constexpr GruShape kGruGradShapes[] = {{3, 4, 6, 3}, {2, 3, 1, 4}, {4, 2, 7, 1}};

// float32 BPTT against double oracles: the differences measured below 3e-6·(1 + |g|) on every GEMM
// path (eigen, avx2, avx512), so 1e-5 leaves a margin while a wrong term (O(1)) cannot pass.
void GruExpectGradientsNear(const std::vector<double>& analytic,
                            const std::vector<double>& oracle,
                            const std::string& what) {
  ASSERT_EQ(analytic.size(), oracle.size());
  for (std::size_t i = 0; i < analytic.size(); ++i)
    EXPECT_NEAR(analytic[i], oracle[i], 1e-5 * (1.0 + std::abs(oracle[i])))
        << what << ", variable " << i;
}

TEST(Gru, ForwardMatchesDoubleLoopOfTorchEquations) {
  Rng rng(101);
  for (const GruShape s : {GruShape{5, 7, 5, 4}, GruShape{1, 1, 3, 2}, GruShape{6, 3, 1, 5}}) {
    const GruCase c = GruRandomCase(s.in, s.hidden, s.steps, s.batch, rng);
    Gru gru({s.in, s.hidden});
    gru.params() = c.theta;
    const Eigen::MatrixXf out = gru.Forward(c.x, c.h0, c.masks);
    const std::vector<double> theta(c.theta.data(), c.theta.data() + c.theta.size());
    const GruMat<double> expected = GruLoopForward<double>(
        s.in, s.hidden, theta, c.x.cast<double>(), c.h0.cast<double>(), c.masks);
    ASSERT_EQ(out.rows(), expected.rows());
    ASSERT_EQ(out.cols(), expected.cols());
    EXPECT_LT((out.cast<double>() - expected).cwiseAbs().maxCoeff(), 2e-6);
    // The final state is the last step's output.
    const Eigen::MatrixXf final_state = gru.final_state();
    EXPECT_EQ(final_state, out.rightCols(s.batch));
    EXPECT_EQ(gru.steps(), s.steps);
    EXPECT_EQ(gru.batch(), s.batch);
  }
}

TEST(Gru, BackwardMatchesCeresJets) {
  Rng rng(202);
  constexpr int kChunk = 8;
  using Jet = ceres::Jet<double, kChunk>;
  for (const GruShape s : kGruGradShapes) {
    const GruCase c = GruRandomCase(s.in, s.hidden, s.steps, s.batch, rng);
    const std::vector<double> analytic = GruAnalyticGradient(c);
    const std::vector<double> vars = GruVariables(c);
    std::vector<double> jet_grad(vars.size());
    // Forward mode, kChunk unit directions at a time: L.v[k] = ∂L/∂vars[start + k].
    for (std::size_t start = 0; start < vars.size(); start += kChunk) {
      std::vector<Jet> jv(vars.size());
      for (std::size_t i = 0; i < vars.size(); ++i) {
        jv[i] = Jet(vars[i]);
        if (i >= start && i < start + kChunk) jv[i].v[static_cast<int>(i - start)] = 1.0;
      }
      const Jet loss = GruLoss<Jet>(c, jv);
      for (std::size_t k = 0; k < kChunk && start + k < vars.size(); ++k)
        jet_grad[start + k] = loss.v[static_cast<int>(k)];
    }
    GruExpectGradientsNear(analytic, jet_grad, "shape T=" + std::to_string(s.steps));
  }
}

TEST(Gru, BackwardMatchesCentralDifferencesInDouble) {
  Rng rng(202);  // the same cases as the Jets test
  const double h = 1e-6;
  for (const GruShape s : kGruGradShapes) {
    const GruCase c = GruRandomCase(s.in, s.hidden, s.steps, s.batch, rng);
    const std::vector<double> analytic = GruAnalyticGradient(c);
    std::vector<double> vars = GruVariables(c);
    std::vector<double> fd(vars.size());
    for (std::size_t i = 0; i < vars.size(); ++i) {
      const double v0 = vars[i];
      vars[i] = v0 + h;
      const double up = GruLoss<double>(c, vars);
      vars[i] = v0 - h;
      const double down = GruLoss<double>(c, vars);
      vars[i] = v0;
      fd[i] = (up - down) / (2.0 * h);  // error O(h²) + O(ε/h)
    }
    GruExpectGradientsNear(analytic, fd, "shape T=" + std::to_string(s.steps));
  }
}

TEST(Gru, EmptyFinalStateGradientMeansZero) {
  Rng rng(303);
  GruCase c = GruRandomCase(3, 4, 4, 2, rng);
  Gru gru({3, 4});
  gru.params() = c.theta;
  gru.Forward(c.x, c.h0, c.masks);
  gru.Backward(c.dy, Eigen::MatrixXf(4, 0));
  const Eigen::VectorXf g_empty = gru.grads();
  const Eigen::MatrixXf dx_empty = gru.input_grad();
  gru.Backward(c.dy, Eigen::MatrixXf::Zero(4, 2));
  EXPECT_EQ(g_empty, gru.grads());
  EXPECT_EQ(dx_empty, gru.input_grad());
}

TEST(Gru, ParamGradModesOverwriteAccumulateAndSkip) {
  Rng rng(404);
  const GruCase c = GruRandomCase(3, 4, 3, 2, rng);
  Gru gru({3, 4});
  gru.params() = c.theta;
  gru.Forward(c.x, c.h0, c.masks);
  gru.grads().setConstant(7.0f);
  gru.Backward(c.dy, c.dh_final, ParamGrad::kOverwrite);
  const Eigen::VectorXf once = gru.grads();
  EXPECT_GT(once.cwiseAbs().maxCoeff(), 0.0f);
  gru.Backward(c.dy, c.dh_final, ParamGrad::kAccumulate);
  // The second pass repeats the first computation bit for bit, and g + g = 2g exactly in float.
  EXPECT_EQ(gru.grads(), (2.0f * once).eval());
  gru.Backward(c.dy, c.dh_final, ParamGrad::kSkip);
  EXPECT_EQ(gru.grads(), (2.0f * once).eval());
}

// Mask 0 at step t for row b: the outputs of row b from step t on depend only on x_t, x_{t+1}, …
// (h is reset to 0 before step t), not on h0 or any earlier input. Two runs that differ in h0
// and in every input before t give the same outputs there; the other rows, unmasked, differ.
TEST(Gru, ZeroMaskMakesLaterOutputsIndependentOfThePast) {
  Rng rng(505);
  const int in = 3, hidden = 5, steps = 7, batch = 3, reset = 4, row = 1;
  GruCase a = GruRandomCase(in, hidden, steps, batch, rng);
  a.masks.setOnes();
  a.masks(reset, row) = 0.0f;
  GruCase b = a;
  for (Eigen::Index i = 0; i < b.h0.size(); ++i) b.h0.data()[i] = GruRandomFloat(rng, 0.7);
  for (Eigen::Index col = 0; col < Eigen::Index{reset} * batch; ++col)
    for (int j = 0; j < in; ++j) b.x(j, col) = GruRandomFloat(rng, 1.0);
  Gru gru({in, hidden});
  gru.params() = a.theta;
  const Eigen::MatrixXf out_a = gru.Forward(a.x, a.h0, a.masks);
  const Eigen::MatrixXf out_b = gru.Forward(b.x, b.h0, b.masks);
  for (int t = 0; t < steps; ++t)
    for (int r = 0; r < batch; ++r) {
      const Eigen::VectorXf ya = out_a.col(t * batch + r);
      const Eigen::VectorXf yb = out_b.col(t * batch + r);
      if (r == row && t >= reset) {
        EXPECT_EQ(ya, yb) << "step " << t << " row " << r;
      } else {
        EXPECT_GT((ya - yb).cwiseAbs().maxCoeff(), 1e-4f) << "step " << t << " row " << r;
      }
    }
  // Backward: no gradient crosses the reset from the outputs at and after it.
  Eigen::MatrixXf dy = Eigen::MatrixXf::Zero(hidden, Eigen::Index{steps} * batch);
  for (int t = reset; t < steps; ++t) dy.col(t * batch + row).setOnes();
  gru.Backward(dy, Eigen::MatrixXf(hidden, 0));
  for (int t = 0; t < reset; ++t)
    EXPECT_EQ(gru.input_grad().col(t * batch + row).cwiseAbs().maxCoeff(), 0.0f) << "step " << t;
  EXPECT_EQ(gru.initial_state_grad().cwiseAbs().maxCoeff(), 0.0f);
}

// Closed form. With W_hh = 0, W_ir = 0 and W_iz = 0 the gates are constants per unit,
// z_i ≡ c_i = σ(b_iz,i + b_hz,i) and r_i ≡ ρ_i = σ(b_ir,i + b_hr,i), and the candidate depends on
// the input alone, n_k = tanh(W_in x_k + b_in + ρ ⊙ b_hn). Then h_t = (1 − c) n_t + c h_{t−1}
// (masked) unrolls to an exponential moving average of the candidates:
//   h_t = c^{t−s+1} ⊙ h_{s−1} · m_s + (1 − c) ⊙ Σ_{k=s}^{t} c^{t−k} ⊙ n_k,
// where s is the last reset (mask 0) at or before t, or s = 0 with h_{−1} = h0 when there is none
// (then the first term is c^{t+1} h0 · m_0; a reset makes it vanish).
TEST(Gru, WithoutHiddenWeightsIsExponentialAverageOfCandidates) {
  Rng rng(606);
  const int in = 3, hidden = 4, steps = 8, batch = 2;
  GruCase c = GruRandomCase(in, hidden, steps, batch, rng);
  c.masks.setOnes();
  c.masks(3, 1) = 0.0f;  // row 1 resets before step 3
  Gru gru({in, hidden});
  gru.params() = c.theta;
  gru.weight_hh().setZero();
  gru.weight_ih().topRows(2 * hidden).setZero();  // W_ir = W_iz = 0
  const Eigen::MatrixXf out = gru.Forward(c.x, c.h0, c.masks);
  const Eigen::VectorXd b_ih = gru.bias_ih().cast<double>();
  const Eigen::VectorXd b_hh = gru.bias_hh().cast<double>();
  const Eigen::MatrixXd w_in = gru.weight_ih().bottomRows(hidden).cast<double>();
  auto sigmoid = [](double a) { return 1.0 / (1.0 + std::exp(-a)); };
  for (int b = 0; b < batch; ++b)
    for (int t = 0; t < steps; ++t) {
      int s = t;  // the last reset at or before t, or 0
      while (s > 0 && c.masks(s, b) != 0.0f) --s;
      for (int i = 0; i < hidden; ++i) {
        const double ci = sigmoid(b_ih(hidden + i) + b_hh(hidden + i));
        const double rho = sigmoid(b_ih(i) + b_hh(i));
        double sum = 0.0;
        for (int k = s; k <= t; ++k) {
          const double n_k = std::tanh(w_in.row(i).dot(c.x.col(k * batch + b).cast<double>()) +
                                       b_ih(2 * hidden + i) + rho * b_hh(2 * hidden + i));
          sum += std::pow(ci, t - k) * n_k;
        }
        const double carried = c.masks(s, b) * (s == 0 ? c.h0(i, b) : 0.0);
        const double expected = std::pow(ci, t - s + 1) * carried + (1.0 - ci) * sum;
        EXPECT_NEAR(out(i, t * batch + b), expected, 2e-6) << "row " << b << " step " << t;
      }
    }
}

// torch.nn.GRU(64, 64) has weight_ih_l0 192×64, weight_hh_l0 192×64, bias_ih_l0 192 and
// bias_hh_l0 192: 24,960 parameters. Cross-check with specs/mpe-mappo.md B2: the rmappo actor
// (31,081) minus the MLP mappo actor (5,993) is 25,088 = this GRU (24,960) + its LayerNorm(64)
// (weight and bias, 128).
TEST(Gru, ParameterCountMatchesTorchFor64To64) {
  Gru gru({64, 64});
  EXPECT_EQ(gru.num_params(), 192 * 64 + 192 * 64 + 2 * 192);
  EXPECT_EQ(gru.num_params(), 24960);
  EXPECT_EQ(31081 - 5993, gru.num_params() + 2 * 64);
  // The views tile the flat vector in torch's order, without gaps.
  const float* base = gru.params().data();
  EXPECT_EQ(gru.weight_ih().data(), base);
  EXPECT_EQ(gru.weight_hh().data(), base + 192 * 64);
  EXPECT_EQ(gru.bias_ih().data(), base + 2 * 192 * 64);
  EXPECT_EQ(gru.bias_hh().data(), base + 2 * 192 * 64 + 192);
  EXPECT_EQ(gru.bias_hh().data() + 192, base + gru.num_params());
  EXPECT_EQ(gru.weight_hh_grad().data(), gru.grads().data() + 192 * 64);
}

TEST(Gru, OrthogonalInitHasOrthonormalWeightsAndZeroBiases) {
  for (const GruShape s : {GruShape{64, 64, 1, 1}, GruShape{20, 4, 1, 1}}) {
    Rng rng(707);
    Gru gru({s.in, s.hidden});
    gru.params().setConstant(3.0f);
    InitGruOrthogonal(gru, rng);
    // 192×64 is tall (columns orthonormal); 12×20 is wide (rows orthonormal).
    for (const Eigen::MatrixXd& w : {Eigen::MatrixXd(gru.weight_ih().cast<double>()),
                                     Eigen::MatrixXd(gru.weight_hh().cast<double>())}) {
      const Eigen::MatrixXd gram = w.rows() >= w.cols() ? Eigen::MatrixXd(w.transpose() * w)
                                                        : Eigen::MatrixXd(w * w.transpose());
      EXPECT_LT((gram - Eigen::MatrixXd::Identity(gram.rows(), gram.cols())).cwiseAbs().maxCoeff(),
                1e-5)
          << w.rows() << "×" << w.cols();
    }
    EXPECT_EQ(gru.bias_ih().cwiseAbs().maxCoeff(), 0.0f);
    EXPECT_EQ(gru.bias_hh().cwiseAbs().maxCoeff(), 0.0f);
    // Same seed, same weights; weight_ih and weight_hh are separate draws.
    Rng again(707);
    Gru twin({s.in, s.hidden});
    InitGruOrthogonal(twin, again);
    EXPECT_EQ(twin.params(), gru.params());
  }
}

// The rollout carries the state by passing final_state() (a view into the Gru's own buffer) back
// as h0, also when the next call is larger and the buffers grow: the same outputs as a copy.
TEST(Gru, FinalStateCanBeFedBackAsInitialState) {
  Rng rng(909);
  const GruCase first = GruRandomCase(3, 4, 1, 2, rng);
  const GruCase next = GruRandomCase(3, 4, 6, 2, rng);  // T·B grows from 2 to 12
  Gru gru({3, 4});
  gru.params() = first.theta;
  gru.Forward(first.x, first.h0, first.masks);
  const Eigen::MatrixXf copy = gru.final_state();
  const Eigen::MatrixXf fed_back = gru.Forward(next.x, gru.final_state(), next.masks);
  const Eigen::MatrixXf from_copy = gru.Forward(next.x, copy, next.masks);
  EXPECT_EQ(fed_back, from_copy);
  const Eigen::MatrixXf copy2 = gru.final_state();
  const Eigen::MatrixXf step_fed = gru.Forward(first.x, gru.final_state(), first.masks);
  EXPECT_EQ(step_fed, gru.Forward(first.x, copy2, first.masks));
}

// MAPPO's use: one-step rollout calls (T = 1) between chunked training calls (T = L). After one
// call of each shape, neither allocates.
TEST(Gru, RepeatedCallsDoNotAllocate) {
  if (!mnemo::testing::kAllocationCountingAvailable) GTEST_SKIP() << "malloc cannot be counted";
  Rng rng(808);
  const int in = 6, hidden = 8;
  const GruCase train = GruRandomCase(in, hidden, 5, 7, rng);  // T = 5, B = 7
  const GruCase step = GruRandomCase(in, hidden, 1, 4, rng);   // T = 1, B = 4
  Gru gru({in, hidden});
  InitGruOrthogonal(gru, rng);
  const Eigen::MatrixXf no_columns(hidden, 0);
  Eigen::MatrixXf carried = step.h0;
  auto run = [&] {
    gru.Forward(step.x, carried, step.masks);
    carried = gru.final_state();  // same size: no reallocation
    gru.Forward(train.x, train.h0, train.masks);
    gru.Backward(train.dy, train.dh_final, ParamGrad::kOverwrite);
    gru.Backward(train.dy, no_columns, ParamGrad::kAccumulate);
    gru.Forward(step.x, carried, step.masks);
    gru.Backward(step.dy, no_columns);
  };
  run();  // grows every buffer once
  EXPECT_EQ(mnemo::testing::CountAllocations(run), 0);
}

TEST(Gru, BadOptionsThrowNamingTheField) {
  EXPECT_NO_THROW((GruOptions{1, 1}.Validate()));
  ExpectThrowsNaming([] { Gru g({0, 4}); }, "gru.input_dim", "got 0");
  ExpectThrowsNaming([] { Gru g({3, -2}); }, "gru.hidden_dim", "got -2");
  ExpectThrowsNaming(
      [] {
        GruOptions{3, 0}.Validate("actor.rnn");
      },
      "actor.rnn.hidden_dim", "got 0");
}

}  // namespace
}  // namespace mnemo::nn
