// core/float32.h rounds to float32 even where GCC 12's SLP vectoriser (on at -O2, and no longer
// switched off for the project) drops the rounding of neighbouring static_cast<float>(x) stored as
// double. The patterns below are the ones that miscompile with plain casts on GCC 12.2.
#include <gtest/gtest.h>

#include "core/float32.h"

namespace {

// Not inlined, so that the stores are vectorised (or not) in isolation, as in the bug.
__attribute__((noinline)) void StoreRoundedPair(double a, double b, double* out) {
  out[0] = mnemo::RoundToFloat32(a * 3.0);
  out[1] = mnemo::RoundToFloat32(b * 7.0);
}

__attribute__((noinline)) void StoreRoundedQuad(const double* in, double* out) {
  for (int i = 0; i < 4; ++i) out[i] = mnemo::RoundToFloat32(in[i] * 1.1);
}

// The float32 value nearest to x, computed through a volatile so that nothing is folded away.
double Float32Of(double x) {
  const volatile float f = static_cast<float>(x);
  return static_cast<double>(f);
}

TEST(FloatRounding, NeighbouringRoundingsStoredAsDoubleAreRounded) {
  volatile double a = 0.1, b = 0.1;  // opaque to constant folding
  double out[2];
  StoreRoundedPair(a, b, out);
  EXPECT_EQ(out[0], Float32Of(0.1 * 3.0));
  EXPECT_EQ(out[1], Float32Of(0.1 * 7.0));
  EXPECT_NE(out[0], 0.1 * 3.0);  // the unrounded product differs from its float rounding
}

TEST(FloatRounding, LoopOfRoundingsStoredAsDoubleIsRounded) {
  volatile double seed = 0.3;
  const double in[4] = {seed, seed * 2, seed * 3, seed * 4};
  double out[4];
  StoreRoundedQuad(in, out);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(out[i], Float32Of(in[i] * 1.1)) << i;
}

TEST(FloatRounding, VectorRoundingRoundsEveryEntry) {
  Eigen::VectorXd x(5);
  x << 0.1, -0.2, 1.0 / 3.0, 1e-40, 3.4e38;
  const Eigen::VectorXd r = mnemo::RoundToFloat32(x);
  for (Eigen::Index i = 0; i < x.size(); ++i) EXPECT_EQ(r(i), Float32Of(x(i))) << i;
  EXPECT_NE(r(0), 0.1);
}

}  // namespace
