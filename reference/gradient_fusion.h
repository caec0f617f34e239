// The fused action-gradient of Mnemo-G. The paper gives two incompatible forms (see
// proofs_notes/fusion-forms.md), both implemented here as named options:
//
//   kRecursive (eq. 9, Alg. 2 line 14):  ∇_t^all = β_t ∇_{t−1}^all + (1 − β_t) ∇_t,  ∇_0^all := 0.
//       The retrieved ∇_t^hist enters only through the gate β_t; the history that is blended in
//       is the previous fused direction, an exponential moving average across updates.
//   kConvex (App. B, d_t = (1 − β) ĝ_t + β ḡ_t; App. E eq. 45, h^all = (1 − λ) h + λ h^hist):
//       ∇_t^all = (1 − β_t) ∇_t + β_t ∇_t^hist.
//       The retrieved direction itself is blended in; this is the form the theory (B.1–B.3)
//       analyses.
//
// β_t is the adaptive gate of eq. 10 (adaptive_gate.h) unless a fixed β ∈ [0, 1] is given; a
// fixed β is used as is (eq. 10's clip to [ε, 1 − ε] does not apply), so β = 1 with kRecursive
// freezes ∇^all at ∇_{t−1}^all.
// Default form: kRecursive, because it is the main text's eq. 9 and Alg. 2's.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string_view>

namespace mnemo {

enum class FusionForm { kRecursive, kConvex };

// Provenance of the defaults: the forms are the paper's; it gives no value for α or ε of eq. 10.
struct GradientFusionOptions {
  /// eq. 9 or App. B/E. Default kRecursive: from the paper (the main text's eq. 9, Alg. 2 line 14).
  FusionForm form = FusionForm::kRecursive;
  /// α, gate sharpness of eq. 10. Default 1: ours (σ of the plain stabilised cosine); the paper
  /// gives no value.
  double alpha = 1.0;
  /// ε of eq. 10, in (0, 1/2). Default 1e-8: ours (a stabiliser that leaves the clip range
  /// [ε, 1 − ε] essentially [0, 1]); the paper gives no value.
  double eps = 1e-8;
  /// A fixed β ∈ [0, 1] in place of eq. 10. Default: none, i.e. the adaptive gate of eq. 10 (the
  /// paper's); a fixed β is App. B's analysis setting (β ∈ [0, 1], Lemma B.1–Theorem B.3).
  std::optional<double> beta;

  void Validate() const;  // throws InvalidArgument naming the field
};

struct FusedGradient {
  double beta = 0.0;      ///< β_t used
  Eigen::VectorXd fused;  ///< ∇_t^all
};

// grad = ∇_t, grad_hist = ∇_t^hist (zero vector for an empty memory), grad_all_prev = ∇_{t−1}^all
// (used by kRecursive only; pass the zero vector at t = 1). All three must have one dimension.
FusedGradient FuseGradient(const Eigen::VectorXd& grad,
                           const Eigen::VectorXd& grad_hist,
                           const Eigen::VectorXd& grad_all_prev,
                           const GradientFusionOptions& options = {});

const char* ToString(FusionForm form);
FusionForm ParseFusionForm(std::string_view name, std::string_view field = "form");

}  // namespace mnemo
