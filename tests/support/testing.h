// Helpers shared by the GoogleTest suites: small vector builders, an exception matcher for the
// "<field>: <problem>" messages of mnemo::InvalidArgument, and the RapidCheck generators of
// properties/generators.h.
#pragma once

#include <gtest/gtest.h>
#include <rapidcheck.h>

#include <Eigen/Core>
#include <cstdlib>
#include <functional>
#include <initializer_list>
#include <limits>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"
#include "properties/generators.h"

namespace mnemo::testing {

using ::mnemo::properties::DoubleInRange;

// A vector from a brace list: Vec({1, 2, 3}).
inline Eigen::VectorXd Vec(std::initializer_list<double> xs) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(xs.size()));
  Eigen::Index i = 0;
  for (double x : xs) v[i++] = x;
  return v;
}

// n entries drawn inside a RapidCheck property, each uniform on [lo, hi].
inline Eigen::VectorXd DrawVector(int n, double lo, double hi) {
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = *DoubleInRange(lo, hi);
  return v;
}

inline constexpr double kInf = std::numeric_limits<double>::infinity();

// n weights drawn inside a RapidCheck property, each uniform on [0.01, 1], normalised to sum 1.
// (One container draw, so that it draws and shrinks as one value.)
inline Eigen::VectorXd DrawSimplex(int n) {
  const auto w = *rc::gen::container<std::vector<double>>(n, DoubleInRange(0.01, 1.0));
  Eigen::VectorXd p = Eigen::Map<const Eigen::VectorXd>(w.data(), n);
  return p / p.sum();
}

// n weights 0.05 + U[0, 1) from rng, normalised to sum 1.
inline Eigen::VectorXd RandomSimplex(Eigen::Index n, Rng& rng) {
  Eigen::VectorXd p(n);
  for (Eigen::Index i = 0; i < n; ++i) p(i) = 0.05 + rng.Uniform01();
  return p / p.sum();
}

// rows × cols entries N(0, 1) from rng, drawn column by column.
inline Eigen::MatrixXd RandomNormalMatrix(Eigen::Index rows, Eigen::Index cols, Rng& rng) {
  Eigen::MatrixXd x(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) x(i, j) = rng.Normal();
  return x;
}

// n entries scale · N(0, 1) from rng.
inline Eigen::VectorXd RandomNormalVector(Eigen::Index n, double scale, Rng& rng) {
  Eigen::VectorXd v(n);
  for (Eigen::Index i = 0; i < n; ++i) v(i) = scale * rng.Normal();
  return v;
}

// Runs f and expects mnemo::InvalidArgument whose message starts with "<field>:".
inline void ExpectThrowsNaming(const std::function<void()>& f, const std::string& field) {
  try {
    f();
    ADD_FAILURE() << "expected InvalidArgument naming " << field;
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(std::string(e.what()).rfind(field + ":", 0), 0u)
        << "message \"" << e.what() << "\" does not start with \"" << field << ":\"";
  }
}

// As above, and the message also contains `value` (the offending value or a word of the problem).
inline void ExpectThrowsNaming(const std::function<void()>& f,
                               const std::string& field,
                               const std::string& value) {
  try {
    f();
    ADD_FAILURE() << "expected InvalidArgument naming " << field;
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(field + ":", 0), 0u)
        << "message \"" << what << "\" does not start with \"" << field << ":\"";
    EXPECT_NE(what.find(value), std::string::npos)
        << "message \"" << what << "\" does not mention \"" << value << "\"";
  }
}

// True when MNEMO_NO_SKIP=1 (CI sets it): a test that cannot run its cross-check must fail there.
inline bool SkipsAreFailures() {
  const char* v = std::getenv("MNEMO_NO_SKIP");
  return v != nullptr && std::string(v) == "1";
}

}  // namespace mnemo::testing

// A test that cannot run (its oracle or the binary it drives is missing): skipped with the reason
// in a local run, a failure under MNEMO_NO_SKIP=1. Use as a statement: MNEMO_SKIP_OR_FAIL(reason);
#define MNEMO_SKIP_OR_FAIL(reason)                                                           \
  do {                                                                                       \
    if (::mnemo::testing::SkipsAreFailures()) {                                              \
      GTEST_FAIL() << (reason) << " (MNEMO_NO_SKIP=1: a test that cannot run is a failure)"; \
    } else {                                                                                 \
      GTEST_SKIP() << (reason);                                                              \
    }                                                                                        \
  } while (false)
