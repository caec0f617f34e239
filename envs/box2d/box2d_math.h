// Small numeric helpers shared by the Box2D tasks (bipedal_walker.cc, lunar_lander.cc,
// lunar_lander_heuristic.cc): Box2D works in float, the tasks in double.
#pragma once

#include <box2d/box2d.h>

namespace mnemo::envs::box2d_math {

// A Box2D vector from doubles (each rounded to float).
inline b2Vec2 Vec(double x, double y) {
  return b2Vec2(static_cast<float>(x), static_cast<float>(y));
}

// −1, 0 or +1 by the sign of x (0 for ±0 and NaN).
inline double Sign(double x) {
  return x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0);
}

}  // namespace mnemo::envs::box2d_math
