// SampleDiagGaussian (core/rng.h): n draws of N(mean, diag(std²)), one per row, drawn row by row,
// and its input checks (sizes, n < 0, non-finite entries, negative std), which guard the writes of
// a Release build.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/errors.h"
#include "core/rng.h"
#include "tests/support/testing.h"

namespace mnemo {
namespace {

using ::mnemo::testing::ExpectThrowsNaming;
using ::mnemo::testing::Vec;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
using ::mnemo::testing::kInf;

TEST(SampleDiagGaussian, DrawsRowByRowFromTheNormalStream) {
  const Eigen::VectorXd mean = Vec({1.0, -2.0, 0.5});
  const Eigen::VectorXd std = Vec({0.1, 3.0, 0.0});
  Rng rng(77), replay(77);
  const Eigen::MatrixXd x = SampleDiagGaussian(mean, std, 4, rng);
  ASSERT_EQ(x.rows(), 4);
  ASSERT_EQ(x.cols(), 3);
  // X(p, j) = mean_j + std_j Z with the Z of Rng::Normal taken in row-major order.
  for (Eigen::Index p = 0; p < 4; ++p)
    for (Eigen::Index j = 0; j < 3; ++j) EXPECT_EQ(x(p, j), mean(j) + std(j) * replay.Normal());
  EXPECT_TRUE(rng == replay);  // the same stream position afterwards
  // std = 0 is a point mass: the column is the mean exactly.
  EXPECT_TRUE((x.col(2).array() == 0.5).all());
}

TEST(SampleDiagGaussian, ZeroDrawsLeaveTheStreamUntouched) {
  Rng rng(5), untouched(5);
  const Eigen::MatrixXd x = SampleDiagGaussian(Vec({0.0, 1.0}), Vec({1.0, 1.0}), 0, rng);
  EXPECT_EQ(x.rows(), 0);
  EXPECT_EQ(x.cols(), 2);
  EXPECT_TRUE(rng == untouched);
}

TEST(SampleDiagGaussian, BadInputThrowsNamingField) {
  Rng rng(1);
  const Eigen::VectorXd mean = Vec({0.0, 1.0});
  const Eigen::VectorXd std = Vec({1.0, 2.0});
  ExpectThrowsNaming([&] { SampleDiagGaussian(mean, Vec({1.0}), 3, rng); }, "std", "size");
  ExpectThrowsNaming([&] { SampleDiagGaussian(mean, Vec({1.0, 1.0, 1.0}), 3, rng); }, "std");
  ExpectThrowsNaming([&] { SampleDiagGaussian(mean, std, -1, rng); }, "n", "-1");
  ExpectThrowsNaming([&] { SampleDiagGaussian(Vec({0.0, kNan}), std, 3, rng); }, "mean", "nan");
  ExpectThrowsNaming([&] { SampleDiagGaussian(Vec({kInf, 0.0}), std, 3, rng); }, "mean", "inf");
  ExpectThrowsNaming([&] { SampleDiagGaussian(mean, Vec({1.0, -1.0}), 3, rng); }, "std", "-1");
  ExpectThrowsNaming([&] { SampleDiagGaussian(mean, Vec({kNan, 1.0}), 3, rng); }, "std", "nan");
  ExpectThrowsNaming([&] { SampleDiagGaussian(mean, Vec({1.0, kInf}), 3, rng); }, "std", "inf");
  // Nothing was drawn by the calls that threw.
  EXPECT_TRUE(rng == Rng(1));
}

}  // namespace
}  // namespace mnemo
