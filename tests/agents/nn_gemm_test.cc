// agents/nn/gemm: C = op(A) op(B) + β C on every GEMM path this machine runs (eigen, avx2,
// avx512), against a triple loop in double, for every transpose combination, β = 0 over a C full
// of NaN, β = 1, strided operands, and shapes from 1 to past every cache block of the SIMD kernels.
//
// Error bound: the inputs are floats, so every product a_ip·b_pj is exact in double and the
// reference's own error is at most γ_k(2⁻⁵³)·Σ|a||b|, negligible. A float evaluation of
// s = c0 + Σ_{p<k} a_ip b_pj in ANY order, with or without fused multiply–adds, has
// |ŝ − s| <= γ_{k+1} (|c0| + Σ_p |a_ip||b_pj|), γ_n = n u / (1 − n u), u = 2⁻²⁴ (Higham, Accuracy
// and Stability of Numerical Algorithms, 2nd ed., §3.1 and Lemma 3.1; each term passes through at
// most k + 1 roundings). That is the bound asserted, per entry.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "agents/nn/gemm.h"
#include "agents/nn/gemm_kernels.h"
#include "core/errors.h"
#include "core/rng.h"

namespace mnemo::nn {
namespace {

using Eigen::Index;
using Eigen::MatrixXf;

constexpr double kUnitRoundoff = 0x1p-24;

double Gamma(double n, double u) {
  return n * u / (1.0 - n * u);
}

MatrixXf RandomMatrix(Index rows, Index cols, Rng& rng) {
  MatrixXf m(rows, cols);
  for (Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.Uniform(-1, 1));
  return m;
}

std::string Describe(GemmPath path, Index m, Index n, Index k, bool ta, bool tb, float beta) {
  return std::string(GemmPathName(path)) + " " + std::to_string(m) + "×" + std::to_string(n) + "×" +
         std::to_string(k) + " ta=" + std::to_string(ta) + " tb=" + std::to_string(tb) +
         " beta=" + std::to_string(static_cast<int>(beta));
}

// Runs one product on `path` and checks every entry against the double reference with the bound
// above. With `padding` > 0 the operands are blocks of larger matrices (outer strides larger than
// the row counts), and the entries of C's parent outside the block must come out untouched.
void CheckOne(GemmPath path,
              Index m,
              Index n,
              Index k,
              Trans ta,
              Trans tb,
              float beta,
              Rng& rng,
              GemmWorkspace& ws,
              Index padding = 0) {
  const bool at = ta == Trans::kYes;
  const bool bt = tb == Trans::kYes;
  const Index a_rows = at ? k : m, a_cols = at ? m : k;
  const Index b_rows = bt ? n : k, b_cols = bt ? k : n;
  const MatrixXf a_parent = RandomMatrix(a_rows + padding, a_cols + 1, rng);
  const MatrixXf b_parent = RandomMatrix(b_rows + padding, b_cols + 1, rng);
  const auto a = a_parent.block(padding / 2, 1, a_rows, a_cols);
  const auto b = b_parent.block(padding / 2, 1, b_rows, b_cols);
  constexpr float kSentinel = 12345.0f;
  MatrixXf c_parent = MatrixXf::Constant(m + padding, n + 2, kSentinel);
  auto c = c_parent.block(padding / 2, 1, m, n);
  if (beta == 0.0f)
    c.setConstant(std::numeric_limits<float>::quiet_NaN());  // β = 0 must overwrite garbage
  else
    c = RandomMatrix(m, n, rng);
  const MatrixXf c0 = c;

  Gemm(path, ta, tb, a, b, beta, c, ws);

  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < m; ++i) {
      double sum = 0.0;      // Σ_p op(A)_ip op(B)_pj
      double abs_sum = 0.0;  // Σ_p |op(A)_ip op(B)_pj|
      for (Index p = 0; p < k; ++p) {
        const double t = double(at ? a(p, i) : a(i, p)) * double(bt ? b(j, p) : b(p, j));
        sum += t;
        abs_sum += std::abs(t);
      }
      const double c_old = beta == 0.0f ? 0.0 : double(c0(i, j));
      const double expected = sum + c_old;
      const double magnitude = abs_sum + std::abs(c_old);
      const double bound = Gamma(double(k + 1), kUnitRoundoff) * magnitude +
                           Gamma(double(k + 1), 0x1p-53) * magnitude;
      ASSERT_TRUE(std::isfinite(c(i, j))) << Describe(path, m, n, k, at, bt, beta);
      ASSERT_LE(std::abs(double(c(i, j)) - expected), bound)
          << Describe(path, m, n, k, at, bt, beta) << " at (" << i << ", " << j << ")";
    }
  for (Index j = 0; j < c_parent.cols(); ++j)
    for (Index i = 0; i < c_parent.rows(); ++i) {
      const bool inside = i >= padding / 2 && i < padding / 2 + m && j >= 1 && j < 1 + n;
      if (!inside) {
        ASSERT_EQ(c_parent(i, j), kSentinel)
            << Describe(path, m, n, k, at, bt, beta) << ": wrote outside C at (" << i << ", " << j
            << ") of the parent";
      }
    }
}

void CheckAllTransposes(
    GemmPath path, Index m, Index n, Index k, Rng& rng, GemmWorkspace& ws, Index padding = 0) {
  for (Trans ta : {Trans::kNo, Trans::kYes})
    for (Trans tb : {Trans::kNo, Trans::kYes})
      for (float beta : {0.0f, 1.0f}) CheckOne(path, m, n, k, ta, tb, beta, rng, ws, padding);
}

TEST(Gemm, EveryPathMatchesTripleLoopOnRandomSmallShapes) {
  for (GemmPath path : SupportedGemmPaths()) {
    Rng rng(42);
    GemmWorkspace ws;
    for (int trial = 0; trial < 40; ++trial) {
      // 1 included; odd sizes; past the AVX-512 tile (32×12) and the AVX2 tile (16×6)
      const Index m = 1 + static_cast<Index>(rng.Below(70));
      const Index n = 1 + static_cast<Index>(rng.Below(40));
      const Index k = 1 + static_cast<Index>(rng.Below(40));
      CheckAllTransposes(path, m, n, k, rng, ws, /*padding=*/trial % 2 == 0 ? 0 : 3);
    }
  }
}

TEST(Gemm, EveryPathMatchesTripleLoopOnMatrixVectorShapes) {
  for (GemmPath path : SupportedGemmPaths()) {
    Rng rng(44);
    GemmWorkspace ws;
    for (Index len : {Index{1}, Index{7}, Index{16}, Index{33}, Index{256}, Index{301}}) {
      for (Index k : {Index{1}, Index{5}, Index{64}, Index{129}}) {
        CheckAllTransposes(path, 1, len, k, rng, ws, /*padding=*/len % 2 == 0 ? 0 : 4);  // m = 1
        CheckAllTransposes(path, len, 1, k, rng, ws, /*padding=*/len % 2 == 0 ? 4 : 0);  // n = 1
      }
    }
  }
}

TEST(Gemm, SimdPathsMatchTripleLoopAroundTheirBlockingBoundaries) {
  // Shapes one below, at and one above each micro-tile and cache block of the kernel, as the
  // kernel itself reports its blocking (so the test follows a change of the constants).
  using gemm_internal::Isa;
  for (GemmPath path : SupportedGemmPaths()) {
    if (path == GemmPath::kEigen) continue;
    const Isa isa = path == GemmPath::kAvx512 ? Isa::kAvx512 : Isa::kAvx2;
    Rng rng(45);
    GemmWorkspace ws;
    const gemm_internal::Blocking tile = gemm_internal::ChooseBlocking(isa, 1000, 1000, 100);
    for (Index m : {tile.mr - 1, tile.mr, tile.mr + 1, 2 * tile.mr + 3})
      for (Index n : {tile.nr - 1, tile.nr, tile.nr + 1, 2 * tile.nr + 1})
        CheckAllTransposes(path, m, n, 1 + static_cast<Index>(rng.Below(20)), rng, ws, 2);
    // kc: the inner dimension splits past its maximum (first block stores, the next accumulate).
    const Index kc_max = gemm_internal::kMaxKc;
    for (Index k : {kc_max, kc_max + 1}) {
      const Index kc = gemm_internal::ChooseBlocking(isa, 40, 20, k).kc;
      if (k == kc_max) {
        ASSERT_EQ(kc, k);  // one block
      } else {
        ASSERT_LT(kc, k);  // split
      }
      CheckAllTransposes(path, 2 * tile.mr + 1, tile.nr + 1, k, rng, ws, 1);
    }
    // mc: a k = 256 product splits its rows into blocks of mc.
    const Index mc = gemm_internal::ChooseBlocking(isa, 100000, 50, 256).mc;
    ASSERT_LT(mc, 1000);
    for (Index m : {mc, mc + 1}) {
      CheckOne(path, m, tile.nr + 2, 256, Trans::kNo, Trans::kNo, 1.0f, rng, ws);
      CheckOne(path, m, tile.nr + 2, 256, Trans::kYes, Trans::kYes, 0.0f, rng, ws);
    }
    // nc: a k = 384 product splits its columns into panels of nc.
    const Index nc = gemm_internal::ChooseBlocking(isa, 50, 100000, 384).nc;
    ASSERT_LT(nc, 2000);
    for (Index n : {nc, nc + 1}) {
      CheckOne(path, 9, n, 384, Trans::kNo, Trans::kNo, 0.0f, rng, ws);
      CheckOne(path, 9, n, 384, Trans::kYes, Trans::kYes, 1.0f, rng, ws);
    }
  }
}

TEST(Gemm, EveryPathMatchesTripleLoopOnNetworkShapes) {
  // The products of a 256-256 critic on a batch of 256 (layers.cc): forward W X, dW = δ Xᵀ,
  // dX = Wᵀ δ, with the input layer (14 wide) and the output layer (1 wide, k = 1 for its dX).
  for (GemmPath path : SupportedGemmPaths()) {
    Rng rng(43);
    GemmWorkspace ws;
    CheckOne(path, 256, 256, 256, Trans::kNo, Trans::kNo, 1.0f, rng, ws);
    CheckOne(path, 256, 256, 256, Trans::kNo, Trans::kYes, 0.0f, rng, ws);
    CheckOne(path, 256, 256, 256, Trans::kYes, Trans::kNo, 0.0f, rng, ws);
    CheckOne(path, 256, 256, 14, Trans::kNo, Trans::kNo, 1.0f, rng, ws);
    CheckOne(path, 256, 14, 256, Trans::kNo, Trans::kYes, 1.0f, rng, ws);
    CheckOne(path, 14, 256, 256, Trans::kYes, Trans::kNo, 0.0f, rng, ws);
    CheckOne(path, 256, 256, 1, Trans::kYes, Trans::kNo, 0.0f, rng, ws);
    CheckOne(path, 300, 67, 700, Trans::kYes, Trans::kNo, 1.0f, rng, ws);  // several kc blocks
  }
}

TEST(Gemm, EveryPathIsBitwiseDeterministic) {
  // Same inputs, same path ⇒ same bits, with a fresh or a reused (larger) workspace.
  Rng rng(46);
  const MatrixXf a = RandomMatrix(300, 257, rng);
  const MatrixXf b = RandomMatrix(257, 129, rng);
  for (GemmPath path : SupportedGemmPaths()) {
    GemmWorkspace ws1, ws2;
    ws2.Reserve(1000, 1000, 1000);
    MatrixXf c1(300, 129), c2(300, 129);
    Gemm(path, Trans::kNo, Trans::kNo, a, b, 0.0f, c1, ws1);
    Gemm(path, Trans::kNo, Trans::kNo, a, b, 0.0f, c2, ws2);
    EXPECT_EQ(std::memcmp(c1.data(), c2.data(), sizeof(float) * c1.size()), 0)
        << GemmPathName(path);
    Gemm(path, Trans::kNo, Trans::kNo, a, b, 0.0f, c2, ws1);
    EXPECT_EQ(std::memcmp(c1.data(), c2.data(), sizeof(float) * c1.size()), 0)
        << GemmPathName(path);
  }
}

TEST(Gemm, EmptyInnerDimensionScalesByBeta) {
  for (GemmPath path : SupportedGemmPaths()) {
    GemmWorkspace ws;
    MatrixXf a(3, 0), b(0, 2);
    MatrixXf c = MatrixXf::Constant(3, 2, 5.0f);
    Gemm(path, Trans::kNo, Trans::kNo, a, b, 1.0f, c, ws);
    EXPECT_TRUE((c.array() == 5.0f).all()) << GemmPathName(path);
    c(1, 1) = std::numeric_limits<float>::quiet_NaN();
    Gemm(path, Trans::kNo, Trans::kNo, a, b, 0.0f, c, ws);
    EXPECT_TRUE((c.array() == 0.0f).all()) << GemmPathName(path);
  }
}

TEST(Gemm, SimdPathsDoNotGrowAReservedWorkspace) {
  // Reserve(m, n, k) covers every path, so that switching paths never allocates.
  for (GemmPath path : SupportedGemmPaths()) {
    Rng rng(47);
    GemmWorkspace ws;
    ws.Reserve(256, 256, 256);
    const Index cap_a = ws.capacity_a(), cap_b = ws.capacity_b();
    const float* block_a = ws.block_a();
    const MatrixXf a = RandomMatrix(256, 256, rng);
    MatrixXf c(256, 256);
    for (Trans ta : {Trans::kNo, Trans::kYes})
      for (Trans tb : {Trans::kNo, Trans::kYes}) Gemm(path, ta, tb, a, a, 0.0f, c, ws);
    EXPECT_EQ(ws.capacity_a(), cap_a) << GemmPathName(path);
    EXPECT_EQ(ws.capacity_b(), cap_b) << GemmPathName(path);
    EXPECT_EQ(ws.block_a(), block_a) << GemmPathName(path);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(ws.block_a()) % 64, 0u);
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(ws.block_b()) % 64, 0u);
  }
}

TEST(GemmPaths, NamesRoundTripThroughTheEnvironmentValue) {
  ASSERT_FALSE(SupportedGemmPaths().empty());
  EXPECT_EQ(SupportedGemmPaths().front(), GemmPath::kEigen);
  for (GemmPath path : SupportedGemmPaths()) {
    const std::string name(GemmPathName(path));
    EXPECT_EQ(GemmPathFromEnvironmentValue(name.c_str()), path) << name;
  }
  // Unset or empty: the widest supported path.
  EXPECT_EQ(GemmPathFromEnvironmentValue(nullptr), SupportedGemmPaths().back());
  EXPECT_EQ(GemmPathFromEnvironmentValue(""), SupportedGemmPaths().back());
}

TEST(GemmPaths, UnknownOrUnsupportedValueIsRefusedNamingTheVariable) {
  try {
    GemmPathFromEnvironmentValue("avx1024");
    FAIL() << "accepted MNEMO_GEMM=avx1024";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("MNEMO_GEMM"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("avx1024"), std::string::npos) << e.what();
  }
  EXPECT_THROW(GemmPathFromEnvironmentValue("AVX2"), InvalidArgument);  // names are lower case
  for (GemmPath path : {GemmPath::kAvx2, GemmPath::kAvx512}) {
    if (GemmPathSupported(path)) continue;  // only a CPU without it can refuse it
    const std::string name(GemmPathName(path));
    try {
      GemmPathFromEnvironmentValue(name.c_str());
      FAIL() << "accepted MNEMO_GEMM=" << name << " on a CPU without it";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("MNEMO_GEMM"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

TEST(GemmPaths, ActivePathFollowsTheEnvironment) {
  // The suite runs once per path under MNEMO_GEMM=... (tests/CMakeLists.txt): the variable must
  // reach the networks' products.
  const char* value = std::getenv("MNEMO_GEMM");
  EXPECT_EQ(ActiveGemmPath(), GemmPathFromEnvironmentValue(value))
      << "MNEMO_GEMM=" << (value ? value : "(unset)");
}

TEST(GemmPaths, SetGemmPathSwitchesTheDefaultProduct) {
  const GemmPath before = ActiveGemmPath();
  Rng rng(48);
  const MatrixXf a = RandomMatrix(40, 30, rng);
  const MatrixXf b = RandomMatrix(30, 20, rng);
  for (GemmPath path : SupportedGemmPaths()) {
    SetGemmPath(path);
    EXPECT_EQ(ActiveGemmPath(), path);
    GemmWorkspace ws;
    MatrixXf implicit(40, 20), explicit_path(40, 20);
    Gemm(Trans::kNo, Trans::kNo, a, b, 0.0f, implicit, ws);
    Gemm(path, Trans::kNo, Trans::kNo, a, b, 0.0f, explicit_path, ws);
    EXPECT_EQ(std::memcmp(implicit.data(), explicit_path.data(), sizeof(float) * 800), 0)
        << GemmPathName(path);
  }
  SetGemmPath(before);
}

}  // namespace
}  // namespace mnemo::nn
