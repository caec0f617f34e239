// agents/nn/gru: the recurrent MAPPO shapes (specs/mpe-mappo.md B2, B7) — GRU(64 → 64) on one
// training mini-batch of Spread (T = data_chunk_length = 10 steps for B = 960 chunks), forward
// and forward + backward (BPTT), and the rollout's one-step call (T = 1, B = 128 threads × 3 agents
// = 384). `FLOPS` counts the matrix products only: per step and row 2·3H·(in + H) forward, twice
// that again backward (dL/dθ and the input and recurrent gradients). One thread; the last
// argument is the GEMM path (0 eigen, 1 avx2, 2 avx512; unsupported paths are skipped).
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <string>

#include "agents/nn/gemm.h"
#include "agents/nn/gru.h"
#include "core/rng.h"

namespace {

using mnemo::nn::GemmPath;
using mnemo::nn::Gru;

constexpr int kGruWidth = 64;

bool UseGemmPath(benchmark::State& state, int arg) {
  const auto path = static_cast<GemmPath>(arg);
  if (!mnemo::nn::GemmPathSupported(path)) {
    state.SkipWithError((std::string(mnemo::nn::GemmPathName(path)) + " not supported").c_str());
    return false;
  }
  mnemo::nn::SetGemmPath(path);
  state.SetLabel(std::string(mnemo::nn::GemmPathName(path)));
  return true;
}

struct GruBenchRig {
  GruBenchRig(int steps, int batch)
      : gru({kGruWidth, kGruWidth}),
        x(kGruWidth, Eigen::Index{steps} * batch),
        h0(kGruWidth, batch),
        masks(Eigen::MatrixXf::Ones(steps, batch)),
        dy(kGruWidth, Eigen::Index{steps} * batch),
        no_columns(kGruWidth, 0) {
    mnemo::Rng rng(7);
    mnemo::nn::InitGruOrthogonal(gru, rng);
    for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = static_cast<float>(rng.Normal());
    for (Eigen::Index i = 0; i < h0.size(); ++i) h0.data()[i] = static_cast<float>(rng.Normal());
    for (Eigen::Index i = 0; i < dy.size(); ++i) dy.data()[i] = static_cast<float>(rng.Normal());
    for (int b = 0; b < batch; b += 3) masks(b % steps, b) = 0.0f;  // some resets, as in chunks
  }
  Gru gru;
  Eigen::MatrixXf x, h0, masks, dy, no_columns;
};

double ForwardFlops(int steps, int batch) {
  return 2.0 * 3 * kGruWidth * (kGruWidth + kGruWidth) * steps * batch;
}

void BM_GruForward(benchmark::State& state) {
  const int steps = static_cast<int>(state.range(0));
  const int batch = static_cast<int>(state.range(1));
  if (!UseGemmPath(state, static_cast<int>(state.range(2)))) return;
  GruBenchRig rig(steps, batch);
  for (auto _ : state) {
    auto out = rig.gru.Forward(rig.x, rig.h0, rig.masks);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.counters["FLOPS"] =
      benchmark::Counter(ForwardFlops(steps, batch), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_GruForwardBackward(benchmark::State& state) {
  const int steps = static_cast<int>(state.range(0));
  const int batch = static_cast<int>(state.range(1));
  if (!UseGemmPath(state, static_cast<int>(state.range(2)))) return;
  GruBenchRig rig(steps, batch);
  for (auto _ : state) {
    rig.gru.Forward(rig.x, rig.h0, rig.masks);
    rig.gru.Backward(rig.dy, rig.no_columns);
    benchmark::DoNotOptimize(rig.gru.grads().data());
    benchmark::ClobberMemory();
  }
  state.counters["FLOPS"] = benchmark::Counter(3.0 * ForwardFlops(steps, batch),
                                               benchmark::Counter::kIsIterationInvariantRate);
}

BENCHMARK(BM_GruForward)
    ->ArgNames({"T", "B", "path"})
    ->ArgsProduct({{10}, {960}, {0, 1, 2}})
    ->ArgsProduct({{1}, {384}, {0, 1, 2}})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_GruForwardBackward)
    ->ArgNames({"T", "B", "path"})
    ->ArgsProduct({{10}, {960}, {0, 1, 2}})
    ->ArgsProduct({{1}, {384}, {0, 1, 2}})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
