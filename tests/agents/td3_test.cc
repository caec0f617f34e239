// TD3 (agents/td3/td3.h): the clipped double-Q target with target-policy smoothing against the
// formula in double, termination vs truncation, the delayed cadence, the critic and actor steps
// doing what they are for, the actor gradient against central differences, the Mnemo-G seam,
// determinism, exact resume, option validation and no allocation in an update.
#include "agents/td3/td3.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "agents/buffers/replay_buffer.h"
#include "core/errors.h"
#include "tests/agents/actor_critic_reference.h"
#include "tests/agents/allocation_counting.h"

namespace mnemo::agents {
namespace {

using Eigen::MatrixXf;
using Eigen::VectorXd;
using mnemo::testing::BitsEqual;
using mnemo::testing::ForwardDouble;
using mnemo::testing::InvalidArgumentOf;
using mnemo::testing::QDouble;
using mnemo::testing::RandomBatch;

constexpr int kObs = 3;
// Two action dimensions with different ranges, so that the per-dimension scale matters.
const VectorXd kLow = (VectorXd(2) << -2.0, -1.0).finished();
const VectorXd kHigh = (VectorXd(2) << 2.0, 3.0).finished();

TD3Options Small(std::vector<int> hidden = {8, 8}, int batch = 16) {
  TD3Options o = TD3Options::CleanRLDefaults();
  o.actor_hidden = hidden;
  o.critic_hidden = hidden;
  o.batch_size = batch;
  return o;
}

std::vector<Eigen::VectorXf> AllParams(TD3& a) {
  return {a.actor().params(), a.actor_target().params(), a.qf1().params(),
          a.qf2().params(),   a.qf1_target().params(),   a.qf2_target().params()};
}

// ∂Q/∂a at (s, a) by central differences in double.
VectorXd ActionGradientByDifferences(const nn::Mlp& critic, const VectorXd& s, const VectorXd& a) {
  VectorXd g(a.size());
  const double h = 1e-6;
  for (Eigen::Index j = 0; j < a.size(); ++j) {
    VectorXd ap = a, am = a;
    ap[j] += h;
    am[j] -= h;
    g[j] = (QDouble(critic, s, ap) - QDouble(critic, s, am)) / (2 * h);
  }
  return g;
}

TEST(TD3, TargetIsTheClippedDoubleQFormulaWithSmoothing) {
  TD3Options o = Small();
  o.policy_noise = 0.6;  // large, so that the ±noise_clip clip bites often
  o.noise_clip = 0.5;
  o.gamma = 0.97;
  Rng init(1), data(2);
  TD3 agent(kObs, kLow, kHigh, o, init);
  const ReplayBatch batch = RandomBatch(kObs, kLow, kHigh, 16, data, 0.3);
  Rng rng(3);
  Rng replay = rng;
  // ε_ji = clip(0.6 z, ±0.5) · (high_j − low_j)/2, z drawn sample by sample; then a', y.
  Eigen::MatrixXd noise(2, 16), next_action(2, 16);
  VectorXd y(16);
  int clipped = 0;
  for (int i = 0; i < 16; ++i)
    for (int j = 0; j < 2; ++j) {
      const double raw = 0.6 * replay.Normal();
      if (std::abs(raw) > 0.5) ++clipped;
      noise(j, i) = std::clamp(raw, -0.5, 0.5) * (kHigh[j] - kLow[j]) / 2.0;
    }
  for (int i = 0; i < 16; ++i) {
    const VectorXd s_next = batch.next_obs.col(i).cast<double>();
    const VectorXd mu = ForwardDouble(agent.actor_target(), s_next);
    for (int j = 0; j < 2; ++j)
      next_action(j, i) = std::clamp(mu[j] + noise(j, i), kLow[j], kHigh[j]);
    const double q1 = QDouble(agent.qf1_target(), s_next, next_action.col(i));
    const double q2 = QDouble(agent.qf2_target(), s_next, next_action.col(i));
    y[i] = batch.reward(0, i) + 0.97 * (1.0 - batch.terminated(0, i)) * std::min(q1, q2);
  }
  ASSERT_GT(clipped, 0);
  agent.Update(batch, rng);
  EXPECT_TRUE(rng == replay) << "the update draws exactly B · action_dim normals";
  for (int i = 0; i < 16; ++i) {
    for (int j = 0; j < 2; ++j) {
      EXPECT_NEAR(agent.last_smoothing_noise()(j, i), noise(j, i), 1e-6) << i << "," << j;
      EXPECT_NEAR(agent.last_target_actions()(j, i), next_action(j, i), 1e-5) << i << "," << j;
    }
    EXPECT_NEAR(agent.last_targets()(0, i), y[i], 1e-5 * std::max(1.0, std::abs(y[i]))) << i;
  }
}

TEST(TD3, TerminatedTransitionsDoNotBootstrapTruncatedOnesDo) {
  Rng init(4);
  TD3 agent(kObs, kLow, kHigh, Small(), init);
  ReplayBuffer rb(kObs, 2, 10);
  const VectorXd s = VectorXd::Constant(kObs, 0.3), a = VectorXd::Constant(2, 0.5);
  envs::StepResult end;
  end.observation = VectorXd::Constant(kObs, -0.4);
  end.reward = 1.5;
  end.truncated = true;  // time limit: bootstrap
  rb.Add(s, a, end);
  end.truncated = false;
  end.terminated = true;  // the task ended: no bootstrap
  rb.Add(s, a, end);
  ReplayBatch batch(kObs, 2, 16);
  Rng rng(5);
  rb.Sample(rng, batch);
  ASSERT_GT(batch.terminated.sum(), 0.0f);
  ASSERT_LT(batch.terminated.sum(), 16.0f);
  agent.Update(batch, rng);
  const Eigen::MatrixXf noise = agent.last_smoothing_noise();
  for (int i = 0; i < 16; ++i) {
    if (batch.terminated(0, i) == 1.0f) {
      EXPECT_EQ(agent.last_targets()(0, i), 1.5f) << "y = r exactly at a terminal state";
    } else {
      // y = r + γ min(Q1', Q2') at the smoothed target action (targets unchanged: n = 1).
      const VectorXd sn = end.observation;
      VectorXd an = ForwardDouble(agent.actor_target(), sn) + noise.col(i).cast<double>();
      for (int j = 0; j < 2; ++j) an[j] = std::clamp(an[j], kLow[j], kHigh[j]);
      const double y = 1.5 + 0.99 * std::min(QDouble(agent.qf1_target(), sn, an),
                                             QDouble(agent.qf2_target(), sn, an));
      EXPECT_NEAR(agent.last_targets()(0, i), y, 1e-5 * std::max(1.0, std::abs(y))) << i;
      EXPECT_NE(agent.last_targets()(0, i), 1.5f);
    }
  }
}

TEST(TD3, ActorAndTargetsChangeOnlyEveryPolicyFrequencyUpdate) {
  for (int d : {1, 2, 3}) {
    TD3Options o = Small();
    o.policy_frequency = d;
    Rng init(6), data(7), rng(8);
    TD3 agent(kObs, kLow, kHigh, o, init);
    for (int n = 1; n <= 7; ++n) {
      const std::vector<Eigen::VectorXf> before = AllParams(agent);
      const TD3UpdateStats stats = agent.Update(RandomBatch(kObs, kLow, kHigh, 16, data), rng);
      const std::vector<Eigen::VectorXf> after = AllParams(agent);
      const bool delayed_step = n % d == 0;
      EXPECT_EQ(stats.update, n);
      EXPECT_EQ(stats.actor_updated, delayed_step) << "d " << d << " n " << n;
      EXPECT_EQ(agent.num_actor_updates(), n / d);
      const char* names[6] = {"actor", "actor_target", "qf1", "qf2", "qf1_target", "qf2_target"};
      for (int k = 0; k < 6; ++k) {
        const bool every_update = k == 2 || k == 3;  // the critics
        EXPECT_EQ(!BitsEqual(before[k], after[k]), every_update || delayed_step)
            << names[k] << " d " << d << " n " << n;
      }
    }
  }
}

TEST(TD3, CriticLossDecreasesOnAFixedBatch) {
  TD3Options o = Small({32, 32}, 32);
  o.tau = 0.0;                     // frozen targets
  o.policy_noise = 0.0;            // no smoothing: y is fixed
  o.policy_frequency = 1'000'000;  // actor frozen
  o.critic_optimizer.learning_rate = 1e-3;
  Rng init(9), data(10), rng(11);
  TD3 agent(kObs, kLow, kHigh, o, init);
  const ReplayBatch batch = RandomBatch(kObs, kLow, kHigh, 32, data);
  const TD3UpdateStats first = agent.Update(batch, rng);
  const MatrixXf y = agent.last_targets();
  TD3UpdateStats last;
  for (int k = 0; k < 400; ++k) last = agent.Update(batch, rng);
  EXPECT_EQ(agent.last_targets(), y) << "the premise: a fixed regression target";
  EXPECT_LT(last.qf1_loss, 0.25 * first.qf1_loss);
  EXPECT_LT(last.qf2_loss, 0.25 * first.qf2_loss);
}

double MeanQ1OfActor(TD3& agent, const MatrixXf& states) {
  double sum = 0.0;
  for (Eigen::Index i = 0; i < states.cols(); ++i) {
    const VectorXd s = states.col(i).cast<double>();
    sum += QDouble(agent.qf1(), s, ForwardDouble(agent.actor(), s));
  }
  return sum / static_cast<double>(states.cols());
}

TEST(TD3, ActorStepIncreasesQ1OfThePolicy) {
  TD3Options o = Small({16, 16}, 32);
  o.actor_optimizer.learning_rate = 1e-4;
  for (std::uint64_t seed : {12u, 13u, 14u}) {
    Rng init(seed), data(seed + 100);
    TD3 agent(kObs, kLow, kHigh, o, init);
    const ReplayBatch batch = RandomBatch(kObs, kLow, kHigh, 32, data);
    const double before = MeanQ1OfActor(agent, batch.obs);
    const double loss = agent.UpdateActor(batch.obs);
    EXPECT_NEAR(loss, -before, 1e-5 * std::max(1.0, std::abs(before)));
    EXPECT_GT(MeanQ1OfActor(agent, batch.obs), before) << "seed " << seed;
  }
}

TEST(TD3, ActorGradientThroughTheCriticMatchesCentralDifferences) {
  for (nn::Activation act : {nn::Activation::kTanh, nn::Activation::kRelu}) {
    TD3Options o = Small({4, 3}, 5);
    o.activation = act;
    Rng init(15), data(16);
    TD3 agent(kObs, kLow, kHigh, o, init);
    const ReplayBatch batch = RandomBatch(kObs, kLow, kHigh, 5, data);
    agent.ComputeActorGradient(batch.obs);
    const VectorXd analytic = agent.actor().grads().cast<double>();
    const VectorXd theta = agent.actor().params().cast<double>();
    auto loss = [&](const VectorXd& th) {  // L(θ) = −(1/B) Σ Q1(s_i, μ_θ(s_i))
      double sum = 0.0;
      for (Eigen::Index i = 0; i < batch.obs.cols(); ++i) {
        const VectorXd s = batch.obs.col(i).cast<double>();
        sum += QDouble(agent.qf1(), s, ForwardDouble(agent.actor(), th, s));
      }
      return -sum / static_cast<double>(batch.obs.cols());
    };
    const double h = 1e-6;
    for (Eigen::Index k = 0; k < theta.size(); ++k) {
      VectorXd tp = theta, tm = theta;
      tp[k] += h;
      tm[k] -= h;
      const double numeric = (loss(tp) - loss(tm)) / (2 * h);
      EXPECT_NEAR(analytic[k], numeric, 1e-5 + 1e-3 * std::abs(numeric))
          << nn::ActivationName(act) << " θ[" << k << "]";
    }
  }
}

// Records what the seam receives.
class RecordingTransform : public ActionGradientTransform {
 public:
  void Apply(const Eigen::Ref<const MatrixXf>& states,
             const Eigen::Ref<const MatrixXf>& actions,
             Eigen::Ref<MatrixXf> grads,
             CriticProbe& /*critic*/,
             std::int64_t actor_update_index) override {
    this->states = states;
    this->actions = actions;
    this->grads = grads;
    indices.push_back(actor_update_index);
  }
  MatrixXf states, actions, grads;
  std::vector<std::int64_t> indices;
};

TEST(TD3, TransformReceivesStatesPolicyActionsAndActionGradients) {
  TD3Options o = Small({8, 8}, 12);
  o.policy_frequency = 1;
  Rng init(17), data(18), rng(19);
  TD3 agent(kObs, kLow, kHigh, o, init);
  RecordingTransform recorder;
  for (int n = 0; n < 2; ++n) {
    const ReplayBatch batch = RandomBatch(kObs, kLow, kHigh, 12, data);
    const VectorXd actor_before = agent.actor().params().cast<double>();
    agent.Update(batch, rng, &recorder);
    ASSERT_EQ(recorder.indices.size(), static_cast<std::size_t>(n + 1));
    EXPECT_EQ(recorder.indices.back(), n);
    EXPECT_EQ(recorder.states, batch.obs);
    // Called after the critic step and before the actor step: a = μ_θ(s) with the actor's
    // parameters before this update, g = ∂Q1/∂a of the critic as it is after the update.
    for (Eigen::Index i = 0; i < 12; ++i) {
      const VectorXd s = batch.obs.col(i).cast<double>();
      const VectorXd mu = ForwardDouble(agent.actor(), actor_before, s);
      const VectorXd a = recorder.actions.col(i).cast<double>();
      const VectorXd g = ActionGradientByDifferences(agent.qf1(), s, a);
      for (int j = 0; j < 2; ++j) {
        EXPECT_NEAR(a[j], mu[j], 1e-5) << i;
        EXPECT_NEAR(recorder.grads(j, i), g[j], 1e-4 + 1e-3 * std::abs(g[j])) << i;
      }
    }
  }
}

class IdentityTransform : public ActionGradientTransform {
 public:
  void Apply(const Eigen::Ref<const MatrixXf>&,
             const Eigen::Ref<const MatrixXf>&,
             Eigen::Ref<MatrixXf>,
             CriticProbe&,
             std::int64_t) override {}
};

// Asks the critic again at the same actions and writes its answer back: still the identity.
class ReevaluatingTransform : public ActionGradientTransform {
 public:
  void Apply(const Eigen::Ref<const MatrixXf>&,
             const Eigen::Ref<const MatrixXf>& actions,
             Eigen::Ref<MatrixXf> grads,
             CriticProbe& critic,
             std::int64_t) override {
    q_.resize(1, actions.cols());
    g_.resize(actions.rows(), actions.cols());
    critic.Evaluate(actions, q_, g_);
    grads = g_;
  }

 private:
  MatrixXf q_, g_;
};

TEST(TD3, IdentityTransformsGiveBitIdenticalResultsToNone) {
  IdentityTransform identity;
  ReevaluatingTransform reevaluate;
  ActionGradientTransform* transforms[3] = {nullptr, &identity, &reevaluate};
  std::vector<std::vector<Eigen::VectorXf>> results;
  for (ActionGradientTransform* t : transforms) {
    Rng init(20), data(21), rng(22);
    TD3 agent(kObs, kLow, kHigh, Small(), init);
    for (int n = 0; n < 6; ++n) agent.Update(RandomBatch(kObs, kLow, kHigh, 16, data), rng, t);
    results.push_back(AllParams(agent));
  }
  for (int k = 0; k < 6; ++k) {
    EXPECT_TRUE(BitsEqual(results[0][k], results[1][k])) << k;
    EXPECT_TRUE(BitsEqual(results[0][k], results[2][k])) << k;
  }
}

// Replaces g by ∂Q1/∂a at the perturbed action a + δ (the shape of eq. 11–12's use).
class PerturbingTransform : public ActionGradientTransform {
 public:
  void Apply(const Eigen::Ref<const MatrixXf>&,
             const Eigen::Ref<const MatrixXf>& actions,
             Eigen::Ref<MatrixXf> grads,
             CriticProbe& critic,
             std::int64_t) override {
    perturbed = actions.array() + 0.1f;
    q.resize(1, actions.cols());
    g.resize(actions.rows(), actions.cols());
    critic.Evaluate(perturbed, q, g);
    grads = g;
  }
  MatrixXf perturbed, q, g;
};

TEST(TD3, ProbeEvaluatesTheCriticAtAPerturbedAction) {
  TD3Options o = Small({8, 8}, 10);
  Rng init(23), data(24);
  TD3 agent(kObs, kLow, kHigh, o, init);
  const ReplayBatch batch = RandomBatch(kObs, kLow, kHigh, 10, data);
  PerturbingTransform perturb;
  agent.ComputeActorGradient(batch.obs, &perturb);
  const VectorXd with_perturbation = agent.actor().grads().cast<double>();
  for (Eigen::Index i = 0; i < 10; ++i) {
    const VectorXd s = batch.obs.col(i).cast<double>();
    const VectorXd a = perturb.perturbed.col(i).cast<double>();
    EXPECT_NEAR(perturb.q(0, i), QDouble(agent.qf1(), s, a), 1e-5);
    const VectorXd g = ActionGradientByDifferences(agent.qf1(), s, a);
    for (int j = 0; j < 2; ++j) EXPECT_NEAR(perturb.g(j, i), g[j], 1e-4 + 1e-3 * std::abs(g[j]));
  }
  agent.ComputeActorGradient(batch.obs);
  EXPECT_FALSE(BitsEqual(agent.actor().grads(), with_perturbation.cast<float>()))
      << "the replaced gradients reach the actor";
}

class ZeroingTransform : public ActionGradientTransform {
 public:
  void Apply(const Eigen::Ref<const MatrixXf>&,
             const Eigen::Ref<const MatrixXf>&,
             Eigen::Ref<MatrixXf> grads,
             CriticProbe&,
             std::int64_t) override {
    grads.setZero();
  }
};

TEST(TD3, ZeroedActionGradientsLeaveTheActorUnchanged) {
  TD3Options o = Small();
  o.policy_frequency = 1;
  Rng init(25), data(26), rng(27);
  TD3 agent(kObs, kLow, kHigh, o, init);
  const Eigen::VectorXf actor_before = agent.actor().params();
  const Eigen::VectorXf qf1_before = agent.qf1().params();
  ZeroingTransform zero;
  const TD3UpdateStats stats = agent.Update(RandomBatch(kObs, kLow, kHigh, 16, data), rng, &zero);
  ASSERT_TRUE(stats.actor_updated);
  EXPECT_TRUE(BitsEqual(agent.actor().params(), actor_before));
  EXPECT_FALSE(BitsEqual(agent.qf1().params(), qf1_before));
}

TEST(TD3, SameSeedsGiveTheSameBits) {
  std::vector<std::vector<Eigen::VectorXf>> results;
  std::vector<double> losses;
  for (int rep = 0; rep < 2; ++rep) {
    Rng init(28), data(29), rng(30);
    TD3 agent(kObs, kLow, kHigh, Small(), init);
    double loss = 0.0;
    for (int n = 0; n < 10; ++n) {
      const TD3UpdateStats s = agent.Update(RandomBatch(kObs, kLow, kHigh, 16, data), rng);
      loss += s.qf1_loss + s.qf2_loss + s.actor_loss;
    }
    results.push_back(AllParams(agent));
    losses.push_back(loss);
  }
  for (int k = 0; k < 6; ++k) EXPECT_TRUE(BitsEqual(results[0][k], results[1][k])) << k;
  EXPECT_EQ(losses[0], losses[1]);
  // A different init seed gives different networks (the check above can fail).
  Rng other_init(31);
  TD3 other(kObs, kLow, kHigh, Small(), other_init);
  EXPECT_FALSE(BitsEqual(other.actor().params(), results[0][0]));
}

void RunUpdates(TD3& agent, Rng& data, Rng& rng, int updates) {
  VectorXd action(2);
  for (int n = 0; n < updates; ++n) {
    const ReplayBatch batch = RandomBatch(kObs, kLow, kHigh, 16, data);
    agent.Update(batch, rng);
    agent.Explore(batch.obs.col(0).cast<double>(), rng, action);
  }
}

TEST(TD3, SaveLoadContinueMatchesAnUninterruptedRun) {
  Rng init(32), data(33), rng(34);
  TD3 agent(kObs, kLow, kHigh, Small(), init);
  RunUpdates(agent, data, rng, 5);
  std::stringstream checkpoint;
  agent.Save(checkpoint);
  const std::string data_state = data.Save(), rng_state = rng.Save();
  RunUpdates(agent, data, rng, 7);

  Rng other_init(99);
  TD3 resumed(kObs, kLow, kHigh, Small(), other_init);
  resumed.Load(checkpoint);
  EXPECT_EQ(resumed.num_updates(), 5);
  Rng data2, rng2;
  data2.Restore(data_state);
  rng2.Restore(rng_state);
  RunUpdates(resumed, data2, rng2, 7);

  const auto a = AllParams(agent), b = AllParams(resumed);
  for (int k = 0; k < 6; ++k) EXPECT_TRUE(BitsEqual(a[k], b[k])) << k;
  EXPECT_EQ(agent.num_updates(), resumed.num_updates());
  EXPECT_EQ(agent.num_actor_updates(), resumed.num_actor_updates());
  EXPECT_TRUE(
      BitsEqual(agent.actor_optimizer().exp_avg_sq(), resumed.actor_optimizer().exp_avg_sq()));
  EXPECT_TRUE(BitsEqual(agent.qf2_optimizer().exp_avg(), resumed.qf2_optimizer().exp_avg()));
  std::stringstream sa, sb;
  agent.Save(sa);
  resumed.Save(sb);
  EXPECT_EQ(sa.str(), sb.str());
}

TEST(TD3, LoadRefusesAnotherArchitectureAndChangesNothing) {
  Rng init(35);
  TD3 agent(kObs, kLow, kHigh, Small({8, 8}), init);
  std::stringstream saved;
  agent.Save(saved);
  Rng other_init(36);
  TD3 other(kObs, kLow, kHigh, Small({8, 4}), other_init);
  const Eigen::VectorXf before = other.qf2_target().params();
  const std::string error = InvalidArgumentOf([&] { other.Load(saved); });
  EXPECT_NE(error.find("hidden[1]"), std::string::npos) << error;
  EXPECT_TRUE(BitsEqual(other.qf2_target().params(), before));
  EXPECT_EQ(other.num_updates(), 0);
  std::istringstream junk("MNEMO-RB\x01\0\0\0");
  EXPECT_NE(InvalidArgumentOf([&] { other.Load(junk); }).find("td3.magic"), std::string::npos);
}

TEST(TD3, PresetsAreValid) {
  for (const TD3Options& o :
       {TD3Options::CleanRLDefaults(), TD3Options::PaperDefaults(), TD3Options::RLtoolsPendulum()})
    EXPECT_NO_THROW(o.Validate());
  EXPECT_EQ(TD3Options::PaperDefaults().actor_hidden, (std::vector<int>{400, 300}));
  EXPECT_EQ(TD3Options::PaperDefaults().activation, nn::Activation::kLeakyRelu);
  EXPECT_EQ(TD3Options::CleanRLDefaults().critic_optimizer.learning_rate, 3e-4);
}

TEST(TD3, BadOptionsAreRefusedNamingTheField) {
  struct Case {
    const char* field;
    void (*edit)(TD3Options&);
  };
  const Case cases[] = {
      {"td3.gamma", [](TD3Options& o) { o.gamma = 1.5; }},
      {"td3.tau", [](TD3Options& o) { o.tau = -0.1; }},
      {"td3.policy_noise", [](TD3Options& o) { o.policy_noise = std::nan(""); }},
      {"td3.noise_clip", [](TD3Options& o) { o.noise_clip = -1.0; }},
      {"td3.policy_frequency", [](TD3Options& o) { o.policy_frequency = 0; }},
      {"td3.exploration_noise", [](TD3Options& o) { o.exploration_noise = -0.1; }},
      {"td3.actor_hidden", [](TD3Options& o) { o.actor_hidden.clear(); }},
      {"td3.critic_hidden[1]",
       [](TD3Options& o) {
         o.critic_hidden = {64, 0};
       }},
      {"td3.actor_optimizer", [](TD3Options& o) { o.actor_optimizer.learning_rate = 0.0; }},
      {"td3.critic_optimizer", [](TD3Options& o) { o.critic_optimizer.beta2 = 1.0; }},
      {"td3.batch_size", [](TD3Options& o) { o.batch_size = 0; }},
      {"td3.buffer_size", [](TD3Options& o) { o.buffer_size = 0; }},
      {"td3.learning_starts", [](TD3Options& o) { o.learning_starts = -1; }},
      {"td3.threads", [](TD3Options& o) { o.threads = 0; }},
      {"td3.threads", [](TD3Options& o) { o.threads = 3; }},
  };
  for (const Case& c : cases) {
    TD3Options o = Small();
    c.edit(o);
    const std::string error = InvalidArgumentOf([&] { o.Validate(); });
    EXPECT_NE(error.find(c.field), std::string::npos) << c.field << ": " << error;
    Rng init(1);
    EXPECT_THROW(TD3(kObs, kLow, kHigh, o, init), InvalidArgument) << c.field;
  }
  Rng init(1);
  const VectorXd bad_high = (VectorXd(2) << 2.0, -1.0).finished();
  EXPECT_NE(InvalidArgumentOf([&] {
              TD3(kObs, kLow, bad_high, Small(), init);
            }).find("td3.action_bounds.low[1]"),
            std::string::npos);
  EXPECT_NE(InvalidArgumentOf([&] { TD3(0, kLow, kHigh, Small(), init); }).find("td3.obs_dim"),
            std::string::npos);
  TD3 agent(kObs, kLow, kHigh, Small(), init);
  ReplayBatch wrong(kObs + 1, 2, 16);
  Rng rng(1);
  EXPECT_NE(InvalidArgumentOf([&] { agent.Update(wrong, rng); }).find("td3.batch.obs"),
            std::string::npos);
}

TEST(TD3, ActingIsDeterministicOrNoisyWithinTheBounds) {
  TD3Options o = Small();
  o.exploration_noise = 0.1;
  Rng init(37);
  TD3 agent(kObs, kLow, kHigh, o, init);
  const VectorXd s = (VectorXd(3) << 0.2, -0.5, 1.0).finished();
  VectorXd a(2), a2(2), e(2);
  agent.Act(s, a);
  agent.Act(s, a2);
  EXPECT_EQ(a, a2);
  EXPECT_TRUE((a.array() >= kLow.array()).all() && (a.array() <= kHigh.array()).all());
  // ε_j ~ N(0, (0.1 · scale_j)²), scale = (2, 2): std 0.2 in both dimensions.
  Rng rng(38);
  const int n = 20000;
  Eigen::Array2d sum = Eigen::Array2d::Zero(), sum_sq = Eigen::Array2d::Zero();
  for (int k = 0; k < n; ++k) {
    agent.Explore(s, rng, e);
    ASSERT_TRUE((e.array() >= kLow.array()).all() && (e.array() <= kHigh.array()).all());
    sum += (e - a).array();
    sum_sq += (e - a).array().square();
  }
  for (int j = 0; j < 2; ++j) {
    const double mean = sum[j] / n, sd = std::sqrt(sum_sq[j] / n - mean * mean);
    ASSERT_LT(std::abs(a[j] - (kLow[j] + kHigh[j]) / 2), 1.0) << "the test assumes no clipping";
    EXPECT_NEAR(mean, 0.0, 5 * 0.2 / std::sqrt(n)) << j;
    EXPECT_NEAR(sd, 0.2, 0.01) << j;
  }
  for (int k = 0; k < 100; ++k) {
    agent.RandomAction(rng, e);
    EXPECT_TRUE((e.array() >= kLow.array()).all() && (e.array() <= kHigh.array()).all());
  }
}

// A transform that uses the probe with buffers sized beforehand (as Mnemo-G's will be).
class PreallocatedProbeTransform : public ActionGradientTransform {
 public:
  PreallocatedProbeTransform(int act, Eigen::Index b) : q_(1, b), g_(act, b), perturbed_(act, b) {}
  void Apply(const Eigen::Ref<const MatrixXf>&,
             const Eigen::Ref<const MatrixXf>& actions,
             Eigen::Ref<MatrixXf> grads,
             CriticProbe& critic,
             std::int64_t) override {
    perturbed_ = actions.array() + 0.01f;
    critic.Evaluate(perturbed_, q_, g_);
    grads = 0.5f * (grads + g_);
  }

 private:
  MatrixXf q_, g_, perturbed_;
};

TEST(TD3, UpdateStepDoesNotAllocate) {
  if (!mnemo::testing::kAllocationCountingAvailable) GTEST_SKIP() << "malloc cannot be counted";
  struct Shape {
    int obs, act, hidden, threads;
  };
  // threads = 2 counts the worker thread's allocations too (the counter is process-wide).
  for (const Shape& shape : {Shape{3, 1, 64, 1}, Shape{11, 3, 256, 1}, Shape{11, 3, 256, 2}}) {
    TD3Options o = TD3Options::CleanRLDefaults();
    o.actor_hidden = o.critic_hidden = {shape.hidden, shape.hidden};
    o.threads = shape.threads;
    const VectorXd low = VectorXd::Constant(shape.act, -1.0), high = -low;
    Rng init(39), rng(40);
    TD3 agent(shape.obs, low, high, o, init);
    ReplayBuffer rb(shape.obs, shape.act, 1000);
    ReplayBatch batch(shape.obs, shape.act, o.batch_size);
    Rng data(41);
    for (int k = 0; k < 300; ++k)
      rb.Add(VectorXd::Random(shape.obs), VectorXd::Random(shape.act), data.Normal(),
             VectorXd::Random(shape.obs), k % 10 == 0);
    PreallocatedProbeTransform transform(shape.act, o.batch_size);
    VectorXd s = VectorXd::Zero(shape.obs), a(shape.act);
    // From the very first update: the constructor sized every workspace.
    const long allocations = mnemo::testing::CountAllocations([&] {
      for (int n = 0; n < 4; ++n) {
        rb.Sample(rng, batch);
        agent.Update(batch, rng, n >= 2 ? &transform : nullptr);
        agent.Explore(s, rng, a);
        agent.Act(s, a);
        agent.RandomAction(rng, a);
      }
    });
    EXPECT_EQ(allocations, 0) << "hidden " << shape.hidden << ", threads " << shape.threads;
    EXPECT_EQ(agent.num_actor_updates(), 2);
  }
}

// Everything an agent has learnt, as bytes (counters, six networks, three Adams).
std::string Snapshot(const TD3& agent) {
  std::stringstream out;
  agent.Save(out);
  return out.str();
}

// threads = 2 splits each update over two threads (td3.h); every network must see exactly the
// same operations, so every bit of the result equals threads = 1's: parameters, Adam moments,
// counters, stats and the last targets, with and without a transform that probes the critic,
// for the delayed cadence and for an actor step on every update.
TEST(TD3, TwoThreadsGiveBitIdenticalResultsToOne) {
  struct Case {
    std::vector<int> hidden;
    int batch, policy_frequency;
    bool transform;
  };
  // Batches below 32 are not split; 48 and 100 split off-centre (16 | 32, 48 | 52); layers of
  // 64 rows and more split their dW rows (96 → 48 | 48, 80 → 32 | 48), narrower ones do not.
  const Case cases[] = {{{8, 8}, 16, 2, false},
                        {{8, 8}, 16, 1, true},
                        {{32, 16}, 48, 2, true},
                        {{96, 80}, 100, 2, true},
                        {{64, 64}, 256, 2, false}};
  const nn::GemmPath active = nn::ActiveGemmPath();
  for (const nn::GemmPath path : nn::SupportedGemmPaths())
    for (const Case& c : cases) {
      nn::SetGemmPath(path);
      std::vector<std::string> snapshots;
      std::vector<std::vector<TD3UpdateStats>> stats(2);
      std::vector<MatrixXf> targets;
      std::vector<std::uint64_t> next_draws;
      std::string initial;
      for (int threads : {1, 2}) {
        TD3Options o = Small(c.hidden, c.batch);
        o.policy_frequency = c.policy_frequency;
        o.threads = threads;
        Rng init(50), data(51), rng(52);
        TD3 agent(kObs, kLow, kHigh, o, init);
        ASSERT_EQ(agent.threads(), threads);
        if (threads == 1) initial = Snapshot(agent);
        PreallocatedProbeTransform transform(2, c.batch);
        for (int n = 0; n < 9; ++n) {
          const ReplayBatch batch = RandomBatch(kObs, kLow, kHigh, c.batch, data, 0.2);
          stats[threads - 1].push_back(
              agent.Update(batch, rng, c.transform ? &transform : nullptr));
        }
        snapshots.push_back(Snapshot(agent));
        targets.push_back(agent.last_targets());
        next_draws.push_back(rng.Next());  // the update Rng made the same draws
      }
      const std::string label = std::string(nn::GemmPathName(path)) + ", hidden " +
                                std::to_string(c.hidden[0]) + ", batch " + std::to_string(c.batch) +
                                ", policy_frequency " + std::to_string(c.policy_frequency);
      EXPECT_TRUE(snapshots[0] != initial) << label << ": the updates changed nothing";
      EXPECT_TRUE(snapshots[0] == snapshots[1]) << label;  // bytes: no dump
      EXPECT_TRUE(BitsEqual(targets[0], targets[1])) << label;
      EXPECT_EQ(next_draws[0], next_draws[1]) << label;
      ASSERT_EQ(stats[0].size(), stats[1].size());
      for (std::size_t n = 0; n < stats[0].size(); ++n) {
        const TD3UpdateStats &a = stats[0][n], &b = stats[1][n];
        EXPECT_EQ(a.update, b.update) << label << ", update " << n;
        EXPECT_EQ(a.qf1_loss, b.qf1_loss) << label << ", update " << n;
        EXPECT_EQ(a.qf2_loss, b.qf2_loss) << label << ", update " << n;
        EXPECT_EQ(a.qf1_mean, b.qf1_mean) << label << ", update " << n;
        EXPECT_EQ(a.qf2_mean, b.qf2_mean) << label << ", update " << n;
        EXPECT_EQ(a.target_mean, b.target_mean) << label << ", update " << n;
        EXPECT_EQ(a.actor_updated, b.actor_updated) << label << ", update " << n;
        EXPECT_EQ(a.actor_loss, b.actor_loss) << label << ", update " << n;
      }
    }
  nn::SetGemmPath(active);
}

// A copy of a two-thread agent gets its own worker: both continue independently and identically.
TEST(TD3, CopiedTwoThreadAgentsUpdateIndependently) {
  TD3Options o = Small();
  o.threads = 2;
  Rng init(53), data(54), rng(55);
  TD3 agent(kObs, kLow, kHigh, o, init);
  for (int n = 0; n < 3; ++n) agent.Update(RandomBatch(kObs, kLow, kHigh, 16, data), rng);
  TD3 copy = agent;
  Rng data2 = data, rng2 = rng;
  for (int n = 0; n < 4; ++n) {
    agent.Update(RandomBatch(kObs, kLow, kHigh, 16, data), rng);
    copy.Update(RandomBatch(kObs, kLow, kHigh, 16, data2), rng2);
  }
  EXPECT_EQ(copy.threads(), 2);
  EXPECT_EQ(agent.num_updates(), 7);
  EXPECT_TRUE(Snapshot(agent) == Snapshot(copy));
  TD3Options one = Small();
  Rng init2(56);
  TD3 assigned(kObs, kLow, kHigh, one, init2);
  assigned = copy;  // a one-thread agent takes the copy's threads = 2 and its own worker
  EXPECT_EQ(assigned.threads(), 2);
  assigned.Update(RandomBatch(kObs, kLow, kHigh, 16, data2), rng2);
  EXPECT_EQ(assigned.num_updates(), 8);
}

// An exception in the caller's part of a two-thread update (here the transform's) reaches the
// caller and stops the worker where one thread would have stopped (both critics stepped, no
// target moved): the state matches threads = 1 bit for bit, and the agent keeps updating.
class ThrowingTransform : public ActionGradientTransform {
 public:
  void Apply(const Eigen::Ref<const MatrixXf>&,
             const Eigen::Ref<const MatrixXf>&,
             Eigen::Ref<MatrixXf>,
             CriticProbe&,
             std::int64_t) override {
    throw SimulationError("transform failed");
  }
};

TEST(TD3, TwoThreadUpdateReportsAThrowingTransformLikeOneThread) {
  std::vector<std::string> after_throw, at_end;
  for (int threads : {1, 2}) {
    TD3Options o = Small();
    o.threads = threads;
    Rng init(57), data(58), rng(59);
    TD3 agent(kObs, kLow, kHigh, o, init);
    ThrowingTransform transform;
    agent.Update(RandomBatch(kObs, kLow, kHigh, 16, data), rng, &transform);  // critic only
    const std::string before = Snapshot(agent);
    EXPECT_THROW(agent.Update(RandomBatch(kObs, kLow, kHigh, 16, data), rng, &transform),
                 SimulationError);
    after_throw.push_back(Snapshot(agent));
    EXPECT_TRUE(after_throw.back() != before) << "the critics stepped before the transform threw";
    EXPECT_EQ(agent.num_actor_updates(), 0);
    const TD3UpdateStats s = agent.Update(RandomBatch(kObs, kLow, kHigh, 16, data), rng);
    EXPECT_EQ(s.update, 3);
    const TD3UpdateStats t = agent.Update(RandomBatch(kObs, kLow, kHigh, 16, data), rng);
    EXPECT_TRUE(t.actor_updated);
    at_end.push_back(Snapshot(agent));
  }
  EXPECT_TRUE(after_throw[0] == after_throw[1]);
  EXPECT_TRUE(at_end[0] == at_end[1]);
}

}  // namespace
}  // namespace mnemo::agents
