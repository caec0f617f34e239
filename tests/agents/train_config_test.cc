// Training configs (agents/train/config.h): every key round-trips through the YAML dump, the order
// of precedence (base < task preset < --config < --set < flags), errors that name origin, key and
// value, and the shipped presets.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include "agents/train/config.h"
#include "core/errors.h"
#include "envs/registry.h"
#include "tests/agents/scratch_dir.h"

namespace mnemo::agents {
namespace {

namespace fs = std::filesystem;

using testing::ScratchDir;

// The error message of f(), or "no error".
template <class F>
std::string ConfigErrorOf(F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "no error";
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// A value different from the default for every key. The test below fails when a key is added to
// the table without an entry here.
const std::map<std::string, std::string>& NonDefaultValues() {
  static const std::map<std::string, std::string> values = {
      {"train.algo", "ddpg"},
      {"train.env_id", "Hopper-v4"},
      {"train.total_steps", "123456"},
      {"train.seed", "42"},
      {"train.mnemo", "true"},
      {"train.eval_every", "777"},
      {"train.eval_episodes", "3"},
      {"train.eval_seed", "5"},
      {"train.log_every", "99"},
      {"train.checkpoint_every", "4321"},
      {"train.checkpoint_keep", "7"},
      {"train.checkpoint_replay", "false"},
      {"td3.preset", "paper"},
      {"td3.actor_hidden", "[32, 16, 8]"},
      {"td3.critic_hidden", "[48]"},
      {"td3.activation", "tanh"},
      {"td3.actor_optimizer.learning_rate", "0.00123"},
      {"td3.actor_optimizer.beta1", "0.85"},
      {"td3.actor_optimizer.beta2", "0.995"},
      {"td3.actor_optimizer.eps", "1e-06"},
      {"td3.critic_optimizer.learning_rate", "0.0007"},
      {"td3.critic_optimizer.beta1", "0.8"},
      {"td3.critic_optimizer.beta2", "0.98"},
      {"td3.critic_optimizer.eps", "1e-05"},
      {"td3.gamma", "0.98"},
      {"td3.tau", "0.01"},
      {"td3.policy_noise", "0.3"},
      {"td3.noise_clip", "0.7"},
      {"td3.policy_frequency", "3"},
      {"td3.exploration_noise", "0.25"},
      {"td3.batch_size", "64"},
      {"td3.buffer_size", "5000"},
      {"td3.learning_starts", "333"},
      {"ddpg.preset", "paper"},
      {"ddpg.actor_hidden", "[20, 10]"},
      {"ddpg.critic_hidden", "[30, 30, 30]"},
      {"ddpg.activation", "tanh"},
      {"ddpg.actor_optimizer.learning_rate", "0.002"},
      {"ddpg.actor_optimizer.beta1", "0.7"},
      {"ddpg.actor_optimizer.beta2", "0.9"},
      {"ddpg.actor_optimizer.eps", "1e-07"},
      {"ddpg.critic_optimizer.learning_rate", "0.003"},
      {"ddpg.critic_optimizer.beta1", "0.6"},
      {"ddpg.critic_optimizer.beta2", "0.95"},
      {"ddpg.critic_optimizer.eps", "2e-08"},
      {"ddpg.gamma", "0.95"},
      {"ddpg.tau", "0.02"},
      {"ddpg.policy_frequency", "4"},
      {"ddpg.exploration_noise", "0.4"},
      {"ddpg.exploration_noise_final", "0.05"},
      {"ddpg.batch_size", "32"},
      {"ddpg.buffer_size", "7000"},
      {"ddpg.learning_starts", "55"},
      {"mnemo.preset", "literal_alg2"},
      {"mnemo.memory.capacity", "12345"},
      {"mnemo.memory.eviction", "reservoir"},
      {"mnemo.memory.seed", "9"},
      {"mnemo.retrieval.similarity.kernel", "cosine"},
      {"mnemo.retrieval.similarity.alpha", "0.3"},
      {"mnemo.retrieval.similarity.eps", "1e-06"},
      {"mnemo.retrieval.weighting", "median_softmax"},
      {"mnemo.retrieval.temperature", "0.5"},
      {"mnemo.retrieval.k", "7"},
      {"mnemo.retrieval.k_min", "2"},
      {"mnemo.retrieval.k_max", "40"},
      {"mnemo.fusion.form", "recursive"},
      {"mnemo.fusion.alpha", "2.5"},
      {"mnemo.fusion.eps", "0.001"},
      {"mnemo.fusion.beta", "0.25"},
      {"mnemo.actor_update", "target_regression"},
      {"mnemo.perturbation.lambda_min", "0.01"},
      {"mnemo.perturbation.lambda_max", "0.2"},
      {"mnemo.perturbation.t_max", "1000.0"},
      {"mnemo.perturbation.eps", "1e-06"},
      {"mnemo.query_states", "environment"},
      {"mnemo.store_states", "environment"},
      {"mnemo.store_per_update", "17"},
      {"mnemo.clock", "actor_updates"},
      // the on-policy loop and PPO (agents/train/ppo_config_keys.h)
      {"train.num_threads", "3"},
      {"train.normalize_observation", "true"},
      {"train.normalize_reward", "false"},
      {"train.clip_observation", "5"},
      {"train.clip_reward", "4"},
      {"ppo.preset", "paper"},
      {"ppo.num_envs", "2"},
      {"ppo.num_steps", "512"},
      {"ppo.gamma", "0.97"},
      {"ppo.gae_lambda", "0.9"},
      {"ppo.update_epochs", "3"},
      {"ppo.num_minibatches", "8"},
      {"ppo.clip_coef", "0.1"},
      {"ppo.clip_vloss", "false"},
      {"ppo.vf_coef", "0.7"},
      {"ppo.ent_coef", "0.02"},
      {"ppo.max_grad_norm", "1.5"},
      {"ppo.optimizer.learning_rate", "0.001"},
      {"ppo.optimizer.beta1", "0.8"},
      {"ppo.optimizer.beta2", "0.99"},
      {"ppo.optimizer.eps", "1e-07"},
      {"ppo.anneal_lr", "false"},
      {"ppo.target_kl", "0.015"},
      {"ppo.norm_adv", "false"},
      {"ppo.actor_hidden", "[16, 8]"},
      {"ppo.critic_hidden", "[32]"},
      {"ppo.activation", "relu"},
      {"ppo.mean_head", "tanh"},
      {"ppo.network", "minatar_conv"},
      {"ppo.initial_std", "0.5"},
      {"ppo.hidden_gain", "1"},
      {"ppo.actor_output_gain", "0.1"},
      {"ppo.critic_output_gain", "0.5"},
      // Mnemo-π (agents/train/mnemo_pi_config_keys.h)
      {"mnemo_pi.preset", "literal_alg3"},
      {"mnemo_pi.form", "align_kl_penalty"},
      {"mnemo_pi.memory.capacity", "4321"},
      {"mnemo_pi.memory.eviction", "reservoir"},
      {"mnemo_pi.memory.seed", "5"},
      {"mnemo_pi.retrieval.similarity.kernel", "cosine"},
      {"mnemo_pi.retrieval.similarity.alpha", "0.3"},
      {"mnemo_pi.retrieval.similarity.eps", "1e-06"},
      {"mnemo_pi.retrieval.weighting", "median_softmax"},
      {"mnemo_pi.retrieval.temperature", "0.5"},
      {"mnemo_pi.retrieval.k", "7"},
      {"mnemo_pi.retrieval.k_min", "2"},
      {"mnemo_pi.retrieval.k_max", "40"},
      {"mnemo_pi.history", "mixture"},
      {"mnemo_pi.alignment.rho", "2.5"},
      {"mnemo_pi.alignment.kl", "reverse"},
      {"mnemo_pi.period", "3"},
      {"mnemo_pi.store_per_iteration", "100"},
      {"mnemo_pi.store_before_retrieval", "true"},
      {"mnemo_pi.penalty_coef", "0.25"},
      {"mnemo_pi.sinkhorn.epsilon", "0.05"},
      {"mnemo_pi.sinkhorn.max_iter", "200"},
      {"mnemo_pi.sinkhorn.tol", "1e-07"},
      {"mnemo_pi.sinkhorn.domain", "plain"},
      {"mnemo_pi.sample_fusion.samples", "32"},
      {"mnemo_pi.sample_fusion.sinkhorn.epsilon", "0.05"},
      {"mnemo_pi.sample_fusion.sinkhorn.max_iter", "200"},
      {"mnemo_pi.sample_fusion.sinkhorn.tol", "1e-07"},
      {"mnemo_pi.sample_fusion.sinkhorn.domain", "plain"},
      {"mnemo_pi.sample_fusion.transport", "barycentric_projection"},
      {"mnemo_pi.sample_fusion.ddof", "1"},
      {"mnemo_pi.sample_fusion.std_floor", "0.001"},
      {"mnemo_pi.fusion_seed", "11"},
      // mappo.* (agents/train/mappo_config_keys.h)
      {"mappo.preset", "config_defaults"},
      {"mappo.recurrent", "true"},
      {"mappo.data_chunk_length", "5"},
      {"mappo.n_rollout_threads", "16"},
      {"mappo.episode_length", "50"},
      {"mappo.ppo_epoch", "4"},
      {"mappo.num_mini_batch", "2"},
      {"mappo.clip_param", "0.1"},
      {"mappo.entropy_coef", "0.02"},
      {"mappo.value_loss_coef", "0.5"},
      {"mappo.max_grad_norm", "5"},
      {"mappo.gamma", "0.95"},
      {"mappo.gae_lambda", "0.9"},
      {"mappo.use_huber_loss", "false"},
      {"mappo.huber_delta", "2"},
      {"mappo.use_clipped_value_loss", "false"},
      {"mappo.use_valuenorm", "false"},
      {"mappo.value_norm.beta", "0.999"},
      {"mappo.value_norm.epsilon", "0.0001"},
      {"mappo.value_norm.var_floor", "0.1"},
      {"mappo.actor_optimizer.learning_rate", "0.0005"},
      {"mappo.actor_optimizer.beta1", "0.8"},
      {"mappo.actor_optimizer.beta2", "0.99"},
      {"mappo.actor_optimizer.eps", "1e-08"},
      {"mappo.critic_optimizer.learning_rate", "0.0003"},
      {"mappo.critic_optimizer.beta1", "0.85"},
      {"mappo.critic_optimizer.beta2", "0.995"},
      {"mappo.critic_optimizer.eps", "1e-06"},
      {"mappo.hidden_size", "32"},
      {"mappo.layer_n", "2"},
      {"mappo.activation", "relu"},
      {"mappo.use_feature_normalization", "false"},
      {"mappo.actor_output_gain", "0.1"},
      {"mappo.critic_output_gain", "0.5"},
      {"mappo.use_centralized_v", "false"},
  };
  return values;
}

std::string GetKey(const TrainConfig& c, const std::string& name) {
  for (const ConfigKey& k : ConfigKeys())
    if (k.name == name) return k.get(c);
  ADD_FAILURE() << "no key " << name;
  return "";
}

TEST(TrainConfig, KeyTableHasUniqueNamesAndATestValueForEach) {
  std::set<std::string> names;
  for (const ConfigKey& k : ConfigKeys()) {
    EXPECT_TRUE(names.insert(k.name).second) << "duplicate key " << k.name;
    EXPECT_EQ(NonDefaultValues().count(k.name), 1u) << "no test value for " << k.name;
  }
  for (const auto& [name, value] : NonDefaultValues())
    EXPECT_EQ(names.count(name), 1u) << "test value for a key that does not exist: " << name;
}

TEST(TrainConfig, EveryKeyRoundTripsThroughTheDump) {
  for (const ConfigKey& key : ConfigKeys()) {
    SCOPED_TRACE(key.name);
    TrainConfig c;
    const std::string before = key.get(c);
    ApplySet(c, key.name + "=" + NonDefaultValues().at(key.name));
    EXPECT_NE(key.get(c), before) << "the test value is the default";
    const std::string dump = ToYaml(c, YamlSections::kAll);
    TrainConfig back;
    LoadYamlInto(back, YAML::Load(dump), "dump.yaml");
    EXPECT_EQ(key.get(back), key.get(c));
    EXPECT_EQ(ToYaml(back, YamlSections::kAll), dump);
  }
}

TEST(TrainConfig, AllKeysChangedAtOnceRoundTrip) {
  std::string yaml;
  for (const auto& [name, value] : NonDefaultValues()) yaml += name + ": " + value + "\n";
  TrainConfig c;
  LoadYamlInto(c, YAML::Load(yaml), "flat.yaml");  // flat dotted keys are accepted too
  for (const auto& [name, value] : NonDefaultValues()) {
    TrainConfig single;  // the value's canonical text, set alone
    ApplySet(single, name + "=" + value);
    EXPECT_EQ(GetKey(c, name), GetKey(single, name)) << name;
  }
  const std::string dump = ToYaml(c, YamlSections::kAll);
  TrainConfig back;
  LoadYamlInto(back, YAML::Load(dump), "dump.yaml");
  EXPECT_EQ(ToYaml(back, YamlSections::kAll), dump);
}

TEST(TrainConfig, ActiveDumpHasOnlyTheChosenAlgorithmAndSkipsRunInfoOnLoad) {
  TrainConfig c;
  c.algo = Algo::kDdpg;
  const std::string dump = ToYaml(c, YamlSections::kActive, {{"version", "0.1.0"}, {"git", "abc"}});
  EXPECT_TRUE(Contains(dump, "\nddpg:\n"));
  EXPECT_FALSE(Contains(dump, "\ntd3:\n"));
  EXPECT_EQ(dump.rfind("run:\n", 0), 0u);
  TrainConfig back;
  LoadYamlInto(back, YAML::Load(dump), "config.yaml");
  EXPECT_EQ(ToYaml(back), ToYaml(c));
}

TEST(TrainConfig, BasePresetKeyAppliesFirstWhateverItsPosition) {
  TrainConfig c;
  LoadYamlInto(c,
               YAML::Load("mnemo:\n  memory:\n    capacity: 77\n  preset: literal_alg2\n"
                          "td3:\n  gamma: 0.5\n  preset: rltools_pendulum\n"),
               "x.yaml");
  MnemoGOptions expected = MnemoGOptions::LiteralAlg2();
  expected.memory.capacity = 77;
  EXPECT_EQ(c.mnemo.memory.capacity, 77u);
  EXPECT_EQ(c.mnemo.fusion.form, expected.fusion.form);
  EXPECT_EQ(c.mnemo.actor_update, expected.actor_update);
  EXPECT_EQ(c.mnemo.store_per_update, expected.store_per_update);
  EXPECT_EQ(c.td3.gamma, 0.5);
  EXPECT_EQ(c.td3.actor_hidden, TD3Options::RLtoolsPendulum().actor_hidden);
  EXPECT_EQ(c.td3.batch_size, TD3Options::RLtoolsPendulum().batch_size);
}

// A preset dir with one Pendulum-v1 entry, for the precedence tests.
const char* kTestPreset =
    "Pendulum-v1:\n"
    "  provenance: test\n"
    "  td3:\n"
    "    gamma: 0.9\n"
    "    tau: 0.1\n"
    "    noise_clip: 0.3\n"
    "    learning_starts: 100\n"
    "  train:\n"
    "    total_steps: 1000\n";

TEST(TrainConfig, PrecedenceIsBaseThenPresetThenFileThenSetThenFlags) {
  ScratchDir dir("config_precedence");
  dir.Write("td3.yaml", kTestPreset);
  const fs::path file =
      dir.Write("run.yaml", "td3:\n  tau: 0.2\n  noise_clip: 0.4\ntrain:\n  total_steps: 5000\n");
  TrainConfigRequest r;
  r.algo = Algo::kTd3;
  r.env_id = "Pendulum-v1";
  r.presets_dir = dir.path();
  r.config_files = {file};
  r.sets = {"td3.noise_clip=0.45"};
  r.total_steps = 3000;
  const TrainConfig c = ResolveTrainConfig(r);
  EXPECT_EQ(c.td3.policy_noise, TD3Options::CleanRLDefaults().policy_noise);  // base
  EXPECT_EQ(c.td3.gamma, 0.9);                                                // preset
  EXPECT_EQ(c.td3.tau, 0.2);                                                  // file over preset
  EXPECT_EQ(c.td3.noise_clip, 0.45);                                          // set over file
  EXPECT_EQ(c.total_steps, 3000);                                             // flag over all
  EXPECT_EQ(c.origins.at("td3.gamma"), (dir.path() / "td3.yaml").string() + ":4 (Pendulum-v1)");
  EXPECT_EQ(c.origins.at("td3.tau"), file.string() + ":2");
  EXPECT_EQ(c.origins.at("td3.noise_clip"), "--set");
  EXPECT_EQ(c.origins.at("train.total_steps"), "--steps");
  EXPECT_TRUE(Contains(c.preset_source, "Pendulum-v1 (test)")) << c.preset_source;

  r.preset = "none";
  r.total_steps = 30'000;  // above the base's 25,000 warm-up steps
  const TrainConfig bare = ResolveTrainConfig(r);
  EXPECT_EQ(bare.td3.gamma, TD3Options::CleanRLDefaults().gamma);
  EXPECT_EQ(bare.td3.learning_starts, TD3Options::CleanRLDefaults().learning_starts);
}

TEST(TrainConfig, FileErrorsNameFileLineKeyAndValue) {
  ScratchDir dir("config_file_errors");
  const fs::path bad_range =
      dir.Write("a.yaml", "train:\n  total_steps: 100000\ntd3:\n  gamma: 1.5\n");
  TrainConfigRequest r;
  r.algo = Algo::kTd3;
  r.env_id = "Pendulum-v1";
  r.preset = "none";
  r.config_files = {bad_range};
  EXPECT_EQ(ConfigErrorOf([&] { ResolveTrainConfig(r); }),
            bad_range.string() + ":4: td3.gamma: must be in [0, 1] (got 1.5)");

  const fs::path not_number = dir.Write("b.yaml", "td3:\n  tau: fast\n");
  r.config_files = {not_number};
  EXPECT_EQ(ConfigErrorOf([&] { ResolveTrainConfig(r); }),
            not_number.string() + ":2: td3.tau: not a number (got fast)");

  const fs::path typo = dir.Write("c.yaml", "td3:\n  gama: 0.9\n");
  r.config_files = {typo};
  EXPECT_EQ(ConfigErrorOf([&] { ResolveTrainConfig(r); }),
            typo.string() + ":2: td3.gama: unknown key; did you mean td3.gamma?");

  const fs::path wrong_section = dir.Write("d.yaml", "\ngamma: 0.9\n");
  r.config_files = {wrong_section};
  EXPECT_EQ(
      ConfigErrorOf([&] { ResolveTrainConfig(r); }),
      wrong_section.string() +
          ":2: gamma: unknown key; did you mean td3.gamma, ddpg.gamma, ppo.gamma or mappo.gamma?");

  const fs::path syntax = dir.Write("e.yaml", "td3:\n  gamma: [0.9\n");
  r.config_files = {syntax};
  const std::string message = ConfigErrorOf([&] { ResolveTrainConfig(r); });
  EXPECT_TRUE(Contains(message, syntax.string() + ":")) << message;
  EXPECT_TRUE(Contains(message, "YAML syntax error")) << message;

  const fs::path list = dir.Write("f.yaml", "td3:\n  actor_hidden: [64, 0]\n");
  r.config_files = {list};
  r.total_steps = 100000;
  EXPECT_EQ(ConfigErrorOf([&] { ResolveTrainConfig(r); }),
            list.string() + ":2: td3.actor_hidden[1]: must be >= 1 (got 0)");
}

TEST(TrainConfig, SetErrorsNameKeyAndValue) {
  TrainConfig c;
  EXPECT_EQ(ConfigErrorOf([&] { ApplySet(c, "td3.gamma=abc"); }),
            "--set: td3.gamma: not a number (got abc)");
  EXPECT_EQ(ConfigErrorOf([&] { ApplySet(c, "td3.batch_size=1.5"); }),
            "--set: td3.batch_size: not an integer (got 1.5)");
  EXPECT_EQ(ConfigErrorOf([&] { ApplySet(c, "td3.gamma"); }),
            "--set: expected key=value (got td3.gamma)");
  EXPECT_EQ(ConfigErrorOf([&] { ApplySet(c, "td3.actor_hidden=64"); }),
            "--set: td3.actor_hidden: expected a list of integers such as [256, 256] (got 64)");
  const std::string weighting =
      ConfigErrorOf([&] { ApplySet(c, "mnemo.retrieval.weighting=softmaxx"); });
  EXPECT_EQ(weighting.rfind("--set: mnemo.retrieval.weighting: ", 0), 0u) << weighting;
  EXPECT_TRUE(Contains(weighting, "median_softmax")) << weighting;
  EXPECT_TRUE(Contains(weighting, "softmaxx")) << weighting;
  EXPECT_EQ(ConfigErrorOf([&] { ApplySet(c, "td3.learning_rate=0.1"); }),
            "--set: td3.learning_rate: unknown key; did you mean "
            "td3.actor_optimizer.learning_rate or td3.critic_optimizer.learning_rate?");
  EXPECT_TRUE(Contains(ConfigErrorOf([&] { ApplySet(c, "td3.actor_optimizer=0.1"); }),
                       "is a section, not a key"));
  // a value out of range is refused by Validate, naming --set as its origin
  ApplySet(c, "train.env_id=Pendulum-v1");
  ApplySet(c, "td3.tau=-0.5");
  EXPECT_EQ(ConfigErrorOf([&] { c.Validate(); }), "--set: td3.tau: must be in [0, 1] (got -0.5)");
}

TEST(TrainConfig, SetAcceptsListsIntegralFloatsAndNull) {
  TrainConfig c;
  ApplySet(c, "td3.actor_hidden=[64,32]");
  EXPECT_EQ(c.td3.actor_hidden, (std::vector<int>{64, 32}));
  ApplySet(c, "train.total_steps=2e4");
  EXPECT_EQ(c.total_steps, 20000);
  ApplySet(c, "mnemo.fusion.beta=0.3");
  ASSERT_TRUE(c.mnemo.fusion.beta.has_value());
  ApplySet(c, "mnemo.fusion.beta=null");
  EXPECT_FALSE(c.mnemo.fusion.beta.has_value());
}

TEST(TrainConfig, LoopFieldsAreValidated) {
  TrainConfig c;
  c.env_id = "Pendulum-v1";
  c.td3.learning_starts = 100;
  c.total_steps = 1000;
  EXPECT_NO_THROW(c.Validate());
  c.total_steps = 0;
  EXPECT_EQ(ConfigErrorOf([&] { c.Validate(); }), "train.total_steps: must be >= 1 (got 0)");
  c.total_steps = 1000;
  c.eval_episodes = 0;
  EXPECT_EQ(ConfigErrorOf([&] { c.Validate(); }), "train.eval_episodes: must be >= 1 (got 0)");
  c.eval_episodes = 10;
  c.checkpoint_keep = 0;
  EXPECT_EQ(ConfigErrorOf([&] { c.Validate(); }), "train.checkpoint_keep: must be >= 1 (got 0)");
  c.checkpoint_keep = 2;
  c.td3.learning_starts = 1000;  // the run would never update
  EXPECT_TRUE(Contains(ConfigErrorOf([&] { c.Validate(); }), "td3.learning_starts: must be below"));
  c.td3.learning_starts = 100;
  c.td3.buffer_size = 50;  // smaller than a batch
  EXPECT_TRUE(Contains(ConfigErrorOf([&] { c.Validate(); }), "td3.batch_size: must not exceed"));
}

TEST(TrainConfig, MinAtarConvOnAnEnvWithoutAGridIsRefusedWithTheConfig) {
  TrainConfig c;
  c.algo = Algo::kPpo;
  c.ppo = PPOOptions::CleanRLDiscrete();
  c.total_steps = 100'000;
  c.ppo.network = PpoNetwork::kMinAtarConv;
  c.env_id = "MinAtar/Breakout-v1";  // 10×10×4
  EXPECT_NO_THROW(c.Validate());
  c.env_id = "CartPole-v1";  // 4 values: no 10×10 grid
  const std::string error = ConfigErrorOf([&] { c.Validate(); });
  EXPECT_EQ(error.rfind("ppo.network: minatar_conv needs a 10x10xC grid observation", 0), 0u)
      << error;
  EXPECT_TRUE(Contains(error, "dimension 4")) << error;
}

TEST(TrainConfig, RmappoChunkLengthIsCheckedWithTheConfig) {
  TrainConfig c;
  c.algo = Algo::kMappo;
  c.env_id = "mpe/simple_spread";  // 128 copies × 25 steps × 3 agents = 9,600 steps
  c.total_steps = 1'000'000;
  c.mappo.recurrent = true;
  EXPECT_NO_THROW(c.Validate());  // chunks of 10: 960
  c.mappo.data_chunk_length = 7;
  const std::string error = ConfigErrorOf([&] { c.Validate(); });
  EXPECT_EQ(error.rfind("mappo.data_chunk_length:", 0), 0u) << error;
  EXPECT_TRUE(Contains(error, "7")) << error;
  c.mappo.data_chunk_length = 10;
  c.mappo.num_mini_batch = 961;  // more mini-batches than chunks
  EXPECT_EQ(ConfigErrorOf([&] { c.Validate(); }).rfind("mappo.num_mini_batch: must be at most", 0),
            0u);
}

TEST(TrainConfig, DiscreteAndUnknownEnvsAreRefused) {
  TrainConfig c;
  c.total_steps = 100'000;
  c.env_id = "CartPole-v1";
  const std::string discrete = ConfigErrorOf([&] { c.Validate(); });
  EXPECT_EQ(discrete.rfind("train.env_id: td3 needs a continuous (Box) action space", 0), 0u)
      << discrete;
  EXPECT_TRUE(Contains(discrete, "Discrete(2)")) << discrete;
  EXPECT_TRUE(Contains(discrete, "(got CartPole-v1)")) << discrete;
  c.algo = Algo::kDdpg;
  EXPECT_TRUE(Contains(ConfigErrorOf([&] { c.Validate(); }), "ddpg needs a continuous"));
  c.env_id = "Pendulum-v2";
  const std::string unknown = ConfigErrorOf([&] { c.Validate(); });
  EXPECT_EQ(unknown.rfind("train.env_id: unknown env id (got Pendulum-v2)", 0), 0u) << unknown;
  EXPECT_TRUE(Contains(unknown, "Pendulum-v1")) << unknown;
  c.env_id = "";
  EXPECT_TRUE(Contains(ConfigErrorOf([&] { c.Validate(); }), "train.env_id: required"));
}

TEST(TrainConfig, ShippedPresetsParseNameRegisteredIdsAndValidate) {
  std::set<std::string> ids;
  for (const envs::EnvSpec& spec : envs::RegisteredEnvs()) ids.insert(spec.id);
  for (Algo algo : {Algo::kTd3, Algo::kDdpg}) {
    const fs::path file = PresetFile(algo);
    SCOPED_TRACE(file.string());
    const std::vector<PresetEntry> entries = LoadPresetFile(algo, file);
    EXPECT_GE(entries.size(), 13u);
    for (const PresetEntry& e : entries) {
      SCOPED_TRACE(e.name);
      EXPECT_FALSE(e.provenance.empty());
      std::string env = e.name;
      for (const ConfigAssignment& a : e.assignments)
        if (a.key == "train.env_id") env = a.value.as<std::string>();
      EXPECT_EQ(ids.count(env), 1u) << "not a registered id: " << env;
      TrainConfigRequest r;
      r.algo = algo;
      r.env_id = env;
      r.preset = e.name;
      r.presets_dir = file.parent_path();
      TrainConfig c;
      EXPECT_NO_THROW(c = ResolveTrainConfig(r));
      EXPECT_TRUE(Contains(c.preset_source, e.provenance));
    }
  }
}

TEST(TrainConfig, PendulumTd3PresetIsTheSettingThatLearnsInTwentyThousandSteps) {
  // `mnemo train --algo td3 --env Pendulum-v1 --steps 20000` with no other flag: the settings of
  // tests/agents/td3_slow_test.cc, which learn Pendulum in 20k steps.
  TrainConfigRequest r;
  r.algo = Algo::kTd3;
  r.env_id = "Pendulum-v1";
  r.total_steps = 20'000;
  const TrainConfig c = ResolveTrainConfig(r);
  const TD3Options tested = TD3Options::RLtoolsPendulum();
  EXPECT_EQ(ToYaml(c), [&] {
    TrainConfig expected = c;
    expected.td3 = tested;
    return ToYaml(expected);
  }());
  EXPECT_LT(c.td3.learning_starts, c.total_steps / 10);
  EXPECT_EQ(c.total_steps, 20'000);
}

TEST(TrainConfig, NamedPresetIsRefusedForAnotherEnv) {
  TrainConfigRequest r;
  r.algo = Algo::kTd3;
  r.env_id = "Hopper-v4";
  r.preset = "rltools-pendulum";
  EXPECT_EQ(ConfigErrorOf([&] { ResolveTrainConfig(r); }),
            "--preset: rltools-pendulum is for Pendulum-v1 (got --env Hopper-v4)");
  r.env_id.reset();  // the preset names its env
  const TrainConfig c = ResolveTrainConfig(r);
  EXPECT_EQ(c.env_id, "Pendulum-v1");
  EXPECT_EQ(c.eval_every, 0);
  EXPECT_EQ(c.eval_episodes, 10);
  r.preset = "no-such-preset";
  EXPECT_TRUE(Contains(ConfigErrorOf([&] { ResolveTrainConfig(r); }), "rltools-pendulum"));
}

TEST(TrainConfig, PresetFileErrorsNameFileAndEntry) {
  ScratchDir dir("config_preset_errors");
  const fs::path no_provenance = dir.Write("td3.yaml", "Pendulum-v1:\n  td3:\n    gamma: 0.9\n");
  EXPECT_EQ(
      ConfigErrorOf([&] { LoadPresetFile(Algo::kTd3, no_provenance); }),
      no_provenance.string() +
          ":1 (Pendulum-v1): provenance: missing (every entry says where its values come from)");
  const fs::path other =
      dir.Write("x.yaml", "Pendulum-v1:\n  provenance: p\n  ddpg:\n    gamma: 0.9\n");
  EXPECT_EQ(
      ConfigErrorOf([&] { LoadPresetFile(Algo::kTd3, other); }),
      other.string() + ":4 (Pendulum-v1): ddpg.gamma: a td3 preset cannot set the ddpg section");
}

TEST(TrainConfig, PresetsDirFollowsTheEnvironmentVariable) {
  ::setenv("MNEMO_PRESETS_DIR", "/some/where", 1);
  EXPECT_EQ(PresetsDir(), fs::path("/some/where"));
  EXPECT_EQ(PresetsDirSource(), "$MNEMO_PRESETS_DIR");
  ::unsetenv("MNEMO_PRESETS_DIR");
  EXPECT_TRUE(fs::exists(PresetFile(Algo::kTd3))) << PresetsDir();
}

TEST(TrainConfig, ClosestNamesSuggestsNearOnly) {
  const std::vector<std::string> known = {"Pendulum-v1", "Hopper-v4", "Hopper-v5"};
  EXPECT_EQ(ClosestNames("pendulum-v1", known), std::vector<std::string>{"Pendulum-v1"});
  EXPECT_EQ(ClosestNames("Hopper-v3", known, 2),
            (std::vector<std::string>{"Hopper-v4", "Hopper-v5"}));
  EXPECT_TRUE(ClosestNames("Humanoid-v4", known).empty());
}

}  // namespace
}  // namespace mnemo::agents
