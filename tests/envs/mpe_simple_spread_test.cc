// mpe/simple_spread (MAPPO code) and mpe/simple_spread_v3 (PettingZoo 1.25.0) against
// specs/mpe-mappo.md Part A: its test vectors T1–T6 (§A10, produced by the original code), the
// dynamics and reward of §A3–§A6 checked by hand, invariants (reward bounds, relabelling), and the
// reset stream against numpy itself through $MNEMO_POT_PYTHON.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/float32.h"
#include "core/rng.h"
#include "envs/mpe/multi_agent_registry.h"
#include "envs/mpe/simple_spread.h"
#include "tests/support/numpy_script.h"
#include "tests/support/testing.h"

namespace mnemo::envs {
namespace {

using MpeVec2 = Eigen::Vector2d;

SimpleSpread MpeV3() {
  return SimpleSpread(SimpleSpreadOptions::PettingZooV3Defaults());
}

std::vector<MpeVec2> MpeZeros(int n) {
  return std::vector<MpeVec2>(n, MpeVec2::Zero());
}

TEST(MpeSimpleSpread, SpacesAndDimensions) {
  SimpleSpread env;
  EXPECT_EQ(env.id(), "mpe/simple_spread");
  EXPECT_EQ(env.num_agents(), 3);
  EXPECT_EQ(env.obs_dim(), 18);  // 4 + 2L + 4(N − 1)
  EXPECT_EQ(env.observation_space(0).dim(), 18);
  EXPECT_EQ(env.observation_space(0).dtype(), DType::kFloat64);
  EXPECT_TRUE(env.action_space(2).is_discrete());
  EXPECT_EQ(env.action_space(2).n(), 5);
  EXPECT_EQ(env.state_space().dim(), 54);
  EXPECT_EQ(env.horizon(), 25);
  SimpleSpreadOptions options;
  options.num_agents = 4;
  options.num_landmarks = 2;
  SimpleSpread other(options);
  EXPECT_EQ(other.obs_dim(), 4 + 4 + 12);
  EXPECT_EQ(other.state_space().dim(), 4 * 20);
  EXPECT_EQ(MpeV3().observation_space(1).dtype(), DType::kFloat32);
}

// T1: reset after seed 1, the draw order (agents then landmarks, x before y, landmarks ×0.8).
TEST(MpeSimpleSpread, SpecT1ResetAfterSeed1) {
  SimpleSpread env;
  const std::vector<Eigen::VectorXd> obs = env.Reset(1);
  const std::vector<MpeVec2> agents = {MpeVec2(-0.165955990594852, 0.4406489868843162),
                                       MpeVec2(-0.9997712503653102, -0.39533485473632046),
                                       MpeVec2(-0.7064882183657739, -0.8153228104624044)};
  const std::vector<MpeVec2> landmarks = {MpeVec2(-0.5019836617957266, -0.24710283673112363),
                                          MpeVec2(-0.1651720412309281, 0.06210677440537112),
                                          MpeVec2(-0.12928877695472832, 0.2963512006348152)};
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(env.agent_positions()[i], agents[i]) << "agent " << i;
    EXPECT_EQ(env.agent_velocities()[i], MpeVec2::Zero());
    // Within 4 ulps: the spec prints landmark 1's y with 16 digits (0.06210677440537112), one
    // ulp from numpy's 0.8·uniform = 0.062106774405371115 (bit-exactness against numpy itself is
    // ResetMatchesNumpySeedThenUniformDraws).
    EXPECT_DOUBLE_EQ(env.landmark_positions()[i].x(), landmarks[i].x()) << "landmark " << i;
    EXPECT_DOUBLE_EQ(env.landmark_positions()[i].y(), landmarks[i].y()) << "landmark " << i;
  }
  const std::vector<double> expected = {0,
                                        0,
                                        -0.165955990594852,
                                        0.4406489868843162,
                                        -0.33602767120087462,
                                        -0.68775182361543985,
                                        0.00078394936392389702,
                                        -0.37854221247894509,
                                        0.03666721364012368,
                                        -0.14429778624950101,
                                        -0.83381525977045823,
                                        -0.83598384162063666,
                                        -0.54053222777092191,
                                        -1.2559717973467206,
                                        0,
                                        0,
                                        0,
                                        0};
  ASSERT_EQ(obs[0].size(), 18);
  for (int k = 0; k < 18; ++k) EXPECT_EQ(obs[0](k), expected[k]) << "entry " << k;
}

// T2: four steps from T1; every shared reward bit-for-bit, the kinematics to 1e-12 (the "≈ 0"
// components are ~1e-95 contact residue).
TEST(MpeSimpleSpread, SpecT2FourStepsFromSeed1) {
  SimpleSpread env;
  env.Reset(1);
  const MpeVec2 a2_start = env.agent_positions()[2];
  const double tol = 1e-12;

  MultiAgentStepResult s = env.StepIndices({1, 3, 0});
  EXPECT_EQ(s.rewards(0), -6.102084255266081);
  EXPECT_EQ(s.rewards(1), s.rewards(0));
  EXPECT_EQ(s.rewards(2), s.rewards(0));
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(s.info.at("individual_reward_" + std::to_string(i)), -2.0340280850886936);
  EXPECT_NEAR(env.agent_velocities()[0].x(), 0.5, tol);
  EXPECT_NEAR(env.agent_velocities()[0].y(), 0.0, tol);
  EXPECT_NEAR(env.agent_positions()[0].x(), -0.115955990594852, tol);
  EXPECT_NEAR(env.agent_velocities()[1].x(), 0.0, tol);
  EXPECT_NEAR(env.agent_velocities()[1].y(), 0.5, tol);
  EXPECT_NEAR(env.agent_positions()[1].y(), -0.3453348547363205, tol);
  EXPECT_NEAR((env.agent_positions()[2] - a2_start).norm(), 0.0, tol);
  EXPECT_FALSE(s.done());

  s = env.StepIndices({2, 4, 1});
  EXPECT_EQ(s.rewards(0), -6.103721401610993);
  EXPECT_EQ(s.info.at("individual_reward_0"), -2.0345738005369975);
  EXPECT_NEAR(env.agent_velocities()[0].x(), -0.125, tol);
  EXPECT_NEAR(env.agent_velocities()[1].y(), -0.125, tol);
  EXPECT_NEAR(env.agent_velocities()[2].x(), 0.5, tol);
  EXPECT_NEAR(env.agent_positions()[2].x(), -0.6564882183657739, tol);

  s = env.StepIndices({0, 0, 0});
  EXPECT_EQ(s.rewards(0), -6.108453467308907);
  EXPECT_EQ(s.info.at("individual_reward_1"), -2.0361511557696357);
  EXPECT_NEAR(env.agent_velocities()[0].x(), -0.09375, tol);
  EXPECT_NEAR(env.agent_velocities()[1].y(), -0.09375, tol);
  EXPECT_NEAR(env.agent_velocities()[2].x(), 0.375, tol);

  s = env.StepIndices({1, 1, 1});
  EXPECT_EQ(s.rewards(0), -5.996552541289958);
  EXPECT_EQ(s.info.at("individual_reward_2"), -1.9988508470966528);
  EXPECT_NEAR(env.agent_velocities()[0].x(), 0.4296875, tol);
  EXPECT_NEAR(env.agent_velocities()[1].x(), 0.5, tol);
  EXPECT_NEAR(env.agent_velocities()[1].y(), -0.0703125, tol);
  EXPECT_NEAR(env.agent_velocities()[2].x(), 0.78125, tol);
  EXPECT_EQ(env.current_step(), 4);
}

// T3: collision bookkeeping: one colliding pair costs −1 to each of its two agents, and every
// agent pays −1 for itself.
TEST(MpeSimpleSpread, SpecT3CollisionBookkeeping) {
  SimpleSpread env;
  const std::vector<MpeVec2> points = {MpeVec2(0, 0), MpeVec2(0.35, 0), MpeVec2(-0.5, -0.5)};
  env.SetState(points, MpeZeros(3), points);
  MultiAgentStepResult s = env.StepIndices({1, 2, 0});
  EXPECT_NEAR(env.agent_positions()[0].x(), 0.05, 1e-12);
  EXPECT_NEAR(env.agent_positions()[1].x(), 0.30, 1e-12);
  // D = 0.05 + 0.05 + 0 (landmarks 0 and 1 each 0.05 from their agent), C = 1.
  EXPECT_NEAR(s.rewards(0), -5.3, 1e-9);
  EXPECT_NEAR(s.info.at("individual_reward_0"), -2.1, 1e-9);
  EXPECT_NEAR(s.info.at("individual_reward_1"), -2.1, 1e-9);
  EXPECT_NEAR(s.info.at("individual_reward_2"), -1.1, 1e-9);
  s = env.StepIndices({1, 2, 0});
  // The contact force (≈ 100·(0.3 − 0.25) = 5) cancels the push: v = 0.75·0.5 + 0 ≈ 0.375.
  EXPECT_NEAR(env.agent_velocities()[0].x(), 0.375, 1e-6);
  EXPECT_NEAR(env.agent_velocities()[1].x(), -0.375, 1e-6);
  EXPECT_NEAR(env.agent_positions()[0].x(), 0.0875, 1e-6);
  EXPECT_NEAR(env.agent_positions()[1].x(), 0.2625, 1e-6);
  EXPECT_NEAR(s.rewards(0), -5.525, 1e-6);
  EXPECT_NEAR(s.info.at("individual_reward_0"), -2.175, 1e-6);
  EXPECT_NEAR(s.info.at("individual_reward_2"), -1.175, 1e-6);
}

// T4: deep overlap pushes apart; |f| = 100·k·softplus((0.3 − 0.2)/k) ≈ 100·0.1 = 10.
TEST(MpeSimpleSpread, SpecT4OverlapPushesApart) {
  SimpleSpread env;
  env.SetState({MpeVec2(0, 0), MpeVec2(0.2, 0), MpeVec2(5, 5)}, MpeZeros(3),
               {MpeVec2(0, 1), MpeVec2(1, 0), MpeVec2(5, 5)});
  const MultiAgentStepResult s = env.StepIndices({0, 0, 0});
  const double f = 100.0 * 0.001 * std::log1p(std::exp(0.1 / 0.001));  // exact softplus here
  EXPECT_NEAR(env.agent_velocities()[0].x(), -f * 0.1, 1e-12);
  EXPECT_NEAR(env.agent_velocities()[0].x(), -1.0, 1e-9);
  EXPECT_NEAR(env.agent_velocities()[1].x(), 1.0, 1e-9);
  EXPECT_NEAR(env.agent_positions()[0].x(), -0.1, 1e-9);
  EXPECT_NEAR(env.agent_positions()[1].x(), 0.3, 1e-9);
  // Distance 0.4 after the step: only the self-collision terms.
  const double d0 = std::min({(env.agent_positions()[0] - MpeVec2(0, 1)).norm(),
                              (env.agent_positions()[1] - MpeVec2(0, 1)).norm(),
                              (env.agent_positions()[2] - MpeVec2(0, 1)).norm()});
  const double d1 = std::min({(env.agent_positions()[0] - MpeVec2(1, 0)).norm(),
                              (env.agent_positions()[1] - MpeVec2(1, 0)).norm(),
                              (env.agent_positions()[2] - MpeVec2(1, 0)).norm()});
  const double d2 = (env.agent_positions()[2] - MpeVec2(5, 5)).norm();
  EXPECT_NEAR(s.info.at("individual_reward_0"), -(d0 + d1 + d2) - 1.0, 1e-12);
  EXPECT_NEAR(s.info.at("individual_reward_1"), -(d0 + d1 + d2) - 1.0, 1e-12);
}

// T5: agent 1's observation of a given state at rest, entry by entry (§A5's layout).
TEST(MpeSimpleSpread, SpecT5ObservationLayout) {
  SimpleSpread env;
  env.SetState({MpeVec2(0, 0), MpeVec2(0.2, 0), MpeVec2(0.5, 0.5)}, MpeZeros(3),
               {MpeVec2(0, 0.1), MpeVec2(0.3, -0.2), MpeVec2(-0.5, 0.4)});
  const std::vector<double> expected = {0,   0,    0.2, 0,   -0.2, 0.1, 0.1, -0.2, -0.7,
                                        0.4, -0.2, 0,   0.3, 0.5,  0,   0,   0,    0};
  const Eigen::VectorXd o = env.Observation(1);
  ASSERT_EQ(o.size(), 18);
  for (int k = 0; k < 18; ++k) EXPECT_NEAR(o(k), expected[k], 1e-15) << "entry " << k;
}

// T6: structure over whole seeded episodes with random actions.
TEST(MpeSimpleSpread, SpecT6StructuralInvariants) {
  Rng rng(7);
  for (std::uint64_t seed : {0ull, 1ull, 1000ull, 4294967295ull}) {
    SimpleSpread env;
    std::vector<Eigen::VectorXd> obs = env.Reset(seed);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(obs[i](0), 0.0);
      EXPECT_EQ(obs[i](1), 0.0);
    }
    for (int t = 1; t <= 25; ++t) {
      std::vector<int> actions(3);
      for (int& a : actions) a = static_cast<int>(rng.Below(5));
      const MultiAgentStepResult s = env.StepIndices(actions);
      EXPECT_EQ(s.done(), t == 25) << "step " << t;
      EXPECT_EQ(s.truncated, t == 25);
      EXPECT_FALSE(s.terminated);
      EXPECT_EQ(s.rewards(1), s.rewards(0));
      EXPECT_EQ(s.rewards(2), s.rewards(0));
      EXPECT_LE(s.rewards(0), -3.0);  // R = −N·D − N − 2C ≤ −N
      const Eigen::VectorXd state = env.State();
      ASSERT_EQ(state.size(), 54);
      for (int i = 0; i < 3; ++i) {
        EXPECT_EQ(s.observations[i].tail(4), Eigen::VectorXd::Zero(4));
        EXPECT_EQ(state.segment(18 * i, 18), s.observations[i]);
        EXPECT_LE(s.info.at("individual_reward_" + std::to_string(i)), -1.0);
      }
    }
  }
}

// §A4: a constant push from rest gives v_n = 2·(1 − 0.75ⁿ) and p gains v_n·dt per step (the new
// velocity); PettingZoo moves with the old velocity first.
TEST(MpeSimpleSpread, ConstantPushVelocityClosedForm) {
  for (bool v3 : {false, true}) {
    SimpleSpread env(v3 ? SimpleSpreadOptions::PettingZooV3Defaults() : SimpleSpreadOptions{});
    env.SetState({MpeVec2(0, 0), MpeVec2(10, 0), MpeVec2(0, 10)}, MpeZeros(3),
                 {MpeVec2(0, 0), MpeVec2(0, 0), MpeVec2(0, 0)});
    double x = 0.0, v = 0.0;
    for (int n = 1; n <= 25; ++n) {
      env.StepIndices({v3 ? 4 : 3, 0, 0});  // +y in each labelling
      const double v_old = v;
      v = 2.0 * (1.0 - std::pow(0.75, n));
      x += (v3 ? v_old : v) * 0.1;
      EXPECT_NEAR(env.agent_velocities()[0].y(), v, 1e-12) << "step " << n;
      EXPECT_NEAR(env.agent_positions()[0].y(), x, 1e-12) << "step " << n;
      EXPECT_LT(env.agent_velocities()[0].y(), 2.0);
    }
    if (!v3) {
      EXPECT_NEAR(x, 4.4005, 1e-4);  // the spec's maximum displacement in 25 steps
    }
  }
}

TEST(MpeSimpleSpread, ActionLabelsPerVariant) {
  SimpleSpread mappo;
  SimpleSpread v3 = MpeV3();
  EXPECT_EQ(mappo.ActionForce(0), MpeVec2(0, 0));
  EXPECT_EQ(mappo.ActionForce(1), MpeVec2(5, 0));
  EXPECT_EQ(mappo.ActionForce(2), MpeVec2(-5, 0));
  EXPECT_EQ(mappo.ActionForce(3), MpeVec2(0, 5));
  EXPECT_EQ(mappo.ActionForce(4), MpeVec2(0, -5));
  for (int a = 1; a <= 4; ++a) EXPECT_EQ(v3.ActionForce(a), -mappo.ActionForce(a));
}

// Relabelling the agents (same permutation of positions and actions) permutes everything else:
// the shared reward is unchanged and each agent's observation is the relabelled one.
TEST(MpeSimpleSpread, SymmetricUnderAgentRelabelling) {
  Rng rng(11);
  const std::vector<int> perm = {2, 0, 1};  // new agent k is old agent perm[k]
  SimpleSpread base;
  base.Reset(5);
  SimpleSpread relabelled;
  std::vector<MpeVec2> pos(3);
  for (int k = 0; k < 3; ++k) pos[k] = base.agent_positions()[perm[k]];
  relabelled.SetState(pos, MpeZeros(3), base.landmark_positions());
  for (int t = 0; t < 25; ++t) {
    std::vector<int> a(3), b(3);
    for (int& x : a) x = static_cast<int>(rng.Below(5));
    for (int k = 0; k < 3; ++k) b[k] = a[perm[k]];
    const MultiAgentStepResult s = base.StepIndices(a);
    const MultiAgentStepResult r = relabelled.StepIndices(b);
    EXPECT_NEAR(r.rewards(0), s.rewards(0), 1e-12) << "step " << t;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(r.info.at("individual_reward_" + std::to_string(k)),
                  s.info.at("individual_reward_" + std::to_string(perm[k])), 1e-12);
      const Eigen::VectorXd& o_new = r.observations[k];
      const Eigen::VectorXd& o_old = s.observations[perm[k]];
      EXPECT_LT((o_new.head(10) - o_old.head(10)).cwiseAbs().maxCoeff(), 1e-12);
      // The other-agent block: ascending old indices ≠ perm[k] vs ascending new indices ≠ k.
      std::vector<MpeVec2> others_new, others_old;
      for (int j = 0; j < 3; ++j)
        if (j != k) others_new.push_back(o_new.segment<2>(10 + 2 * (int)others_new.size()));
      for (int j = 0; j < 3; ++j)
        if (j != perm[k]) others_old.push_back(o_old.segment<2>(10 + 2 * (int)others_old.size()));
      auto less = [](const MpeVec2& p, const MpeVec2& q) { return p.x() < q.x(); };
      std::sort(others_new.begin(), others_new.end(), less);
      std::sort(others_old.begin(), others_old.end(), less);
      for (int j = 0; j < 2; ++j) EXPECT_LT((others_new[j] - others_old[j]).norm(), 1e-12);
    }
  }
}

// PettingZoo v3: rewards per agent, (1 − ρ)·g + ρ·ℓ_i, self excluded, and the spec's identity
// R_MAPPO = 2·Σ_i r_i^PZ(0.5) − N at the same positions.
TEST(MpeSimpleSpread, V3RewardMixAndMappoIdentity) {
  SimpleSpread mappo;
  const std::vector<MpeVec2> start = {MpeVec2(0, 0), MpeVec2(0.32, 0), MpeVec2(-0.5, -0.5)};
  const std::vector<MpeVec2> landmarks = {MpeVec2(0.1, 0.2), MpeVec2(0.3, 0.3), MpeVec2(-0.9, 0.4)};
  mappo.SetState(start, MpeZeros(3), landmarks);
  const MultiAgentStepResult m = mappo.StepIndices({1, 2, 0});  // 0 and 1 collide after it
  ASSERT_NEAR(m.info.at("individual_reward_0") - m.info.at("individual_reward_2"), -1.0, 1e-12);
  SimpleSpread v3 = MpeV3();
  v3.SetState(mappo.agent_positions(), MpeZeros(3), landmarks);  // at rest: no move on step 1
  const MultiAgentStepResult p = v3.StepIndices({0, 0, 0});
  EXPECT_NEAR((v3.agent_positions()[0] - mappo.agent_positions()[0]).norm(), 0.0, 1e-15);
  const double g = p.info.at("global_reward");
  EXPECT_EQ(p.info.at("local_reward_0"), -1.0);
  EXPECT_EQ(p.info.at("local_reward_1"), -1.0);
  EXPECT_EQ(p.info.at("local_reward_2"), 0.0);
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(p.rewards(i), g * 0.5 + p.info.at("local_reward_" + std::to_string(i)) * 0.5);
  EXPECT_NE(p.rewards(0), p.rewards(2));  // not shared
  EXPECT_NEAR(m.rewards(0), 2.0 * p.rewards.sum() - 3.0, 1e-12);
  EXPECT_NEAR(g, m.info.at("individual_reward_2") + 1.0, 1e-12);  // −D
}

TEST(MpeSimpleSpread, V3LandmarksUseTheFullSquareAndObservationsAreFloat32) {
  SimpleSpread mappo;
  SimpleSpread v3 = MpeV3();
  double max_landmark = 0.0;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    mappo.Reset(seed);
    const std::vector<Eigen::VectorXd> obs = v3.Reset(seed);
    for (int l = 0; l < 3; ++l) {
      EXPECT_LE(mappo.landmark_positions()[l].cwiseAbs().maxCoeff(), 0.8);
      max_landmark = std::max(max_landmark, v3.landmark_positions()[l].cwiseAbs().maxCoeff());
    }
    for (int k = 0; k < 18; ++k) EXPECT_EQ(obs[0](k), RoundToFloat32(obs[0](k)));
  }
  EXPECT_GT(max_landmark, 0.8);
}

TEST(MpeSimpleSpread, UnseededResetUsesSeedZeroThenContinues) {
  SimpleSpread a, b;
  a.Reset();
  b.Reset(0);
  EXPECT_EQ(a.agent_positions()[0], b.agent_positions()[0]);
  a.Reset();
  b.Reset();
  EXPECT_EQ(a.landmark_positions()[2], b.landmark_positions()[2]);
  SimpleSpread c;
  c.Reset(0);
  EXPECT_NE(c.agent_positions()[0], a.agent_positions()[0]);  // the stream moved on
}

TEST(MpeSimpleSpread, BadInputNamesTheField) {
  SimpleSpread env;
  env.Reset(0);
  const MpeVec2 before = env.agent_positions()[0];
  EXPECT_THROW(env.StepIndices({1, 2}), InvalidArgument);
  try {
    env.StepIndices({1, 5, 0});
    ADD_FAILURE() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("agent 1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("got 5"), std::string::npos) << e.what();
  }
  EXPECT_EQ(env.agent_positions()[0], before);
  EXPECT_EQ(env.current_step(), 0);
  EXPECT_THROW(env.Reset(4294967296ull), InvalidArgument);
  SimpleSpreadOptions options;
  options.num_agents = 0;
  EXPECT_THROW(SimpleSpread{options}, InvalidArgument);
  try {
    MakeMultiAgent("mpe/simple_spread_v3", {{"num_landmarks", 2.0}});
    ADD_FAILURE() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("num_landmarks"), std::string::npos) << e.what();
  }
  EXPECT_THROW(MakeMultiAgent("mpe/simple_spread", {{"local_ratio", 0.3}}), InvalidArgument);
  EXPECT_THROW(MakeMultiAgent("mpe/simple_spread_v3", {{"local_ratio", 1.5}}), InvalidArgument);
  EXPECT_THROW(MakeMultiAgent("mpe/nope"), InvalidArgument);
  // Coincident agents: the original divides by zero; here a SimulationError, state untouched.
  env.SetState({MpeVec2(0.1, 0.1), MpeVec2(0.1, 0.1), MpeVec2(0, 0)}, MpeZeros(3), MpeZeros(3));
  EXPECT_THROW(env.StepIndices({0, 0, 0}), SimulationError);
  EXPECT_EQ(env.agent_positions()[0], MpeVec2(0.1, 0.1));
}

TEST(MpeSimpleSpread, RegistryOptions) {
  const std::unique_ptr<MultiAgentEnv> env = MakeMultiAgent(
      "mpe/simple_spread", {{"num_agents", 4.0}, {"num_landmarks", 2.0}, {"episode_length", 10.0}});
  EXPECT_EQ(env->num_agents(), 4);
  EXPECT_EQ(env->observation_space(0).dim(), 4 + 4 + 12);
  EXPECT_EQ(env->horizon(), 10);
  const std::unique_ptr<MultiAgentEnv> v3 =
      MakeMultiAgent("mpe/simple_spread_v3", {{"num_agents", 5.0}, {"max_cycles", 7.0}});
  EXPECT_EQ(v3->observation_space(0).dim(), 4 + 10 + 16);
  EXPECT_EQ(v3->horizon(), 7);
  v3->Reset(3);
  const std::vector<Eigen::VectorXd> none(5, Eigen::VectorXd::Zero(1));
  for (int t = 1; t <= 7; ++t) EXPECT_EQ(v3->Step(none).truncated, t == 7);
}

// numpy's np.sum (pairwise) against a plain left-to-right loop where they must agree (n < 8) and
// against a pairwise sum computed by hand for n = 9.
TEST(MpeSimpleSpread, NumpySumOrder) {
  const std::vector<double> a = {0.1, 0.2, 0.3, 1e16, -1e16, 0.7, 0.11, 0.13, 1.0};
  double seq = 0.0;
  for (int i = 0; i < 5; ++i) seq += a[i];
  EXPECT_EQ(NumpySum(a.data(), 5), seq);
  const double pairwise = ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7])) + a[8];
  EXPECT_EQ(NumpySum(a.data(), 9), pairwise);
}

// Reset(seed) = np.random.seed(seed) then the scenario's draws, checked against numpy itself.
constexpr const char* kMpeNumpyScript = R"PY(
import sys
import numpy as np
out = []
for seed in (0, 1, 2, 123, 4294967295):
    np.random.seed(seed)
    for episode in range(3):
        for i in range(4):
            out.extend(repr(float(v)) for v in np.random.uniform(-1, +1, 2))
        for l in range(2):
            out.extend(repr(float(v)) for v in 0.8 * np.random.uniform(-1, +1, 2))
np.random.seed(99)
for n in range(1, 301):
    out.append(repr(float(np.sum(np.random.uniform(-3, 0, n)))))
with open(sys.argv[1], "w") as fh:
    fh.write("\n".join(out) + "\n")
)PY";

TEST(MpeSimpleSpread, ResetMatchesNumpySeedThenUniformDraws) {
  const ::mnemo::testing::NumpyScriptRun run =
      ::mnemo::testing::RunNumpyScript(kMpeNumpyScript, "mpe_numpy");
  if (!run.skip.empty()) MNEMO_SKIP_OR_FAIL(run.skip);
  ASSERT_TRUE(run.error.empty()) << run.error;
  std::vector<double> values;
  for (const std::string& line : run.lines) values.push_back(std::strtod(line.c_str(), nullptr));
  ASSERT_EQ(values.size(), 5u * 3u * 12u + 300u);
  SimpleSpreadOptions options;
  options.num_agents = 4;
  options.num_landmarks = 2;
  std::size_t k = 0;
  for (std::uint64_t seed : {0ull, 1ull, 2ull, 123ull, 4294967295ull}) {
    SimpleSpread env(options);
    for (int episode = 0; episode < 3; ++episode) {
      if (episode == 0)
        env.Reset(seed);
      else
        env.Reset();
      for (int i = 0; i < 4; ++i)
        for (int c = 0; c < 2; ++c)
          EXPECT_EQ(env.agent_positions()[i](c), values[k++]) << "seed " << seed << " agent " << i;
      for (int l = 0; l < 2; ++l)
        for (int c = 0; c < 2; ++c)
          EXPECT_EQ(env.landmark_positions()[l](c), values[k++]) << "seed " << seed;
    }
  }
  // np.sum's pairwise order (the shared reward of many agents), n = 1 … 300.
  minatar::NumpyRandomState draws(99);
  for (int n = 1; n <= 300; ++n) {
    std::vector<double> x(n);
    for (double& v : x) v = -3.0 + 3.0 * draws.RandomSample();
    EXPECT_EQ(NumpySum(x.data(), n), values[k++]) << "n = " << n;
  }
}

}  // namespace
}  // namespace mnemo::envs
