// Spaces (envs/space.h): bounds, dtypes, membership and Gymnasium's printed form.
#include "envs/space.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/errors.h"

namespace mnemo::envs {
namespace {

TEST(Space, BoxPrintsAsGymnasium) {
  EXPECT_EQ(Space::Box(4, -1.0, 1.0, DType::kFloat32).ToString(), "Box(-1.0, 1.0, (4,), float32)");
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(Space::Box(11, -inf, inf, DType::kFloat64).ToString(),
            "Box(-inf, inf, (11,), float64)");
  Eigen::VectorXd low(2), high(2);
  low << -1, -0.5;
  high << 1, 2.5;
  EXPECT_EQ(Space::Box(low, high, DType::kFloat64).ToString(),
            "Box([-1.0 -0.5], [1.0 2.5], (2,), float64)");
  EXPECT_EQ(Space::Discrete(4).ToString(), "Discrete(4)");
}

TEST(Space, Float32BoundsAreRoundedAsNumpyStoresThem) {
  const Space box = Space::Box(1, -0.1, 0.1, DType::kFloat32);
  EXPECT_EQ(box.high()(0), static_cast<double>(0.1f));
  EXPECT_NE(box.high()(0), 0.1);
}

TEST(Space, ContainsChecksSizeBoundsAndIntegrality) {
  const Space box = Space::Box(2, -1.0, 1.0, DType::kFloat64);
  EXPECT_TRUE(box.Contains(Eigen::Vector2d(1.0, -1.0)));
  EXPECT_FALSE(box.Contains(Eigen::Vector2d(1.0, -1.0000001)));
  EXPECT_FALSE(box.Contains(Eigen::Vector2d(NAN, 0.0)));
  EXPECT_FALSE(box.Contains(Eigen::Vector3d(0, 0, 0)));
  const Space d = Space::Discrete(3);
  EXPECT_TRUE(d.Contains(Eigen::VectorXd::Constant(1, 2.0)));
  EXPECT_FALSE(d.Contains(Eigen::VectorXd::Constant(1, 3.0)));
  EXPECT_FALSE(d.Contains(Eigen::VectorXd::Constant(1, 0.5)));
  EXPECT_FALSE(d.Contains(Eigen::VectorXd::Constant(1, -1.0)));
}

TEST(Space, BadBoundsAreRejectedNamingThem) {
  EXPECT_THROW(Space::Box(2, 1.0, -1.0, DType::kFloat64), InvalidArgument);
  EXPECT_THROW(Space::Box(Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(3), DType::kFloat64),
               InvalidArgument);
  EXPECT_THROW(Space::Discrete(0), InvalidArgument);
}

}  // namespace
}  // namespace mnemo::envs
