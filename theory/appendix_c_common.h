// Small helpers shared by the App. C checkers (claim_c1.cc, claim_c2.cc, claim_c3.cc,
// claim_fixed_point.cc, claim_b5.cc): the violation test with its stated tolerance, JSON of
// policies for witnesses, and one-state 1-D policies.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>

#include "theory/claim.h"
#include "theory/gaussian_policy_family.h"

namespace mnemo::theory::appendix_c {

// A relation `lhs <= rhs` counts as violated only when lhs exceeds rhs by more than this fraction
// of max(|lhs|, |rhs|): both sides come from closed forms or root finds accurate to ~1e-15
// relative, so a violation above 1e-9 is not round-off.
inline constexpr double kRelativeTolerance = 1e-9;

// The prox weights λ the checkers of C.1, C.2 and the fixed point sweep: four decades around 1.
inline constexpr double kLambdaGrid[] = {0.01, 0.1, 1.0, 10.0, 100.0};

// (lhs − rhs) / max(|lhs|, |rhs|, 1e-300): > kRelativeTolerance means "lhs <= rhs" is violated.
inline double RelativeExcess(double lhs, double rhs) {
  return (lhs - rhs) / std::max({std::abs(lhs), std::abs(rhs), 1e-300});
}
inline bool Violates(double lhs, double rhs) {
  return RelativeExcess(lhs, rhs) > kRelativeTolerance;
}

// The same with an absolute floor for quantities computed as differences of policy parameters:
// each parameter carries a rounding error ≤ a few ulps of its magnitude, so a W̄₂ between two
// policies is only known to ~eps · (1 + max |parameter|). `scale` is that 1 + max |parameter|.
inline bool ViolatesWithFloor(double lhs, double rhs, double scale) {
  return lhs - rhs > kRelativeTolerance * std::max(std::abs(lhs), std::abs(rhs)) +
                         64.0 * std::numeric_limits<double>::epsilon() * scale;
}

// 1 + the largest |μ| or σ over the given policies: the `scale` of ViolatesWithFloor.
inline double ParameterScale(std::initializer_list<const GaussianPolicyTable*> policies) {
  double m = 0.0;
  for (const GaussianPolicyTable* p : policies)
    m = std::max({m, p->mean.cwiseAbs().maxCoeff(), p->std.maxCoeff()});
  return 1.0 + m;
}

// The one-state, one-dimensional policy N(m, s²).
inline GaussianPolicyTable OneState(double m, double s) {
  return GaussianPolicyTable::OneDimensional(Eigen::VectorXd::Constant(1, m),
                                             Eigen::VectorXd::Constant(1, s));
}

// {"mean": [[μ(s)ᵀ] …], "std": [[σ(s)ᵀ] …]} at full double precision.
inline nlohmann::json PolicyJson(const GaussianPolicyTable& pi) {
  nlohmann::json mean = nlohmann::json::array(), std = nlohmann::json::array();
  for (Eigen::Index s = 0; s < pi.num_states(); ++s) {
    nlohmann::json m = nlohmann::json::array(), d = nlohmann::json::array();
    for (Eigen::Index j = 0; j < pi.action_dim(); ++j) {
      m.push_back(pi.mean(s, j));
      d.push_back(pi.std(s, j));
    }
    mean.push_back(m);
    std.push_back(d);
  }
  return {{"mean", mean}, {"std", std}};
}

// A matrix as an array of rows, at full double precision.
inline nlohmann::json MatrixJson(const Eigen::MatrixXd& x) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < x.cols(); ++j) row.push_back(x(i, j));
    rows.push_back(row);
  }
  return rows;
}

// Overall verdict from the verdicts of the readings of the statement: holds if all hold, refuted
// if all are refuted, holds-with-correction otherwise (true under some readings only).
inline Verdict CombineReadings(std::initializer_list<Verdict> verdicts) {
  bool all_hold = true, all_refuted = true;
  for (Verdict v : verdicts) {
    all_hold = all_hold && v == Verdict::kHolds;
    all_refuted = all_refuted && v == Verdict::kRefuted;
  }
  if (all_hold) return Verdict::kHolds;
  if (all_refuted) return Verdict::kRefuted;
  return Verdict::kHoldsWithCorrection;
}

}  // namespace mnemo::theory::appendix_c
