// The one matrix product of the networks: C = op(A) op(B) + β C on column-major float matrices
// (BLAS sgemm with α = 1 and β ∈ {0, 1}), where op(X) is X or Xᵀ.
//
// Every GEMM of a forward or backward pass goes through here, for two reasons:
//   * no heap allocation: Eigen's public product allocates its packing buffers with malloc when
//     they exceed EIGEN_STACK_ALLOCATION_LIMIT (128 KiB), which a 256×256×256 float product does
//     (kc·mc = 256·256 floats). Gemm packs into buffers owned by a GemmWorkspace, which grows once
//     per new shape and is then reused;
//   * one place to change the kernel for the whole of agents/nn.
//
// Paths (GemmPath), chosen once at run time, so that one portable x86-64 binary runs wide SIMD:
//   * eigen:  Eigen's blocked kernel (gebp) and GEMV, compiled for the baseline ISA of the build
//             (SSE2 without -march flags). The portable fallback; the only path off x86-64.
//   * avx2:   hand-written AVX2 + FMA kernels (gemm_kernels.h): 16×6 micro-kernel.
//   * avx512: hand-written AVX-512F kernels: 32×12 micro-kernel.
// The default is the widest path the CPU supports; the environment variable MNEMO_GEMM =
// eigen | avx2 | avx512 forces one (read at the first product; an unknown value, or a path this
// CPU cannot run, throws InvalidArgument naming MNEMO_GEMM and the value). Products with one row
// or one column of C (matrix–vector) take simple SIMD loops on the avx2 / avx512 paths and
// Eigen's GEMV on the eigen path.
//
// Reproducibility: each path forms every sum in an order fixed by the shape alone (no threads, no
// dependence on alignment or on earlier calls), so the same inputs on the same path give the same
// bits, call after call and run after run. Different paths round differently: the SIMD paths use
// fused multiply–adds and their own blocking, Eigen's SSE2 kernel separate multiplies and adds;
// results agree to within the usual float bound |Δ| <= ~k·ε·Σ_p |a_ip||b_pj| (ε = 2⁻²⁴), not
// bit for bit, so a training run is bit-reproducible on a machine for a fixed MNEMO_GEMM.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <string_view>
#include <vector>

namespace mnemo::nn {

enum class Trans { kNo, kYes };

enum class GemmPath { kEigen, kAvx2, kAvx512 };

// "eigen", "avx2", "avx512" (the MNEMO_GEMM spellings; for benchmark labels and training logs).
std::string_view GemmPathName(GemmPath path);
// Whether this binary and CPU can run `path` (eigen always can).
bool GemmPathSupported(GemmPath path);
// Every supported path, narrowest first (eigen first).
std::vector<GemmPath> SupportedGemmPaths();
// The path of MNEMO_GEMM's value: nullptr or "" → the widest supported path; "eigen", "avx2",
// "avx512" → that path if supported. Throws InvalidArgument naming MNEMO_GEMM and the value for an
// unknown name or an unsupported path.
GemmPath GemmPathFromEnvironmentValue(const char* value);
// The path Gemm(...) without a path argument uses: SetGemmPath's, else decided at the first call
// from MNEMO_GEMM (GemmPathFromEnvironmentValue(getenv("MNEMO_GEMM"))).
GemmPath ActiveGemmPath();
// Switches the active path for every later product (process-wide; benchmarks and tests).
// Throws InvalidArgument if the path is not supported.
void SetGemmPath(GemmPath path);

// Packing buffers for Gemm, sized for every supported path, 64-byte aligned.
class GemmWorkspace {
 public:
  // Sizes the buffers for an m×n×k product on any path (no-op when already large enough).
  void Reserve(Eigen::Index m, Eigen::Index n, Eigen::Index k);
  float* block_a() { return Aligned(block_a_); }
  float* block_b() { return Aligned(block_b_); }
  Eigen::Index capacity_a() const { return Capacity(block_a_); }
  Eigen::Index capacity_b() const { return Capacity(block_b_); }

 private:
  static constexpr std::size_t kAlignFloats = 16;  // 64 bytes
  static float* Aligned(std::vector<float>& v);
  static Eigen::Index Capacity(const std::vector<float>& v);
  static void Grow(std::vector<float>& v, std::size_t floats);
  std::vector<float> block_a_;
  std::vector<float> block_b_;
};

// C ← op(A) op(B) + β C with β ∈ {0, 1} (β = 0 overwrites C; NaNs in C do not survive), on the
// active path. Shapes are checked (MNEMO_CHECK): op(A) is m×k, op(B) is k×n, C is m×n. C must not
// alias A or B. Allocates only when the workspace grows (the first product of a new shape).
void Gemm(Trans trans_a,
          Trans trans_b,
          const Eigen::Ref<const Eigen::MatrixXf>& a,
          const Eigen::Ref<const Eigen::MatrixXf>& b,
          float beta,
          Eigen::Ref<Eigen::MatrixXf> c,
          GemmWorkspace& workspace);

// The same on an explicit path (tests and benchmarks compare paths in one process). Throws
// InvalidArgument if `path` is not supported.
void Gemm(GemmPath path,
          Trans trans_a,
          Trans trans_b,
          const Eigen::Ref<const Eigen::MatrixXf>& a,
          const Eigen::Ref<const Eigen::MatrixXf>& b,
          float beta,
          Eigen::Ref<Eigen::MatrixXf> c,
          GemmWorkspace& workspace);

}  // namespace mnemo::nn
