// Uses the installed headers ("reference/...", "core/...") and libraries of find_package(mnemo).
// Prints W_2² of two 1-D Gaussians (the test derives the value by hand), and the message of the
// InvalidArgument a negative std raises (core/'s error tier through reference/).
#include <cstdio>

#include "core/errors.h"
#include "reference/diag_gaussian.h"
#include "reference/gaussian_w2.h"

int main() {
  const mnemo::DiagGaussian a{.mean = Eigen::VectorXd::Constant(1, 0.5),
                              .std = Eigen::VectorXd::Constant(1, 2.0)};
  const mnemo::DiagGaussian b{.mean = Eigen::VectorXd::Constant(1, -1.0),
                              .std = Eigen::VectorXd::Constant(1, 0.75)};
  std::printf("w2_squared %.17g\n", mnemo::GaussianW2Squared(a, b));
  try {
    const mnemo::DiagGaussian bad{.mean = Eigen::VectorXd::Constant(1, 0.0),
                                  .std = Eigen::VectorXd::Constant(1, -1.0)};
    mnemo::GaussianW2Squared(a, bad);
    std::printf("no error\n");
  } catch (const mnemo::InvalidArgument& e) {
    std::printf("invalid_argument %s\n", e.what());
  }
  return 0;
}
