// Mnemo-G inside DDPG / TD3 (agents/mnemo/mnemo_g.h): one Apply against the reference operators
// column by column (retrieval.h, gradient_fusion.h, perturbed_action.h, actor_update.h) for every
// fusion form, actor-update form and query/store choice; each actor-update form's defining
// property; options validation naming field and value; bit-exact Save/Load continuation; TD3 and
// DDPG updates through the transform (a different actor step, and the plain one when the fusion
// is the identity); no allocation after warm-up.
#include "agents/mnemo/mnemo_g.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "agents/buffers/replay_buffer.h"
#include "agents/ddpg/ddpg.h"
#include "agents/ddpg/deterministic_actor_critic.h"
#include "agents/nn/init.h"
#include "agents/nn/mlp.h"
#include "agents/td3/td3.h"
#include "core/errors.h"
#include "reference/actor_update.h"
#include "reference/gradient_fusion.h"
#include "reference/perturbed_action.h"
#include "reference/retrieval.h"
#include "tests/agents/actor_critic_reference.h"
#include "tests/agents/allocation_counting.h"

namespace mnemo::agents {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::MatrixXf;
using Eigen::VectorXd;
using Eigen::VectorXf;
using mnemo::testing::BitsEqual;
using mnemo::testing::InvalidArgumentOf;
using mnemo::testing::QDouble;
using mnemo::testing::RandomBatch;

constexpr int kMnemoGObs = 4, kAct = 2;

MatrixXf Gaussian(Index rows, Index cols, double scale, Rng& rng) {
  MatrixXf x(rows, cols);
  for (Index i = 0; i < x.size(); ++i) x.data()[i] = static_cast<float>(scale * rng.Normal());
  return x;
}

// A critic Q(s, a) (ReLU 16-16, PyTorch-default init) and the workspaces a CriticProbe needs, for
// calling Apply directly, as DeterministicPolicyGradient does.
struct CriticRig {
  explicit CriticRig(Index batch, std::uint64_t seed = 5)
      : critic(QCriticOptions(kMnemoGObs, kAct, {16, 16}, nn::Activation::kRelu)),
        input(kMnemoGObs + kAct, batch),
        ones(MatrixXf::Ones(1, batch)) {
    Rng init(seed);
    nn::InitPyTorchDefault(critic, init);
  }
  // g_b = ∂Q/∂a at (s_b, a_b), through the probe (as the seam computes it).
  MatrixXf Gradients(const MatrixXf& states, const MatrixXf& actions) {
    CriticProbe probe = Probe(states);
    MatrixXf q(1, states.cols()), g(kAct, states.cols());
    probe.Evaluate(actions, q, g);
    return g;
  }
  CriticProbe Probe(const MatrixXf& states) {
    input.topRows(kMnemoGObs) = states;
    return CriticProbe(critic, input, ones, kMnemoGObs);
  }
  // ∂Q/∂a at one (s, a), on a copy of the network (one column, float, the network's own backward).
  VectorXd GradientAt(const VectorXd& s, const VectorXd& a) const {
    nn::Mlp copy = critic;
    MatrixXf x(kMnemoGObs + kAct, 1);
    x.topRows(kMnemoGObs) = s.cast<float>();
    x.bottomRows(kAct) = a.cast<float>();
    copy.Forward(x);
    copy.Backward(MatrixXf::Ones(1, 1), nn::ParamGrad::kSkip, /*want_input_grad=*/true);
    return copy.input_grad().bottomRows(kAct).col(0).cast<double>();
  }
  nn::Mlp critic;
  MatrixXf input, ones;
};

// One minibatch: states, actions (in (−1, 1)) and the critic's gradients at them.
struct Minibatch {
  MatrixXf states, actions, grads;
};
Minibatch NextMinibatch(CriticRig& rig, Index b, Rng& rng) {
  Minibatch m;
  m.states = Gaussian(kMnemoGObs, b, 1.0, rng);
  m.actions = Gaussian(kAct, b, 0.4, rng).array().tanh().matrix();
  m.grads = rig.Gradients(m.states, m.actions);
  return m;
}

// A small configuration with every part active: a memory that wraps, top-k with a k below the
// memory size, a λ that is not 0, the caller's clock at t = 0.3.
MnemoGOptions SmallOptions() {
  MnemoGOptions o = MnemoGOptions::Default();
  o.memory.capacity = 40;
  o.retrieval.k = 5;
  o.store_per_update = 7;
  o.perturbation.lambda_min = 0.05;
  o.perturbation.lambda_max = 0.5;
  o.perturbation.t_max = 1.0;
  return o;
}

// ‖x − y‖ ≤ rel ‖y‖ + abs.
::testing::AssertionResult Close(const VectorXd& x, const VectorXd& y, double rel, double abs) {
  const double err = (x - y).norm(), bound = rel * y.norm() + abs;
  if (err <= bound) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "‖x − y‖ = " << err << " > " << bound
                                       << "\n x = " << x.transpose() << "\n y = " << y.transpose();
}

// ---------------------------------------------------------------------------------------------
// Differential: one Apply against the reference, column by column.

struct Form {
  FusionForm fusion;
  ActorUpdateForm update;
  MnemoStates query, store;
  SimilarityKernel kernel;
};

class MnemoGDifferential : public ::testing::TestWithParam<Form> {};

TEST_P(MnemoGDifferential, ApplyMatchesTheReferenceColumnByColumn) {
  const Form form = GetParam();
  constexpr Index kB = 12;
  MnemoGOptions o = SmallOptions();
  o.fusion.form = form.fusion;
  o.actor_update = form.update;
  o.query_states = form.query;
  o.store_states = form.store;
  o.retrieval.similarity.kernel = form.kernel;
  CriticRig rig(kB);
  MnemoG mnemo(kMnemoGObs, kAct, kB, o);
  mnemo.SetProgress(0.3);
  Rng rng(11);
  auto observe = [&] {
    const VectorXd env_state = Gaussian(kMnemoGObs, 1, 1.0, rng).col(0).cast<double>();
    const VectorXd env_grad = Gaussian(kAct, 1, 1.0, rng).col(0).cast<double>();
    if (form.store == MnemoStates::kEnvironment)
      mnemo.ObserveEnvironmentState(env_state, env_grad);
    else
      mnemo.ObserveEnvironmentState(env_state);
    return std::pair{env_state, env_grad};
  };
  // Updates 0..8 fill the memory (kMinibatch: 7 pairs per update, so it wraps at 40); the last
  // one is checked.
  for (int n = 0; n < 9; ++n) {
    const std::pair<VectorXd, VectorXd> env = observe();
    Minibatch m = NextMinibatch(rig, kB, rng);
    // The state before this Apply, for the reference: H in logical order, ∇^all_{t−1}.
    const batched::GradientMemory& h = mnemo.memory();
    MatrixXd keys(static_cast<Index>(h.size()), kMnemoGObs),
        values(static_cast<Index>(h.size()), kAct);
    for (std::size_t i = 0; i < h.size(); ++i) {
      keys.row(static_cast<Index>(i)) = h.keys().row(static_cast<Index>(h.Slot(i))).cast<double>();
      values.row(static_cast<Index>(i)) =
          h.values().row(static_cast<Index>(h.Slot(i))).cast<double>();
    }
    const VectorXd prev = mnemo.running_fused().col(0).cast<double>();
    const std::uint64_t pushes = h.pushes();
    CriticProbe probe = rig.Probe(m.states);
    MatrixXf grads = m.grads;
    mnemo.Apply(m.states, m.actions, grads, probe, n);

    // Reference, per column b.
    const double lambda = o.perturbation.Lambda(0.3);
    std::vector<ActorSample> samples;
    Rng jac_rng(100 + n);
    VectorXd direction = VectorXd::Zero(5);
    double beta_sum = 0.0;
    for (Index b = 0; b < kB; ++b) {
      const VectorXd s = m.states.col(b).cast<double>();
      const VectorXd a = m.actions.col(b).cast<double>();
      const VectorXd g = m.grads.col(b).cast<double>();
      const VectorXd query = form.query == MnemoStates::kEnvironment
                                 ? VectorXd(env.first.cast<float>().cast<double>())
                                 : s;
      const RetrievalResult r = Retrieve(query, keys, values, o.retrieval);
      const FusedGradient f = FuseGradient(g, r.aggregate, prev, o.fusion);
      const PerturbedAction p = PerturbAction(a, f.fused, 0.3, o.perturbation);
      ASSERT_DOUBLE_EQ(p.lambda, lambda);
      EXPECT_TRUE(Close(mnemo.last_grad_hist().col(b).cast<double>(), r.aggregate, 1e-5, 1e-7))
          << "∇^hist, column " << b << ", update " << n;
      EXPECT_NEAR(mnemo.last_beta()(b), f.beta, 1e-6) << b;
      EXPECT_TRUE(Close(mnemo.last_fused().col(b).cast<double>(), f.fused, 1e-5, 1e-7))
          << "∇^all, column " << b << ", update " << n;
      if (form.update != ActorUpdateForm::kChainRule) {
        EXPECT_TRUE(Close(mnemo.last_perturbed().col(b).cast<double>(), p.action, 1e-5, 1e-7))
            << "a_pert, column " << b;
      }
      beta_sum += f.beta;
      // The actor direction: a random "policy Jacobian" per state (5 × d_a) stands for J_π(s_b);
      // the reference's ActorDirection is mean_b J_b h_b with its own h of the form.
      ActorSample sample{Gaussian(5, kAct, 1.0, jac_rng).cast<double>(), a, f.fused, p.action};
      direction += sample.jacobian * grads.col(b).cast<double>() / static_cast<double>(kB);
      samples.push_back(std::move(sample));
    }
    const VectorXd expected =
        ActorDirection(form.update, samples, [&](std::size_t i, const VectorXd& a_pert) {
          return rig.GradientAt(m.states.col(static_cast<Index>(i)).cast<double>(), a_pert);
        });
    EXPECT_TRUE(Close(direction, expected, 1e-5, 1e-7)) << "actor direction, update " << n;
    EXPECT_NEAR(mnemo.last_stats().mean_beta, beta_sum / kB, 1e-6);
    EXPECT_DOUBLE_EQ(mnemo.last_stats().lambda, lambda);
    // ∇^all_{t−1} for the next update is the mean of this update's fused directions.
    EXPECT_TRUE(Close(mnemo.running_fused().col(0).cast<double>(),
                      mnemo.last_fused().cast<double>().rowwise().mean(), 1e-6, 1e-8));
    // The store (line 18), after the retrieval: the newest pairs are this update's.
    if (form.store == MnemoStates::kMinibatch) {
      EXPECT_EQ(h.pushes(), pushes + 7);
      const std::size_t newest = h.Slot(h.size() - 1);
      EXPECT_EQ(h.keys().row(static_cast<Index>(newest)).transpose(), m.states.col(6));
      EXPECT_EQ(h.values().row(static_cast<Index>(newest)).transpose(), m.grads.col(6));
    } else {
      EXPECT_EQ(h.pushes(), pushes + 1);
      const std::size_t newest = h.Slot(h.size() - 1);
      EXPECT_EQ(h.keys().row(static_cast<Index>(newest)).transpose(), env.first.cast<float>());
      EXPECT_EQ(h.values().row(static_cast<Index>(newest)).transpose(), env.second.cast<float>());
    }
    EXPECT_EQ(mnemo.last_stats().memory_size, h.size());
  }
  EXPECT_EQ(mnemo.memory().size(), form.store == MnemoStates::kMinibatch ? 40u : 9u);
}

INSTANTIATE_TEST_SUITE_P(
    EveryForm,
    MnemoGDifferential,
    ::testing::Values(
        Form{FusionForm::kConvex, ActorUpdateForm::kChainRule, MnemoStates::kMinibatch,
             MnemoStates::kMinibatch, SimilarityKernel::kEuclidean},
        Form{FusionForm::kRecursive, ActorUpdateForm::kChainRule, MnemoStates::kMinibatch,
             MnemoStates::kMinibatch, SimilarityKernel::kEuclidean},
        Form{FusionForm::kRecursive, ActorUpdateForm::kPerturbedCritic, MnemoStates::kMinibatch,
             MnemoStates::kMinibatch, SimilarityKernel::kMixed},
        Form{FusionForm::kConvex, ActorUpdateForm::kPerturbedCritic, MnemoStates::kMinibatch,
             MnemoStates::kMinibatch, SimilarityKernel::kCosine},
        Form{FusionForm::kConvex, ActorUpdateForm::kTargetRegression, MnemoStates::kMinibatch,
             MnemoStates::kMinibatch, SimilarityKernel::kMixed},
        Form{FusionForm::kRecursive, ActorUpdateForm::kTargetRegression, MnemoStates::kEnvironment,
             MnemoStates::kMinibatch, SimilarityKernel::kEuclidean},
        Form{FusionForm::kConvex, ActorUpdateForm::kChainRule, MnemoStates::kEnvironment,
             MnemoStates::kEnvironment, SimilarityKernel::kEuclidean},
        Form{FusionForm::kConvex, ActorUpdateForm::kPerturbedCritic, MnemoStates::kMinibatch,
             MnemoStates::kEnvironment, SimilarityKernel::kMixed}));

// ---------------------------------------------------------------------------------------------
// The actor-update forms' defining properties.

// Runs four Applies with `o` (so that H is not empty) and returns the transform with the rig.
struct Applied {
  MatrixXf grads_in, grads_out, states, actions;
};
Applied RunForm(MnemoG& mnemo, CriticRig& rig, int updates, std::uint64_t seed = 21) {
  Rng rng(seed);
  Applied last;
  for (int n = 0; n < updates; ++n) {
    Minibatch m = NextMinibatch(rig, rig.ones.cols(), rng);
    CriticProbe probe = rig.Probe(m.states);
    last.grads_in = m.grads;
    last.grads_out = m.grads;
    last.states = m.states;
    last.actions = m.actions;
    mnemo.Apply(m.states, m.actions, last.grads_out, probe, n);
  }
  return last;
}

TEST(MnemoG, ChainRuleSendsTheFusedDirectionItself) {
  CriticRig rig(10);
  MnemoGOptions o = SmallOptions();
  o.actor_update = ActorUpdateForm::kChainRule;
  MnemoG mnemo(kMnemoGObs, kAct, 10, o);
  const Applied a = RunForm(mnemo, rig, 4);
  EXPECT_EQ(a.grads_out, mnemo.last_fused());  // h = ∇^all (App. E eq. 46)
  EXPECT_FALSE(mnemo.last_stats().memory_was_empty);
  // Convex with the gate: ∇^all − ∇ = β(∇^hist − ∇), column by column (the form's definition).
  for (Index b = 0; b < 10; ++b) {
    const VectorXd g = a.grads_in.col(b).cast<double>();
    const VectorXd hist = mnemo.last_grad_hist().col(b).cast<double>();
    const double beta = mnemo.last_beta()(b);
    EXPECT_TRUE(Close(a.grads_out.col(b).cast<double>() - g, beta * (hist - g), 1e-5, 1e-6)) << b;
  }
}

TEST(MnemoG, TargetRegressionStepHasLengthLambdaAlongTheFusedDirection) {
  CriticRig rig(10);
  MnemoGOptions o = SmallOptions();
  o.actor_update = ActorUpdateForm::kTargetRegression;
  MnemoG mnemo(kMnemoGObs, kAct, 10, o);
  mnemo.SetProgress(0.6);
  const Applied a = RunForm(mnemo, rig, 4);
  const double lambda = 0.05 + 0.6 * (0.5 - 0.05);  // eq. 11's schedule by hand
  EXPECT_NEAR(mnemo.last_stats().lambda, lambda, 1e-15);
  for (Index b = 0; b < 10; ++b) {
    const VectorXd h = a.grads_out.col(b).cast<double>();
    const VectorXd fused = mnemo.last_fused().col(b).cast<double>();
    // h = a_pert − π(s): length λ ‖∇^all‖ / (‖∇^all‖ + ε) ≈ λ, parallel to ∇^all.
    EXPECT_NEAR(h.norm(), lambda, 1e-6) << b;
    EXPECT_NEAR(h.dot(fused) / (h.norm() * fused.norm()), 1.0, 1e-6) << b;
    const VectorXf step = mnemo.last_perturbed().col(b) - a.actions.col(b);
    EXPECT_EQ(a.grads_out.col(b), step);
  }
}

TEST(MnemoG, PerturbedCriticIsTheCriticGradientAtThePerturbedAction) {
  CriticRig rig(10);
  MnemoGOptions o = SmallOptions();
  o.actor_update = ActorUpdateForm::kPerturbedCritic;
  MnemoG mnemo(kMnemoGObs, kAct, 10, o);
  mnemo.SetProgress(1.0);  // λ = λ_max = 0.5
  const Applied a = RunForm(mnemo, rig, 4);
  int moved = 0;
  for (Index b = 0; b < 10; ++b) {
    const VectorXd s = a.states.col(b).cast<double>();
    const VectorXd a_pert = mnemo.last_perturbed().col(b).cast<double>();
    EXPECT_NEAR((a_pert - a.actions.col(b).cast<double>()).norm(), 0.5, 1e-6);
    // ∂Q/∂a at a_pert by central differences of the double-precision critic.
    VectorXd fd(kAct);
    for (int j = 0; j < kAct; ++j) {
      VectorXd ap = a_pert, am = a_pert;
      ap[j] += 1e-6;
      am[j] -= 1e-6;
      fd[j] = (QDouble(rig.critic, s, ap) - QDouble(rig.critic, s, am)) / 2e-6;
    }
    EXPECT_TRUE(Close(a.grads_out.col(b).cast<double>(), fd, 1e-3, 1e-4)) << b;
    if ((a.grads_out.col(b) - a.grads_in.col(b)).norm() > 1e-4f) ++moved;
  }
  EXPECT_GT(moved, 0) << "a step of 0.5 crosses some ReLU kink: the gradient changes";
}

TEST(MnemoG, PerturbedCriticWithZeroStepReturnsTheInstantaneousGradientBitForBit) {
  CriticRig rig(10);
  MnemoGOptions o = SmallOptions();
  o.actor_update = ActorUpdateForm::kPerturbedCritic;
  o.perturbation.lambda_min = o.perturbation.lambda_max = 0.0;  // a_pert = π(s)
  MnemoG mnemo(kMnemoGObs, kAct, 10, o);
  const Applied a = RunForm(mnemo, rig, 4);
  EXPECT_TRUE(BitsEqual(Eigen::Map<const VectorXf>(a.grads_out.data(), a.grads_out.size()),
                        Eigen::Map<const VectorXf>(a.grads_in.data(), a.grads_in.size())));
}

TEST(MnemoG, AcrossBatchVariancesAreLemmaB1sOnTheMinibatch) {
  CriticRig rig(10);
  MnemoG mnemo(kMnemoGObs, kAct, 10, SmallOptions());
  const Applied a = RunForm(mnemo, rig, 5);
  auto variance = [](const MatrixXf& x) {  // (1/B) Σ_b ‖x_b − x̄‖², by hand in double
    const MatrixXd xd = x.cast<double>();
    const VectorXd mean = xd.rowwise().mean();
    return (xd.colwise() - mean).squaredNorm() / static_cast<double>(xd.cols());
  };
  EXPECT_NEAR(mnemo.last_stats().instantaneous_variance, variance(a.grads_in), 1e-9);
  EXPECT_NEAR(mnemo.last_stats().fused_variance, variance(mnemo.last_fused()), 1e-9);
  EXPECT_NEAR(mnemo.last_stats().direction_variance, variance(a.grads_out), 1e-9);
  EXPECT_GT(mnemo.last_stats().mean_retrieval_distance, 0.0);
  EXPECT_GE(mnemo.last_stats().mean_retrieval_distance, mnemo.last_stats().mean_nearest_distance);
  EXPECT_EQ(mnemo.last_stats().mean_neighbours, 5.0);
  EXPECT_EQ(mnemo.last_stats().memory_size, 35u);
  EXPECT_EQ(mnemo.last_stats().stored, 7u);
}

TEST(MnemoG, FirstUpdateSeesAnEmptyMemoryAndAHalfGate) {
  CriticRig rig(6);
  MnemoG mnemo(kMnemoGObs, kAct, 6, SmallOptions());  // convex, gate of eq. 10
  const Applied a = RunForm(mnemo, rig, 1);
  EXPECT_TRUE(mnemo.last_stats().memory_was_empty);
  EXPECT_NEAR(mnemo.last_stats().mean_beta, 0.5, 1e-7);  // σ(0) (adaptive_gate.h)
  // ∇^hist = 0, so ∇^all = (1 − 1/2) ∇.
  EXPECT_TRUE(Close(a.grads_out.cast<double>().reshaped(),
                    0.5 * a.grads_in.cast<double>().reshaped(), 1e-7, 0.0));
  EXPECT_EQ(mnemo.memory().size(), 6u);  // min(store_per_update = 7, B = 6)
}

TEST(MnemoG, LiteralClockIsTheActorUpdateIndex) {
  CriticRig rig(6);
  MnemoGOptions o = MnemoGOptions::LiteralAlg2();
  o.memory.capacity = 20;
  o.perturbation.lambda_min = 0.0;
  o.perturbation.lambda_max = 1.0;
  o.perturbation.t_max = 10.0;
  MnemoG mnemo(kMnemoGObs, kAct, 6, o);
  Rng rng(3);
  for (std::int64_t n : {0, 4, 10}) {
    Minibatch m = NextMinibatch(rig, 6, rng);
    CriticProbe probe = rig.Probe(m.states);
    mnemo.Apply(m.states, m.actions, m.grads, probe, n);
    EXPECT_DOUBLE_EQ(mnemo.last_stats().lambda, static_cast<double>(n) / 10.0);
  }
  EXPECT_EQ(mnemo.memory().size(), 3u);  // one pair per actor update (Alg. 2 line 18)
  Minibatch m = NextMinibatch(rig, 6, rng);
  CriticProbe probe = rig.Probe(m.states);
  EXPECT_NE(InvalidArgumentOf([&] {
              mnemo.Apply(m.states, m.actions, m.grads, probe, 11);
            }).find("mnemo.perturbation.t_max: is below the actor-update index 11"),
            std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Options and input validation.

TEST(MnemoGOptions, PresetsAreValidAndTheLiteralOneIsAlg2AsWritten) {
  const MnemoGOptions d = MnemoGOptions::Default(), l = MnemoGOptions::LiteralAlg2();
  d.Validate();
  l.Validate();
  EXPECT_EQ(d.fusion.form, FusionForm::kConvex);
  EXPECT_EQ(d.actor_update, ActorUpdateForm::kChainRule);
  EXPECT_FALSE(d.fusion.beta.has_value());
  EXPECT_EQ(l.fusion.form, FusionForm::kRecursive);                    // eq. 9 (line 14)
  EXPECT_EQ(l.actor_update, ActorUpdateForm::kPerturbedCritic);        // eq. 12 (line 16)
  EXPECT_FALSE(l.fusion.beta.has_value());                             // eq. 10
  EXPECT_EQ(l.store_per_update, 1);                                    // line 18
  EXPECT_EQ(l.clock, MnemoClock::kActorUpdates);                       // line 11
  EXPECT_EQ(l.retrieval.k, 0u);                                        // eq. 58 over all items
  EXPECT_EQ(l.retrieval.similarity.kernel, SimilarityKernel::kMixed);  // eq. 19
}

TEST(MnemoGOptions, BadOptionsAreRefusedNamingTheFieldAndTheValue) {
  struct Case {
    void (*mutate)(MnemoGOptions&);
    const char* expected;
  };
  const Case cases[] = {
      {[](MnemoGOptions& o) { o.retrieval.temperature = -1.0; }, "mnemo.retrieval.temperature:"},
      {[](MnemoGOptions& o) { o.retrieval.similarity.alpha = 2.0; },
       "mnemo.retrieval.similarity.alpha:"},
      {[](MnemoGOptions& o) {
         o.retrieval.k_max = 4;
         o.retrieval.k_min = 9;
       },
       "mnemo.retrieval.k_min:"},
      {[](MnemoGOptions& o) { o.fusion.eps = 0.75; }, "mnemo.fusion.eps:"},
      {[](MnemoGOptions& o) { o.fusion.beta = 1.5; }, "mnemo.fusion.beta:"},
      {[](MnemoGOptions& o) {
         o.perturbation.lambda_min = 0.3;
         o.perturbation.lambda_max = 0.1;
       },
       "mnemo.perturbation.lambda_max:"},
      {[](MnemoGOptions& o) { o.perturbation.t_max = 0.0; }, "mnemo.perturbation.t_max:"},
      {[](MnemoGOptions& o) { o.store_per_update = 0; }, "mnemo.store_per_update: must be >= 1"},
      {[](MnemoGOptions& o) { o.actor_update = static_cast<ActorUpdateForm>(7); },
       "mnemo.actor_update:"},
      {[](MnemoGOptions& o) { o.query_states = static_cast<MnemoStates>(5); },
       "mnemo.query_states:"},
      {[](MnemoGOptions& o) { o.store_states = static_cast<MnemoStates>(5); },
       "mnemo.store_states:"},
      {[](MnemoGOptions& o) { o.clock = static_cast<MnemoClock>(3); }, "mnemo.clock:"},
      {[](MnemoGOptions& o) { o.memory.eviction = static_cast<Eviction>(4); },
       "mnemo.memory.eviction:"},
  };
  const char* values[] = {"-1", "2", "9", "0.75", "1.5", "0.1", "0", "0", "7", "5", "5", "3", "4"};
  int i = 0;
  for (const Case& c : cases) {
    MnemoGOptions o = MnemoGOptions::Default();
    c.mutate(o);
    const std::string message = InvalidArgumentOf([&] { o.Validate(); });
    EXPECT_EQ(message.rfind(c.expected, 0), 0u) << message;
    EXPECT_NE(message.find(std::string("(got ") + values[i]), std::string::npos) << message;
    EXPECT_EQ(InvalidArgumentOf([&] { static_cast<void>(MnemoG(kMnemoGObs, kAct, 8, o)); }),
              message);
    ++i;
  }
  MnemoGOptions o = MnemoGOptions::Default();
  o.store_per_update = -3;
  EXPECT_EQ(InvalidArgumentOf([&] { o.Validate("train.mnemo"); }),
            "train.mnemo.store_per_update: must be >= 1 (got -3)");
}

TEST(MnemoG, BadSizesAndCallsAreRefusedNamingTheField) {
  EXPECT_EQ(
      InvalidArgumentOf([] { static_cast<void>(MnemoG(0, kAct, 8, MnemoGOptions::Default())); }),
      "mnemo.obs_dim: must be >= 1 (got 0)");
  EXPECT_EQ(InvalidArgumentOf(
                [] { static_cast<void>(MnemoG(kMnemoGObs, kAct, -2, MnemoGOptions::Default())); }),
            "mnemo.batch_size: must be >= 1 (got -2)");
  MnemoGOptions o = MnemoGOptions::Default();
  o.perturbation.t_max = 100.0;
  MnemoG mnemo(kMnemoGObs, kAct, 6, o);
  EXPECT_NE(InvalidArgumentOf([&] { mnemo.SetProgress(101.0); }).find("mnemo.progress:"),
            std::string::npos);
  EXPECT_NE(InvalidArgumentOf([&] { mnemo.SetProgress(-1.0); }).find("(got -1)"),
            std::string::npos);
  EXPECT_NE(InvalidArgumentOf([&] {
              mnemo.ObserveEnvironmentState(VectorXd::Zero(3));
            }).find("mnemo.environment_state"),
            std::string::npos);
  EXPECT_NE(InvalidArgumentOf([&] {
              mnemo.ObserveEnvironmentState(VectorXd::Zero(kMnemoGObs),
                                            VectorXd::Constant(kAct, std::nan("")));
            }).find("mnemo.environment_gradient"),
            std::string::npos);
  CriticRig rig(6);
  Rng rng(1);
  Minibatch m = NextMinibatch(rig, 6, rng);
  CriticProbe probe = rig.Probe(m.states);
  MatrixXf wrong = MatrixXf::Zero(kMnemoGObs + 1, 6);
  EXPECT_NE(InvalidArgumentOf([&] {
              mnemo.Apply(wrong, m.actions, m.grads, probe, 0);
            }).find("mnemo.obs_dim: states have 5 rows"),
            std::string::npos);
  // kEnvironment without the environment's state / pair.
  MnemoGOptions env = MnemoGOptions::Default();
  env.query_states = MnemoStates::kEnvironment;
  MnemoG query_env(kMnemoGObs, kAct, 6, env);
  EXPECT_EQ(InvalidArgumentOf([&] {
              query_env.Apply(m.states, m.actions, m.grads, probe, 0);
            }).rfind("mnemo.query_states:", 0),
            0u);
  env = MnemoGOptions::Default();
  env.store_states = MnemoStates::kEnvironment;
  MnemoG store_env(kMnemoGObs, kAct, 6, env);
  store_env.ObserveEnvironmentState(VectorXd::Zero(kMnemoGObs), VectorXd::Ones(kAct));
  store_env.Apply(m.states, m.actions, m.grads, probe, 0);  // stores the pair, once
  EXPECT_EQ(store_env.memory().size(), 1u);
  EXPECT_EQ(InvalidArgumentOf([&] {
              store_env.Apply(m.states, m.actions, m.grads, probe, 1);
            }).rfind("mnemo.store_states:", 0),
            0u);
  EXPECT_EQ(ParseMnemoStates("environment"), MnemoStates::kEnvironment);
  EXPECT_EQ(ToString(ParseMnemoStates(ToString(MnemoStates::kMinibatch))),
            std::string("minibatch"));
  EXPECT_EQ(InvalidArgumentOf([] { ParseMnemoStates("env", "mnemo.query_states"); }),
            "mnemo.query_states: must be minibatch or environment (got \"env\")");
  EXPECT_EQ(ParseMnemoClock(ToString(MnemoClock::kActorUpdates)), MnemoClock::kActorUpdates);
}

// ---------------------------------------------------------------------------------------------
// Checkpoints.

std::string Bytes(const MnemoG& m) {
  std::stringstream out;
  m.Save(out);
  return out.str();
}

TEST(MnemoG, SaveLoadContinuesBitExactly) {
  for (Eviction eviction : {Eviction::kFifo, Eviction::kReservoir}) {
    for (MnemoGOptions o : {SmallOptions(), MnemoGOptions::LiteralAlg2()}) {
      o.memory.capacity = 30;
      o.memory.eviction = eviction;
      o.memory.seed = 9;
      o.store_per_update = 5;  // 60 pairs offered in 12 updates: FIFO wraps, reservoir draws
      o.query_states = MnemoStates::kEnvironment;  // so the pending state is part of the resume
      o.perturbation.t_max = 100.0;
      CriticRig rig(8);
      MnemoG original(kMnemoGObs, kAct, 8, o);
      Rng rng(4);
      auto step = [&](MnemoG& m, int n, Rng& r) {
        Minibatch mb = NextMinibatch(rig, 8, r);
        m.ObserveEnvironmentState(mb.states.col(0).cast<double>());
        m.SetProgress(0.5 * n);
        CriticProbe probe = rig.Probe(mb.states);
        m.Apply(mb.states, mb.actions, mb.grads, probe, n);
        return mb.grads;
      };
      for (int n = 0; n < 12; ++n) step(original, n, rng);
      std::stringstream checkpoint;
      original.Save(checkpoint);
      MnemoG resumed(kMnemoGObs, kAct, 8, o);
      resumed.Load(checkpoint);
      EXPECT_EQ(Bytes(resumed), Bytes(original));
      EXPECT_EQ(resumed.last_stats().fused_variance, original.last_stats().fused_variance);
      Rng rng_resumed = rng;
      for (int n = 12; n < 20; ++n) {
        const MatrixXf a = step(original, n, rng);
        const MatrixXf b = step(resumed, n, rng_resumed);
        ASSERT_TRUE(BitsEqual(Eigen::Map<const VectorXf>(a.data(), a.size()),
                              Eigen::Map<const VectorXf>(b.data(), b.size())))
            << "update " << n << ", eviction " << static_cast<int>(eviction);
      }
      EXPECT_EQ(Bytes(resumed), Bytes(original));
      EXPECT_EQ(resumed.memory().pushes(), original.memory().pushes());
    }
  }
}

TEST(MnemoG, LoadRefusesAnotherShapeAndChangesNothing) {
  MnemoGOptions o = SmallOptions();
  CriticRig rig(8);
  MnemoG saved(kMnemoGObs, kAct, 8, o);
  RunForm(saved, rig, 3);
  const std::string bytes = Bytes(saved);
  o.memory.capacity = 41;
  MnemoG other(kMnemoGObs, kAct, 8, o);
  RunForm(other, rig, 2, 77);
  const std::string before = Bytes(other);
  std::stringstream in(bytes);
  EXPECT_NE(InvalidArgumentOf([&] { other.Load(in); }).find("mnemo.memory.capacity"),
            std::string::npos);
  EXPECT_EQ(Bytes(other), before);
  std::stringstream truncated(bytes.substr(0, bytes.size() / 2));
  MnemoG same(kMnemoGObs, kAct, 8, SmallOptions());
  const std::string fresh = Bytes(same);
  EXPECT_NE(InvalidArgumentOf([&] { same.Load(truncated); }), "(no InvalidArgument)");
  EXPECT_EQ(Bytes(same), fresh);
  std::stringstream not_a_record("MNEMO-XXgarbage");
  EXPECT_NE(InvalidArgumentOf([&] { same.Load(not_a_record); }).find("mnemo.magic"),
            std::string::npos);
}

TEST(MnemoG, MemoryRestoreStateReproducesInsertsAndRefusesAnInconsistentState) {
  EvolutionTraceOptions fifo{.capacity = 5, .eviction = Eviction::kFifo, .seed = 0};
  batched::GradientMemory filled(kMnemoGObs, kAct, fifo);
  Rng rng(8);
  const MatrixXf s = Gaussian(kMnemoGObs, 7, 1.0, rng), g = Gaussian(kAct, 7, 1.0, rng);
  filled.Insert(s, g);  // wraps: head = 2
  MatrixXf slots_s(kMnemoGObs, 5), slots_g(kAct, 5);
  for (Index slot = 0; slot < 5; ++slot) {
    slots_s.col(slot) = filled.keys().row(slot).transpose();
    slots_g.col(slot) = filled.values().row(slot).transpose();
  }
  batched::GradientMemory restored(kMnemoGObs, kAct, fifo);
  restored.RestoreState(slots_s, slots_g, filled.Slot(0), filled.pushes());
  EXPECT_EQ(restored.size(), 5u);
  EXPECT_EQ(restored.pushes(), 7u);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(restored.Slot(i), filled.Slot(i));
  for (Index slot = 0; slot < 5; ++slot) {
    EXPECT_EQ(restored.key_squared_norms()[slot], filled.key_squared_norms()[slot]);
    EXPECT_EQ(restored.key_norms()[slot], filled.key_norms()[slot]);
  }
  EXPECT_EQ(restored.keys(), filled.keys());
  EXPECT_EQ(restored.values(), filled.values());
  EXPECT_NE(InvalidArgumentOf([&] { restored.RestoreState(slots_s, slots_g, 5, 7); }).find("head:"),
            std::string::npos);
  EXPECT_NE(InvalidArgumentOf([&] {
              restored.RestoreState(slots_s, slots_g, 0, 4);
            }).find("pushes: must be >= 5 items (got 4)"),
            std::string::npos);
  EXPECT_NE(InvalidArgumentOf([&] {
              restored.RestoreState(slots_s.leftCols(3), slots_g.leftCols(3), 1, 3);
            }).find("head:"),
            std::string::npos);  // not full: the head is 0
  EXPECT_EQ(restored.keys(), filled.keys()) << "a refused state changes nothing";
}

// ---------------------------------------------------------------------------------------------
// Inside TD3 and DDPG.

const VectorXd kMnemoGLow = VectorXd::Constant(kAct, -1.0);
const VectorXd kMnemoGHigh = VectorXd::Constant(kAct, 1.0);

TD3Options SmallTD3() {
  TD3Options o = TD3Options::CleanRLDefaults();
  o.actor_hidden = o.critic_hidden = {16, 16};
  o.batch_size = 16;
  return o;
}

// The actor's parameters after `updates` TD3 updates (policy_frequency 2) with `transform`.
VectorXf TD3ActorAfter(ActionGradientTransform* transform, int updates = 12, int threads = 1) {
  Rng init(30), data(31), rng(32);
  TD3Options o = SmallTD3();
  o.threads = threads;
  TD3 agent(kMnemoGObs, kMnemoGLow, kMnemoGHigh, o, init);
  for (int n = 0; n < updates; ++n)
    agent.Update(RandomBatch(kMnemoGObs, kMnemoGLow, kMnemoGHigh, 16, data), rng, transform);
  return agent.actor().params();
}

VectorXf DDPGActorAfter(ActionGradientTransform* transform, int updates = 8) {
  DDPGOptions o = DDPGOptions::CleanRLDefaults();
  o.actor_hidden = o.critic_hidden = {16, 16};
  o.batch_size = 16;
  Rng init(33), data(34), rng(35);
  DDPG agent(kMnemoGObs, kMnemoGLow, kMnemoGHigh, o, init);
  for (int n = 0; n < updates; ++n)
    agent.Update(RandomBatch(kMnemoGObs, kMnemoGLow, kMnemoGHigh, 16, data), rng, transform);
  return agent.actor().params();
}

MnemoGOptions IdentityFusion(FusionForm form) {
  MnemoGOptions o = MnemoGOptions::Default();
  o.memory.capacity = 100;
  o.fusion.form = form;
  o.fusion.beta = 0.0;  // ∇^all = ∇ in both forms
  o.actor_update = ActorUpdateForm::kChainRule;
  return o;
}

TEST(MnemoG, TD3WithMnemoGChangesTheActorStepAndIsPlainTD3WhenTheFusionIsTheIdentity) {
  const VectorXf plain = TD3ActorAfter(nullptr);
  MnemoGOptions o = MnemoGOptions::Default();
  o.memory.capacity = 100;
  for (ActorUpdateForm form : {ActorUpdateForm::kChainRule, ActorUpdateForm::kPerturbedCritic,
                               ActorUpdateForm::kTargetRegression}) {
    o.actor_update = form;
    MnemoG mnemo(kMnemoGObs, kAct, 16, o);
    mnemo.SetProgress(0.5);
    const VectorXf with = TD3ActorAfter(&mnemo);
    EXPECT_TRUE(with.allFinite());
    EXPECT_FALSE(BitsEqual(with, plain)) << ToString(form);
    EXPECT_EQ(mnemo.last_stats().actor_update_index, 5);  // 6 actor updates out of 12
    EXPECT_EQ(mnemo.memory().size(), 6u * 16u);
  }
  for (FusionForm form : {FusionForm::kConvex, FusionForm::kRecursive}) {
    MnemoG identity(kMnemoGObs, kAct, 16, IdentityFusion(form));
    EXPECT_TRUE(BitsEqual(TD3ActorAfter(&identity), plain)) << ToString(form);
    EXPECT_EQ(identity.memory().size(), 6u * 16u);  // it did run, and stored
  }
}

TEST(MnemoG, TD3WithMnemoGOnTwoThreadsGivesTheBitsOfOne) {
  for (MnemoGOptions o : {MnemoGOptions::Default(), MnemoGOptions::LiteralAlg2()}) {
    o.memory.capacity = 100;
    o.perturbation.t_max = 100.0;
    MnemoG one(kMnemoGObs, kAct, 16, o), two(kMnemoGObs, kAct, 16, o);
    EXPECT_TRUE(BitsEqual(TD3ActorAfter(&one, 12, 1), TD3ActorAfter(&two, 12, 2)));
    EXPECT_EQ(Bytes(one), Bytes(two));
  }
}

TEST(MnemoG, DDPGWithMnemoGChangesTheActorStepAndIsPlainDDPGWhenTheFusionIsTheIdentity) {
  const VectorXf plain = DDPGActorAfter(nullptr);
  MnemoGOptions o = MnemoGOptions::Default();
  o.memory.capacity = 100;
  MnemoG mnemo(kMnemoGObs, kAct, 16, o);
  EXPECT_FALSE(BitsEqual(DDPGActorAfter(&mnemo), plain));
  EXPECT_GT(mnemo.memory().size(), 0u);
  MnemoG identity(kMnemoGObs, kAct, 16, IdentityFusion(FusionForm::kConvex));
  EXPECT_TRUE(BitsEqual(DDPGActorAfter(&identity), plain));
}

TEST(MnemoG, ApplyInsideATD3UpdateDoesNotAllocateAfterWarmUp) {
  if (!mnemo::testing::kAllocationCountingAvailable) GTEST_SKIP() << "malloc cannot be counted";
  TD3Options o = TD3Options::CleanRLDefaults();
  o.actor_hidden = o.critic_hidden = {32, 32};
  o.batch_size = 64;
  o.policy_frequency = 1;
  constexpr int kHopperObs = 11, kHopperAct = 3;
  const VectorXd low = VectorXd::Constant(kHopperAct, -1.0), high = -low;
  for (MnemoGOptions mo : {MnemoGOptions::Default(), MnemoGOptions::LiteralAlg2()}) {
    mo.memory.capacity = 300;  // wraps during the counted updates
    mo.perturbation.t_max = 1000.0;
    mo.query_states = MnemoStates::kEnvironment;
    for (int pass = 0; pass < 2; ++pass) {
      if (pass == 1) mo.query_states = MnemoStates::kMinibatch;
      Rng init(50), data(51), rng(52);
      TD3 agent(kHopperObs, low, high, o, init);
      MnemoG mnemo(kHopperObs, kHopperAct, o.batch_size, mo);
      ReplayBuffer rb(kHopperObs, kHopperAct, 500);
      for (int k = 0; k < 500; ++k)
        rb.Add(VectorXd::Random(kHopperObs), VectorXd::Random(kHopperAct), data.Normal(),
               VectorXd::Random(kHopperObs), k % 10 == 0);
      ReplayBatch batch(kHopperObs, kHopperAct, o.batch_size);
      const VectorXd s = VectorXd::Random(kHopperObs);
      auto update = [&] {
        rb.Sample(rng, batch);
        mnemo.ObserveEnvironmentState(s);
        agent.Update(batch, rng, &mnemo);
      };
      update();  // warm-up: the retrieval's outputs grow once
      const long allocations = mnemo::testing::CountAllocations([&] {
        for (int n = 0; n < 12; ++n) update();
      });
      EXPECT_EQ(allocations, 0) << "pass " << pass;
      EXPECT_EQ(mnemo.memory().size(), mo.store_per_update == 1 ? 13u : 300u);
    }
  }
}

}  // namespace
}  // namespace mnemo::agents
