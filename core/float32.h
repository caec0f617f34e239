// Rounding a double to the nearest float32 and back, as numpy's float32 arrays do (Gymnasium's
// classic-control states and observations, Box2D's float world read back into a double vector).
//
// Written through a volatile float so that no optimiser can drop the round trip: GCC 12.2's SLP
// vectoriser (on at -O2) merges two adjacent stores of static_cast<float>(x) widened back to double
// into one vector store and drops the rounding (e.g. `out[0] = float(cos θ); out[1] = float(sin
// θ);` stores the unrounded doubles). The cost is one store and one load per value.
// tests/toolchain/float_rounding_test.cc checks this helper in exactly that pattern.
#pragma once

#include <Eigen/Core>

namespace mnemo {

inline double RoundToFloat32(double x) {
  volatile float f = static_cast<float>(x);
  return f;
}

inline Eigen::VectorXd RoundToFloat32(const Eigen::VectorXd& x) {
  Eigen::VectorXd out(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) out(i) = RoundToFloat32(x(i));
  return out;
}

}  // namespace mnemo
