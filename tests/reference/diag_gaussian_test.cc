// Validation of diagonal-Gaussian policies N(μ, diag σ²) ((B2)): what is accepted, and that bad
// input throws InvalidArgument naming the field and the value.
#include "reference/diag_gaussian.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "core/errors.h"
#include "tests/support/testing.h"

namespace mnemo {
namespace {

using ::mnemo::testing::ExpectThrowsNaming;

DiagGaussian Make(std::initializer_list<double> mean, std::initializer_list<double> std) {
  DiagGaussian g{Eigen::VectorXd(static_cast<Eigen::Index>(mean.size())),
                 Eigen::VectorXd(static_cast<Eigen::Index>(std.size()))};
  Eigen::Index i = 0;
  for (double m : mean) g.mean(i++) = m;
  i = 0;
  for (double s : std) g.std(i++) = s;
  return g;
}

TEST(DiagGaussian, ValidGaussianPasses) {
  const DiagGaussian g = Make({0.0, -3.5, 1e6}, {1.0, 1e-300, 1e300});
  EXPECT_NO_THROW(g.Validate());
  EXPECT_EQ(g.dim(), 3);
  EXPECT_NO_THROW(RequireSameDim(g, g, "a", "b"));
}

TEST(DiagGaussian, BadInputThrowsNamingField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  ExpectThrowsNaming([] { Make({}, {}).Validate("pi"); }, "pi.mean", "empty");
  ExpectThrowsNaming([] { Make({0.0, 1.0}, {1.0}).Validate("pi"); }, "pi.std", "size 1");
  ExpectThrowsNaming([&] { Make({nan}, {1.0}).Validate("pi"); }, "pi.mean", "nan");
  ExpectThrowsNaming([&] { Make({inf}, {1.0}).Validate(); }, "gaussian.mean", "inf");
  ExpectThrowsNaming([] { Make({0.0}, {0.0}).Validate("pi"); }, "pi.std", "got 0");
  ExpectThrowsNaming([] { Make({0.0, 0.0}, {1.0, -1.0}).Validate("pi"); }, "pi.std", "[1]");
  ExpectThrowsNaming([&] { Make({0.0}, {nan}).Validate("pi"); }, "pi.std", "nan");
  ExpectThrowsNaming([&] { Make({0.0}, {inf}).Validate("pi"); }, "pi.std", "inf");
  ExpectThrowsNaming(
      [] {
        RequireSameDim(Make({0.0}, {1.0}), Make({0.0, 1.0}, {1.0, 1.0}), "a", "b");
      },
      "b.mean", "size 2");
  ExpectThrowsNaming([] { RequireSameDim(Make({0.0}, {-1.0}), Make({0.0}, {1.0}), "a", "b"); },
                     "a.std", "-1");
  ExpectThrowsNaming([] { RequireSameDim(Make({0.0}, {1.0}), Make({0.0}, {0.0}), "a", "b"); },
                     "b.std", "0");
}

}  // namespace
}  // namespace mnemo
