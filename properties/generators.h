// Shared RapidCheck generators for the claim properties.
//
// Debian's RapidCheck snapshot has no floating-point gen::inRange, and gen::inRange<int> is
// size-scaled (shared/anchors/libraries.md, §2). These generators draw a uniform grid index at the
// nominal size instead, so doubles are uniform on [lo, hi] at every size and shrink toward lo.
// Failing cases print at full precision when logged with RC_LOG() << std::setprecision(17).
#pragma once

#include <rapidcheck.h>

#include <cmath>
#include <cstdint>
#include <vector>

namespace mnemo::properties {

// Uniform on the grid lo + (hi − lo) k / steps, k = 0..steps; shrinks toward lo.
inline rc::Gen<double> DoubleInRange(double lo,
                                     double hi,
                                     std::int64_t steps = std::int64_t(1) << 30) {
  return rc::gen::map(
      rc::gen::resize(rc::kNominalSize, rc::gen::inRange<std::int64_t>(0, steps + 1)),
      [=](std::int64_t k) { return lo + (hi - lo) * double(k) / double(steps); });
}

// Uniform integer in [lo, hi] (inclusive) at every size; shrinks toward lo.
inline rc::Gen<int> IntInRange(int lo, int hi) {
  return rc::gen::resize(rc::kNominalSize, rc::gen::inRange<int>(lo, hi + 1));
}

// n doubles, each uniform on [lo, hi].
inline rc::Gen<std::vector<double>> DoubleVector(std::size_t n, double lo, double hi) {
  return rc::gen::container<std::vector<double>>(n, DoubleInRange(lo, hi));
}

// 10^e with e uniform on [lo_exp, hi_exp] (DoubleInRange): log-uniform between 10^lo_exp and
// 10^hi_exp; shrinks toward 10^lo_exp.
inline rc::Gen<double> PowerOfTenInRange(double lo_exp, double hi_exp) {
  return rc::gen::map(DoubleInRange(lo_exp, hi_exp), [](double e) { return std::pow(10.0, e); });
}

}  // namespace mnemo::properties
