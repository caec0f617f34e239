#include "agents/train/trainer.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <ostream>
#include <sstream>
#include <system_error>

#include "agents/buffers/replay_buffer.h"
#include "agents/mnemo/mnemo_g.h"
#include "agents/train/checkpoint.h"
#include "agents/train/mappo_trainer.h"
#include "agents/train/off_policy_agent.h"
#include "agents/train/on_policy_trainer.h"
#include "agents/train/run_files.h"
#include "core/errors.h"
#include "core/rng.h"
#include "envs/env.h"
#include "envs/registry.h"

namespace mnemo::agents {
namespace fs = std::filesystem;

namespace {

using namespace run_files;  // NOLINT: the loops' shared plumbing (run_files.h)

// Means over the updates (and actor updates) of one progress.csv interval.
struct IntervalSums {
  std::int64_t updates = 0, actor_updates = 0, mnemo_updates = 0, episodes = 0;
  double qf1_loss = 0, qf2_loss = 0, qf1_mean = 0, qf2_mean = 0, actor_loss = 0;
  double beta = 0, lambda = 0, distance = 0, fused_var = 0, inst_var = 0;
  double episode_return = 0, episode_length = 0;

  void Add(const UpdateRecord& u) {
    ++updates;
    qf1_loss += u.qf1_loss;
    qf2_loss += u.qf2_loss;
    qf1_mean += u.qf1_mean;
    qf2_mean += u.qf2_mean;
    if (u.actor_updated) {
      ++actor_updates;
      actor_loss += u.actor_loss;
    }
  }
  void Add(const MnemoGStats& m) {
    ++mnemo_updates;
    beta += m.mean_beta;
    lambda += m.lambda;
    distance += m.mean_retrieval_distance;
    fused_var += m.fused_variance;
    inst_var += m.instantaneous_variance;
  }
  static double Mean(double sum, std::int64_t n) {
    return n > 0 ? sum / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
  }

  // Every member, once, by its checkpoint key (Save and LoopState::Decode use this list).
  static constexpr std::pair<const char*, std::int64_t IntervalSums::*> kCounts[] = {
      {"updates", &IntervalSums::updates},
      {"actor_updates", &IntervalSums::actor_updates},
      {"mnemo_updates", &IntervalSums::mnemo_updates},
      {"episodes", &IntervalSums::episodes}};
  static constexpr std::pair<const char*, double IntervalSums::*> kSums[] = {
      {"qf1_loss", &IntervalSums::qf1_loss},
      {"qf2_loss", &IntervalSums::qf2_loss},
      {"qf1_mean", &IntervalSums::qf1_mean},
      {"qf2_mean", &IntervalSums::qf2_mean},
      {"actor_loss", &IntervalSums::actor_loss},
      {"beta", &IntervalSums::beta},
      {"lambda", &IntervalSums::lambda},
      {"distance", &IntervalSums::distance},
      {"fused_var", &IntervalSums::fused_var},
      {"inst_var", &IntervalSums::inst_var},
      {"episode_return", &IntervalSums::episode_return},
      {"episode_length", &IntervalSums::episode_length}};

  // key value lines for the checkpoint ("sum.<key>").
  void Save(std::map<std::string, std::string>& kv) const {
    for (const auto& [k, m] : kCounts) kv[std::string("sum.") + k] = std::to_string(this->*m);
    for (const auto& [k, m] : kSums) kv[std::string("sum.") + k] = Hex(this->*m);
  }
};

// The loop's own state: what a checkpoint needs beyond the agent, buffer, memory and Rngs.
struct LoopState {
  std::int64_t step = 0;  // env steps done
  std::int64_t episodes = 0;
  std::int64_t next_checkpoint = 0;  // the step at or after which the next checkpoint is due
  std::deque<double> recent_returns;
  IntervalSums sums;
  std::uintmax_t progress_bytes = 0, episodes_bytes = 0, eval_bytes = 0;
  std::optional<double> last_eval_mean, last_eval_std;

  std::string Encode() const {
    std::map<std::string, std::string> kv;
    kv["step"] = std::to_string(step);
    kv["episodes"] = std::to_string(episodes);
    kv["next_checkpoint"] = std::to_string(next_checkpoint);
    std::string recent;
    for (double r : recent_returns) recent += (recent.empty() ? "" : ",") + Hex(r);
    kv["recent_returns"] = recent.empty() ? "-" : recent;
    sums.Save(kv);
    kv["bytes.progress"] = std::to_string(progress_bytes);
    kv["bytes.episodes"] = std::to_string(episodes_bytes);
    kv["bytes.eval"] = std::to_string(eval_bytes);
    kv["eval.mean"] = last_eval_mean ? Hex(*last_eval_mean) : "-";
    kv["eval.std"] = last_eval_std ? Hex(*last_eval_std) : "-";
    std::string out;
    for (const auto& [k, v] : kv) out += k + " " + v + "\n";
    return out;
  }

  static LoopState Decode(const std::string& text) {
    std::map<std::string, std::string> kv;
    std::istringstream in(text);
    std::string key, value;
    while (in >> key >> value) kv[key] = value;
    auto get = [&](const std::string& k) -> const std::string& {
      auto it = kv.find(k);
      if (it == kv.end()) throw InvalidArgument("checkpoint loop: missing " + k);
      return it->second;
    };
    auto integer = [&](const std::string& k) -> std::int64_t {
      const std::string& v = get(k);
      char* end = nullptr;
      const long long x = std::strtoll(v.c_str(), &end, 10);
      if (end == v.c_str() || *end != '\0')
        throw InvalidArgument(fmt::format("checkpoint loop.{}: not an integer (got {})", k, v));
      return x;
    };
    auto real = [&](const std::string& k) { return FromHex(get(k), "loop." + k); };
    LoopState s;
    s.step = integer("step");
    s.episodes = integer("episodes");
    s.next_checkpoint = integer("next_checkpoint");
    if (const std::string& r = get("recent_returns"); r != "-") {
      std::istringstream list(r);
      for (std::string item; std::getline(list, item, ',');)
        s.recent_returns.push_back(FromHex(item, "loop.recent_returns"));
    }
    for (const auto& [k, m] : IntervalSums::kCounts) s.sums.*m = integer(std::string("sum.") + k);
    for (const auto& [k, m] : IntervalSums::kSums) s.sums.*m = real(std::string("sum.") + k);
    s.progress_bytes = static_cast<std::uintmax_t>(integer("bytes.progress"));
    s.episodes_bytes = static_cast<std::uintmax_t>(integer("bytes.episodes"));
    s.eval_bytes = static_cast<std::uintmax_t>(integer("bytes.eval"));
    if (get("eval.mean") != "-") s.last_eval_mean = real("eval.mean");
    if (get("eval.std") != "-") s.last_eval_std = real("eval.std");
    return s;
  }
};

std::string ProgressHeader(bool mnemo) {
  std::string h =
      "step,episodes,episode_return,episode_length,recent_return,updates,qf1_loss,qf2_loss,"
      "qf1_value,qf2_value,actor_loss";
  if (mnemo)
    h += ",mnemo_beta,mnemo_lambda,mnemo_retrieval_distance,mnemo_memory_size,"
         "mnemo_fused_variance,mnemo_instantaneous_variance";
  return h;
}

bool Finite(double x) {
  return std::isfinite(x);
}

EvaluationResult Evaluate(OffPolicyAgent& agent,
                          envs::Env& env,
                          int episodes,
                          std::uint64_t first_seed) {
  EvaluationResult result;
  Eigen::VectorXd action(env.action_space().dim());
  for (int e = 0; e < episodes; ++e) {
    Eigen::VectorXd obs = env.Reset(first_seed + static_cast<std::uint64_t>(e));
    double total = 0.0;
    std::int64_t length = 0;
    for (;;) {
      agent.Act(obs, action);
      envs::StepResult r = env.Step(action);
      total += r.reward;
      ++length;
      if (r.terminated || r.truncated) break;
      obs = std::move(r.observation);
    }
    result.returns.push_back(total);
    result.lengths.push_back(length);
  }
  return result;
}

// The four Rng streams of a run.
struct Streams {
  explicit Streams(std::uint64_t seed)
      : init(StreamSeed(seed, 0)),
        action(StreamSeed(seed, 1)),
        update(StreamSeed(seed, 2)),
        reset(StreamSeed(seed, 3)) {}
  Rng init, action, update, reset;
};

}  // namespace

double EvaluationResult::mean() const {
  if (returns.empty()) return std::numeric_limits<double>::quiet_NaN();
  double s = 0.0;
  for (double r : returns) s += r;
  return s / static_cast<double>(returns.size());
}

double EvaluationResult::std() const {
  if (returns.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double m = mean();
  double s = 0.0;
  for (double r : returns) s += (r - m) * (r - m);
  return std::sqrt(s / static_cast<double>(returns.size()));
}

void CheckOutputDirectory(const TrainRunOptions& run) {
  if (run.out_dir.empty()) throw InvalidArgument("--out: required (the run directory)");
  std::error_code ec;
  const auto status = fs::status(run.out_dir, ec);
  if (fs::exists(status)) {
    if (!fs::is_directory(status))
      throw InvalidArgument(
          fmt::format("--out: {} exists and is not a directory", run.out_dir.string()));
    if (!run.resume && !run.force && !EmptyApartFromProbe(run.out_dir))
      throw InvalidArgument(fmt::format(
          "--out: {} is not empty (use --resume to continue the run in it, or --force to replace "
          "it)",
          run.out_dir.string()));
  } else {
    if (run.resume)
      throw InvalidArgument(fmt::format("--resume: {} does not exist", run.out_dir.string()));
    fs::create_directories(run.out_dir, ec);
    if (ec)
      throw InvalidArgument(
          fmt::format("--out: cannot create {} ({})", run.out_dir.string(), ec.message()));
  }
  // Writable: create and remove a probe file (a left-over one, from a process killed right here,
  // does not make the directory count as non-empty).
  const fs::path probe = run.out_dir / kWriteProbe;
  {
    std::ofstream out(probe);
    if (!out || !(out << "probe") || !out.flush())
      throw InvalidArgument(fmt::format("--out: {} is not writable", run.out_dir.string()));
  }
  fs::remove(probe, ec);
}

TrainSummary RunTraining(const TrainConfig& config, const TrainRunOptions& run) {
  if (config.algo == Algo::kPpo) return RunOnPolicyTraining(config, run);
  if (config.algo == Algo::kMappo) return RunMappoTraining(config, run);
  config.Validate();
  CheckOutputDirectory(run);
  const auto start = std::chrono::steady_clock::now();

  std::unique_ptr<envs::Env> env = envs::Make(config.env_id);
  std::unique_ptr<envs::Env> eval_env = envs::Make(config.env_id);
  const int obs_dim = env->observation_space().dim();
  const int act_dim = env->action_space().dim();

  Streams rng(config.seed);
  std::unique_ptr<OffPolicyAgent> agent = MakeOffPolicyAgent(
      config, obs_dim, env->action_space().low(), env->action_space().high(), rng.init);
  ReplayBuffer buffer(obs_dim, act_dim, agent->buffer_size());
  ReplayBatch batch(obs_dim, act_dim, agent->batch_size());
  std::unique_ptr<MnemoG> mnemo;
  if (config.use_mnemo)
    mnemo = std::make_unique<MnemoG>(obs_dim, act_dim, agent->batch_size(), config.mnemo);

  CheckpointDirectory checkpoints(run.out_dir);
  LoopState state;
  state.next_checkpoint = config.checkpoint_every > 0 ? config.checkpoint_every
                                                      : std::numeric_limits<std::int64_t>::max();
  TrainSummary summary;

  const std::optional<CheckpointDirectory::Loaded> loaded = StartingCheckpoint(run, checkpoints);
  if (loaded) {
    const Checkpoint& c = loaded->checkpoint;
    RequireSameConfig(c, config, run, loaded->entry.path);
    state = LoopState::Decode(c.Get("loop"));
    c.LoadInto("agent", *agent);
    if (c.Has("replay"))
      c.LoadInto("replay", buffer);
    else if (run.progress)
      *run.progress
          << "mnemo train: the checkpoint holds no replay buffer "
             "(train.checkpoint_replay: false); resuming with an empty one, not exactly\n";
    if (mnemo) c.LoadInto("mnemo", *mnemo);
    rng.action.Restore(c.Get("rng.action"), "checkpoint rng.action");
    rng.update.Restore(c.Get("rng.update"), "checkpoint rng.update");
    rng.reset.Restore(c.Get("rng.reset"), "checkpoint rng.reset");
    summary.resumed_from = state.step;
    summary.last_checkpoint = loaded->entry.path;
  } else {
    // Atomically: a run killed at any moment has either no config.yaml (it never started, and its
    // directory counts as empty) or a whole one.
    WriteFileAtomically(run.out_dir / kConfigFile,
                        ToYaml(config, YamlSections::kActive, run.run_info));
  }

  auto resume_at = [&](std::uintmax_t bytes) -> std::optional<std::uintmax_t> {
    if (loaded) return bytes;
    return std::nullopt;
  };
  CsvFile progress_csv(run.out_dir / kProgressFile, ProgressHeader(mnemo != nullptr),
                       resume_at(state.progress_bytes));
  CsvFile episodes_csv(run.out_dir / kEpisodesFile, "step,episode,return,length,terminated",
                       resume_at(state.episodes_bytes));
  CsvFile eval_csv(run.out_dir / kEvalFile,
                   "step,mean_return,std_return,min_return,max_return,mean_length,episodes",
                   resume_at(state.eval_bytes));

  auto write_checkpoint = [&]() {
    state.progress_bytes = progress_csv.bytes();
    state.episodes_bytes = episodes_csv.bytes();
    state.eval_bytes = eval_csv.bytes();
    Checkpoint c;
    c.Add("config", ToYaml(config));
    c.Add("loop", state.Encode());
    c.AddSaved("agent", *agent);
    if (config.checkpoint_replay) c.AddSaved("replay", buffer);
    if (mnemo) c.AddSaved("mnemo", *mnemo);
    c.Add("rng.action", rng.action.Save());
    c.Add("rng.update", rng.update.Save());
    c.Add("rng.reset", rng.reset.Save());
    summary.last_checkpoint = checkpoints.Write(state.step, c);
    checkpoints.Prune(config.checkpoint_keep);
  };

  auto diverged = [&](const std::string& what) {
    summary.diverged = true;
    summary.message = fmt::format(
        "diverged at step {}: {} is not finite; stopped. The last good checkpoint is {}",
        state.step, what,
        summary.last_checkpoint.empty() ? std::string("none") : summary.last_checkpoint.string());
  };

  const std::int64_t total = config.total_steps;
  const std::int64_t learning_starts = agent->learning_starts();
  const std::uint64_t eval_seed = config.EvalSeed();
  Eigen::VectorXd obs(obs_dim), action(act_dim), env_grad(act_dim);
  bool need_reset = true;
  double episode_return = 0.0;
  std::int64_t episode_length = 0;
  const std::int64_t first_step = state.step;
  auto last_print = start;

  while (state.step < total) {
    if (need_reset) {
      obs = env->Reset(rng.reset.Next());
      need_reset = false;
      episode_return = 0.0;
      episode_length = 0;
    }
    const std::int64_t t = ++state.step;

    // Act.
    if (t <= learning_starts)
      agent->RandomAction(rng.action, action);
    else
      agent->Explore(obs, rng.action, action);
    envs::StepResult r = env->Step(action);
    buffer.Add(obs, action, r);
    episode_return += r.reward;
    ++episode_length;

    // Learn.
    if (t > learning_starts) {
      ActionGradientTransform* transform = nullptr;
      if (mnemo) {
        mnemo->SetProgress(config.mnemo.perturbation.t_max * static_cast<double>(t) /
                           static_cast<double>(total));
        if (config.mnemo.store_states == MnemoStates::kEnvironment) {
          agent->ActionGradientAt(obs, env_grad);
          mnemo->ObserveEnvironmentState(obs, env_grad);
        } else if (config.mnemo.query_states == MnemoStates::kEnvironment) {
          mnemo->ObserveEnvironmentState(obs);
        }
        transform = mnemo.get();
      }
      buffer.Sample(rng.update, batch);
      const UpdateRecord u = agent->Update(batch, rng.update, transform);
      if (!Finite(u.qf1_loss) || !Finite(u.qf1_mean)) {
        diverged("the critic loss or Q value");
        break;
      }
      if (agent->HasSecondCritic() && (!Finite(u.qf2_loss) || !Finite(u.qf2_mean))) {
        diverged("the second critic's loss or Q value");
        break;
      }
      if (u.actor_updated && !Finite(u.actor_loss)) {
        diverged("the actor loss");
        break;
      }
      state.sums.Add(u);
      if (mnemo && u.actor_updated) state.sums.Add(mnemo->last_stats());
    }

    const bool done = r.terminated || r.truncated;
    if (done) {
      episodes_csv.Write(
          Join({std::to_string(t), std::to_string(state.episodes), Num(episode_return),
                std::to_string(episode_length), r.terminated ? "1" : "0"}));
      ++state.episodes;
      ++state.sums.episodes;
      state.sums.episode_return += episode_return;
      state.sums.episode_length += static_cast<double>(episode_length);
      state.recent_returns.push_back(episode_return);
      if (static_cast<int>(state.recent_returns.size()) > kRecentEpisodes)
        state.recent_returns.pop_front();
      need_reset = true;
    } else {
      obs = std::move(r.observation);
    }

    if (t % config.log_every == 0) {
      const IntervalSums& s = state.sums;
      std::vector<std::string> row = {std::to_string(t),
                                      std::to_string(state.episodes),
                                      Num(IntervalSums::Mean(s.episode_return, s.episodes)),
                                      Num(IntervalSums::Mean(s.episode_length, s.episodes)),
                                      Num(RecentReturn(state.recent_returns)),
                                      std::to_string(s.updates),
                                      Num(IntervalSums::Mean(s.qf1_loss, s.updates)),
                                      Num(IntervalSums::Mean(s.qf2_loss, s.updates)),
                                      Num(IntervalSums::Mean(s.qf1_mean, s.updates)),
                                      Num(IntervalSums::Mean(s.qf2_mean, s.updates)),
                                      Num(IntervalSums::Mean(s.actor_loss, s.actor_updates))};
      if (mnemo) {
        row.push_back(Num(IntervalSums::Mean(s.beta, s.mnemo_updates)));
        row.push_back(Num(IntervalSums::Mean(s.lambda, s.mnemo_updates)));
        row.push_back(Num(IntervalSums::Mean(s.distance, s.mnemo_updates)));
        row.push_back(std::to_string(mnemo->memory().size()));
        row.push_back(Num(IntervalSums::Mean(s.fused_var, s.mnemo_updates)));
        row.push_back(Num(IntervalSums::Mean(s.inst_var, s.mnemo_updates)));
      }
      progress_csv.Write(Join(row));
      state.sums = IntervalSums{};
    }

    if ((config.eval_every > 0 && t % config.eval_every == 0) || t == total) {
      const EvaluationResult e = Evaluate(*agent, *eval_env, config.eval_episodes, eval_seed);
      double mean_length = 0.0;
      for (std::int64_t l : e.lengths) mean_length += static_cast<double>(l);
      mean_length /= static_cast<double>(e.lengths.size());
      eval_csv.Write(Join({std::to_string(t), Num(e.mean()), Num(e.std()),
                           Num(*std::min_element(e.returns.begin(), e.returns.end())),
                           Num(*std::max_element(e.returns.begin(), e.returns.end())),
                           Num(mean_length), std::to_string(e.returns.size())}));
      state.last_eval_mean = e.mean();
      state.last_eval_std = e.std();
    }

    // A checkpoint at an episode boundary (the env's state is then only the reset stream) once
    // one is due, and at the end.
    if ((done && t >= state.next_checkpoint) || t == total) {
      if (!agent->AllFinite()) {
        diverged("a network parameter");
        break;
      }
      while (state.next_checkpoint <= t) {
        if (config.checkpoint_every <= 0) {
          state.next_checkpoint = std::numeric_limits<std::int64_t>::max();
          break;
        }
        state.next_checkpoint += config.checkpoint_every;
      }
      write_checkpoint();
    }

    const auto now = std::chrono::steady_clock::now();
    if (run.progress &&
        (std::chrono::duration<double>(now - last_print).count() >= run.progress_every_seconds ||
         t == total)) {
      last_print = now;
      const double elapsed = std::chrono::duration<double>(now - start).count();
      const double rate = static_cast<double>(t - first_step) / std::max(elapsed, 1e-9);
      *run.progress << fmt::format(
          "step {}/{} ({:.0f}%)  {:.0f} steps/s  recent return {}  ETA {}\n", t, total,
          100.0 * static_cast<double>(t) / static_cast<double>(total), rate,
          state.recent_returns.empty() ? std::string("-")
                                       : fmt::format("{:.1f}", RecentReturn(state.recent_returns)),
          FormatDuration(static_cast<double>(total - t) / rate));
      run.progress->flush();
    }
    if (run.after_step && !run.after_step(t)) break;
  }

  summary.steps = state.step;
  summary.episodes = state.episodes;
  summary.final_eval_mean = state.last_eval_mean;
  summary.final_eval_std = state.last_eval_std;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

LoadedRunEvaluation EvaluateRun(const fs::path& run_dir,
                                int episodes,
                                std::optional<std::uint64_t> first_seed,
                                const fs::path& checkpoint) {
  if (episodes < 1)
    throw InvalidArgument(fmt::format("--episodes: must be >= 1 (got {})", episodes));
  const fs::path config_path = run_dir / kConfigFile;
  if (!fs::exists(config_path))
    throw InvalidArgument(
        fmt::format("{}: no run here ({} is missing)", run_dir.string(), config_path.string()));
  TrainConfig config;
  LoadYamlFileInto(config, config_path);
  config.Validate();
  if (config.algo == Algo::kPpo)
    return EvaluateOnPolicyRun(config, run_dir, episodes, first_seed, checkpoint);
  if (config.algo == Algo::kMappo)
    return EvaluateMappoRun(config, run_dir, episodes, first_seed, checkpoint);

  LoadedRunEvaluation out;
  CheckpointDirectory::Loaded loaded = CheckpointDirectory(run_dir).ChosenOrLatest(checkpoint);
  const Checkpoint& c = loaded.checkpoint;
  out.checkpoint = loaded.entry.path;
  out.step = LoopState::Decode(c.Get("loop")).step;

  std::unique_ptr<envs::Env> env = envs::Make(config.env_id);
  Rng init(0);
  std::unique_ptr<OffPolicyAgent> agent =
      MakeOffPolicyAgent(config, env->observation_space().dim(), env->action_space().low(),
                         env->action_space().high(), init);
  c.LoadInto("agent", *agent);
  out.result = Evaluate(*agent, *env, episodes, first_seed ? *first_seed : config.EvalSeed());
  return out;
}

}  // namespace mnemo::agents
