// The one matrix product of the networks: C = op(A) op(B) + β C on column-major float matrices
// (BLAS sgemm with α = 1 and β ∈ {0, 1}), where op(X) is X or Xᵀ.
//
// Every GEMM of a forward or backward pass goes through here, for two reasons:
//   * no heap allocation: Eigen's public product allocates its packing buffers with malloc when
//     they exceed EIGEN_STACK_ALLOCATION_LIMIT (128 KiB), which a 256×256×256 float product does
//     (kc·mc = 256·256 floats). Gemm calls the same blocked kernel (Eigen's gebp) with packing
//     buffers owned by a GemmWorkspace, which grows once per new shape and is then reused;
//   * one place to change the kernel (a BLAS, a wider-SIMD build) for the whole of agents/nn.
// Products with one row or one column of C are matrix–vector products and go to Eigen's GEMV,
// which needs no packing buffer. (α is fixed at 1: Eigen's GEMV evaluates a scaled row operand
// α·a into a heap temporary.)
#pragma once

#include <Eigen/Core>

namespace mnemo::nn {

enum class Trans { kNo, kYes };

// Packing buffers for Gemm: the blocks of op(A) and op(B) that Eigen's kernel packs.
class GemmWorkspace {
 public:
  // Sizes the buffers for an m×n×k product (no-op when they are already large enough).
  void Reserve(Eigen::Index m, Eigen::Index n, Eigen::Index k);
  float* block_a() { return block_a_.data(); }
  float* block_b() { return block_b_.data(); }
  Eigen::Index capacity_a() const { return block_a_.size(); }
  Eigen::Index capacity_b() const { return block_b_.size(); }

 private:
  Eigen::VectorXf block_a_;
  Eigen::VectorXf block_b_;
};

// C ← op(A) op(B) + β C with β ∈ {0, 1} (β = 0 overwrites C; NaNs in C do not survive).
// Shapes are checked (MNEMO_CHECK): op(A) is m×k, op(B) is k×n, C is m×n. C must not alias A or B.
void Gemm(Trans trans_a,
          Trans trans_b,
          const Eigen::Ref<const Eigen::MatrixXf>& a,
          const Eigen::Ref<const Eigen::MatrixXf>& b,
          float beta,
          Eigen::Ref<Eigen::MatrixXf> c,
          GemmWorkspace& workspace);

}  // namespace mnemo::nn
