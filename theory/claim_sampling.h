// Random draws and JSON helpers shared by several claim checkers (theory/claim_*.cc). Written once
// here: each checker used to carry its own copy in an anonymous namespace, which clashes when the
// files are compiled together (MNEMO_UNITY_BUILD, cmake/MnemoUnity.cmake). The draws are part of
// the audit's reproducibility (same seed, same instances): change them only together with the
// ledger.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/rng.h"

namespace mnemo::theory::claim_sampling {

// rows × cols entries N(0, 1), drawn column by column.
inline Eigen::MatrixXd RandomMatrix(Eigen::Index rows, Eigen::Index cols, Rng& rng) {
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = rng.Normal();
  return m;
}

// Log-uniform on [lo, hi] (0 < lo <= hi): lo · (hi/lo)^U, U uniform on [0, 1).
inline double LogUniform(double lo, double hi, Rng& rng) {
  return lo * std::pow(hi / lo, rng.Uniform01());
}

// 10^E with E uniform on [lo_exp, hi_exp): log-uniform between 10^lo_exp and 10^hi_exp.
inline double PowerOfTenUniform(Rng& rng, double lo_exp, double hi_exp) {
  return std::pow(10.0, lo_exp + (hi_exp - lo_exp) * rng.Uniform01());
}

// A vector as a JSON array of numbers.
inline nlohmann::json VectorJson(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

}  // namespace mnemo::theory::claim_sampling
