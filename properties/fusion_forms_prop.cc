// Claim fusion-forms: laws of the corrected statement relating eq. 9 (kRecursive), App. B's d_t
// (kConvex with a fixed β) and App. E's eq. 45 (written out here), on random inputs including
// the ends β ∈ {0, 1} and near-parallel / anti-parallel gradients (where the gate saturates).
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <vector>

#include "properties/generators.h"
#include "reference/gradient_fusion.h"

namespace mnemo {
namespace {

const bool kFusionFormsRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=9010", /*overwrite=*/0) == 0;
}();

using Eigen::VectorXd;
using properties::DoubleInRange;
using properties::DoubleVector;
using properties::IntInRange;

VectorXd ToVector(const std::vector<double>& x) {
  return Eigen::Map<const VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()));
}

struct Inputs {
  VectorXd grad, hist, prev;  // ∇_t, ∇_t^hist, ∇_{t−1}^all
  double alpha_gate;
  double beta;  // a fixed β ∈ [0, 1]
};

Inputs FusionFormsDraw() {
  const int d = *IntInRange(1, 5);
  Inputs in;
  in.grad = ToVector(*DoubleVector(d, -3.0, 3.0));
  // Half the time ∇^hist = c ∇_t (c of either sign): the gate at its saturated ends.
  if (*rc::gen::arbitrary<bool>())
    in.hist = *DoubleInRange(-2.0, 2.0) * in.grad;
  else
    in.hist = ToVector(*DoubleVector(d, -3.0, 3.0));
  in.prev = ToVector(*DoubleVector(d, -3.0, 3.0));
  in.alpha_gate = *DoubleInRange(-10.0, 10.0);
  const int end = *IntInRange(0, 3);
  in.beta = end == 0 ? 0.0 : (end == 1 ? 1.0 : *DoubleInRange(0.0, 1.0));
  RC_LOG() << std::setprecision(17) << "grad=" << in.grad.transpose()
           << "\nhist=" << in.hist.transpose() << "\nprev=" << in.prev.transpose()
           << "\nalpha_gate=" << in.alpha_gate << " beta=" << in.beta << "\n";
  return in;
}

double Scale(const Inputs& in) {
  return in.grad.norm() + in.hist.norm() + in.prev.norm();
}

// App. B's d_t = (1 − β)ĝ + βḡ and App. E's h^all = (1 − λ)h + λh^hist are one rule when λ = β.
RC_GTEST_PROP(FusionForms, AppBEqualsAppEWhenLambdaEqualsBeta, ()) {
  const Inputs in = FusionFormsDraw();
  GradientFusionOptions o;
  o.form = FusionForm::kConvex;
  o.beta = in.beta;
  const VectorXd app_b = FuseGradient(in.grad, in.hist, in.prev, o).fused;
  const double lambda = in.beta;
  const VectorXd app_e = (1.0 - lambda) * in.grad + lambda * in.hist;  // eq. 45
  RC_ASSERT((app_b - app_e).norm() <= 1e-15 * Scale(in));
}

// eq. 9 − convex = β_t (∇_{t−1}^all − ∇_t^hist), with the same (adaptive) β_t in both.
RC_GTEST_PROP(FusionForms, RecursiveMinusConvexIsBetaTimesGap, ()) {
  const Inputs in = FusionFormsDraw();
  GradientFusionOptions rec;
  rec.alpha = in.alpha_gate;
  GradientFusionOptions conv = rec;
  conv.form = FusionForm::kConvex;
  const FusedGradient r = FuseGradient(in.grad, in.hist, in.prev, rec);
  const FusedGradient c = FuseGradient(in.grad, in.hist, in.prev, conv);
  RC_ASSERT(r.beta == c.beta);
  const VectorXd predicted = r.beta * (in.prev - in.hist);
  RC_ASSERT(((r.fused - c.fused) - predicted).norm() <= 4e-16 * 4 * Scale(in));
}

// In the regime ∇_{t−1}^all = ∇_t^hist eq. 9 is the convex form.
RC_GTEST_PROP(FusionForms, RecursiveEqualsConvexWhenPreviousFusedEqualsRetrieved, ()) {
  const Inputs in = FusionFormsDraw();
  GradientFusionOptions rec;
  rec.alpha = in.alpha_gate;
  GradientFusionOptions conv = rec;
  conv.form = FusionForm::kConvex;
  const VectorXd r = FuseGradient(in.grad, in.hist, /*grad_all_prev=*/in.hist, rec).fused;
  const VectorXd c = FuseGradient(in.grad, in.hist, in.prev, conv).fused;
  RC_ASSERT((r - c).norm() <= 1e-15 * Scale(in));
}

// Outside that regime they differ whenever β_t > 0: eq. 10 clips β_t ≥ ε, so any gap
// ∇_{t−1}^all ≠ ∇_t^hist shows.
RC_GTEST_PROP(FusionForms, RecursiveDiffersFromConvexOutsideTheRegime, ()) {
  const Inputs in = FusionFormsDraw();
  RC_PRE((in.prev - in.hist).norm() > 1e-6 * Scale(in));
  GradientFusionOptions rec;
  rec.alpha = in.alpha_gate;
  GradientFusionOptions conv = rec;
  conv.form = FusionForm::kConvex;
  const FusedGradient r = FuseGradient(in.grad, in.hist, in.prev, rec);
  const VectorXd c = FuseGradient(in.grad, in.hist, in.prev, conv).fused;
  RC_ASSERT(r.beta >= rec.eps);
  RC_ASSERT((r.fused - c).norm() >= 0.5 * r.beta * (in.prev - in.hist).norm());
}

// With a fixed β, eq. 9 does not read ∇^hist at all: two different retrieved directions give the
// same fused direction (the memory acts only through the adaptive gate).
RC_GTEST_PROP(FusionForms, RecursiveWithFixedBetaIgnoresTheRetrievedDirection, ()) {
  const Inputs in = FusionFormsDraw();
  const VectorXd other = ToVector(*DoubleVector(static_cast<std::size_t>(in.grad.size()), -3, 3));
  GradientFusionOptions rec;
  rec.beta = in.beta;
  RC_ASSERT(FuseGradient(in.grad, in.hist, in.prev, rec).fused ==
            FuseGradient(in.grad, other, in.prev, rec).fused);
}

// Unrolled eq. 9 from ∇_0^all = 0: ∇_T^all = Σ_i ω_i ∇_i with ω_i = (1 − β_i) Π_{i<j≤T} β_j,
// Σ ω_i = 1 − Π_j β_j — the weights never sum to 1 (β_j ≥ ε > 0), unlike retrieval's w_i.
RC_GTEST_PROP(FusionForms, UnrolledRecursionWeightsMissMassProductOfBetas, ()) {
  const int T = *IntInRange(1, 12);
  const int d = *IntInRange(1, 4);
  std::vector<VectorXd> grads, hists;
  for (int t = 0; t < T; ++t) {
    grads.push_back(ToVector(*DoubleVector(d, -3.0, 3.0)));
    hists.push_back(ToVector(*DoubleVector(d, -3.0, 3.0)));
  }
  GradientFusionOptions rec;
  rec.alpha = *DoubleInRange(-10.0, 10.0);
  VectorXd all = VectorXd::Zero(d);
  std::vector<double> beta;
  double scale = 0.0;
  for (int t = 0; t < T; ++t) {
    const FusedGradient f = FuseGradient(grads[t], hists[t], all, rec);
    beta.push_back(f.beta);
    all = f.fused;
    scale += grads[t].norm();
  }
  VectorXd unrolled = VectorXd::Zero(d);
  double mass = 0.0, prod = 1.0;
  for (int i = 0; i < T; ++i) {
    double omega = 1.0 - beta[i];
    for (int j = i + 1; j < T; ++j) omega *= beta[j];
    unrolled += omega * grads[i];
    mass += omega;
    prod *= beta[i];
  }
  RC_LOG() << std::setprecision(17) << "mass=" << mass << " prod=" << prod << "\n";
  RC_ASSERT((unrolled - all).norm() <= 1e-14 * (1.0 + scale));
  RC_ASSERT(std::abs(mass - (1.0 - prod)) <= 1e-14);
  RC_ASSERT(prod > 0.0);
}

}  // namespace
}  // namespace mnemo
