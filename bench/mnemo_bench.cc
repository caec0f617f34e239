// agents/mnemo: batched retrieval of ∇_hist for a minibatch of B = 256 Hopper states (d_s = 11,
// d_a = 3) against a gradient memory of M = 10³, 10⁴, 10⁵ items, k = 16, next to the same through
// reference/retrieval.h query by query (double, one Retrieve per query). One thread.
//
// Two query distributions: `fresh` (queries drawn like the keys, independent of them) and `near`
// (each query a stored key plus N(0, 10⁻³) noise — the regime of Alg. 2 when the memory stores
// minibatch states, where ‖q‖² + ‖k‖² − 2 qᵀk cancels and phase 2 matters). Counters: `cand`
// = mean items rescored per query (phase 2), `allocs` = heap allocations per call after warm-up
// (malloc is counted in this executable; must be 0).
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <string>

#include "agents/mnemo/batched_fusion.h"
#include "agents/mnemo/batched_retrieval.h"
#include "agents/mnemo/gradient_memory.h"
#include "core/rng.h"
#include "reference/retrieval.h"

// --- malloc counting (as tests/agents/nn_alloc_test.cc): glibc only, not under ASan ----------
#if defined(__SANITIZE_ADDRESS__)
#define MNEMO_BENCH_COUNT_ALLOCS 0
#elif defined(__GLIBC__)
#define MNEMO_BENCH_COUNT_ALLOCS 1
#else
#define MNEMO_BENCH_COUNT_ALLOCS 0
#endif

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void Count() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
}
}  // namespace

#if MNEMO_BENCH_COUNT_ALLOCS
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
void* malloc(std::size_t n) {
  Count();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  Count();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  Count();
  return __libc_realloc(p, n);
}
void free(void* p) {
  __libc_free(p);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) {
  Count();
  return __libc_memalign(alignment, n);
}
void* memalign(std::size_t alignment, std::size_t n) {
  Count();
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  Count();
  void* p = __libc_memalign(alignment, n);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}
#endif

namespace {

using Eigen::Index;
using Eigen::MatrixXf;
using mnemo::Rng;
using mnemo::batched::GradientMemory;

constexpr Index kBatch = 256, kStateDim = 11, kActionDim = 3;
constexpr long kK = 16;

MatrixXf Gaussian(Index rows, Index cols, double mean, double scale, Rng& rng) {
  MatrixXf x(rows, cols);
  for (Index i = 0; i < x.size(); ++i)
    x.data()[i] = static_cast<float>(mean + scale * rng.Normal());
  return x;
}

// A full memory of M items and B queries (near: stored keys plus 1e-3 noise).
struct Rig {
  Rig(Index m, bool near)
      : memory(kStateDim,
               kActionDim,
               {.capacity = static_cast<std::size_t>(m),
                .eviction = mnemo::Eviction::kFifo,
                .seed = 0}) {
    Rng rng(42);
    memory.Insert(Gaussian(kStateDim, m, 0.5, 1.0, rng), Gaussian(kActionDim, m, 0.0, 1.0, rng));
    queries = Gaussian(kStateDim, kBatch, 0.5, 1.0, rng);
    if (near)
      for (Index b = 0; b < kBatch; ++b) {
        const auto slot = static_cast<Index>(rng.Below(static_cast<std::uint64_t>(m)));
        for (Index j = 0; j < kStateDim; ++j)
          queries(j, b) = memory.keys()(slot, j) + static_cast<float>(1e-3 * rng.Normal());
      }
  }
  GradientMemory memory;
  MatrixXf queries;
};

mnemo::RetrievalOptions Options(int kernel, long k) {
  mnemo::RetrievalOptions o;          // reference defaults: mixed α = 0.5, softmax τ = 1
  o.k = static_cast<std::size_t>(k);  // 0 = all items (the reference's default)
  if (kernel == 1) o.similarity.kernel = mnemo::SimilarityKernel::kEuclidean;
  if (kernel == 2) o.similarity.kernel = mnemo::SimilarityKernel::kCosine;
  return o;
}

const char* KernelName(int kernel) {
  return kernel == 1 ? "euclidean" : kernel == 2 ? "cosine" : "mixed";
}

// Args: M, near (0/1), kernel (0 mixed, 1 euclidean, 2 cosine), k (0 = all).
void BM_BatchedRetrieval(benchmark::State& state) {
  const Rig rig(state.range(0), state.range(1) != 0);
  const mnemo::RetrievalOptions options = Options(static_cast<int>(state.range(2)), state.range(3));
  mnemo::batched::RetrievalWorkspace ws;
  mnemo::batched::BatchRetrieval out;
  mnemo::batched::RetrieveBatch(rig.memory, rig.queries, options, ws, out);  // warm-up
  long calls = 0;
  g_allocations = 0;
  for (auto _ : state) {
    g_counting = true;
    mnemo::batched::RetrieveBatch(rig.memory, rig.queries, options, ws, out);
    g_counting = false;
    benchmark::DoNotOptimize(out.grad_hist.data());
    ++calls;
  }
  state.counters["cand"] = out.candidates.cast<double>().mean();
  state.counters["allocs"] = static_cast<double>(g_allocations.load()) / static_cast<double>(calls);
  state.counters["queries/s"] = benchmark::Counter(static_cast<double>(kBatch),
                                                   benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(std::string(KernelName(static_cast<int>(state.range(2)))) +
                 (state.range(1) != 0 ? " near" : " fresh"));
}

// The reference, one Retrieve per query (the keys and values converted to double once, outside).
void BM_ReferenceRetrieval(benchmark::State& state) {
  const Rig rig(state.range(0), state.range(1) != 0);
  const mnemo::RetrievalOptions options = Options(static_cast<int>(state.range(2)), state.range(3));
  const Eigen::MatrixXd keys = rig.memory.keys().cast<double>();
  const Eigen::MatrixXd values = rig.memory.values().cast<double>();
  const Eigen::MatrixXd queries = rig.queries.cast<double>();
  for (auto _ : state) {
    for (Index b = 0; b < kBatch; ++b) {
      const mnemo::RetrievalResult r = mnemo::Retrieve(queries.col(b), keys, values, options);
      benchmark::DoNotOptimize(r.aggregate.data());
    }
  }
  state.counters["queries/s"] = benchmark::Counter(static_cast<double>(kBatch),
                                                   benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(std::string(KernelName(static_cast<int>(state.range(2)))) +
                 (state.range(1) != 0 ? " near" : " fresh"));
}

// Gate + fusion (convex) + perturbed action for B = 256, d_a = 3: the rest of the Mnemo-G step.
void BM_GateFusePerturb(benchmark::State& state) {
  Rng rng(3);
  const MatrixXf grad = Gaussian(kActionDim, kBatch, 0.0, 1.0, rng);
  const MatrixXf hist = Gaussian(kActionDim, kBatch, 0.0, 1.0, rng);
  const MatrixXf actions = Gaussian(kActionDim, kBatch, 0.0, 0.5, rng);
  MatrixXf fused(kActionDim, kBatch), perturbed(kActionDim, kBatch);
  Eigen::VectorXf beta(kBatch);
  mnemo::GradientFusionOptions fusion;
  fusion.form = mnemo::FusionForm::kConvex;
  const mnemo::PerturbationSchedule schedule;
  g_allocations = 0;
  for (auto _ : state) {
    g_counting = true;
    mnemo::batched::FuseGradientBatch(grad, hist, grad, fusion, fused, beta);
    mnemo::batched::PerturbActionBatch(actions, fused, 0.5, schedule, perturbed);
    g_counting = false;
    benchmark::DoNotOptimize(perturbed.data());
  }
  state.counters["allocs"] = static_cast<double>(g_allocations.load());
}

void RetrievalArgs(benchmark::internal::Benchmark* b) {
  b->ArgNames({"M", "near", "kernel", "k"});
  for (int near : {0, 1})
    for (long m : {1000L, 10000L, 100000L}) b->Args({m, near, 0, kK});
  for (int kernel : {1, 2}) b->Args({10000L, 1, kernel, kK});
  b->Args({1000L, 1, 0, 0});  // k = all, the reference's default
}

BENCHMARK(BM_BatchedRetrieval)->Apply(RetrievalArgs)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReferenceRetrieval)->Apply(RetrievalArgs)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GateFusePerturb)->Unit(benchmark::kMicrosecond);

}  // namespace
