// Layer normalisation (Ba, Kiros & Hinton 2016, "Layer Normalization", eq. 4), as
// torch.nn.LayerNorm(d, eps = 1e-5, elementwise_affine = True) computes it over the features of
// each sample. Minibatches are column-major, features × batch (layers.h), so a sample is a column
// x ∈ ℝᵈ:
//   μ = (1/d) Σ_k x_k,   σ² = (1/d) Σ_k (x_k − μ)²          (torch's biased variance)
//   r = 1/√(σ² + ε),     x̂ = (x − μ) r,     y = γ ⊙ x̂ + β    (γ = weight, β = bias)
// Backward for g = dL/dy:
//   dL/dγ = Σ_cols g ⊙ x̂,   dL/dβ = Σ_cols g,
//   dL/dx = r (ĝ − mean(ĝ) − x̂ mean(ĝ ⊙ x̂)),   ĝ = γ ⊙ g   (means over the d features)
// torch initialises γ = 1, β = 0 (LayerNormInit). The column sums are accumulated in double and
// the results rounded to float; the MAPPO networks (agents/mappo/networks.h) use it after the
// input and after every hidden activation (specs/mpe-mappo.md §B2).
#pragma once

#include <Eigen/Core>

namespace mnemo::nn {

inline constexpr float kLayerNormEps = 1e-5f;  // torch.nn.LayerNorm's default ε

// γ ← 1, β ← 0 (torch's reset_parameters).
void LayerNormInit(Eigen::Ref<Eigen::VectorXf> gamma, Eigen::Ref<Eigen::VectorXf> beta);

// y = γ ⊙ x̂ + β per column of x (d × B); keeps x̂ (d × B) and r (B) for the backward pass.
// Shapes are MNEMO_CHECKed; y may alias x (x̂ must not).
void LayerNormForward(const Eigen::Ref<const Eigen::MatrixXf>& x,
                      const Eigen::Ref<const Eigen::VectorXf>& gamma,
                      const Eigen::Ref<const Eigen::VectorXf>& beta,
                      float eps,
                      Eigen::Ref<Eigen::MatrixXf> x_hat,
                      Eigen::Ref<Eigen::VectorXf> inv_std,
                      Eigen::Ref<Eigen::MatrixXf> y);

// From g = dL/dy (d × B) and the forward pass's x̂ and r: dL/dγ, dL/dβ (overwritten, or added to
// when `accumulate`) and dL/dx (d × B). dx may alias g.
void LayerNormBackward(const Eigen::Ref<const Eigen::MatrixXf>& g,
                       const Eigen::Ref<const Eigen::MatrixXf>& x_hat,
                       const Eigen::Ref<const Eigen::VectorXf>& inv_std,
                       const Eigen::Ref<const Eigen::VectorXf>& gamma,
                       bool accumulate,
                       Eigen::Ref<Eigen::VectorXf> dgamma,
                       Eigen::Ref<Eigen::VectorXf> dbeta,
                       Eigen::Ref<Eigen::MatrixXf> dx);

}  // namespace mnemo::nn
