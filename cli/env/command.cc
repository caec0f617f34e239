#include "cli/env/command.h"

#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "cli/common/args.h"
#include "cli/common/output_file.h"
#include "core/errors.h"
#include "core/float32.h"
#include "core/rng.h"
#include "envs/heuristic.h"
#include "envs/minatar/minatar_env.h"
#include "envs/mpe/multi_agent_registry.h"
#include "envs/mpe/simple_spread.h"
#include "envs/mujoco/mujoco_env.h"
#include "envs/registry.h"
#include "envs/wrappers/time_limit.h"

namespace mnemo::envcli {
namespace {

using envs::Env;
using envs::Space;

using cli::Fail;

std::vector<double> ToVector(const Eigen::VectorXd& v) {
  return {v.data(), v.data() + v.size()};
}

std::string ActionText(const Space& space) {
  return space.is_discrete() ? fmt::format("Discrete({})", space.n())
                             : fmt::format("{}", space.dim());
}

// The TimeLimit of a registry-made env (0 if none).
int MaxEpisodeSteps(Env& env) {
  if (auto* limit = dynamic_cast<envs::TimeLimit*>(&env)) return limit->max_episode_steps();
  return 0;
}

envs::Options ParseOptions(const std::vector<std::string>& words) {
  envs::Options options;
  try {
    options = envs::Options::Parse(words);
  } catch (const mnemo::InvalidArgument& e) {
    Fail(fmt::format("--option: {}", e.what()), cli::kExitUsage);
  }
  // The registry reads a negative limit as "none"; on the command line it is a typo.
  if (const auto it = options.values().find("max_episode_steps"); it != options.values().end())
    if (const double* steps = std::get_if<double>(&it->second); steps != nullptr && *steps < 0)
      Fail(fmt::format("--option max_episode_steps: must be >= 0, 0 removing the time limit (got "
                       "{})",
                       FormatNumber(*steps)),
           cli::kExitUsage);
  return options;
}

std::unique_ptr<Env> MakeOrFail(const std::string& id, const envs::Options& options) {
  try {
    return envs::Make(id, options);
  } catch (const mnemo::InvalidArgument& e) {
    Fail(e.what(), cli::kExitUsage);
  } catch (const std::exception& e) {
    Fail(fmt::format("{}: cannot be made: {}", id, e.what()), cli::kExitFailure);
  }
}

// Every id that can be made is listed; one that cannot (e.g. the MuJoCo assets are not where
// MujocoAssetsDir() looks) is reported on stderr and the exit status is 1.
void List(bool json) {
  nlohmann::json out = nlohmann::json::array();
  if (!json)
    std::cout << fmt::format("{:<28} {:<8} {:>7} {:>12} {:>9}\n", "id", "family", "obs_dim", "act",
                             "max_steps");
  int unavailable = 0;
  for (const envs::EnvSpec& spec : envs::RegisteredEnvs()) {
    std::unique_ptr<Env> env;
    try {
      env = envs::Make(spec.id);
    } catch (const std::exception& e) {
      std::cerr << fmt::format("mnemo env list: {} cannot be made: {}\n", spec.id, e.what());
      ++unavailable;
      continue;
    }
    const Space& obs = env->observation_space();
    const Space& act = env->action_space();
    if (json) {
      out.push_back(
          {{"id", spec.id},
           {"family", spec.family},
           {"obs_dim", obs.dim()},
           {"act_dim", act.dim()},
           {"discrete_actions", act.is_discrete() ? nlohmann::json(act.n()) : nullptr},
           {"max_episode_steps", spec.max_episode_steps},
           {"reward_threshold", spec.reward_threshold ? nlohmann::json(*spec.reward_threshold)
                                                      : nlohmann::json(nullptr)}});
    } else {
      std::cout << fmt::format("{:<28} {:<8} {:>7} {:>12} {:>9}\n", spec.id, spec.family, obs.dim(),
                               ActionText(act), spec.max_episode_steps);
    }
  }
  // The multi-agent tasks (envs/mpe/, `mnemo train --algo mappo`): one row each, with agent 0's
  // observation and action spaces (the agents of these tasks share them) and the agent count.
  for (const std::string& id : envs::MultiAgentIds()) {
    const std::unique_ptr<envs::MultiAgentEnv> env = envs::MakeMultiAgent(id);
    const Space& obs = env->observation_space(0);
    const Space& act = env->action_space(0);
    if (json) {
      out.push_back({{"id", id},
                     {"family", "mpe"},
                     {"agents", env->num_agents()},
                     {"obs_dim", obs.dim()},
                     {"act_dim", act.dim()},
                     {"discrete_actions", act.is_discrete() ? nlohmann::json(act.n()) : nullptr},
                     {"state_dim", env->state_space().dim()},
                     {"max_episode_steps", env->horizon()},
                     {"reward_threshold", nullptr}});
    } else {
      std::cout << fmt::format("{:<28} {:<8} {:>7} {:>12} {:>9}  ({} agents; per agent)\n", id,
                               "mpe", obs.dim(), ActionText(act), env->horizon(),
                               env->num_agents());
    }
  }
  if (json) std::cout << out.dump(2) << "\n";
  if (unavailable > 0)
    Fail(fmt::format("mnemo env list: {} environment(s) cannot be made (listed above); the MuJoCo "
                     "tasks read their XML files from {} (set MNEMO_ASSETS_DIR to change it)",
                     unavailable, envs::MujocoAssetsDir()),
         cli::kExitFailure);
}

std::unique_ptr<envs::MultiAgentEnv> MakeMultiAgentOrFail(const std::string& id,
                                                          const envs::Options& options) {
  try {
    return envs::MakeMultiAgent(id, options);
  } catch (const mnemo::InvalidArgument& e) {
    Fail(e.what(), cli::kExitUsage);
  } catch (const std::exception& e) {
    Fail(fmt::format("{}: cannot be made: {}", id, e.what()), cli::kExitFailure);
  }
}

// A multi-agent task (envs/mpe/multi_agent_registry.h): every agent's spaces and the centralised
// state the MAPPO critic gets.
void DescribeMultiAgent(const std::string& id,
                        const std::vector<std::string>& option_words,
                        bool json) {
  auto env = MakeMultiAgentOrFail(id, ParseOptions(option_words));
  nlohmann::json agents = nlohmann::json::array();
  for (int i = 0; i < env->num_agents(); ++i) {
    const Space& obs = env->observation_space(i);
    const Space& act = env->action_space(i);
    nlohmann::json agent = {{"agent", i},
                            {"obs_dim", obs.dim()},
                            {"obs_dtype", envs::ToString(obs.dtype())},
                            {"act_dim", act.dim()},
                            {"act_dtype", envs::ToString(act.dtype())}};
    if (act.is_discrete()) agent["discrete_actions"] = act.n();
    agents.push_back(agent);
  }
  nlohmann::json out = {{"id", env->id()},
                        {"family", "mpe"},
                        {"multi_agent", true},
                        {"num_agents", env->num_agents()},
                        {"agents", agents},
                        {"state_dim", env->state_space().dim()},
                        {"state_dtype", envs::ToString(env->state_space().dtype())},
                        {"state", "the agents' observations concatenated in agent order"},
                        {"horizon", env->horizon()}};
  if (const auto* spread = dynamic_cast<const envs::SimpleSpread*>(env.get())) {
    out["dt"] = envs::SimpleSpread::kDt;
    out["num_landmarks"] = spread->num_landmarks();
    out["shared_reward"] = spread->options().variant == envs::SimpleSpreadOptions::Variant::kMappo;
  }
  if (json) {
    std::cout << out.dump(2) << "\n";
    return;
  }
  for (const auto& [key, value] : out.items()) {
    if (key == "agents") continue;
    std::cout << fmt::format("{:<18} {}\n", key, value.dump());
  }
  for (const nlohmann::json& agent : agents)
    std::cout << fmt::format("agent {:<12} obs {} {}, action {}\n", agent["agent"].dump(),
                             agent["obs_dim"].dump(), agent["obs_dtype"].get<std::string>(),
                             agent.contains("discrete_actions")
                                 ? fmt::format("Discrete({})", agent["discrete_actions"].dump())
                                 : agent["act_dim"].dump());
}

void Describe(const std::string& id, const std::vector<std::string>& option_words, bool json) {
  if (envs::IsMultiAgentId(id)) {
    DescribeMultiAgent(id, option_words, json);
    return;
  }
  auto env = MakeOrFail(id, ParseOptions(option_words));
  const Space& act = env->action_space();
  nlohmann::json out = {{"id", env->id()},
                        {"family", envs::FindEnv(id).family},
                        {"obs_dim", env->observation_space().dim()},
                        {"obs_dtype", envs::ToString(env->observation_space().dtype())},
                        {"act_dim", act.dim()},
                        {"act_dtype", envs::ToString(act.dtype())},
                        {"dt", env->dt()},
                        {"max_episode_steps", MaxEpisodeSteps(*env)}};
  if (act.is_discrete()) {
    out["discrete_actions"] = act.n();
  } else {
    out["action_low"] = ToVector(act.low());
    out["action_high"] = ToVector(act.high());
  }
  out["frame_skip"] = nullptr;
  if (const auto* minatar = dynamic_cast<const envs::MinAtarEnv*>(&env->Unwrapped())) {
    // The flat observation is the [y][x][channel] grid, channel fastest (envs/minatar/game.h).
    out["observation_shape"] = {10, 10, minatar->num_channels()};
    out["channels"] = minatar->channel_names();
  }
  if (auto* mj = dynamic_cast<envs::MujocoEnv*>(&env->Unwrapped())) {
    const mjModel* m = mj->model();
    out["frame_skip"] = mj->frame_skip();
    out["xml_file"] = mj->xml_path();
    out["timestep"] = m->opt.timestep;
    out["body_mass"] = std::vector<double>(m->body_mass, m->body_mass + m->nbody);
    nlohmann::json ranges = nlohmann::json::array(), gears = nlohmann::json::array(),
                   ctrl = nlohmann::json::array();
    for (int j = 0; j < m->njnt; ++j)
      ranges.push_back(m->jnt_limited[j]
                           ? nlohmann::json({m->jnt_range[2 * j], m->jnt_range[2 * j + 1]})
                           : nlohmann::json(nullptr));
    for (int a = 0; a < m->nu; ++a) {
      gears.push_back(m->actuator_gear[6 * a]);
      ctrl.push_back({m->actuator_ctrlrange[2 * a], m->actuator_ctrlrange[2 * a + 1]});
    }
    out["jnt_range"] = ranges;  // null for an unlimited joint
    out["gear"] = gears;
    out["ctrlrange"] = ctrl;
    out["nq"] = m->nq;
    out["nv"] = m->nv;
    out["nu"] = m->nu;
    out["nbody"] = m->nbody;
  }
  if (json) {
    std::cout << out.dump(2) << "\n";
    return;
  }
  for (const auto& [key, value] : out.items())
    std::cout << fmt::format("{:<18} {}\n", key, value.dump());
}

struct RolloutArgs {
  std::string id;
  std::string policy = "random";
  int episodes = 10;
  std::uint64_t seed = 0;
  std::vector<std::string> options;
  std::string csv_path;
  // The rollout's own bound on an episode's length, whatever the task's time limit (which
  // `-o max_episode_steps=0` removes): an episode that reaches it is cut ("max-steps").
  int max_steps = 10000;
  // Replay these actions (one per line) in order, carrying on across episodes, instead of a policy.
  std::string actions_path;
  bool episodes_given = false;  // --episodes on the command line (with --actions: else unbounded)
};

// The comma-separated numbers of one --actions line; `bad(problem)` reports a word that is not a
// finite number (and does not return).
template <class Bad>
std::vector<double> ParseActionValues(const std::string& line, const Bad& bad) {
  std::vector<double> values;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    const std::string word =
        line.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(word, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || word.find_first_not_of(" \t", used) != std::string::npos)
      bad(fmt::format("'{}' is not a number", word));
    if (!std::isfinite(v)) bad(fmt::format("'{}' is not finite", word));
    values.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return values;
}

// The actions of --actions FILE: one per line, an integer for a Discrete space, DIM
// comma-separated numbers for a Box. A malformed line, or an action outside the space (a Box's
// bounds included), is a usage error naming the line and its text.
std::vector<Eigen::VectorXd> ReadActions(const std::string& path, const Space& space) {
  std::ifstream in(path);
  if (!in) Fail(fmt::format("--actions: cannot open '{}'", path), cli::kExitUsage);
  std::vector<Eigen::VectorXd> actions;
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto bad = [&](const std::string& problem) {
      Fail(fmt::format("--actions {} line {}: {} (got '{}')", path, line_number, problem, line),
           cli::kExitUsage);
    };
    const std::vector<double> values = ParseActionValues(line, bad);
    if (static_cast<int>(values.size()) != space.dim())
      bad(fmt::format("expected {} value(s), one per action coordinate, found {}", space.dim(),
                      values.size()));
    const Eigen::VectorXd a = Eigen::Map<const Eigen::VectorXd>(values.data(), space.dim());
    if (space.is_discrete() && !space.Contains(a))
      bad(fmt::format("expected an integer action in [0, {})", space.n()));
    if (!space.is_discrete())
      for (int i = 0; i < space.dim(); ++i)
        if (a(i) < space.low()(i) || a(i) > space.high()(i))
          bad(fmt::format("coordinate {} = {} is outside the action space {}", i,
                          FormatNumber(a(i)), space.ToString()));
    actions.push_back(a);
  }
  if (actions.empty()) Fail(fmt::format("--actions {}: no actions", path), cli::kExitUsage);
  return actions;
}

// The actions of --actions FILE for a multi-agent task: one line per step holding every agent's
// action in agent order, comma-separated (N integers for N Discrete agents). A malformed line or an
// action outside an agent's space is a usage error naming the line, the agent and its text.
std::vector<std::vector<Eigen::VectorXd>> ReadMultiAgentActions(const std::string& path,
                                                                const envs::MultiAgentEnv& env) {
  std::ifstream in(path);
  if (!in) Fail(fmt::format("--actions: cannot open '{}'", path), cli::kExitUsage);
  int total = 0;
  for (int i = 0; i < env.num_agents(); ++i) total += env.action_space(i).dim();
  std::vector<std::vector<Eigen::VectorXd>> steps;
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto bad = [&](const std::string& problem) {
      Fail(fmt::format("--actions {} line {}: {} (got '{}')", path, line_number, problem, line),
           cli::kExitUsage);
    };
    const std::vector<double> values = ParseActionValues(line, bad);
    if (static_cast<int>(values.size()) != total)
      bad(fmt::format("expected {} value(s), the {} agents' actions in agent order, found {}",
                      total, env.num_agents(), values.size()));
    std::vector<Eigen::VectorXd> actions;
    int k = 0;
    for (int i = 0; i < env.num_agents(); ++i) {
      const Space& space = env.action_space(i);
      const Eigen::VectorXd a = Eigen::Map<const Eigen::VectorXd>(values.data() + k, space.dim());
      k += space.dim();
      if (space.is_discrete() && !space.Contains(a))
        bad(fmt::format("agent {}: expected an integer action in [0, {})", i, space.n()));
      if (!space.is_discrete())
        for (int c = 0; c < space.dim(); ++c)
          if (a(c) < space.low()(c) || a(c) > space.high()(c))
            bad(fmt::format("agent {}: coordinate {} = {} is outside the action space {}", i, c,
                            FormatNumber(a(c)), space.ToString()));
      actions.push_back(a);
    }
    steps.push_back(std::move(actions));
  }
  if (steps.empty()) Fail(fmt::format("--actions {}: no actions", path), cli::kExitUsage);
  return steps;
}

// `mnemo env rollout` for a multi-agent task. Episode k is reset with seed S + k and ends when the
// team is done (or after --max-steps). The CSV has one row per step: episode, step, reward (the
// mean over the agents: the shared reward itself for a collaborative task, MAPPO's
// average_episode_rewards per step), terminated, truncated, reward_0 … reward_{N−1} (what each
// agent received), action_<i> (action_<i>_<c> for a Box), obs_<i>_<k>.
void RolloutMultiAgent(const RolloutArgs& args, int episodes) {
  if (args.policy != "random" && args.policy != "zero")
    Fail(fmt::format("--policy: '{}' is not available for the multi-agent task {}; valid: random, "
                     "zero",
                     args.policy, args.id),
         cli::kExitUsage);
  auto env = MakeMultiAgentOrFail(args.id, ParseOptions(args.options));
  const int n = env->num_agents();
  const bool replay = !args.actions_path.empty();
  std::vector<std::vector<Eigen::VectorXd>> recorded;
  if (replay) {
    recorded = ReadMultiAgentActions(args.actions_path, *env);
    if (!args.episodes_given)
      episodes =
          static_cast<int>(std::min<std::size_t>(recorded.size(), std::numeric_limits<int>::max()));
    if (args.seed >
        std::numeric_limits<std::uint64_t>::max() - static_cast<std::uint64_t>(episodes - 1))
      Fail(fmt::format("--seed: S + (episodes - 1) must be at most {} (got S = {})",
                       std::numeric_limits<std::uint64_t>::max(), args.seed),
           cli::kExitUsage);
  }
  Rng policy_rng(args.seed ^ 0x9E3779B97F4A7C15ULL);
  const auto policy_action = [&](int agent) {
    const Space& act = env->action_space(agent);
    Eigen::VectorXd a = Eigen::VectorXd::Zero(act.dim());
    if (args.policy == "zero") return a;
    if (act.is_discrete()) {
      a(0) = static_cast<double>(policy_rng.Below(static_cast<std::uint64_t>(act.n())));
    } else {
      for (int c = 0; c < act.dim(); ++c)
        a(c) = RoundToFloat32(policy_rng.Uniform(act.low()(c), act.high()(c)));
    }
    return a;
  };
  std::optional<cli::OutputFile> csv_file;
  std::ostream& report = args.csv_path == "-" ? std::cerr : std::cout;
  if (!args.csv_path.empty()) {
    try {
      csv_file.emplace(cli::ResolveOutput("--csv", args.csv_path));
    } catch (const cli::FileError& e) {
      Fail(fmt::format("mnemo env rollout: {}", e.what()), cli::kExitUsage);
    }
    std::ostream& csv = csv_file->stream();
    csv << "episode,step,reward,terminated,truncated";
    for (int i = 0; i < n; ++i) csv << ",reward_" << i;
    for (int i = 0; i < n; ++i) {
      const int dim = env->action_space(i).dim();
      for (int c = 0; c < dim; ++c)
        csv << ",action_" << i << (dim > 1 ? "_" + std::to_string(c) : "");
    }
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < env->observation_space(i).dim(); ++k) csv << ",obs_" << i << "_" << k;
    csv << "\n";
  }
  if (replay)
    report << fmt::format("{} agents={} actions={} ({} steps) episodes<={} seed={}\n", env->id(), n,
                          args.actions_path, recorded.size(), episodes, args.seed);
  else
    report << fmt::format("{} agents={} policy={} episodes={} seed={}\n", env->id(), n, args.policy,
                          episodes, args.seed);
  report << fmt::format("{:>7} {:>14} {:>7} {:>10}\n", "episode", "return", "length", "ending");
  std::size_t next_action = 0;
  double return_sum = 0.0, length_sum = 0.0;
  int episodes_run = 0;
  try {
    for (int k = 0; k < episodes && (!replay || next_action < recorded.size()); ++k) {
      env->Reset(args.seed + static_cast<std::uint64_t>(k));
      double episode_return = 0.0;
      int length = 0;
      envs::MultiAgentStepResult r;
      bool cut = false, used_up = false;
      do {
        if (length == args.max_steps) {
          cut = true;
          break;
        }
        if (replay && next_action == recorded.size()) {
          used_up = true;
          break;
        }
        std::vector<Eigen::VectorXd> actions;
        if (replay) {
          actions = recorded[next_action++];
        } else {
          for (int i = 0; i < n; ++i) actions.push_back(policy_action(i));
        }
        r = env->Step(actions);
        // The mean over the agents; exactly the shared reward when every agent receives it.
        const bool shared = (r.rewards.array() == r.rewards(0)).all();
        const double reward = shared ? r.rewards(0) : r.rewards.mean();
        episode_return += reward;
        ++length;
        if (csv_file) {
          std::ostream& csv = csv_file->stream();
          csv << k << "," << length << "," << fmt::format("{:.17g}", reward) << "," << r.terminated
              << "," << (r.truncated || (!r.terminated && length == args.max_steps));
          for (int i = 0; i < n; ++i) csv << "," << fmt::format("{:.17g}", r.rewards(i));
          for (const Eigen::VectorXd& a : actions)
            for (int c = 0; c < a.size(); ++c) csv << "," << fmt::format("{:.9g}", a(c));
          for (const Eigen::VectorXd& o : r.observations)
            for (int c = 0; c < o.size(); ++c) csv << "," << fmt::format("{:.17g}", o(c));
          csv << "\n";
        }
      } while (!r.done());
      if (csv_file && !csv_file->good()) csv_file->Commit();  // throws the write error
      report << fmt::format("{:>7} {:>14.4f} {:>7} {:>10}\n", k, episode_return, length,
                            cut            ? "max-steps"
                            : used_up      ? "actions-end"
                            : r.terminated ? "terminated"
                                           : "truncated");
      return_sum += episode_return;
      length_sum += length;
      ++episodes_run;
    }
    if (csv_file) csv_file->Commit();
  } catch (const cli::FileError& e) {
    Fail(fmt::format("mnemo env rollout: {}", e.what()), cli::kExitFailure);
  } catch (const std::exception& e) {
    Fail(std::string("rollout failed: ") + e.what(), cli::kExitFailure);
  }
  if (replay && next_action < recorded.size())
    std::cerr << fmt::format(
        "note: {} of the {} action lines of {} were not used (--episodes {})\n",
        recorded.size() - next_action, recorded.size(), args.actions_path, episodes);
  report << fmt::format("mean return {:.4f}  mean length {:.1f}  over {} episodes\n",
                        return_sum / episodes_run, length_sum / episodes_run, episodes_run);
}

void Rollout(const RolloutArgs& args) {
  if (args.episodes < 1)
    Fail(fmt::format("--episodes: must be at least 1 (got {})", args.episodes), cli::kExitUsage);
  if (args.max_steps < 1)
    Fail(fmt::format("--max-steps: must be at least 1 (got {})", args.max_steps), cli::kExitUsage);
  const auto check_seed = [&](int episodes) {
    if (args.seed >
        std::numeric_limits<std::uint64_t>::max() - static_cast<std::uint64_t>(episodes - 1))
      Fail(fmt::format(
               "--seed: episode k is seeded with S + k, so S + (episodes - 1) must be at most "
               "{} (got S = {}, --episodes {})",
               std::numeric_limits<std::uint64_t>::max(), args.seed, episodes),
           cli::kExitUsage);
  };
  check_seed(args.episodes);
  if (envs::IsMultiAgentId(args.id)) {
    RolloutMultiAgent(args, args.episodes);
    return;
  }
  if (args.policy != "random" && args.policy != "zero" && args.policy != "heuristic")
    Fail(fmt::format("--policy: unknown policy '{}'; valid: random, zero, heuristic", args.policy),
         cli::kExitUsage);
  auto env = MakeOrFail(args.id, ParseOptions(args.options));
  const Space& act = env->action_space();
  const bool replay = !args.actions_path.empty();
  std::vector<Eigen::VectorXd> recorded;
  int episodes = args.episodes;
  if (replay) {
    recorded = ReadActions(args.actions_path, act);
    // Every episode takes at least one action: without --episodes, the file bounds the rollout.
    if (!args.episodes_given)
      episodes =
          static_cast<int>(std::min<std::size_t>(recorded.size(), std::numeric_limits<int>::max()));
    check_seed(episodes);
  }
  std::size_t next_action = 0;
  std::unique_ptr<envs::HeuristicController> heuristic;
  if (args.policy == "heuristic") {
    try {
      heuristic = envs::MakeHeuristic(env->id());
    } catch (const mnemo::InvalidArgument& e) {
      Fail(e.what(), cli::kExitUsage);
    }
  }
  if (MaxEpisodeSteps(*env) > args.max_steps)
    std::cerr << fmt::format(
        "note: --max-steps {} is below {}'s time limit {}; episodes are cut at {} steps\n",
        args.max_steps, env->id(), MaxEpisodeSteps(*env), args.max_steps);
  if (MaxEpisodeSteps(*env) == 0)
    std::cerr << fmt::format(
        "note: {} has no time limit here; episodes end on termination or after --max-steps {}\n",
        env->id(), args.max_steps);
  // The random policy's own stream, apart from the env's (as action_space.seed in Gymnasium).
  Rng policy_rng(args.seed ^ 0x9E3779B97F4A7C15ULL);
  const auto random_action = [&] {
    Eigen::VectorXd a(act.dim());
    if (act.is_discrete()) {
      a(0) = static_cast<double>(policy_rng.Below(static_cast<std::uint64_t>(act.n())));
    } else {
      for (int i = 0; i < act.dim(); ++i)
        a(i) = RoundToFloat32(policy_rng.Uniform(act.low()(i), act.high()(i)));  // float32 sample
    }
    return a;
  };

  // The CSV file is checked and opened before the first step; it replaces FILE once every episode
  // has been written (cli/common/output_file.h).
  std::optional<cli::OutputFile> csv_file;
  // With the steps on stdout (--csv -), the episode table goes to stderr.
  std::ostream& report = args.csv_path == "-" ? std::cerr : std::cout;
  if (!args.csv_path.empty()) {
    try {
      csv_file.emplace(cli::ResolveOutput("--csv", args.csv_path));
    } catch (const cli::FileError& e) {
      Fail(fmt::format("mnemo env rollout: {}", e.what()), cli::kExitUsage);
    }
    std::ostream& csv = csv_file->stream();
    csv << "episode,step,reward,terminated,truncated";
    for (int i = 0; i < act.dim(); ++i) csv << ",action_" << i;
    for (int i = 0; i < env->observation_space().dim(); ++i) csv << ",obs_" << i;
    csv << "\n";
  }
  if (replay)
    report << fmt::format("{} actions={} ({} steps) episodes<={} seed={}\n", env->id(),
                          args.actions_path, recorded.size(), episodes, args.seed);
  else
    report << fmt::format("{} policy={} episodes={} seed={}\n", env->id(), args.policy,
                          args.episodes, args.seed);
  report << fmt::format("{:>7} {:>14} {:>7} {:>10}\n", "episode", "return", "length", "ending");
  double return_sum = 0.0, length_sum = 0.0;
  int episodes_run = 0;
  const auto check_csv = [&] {
    if (csv_file && !csv_file->good()) csv_file->Commit();  // throws the write error
  };
  try {
    for (int k = 0; k < episodes && (!replay || next_action < recorded.size()); ++k) {
      Eigen::VectorXd obs = env->Reset(args.seed + static_cast<std::uint64_t>(k));
      if (heuristic) heuristic->Reset();
      double episode_return = 0.0;
      int length = 0;
      envs::StepResult r;
      bool cut = false, used_up = false;
      do {
        if (length == args.max_steps) {
          cut = true;
          break;
        }
        if (replay && next_action == recorded.size()) {
          used_up = true;
          break;
        }
        const Eigen::VectorXd a = replay                    ? recorded[next_action++]
                                  : args.policy == "zero"   ? Eigen::VectorXd::Zero(act.dim())
                                  : args.policy == "random" ? random_action()
                                                            : heuristic->Act(obs);
        r = env->Step(a);
        obs = r.observation;
        episode_return += r.reward;
        ++length;
        if (csv_file) {
          std::ostream& csv = csv_file->stream();
          csv << k << "," << length << "," << fmt::format("{:.17g}", r.reward) << ","
              << r.terminated << ","
              << (r.truncated || (!r.terminated && length == args.max_steps));
          for (int i = 0; i < a.size(); ++i) csv << "," << fmt::format("{:.9g}", a(i));
          for (int i = 0; i < obs.size(); ++i) csv << "," << fmt::format("{:.17g}", obs(i));
          csv << "\n";
        }
      } while (!r.terminated && !r.truncated);
      check_csv();
      report << fmt::format("{:>7} {:>14.4f} {:>7} {:>10}\n", k, episode_return, length,
                            cut            ? "max-steps"
                            : used_up      ? "actions-end"
                            : r.terminated ? "terminated"
                                           : "truncated");
      return_sum += episode_return;
      length_sum += length;
      ++episodes_run;
    }
    if (csv_file) csv_file->Commit();
  } catch (const cli::FileError& e) {
    Fail(fmt::format("mnemo env rollout: {}", e.what()), cli::kExitFailure);
  } catch (const std::exception& e) {
    Fail(std::string("rollout failed: ") + e.what(), cli::kExitFailure);
  }
  if (replay && next_action < recorded.size())
    std::cerr << fmt::format("note: {} of the {} actions of {} were not used (--episodes {})\n",
                             recorded.size() - next_action, recorded.size(), args.actions_path,
                             episodes);
  report << fmt::format("mean return {:.4f}  mean length {:.1f}  over {} episodes\n",
                        return_sum / episodes_run, length_sum / episodes_run, episodes_run);
}

}  // namespace

void AddEnvCommand(CLI::App& app) {
  CLI::App* env = app.add_subcommand("env", "The registered environments: list, describe, rollout");
  env->require_subcommand(1);
  env->footer(
      "The MuJoCo tasks read their XML files from $MNEMO_ASSETS_DIR if it is set, else from the\n"
      "installed share/mnemo/mujoco beside the binary (<prefix>/bin/../share/mnemo/mujoco, after\n"
      "`cmake --install`), else from the source tree's envs/mujoco/assets.\n"
      "Exit status: 0 success; 1 an environment cannot be made (e.g. missing assets), a rollout\n"
      "failed or --csv could not be written; 2 bad arguments.");

  auto list_json = std::make_shared<bool>(false);
  CLI::App* list = env->add_subcommand("list", "Every registered id with its dimensions");
  list->add_flag("--json", *list_json, "Print JSON instead of a table");
  list->callback([list_json] { List(*list_json); });

  struct DescribeArgs {
    std::string id;
    std::vector<std::string> options;
    bool json = false;
  };
  auto describe_args = std::make_shared<DescribeArgs>();
  CLI::App* describe = env->add_subcommand("describe", "Spaces, timing and the compiled model");
  describe->add_option("ID", describe_args->id, "Environment id, e.g. Hopper-v4")->required();
  describe
      ->add_option("--option,-o", describe_args->options,
                   "A task option NAME=VALUE (one per -o, repeatable); numbers must be finite")
      ->allow_extra_args(false);
  describe->add_flag("--json", describe_args->json, "Print JSON");
  describe->callback([describe_args] {
    Describe(describe_args->id, describe_args->options, describe_args->json);
  });

  auto rollout_args = std::make_shared<RolloutArgs>();
  CLI::App* rollout = env->add_subcommand("rollout", "Run episodes with a fixed policy");
  rollout->add_option("ID", rollout_args->id, "Environment id, e.g. Hopper-v4")->required();
  CLI::Option* policy =
      rollout->add_option("--policy", rollout_args->policy, "random, zero or heuristic")
          ->capture_default_str();
  CLI::Option* episodes =
      rollout
          ->add_option("--episodes", rollout_args->episodes,
                       "Number of episodes (with --actions: at most this many; unbounded if not "
                       "given)")
          ->capture_default_str();
  rollout
      ->add_option("--actions", rollout_args->actions_path,
                   "Replay the actions of FILE instead of a policy: one per line (an integer for "
                   "a Discrete space, comma-separated values for a Box), carrying on across "
                   "episodes; the rollout ends when they run out")
      ->check(cli::NonEmptyPath())
      ->excludes(policy);
  cli::AddSeedOption(*rollout, &rollout_args->seed,
                     "Seed of the first episode (S + k for episode k), an integer in "
                     "[0, 2^64 - 1]");
  rollout
      ->add_option("--max-steps", rollout_args->max_steps,
                   "Cut an episode after this many steps, whatever the task's time limit (which "
                   "-o max_episode_steps=0 removes)")
      ->capture_default_str();
  rollout
      ->add_option("--option,-o", rollout_args->options,
                   "A task option NAME=VALUE (one per -o, repeatable); numbers must be finite; "
                   "max_episode_steps=N (>= 0, 0: no time limit) overrides the task's limit")
      ->allow_extra_args(false);
  rollout
      ->add_option("--csv", rollout_args->csv_path,
                   "Write every step to FILE ('-': stdout); a regular file is replaced "
                   "atomically once every episode is written")
      ->check(cli::NonEmptyPath());
  rollout->callback([rollout_args, episodes] {
    rollout_args->episodes_given = episodes->count() > 0;
    Rollout(*rollout_args);
  });
}

}  // namespace mnemo::envcli
