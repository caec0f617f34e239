#include "agents/train/mappo_trainer.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <map>
#include <memory>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "agents/mappo/mappo.h"
#include "agents/mnemo/mnemo_pi.h"
#include "agents/nn/serialize.h"
#include "agents/train/checkpoint.h"
#include "agents/train/run_files.h"
#include "core/errors.h"
#include "core/rng.h"
#include "envs/mpe/multi_agent_registry.h"
#include "envs/mpe/multi_agent_vector_env.h"

namespace mnemo::agents {
namespace fs = std::filesystem;

namespace {

using namespace run_files;  // NOLINT: the loops' shared plumbing (run_files.h)

constexpr const char* kTimingFile = "timing.csv";
constexpr std::uint64_t kResetStreamBase = 100;  // copy e's reset stream: StreamSeed(seed, 100 + e)

// "key value" lines (values without blanks), the text of the loop and envs sections.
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
template <class T>
std::string IntList(const std::vector<T>& v) {
  if (v.empty()) return "-";
  std::string s;
  for (T x : v) s += (s.empty() ? "" : ",") + std::to_string(x);
  return s;
}
std::vector<int> FromIntList(const std::string& text, const std::string& key) {
  std::vector<int> v;
  if (text == "-") return v;
  std::istringstream list(text);
  for (std::string item; std::getline(list, item, ',');)
    v.push_back(static_cast<int>(FromInt(item, key)));
  return v;
}

struct LoopState {
  std::int64_t iteration = 0, step = 0, episodes = 0, next_checkpoint = 0;
  std::deque<double> recent_returns;
  std::uintmax_t progress_bytes = 0, episodes_bytes = 0, eval_bytes = 0, timing_bytes = 0;
  std::optional<double> last_eval_mean, last_eval_std;

  std::string Encode() const {
    KeyValues kv;
    kv["iteration"] = std::to_string(iteration);
    kv["step"] = std::to_string(step);
    kv["episodes"] = std::to_string(episodes);
    kv["next_checkpoint"] = std::to_string(next_checkpoint);
    std::string recent;
    for (double r : recent_returns) recent += (recent.empty() ? "" : ",") + Hex(r);
    kv["recent_returns"] = recent.empty() ? "-" : recent;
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
    if (get("recent_returns") != "-") {
      std::istringstream list(get("recent_returns"));
      for (std::string item; std::getline(list, item, ',');)
        s.recent_returns.push_back(FromHex(item, "loop.recent_returns"));
    }
    s.progress_bytes = static_cast<std::uintmax_t>(FromInt(get("bytes.progress"), "loop.bytes"));
    s.episodes_bytes = static_cast<std::uintmax_t>(FromInt(get("bytes.episodes"), "loop.bytes"));
    s.eval_bytes = static_cast<std::uintmax_t>(FromInt(get("bytes.eval"), "loop.bytes"));
    s.timing_bytes = static_cast<std::uintmax_t>(FromInt(get("bytes.timing"), "loop.bytes"));
    if (get("eval.mean") != "-") s.last_eval_mean = FromHex(get("eval.mean"), "loop.eval.mean");
    if (get("eval.std") != "-") s.last_eval_std = FromHex(get("eval.std"), "loop.eval.std");
    return s;
  }
};

// An episode's seed from copy e's stream: the top 32 bits of a draw (mpe/simple_spread seeds
// numpy's RandomState, which takes 32-bit seeds).
std::uint64_t EpisodeSeed(Rng& rng) {
  return rng.Next() >> 32;
}

// One copy's episode so far: its seed and actions (what reproduces the env) and its sums.
struct CopyState {
  std::uint64_t episode_seed = 0;
  std::vector<int> actions;     // N per step since the reset, agent order
  double episode_return = 0.0;  // Σ_t mean_i r_{t,i}
  std::int64_t episode_length = 0;
};

// Slot t's columns of copy e from the agents' observations and the centralised state.
void WriteCopy(MappoBuffer& buf,
               int t,
               int e,
               const std::vector<Eigen::VectorXd>& obs,
               const Eigen::VectorXd& state) {
  const int n = buf.num_agents();
  auto o = buf.obs(t);
  auto s = buf.share_obs(t);
  for (int i = 0; i < n; ++i) {
    o.col(e * n + i) = obs[static_cast<std::size_t>(i)].cast<float>();
    s.col(e * n + i) = state.cast<float>();  // share_obs: the same state for every agent (§A8)
  }
}

std::vector<Eigen::VectorXd> ActionVectors(const std::vector<int>& a, std::size_t first, int n) {
  std::vector<Eigen::VectorXd> v(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    v[static_cast<std::size_t>(i)] = Eigen::VectorXd::Constant(1, a[first + i]);
  return v;
}

// The deterministic evaluation: argmax per agent; an episode's return is Σ_t mean_i r_{t,i}.
EvaluationResult EvaluateMappo(MAPPO& mappo,
                               envs::MultiAgentEnv& env,
                               int episodes,
                               std::uint64_t first_seed) {
  const int n = env.num_agents();
  Eigen::MatrixXf obs(mappo.obs_dim(), n), act(1, n);
  // recurrent: the actor's GRU state per agent, zero (and masked) at each episode's first step
  const int h = mappo.recurrent() ? mappo.hidden_size() : 0;
  Eigen::MatrixXf hidden(h, n), masks(1, n);
  std::vector<Eigen::VectorXd> actions(static_cast<std::size_t>(n), Eigen::VectorXd::Zero(1));
  EvaluationResult result;
  for (int ep = 0; ep < episodes; ++ep) {
    std::vector<Eigen::VectorXd> o = env.Reset(first_seed + static_cast<std::uint64_t>(ep));
    double ret = 0.0;
    std::int64_t length = 0;
    hidden.setZero();
    masks.setZero();
    for (;;) {
      for (int i = 0; i < n; ++i) obs.col(i) = o[static_cast<std::size_t>(i)].cast<float>();
      if (mappo.recurrent()) {
        mappo.ActDeterministic(obs, hidden, masks, act, hidden);
        masks.setOnes();
      } else {
        mappo.ActDeterministic(obs, act);
      }
      for (int i = 0; i < n; ++i) actions[static_cast<std::size_t>(i)][0] = act(0, i);
      envs::MultiAgentStepResult r = env.Step(actions);
      ret += r.rewards.mean();
      ++length;
      if (r.done()) break;
      o = std::move(r.observations);
    }
    result.returns.push_back(ret);
    result.lengths.push_back(length);
  }
  return result;
}

std::string ProgressHeader(bool mnemo) {
  std::string h =
      "step,iteration,episodes,average_episode_rewards,episode_return,recent_return,policy_loss,"
      "value_loss,entropy,ratio,clipfrac,actor_grad_norm,critic_grad_norm,advantage_mean,"
      "advantage_std,value_norm_mean,value_norm_std,actor_steps,critic_steps,value_norm_updates";
  if (mnemo)
    h += ",mnemo_active,mnemo_w2,mnemo_kl_align_old,mnemo_kl_old_align,mnemo_retrieval_distance,"
         "mnemo_nearest_distance,mnemo_memory_size,mnemo_anchor_entropy,mnemo_policy_entropy,"
         "mnemo_anchor_log_ratio,mnemo_failures,mnemo_penalty";
  return h;
}

// Slot 0 of obs, share_obs and masks (recurrent: and the actor's and critic's hidden states in
// flight), as float bits.
std::vector<nn::MatrixMap> SlotZero(MappoBuffer& buf) {
  std::vector<nn::MatrixMap> slots = {buf.obs(0), buf.share_obs(0), buf.masks(0)};
  if (buf.hidden_dim() > 0) {
    slots.push_back(buf.actor_hidden(0));
    slots.push_back(buf.critic_hidden(0));
  }
  return slots;
}
std::string EncodeSlotZero(MappoBuffer& buf) {
  std::ostringstream out(std::ios::binary);
  nn::BinaryWriter w(out);
  for (const nn::MatrixMap& m : SlotZero(buf)) {
    w.U64(static_cast<std::uint64_t>(m.size()));
    w.F32s(m.data(), static_cast<std::size_t>(m.size()));
  }
  return std::move(out).str();
}
void DecodeSlotZero(const std::string& bytes, MappoBuffer& buf) {
  std::istringstream in(bytes, std::ios::binary);
  nn::BinaryReader r(in);
  for (nn::MatrixMap m : SlotZero(buf)) {
    r.ExpectU64(static_cast<std::uint64_t>(m.size()), "checkpoint buffer.slot0", "run");
    r.F32s(m.data(), static_cast<std::size_t>(m.size()), "checkpoint buffer.slot0");
  }
}

struct Task {
  int num_agents, obs_dim, share_dim, num_actions;
};
Task Describe(const envs::MultiAgentEnv& env) {
  return {env.num_agents(), env.observation_space(0).dim(), env.state_space().dim(),
          env.action_space(0).n()};
}

}  // namespace

TrainSummary RunMappoTraining(const TrainConfig& config, const TrainRunOptions& run) {
  config.Validate();
  MNEMO_CHECK(config.algo == Algo::kMappo);
  CheckOutputDirectory(run);
  const auto start = std::chrono::steady_clock::now();

  const MAPPOOptions& options = config.mappo;
  const int num_envs = options.n_rollout_threads, num_steps = options.episode_length;
  const std::int64_t iteration_steps = std::int64_t{num_envs} * num_steps;
  const std::int64_t num_iterations = config.total_steps / iteration_steps;

  envs::MultiAgentVectorEnvOptions vector_options;
  vector_options.num_threads = config.num_threads;
  envs::MultiAgentVectorEnv vec(
      num_envs, [&](int) { return envs::MakeMultiAgent(config.env_id); }, vector_options);
  std::unique_ptr<envs::MultiAgentEnv> eval_env = envs::MakeMultiAgent(config.env_id);
  const Task task = Describe(vec.env(0));
  const int n = task.num_agents;

  Rng init(StreamSeed(config.seed, 0)), action_rng(StreamSeed(config.seed, 1)),
      update_rng(StreamSeed(config.seed, 2));
  std::vector<Rng> reset_rng;
  for (int e = 0; e < num_envs; ++e)
    reset_rng.emplace_back(
        StreamSeed(config.seed, kResetStreamBase + static_cast<std::uint64_t>(e)));
  MAPPO mappo(task.obs_dim, task.share_dim, task.num_actions, n, options, init);
  MappoBuffer buf = mappo.MakeBuffer();
  std::unique_ptr<MnemoPi> mnemo;
  if (config.use_mnemo)
    mnemo = std::make_unique<MnemoPi>(PolicyKind::kCategorical, task.obs_dim, task.num_actions,
                                      config.mnemo_pi);
  const Eigen::VectorXf no_log_std;  // categorical: no ℓ
  Eigen::MatrixXf no_next_hidden(mappo.recurrent() ? mappo.hidden_size() : 0, 0);

  CheckpointDirectory checkpoints(run.out_dir);
  LoopState state;
  state.next_checkpoint = config.checkpoint_every > 0 ? config.checkpoint_every
                                                      : std::numeric_limits<std::int64_t>::max();
  TrainSummary summary;
  std::vector<CopyState> copies(static_cast<std::size_t>(num_envs));

  const std::optional<CheckpointDirectory::Loaded> loaded = StartingCheckpoint(run, checkpoints);
  vec.Reset();  // the vector env's own bookkeeping; every copy is then reset by the loop
  if (loaded) {
    const Checkpoint& c = loaded->checkpoint;
    RequireSameConfig(c, config, run, loaded->entry.path);
    state = LoopState::Decode(c.Get("loop"));
    c.LoadInto("mappo", mappo);
    if (mnemo) c.LoadInto("mnemo_pi", *mnemo);
    action_rng.Restore(c.Get("rng.action"), "checkpoint rng.action");
    update_rng.Restore(c.Get("rng.update"), "checkpoint rng.update");
    for (int e = 0; e < num_envs; ++e)
      reset_rng[e].Restore(c.Get("rng.reset." + std::to_string(e)),
                           "checkpoint rng.reset." + std::to_string(e));
    DecodeSlotZero(c.Get("buffer.slot0"), buf);
    const KeyValues kv = DecodeKv(c.Get("envs"));
    if (FromInt(Need(kv, "envs", "copies"), "envs.copies") != num_envs)
      throw InvalidArgument(
          "checkpoint envs: the number of copies differs from "
          "mappo.n_rollout_threads");
    const Eigen::MatrixXf recorded = buf.obs(0);
    for (int e = 0; e < num_envs; ++e) {
      const std::string p = "copy" + std::to_string(e) + ".";
      CopyState& s = copies[static_cast<std::size_t>(e)];
      s.episode_seed = FromUint(Need(kv, "envs", p + "seed"), "envs." + p + "seed");
      s.actions = FromIntList(Need(kv, "envs", p + "actions"), "envs." + p + "actions");
      s.episode_return = FromHex(Need(kv, "envs", p + "return"), "envs." + p + "return");
      s.episode_length = FromInt(Need(kv, "envs", p + "length"), "envs." + p + "length");
      if (s.actions.size() != static_cast<std::size_t>(s.episode_length) * n)
        throw InvalidArgument("checkpoint envs: copy " + std::to_string(e) +
                              " has inconsistent sizes");
      std::vector<Eigen::VectorXd> obs = vec.env(e).Reset(s.episode_seed);
      for (std::int64_t t = 0; t < s.episode_length; ++t) {
        envs::MultiAgentStepResult r =
            vec.env(e).Step(ActionVectors(s.actions, static_cast<std::size_t>(t) * n, n));
        if (r.done())
          throw InvalidArgument(fmt::format(
              "--resume: replaying copy {}'s episode ended it at its step {}: {} is not "
              "deterministic here",
              e, t + 1, config.env_id));
        obs = std::move(r.observations);
      }
      WriteCopy(buf, 0, e, obs, vec.env(e).State());
      for (int i = 0; i < n; ++i)
        if (buf.obs(0).col(e * n + i) != recorded.col(e * n + i))
          throw InvalidArgument(fmt::format(
              "--resume: replaying copy {}'s episode does not reproduce its observation: {} is "
              "not deterministic here",
              e, config.env_id));
    }
    summary.resumed_from = state.step;
    summary.last_checkpoint = loaded->entry.path;
  } else {
    WriteFileAtomically(run.out_dir / kConfigFile,
                        ToYaml(config, YamlSections::kActive, run.run_info));
    for (int e = 0; e < num_envs; ++e) {
      CopyState& s = copies[static_cast<std::size_t>(e)];
      s.episode_seed = EpisodeSeed(reset_rng[e]);
      const std::vector<Eigen::VectorXd> obs = vec.env(e).Reset(s.episode_seed);
      WriteCopy(buf, 0, e, obs, vec.env(e).State());
    }
    buf.masks(0).setOnes();  // the first iteration's mask[0] = 1 (§B3)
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
    c.AddSaved("mappo", mappo);
    if (mnemo) c.AddSaved("mnemo_pi", *mnemo);
    KeyValues kv;
    kv["copies"] = std::to_string(num_envs);
    for (int e = 0; e < num_envs; ++e) {
      const std::string p = "copy" + std::to_string(e) + ".";
      const CopyState& s = copies[static_cast<std::size_t>(e)];
      kv[p + "seed"] = std::to_string(s.episode_seed);
      kv[p + "actions"] = IntList(s.actions);
      kv[p + "return"] = Hex(s.episode_return);
      kv[p + "length"] = std::to_string(s.episode_length);
    }
    c.Add("envs", EncodeKv(kv));
    c.Add("buffer.slot0", EncodeSlotZero(buf));
    c.Add("rng.action", action_rng.Save());
    c.Add("rng.update", update_rng.Save());
    for (int e = 0; e < num_envs; ++e) c.Add("rng.reset." + std::to_string(e), reset_rng[e].Save());
    summary.last_checkpoint = checkpoints.Write(state.step, c);
    checkpoints.Prune(config.checkpoint_keep);
  };

  const std::uint64_t eval_seed = config.EvalSeed();
  const std::int64_t first_step = state.step;
  auto last_print = start;
  auto iteration_start = start;
  bool stop = false;
  std::vector<Eigen::MatrixXd> env_actions(static_cast<std::size_t>(n),
                                           Eigen::MatrixXd::Zero(num_envs, 1));

  while (!stop && state.iteration < num_iterations) {
    const std::int64_t k = ++state.iteration;
    std::int64_t iter_episodes = 0;
    double iter_return = 0.0;

    for (int t = 0; t < num_steps; ++t) {
      // every agent's action from its own observation; the critic on share_obs (§B3);
      // recurrent: from the stored states × mask[t], the new states into slot t + 1
      if (mappo.recurrent()) {
        mappo.Act(buf.obs(t), buf.actor_hidden(t), buf.masks(t), action_rng, buf.actions(t),
                  buf.log_probs(t), buf.actor_hidden(t + 1));
        mappo.Values(mappo.CriticInput(buf, t), buf.critic_hidden(t), buf.masks(t), buf.values(t),
                     buf.critic_hidden(t + 1));
      } else {
        mappo.Act(buf.obs(t), action_rng, buf.actions(t), buf.log_probs(t));
        mappo.Values(mappo.CriticInput(buf, t), buf.values(t));
      }
      const auto acts = buf.actions(t);
      for (int e = 0; e < num_envs; ++e)
        for (int i = 0; i < n; ++i)
          env_actions[static_cast<std::size_t>(i)](e, 0) = static_cast<double>(acts(0, e * n + i));
      envs::MultiAgentVectorStepResult r = vec.Step(env_actions);
      state.step += num_envs;
      auto rewards = buf.rewards(t);
      auto next_masks = buf.masks(t + 1);
      for (int e = 0; e < num_envs; ++e) {
        CopyState& s = copies[static_cast<std::size_t>(e)];
        double mean_reward = 0.0;
        for (int i = 0; i < n; ++i) {
          rewards(0, e * n + i) = static_cast<float>(r.rewards(e, i));
          mean_reward += r.rewards(e, i);
          s.actions.push_back(static_cast<int>(acts(0, e * n + i)));
        }
        s.episode_return += mean_reward / n;
        ++s.episode_length;
        const bool done = r.terminated(e) || r.truncated(e);
        for (int i = 0; i < n; ++i) next_masks(0, e * n + i) = done ? 0.0f : 1.0f;
        if (!done) {
          std::vector<Eigen::VectorXd> obs(static_cast<std::size_t>(n));
          for (int i = 0; i < n; ++i)
            obs[static_cast<std::size_t>(i)] = r.observations[static_cast<std::size_t>(i)].row(e);
          WriteCopy(buf, t + 1, e, obs, r.states.row(e).transpose());
          continue;
        }
        // the episode ended: the hidden states of its agents zeroed (§B3), an episodes.csv row,
        // a seeded reset
        if (mappo.recurrent())
          for (nn::MatrixMap hs : {buf.actor_hidden(t + 1), buf.critic_hidden(t + 1)})
            hs.middleCols(Eigen::Index{e} * n, n).setZero();
        episodes_csv.Write(
            Join({std::to_string(state.step), std::to_string(state.episodes), Num(s.episode_return),
                  std::to_string(s.episode_length), r.terminated(e) ? "1" : "0"}));
        ++state.episodes;
        ++iter_episodes;
        iter_return += s.episode_return;
        state.recent_returns.push_back(s.episode_return);
        if (static_cast<int>(state.recent_returns.size()) > kRecentEpisodes)
          state.recent_returns.pop_front();
        s.episode_return = 0.0;
        s.episode_length = 0;
        s.actions.clear();
        s.episode_seed = EpisodeSeed(reset_rng[e]);
        const std::vector<Eigen::VectorXd> obs = vec.env(e).Reset(s.episode_seed);
        WriteCopy(buf, t + 1, e, obs, vec.env(e).State());
      }
      if (t + 1 < num_steps && run.after_step && !run.after_step(state.step)) {
        stop = true;
        break;
      }
    }
    if (stop) break;

    // The update.
    // next_value (recurrent: from critic-hidden[T] × mask[T])
    if (mappo.recurrent())
      mappo.Values(mappo.CriticInput(buf, num_steps), buf.critic_hidden(num_steps),
                   buf.masks(num_steps), buf.values(num_steps), no_next_hidden);
    else
      mappo.Values(mappo.CriticInput(buf, num_steps), buf.values(num_steps));
    if (mnemo)  // the old policy's logits at every rollout sample (recurrent: its stored states)
      mnemo->PrepareRollout(buf.rollout_obs(), buf.actions(), buf.log_probs(),
                            mappo.RolloutLogits(buf), no_log_std, k);
    const MappoUpdateStats u = mappo.Update(buf, update_rng, mnemo.get());
    if (mnemo) mnemo->Store();
    buf.AfterUpdate();
    if (!std::isfinite(u.policy_loss) || !std::isfinite(u.value_loss) ||
        !std::isfinite(u.entropy) || !mappo.actor().params().allFinite() ||
        !mappo.critic().params().allFinite()) {
      summary.diverged = true;
      summary.message = fmt::format(
          "diverged at step {}: a MAPPO loss or parameter is not finite; stopped. The last good "
          "checkpoint is {}",
          state.step,
          summary.last_checkpoint.empty() ? std::string("none") : summary.last_checkpoint.string());
      break;
    }

    // §B9: average_episode_rewards = T × mean(reward buffer)
    const double average_episode_rewards =
        static_cast<double>(num_steps) * buf.rewards().cast<double>().mean();
    const double mean_return = iter_episodes > 0 ? iter_return / static_cast<double>(iter_episodes)
                                                 : std::numeric_limits<double>::quiet_NaN();
    std::vector<std::string> row = {std::to_string(state.step),
                                    std::to_string(k),
                                    std::to_string(state.episodes),
                                    Num(average_episode_rewards),
                                    Num(mean_return),
                                    Num(RecentReturn(state.recent_returns)),
                                    Num(u.policy_loss),
                                    Num(u.value_loss),
                                    Num(u.entropy),
                                    Num(u.ratio),
                                    Num(u.clipfrac),
                                    Num(u.actor_grad_norm),
                                    Num(u.critic_grad_norm),
                                    Num(u.advantage_mean),
                                    Num(u.advantage_std),
                                    Num(mappo.value_norm().mean()),
                                    Num(mappo.value_norm().stddev()),
                                    std::to_string(u.actor_steps),
                                    std::to_string(u.critic_steps),
                                    std::to_string(u.value_norm_updates)};
    if (mnemo) {
      const MnemoPiStats& m = mnemo->last_stats();
      for (const std::string& f :
           {std::string(m.active ? "1" : "0"), Num(m.w2), Num(m.kl_align_old), Num(m.kl_old_align),
            Num(m.retrieval_distance), Num(m.nearest_distance), Num(m.memory_size),
            Num(m.anchor_entropy), Num(m.policy_entropy), Num(m.anchor_log_ratio),
            std::to_string(m.failures), Num(u.penalty)})
        row.push_back(f);
    }
    progress_csv.Write(Join(row));
    const auto now = std::chrono::steady_clock::now();
    const double iter_seconds = std::chrono::duration<double>(now - iteration_start).count();
    iteration_start = now;
    timing_csv.Write(Join({std::to_string(state.step), fmt::format("{:.6f}", iter_seconds),
                           fmt::format("{:.1f}", static_cast<double>(iteration_steps) /
                                                     std::max(iter_seconds, 1e-9))}));

    const bool last = k == num_iterations;
    const std::int64_t previous = state.step - iteration_steps;
    if ((config.eval_every > 0 && state.step / config.eval_every > previous / config.eval_every) ||
        last) {
      const EvaluationResult e = EvaluateMappo(mappo, *eval_env, config.eval_episodes, eval_seed);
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
      const std::int64_t total = num_iterations * iteration_steps;
      *run.progress << fmt::format(
          "step {}/{} ({:.0f}%)  iteration {}/{}  {:.0f} steps/s  average_episode_rewards {:.1f}  "
          "entropy {:.3f}  ETA {}\n",
          state.step, total, 100.0 * static_cast<double>(state.step) / static_cast<double>(total),
          k, num_iterations, rate, average_episode_rewards, u.entropy,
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

LoadedRunEvaluation EvaluateMappoRun(const TrainConfig& config,
                                     const fs::path& run_dir,
                                     int episodes,
                                     std::optional<std::uint64_t> first_seed,
                                     const fs::path& checkpoint) {
  LoadedRunEvaluation out;
  CheckpointDirectory::Loaded loaded = CheckpointDirectory(run_dir).ChosenOrLatest(checkpoint);
  const Checkpoint& c = loaded.checkpoint;
  out.checkpoint = loaded.entry.path;
  out.step = LoopState::Decode(c.Get("loop")).step;
  std::unique_ptr<envs::MultiAgentEnv> env = envs::MakeMultiAgent(config.env_id);
  const Task task = Describe(*env);
  Rng init(0);
  MAPPO mappo(task.obs_dim, task.share_dim, task.num_actions, task.num_agents, config.mappo, init);
  c.LoadInto("mappo", mappo);
  out.result = EvaluateMappo(mappo, *env, episodes, first_seed ? *first_seed : config.EvalSeed());
  return out;
}

}  // namespace mnemo::agents
