#include "theory/matrix_checks.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>

#include "core/errors.h"

namespace mnemo::theory {

double MaxAbs(const Eigen::MatrixXd& M) {
  return M.size() == 0 ? 0.0 : M.cwiseAbs().maxCoeff();
}

void RequireShape(const Eigen::MatrixXd& M,
                  Eigen::Index rows,
                  Eigen::Index cols,
                  std::string_view field) {
  if (M.rows() != rows || M.cols() != cols)
    ThrowInvalid(
        field, fmt::format("has shape {} x {}, expected {} x {}", M.rows(), M.cols(), rows, cols));
  RequireFinite(M, field);
}

void RequireSymmetricDefinite(const Eigen::MatrixXd& M, bool strict, std::string_view field) {
  const double scale = std::max(1.0, MaxAbs(M));
  if (MaxAbs(M - M.transpose()) > 1e-12 * scale)
    ThrowInvalid(field, fmt::format("must be symmetric (max |M - M^T| = {})",
                                    FormatNumber(MaxAbs(M - M.transpose()))));
  const double lambda_min =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M, Eigen::EigenvaluesOnly)
          .eigenvalues()
          .minCoeff();
  if (strict ? !(lambda_min > 0.0) : lambda_min < -1e-12 * scale)
    ThrowInvalid(field, fmt::format("must be positive {}definite (smallest eigenvalue {})",
                                    strict ? "" : "semi-", FormatNumber(lambda_min)));
}

}  // namespace mnemo::theory
