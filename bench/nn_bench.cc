// agents/nn: one forward + backward pass of a critic-shaped MLP (the TD3 critic of Hopper: in
// 11+3, 256-256, out 1; of Pendulum: in 3+1, 64-64, out 1) on a batch of 256, next to pure Eigen
// float GEMMs of the same shapes, so that the network's share of the machine's GEMM throughput
// is visible. Every benchmark reports its useful floating-point rate as `FLOPS` (2·m·n·k per
// product; element-wise work is not counted). One thread.
//
// The benchmarks of nn::Gemm and of the networks take the GEMM path (agents/nn/gemm.h) as their
// last argument (path:0 eigen, 1 avx2, 2 avx512; the label names it), registered so that the
// paths of one shape run next to each other: one run measures every path, interleaved. Paths this
// CPU cannot run are reported as skipped. For a finer interleaving add
// --benchmark_repetitions=5 --benchmark_enable_random_interleaving=true.
//
// BM_EigenProduct runs the same shapes through Eigen's public product (c.noalias() = op(a) op(b)).
// The optional target nn_bench_eigen_blas (bench/CMakeLists.txt, when libopenblas is found) is
// this file compiled with EIGEN_USE_BLAS and linked to OpenBLAS, so that its BM_EigenProduct and
// BM_EigenGemm* hand the products to OpenBLAS's sgemm (on one thread: openblas_set_num_threads(1);
// the context names the OpenBLAS kernels, which OPENBLAS_CORETYPE overrides). The nn::Gemm and
// network benchmarks are the same in both binaries (agents/nn is compiled without EIGEN_USE_BLAS).
// The 1024×1024×1024 product is the reference for the machine's single-core GEMM throughput.
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "agents/nn/adam.h"
#include "agents/nn/gemm.h"
#include "agents/nn/init.h"
#include "agents/nn/mlp.h"
#include "core/rng.h"

#if defined(MNEMO_BENCH_OPENBLAS)
extern "C" void openblas_set_num_threads(int num_threads);
extern "C" int openblas_get_num_threads(void);
extern "C" char* openblas_get_corename(void);
extern "C" char* openblas_get_config(void);
#endif

namespace {

#if defined(MNEMO_BENCH_OPENBLAS)
#if !defined(EIGEN_USE_BLAS)
#error "nn_bench_eigen_blas is meant to be compiled with EIGEN_USE_BLAS"
#endif
constexpr char kEigenProductLabel[] = "eigen+openblas";
#else
constexpr char kEigenProductLabel[] = "eigen";
#endif

using mnemo::nn::GemmPath;
using mnemo::nn::Mlp;
using mnemo::nn::MlpOptions;
using mnemo::nn::ParamGrad;

constexpr Eigen::Index kBatch = 256;

struct Shape {
  int input;
  int hidden;
};
Shape ShapeFor(int hidden) {
  return hidden == 256 ? Shape{11 + 3, 256} : Shape{3 + 1, 64};
}

Mlp MakeCritic(int hidden) {
  const Shape s = ShapeFor(hidden);
  MlpOptions o;
  o.input_dim = s.input;
  o.hidden = {s.hidden, s.hidden};
  o.output_dim = 1;
  Mlp net(o);
  mnemo::Rng rng(1);
  mnemo::nn::InitPyTorchDefault(net, rng);
  return net;
}

Eigen::MatrixXf Random(Eigen::Index rows, Eigen::Index cols, mnemo::Rng& rng) {
  Eigen::MatrixXf m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.Normal());
  return m;
}

// FLOPs of the products of one forward + backward: forward W_l h (every layer), dW_l = δ hᵀ
// (every layer), dh = W_lᵀ δ (every layer but the first, plus the first when `input_grad`).
double PassFlops(const Mlp& net, bool input_grad) {
  double flops = 0.0;
  for (int l = 0; l < net.num_layers(); ++l) {
    const double mnk = 2.0 * net.layer_in(l) * net.layer_out(l) * kBatch;
    flops += 2.0 * mnk;                     // forward + dW
    if (l > 0 || input_grad) flops += mnk;  // dX
  }
  return flops;
}

constexpr GemmPath kPaths[] = {GemmPath::kEigen, GemmPath::kAvx2, GemmPath::kAvx512};
const std::vector<std::int64_t> kPathArgs = {0, 1, 2};

// Makes the benchmark's path (argument `index`) the active one and labels the benchmark with it;
// false (and the benchmark skipped) when this CPU cannot run it.
bool UsePath(benchmark::State& state, int index) {
  const GemmPath path = kPaths[state.range(index)];
  if (!mnemo::nn::GemmPathSupported(path)) {
    state.SkipWithError((std::string(mnemo::nn::GemmPathName(path)) + " not supported").c_str());
    return false;
  }
  mnemo::nn::SetGemmPath(path);
  state.SetLabel(std::string(mnemo::nn::GemmPathName(path)));
  return true;
}

void SetFlops(benchmark::State& state, double flops) {
  state.counters["FLOPS"] =
      benchmark::Counter(flops, benchmark::Counter::kIsIterationInvariantRate);
}

// Mlp::Forward then Backward with parameter gradients (and, for range(1) = 1, dL/dx too).
void BM_MlpForwardBackward(benchmark::State& state) {
  const int hidden = static_cast<int>(state.range(0));
  const bool input_grad = state.range(1) != 0;
  if (!UsePath(state, 2)) return;
  Mlp net = MakeCritic(hidden);
  mnemo::Rng rng(2);
  const Eigen::MatrixXf x = Random(net.input_dim(), kBatch, rng);
  const Eigen::MatrixXf dy = Random(1, kBatch, rng);
  for (auto _ : state) {
    net.Forward(x);
    net.Backward(dy, ParamGrad::kOverwrite, input_grad);
    benchmark::DoNotOptimize(net.grads().data());
    benchmark::ClobberMemory();
  }
  SetFlops(state, PassFlops(net, input_grad));
}
BENCHMARK(BM_MlpForwardBackward)
    ->ArgNames({"hidden", "input_grad", "path"})
    ->ArgsProduct({{64, 256}, {0, 1}, kPathArgs});

// The MinAtar torso as PPO's actor builds it (ppo.network minatar_conv, ppo.h): a 4×10×10 grid
// (Breakout's channels) → 3×3 conv, 16 filters → ReLU → 128 → 3 logits, forward then backward
// with parameter gradients on a minibatch of 128 (the gymnax_minatar preset's 1024 / 8), no
// dL/dx. FLOPS counts the conv's three products on its im2col matrix (2·F·C·k²·B·OH·OW each;
// the input gradient is not taken) and the Linear layers' forward, dW and dX products (the first
// layer's dX too: the conv's δ needs it).
void BM_MinAtarConvForwardBackward(benchmark::State& state) {
  if (!UsePath(state, 0)) return;
  constexpr Eigen::Index kMinibatch = 128;
  MlpOptions o;
  o.conv = mnemo::nn::Conv2dShape{4, 10, 10, 16, 3};
  o.input_dim = o.conv->input_size();
  o.hidden = {128};
  o.output_dim = 3;
  Mlp net(o);
  mnemo::Rng rng(3);
  mnemo::nn::InitOrthogonal(net, 1.4142135623730951, 0.01, 0.0f, rng);
  Eigen::MatrixXf x(o.input_dim, kMinibatch);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = rng.Uniform01() < 0.1 ? 1.0f : 0.0f;
  const Eigen::MatrixXf dy = Random(3, kMinibatch, rng);
  for (auto _ : state) {
    net.Forward(x);
    net.Backward(dy, ParamGrad::kOverwrite, false);
    benchmark::DoNotOptimize(net.grads().data());
    benchmark::ClobberMemory();
  }
  const mnemo::nn::Conv2dShape& c = *o.conv;
  double flops = 2.0 * 2.0 * c.filters * c.patch_size() * c.positions() * kMinibatch;
  for (int l = 0; l < net.num_layers(); ++l) {
    const double mnk = 2.0 * net.layer_in(l) * net.layer_out(l) * kMinibatch;
    flops += 3.0 * mnk;  // forward, dW, and dX (the conv's δ needs W_0ᵀ δ_0 too)
  }
  SetFlops(state, flops);
}
BENCHMARK(BM_MinAtarConvForwardBackward)->ArgName("path")->ArgsProduct({kPathArgs});

// Forward only (acting / target computation).
void BM_MlpForward(benchmark::State& state) {
  if (!UsePath(state, 1)) return;
  Mlp net = MakeCritic(static_cast<int>(state.range(0)));
  mnemo::Rng rng(2);
  const Eigen::MatrixXf x = Random(net.input_dim(), kBatch, rng);
  for (auto _ : state) benchmark::DoNotOptimize(net.Forward(x).data());
  double flops = 0.0;
  for (int l = 0; l < net.num_layers(); ++l)
    flops += 2.0 * net.layer_in(l) * net.layer_out(l) * kBatch;
  SetFlops(state, flops);
}
BENCHMARK(BM_MlpForward)->ArgNames({"hidden", "path"})->ArgsProduct({{64, 256}, kPathArgs});

// The same products as BM_MlpForwardBackward (input_grad = 0), as plain Eigen `noalias()`
// products of preallocated matrices: no bias, no activation, no workspace logic. The gap to
// BM_MlpForwardBackward is the network's overhead.
void BM_EigenGemmChain(benchmark::State& state) {
  const Shape s = ShapeFor(static_cast<int>(state.range(0)));
  mnemo::Rng rng(3);
  const std::vector<int> widths = {s.input, s.hidden, s.hidden, 1};
  std::vector<Eigen::MatrixXf> w, h, dw, d;
  h.push_back(Random(s.input, kBatch, rng));
  for (std::size_t l = 0; l + 1 < widths.size(); ++l) {
    w.push_back(Random(widths[l + 1], widths[l], rng));
    dw.push_back(Eigen::MatrixXf(widths[l + 1], widths[l]));
    h.push_back(Eigen::MatrixXf(widths[l + 1], kBatch));
    d.push_back(Random(widths[l + 1], kBatch, rng));
  }
  std::vector<Eigen::MatrixXf> dx = {Eigen::MatrixXf(s.hidden, kBatch),
                                     Eigen::MatrixXf(s.hidden, kBatch)};
  double flops = 0.0;
  for (std::size_t l = 0; l < w.size(); ++l) {
    const double mnk = 2.0 * w[l].size() * kBatch;
    flops += l > 0 ? 3.0 * mnk : 2.0 * mnk;
  }
  for (auto _ : state) {
    for (std::size_t l = 0; l < w.size(); ++l) h[l + 1].noalias() = w[l] * h[l];  // forward
    for (std::size_t l = w.size(); l-- > 0;) {
      dw[l].noalias() = d[l] * h[l].transpose();                 // dW = δ hᵀ
      if (l > 0) dx[l - 1].noalias() = w[l].transpose() * d[l];  // dX = Wᵀ δ
    }
    benchmark::DoNotOptimize(dw[0].data());
    benchmark::ClobberMemory();
  }
  SetFlops(state, flops);
}
BENCHMARK(BM_EigenGemmChain)->ArgName("hidden")->Arg(64)->Arg(256);

// One square-ish float GEMM, hidden × hidden times hidden × 256: the machine's single-core GEMM
// throughput at the network's dominant shape, through Eigen's public API.
void BM_EigenGemm(benchmark::State& state) {
  const Eigen::Index n = state.range(0);
  mnemo::Rng rng(4);
  const Eigen::MatrixXf a = Random(n, n, rng);
  const Eigen::MatrixXf b = Random(n, kBatch, rng);
  Eigen::MatrixXf c(n, kBatch);
  for (auto _ : state) {
    c.noalias() = a * b;
    benchmark::DoNotOptimize(c.data());
    benchmark::ClobberMemory();
  }
  SetFlops(state, 2.0 * n * n * kBatch);
}
BENCHMARK(BM_EigenGemm)->ArgName("hidden")->Arg(64)->Arg(256);

// One product through mnemo::nn::Gemm (preallocated packing buffers) on each path:
// BM_EigenGemm/hidden:256 additionally pays a malloc + free of the 256 KiB packing buffer per call.
// Arguments m, n, k, the transposes (0 = op(A) = A, 1 = Aᵀ; likewise B), the path. The shapes are
// the products of the 256-256 and 64-64 critics on a batch of 256 (layers.cc): forward W X,
// dW = δ Xᵀ, dX = Wᵀ δ, their input layer (14 or 4 wide) and output layer (1 wide: GEMV shapes,
// and k = 1 for its dX).
void BM_NnGemm(benchmark::State& state) {
  const Eigen::Index m = state.range(0), n = state.range(1), k = state.range(2);
  const bool ta = state.range(3) != 0, tb = state.range(4) != 0;
  const GemmPath path = kPaths[state.range(5)];
  if (!UsePath(state, 5)) return;
  mnemo::Rng rng(4);
  const Eigen::MatrixXf a = ta ? Random(k, m, rng) : Random(m, k, rng);
  const Eigen::MatrixXf b = tb ? Random(n, k, rng) : Random(k, n, rng);
  Eigen::MatrixXf c(m, n);
  mnemo::nn::GemmWorkspace ws;
  using mnemo::nn::Trans;
  for (auto _ : state) {
    mnemo::nn::Gemm(path, ta ? Trans::kYes : Trans::kNo, tb ? Trans::kYes : Trans::kNo, a, b, 0.0f,
                    c, ws);
    benchmark::DoNotOptimize(c.data());
    benchmark::ClobberMemory();
  }
  SetFlops(state, 2.0 * m * n * k);
}
const std::vector<std::vector<std::int64_t>>& UpdateShapes() {
  static const std::vector<std::vector<std::int64_t>> shapes = {
      {256, 256, 256, 0, 0},     // forward, hidden layer
      {256, 256, 256, 0, 1},     // dW = δ Xᵀ
      {256, 256, 256, 1, 0},     // dX = Wᵀ δ
      {256, 256, 14, 0, 0},      // forward, input layer
      {256, 14, 256, 0, 1},      // dW, input layer
      {14, 256, 256, 1, 0},      // dX, input layer (actor update through the critic)
      {256, 256, 1, 1, 0},       // dX, output layer (k = 1)
      {1, 256, 256, 0, 0},       // forward, output layer (GEMV)
      {1, 256, 256, 0, 1},       // dW, output layer (GEMV)
      {256, 1, 256, 0, 0},       // db = δ 1 (GEMV)
      {64, 256, 64, 0, 0},       // 64-64: forward
      {64, 64, 256, 0, 1},       // 64-64: dW
      {64, 256, 64, 1, 0},       // 64-64: dX
      {1024, 1024, 1024, 0, 0},  // the machine's large-square throughput
  };
  return shapes;
}
void NnGemmShapes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"m", "n", "k", "ta", "tb", "path"});
  for (const auto& shape : UpdateShapes())
    for (std::int64_t path : kPathArgs) {
      std::vector<std::int64_t> args = shape;
      args.push_back(path);
      b->Args(args);
    }
}
BENCHMARK(BM_NnGemm)->Apply(NnGemmShapes);

// The shapes of BM_NnGemm through Eigen's public product (Eigen's own kernel for the build's ISA,
// or OpenBLAS's sgemm in nn_bench_eigen_blas). Eigen may allocate its packing buffers per call.
void BM_EigenProduct(benchmark::State& state) {
  const Eigen::Index m = state.range(0), n = state.range(1), k = state.range(2);
  const bool ta = state.range(3) != 0, tb = state.range(4) != 0;
  mnemo::Rng rng(4);
  const Eigen::MatrixXf a = ta ? Random(k, m, rng) : Random(m, k, rng);
  const Eigen::MatrixXf b = tb ? Random(n, k, rng) : Random(k, n, rng);
  Eigen::MatrixXf c(m, n);
  for (auto _ : state) {
    if (!ta && !tb) c.noalias() = a * b;
    if (!ta && tb) c.noalias() = a * b.transpose();
    if (ta && !tb) c.noalias() = a.transpose() * b;
    if (ta && tb) c.noalias() = a.transpose() * b.transpose();
    benchmark::DoNotOptimize(c.data());
    benchmark::ClobberMemory();
  }
  state.SetLabel(kEigenProductLabel);
  SetFlops(state, 2.0 * m * n * k);
}
void EigenProductShapes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"m", "n", "k", "ta", "tb"});
  for (const auto& shape : UpdateShapes()) b->Args(shape);
}
BENCHMARK(BM_EigenProduct)->Apply(EigenProductShapes);

// One Adam step over the critic's parameters (69 889 for 256-256, 4 545 for 64-64).
void BM_AdamStep(benchmark::State& state) {
  Mlp net = MakeCritic(static_cast<int>(state.range(0)));
  mnemo::Rng rng(5);
  for (Eigen::Index i = 0; i < net.num_params(); ++i)
    net.grads()(i) = static_cast<float>(rng.Normal());
  mnemo::nn::Adam adam(net, {.learning_rate = 3e-4});
  for (auto _ : state) {
    adam.Step(net);
    benchmark::DoNotOptimize(net.params().data());
  }
  state.counters["params"] = static_cast<double>(net.num_params());
}
BENCHMARK(BM_AdamStep)->ArgName("hidden")->Arg(64)->Arg(256);

// The SIMD instruction sets Eigen was compiled for, in the benchmark's header: without -march
// flags an x86-64 build gets SSE2 only (4 floats per register, no FMA).
const bool kContext = [] {
  benchmark::AddCustomContext("eigen_simd", Eigen::SimdInstructionSetsInUse());
  std::string paths;
  for (GemmPath p : mnemo::nn::SupportedGemmPaths())
    paths += (paths.empty() ? "" : ",") + std::string(mnemo::nn::GemmPathName(p));
  benchmark::AddCustomContext("gemm_paths_supported", paths);
  benchmark::AddCustomContext("eigen_product", kEigenProductLabel);
#if defined(MNEMO_BENCH_OPENBLAS)
  openblas_set_num_threads(1);
  benchmark::AddCustomContext("openblas_corename", openblas_get_corename());
  benchmark::AddCustomContext("openblas_config", openblas_get_config());
  benchmark::AddCustomContext("openblas_threads", std::to_string(openblas_get_num_threads()));
#endif
  return true;
}();

}  // namespace
