#include "agents/train/on_policy_trainer.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>
#include <map>
#include <memory>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "agents/mnemo/mnemo_pi.h"
#include "agents/ppo/ppo.h"
#include "agents/ppo/rollout_buffer.h"
#include "agents/train/checkpoint.h"
#include "agents/train/run_files.h"
#include "core/errors.h"
#include "core/rng.h"
#include "envs/env.h"
#include "envs/registry.h"
#include "envs/vector_env.h"
#include "envs/wrappers/running_mean_std.h"

namespace mnemo::agents {
namespace fs = std::filesystem;

namespace {

using namespace run_files;  // NOLINT: the loops' shared plumbing (run_files.h)

constexpr const char* kTimingFile = "timing.csv";
constexpr double kNormEpsilon = 1e-8;  // gymnasium's NormalizeObservation / NormalizeReward

constexpr std::uint64_t kResetStreamBase = 100;  // copy i's reset stream: StreamSeed(seed, 100 + i)
// An episode's reset seed from its copy's stream: the high 32 bits of one draw, because some
// tasks take only 32-bit seeds (MinAtar's numpy RandomState: [0, 2^32 − 1]).
std::uint64_t NextEpisodeSeed(Rng& rng) {
  return rng.Next() >> 32;
}

bool Finite(double x) {
  return std::isfinite(x);
}
bool Finite(const nn::Mlp& net) {
  return net.params().allFinite();
}

// key value lines (values without blanks).
using KeyValues = std::map<std::string, std::string>;
std::string EncodeKv(const KeyValues& kv) {
  std::string out;
  for (const auto& [k, v] : kv) out += k + " " + v + "\n";
  return out;
}
KeyValues DecodeKv(const std::string& text) {
  KeyValues kv;
  std::istringstream in(text);
  std::string key, value;
  while (in >> key >> value) kv[key] = value;
  return kv;
}
const std::string& Need(const KeyValues& kv, const std::string& section, const std::string& k) {
  auto it = kv.find(k);
  if (it == kv.end()) throw InvalidArgument("checkpoint " + section + ": missing " + k);
  return it->second;
}
std::string HexList(const std::vector<double>& v) {
  if (v.empty()) return "-";
  std::string s;
  for (double x : v) s += (s.empty() ? "" : ",") + Hex(x);
  return s;
}
std::vector<double> FromHexList(const std::string& text, const std::string& key) {
  std::vector<double> v;
  if (text == "-") return v;
  std::istringstream list(text);
  for (std::string item; std::getline(list, item, ',');) v.push_back(FromHex(item, key));
  return v;
}

// The loop's counters and the CSV lengths.
struct LoopState {
  std::int64_t iteration = 0;  // iterations done
  std::int64_t step = 0;       // env steps done (iteration · T · N at a checkpoint)
  std::int64_t episodes = 0;
  std::int64_t next_checkpoint = 0;
  std::deque<double> recent_returns;
  std::uintmax_t progress_bytes = 0, episodes_bytes = 0, eval_bytes = 0, timing_bytes = 0;
  std::optional<double> last_eval_mean, last_eval_std;

  std::string Encode() const {
    KeyValues kv;
    kv["iteration"] = std::to_string(iteration);
    kv["step"] = std::to_string(step);
    kv["episodes"] = std::to_string(episodes);
    kv["next_checkpoint"] = std::to_string(next_checkpoint);
    kv["recent_returns"] =
        HexList(std::vector<double>(recent_returns.begin(), recent_returns.end()));
    kv["bytes.progress"] = std::to_string(progress_bytes);
    kv["bytes.episodes"] = std::to_string(episodes_bytes);
    kv["bytes.eval"] = std::to_string(eval_bytes);
    kv["bytes.timing"] = std::to_string(timing_bytes);
    kv["eval.mean"] = last_eval_mean ? Hex(*last_eval_mean) : "-";
    kv["eval.std"] = last_eval_std ? Hex(*last_eval_std) : "-";
    return EncodeKv(kv);
  }
  static LoopState Decode(const std::string& text) {
    const KeyValues kv = DecodeKv(text);
    auto get = [&](const char* k) -> const std::string& { return Need(kv, "loop", k); };
    LoopState s;
    s.iteration = FromInt(get("iteration"), "loop.iteration");
    s.step = FromInt(get("step"), "loop.step");
    s.episodes = FromInt(get("episodes"), "loop.episodes");
    s.next_checkpoint = FromInt(get("next_checkpoint"), "loop.next_checkpoint");
    for (double r : FromHexList(get("recent_returns"), "loop.recent_returns"))
      s.recent_returns.push_back(r);
    s.progress_bytes = static_cast<std::uintmax_t>(FromInt(get("bytes.progress"), "loop.bytes"));
    s.episodes_bytes = static_cast<std::uintmax_t>(FromInt(get("bytes.episodes"), "loop.bytes"));
    s.eval_bytes = static_cast<std::uintmax_t>(FromInt(get("bytes.eval"), "loop.bytes"));
    s.timing_bytes = static_cast<std::uintmax_t>(FromInt(get("bytes.timing"), "loop.bytes"));
    if (get("eval.mean") != "-") s.last_eval_mean = FromHex(get("eval.mean"), "loop.eval.mean");
    if (get("eval.std") != "-") s.last_eval_std = FromHex(get("eval.std"), "loop.eval.std");
    return s;
  }
};

// One copy's episode so far: what reproduces its env state (seed + actions) and the loop's
// per-copy sums.
struct CopyState {
  std::uint64_t episode_seed = 0;
  std::vector<double> actions;  // act_dim per step since the reset, as sent to the env
  double episode_return = 0.0;  // raw rewards
  std::int64_t episode_length = 0;
  double discounted_return = 0.0;  // NormalizeReward's R_i
};

// What the normaliser settings resolve to for this env.
struct Normalisation {
  bool obs = false, reward = false;
};
Normalisation ResolveNormalisation(const TrainConfig& c, bool discrete) {
  return {c.normalize_observation.value_or(!discrete), c.normalize_reward.value_or(!discrete)};
}

// x (raw, one observation) normalised with `rms` and clipped.
void NormalizeInto(const Eigen::Ref<const Eigen::VectorXd>& x,
                   const envs::RunningMeanStd* rms,
                   double clip,
                   Eigen::Ref<Eigen::VectorXf> out) {
  if (rms == nullptr) {
    out = x.cast<float>();
    return;
  }
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    const double o = (x[j] - rms->mean()[j]) / std::sqrt(rms->var()[j] + kNormEpsilon);
    out[j] = static_cast<float>(std::clamp(o, -clip, clip));
  }
}

// The env action for a policy output column: the Gaussian sample clipped to the Box, or the index.
void EnvAction(PolicyKind kind,
               const Eigen::Ref<const Eigen::VectorXf>& a,
               const envs::Space& space,
               Eigen::Ref<Eigen::VectorXd> out) {
  if (kind == PolicyKind::kCategorical) {
    out[0] = static_cast<double>(a[0]);
    return;
  }
  for (Eigen::Index j = 0; j < a.size(); ++j)
    out[j] = std::clamp(static_cast<double>(a[j]), space.low()[j], space.high()[j]);
}

PolicyKind KindFor(const envs::Space& action_space) {
  return action_space.is_discrete() ? PolicyKind::kCategorical : PolicyKind::kDiagGaussian;
}
int ActionDimFor(const envs::Space& action_space) {
  return action_space.is_discrete() ? action_space.n() : action_space.dim();
}

// The deterministic evaluation (see the header).
EvaluationResult EvaluatePolicy(PPO& ppo,
                                envs::Env& env,
                                const envs::RunningMeanStd* frozen_obs_rms,
                                double clip_observation,
                                int episodes,
                                std::uint64_t first_seed) {
  const envs::Space& space = env.action_space();
  const int obs_dim = env.observation_space().dim();
  Eigen::VectorXf obs_f(obs_dim);
  Eigen::VectorXd obs_d(obs_dim), out(ppo.action_rows()), action(space.dim());
  EvaluationResult result;
  for (int e = 0; e < episodes; ++e) {
    Eigen::VectorXd raw = env.Reset(first_seed + static_cast<std::uint64_t>(e));
    double ret = 0.0;
    std::int64_t length = 0;
    for (;;) {
      NormalizeInto(raw, frozen_obs_rms, clip_observation, obs_f);
      obs_d = obs_f.cast<double>();
      ppo.Act(obs_d, out);
      EnvAction(ppo.kind(), out.cast<float>(), space, action);
      envs::StepResult r = env.Step(action);
      ret += r.reward;
      ++length;
      if (r.terminated || r.truncated) break;
      raw = std::move(r.observation);
    }
    result.returns.push_back(ret);
    result.lengths.push_back(length);
  }
  return result;
}

std::string ProgressHeader(bool mnemo) {
  std::string h =
      "step,iteration,episodes,episode_return,episode_length,recent_return,learning_rate,"
      "policy_loss,value_loss,entropy,approx_kl,old_approx_kl,clipfrac,explained_variance,"
      "grad_norm,epochs,minibatches";
  if (mnemo)
    h += ",mnemo_active,mnemo_w2,mnemo_kl_align_old,mnemo_kl_old_align,mnemo_retrieval_distance,"
         "mnemo_nearest_distance,mnemo_memory_size,mnemo_anchor_entropy,mnemo_policy_entropy,"
         "mnemo_anchor_log_ratio,mnemo_failures";
  return h;
}

// The "envs" checkpoint section: every copy's CopyState and the normalised next observations.
std::string EncodeCopies(const std::vector<CopyState>& copies, const Eigen::MatrixXf& next_obs) {
  KeyValues kv;
  kv["copies"] = std::to_string(copies.size());
  for (std::size_t i = 0; i < copies.size(); ++i) {
    const std::string p = "copy" + std::to_string(i) + ".";
    kv[p + "seed"] = std::to_string(copies[i].episode_seed);
    kv[p + "actions"] = HexList(copies[i].actions);
    kv[p + "return"] = Hex(copies[i].episode_return);
    kv[p + "length"] = std::to_string(copies[i].episode_length);
    kv[p + "discounted_return"] = Hex(copies[i].discounted_return);
    std::vector<double> obs(next_obs.rows());
    for (Eigen::Index j = 0; j < next_obs.rows(); ++j)
      obs[j] = static_cast<double>(next_obs(j, static_cast<Eigen::Index>(i)));
    kv[p + "next_obs"] = HexList(obs);
  }
  return EncodeKv(kv);
}

}  // namespace

TrainSummary RunOnPolicyTraining(const TrainConfig& config, const TrainRunOptions& run) {
  config.Validate();
  MNEMO_CHECK(config.algo == Algo::kPpo);
  CheckOutputDirectory(run);
  const auto start = std::chrono::steady_clock::now();

  PPOOptions options = config.ppo;
  options.total_timesteps = config.total_steps;
  const int num_envs = options.num_envs, num_steps = options.num_steps;
  const std::int64_t batch = options.batch_size();
  const std::int64_t num_iterations = config.total_steps / batch;

  envs::VectorEnvOptions vector_options;
  vector_options.num_threads = config.num_threads;
  envs::VectorEnv vec(
      num_envs, [&](int) { return envs::Make(config.env_id); }, vector_options);
  std::unique_ptr<envs::Env> eval_env = envs::Make(config.env_id);
  const envs::Space action_space = vec.single_action_space();
  const int obs_dim = vec.single_observation_space().dim();
  const int env_act_dim = action_space.dim();
  const PolicyKind kind = KindFor(action_space);
  const Normalisation norm = ResolveNormalisation(config, action_space.is_discrete());

  Rng init(StreamSeed(config.seed, 0)), action_rng(StreamSeed(config.seed, 1)),
      update_rng(StreamSeed(config.seed, 2));
  std::vector<Rng> reset_rng;
  for (int i = 0; i < num_envs; ++i)
    reset_rng.emplace_back(
        StreamSeed(config.seed, kResetStreamBase + static_cast<std::uint64_t>(i)));
  PPO ppo(obs_dim, ActionDimFor(action_space), kind, options, init);
  RolloutBuffer buffer = ppo.MakeRolloutBuffer();
  envs::RunningMeanStd obs_rms(obs_dim), ret_rms(1);
  const envs::RunningMeanStd* obs_stats = norm.obs ? &obs_rms : nullptr;
  std::unique_ptr<MnemoPi> mnemo;
  if (config.use_mnemo)
    mnemo = std::make_unique<MnemoPi>(kind, obs_dim, ActionDimFor(action_space), config.mnemo_pi);

  CheckpointDirectory checkpoints(run.out_dir);
  LoopState state;
  state.next_checkpoint = config.checkpoint_every > 0 ? config.checkpoint_every
                                                      : std::numeric_limits<std::int64_t>::max();
  TrainSummary summary;
  std::vector<CopyState> copies(num_envs);
  Eigen::MatrixXf next_obs(obs_dim, num_envs);

  const std::optional<CheckpointDirectory::Loaded> loaded = StartingCheckpoint(run, checkpoints);

  vec.Reset();  // the VectorEnv's own bookkeeping; every copy is then reset by the loop
  if (loaded) {
    const Checkpoint& c = loaded->checkpoint;
    RequireSameConfig(c, config, run, loaded->entry.path);
    state = LoopState::Decode(c.Get("loop"));
    c.LoadInto("ppo", ppo);
    if (mnemo) c.LoadInto("mnemo_pi", *mnemo);
    {
      std::istringstream in(c.Get("obs_rms"));
      obs_rms.Load(in, "checkpoint obs_rms");
    }
    {
      std::istringstream in(c.Get("ret_rms"));
      ret_rms.Load(in, "checkpoint ret_rms");
    }
    action_rng.Restore(c.Get("rng.action"), "checkpoint rng.action");
    update_rng.Restore(c.Get("rng.update"), "checkpoint rng.update");
    for (int i = 0; i < num_envs; ++i)
      reset_rng[i].Restore(c.Get("rng.reset." + std::to_string(i)),
                           "checkpoint rng.reset." + std::to_string(i));
    // Every copy: reset as its episode was, replay its actions, check the observation.
    const KeyValues kv = DecodeKv(c.Get("envs"));
    if (FromInt(Need(kv, "envs", "copies"), "envs.copies") != num_envs)
      throw InvalidArgument("checkpoint envs: the number of copies differs from ppo.num_envs");
    Eigen::VectorXd a(env_act_dim);
    Eigen::VectorXf check(obs_dim);
    for (int i = 0; i < num_envs; ++i) {
      const std::string p = "copy" + std::to_string(i) + ".";
      CopyState& s = copies[i];
      s.episode_seed = FromUint(Need(kv, "envs", p + "seed"), "envs." + p + "seed");
      s.actions = FromHexList(Need(kv, "envs", p + "actions"), "envs." + p + "actions");
      s.episode_return = FromHex(Need(kv, "envs", p + "return"), "envs." + p + "return");
      s.episode_length = FromInt(Need(kv, "envs", p + "length"), "envs." + p + "length");
      s.discounted_return =
          FromHex(Need(kv, "envs", p + "discounted_return"), "envs." + p + "discounted_return");
      const std::vector<double> obs =
          FromHexList(Need(kv, "envs", p + "next_obs"), "envs." + p + "next_obs");
      if (static_cast<int>(obs.size()) != obs_dim ||
          s.actions.size() != static_cast<std::size_t>(s.episode_length) * env_act_dim)
        throw InvalidArgument("checkpoint envs: copy " + std::to_string(i) +
                              " has inconsistent sizes");
      Eigen::VectorXd raw = vec.env(i).Reset(s.episode_seed);
      for (std::int64_t t = 0; t < s.episode_length; ++t) {
        for (int j = 0; j < env_act_dim; ++j) a[j] = s.actions[t * env_act_dim + j];
        envs::StepResult r = vec.env(i).Step(a);
        if (r.terminated || r.truncated)
          throw InvalidArgument(fmt::format(
              "--resume: replaying copy {}'s episode ended it at its step {}: {} is not "
              "deterministic here",
              i, t + 1, config.env_id));
        raw = std::move(r.observation);
      }
      NormalizeInto(raw, obs_stats, config.clip_observation, check);
      for (int j = 0; j < obs_dim; ++j) {
        next_obs(j, i) = static_cast<float>(obs[j]);
        if (check[j] != next_obs(j, i))
          throw InvalidArgument(fmt::format(
              "--resume: replaying copy {}'s episode does not reproduce its observation: {} is "
              "not deterministic here",
              i, config.env_id));
      }
    }
    summary.resumed_from = state.step;
    summary.last_checkpoint = loaded->entry.path;
  } else {
    WriteFileAtomically(run.out_dir / kConfigFile,
                        ToYaml(config, YamlSections::kActive, run.run_info));
    Eigen::MatrixXd raw(num_envs, obs_dim);
    for (int i = 0; i < num_envs; ++i) {
      copies[i].episode_seed = NextEpisodeSeed(reset_rng[i]);
      raw.row(i) = vec.env(i).Reset(copies[i].episode_seed).transpose();
    }
    if (norm.obs) obs_rms.UpdateBatch(raw);
    for (int i = 0; i < num_envs; ++i)
      NormalizeInto(raw.row(i).transpose(), obs_stats, config.clip_observation, next_obs.col(i));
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
  CsvFile timing_csv(run.out_dir / kTimingFile, "step,seconds,steps_per_second",
                     resume_at(state.timing_bytes));

  auto write_checkpoint = [&]() {
    state.progress_bytes = progress_csv.bytes();
    state.episodes_bytes = episodes_csv.bytes();
    state.eval_bytes = eval_csv.bytes();
    state.timing_bytes = timing_csv.bytes();
    Checkpoint c;
    c.Add("config", ToYaml(config));
    c.Add("loop", state.Encode());
    c.AddSaved("ppo", ppo);
    c.AddSaved("obs_rms", obs_rms);
    c.AddSaved("ret_rms", ret_rms);
    if (mnemo) c.AddSaved("mnemo_pi", *mnemo);
    c.Add("envs", EncodeCopies(copies, next_obs));
    c.Add("rng.action", action_rng.Save());
    c.Add("rng.update", update_rng.Save());
    for (int i = 0; i < num_envs; ++i) c.Add("rng.reset." + std::to_string(i), reset_rng[i].Save());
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

  const std::uint64_t eval_seed = config.EvalSeed();
  const double base_lr = options.optimizer.learning_rate;
  const std::int64_t first_step = state.step;
  auto last_print = start;
  auto iteration_start = start;
  bool stop = false;

  // Per-step workspaces.
  Eigen::MatrixXf actions(ppo.action_rows(), num_envs), log_probs(1, num_envs), values(1, num_envs),
      final_value(1, 1);
  Eigen::MatrixXd env_actions(num_envs, env_act_dim), reset_raw(num_envs, obs_dim),
      step_raw(num_envs, obs_dim), returns_batch(num_envs, 1);
  Eigen::VectorXd a(env_act_dim);
  Eigen::MatrixXf final_obs(obs_dim, 1);
  std::vector<int> ended;

  while (!stop && state.iteration < num_iterations) {
    const std::int64_t k = ++state.iteration;
    if (options.anneal_lr) ppo.set_learning_rate(AnnealedLearningRate(base_lr, k, num_iterations));
    std::int64_t iter_episodes = 0;
    double iter_return = 0.0, iter_length = 0.0;

    for (int t = 0; t < num_steps; ++t) {
      buffer.obs(t) = next_obs;
      ppo.Sample(next_obs, action_rng, actions, log_probs, values);
      buffer.actions(t) = actions;
      buffer.log_probs(t) = log_probs;
      buffer.values(t) = values;
      for (int i = 0; i < num_envs; ++i) {
        EnvAction(kind, actions.col(i), action_space, a);
        env_actions.row(i) = a.transpose();
      }
      envs::VectorStepResult r = vec.Step(env_actions);
      state.step += num_envs;

      // 1. the step's observations into the statistics (the final one where a copy ended)
      ended.clear();
      for (int i = 0; i < num_envs; ++i) {
        const bool done = r.terminated(i) || r.truncated(i);
        if (done) ended.push_back(i);
        if (done)
          step_raw.row(i) = r.final_observation[i]->transpose();
        else
          step_raw.row(i) = r.observations.row(i);
      }
      if (norm.obs) obs_rms.UpdateBatch(step_raw);
      // 2. the truncated episodes' final observations, valued
      for (int i = 0; i < num_envs; ++i) {
        buffer.terminated(t)(0, i) = r.terminated(i) ? 1.0f : 0.0f;
        buffer.truncated(t)(0, i) = r.truncated(i) ? 1.0f : 0.0f;
        buffer.final_values(t)(0, i) = 0.0f;
        if (r.truncated(i) && !r.terminated(i)) {
          NormalizeInto(step_raw.row(i).transpose(), obs_stats, config.clip_observation,
                        final_obs.col(0));
          ppo.Value(final_obs, final_value);
          buffer.final_values(t)(0, i) = final_value(0, 0);
        }
      }
      // the raw rewards' bookkeeping, the episodes that ended, the normalised rewards
      for (int i = 0; i < num_envs; ++i) {
        CopyState& s = copies[i];
        const double reward = r.rewards[i];
        s.episode_return += reward;
        ++s.episode_length;
        s.discounted_return =
            s.discounted_return * options.gamma * (r.terminated(i) ? 0.0 : 1.0) + reward;
        returns_batch(i, 0) = s.discounted_return;
        for (int j = 0; j < env_act_dim; ++j) s.actions.push_back(env_actions(i, j));
      }
      if (norm.reward) ret_rms.UpdateBatch(returns_batch);
      for (int i = 0; i < num_envs; ++i) {
        double reward = r.rewards[i];
        if (norm.reward)
          reward = std::clamp(reward / std::sqrt(ret_rms.var()[0] + kNormEpsilon),
                              -config.clip_reward, config.clip_reward);
        buffer.rewards(t)(0, i) = static_cast<float>(reward);
      }
      // 3. the ended copies: an episodes.csv row, a seeded reset
      for (int i : ended) {
        CopyState& s = copies[i];
        episodes_csv.Write(
            Join({std::to_string(state.step), std::to_string(state.episodes), Num(s.episode_return),
                  std::to_string(s.episode_length), r.terminated(i) ? "1" : "0"}));
        ++state.episodes;
        ++iter_episodes;
        iter_return += s.episode_return;
        iter_length += static_cast<double>(s.episode_length);
        state.recent_returns.push_back(s.episode_return);
        if (static_cast<int>(state.recent_returns.size()) > kRecentEpisodes)
          state.recent_returns.pop_front();
        s.episode_return = 0.0;
        s.episode_length = 0;
        s.actions.clear();
        s.episode_seed = NextEpisodeSeed(reset_rng[i]);
        r.observations.row(i) = vec.env(i).Reset(s.episode_seed).transpose();
      }
      if (norm.obs && !ended.empty()) {
        Eigen::MatrixXd first(static_cast<Eigen::Index>(ended.size()), obs_dim);
        for (std::size_t e = 0; e < ended.size(); ++e) first.row(e) = r.observations.row(ended[e]);
        obs_rms.UpdateBatch(first);
      }
      // 4. the next observations
      for (int i = 0; i < num_envs; ++i)
        NormalizeInto(r.observations.row(i).transpose(), obs_stats, config.clip_observation,
                      next_obs.col(i));
      if (t + 1 < num_steps && run.after_step && !run.after_step(state.step)) {
        stop = true;
        break;
      }
    }
    if (stop) break;

    // The update.
    ppo.Value(next_obs, buffer.last_values());
    if (mnemo) mnemo->PrepareRollout(ppo, buffer, k);
    const PPOUpdateStats u = ppo.Update(buffer, update_rng, mnemo.get());
    if (mnemo) mnemo->Store();
    if (!Finite(u.policy_loss) || !Finite(u.value_loss) || !Finite(u.entropy)) {
      diverged("a PPO loss");
      break;
    }

    const double mean_return = iter_episodes > 0 ? iter_return / static_cast<double>(iter_episodes)
                                                 : std::numeric_limits<double>::quiet_NaN();
    const double mean_length = iter_episodes > 0 ? iter_length / static_cast<double>(iter_episodes)
                                                 : std::numeric_limits<double>::quiet_NaN();
    std::vector<std::string> row = {std::to_string(state.step),
                                    std::to_string(k),
                                    std::to_string(state.episodes),
                                    Num(mean_return),
                                    Num(mean_length),
                                    Num(RecentReturn(state.recent_returns)),
                                    Num(u.learning_rate),
                                    Num(u.policy_loss),
                                    Num(u.value_loss),
                                    Num(u.entropy),
                                    Num(u.approx_kl),
                                    Num(u.old_approx_kl),
                                    Num(u.clipfrac),
                                    Num(u.explained_variance),
                                    Num(u.grad_norm),
                                    std::to_string(u.epochs),
                                    std::to_string(u.minibatches)};
    if (mnemo) {
      const MnemoPiStats& m = mnemo->last_stats();
      for (const std::string& f :
           {std::string(m.active ? "1" : "0"), Num(m.w2), Num(m.kl_align_old), Num(m.kl_old_align),
            Num(m.retrieval_distance), Num(m.nearest_distance), Num(m.memory_size),
            Num(m.anchor_entropy), Num(m.policy_entropy), Num(m.anchor_log_ratio),
            std::to_string(m.failures)})
        row.push_back(f);
    }
    progress_csv.Write(Join(row));
    const auto now = std::chrono::steady_clock::now();
    const double iter_seconds = std::chrono::duration<double>(now - iteration_start).count();
    iteration_start = now;
    timing_csv.Write(
        Join({std::to_string(state.step), fmt::format("{:.6f}", iter_seconds),
              fmt::format("{:.1f}", static_cast<double>(batch) / std::max(iter_seconds, 1e-9))}));

    const bool last = k == num_iterations;
    const std::int64_t previous = state.step - batch;
    if ((config.eval_every > 0 && state.step / config.eval_every > previous / config.eval_every) ||
        last) {
      const envs::RunningMeanStd frozen = obs_rms;  // a copy: evaluation never updates it
      const EvaluationResult e =
          EvaluatePolicy(ppo, *eval_env, norm.obs ? &frozen : nullptr, config.clip_observation,
                         config.eval_episodes, eval_seed);
      double mean_len = 0.0;
      for (std::int64_t l : e.lengths) mean_len += static_cast<double>(l);
      mean_len /= static_cast<double>(e.lengths.size());
      eval_csv.Write(Join({std::to_string(state.step), Num(e.mean()), Num(e.std()),
                           Num(*std::min_element(e.returns.begin(), e.returns.end())),
                           Num(*std::max_element(e.returns.begin(), e.returns.end())),
                           Num(mean_len), std::to_string(e.returns.size())}));
      state.last_eval_mean = e.mean();
      state.last_eval_std = e.std();
    }

    if (state.step >= state.next_checkpoint || last) {
      if (!Finite(ppo.actor()) || !Finite(ppo.critic()) || !ppo.log_std().allFinite()) {
        diverged("a network parameter");
        break;
      }
      while (state.next_checkpoint <= state.step) {
        if (config.checkpoint_every <= 0) {
          state.next_checkpoint = std::numeric_limits<std::int64_t>::max();
          break;
        }
        state.next_checkpoint += config.checkpoint_every;
      }
      write_checkpoint();
    }

    if (run.progress &&
        (std::chrono::duration<double>(now - last_print).count() >= run.progress_every_seconds ||
         last)) {
      last_print = now;
      const double elapsed = std::chrono::duration<double>(now - start).count();
      const double rate = static_cast<double>(state.step - first_step) / std::max(elapsed, 1e-9);
      const std::int64_t total = num_iterations * batch;
      *run.progress << fmt::format(
          "step {}/{} ({:.0f}%)  iteration {}/{}  {:.0f} steps/s  recent return {}  ETA {}\n",
          state.step, total, 100.0 * static_cast<double>(state.step) / static_cast<double>(total),
          k, num_iterations, rate,
          state.recent_returns.empty() ? std::string("-")
                                       : fmt::format("{:.1f}", RecentReturn(state.recent_returns)),
          FormatDuration(static_cast<double>(total - state.step) / rate));
      run.progress->flush();
    }
    if (run.after_step && !run.after_step(state.step)) break;
  }

  summary.steps = state.step;
  summary.episodes = state.episodes;
  summary.final_eval_mean = state.last_eval_mean;
  summary.final_eval_std = state.last_eval_std;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

LoadedRunEvaluation EvaluateOnPolicyRun(const TrainConfig& config,
                                        const fs::path& run_dir,
                                        int episodes,
                                        std::optional<std::uint64_t> first_seed,
                                        const fs::path& checkpoint) {
  LoadedRunEvaluation out;
  CheckpointDirectory::Loaded loaded = CheckpointDirectory(run_dir).ChosenOrLatest(checkpoint);
  const Checkpoint& c = loaded.checkpoint;
  out.checkpoint = loaded.entry.path;
  out.step = LoopState::Decode(c.Get("loop")).step;

  std::unique_ptr<envs::Env> env = envs::Make(config.env_id);
  const envs::Space& action_space = env->action_space();
  const int obs_dim = env->observation_space().dim();
  Rng init(0);
  PPOOptions options = config.ppo;
  options.total_timesteps = config.total_steps;
  PPO ppo(obs_dim, ActionDimFor(action_space), KindFor(action_space), options, init);
  c.LoadInto("ppo", ppo);
  envs::RunningMeanStd obs_rms(obs_dim);
  {
    std::istringstream in(c.Get("obs_rms"));
    obs_rms.Load(in, "checkpoint obs_rms");
  }
  const Normalisation norm = ResolveNormalisation(config, action_space.is_discrete());
  out.result = EvaluatePolicy(ppo, *env, norm.obs ? &obs_rms : nullptr, config.clip_observation,
                              episodes, first_seed ? *first_seed : config.EvalSeed());
  return out;
}

}  // namespace mnemo::agents
