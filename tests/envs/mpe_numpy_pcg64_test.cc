// numpy's Generator(PCG64(SeedSequence(seed))) stream (envs/mpe/numpy_pcg64.h) and
// mpe/simple_spread_v3's reset drawn from it, against numpy itself run through $MNEMO_POT_PYTHON,
// plus the first outputs for seed 1 as numpy 1.24.2 prints them
// (np.random.PCG64(1).random_raw(2), np.random.default_rng(1).uniform(-1, 1, 2)).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "envs/mpe/numpy_pcg64.h"
#include "envs/mpe/simple_spread.h"
#include "tests/support/numpy_script.h"
#include "tests/support/testing.h"

namespace mnemo::envs {
namespace {

TEST(MpeNumpyPcg64, Seed1FirstOutputsAsNumpyPrintsThem) {
  mpe::NumpyPcg64 raw(1);
  EXPECT_EQ(raw.NextUint64(), 9441442522235856127ull);
  EXPECT_EQ(raw.NextUint64(), 17532960557476522086ull);
  mpe::NumpyPcg64 g(1);
  EXPECT_EQ(-1.0 + 2.0 * g.RandomDouble(), 0.023643249400513433);
  EXPECT_EQ(-1.0 + 2.0 * g.RandomDouble(), 0.90092739265187061);
  EXPECT_EQ(g.RandomDouble(), 0.14415961271963373);
}

constexpr const char* kMpePcgScript = R"PY(
import sys
import numpy as np
out = []
for seed in (0, 1, 7, 4294967295, 4294967296, 18446744073709551615):
    out.extend(str(int(v)) for v in np.random.PCG64(np.random.SeedSequence(seed)).random_raw(20))
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed)))
    for episode in range(2):
        for entity in range(8):  # simple_spread_v3 with N = L = 4: agents, then landmarks
            out.extend(repr(float(v)) for v in rng.uniform(-1, +1, 2))
with open(sys.argv[1], "w") as fh:
    fh.write("\n".join(out) + "\n")
)PY";

TEST(MpeNumpyPcg64, MatchesNumpyGeneratorAndV3Reset) {
  const ::mnemo::testing::NumpyScriptRun run =
      ::mnemo::testing::RunNumpyScript(kMpePcgScript, "mpe_pcg");
  if (!run.skip.empty()) MNEMO_SKIP_OR_FAIL(run.skip);
  ASSERT_TRUE(run.error.empty()) << run.error;
  const std::vector<std::string>& lines = run.lines;
  ASSERT_EQ(lines.size(), 6u * (20u + 2u * 16u));
  std::size_t k = 0;
  SimpleSpreadOptions options = SimpleSpreadOptions::PettingZooV3Defaults();
  options.num_agents = options.num_landmarks = 4;
  for (std::uint64_t seed :
       {0ull, 1ull, 7ull, 4294967295ull, 4294967296ull, 18446744073709551615ull}) {
    mpe::NumpyPcg64 raw(seed);
    for (int i = 0; i < 20; ++i)
      ASSERT_EQ(std::to_string(raw.NextUint64()), lines[k++]) << "seed " << seed << " draw " << i;
    SimpleSpread env(options);
    for (int episode = 0; episode < 2; ++episode) {
      if (episode == 0)
        env.Reset(seed);
      else
        env.Reset();
      for (int e = 0; e < 8; ++e) {
        const Eigen::Vector2d p =
            e < 4 ? env.agent_positions()[e] : env.landmark_positions()[e - 4];
        EXPECT_EQ(p.x(), std::strtod(lines[k++].c_str(), nullptr)) << "seed " << seed;
        EXPECT_EQ(p.y(), std::strtod(lines[k++].c_str(), nullptr)) << "seed " << seed;
      }
    }
  }
}

}  // namespace
}  // namespace mnemo::envs
