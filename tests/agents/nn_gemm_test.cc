// agents/nn/gemm: C = op(A) op(B) + β C against a plain triple loop in double, for every
// transpose combination, β ∈ {0, 1}, and random shapes from 1 to past Eigen's blocking sizes.
#include <gtest/gtest.h>

#include <limits>

#include "agents/nn/gemm.h"
#include "core/rng.h"

namespace mnemo::nn {
namespace {

Eigen::MatrixXf RandomMatrix(Eigen::Index rows, Eigen::Index cols, Rng& rng) {
  Eigen::MatrixXf m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.Uniform(-1, 1));
  return m;
}

void CheckOne(Eigen::Index m,
              Eigen::Index n,
              Eigen::Index k,
              Trans ta,
              Trans tb,
              float beta,
              Rng& rng,
              GemmWorkspace& ws) {
  const bool at = ta == Trans::kYes;
  const bool bt = tb == Trans::kYes;
  const Eigen::MatrixXf a = at ? RandomMatrix(k, m, rng) : RandomMatrix(m, k, rng);
  const Eigen::MatrixXf b = bt ? RandomMatrix(n, k, rng) : RandomMatrix(k, n, rng);
  Eigen::MatrixXf c = RandomMatrix(m, n, rng);
  if (beta == 0.0f) c(0, 0) = std::numeric_limits<float>::quiet_NaN();  // β = 0 overwrites
  const Eigen::MatrixXf c0 = c;
  Gemm(ta, tb, a, b, beta, c, ws);
  for (Eigen::Index i = 0; i < m; ++i)
    for (Eigen::Index j = 0; j < n; ++j) {
      double sum = 0.0;  // Σ_p op(A)_ip op(B)_pj
      for (Eigen::Index p = 0; p < k; ++p)
        sum += double(at ? a(p, i) : a(i, p)) * double(bt ? b(j, p) : b(p, j));
      const double expected = sum + (beta == 0.0f ? 0.0 : double(c0(i, j)));
      // float accumulation of k terms of size <= 1: error <= k·ε roughly
      ASSERT_NEAR(c(i, j), expected, 1e-6 * (k + 2) * 4)
          << m << "×" << n << "×" << k << " ta=" << at << " tb=" << bt << " beta=" << beta;
    }
}

TEST(Gemm, MatchesTripleLoopForEveryTransposeAndRandomShapes) {
  Rng rng(42);
  GemmWorkspace ws;
  for (int trial = 0; trial < 60; ++trial) {
    const Eigen::Index m = 1 + static_cast<Eigen::Index>(rng.Below(40));
    const Eigen::Index n = 1 + static_cast<Eigen::Index>(rng.Below(40));
    const Eigen::Index k = 1 + static_cast<Eigen::Index>(rng.Below(40));
    for (Trans ta : {Trans::kNo, Trans::kYes})
      for (Trans tb : {Trans::kNo, Trans::kYes})
        for (float beta : {0.0f, 1.0f}) CheckOne(m, n, k, ta, tb, beta, rng, ws);
  }
}

TEST(Gemm, LargeShapesSpanSeveralCacheBlocks) {
  // k = 700 exceeds Eigen's kc for a 48 KiB L1, and m = 300 its mc: several panels each way.
  Rng rng(43);
  GemmWorkspace ws;
  for (Trans ta : {Trans::kNo, Trans::kYes})
    for (Trans tb : {Trans::kNo, Trans::kYes}) CheckOne(300, 67, 700, ta, tb, 1.0f, rng, ws);
  CheckOne(256, 256, 256, Trans::kNo, Trans::kNo, 0.0f, rng, ws);
  CheckOne(1, 256, 256, Trans::kNo, Trans::kNo, 0.0f, rng, ws);  // GEMV paths
  CheckOne(256, 1, 256, Trans::kYes, Trans::kNo, 1.0f, rng, ws);
}

TEST(Gemm, EmptyInnerDimensionScalesByBeta) {
  GemmWorkspace ws;
  Eigen::MatrixXf a(3, 0), b(0, 2);
  Eigen::MatrixXf c = Eigen::MatrixXf::Constant(3, 2, 5.0f);
  Gemm(Trans::kNo, Trans::kNo, a, b, 1.0f, c, ws);
  EXPECT_TRUE((c.array() == 5.0f).all());
  Gemm(Trans::kNo, Trans::kNo, a, b, 0.0f, c, ws);
  EXPECT_TRUE((c.array() == 0.0f).all());
}

}  // namespace
}  // namespace mnemo::nn
