// The long MinAtar checks of specs/minatar.md §7: Freeway's protocol B (250,100 steps per
// configuration) and the random-policy statistics of all five games.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "tests/envs/minatar_testing.h"

namespace mnemo::envs {
namespace {

using namespace minatar_testing;

TEST(MinatarSlow, FreewayGoldenProtocolB) {
  const MinatarTotals d = MinatarProtocolB("MinAtar/Freeway-v0", {});
  EXPECT_EQ(d.steps, 250100);
  EXPECT_EQ(d.ret, 11);
  EXPECT_EQ(d.hash, 0x7feed246e7d37a01ull);
  EXPECT_EQ(d.max_ramp, -1);
  const MinatarTotals p0 = MinatarProtocolB("MinAtar/Freeway-v0", MinatarNoStickyNoRamp());
  EXPECT_EQ(p0.steps, 250100);
  EXPECT_EQ(p0.ret, 18);
  EXPECT_EQ(p0.hash, 0x10a79e16b8250e61ull);
}

// Uniform random policy over the six actions, default options, seed 12345 once, actions from
// MT19937(54321), episodes in a row. The spec's mean ± standard error must agree with ours within 3
// standard errors of the difference of two independent means; the stream being numpy's, the
// numbers come out identical, and so does the largest return.
TEST(MinatarSlow, RandomPolicyStatistics) {
  struct Reference {
    std::string id;
    int episodes;
    double ret, ret_se, length, length_se;
    double max_return;
  };
  const std::vector<Reference> refs = {
      {"MinAtar/Asterix-v0", 1000, 0.499, 0.027, 69.9, 1.3, 6},
      {"MinAtar/Breakout-v0", 1000, 0.521, 0.023, 11.3, 0.2, 5},
      {"MinAtar/Freeway-v0", 300, 0.133, 0.021, 2501, 0.0, 2},
      {"MinAtar/Seaquest-v0", 1000, 0.115, 0.014, 29.9, 1.2, 5},
      {"MinAtar/SpaceInvaders-v0", 1000, 2.843, 0.075, 50.8, 1.2, 16}};
  for (const Reference& ref : refs) {
    auto env = Make(ref.id);
    minatar::NumpyRandomState actions(54321);
    std::vector<double> returns, lengths;
    for (int k = 0; k < ref.episodes; ++k) {
      if (k == 0)
        env->Reset(std::uint64_t{12345});
      else
        env->Reset();
      double g = 0.0;
      int length = 0;
      StepResult r;
      do {
        r = env->Step(MinatarAction(static_cast<int>(actions.RandInt(0, 6))));
        g += r.reward;
        ++length;
      } while (!r.terminated);
      returns.push_back(g);
      lengths.push_back(length);
    }
    const auto mean_se = [](const std::vector<double>& xs) {
      double m = 0.0;
      for (double x : xs) m += x;
      m /= static_cast<double>(xs.size());
      double v = 0.0;
      for (double x : xs) v += (x - m) * (x - m);
      v /= static_cast<double>(xs.size() - 1);
      return std::pair{m, std::sqrt(v / static_cast<double>(xs.size()))};
    };
    const auto [ret, ret_se] = mean_se(returns);
    const auto [len, len_se] = mean_se(lengths);
    std::printf(
        "%s: return %.3f ± %.3f (spec %.3f ± %.3f), length %.1f ± %.1f (spec %.1f ± %.1f)\n",
        ref.id.c_str(), ret, ret_se, ref.ret, ref.ret_se, len, len_se, ref.length, ref.length_se);
    EXPECT_LE(std::abs(ret - ref.ret), 3.0 * std::hypot(ret_se, ref.ret_se)) << ref.id;
    // The spec's run is this protocol: the largest return is the same episode's.
    EXPECT_EQ(*std::max_element(returns.begin(), returns.end()), ref.max_return) << ref.id;
    if (ref.length_se == 0.0) {
      EXPECT_EQ(len, ref.length) << ref.id;
    } else {
      EXPECT_LE(std::abs(len - ref.length), 3.0 * std::hypot(len_se, ref.length_se)) << ref.id;
    }
  }
}

}  // namespace
}  // namespace mnemo::envs
