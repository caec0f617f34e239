// Env steps per second of the five MinAtar games and of mpe/simple_spread, one env on one thread,
// through a fixed action sequence, for the comparison with the original Python implementations
// (bench/compare_python_envs.py, which runs the originals on the same sequences).
//   BM_MinAtarStep/<Name>      Env::Step of MinAtar/<Name>-v0 with the original's defaults
//                              (sticky_action_prob 0.1, difficulty_ramping on); Step builds the
//                              observation vector. items/s = env steps/s.
//   BM_MinAtarStepObs/<Name>   the same, plus the observation copied into a float32 buffer, as a
//                              training loop would.
//   BM_MinAtarGame/<Name>      diagnostic: what Env::Step costs without its validation and its
//                              observation, like the original's act(): the same three steps as
//                              MinAtarEnv::Step (the sticky draw from the shared stream, the
//                              last executed action, the game's Act) on the env's own game and
//                              stream, and the game's Reset at an episode's end.
//   BM_MinAtarGameObs/<Name>   the same plus the observation as Env::Step writes it (a zeroed
//                              double buffer, Game::ObserveInto) copied into a float32 buffer,
//                              with a reused buffer instead of Env::Step's new Eigen::VectorXd.
//   BM_SpreadStep              MultiAgentEnv::Step of mpe/simple_spread (the MAPPO code's task:
//                              3 agents, 3 landmarks, episode_length 25).
//   BM_SpreadStepObs           the same, plus the 3 × 18 observations copied into a float32 buffer.
// A pass over the sequence is the Python loop's: Reset(seed), then one Step per action, Reset()
// (the stream carries on) whenever an episode ends; when the sequence runs out the next pass
// starts with Reset(seed) again (inside the timing, as the Python pass's own reset is).
//
// The sequences come from files when the environment variables name them:
//   MNEMO_ENV_SPEED_MINATAR_ACTIONS  one full-set action in [0, 6) per line
//   MNEMO_ENV_SPEED_SPREAD_ACTIONS   one line per step, the 3 agents' actions in [0, 5), "a,b,c"
//   MNEMO_ENV_SPEED_SEED             the env seed of every pass (default 1)
// and otherwise from splitmix64 seeded with 2026 (Steele et al. 2014: x += 0x9e3779b97f4a7c15,
// z = (x ^ x>>30)·0xbf58476d1ce4e5b9, z = (z ^ z>>27)·0x94d049bb133111eb, z ^ z>>31): MinAtar
// 20000 actions next() mod 6, simple_spread 5000 steps of 3 × (next() mod 5), agent 0 first.
// compare_python_envs.py writes the files from the same generator.
//
// Before timing, one untimed pass on a fresh env computes what the Python side checks (the label):
// steps, episodes (ends reached), return (sum of the rewards; simple_spread: agent 0's, the shared
// reward) and obs_sum (sum of every entry of every post-step observation).
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "envs/minatar/minatar_env.h"
#include "envs/mpe/multi_agent_registry.h"
#include "envs/registry.h"

namespace {

constexpr int kSpreadAgents = 3;
constexpr std::size_t kMinAtarDefaultSteps = 20000;
constexpr std::size_t kSpreadDefaultSteps = 5000;

struct SplitMix64 {
  std::uint64_t x;
  std::uint64_t Next() {
    x += 0x9e3779b97f4a7c15ULL;
    std::uint64_t z = x;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
};

std::uint64_t EnvSeed() {
  const char* text = std::getenv("MNEMO_ENV_SPEED_SEED");
  if (text == nullptr || *text == '\0') return 1;
  char* end = nullptr;
  const unsigned long long value = std::strtoull(text, &end, 10);
  if (*end != '\0' || value > 0xffffffffULL)
    throw std::invalid_argument(std::string("MNEMO_ENV_SPEED_SEED: '") + text +
                                "' is not an integer in [0, 4294967295]");
  return value;
}

// Reads one line per step of `width` comma-separated integers in [0, n).
std::vector<std::vector<int>> ReadActionFile(const char* variable, int width, int n) {
  const char* path = std::getenv(variable);
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(std::string(variable) + ": cannot open '" + path + "'");
  std::vector<std::vector<int>> steps;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<int> step;
    std::stringstream fields(line);
    std::string field;
    while (std::getline(fields, field, ',')) {
      std::size_t used = 0;
      int value = -1;
      try {
        value = std::stoi(field, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != field.size() || value < 0 || value >= n)
        throw std::invalid_argument(std::string(variable) + " line " +
                                    std::to_string(steps.size() + 1) + ": '" + field +
                                    "' is not an action in [0, " + std::to_string(n) + ")");
      step.push_back(value);
    }
    if (static_cast<int>(step.size()) != width)
      throw std::invalid_argument(
          std::string(variable) + " line " + std::to_string(steps.size() + 1) + ": " +
          std::to_string(step.size()) + " actions, expected " + std::to_string(width));
    steps.push_back(std::move(step));
  }
  if (steps.empty()) throw std::invalid_argument(std::string(variable) + ": no actions in file");
  return steps;
}

const std::vector<Eigen::VectorXd>& MinAtarActions() {
  static const std::vector<Eigen::VectorXd> actions = [] {
    std::vector<Eigen::VectorXd> out;
    if (std::getenv("MNEMO_ENV_SPEED_MINATAR_ACTIONS") != nullptr) {
      for (const auto& step : ReadActionFile("MNEMO_ENV_SPEED_MINATAR_ACTIONS", 1, 6))
        out.push_back(Eigen::VectorXd::Constant(1, step[0]));
    } else {
      SplitMix64 rng{2026};
      for (std::size_t t = 0; t < kMinAtarDefaultSteps; ++t)
        out.push_back(Eigen::VectorXd::Constant(1, static_cast<double>(rng.Next() % 6)));
    }
    return out;
  }();
  return actions;
}

const std::vector<std::vector<Eigen::VectorXd>>& SpreadActions() {
  static const std::vector<std::vector<Eigen::VectorXd>> actions = [] {
    std::vector<std::vector<Eigen::VectorXd>> out;
    if (std::getenv("MNEMO_ENV_SPEED_SPREAD_ACTIONS") != nullptr) {
      for (const auto& step : ReadActionFile("MNEMO_ENV_SPEED_SPREAD_ACTIONS", kSpreadAgents, 5)) {
        std::vector<Eigen::VectorXd> joint;
        for (int a : step) joint.push_back(Eigen::VectorXd::Constant(1, a));
        out.push_back(std::move(joint));
      }
    } else {
      SplitMix64 rng{2026};
      for (std::size_t t = 0; t < kSpreadDefaultSteps; ++t) {
        std::vector<Eigen::VectorXd> joint;
        for (int i = 0; i < kSpreadAgents; ++i)
          joint.push_back(Eigen::VectorXd::Constant(1, static_cast<double>(rng.Next() % 5)));
        out.push_back(std::move(joint));
      }
    }
    return out;
  }();
  return actions;
}

// Runs the setup (reading the seed and the action files, the checking pass); a bad file or seed
// ends this benchmark with the message naming the variable and the value.
template <class Setup>
bool Prepare(benchmark::State& state, Setup&& setup) {
  try {
    setup();
    return true;
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return false;
  }
}

// The float32 copy of an observation, as a training loop makes it (numpy's astype on the Python
// side). Four entries per iteration, so that -O2 turns the body into two packed conversions: the
// one-at-a-time loop (and Eigen's cast) compiled to a scalar cvtsd2ss chain, measured at 0.3 to
// 0.8 ns per entry here: more than the whole step of most games.
void CopyAsFloat(const double* in, float* out, std::size_t n) {
  std::size_t k = 0;
  for (; k + 4 <= n; k += 4) {
    out[k] = static_cast<float>(in[k]);
    out[k + 1] = static_cast<float>(in[k + 1]);
    out[k + 2] = static_cast<float>(in[k + 2]);
    out[k + 3] = static_cast<float>(in[k + 3]);
  }
  for (; k < n; ++k) out[k] = static_cast<float>(in[k]);
}

std::string CheckLabel(std::size_t steps, long episodes, double total_return, double obs_sum) {
  char text[160];
  std::snprintf(text, sizeof text, "steps=%zu episodes=%ld return=%.17g obs_sum=%.17g", steps,
                episodes, total_return, obs_sum);
  return text;
}

// The untimed checking pass of a MinAtar game on a fresh env.
std::string MinAtarCheck(const std::string& id, std::uint64_t seed) {
  auto env = mnemo::envs::Make(id);
  env->Reset(seed);
  long episodes = 0;
  double total_return = 0.0, obs_sum = 0.0;
  for (const Eigen::VectorXd& a : MinAtarActions()) {
    const auto result = env->Step(a);
    total_return += result.reward;
    obs_sum += result.observation.sum();
    if (result.terminated || result.truncated) {
      ++episodes;
      env->Reset();
    }
  }
  return CheckLabel(MinAtarActions().size(), episodes, total_return, obs_sum);
}

void BM_MinAtar(benchmark::State& state, const std::string& id, bool copy_observation) {
  std::uint64_t seed = 0;
  if (!Prepare(state, [&] {
        seed = EnvSeed();
        state.SetLabel(MinAtarCheck(id, seed));
      }))
    return;
  const std::vector<Eigen::VectorXd>& actions = MinAtarActions();
  auto env = mnemo::envs::Make(id);
  std::vector<float> buffer(static_cast<std::size_t>(env->observation_space().dim()));
  env->Reset(seed);
  std::size_t t = 0;
  for (auto _ : state) {
    if (t == actions.size()) {
      env->Reset(seed);
      t = 0;
    }
    const auto result = env->Step(actions[t++]);
    if (copy_observation) {
      CopyAsFloat(result.observation.data(), buffer.data(), buffer.size());
      benchmark::DoNotOptimize(buffer.data());
    }
    if (result.terminated || result.truncated) env->Reset();
    benchmark::DoNotOptimize(result.reward);
  }
  state.SetItemsProcessed(state.iterations());
}

// The wrapper's step on the bare game (envs/minatar/minatar_env.h, Step (1)–(4)).
struct MinAtarCore {
  mnemo::envs::MinAtarEnv& env;
  int last_action = 0;  // the wrapper's last_action: 0 at construction, kept across resets

  int Step(int action) {
    if (env.rng().RandomSample() < env.options().sticky_action_prob) action = last_action;
    last_action = action;
    return env.game().Act(action, env.rng());
  }
};

mnemo::envs::MinAtarEnv& AsMinAtar(mnemo::envs::Env& env) {
  auto* minatar = dynamic_cast<mnemo::envs::MinAtarEnv*>(&env);
  if (minatar == nullptr) throw std::logic_error(env.id() + " is not a bare MinAtarEnv");
  return *minatar;
}

std::string MinAtarCoreCheck(const std::string& id, std::uint64_t seed) {
  auto env = mnemo::envs::MakeUnlimited(id);
  MinAtarCore core{AsMinAtar(*env)};
  core.env.Reset(seed);
  long episodes = 0;
  double total_return = 0.0, obs_sum = 0.0;
  for (const Eigen::VectorXd& a : MinAtarActions()) {
    total_return += core.Step(static_cast<int>(a(0)));
    obs_sum += core.env.game().Observe().Count();
    if (core.env.game().terminal()) {
      ++episodes;
      core.env.game().Reset(core.env.rng());
    }
  }
  return CheckLabel(MinAtarActions().size(), episodes, total_return, obs_sum);
}

void BM_MinAtarGame(benchmark::State& state, const std::string& id, bool copy_observation) {
  std::uint64_t seed = 0;
  if (!Prepare(state, [&] {
        seed = EnvSeed();
        state.SetLabel(MinAtarCoreCheck(id, seed));
      }))
    return;
  std::vector<int> actions;
  for (const Eigen::VectorXd& a : MinAtarActions()) actions.push_back(static_cast<int>(a(0)));
  auto env = mnemo::envs::MakeUnlimited(id);
  MinAtarCore core{AsMinAtar(*env)};
  mnemo::envs::minatar::Game& game = core.env.game();
  std::vector<float> buffer(static_cast<std::size_t>(env->observation_space().dim()));
  Eigen::VectorXd observation(static_cast<Eigen::Index>(buffer.size()));
  core.env.Reset(seed);
  std::size_t t = 0;
  for (auto _ : state) {
    if (t == actions.size()) {
      core.env.Reset(seed);
      t = 0;
    }
    const int reward = core.Step(actions[t++]);
    if (copy_observation) {
      observation.setZero();
      game.ObserveInto(observation.data());
      CopyAsFloat(observation.data(), buffer.data(), buffer.size());
      benchmark::DoNotOptimize(buffer.data());
    }
    if (game.terminal()) game.Reset(core.env.rng());
    benchmark::DoNotOptimize(reward);
  }
  state.SetItemsProcessed(state.iterations());
}

std::string SpreadCheck(std::uint64_t seed) {
  auto env = mnemo::envs::MakeMultiAgent("mpe/simple_spread");
  env->Reset(seed);
  long episodes = 0;
  double total_return = 0.0, obs_sum = 0.0;
  for (const auto& joint : SpreadActions()) {
    const auto result = env->Step(joint);
    total_return += result.rewards(0);
    for (const Eigen::VectorXd& o : result.observations) obs_sum += o.sum();
    if (result.done()) {
      ++episodes;
      env->Reset();
    }
  }
  return CheckLabel(SpreadActions().size(), episodes, total_return, obs_sum);
}

void BM_Spread(benchmark::State& state, bool copy_observation) {
  std::uint64_t seed = 0;
  if (!Prepare(state, [&] {
        seed = EnvSeed();
        state.SetLabel(SpreadCheck(seed));
      }))
    return;
  const auto& actions = SpreadActions();
  auto env = mnemo::envs::MakeMultiAgent("mpe/simple_spread");
  const int obs_dim = env->observation_space(0).dim();
  std::vector<float> buffer(static_cast<std::size_t>(env->num_agents() * obs_dim));
  env->Reset(seed);
  std::size_t t = 0;
  for (auto _ : state) {
    if (t == actions.size()) {
      env->Reset(seed);
      t = 0;
    }
    const auto result = env->Step(actions[t++]);
    if (copy_observation) {
      float* out = buffer.data();
      for (const Eigen::VectorXd& o : result.observations)
        for (Eigen::Index k = 0; k < o.size(); ++k) *out++ = static_cast<float>(o(k));
      benchmark::DoNotOptimize(buffer.data());
    }
    if (result.done()) env->Reset();
    benchmark::DoNotOptimize(result.rewards.data());
  }
  state.SetItemsProcessed(state.iterations());
}

const bool registered = [] {
  for (const std::string name : {"Asterix", "Breakout", "Freeway", "Seaquest", "SpaceInvaders"}) {
    const std::string id = "MinAtar/" + name + "-v0";
    benchmark::RegisterBenchmark(("BM_MinAtarStep/" + name).c_str(), BM_MinAtar, id, false);
    benchmark::RegisterBenchmark(("BM_MinAtarStepObs/" + name).c_str(), BM_MinAtar, id, true);
    benchmark::RegisterBenchmark(("BM_MinAtarGame/" + name).c_str(), BM_MinAtarGame, id, false);
    benchmark::RegisterBenchmark(("BM_MinAtarGameObs/" + name).c_str(), BM_MinAtarGame, id, true);
  }
  benchmark::RegisterBenchmark("BM_SpreadStep", BM_Spread, false);
  benchmark::RegisterBenchmark("BM_SpreadStepObs", BM_Spread, true);
  return true;
}();

}  // namespace
