// Checks shared by the Box2D task tests (bipedal_walker_test.cc, lunar_lander_test.cc).
#pragma once

#include <box2d/box2d.h>
#include <gtest/gtest.h>

#include <string>

namespace mnemo::envs::testing {

// A joint angle pressed against a limit: Box2D 2.4.1 stops motion into a limit at the velocity
// level and its position solver pushes back only what lies more than b2_angularSlop (2°) beyond
// it, so the angle rests between the limit and b2_angularSlop past it (1e-4 on the near side is
// float rounding). `upper`: the limit is an upper one.
inline void ExpectPressedOnLimit(double angle, double limit, bool upper, const std::string& what) {
  const double beyond = upper ? angle - limit : limit - angle;
  EXPECT_GE(beyond, -1e-4) << what << ": " << angle << " short of the limit " << limit;
  EXPECT_LE(beyond, b2_angularSlop) << what << ": " << angle << " too far past " << limit;
}

}  // namespace mnemo::envs::testing
