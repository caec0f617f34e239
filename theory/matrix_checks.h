// Input checks on matrices shared by the fixtures of theory/ (LQR, discounted LQR, tabular MDPs).
// Each throws mnemo::InvalidArgument naming `field` and what is wrong.
#pragma once

#include <Eigen/Core>
#include <string_view>

namespace mnemo::theory {

// max |M_ij|, 0 for an empty matrix.
double MaxAbs(const Eigen::MatrixXd& M);

// M is rows × cols with finite entries.
void RequireShape(const Eigen::MatrixXd& M,
                  Eigen::Index rows,
                  Eigen::Index cols,
                  std::string_view field);

// M is symmetric within 1e-12 relative (to max(1, max|M_ij|)) and positive semi-definite
// (λ_min ≥ −1e-12 max(1, max|M_ij|)), or positive definite (λ_min > 0) when `strict`.
void RequireSymmetricDefinite(const Eigen::MatrixXd& M, bool strict, std::string_view field);

}  // namespace mnemo::theory
