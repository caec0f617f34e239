// Helpers for the MinAtar tests (specs/minatar.md §7): the FNV-1a observation hash and the golden
// protocols A and B, run through the registry exactly as the spec describes them.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "envs/minatar/minatar_env.h"
#include "envs/minatar/numpy_random.h"
#include "envs/registry.h"

namespace mnemo::envs::minatar_testing {

// FNV-1a 64-bit over observations fed as 100·C bytes of value 0/1 (y, then x, then channel).
class MinatarFnv {
 public:
  void Add(const Eigen::VectorXd& obs) {
    for (Eigen::Index i = 0; i < obs.size(); ++i) {
      hash_ ^= obs(i) != 0.0 ? 1u : 0u;
      hash_ *= 0x100000001b3ull;
    }
  }
  std::uint64_t value() const { return hash_; }

 private:
  std::uint64_t hash_ = 0xcbf29ce484222325ull;
};

inline int MinatarBits(const Eigen::VectorXd& obs) {
  int n = 0;
  for (Eigen::Index i = 0; i < obs.size(); ++i) n += obs(i) != 0.0 ? 1 : 0;
  return n;
}

inline MinAtarEnv& AsMinAtar(Env& env) {
  return dynamic_cast<MinAtarEnv&>(env.Unwrapped());
}

inline Eigen::VectorXd MinatarAction(int a) {
  return Eigen::VectorXd::Constant(1, static_cast<double>(a));
}

struct MinatarEpisode {
  int length = 0;
  int ret = 0;
  long bits = 0;
  std::uint64_t hash = 0;
  int last_action = 0;
};

// Protocol A: seed(S) once, actions randint[0, 6) from MT19937(1000 + S), two episodes in a row.
inline std::vector<MinatarEpisode> MinatarProtocolA(const std::string& id, std::uint32_t seed) {
  auto env = Make(id);
  minatar::NumpyRandomState actions(1000 + seed);
  std::vector<MinatarEpisode> episodes;
  for (int k = 0; k < 2; ++k) {
    MinatarEpisode e;
    MinatarFnv fnv;
    Eigen::VectorXd obs = k == 0 ? env->Reset(std::uint64_t{seed}) : env->Reset(std::nullopt);
    fnv.Add(obs);
    e.bits += MinatarBits(obs);
    StepResult r;
    do {
      r = env->Step(MinatarAction(static_cast<int>(actions.RandInt(0, 6))));
      fnv.Add(r.observation);
      e.bits += MinatarBits(r.observation);
      e.ret += static_cast<int>(r.reward);
      ++e.length;
    } while (!r.terminated && e.length < 1000000);
    e.hash = fnv.value();
    e.last_action = AsMinAtar(*env).last_action();
    episodes.push_back(e);
  }
  return episodes;
}

// The spec's protocol A row of one seed: its two episodes.
struct MinatarGoldenA {
  std::uint32_t seed;
  MinatarEpisode e1, e2;
};

// Runs protocol A for every row of `golden` and expects each episode's length, return, set bits,
// hash and last action.
inline void ExpectMinatarProtocolA(const std::string& id,
                                   const std::vector<MinatarGoldenA>& golden) {
  for (const MinatarGoldenA& g : golden) {
    const std::vector<MinatarEpisode> got = MinatarProtocolA(id, g.seed);
    for (int k = 0; k < 2; ++k) {
      const MinatarEpisode& want = k == 0 ? g.e1 : g.e2;
      SCOPED_TRACE(id + " seed " + std::to_string(g.seed) + " episode " + std::to_string(k + 1));
      EXPECT_EQ(got[k].length, want.length);
      EXPECT_EQ(got[k].ret, want.ret);
      EXPECT_EQ(got[k].bits, want.bits);
      EXPECT_EQ(got[k].hash, want.hash);
      EXPECT_EQ(got[k].last_action, want.last_action);
    }
  }
}

struct MinatarTotals {
  long steps = 0;
  long ret = 0;
  std::uint64_t hash = 0;
  int max_ramp = -1;  // −1: the game has no ramp
};

// Protocol B: seed(7), actions from MT19937(2024), 100 consecutive episodes, one chained hash.
inline MinatarTotals MinatarProtocolB(const std::string& id, const Options& options) {
  auto env = Make(id, options);
  MinAtarEnv& minatar = AsMinAtar(*env);
  minatar::NumpyRandomState actions(2024);
  MinatarTotals t;
  MinatarFnv fnv;
  const auto see_ramp = [&] {
    if (const std::optional<int> ramp = minatar.difficulty_ramp())
      t.max_ramp = std::max(t.max_ramp, *ramp);
  };
  for (int k = 0; k < 100; ++k) {
    fnv.Add(k == 0 ? env->Reset(std::uint64_t{7}) : env->Reset(std::nullopt));
    see_ramp();
    StepResult r;
    long length = 0;
    do {
      r = env->Step(MinatarAction(static_cast<int>(actions.RandInt(0, 6))));
      fnv.Add(r.observation);
      t.ret += static_cast<long>(r.reward);
      ++length;
      see_ramp();
    } while (!r.terminated && length < 1000000);
    t.steps += length;
  }
  t.hash = fnv.value();
  return t;
}

inline Options MinatarNoStickyNoRamp() {
  return {{"sticky_action_prob", 0.0}, {"difficulty_ramping", false}};
}

}  // namespace mnemo::envs::minatar_testing
