#include "agents/nn/gemm.h"

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "agents/nn/gemm_kernels.h"
#include "core/errors.h"

namespace mnemo::nn {
namespace {

using Eigen::Index;
using gemm_internal::Isa;

// Eigen's blocking descriptor, pointed at our buffers: kc, mc, nc as Eigen's own heuristic picks
// them for one thread, blockA / blockB preset so that the kernel never allocates.
class FixedBlocking : public Eigen::internal::level3_blocking<float, float> {
 public:
  FixedBlocking(Index m, Index n, Index k) {
    this->m_mc = m;
    this->m_nc = n;
    this->m_kc = k;
    Eigen::internal::computeProductBlockingSizes<float, float, 1>(this->m_kc, this->m_mc,
                                                                  this->m_nc, Index{1});
  }
  void Attach(float* a, float* b) {
    this->m_blockA = a;
    this->m_blockB = b;
  }
  Index size_a() const { return this->m_kc * this->m_mc; }
  Index size_b() const { return this->m_kc * this->m_nc; }
};

// C += op(A) op(B) through Eigen's sequential blocked product, storage orders fixed at compile
// time (a transposed column-major matrix is the same memory read row-major).
template <int kOrderA, int kOrderB>
void RunGebp(Index m,
             Index n,
             Index k,
             const float* a,
             Index lda,
             const float* b,
             Index ldb,
             float* c,
             Index ldc,
             FixedBlocking& blocking) {
  Eigen::internal::general_matrix_matrix_product<Index, float, kOrderA, false, float, kOrderB,
                                                 false, Eigen::ColMajor, 1>::run(m, n, k, a, lda, b,
                                                                                 ldb, c, 1, ldc,
                                                                                 1.0f, blocking);
}

// The eigen path: C = 0 (β = 0), then C += op(A) op(B), by GEMV or gebp.
void EigenGemm(bool ta,
               bool tb,
               const Eigen::Ref<const Eigen::MatrixXf>& a,
               const Eigen::Ref<const Eigen::MatrixXf>& b,
               float beta,
               Eigen::Ref<Eigen::MatrixXf>& c,
               GemmWorkspace& workspace) {
  const Index m = c.rows();
  const Index n = c.cols();
  const Index k = ta ? a.rows() : a.cols();
  if (beta == 0.0f) c.setZero();
  if (m == 1 || n == 1) {
    // A matrix–vector product: Eigen's GEMV (no packing buffers). (α is fixed at 1: Eigen's
    // GEMV evaluates a scaled row operand α·a into a heap temporary.)
    if (!ta && !tb) c.noalias() += a * b;
    if (ta && !tb) c.noalias() += a.transpose() * b;
    if (!ta && tb) c.noalias() += a * b.transpose();
    if (ta && tb) c.noalias() += a.transpose() * b.transpose();
    return;
  }
  FixedBlocking blocking(m, n, k);
  workspace.Reserve(m, n, k);
  blocking.Attach(workspace.block_a(), workspace.block_b());
  constexpr int kCol = Eigen::ColMajor;
  constexpr int kRow = Eigen::RowMajor;
  const float* pa = a.data();
  const float* pb = b.data();
  const Index lda = a.outerStride();
  const Index ldb = b.outerStride();
  if (!ta && !tb)
    RunGebp<kCol, kCol>(m, n, k, pa, lda, pb, ldb, c.data(), c.outerStride(), blocking);
  if (ta && !tb)
    RunGebp<kRow, kCol>(m, n, k, pa, lda, pb, ldb, c.data(), c.outerStride(), blocking);
  if (!ta && tb)
    RunGebp<kCol, kRow>(m, n, k, pa, lda, pb, ldb, c.data(), c.outerStride(), blocking);
  if (ta && tb) RunGebp<kRow, kRow>(m, n, k, pa, lda, pb, ldb, c.data(), c.outerStride(), blocking);
}

constexpr GemmPath kAllPaths[] = {GemmPath::kEigen, GemmPath::kAvx2, GemmPath::kAvx512};

GemmPath WidestSupported() {
  GemmPath widest = GemmPath::kEigen;
  for (GemmPath p : kAllPaths)
    if (GemmPathSupported(p)) widest = p;
  return widest;
}

constexpr int kUnset = -1;
std::atomic<int> g_active_path{kUnset};

}  // namespace

std::string_view GemmPathName(GemmPath path) {
  switch (path) {
    case GemmPath::kEigen:
      return "eigen";
    case GemmPath::kAvx2:
      return "avx2";
    case GemmPath::kAvx512:
      return "avx512";
  }
  return "unknown";
}

bool GemmPathSupported(GemmPath path) {
  static const bool avx2 = gemm_internal::CpuSupports(Isa::kAvx2);
  static const bool avx512 = gemm_internal::CpuSupports(Isa::kAvx512);
  switch (path) {
    case GemmPath::kEigen:
      return true;
    case GemmPath::kAvx2:
      return avx2;
    case GemmPath::kAvx512:
      return avx512;
  }
  return false;
}

std::vector<GemmPath> SupportedGemmPaths() {
  std::vector<GemmPath> paths;
  for (GemmPath p : kAllPaths)
    if (GemmPathSupported(p)) paths.push_back(p);
  return paths;
}

GemmPath GemmPathFromEnvironmentValue(const char* value) {
  if (value == nullptr || *value == '\0') return WidestSupported();
  const std::string_view name(value);
  for (GemmPath p : kAllPaths) {
    if (GemmPathName(p) != name) continue;
    if (!GemmPathSupported(p))
      ThrowInvalid(
          "MNEMO_GEMM", "this CPU (or build) cannot run the " + std::string(name) +
                            " GEMM kernels; supported here: " +
                            [] {
                              std::string s;
                              for (GemmPath q : SupportedGemmPaths())
                                s += (s.empty() ? "" : ", ") + std::string(GemmPathName(q));
                              return s;
                            }() +
                            " (got " + std::string(name) + ")");
    return p;
  }
  ThrowInvalid("MNEMO_GEMM", "unknown GEMM path, expected eigen, avx2 or avx512 (got \"" +
                                 std::string(name) + "\")");
}

GemmPath ActiveGemmPath() {
  int p = g_active_path.load(std::memory_order_acquire);
  if (p == kUnset) {
    // Throws (and stays unset, so the next call throws again) for a bad MNEMO_GEMM.
    static const GemmPath from_env = GemmPathFromEnvironmentValue(std::getenv("MNEMO_GEMM"));
    int expected = kUnset;
    g_active_path.compare_exchange_strong(expected, static_cast<int>(from_env),
                                          std::memory_order_acq_rel);
    p = g_active_path.load(std::memory_order_acquire);
  }
  return static_cast<GemmPath>(p);
}

void SetGemmPath(GemmPath path) {
  if (!GemmPathSupported(path))
    ThrowInvalid("GemmPath", "not supported by this CPU or build (got " +
                                 std::string(GemmPathName(path)) + ")");
  g_active_path.store(static_cast<int>(path), std::memory_order_release);
}

float* GemmWorkspace::Aligned(std::vector<float>& v) {
  if (v.empty()) return nullptr;
  const auto address = reinterpret_cast<std::uintptr_t>(v.data());
  const std::uintptr_t misalignment = address % (kAlignFloats * sizeof(float));
  const std::size_t skip =
      misalignment == 0 ? 0 : (kAlignFloats * sizeof(float) - misalignment) / sizeof(float);
  return v.data() + skip;
}

Index GemmWorkspace::Capacity(const std::vector<float>& v) {
  return v.size() < kAlignFloats ? 0 : static_cast<Index>(v.size() - kAlignFloats);
}

void GemmWorkspace::Grow(std::vector<float>& v, std::size_t floats) {
  // kAlignFloats of slack: the aligned start skips at most kAlignFloats − 1 (vector<float> is at
  // least 4-byte aligned).
  if (Capacity(v) < static_cast<Index>(floats)) v.assign(floats + kAlignFloats, 0.0f);
}

void GemmWorkspace::Reserve(Index m, Index n, Index k) {
  std::size_t need_a = 0;
  std::size_t need_b = 0;
  if (m > 1 && n > 1) {
    const FixedBlocking eigen(m, n, k);
    need_a = static_cast<std::size_t>(eigen.size_a());
    need_b = static_cast<std::size_t>(eigen.size_b());
  }
  for (GemmPath path : {GemmPath::kAvx2, GemmPath::kAvx512}) {
    if (!GemmPathSupported(path) || m < 1 || n < 1 || k < 1) continue;
    const Isa isa = path == GemmPath::kAvx512 ? Isa::kAvx512 : Isa::kAvx2;
    const gemm_internal::Blocking blk = gemm_internal::ChooseBlocking(isa, m, n, k);
    need_a = std::max(need_a, blk.pack_a_floats());
    need_b = std::max({need_b, blk.pack_b_floats(), static_cast<std::size_t>(k)});  // GEMV copy
  }
  Grow(block_a_, need_a);
  Grow(block_b_, need_b);
}

void Gemm(Trans trans_a,
          Trans trans_b,
          const Eigen::Ref<const Eigen::MatrixXf>& a,
          const Eigen::Ref<const Eigen::MatrixXf>& b,
          float beta,
          Eigen::Ref<Eigen::MatrixXf> c,
          GemmWorkspace& workspace) {
  Gemm(ActiveGemmPath(), trans_a, trans_b, a, b, beta, c, workspace);
}

void Gemm(GemmPath path,
          Trans trans_a,
          Trans trans_b,
          const Eigen::Ref<const Eigen::MatrixXf>& a,
          const Eigen::Ref<const Eigen::MatrixXf>& b,
          float beta,
          Eigen::Ref<Eigen::MatrixXf> c,
          GemmWorkspace& workspace) {
  const bool ta = trans_a == Trans::kYes;
  const bool tb = trans_b == Trans::kYes;
  const Index m = ta ? a.cols() : a.rows();
  const Index k = ta ? a.rows() : a.cols();
  const Index n = tb ? b.rows() : b.cols();
  MNEMO_CHECK((tb ? b.cols() : b.rows()) == k) << "Gemm: inner sizes differ";
  MNEMO_CHECK(c.rows() == m && c.cols() == n) << "Gemm: C is not m×n";
  MNEMO_CHECK(beta == 0.0f || beta == 1.0f) << "Gemm: beta must be 0 or 1";
  if (path != GemmPath::kEigen && !GemmPathSupported(path))
    ThrowInvalid("GemmPath", "not supported by this CPU or build (got " +
                                 std::string(GemmPathName(path)) + ")");

  if (m == 0 || n == 0) return;
  if (k == 0) {  // C = β C
    if (beta == 0.0f) c.setZero();
    return;
  }
  if (path == GemmPath::kEigen) return EigenGemm(ta, tb, a, b, beta, c, workspace);

  workspace.Reserve(m, n, k);
  gemm_internal::GemmArgs args;
  args.trans_a = ta;
  args.trans_b = tb;
  args.m = m;
  args.n = n;
  args.k = k;
  args.a = a.data();
  args.lda = a.outerStride();
  args.b = b.data();
  args.ldb = b.outerStride();
  args.accumulate = beta != 0.0f;
  args.c = c.data();
  args.ldc = c.outerStride();
  if (path == GemmPath::kAvx512)
    gemm_internal::GemmAvx512(args, workspace.block_a(), workspace.block_b());
  else
    gemm_internal::GemmAvx2(args, workspace.block_a(), workspace.block_b());
}

}  // namespace mnemo::nn
