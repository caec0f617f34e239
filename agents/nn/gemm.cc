#include "agents/nn/gemm.h"

#include "core/errors.h"

namespace mnemo::nn {
namespace {

using Eigen::Index;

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

}  // namespace

void GemmWorkspace::Reserve(Index m, Index n, Index k) {
  const FixedBlocking blocking(m, n, k);
  if (block_a_.size() < blocking.size_a()) block_a_.resize(blocking.size_a());
  if (block_b_.size() < blocking.size_b()) block_b_.resize(blocking.size_b());
}

void Gemm(Trans trans_a,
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

  if (beta == 0.0f) c.setZero();  // C = 0, then C += op(A) op(B)
  if (m == 0 || n == 0 || k == 0) return;

  if (m == 1 || n == 1) {
    // A matrix–vector product: Eigen's GEMV (no packing buffers).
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

}  // namespace mnemo::nn
