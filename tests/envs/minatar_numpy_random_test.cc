// The numpy-legacy MT19937 stream of envs/minatar/numpy_random.h against specs/minatar.md §1.3
// (its reference numbers), std::mt19937 (the same init_genrand) and numpy itself, run through
// $MNEMO_POT_PYTHON (Debian's /usr/bin/python3 with python3-numpy).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/errors.h"
#include "envs/minatar/numpy_random.h"
#include "tests/support/numpy_script.h"
#include "tests/support/testing.h"

namespace mnemo::envs::minatar {
namespace {

TEST(MinatarNumpyRandom, SpecSeed123Numbers) {
  NumpyRandomState rng(123);
  EXPECT_EQ(rng.RandomSample(), 0.6964691855978616);
  EXPECT_EQ(rng.RandomSample(), 0.28613933495037946);
  EXPECT_EQ(rng.RandomSample(), 0.2268514535642031);
  EXPECT_EQ(rng.RandInt(0, 2), 0);
  const std::vector<std::int64_t> expected = {2, 4, 3, 4, 2, 2, 1, 2};
  for (std::int64_t e : expected) EXPECT_EQ(rng.RandInt(1, 6), e);
}

TEST(MinatarNumpyRandom, SeedIsInitGenrandLikeStdMt19937) {
  for (std::uint32_t seed : {0u, 1u, 42u, 0xFFFFFFFFu}) {
    NumpyRandomState rng;
    rng.Seed(seed);
    std::mt19937 mt(seed);
    for (int i = 0; i < 1000; ++i) ASSERT_EQ(rng.NextUint32(), mt()) << "seed " << seed;
  }
  // MT19937's published check value: the 10000th output for seed 5489 is 4123659995.
  NumpyRandomState rng(5489);
  for (int i = 0; i < 9999; ++i) rng.NextUint32();
  EXPECT_EQ(rng.NextUint32(), 4123659995u);
}

TEST(MinatarNumpyRandom, RandomSampleIs53BitsOfTwoWords) {
  NumpyRandomState rng(9);
  std::mt19937 mt(9);
  for (int i = 0; i < 100; ++i) {
    const std::uint64_t a = mt() >> 5, b = mt() >> 6;
    const double u = rng.RandomSample();
    EXPECT_EQ(u, static_cast<double>((a << 26) | b) * 0x1p-53);
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
  }
}

TEST(MinatarNumpyRandom, RandIntMaskedRejection) {
  // A one-value range consumes nothing.
  NumpyRandomState a(5), b(5);
  EXPECT_EQ(a.RandInt(3, 4), 3);
  EXPECT_EQ(a.NextUint32(), b.NextUint32());
  // [0, 6): R = 5, mask 7; each output is masked and rejected while > 5.
  NumpyRandomState rng(77);
  std::mt19937 mt(77);
  for (int i = 0; i < 200; ++i) {
    std::uint32_t v;
    do {
      v = static_cast<std::uint32_t>(mt()) & 7u;
    } while (v > 5u);
    EXPECT_EQ(rng.RandInt(0, 6), static_cast<std::int64_t>(v));
  }
  // A power-of-two range never rejects: [1, 9) is one output & 7, plus 1.
  NumpyRandomState r8(3);
  std::mt19937 m8(3);
  for (int i = 0; i < 50; ++i)
    EXPECT_EQ(r8.RandInt(1, 9), 1 + static_cast<std::int64_t>(m8() & 7u));
}

TEST(MinatarNumpyRandom, BadSeedAndRangeAreRefused) {
  NumpyRandomState rng;
  ::mnemo::testing::ExpectThrowsNaming([&] { rng.Seed(0x100000000ull); }, "seed", "4294967296");
  ::mnemo::testing::ExpectThrowsNaming([&] { rng.RandInt(2, 2); }, "RandInt", "high 2");
}

// The same mixed sequence of draws in numpy and here, for the spec's four seeds.
constexpr const char* kMinatarNumpyScript = R"PY(
import sys
import numpy as np
out = []
for seed in (0, 1, 42, 2**32 - 1):
    r = np.random.RandomState(seed)
    for i in range(500):
        out.append(repr(float(r.random_sample())))
        out.append(str(int(r.randint(0, 6))))
        out.append(str(int(r.randint(1, 9))))
        out.append(str(int(r.randint(0, 1 + i % 8))))
        out.extend(str(int(v)) for v in r.randint(1, 6, 8))
        out.extend(repr(float(v)) for v in r.rand(3))
with open(sys.argv[1], "w") as fh:
    fh.write("\n".join(out) + "\n")
)PY";

TEST(MinatarNumpyRandom, MatchesNumpyRandomState) {
  const ::mnemo::testing::NumpyScriptRun run =
      ::mnemo::testing::RunNumpyScript(kMinatarNumpyScript, "minatar_numpy");
  if (!run.skip.empty()) MNEMO_SKIP_OR_FAIL(run.skip);
  ASSERT_TRUE(run.error.empty()) << run.error;
  const std::vector<std::string>& lines = run.lines;
  std::size_t k = 0;
  const auto next = [&]() -> const std::string& {
    static const std::string missing = "<missing>";
    return k < lines.size() ? lines[k++] : missing;
  };
  const auto as_double = [](const std::string& s) { return std::strtod(s.c_str(), nullptr); };
  for (std::uint32_t seed : {0u, 1u, 42u, 0xFFFFFFFFu}) {
    NumpyRandomState r(seed);
    for (int i = 0; i < 500; ++i) {
      ASSERT_EQ(r.RandomSample(), as_double(next())) << "seed " << seed << " round " << i;
      ASSERT_EQ(std::to_string(r.RandInt(0, 6)), next()) << "seed " << seed << " round " << i;
      ASSERT_EQ(std::to_string(r.RandInt(1, 9)), next()) << "seed " << seed << " round " << i;
      ASSERT_EQ(std::to_string(r.RandInt(0, 1 + i % 8)), next()) << "seed " << seed;
      for (int j = 0; j < 8; ++j) ASSERT_EQ(std::to_string(r.RandInt(1, 6)), next());
      for (int j = 0; j < 3; ++j) ASSERT_EQ(r.RandomSample(), as_double(next()));
    }
  }
  EXPECT_EQ(k, lines.size());
}

}  // namespace
}  // namespace mnemo::envs::minatar
