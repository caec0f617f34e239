// agents/mnemo: batched retrieval of ∇_hist for a minibatch of B = 256 Hopper states (d_s = 11,
// d_a = 3) against a gradient memory of M = 10³, 10⁴, 10⁵ items, k = 16, next to the same through
// reference/retrieval.h query by query (double, one Retrieve per query). One thread.
//
// Two query distributions: `fresh` (queries drawn like the keys, independent of them) and `near`
// (each query a stored key plus N(0, 10⁻³) noise — the regime of Alg. 2 when the memory stores
// minibatch states, where ‖q‖² + ‖k‖² − 2 qᵀk cancels and phase 2 matters). Counters: `cand`
// = mean items rescored per query (phase 2), `allocs` = heap allocations per call after warm-up
// (malloc is counted in this executable; must be 0).
//
// TD3MnemoG/M:…/preset:… — what Mnemo-G (agents/mnemo/mnemo_g.h) adds to a whole TD3 update at
// Hopper sizes (obs 11, act 3, actor and critics 256-256, batch 256, CleanRL's TD3 settings: the
// same agent as td3_bench's TD3Update/hidden:256). Two identical agents, one plain and one with a
// MnemoG transform whose memory is full (M = 10³, 10⁴, 10⁵; warmed up by real updates storing the
// minibatch pairs), run policy_frequency = 2 updates each, alternately in every iteration, so a
// load that drifts during the run hits both alike. Counters: `td3_us` and `mnemo_us` = mean wall
// time of ONE update (the delayed actor step averaged in, as TD3Update reports it), `overhead` =
// mnemo_us / td3_us − 1 (Mnemo-G's share of a TD3 step; an environment step only adds to the
// denominator); `td3_cpu_us`, `mnemo_cpu_us`, `overhead_cpu` = the same in this thread's CPU time
// (what the wall time is on an idle machine; robust when other jobs share the cores), `allocs` =
// heap allocations per Mnemo-G update pair after warm-up (must be 0). preset 0 =
// MnemoGOptions::Default() with M replaced (its own M is 512), 1 = LiteralAlg2() with M replaced
// (mixed κ, softmax over ALL items, eq. 12's second critic evaluation).
//
// MnemoPiMinibatch/M:…/form:… — one Mnemo-π step for a whole PPO minibatch of B = 256 states
// (agents/mnemo/batched_alignment.h): retrieval of the top k = 16 by the mixed κ of eq. 19 with
// Alg. 3 line 15's weights, the history aggregate and the alignment, against a full distribution
// memory of M = 10³, 10⁴, 10⁵ items; queries are stored states plus N(0, 10⁻³) noise (a minibatch
// of the rollout the memory has just stored). form 0 = Gaussian (Hopper sizes d_s = 11, d_a = 3),
// barycentre + eq. 15 forward closed form (the default); 1 = the same with App. C's reverse root
// find; 2 = categorical (d_s = 8, n = 4, LunarLander sizes), p_hist + eq. 15's exact clip formula;
// 3 = categorical, Alg. 3's literal Sinkhorn fusion (ε = 0.1, log domain); 4 = Gaussian, Alg. 3's
// literal sample fusion (n = 64 samples per state, ε = 1). Counters: `allocs` = heap allocations
// per step after warm-up (must be 0), `kl` = mean KL(π^align ‖ π_θ).
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdlib>
#include <ctime>
#include <string>

#include "agents/buffers/replay_buffer.h"
#include "agents/mnemo/batched_alignment.h"
#include "agents/mnemo/batched_fusion.h"
#include "agents/mnemo/batched_retrieval.h"
#include "agents/mnemo/distribution_memory.h"
#include "agents/mnemo/gradient_memory.h"
#include "agents/mnemo/mnemo_g.h"
#include "agents/td3/td3.h"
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

// This thread's CPU time: unlike wall time, not inflated when other processes preempt it.
double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Args: M (memory capacity), preset (0 Default, 1 LiteralAlg2).
void BM_TD3MnemoG(benchmark::State& state) {
  using mnemo::agents::MnemoG;
  using mnemo::agents::MnemoGOptions;
  using mnemo::agents::ReplayBatch;
  using mnemo::agents::ReplayBuffer;
  using mnemo::agents::TD3;
  using mnemo::agents::TD3Options;
  constexpr int kObs = 11, kAct = 3;
  TD3Options o = TD3Options::CleanRLDefaults();  // 256-256, batch 256 (TD3Update/hidden:256)
  const Eigen::VectorXd low = Eigen::VectorXd::Constant(kAct, -1.0), high = -low;
  Rng init_plain(1), init_mnemo(1), rng_plain(2), rng_mnemo(2), data(3);
  TD3 plain(kObs, low, high, o, init_plain);
  TD3 with_memory(kObs, low, high, o, init_mnemo);
  MnemoGOptions mo = state.range(1) == 0 ? MnemoGOptions::Default() : MnemoGOptions::LiteralAlg2();
  mo.memory.capacity = static_cast<std::size_t>(state.range(0));
  mo.perturbation.t_max = 1e9;  // the literal preset's actor-update clock never runs out here
  MnemoG mnemo(kObs, kAct, o.batch_size, mo);
  ReplayBuffer rb(kObs, kAct, 10'000);
  for (int k = 0; k < 10'000; ++k) {
    const Eigen::VectorXd obs = Eigen::VectorXd::NullaryExpr(kObs, [&] { return data.Normal(); });
    const Eigen::VectorXd act =
        Eigen::VectorXd::NullaryExpr(kAct, [&] { return data.Uniform(-1.0, 1.0); });
    const Eigen::VectorXd next = Eigen::VectorXd::NullaryExpr(kObs, [&] { return data.Normal(); });
    rb.Add(obs, act, data.Normal(), next, data.Uniform01() < 0.01);
  }
  ReplayBatch batch(kObs, kAct, o.batch_size);
  // Warm up until the memory is full. Every iteration samples a fresh minibatch (outside the
  // timed part; both agents get the same one): with TD3Update's one fixed minibatch the memory
  // would fill with copies of its states, which is not the retrieval a run sees.
  for (int k = 0; k < 4 || mnemo.memory().size() < mnemo.memory().capacity(); ++k) {
    rb.Sample(data, batch);
    plain.Update(batch, rng_plain);
    with_memory.Update(batch, rng_mnemo, &mnemo);
  }
  double plain_s = 0.0, mnemo_s = 0.0, plain_cpu = 0.0, mnemo_cpu = 0.0;
  long pairs = 0;
  g_allocations = 0;
  for (auto _ : state) {
    rb.Sample(data, batch);
    const double cpu_start = ThreadCpuSeconds();
    auto start = std::chrono::steady_clock::now();
    for (int k = 0; k < o.policy_frequency; ++k)
      benchmark::DoNotOptimize(plain.Update(batch, rng_plain));
    auto mid = std::chrono::steady_clock::now();
    const double cpu_mid = ThreadCpuSeconds();
    g_counting = true;
    for (int k = 0; k < o.policy_frequency; ++k)
      benchmark::DoNotOptimize(with_memory.Update(batch, rng_mnemo, &mnemo));
    g_counting = false;
    auto end = std::chrono::steady_clock::now();
    const double cpu_end = ThreadCpuSeconds();
    benchmark::ClobberMemory();
    plain_cpu += cpu_mid - cpu_start;
    mnemo_cpu += cpu_end - cpu_mid;
    plain_s += std::chrono::duration<double>(mid - start).count();
    mnemo_s += std::chrono::duration<double>(end - mid).count();
    ++pairs;
  }
  const double updates = static_cast<double>(pairs) * o.policy_frequency;
  state.counters["td3_us"] = 1e6 * plain_s / updates;
  state.counters["mnemo_us"] = 1e6 * mnemo_s / updates;
  state.counters["overhead"] = mnemo_s / plain_s - 1.0;
  state.counters["td3_cpu_us"] = 1e6 * plain_cpu / updates;
  state.counters["mnemo_cpu_us"] = 1e6 * mnemo_cpu / updates;
  state.counters["overhead_cpu"] = mnemo_cpu / plain_cpu - 1.0;
  state.counters["allocs"] = static_cast<double>(g_allocations.load()) / static_cast<double>(pairs);
  state.counters["mem"] = static_cast<double>(mnemo.memory().size());
  state.counters["beta"] = mnemo.last_stats().mean_beta;
  state.SetLabel(state.range(1) == 0 ? "default" : "literal_alg2");
}
BENCHMARK(BM_TD3MnemoG)
    ->Name("TD3MnemoG")
    ->ArgNames({"M", "preset"})
    ->Args({512, 0})
    ->Args({1000, 0})
    ->Args({10000, 0})
    ->Args({100000, 0})
    ->Args({512, 1})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

void RetrievalArgs(benchmark::internal::Benchmark* b) {
  b->ArgNames({"M", "near", "kernel", "k"});
  for (int near : {0, 1})
    for (long m : {1000L, 10000L, 100000L}) b->Args({m, near, 0, kK});
  for (int kernel : {1, 2}) b->Args({10000L, 1, kernel, kK});
  for (long m : {512L, 1000L}) b->Args({m, 1, 1, kK});  // MnemoGOptions::Default()'s retrieval
  b->Args({1000L, 1, 0, 0});                            // k = all, the reference's default
}

BENCHMARK(BM_BatchedRetrieval)->Apply(RetrievalArgs)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReferenceRetrieval)->Apply(RetrievalArgs)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GateFusePerturb)->Unit(benchmark::kMicrosecond);

// Args: M, form (see the top of the file).
void BM_MnemoPiMinibatch(benchmark::State& state) {
  using mnemo::batched::DistributionMemory;
  using mnemo::batched::PolicyKind;
  const auto m = static_cast<Index>(state.range(0));
  const int form = static_cast<int>(state.range(1));
  const bool categorical = form == 2 || form == 3;
  const Index d_s = categorical ? 8 : kStateDim, d_a = categorical ? 4 : kActionDim;
  Rng rng(42);
  DistributionMemory memory(
      categorical ? PolicyKind::kCategorical : PolicyKind::kDiagGaussian, d_s, d_a,
      {.capacity = static_cast<std::size_t>(m), .eviction = mnemo::Eviction::kFifo, .seed = 0});
  const auto probabilities = [&](Index cols) {
    MatrixXf p = Gaussian(d_a, cols, 0.0, 1.0, rng).array().exp().matrix();
    for (Index b = 0; b < cols; ++b) p.col(b) /= p.col(b).sum();
    return p;
  };
  const MatrixXf states = Gaussian(d_s, m, 0.5, 1.0, rng);
  if (categorical) {
    memory.Insert(states, probabilities(m));
  } else {
    const MatrixXf mu = Gaussian(d_a, m, 0.0, 1.0, rng);
    const MatrixXf sd = Gaussian(d_a, m, -0.5, 0.3, rng).array().exp().matrix();
    memory.Insert(states, mu, sd);
  }
  MatrixXf queries(d_s, kBatch);
  for (Index b = 0; b < kBatch; ++b) {
    const auto slot = static_cast<Index>(rng.Below(static_cast<std::uint64_t>(m)));
    for (Index j = 0; j < d_s; ++j)
      queries(j, b) = memory.items().keys()(slot, j) + static_cast<float>(1e-3 * rng.Normal());
  }
  const MatrixXf mean_theta = Gaussian(d_a, kBatch, 0.0, 1.0, rng);
  const MatrixXf std_theta = Gaussian(d_a, kBatch, -0.5, 0.3, rng).array().exp().matrix();
  const MatrixXf probs_theta = probabilities(kBatch);
  mnemo::RetrievalOptions retrieval;  // mixed κ (eq. 19), Alg. 3 line 15's weights, top 16
  retrieval.weighting = mnemo::Weighting::kExpDistance;
  retrieval.k = kK;
  mnemo::batched::AlignmentOptions align;
  align.kl = form == 1 ? mnemo::ProxKL::kReverse : mnemo::ProxKL::kForward;
  mnemo::batched::SampleFusionOptions samples;
  samples.fusion.sinkhorn.epsilon = 1.0;
  mnemo::batched::RetrievalWorkspace rws;
  mnemo::batched::AlignmentWorkspace aws;
  mnemo::batched::HistoryBatch hist;
  mnemo::batched::AlignmentBatch out;
  Rng sampler(7);
  const auto step = [&] {
    mnemo::batched::RetrieveHistoryBatch(memory, queries, retrieval,
                                         mnemo::HistoryForm::kBarycenter, rws, hist);
    switch (form) {
      case 0:
      case 1:
        mnemo::batched::AlignGaussianBatch(hist, mean_theta, std_theta, align, aws, out);
        break;
      case 2:
        mnemo::batched::AlignCategoricalBatch(hist, probs_theta, align, aws, out);
        break;
      case 3:
        mnemo::batched::Alg3CategoricalFuseBatch(hist, probs_theta, {}, aws, out);
        break;
      default:
        mnemo::batched::Alg3GaussianSampleFuseBatch(hist, mean_theta, std_theta, samples, sampler,
                                                    aws, out);
    }
  };
  step();  // warm-up
  long calls = 0;
  g_allocations = 0;
  for (auto _ : state) {
    g_counting = true;
    step();
    g_counting = false;
    benchmark::DoNotOptimize(out.kl_align_theta.data());
    ++calls;
  }
  state.counters["allocs"] = static_cast<double>(g_allocations.load()) / static_cast<double>(calls);
  state.counters["kl"] = static_cast<double>(out.kl_align_theta.mean());
  static const char* const kNames[] = {"gaussian_forward", "gaussian_reverse", "categorical_prox",
                                       "categorical_alg3_literal", "gaussian_alg3_samples_literal"};
  state.SetLabel(kNames[form]);
}
BENCHMARK(BM_MnemoPiMinibatch)
    ->Name("MnemoPiMinibatch")
    ->ArgNames({"M", "form"})
    ->ArgsProduct({{1000, 10000, 100000}, {0, 1, 2, 3}})
    ->Args({1000, 4})
    ->Unit(benchmark::kMillisecond);

}  // namespace
