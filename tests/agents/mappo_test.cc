// agents/mappo: MAPPO's MLP variant against the defining properties of specs/mpe-mappo.md Part B —
// the networks' parameter counts and initial policy (§B2, §B12), ValueNorm's invariants (§B5), the
// closed form of the returns (§B4, §B12) and the whole-buffer advantage standardisation (§B6),
// the loss gradients (Huber + value clip, the clipped surrogate with entropy) against central
// differences, one update improving the surrogate, the per-iteration step counts (§B12), no
// allocation in an update, option errors, and save/load (the recurrent variant:
// mappo_recurrent_test.cc).
#include "agents/mappo/mappo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include "agents/mappo/networks.h"
#include "agents/mappo/value_norm.h"
#include "core/errors.h"
#include "core/rng.h"
#include "tests/agents/allocation_counting.h"
#include "tests/agents/mappo_fill.h"

namespace {

using mnemo::Rng;
using mnemo::agents::MAPPO;
using mnemo::agents::MappoBuffer;
using mnemo::agents::MAPPOOptions;
using mnemo::agents::ValueNorm;

// A small MAPPO: E envs × T steps × N agents, hidden h.
MAPPOOptions MappoTinyOptions(int envs, int steps, int hidden) {
  MAPPOOptions o = MAPPOOptions::Spread();
  o.n_rollout_threads = envs;
  o.episode_length = steps;
  o.hidden_size = hidden;
  return o;
}

// Fills a buffer as a rollout would: random observations (share_obs = the env's agents' obs
// concatenated), the policy's sampled actions and log-probs, the critic's values, random rewards.
void MappoFillRollout(MAPPO& mappo, MappoBuffer& buf, Rng& rng) {
  const int d = mappo.obs_dim();
  for (int t = 0; t <= buf.num_steps(); ++t) {
    ::mnemo::agents::testing::MappoFillObservations(buf, d, t, rng);
    auto obs = buf.obs(t);
    mappo.Values(buf.share_obs(t), buf.values(t));
    if (t < buf.num_steps()) {
      mappo.Act(buf.obs(t), rng, buf.actions(t), buf.log_probs(t));
      for (int c = 0; c < obs.cols(); ++c)
        buf.rewards(t)(0, c) = static_cast<float>(rng.Uniform(-3.0, -1.0));
    }
  }
  buf.masks(buf.num_steps()).setZero();  // the episode ends with the rollout
}

TEST(MappoNetworks, ParameterCountsAreTheSpreadSpecs) {
  Rng rng(1);
  EXPECT_EQ(MAPPOOptions::Spread().batch_size(3), 9600);  // 25 × 128 × 3 (§B7)
  // Spread's networks on fewer copies (the parameter counts do not depend on them)
  MAPPO m(18, 54, 5, 3, MappoTinyOptions(4, 25, 64), rng);
  EXPECT_EQ(m.actor().num_params(), 5993);
  EXPECT_EQ(m.critic().num_params(), 8109);
  EXPECT_EQ(m.batch_size(), 300);
  MAPPOOptions ippo = MappoTinyOptions(4, 25, 64);
  ippo.use_centralized_v = false;  // the critic on the agent's own 18-dim observation
  MAPPO i(18, 54, 5, 3, ippo, rng);
  EXPECT_EQ(i.critic().num_params(), 5993 - 325 + 65);
}

TEST(MappoNetworks, InitialPolicyIsNearlyUniformAndWeightsAreOrthogonal) {
  Rng rng(2);
  MAPPO m(18, 54, 5, 3, MappoTinyOptions(4, 25, 64), rng);
  Eigen::MatrixXf obs(18, 64);
  for (int c = 0; c < obs.cols(); ++c)
    for (int k = 0; k < 18; ++k) obs(k, c) = static_cast<float>(rng.Normal() * 2.0);
  const Eigen::MatrixXf logits = m.Logits(obs);
  // |z| <= 0.01 · ‖features‖, the features being LayerNorm outputs of norm √64 = 8 (§B12)
  EXPECT_LE(logits.cwiseAbs().maxCoeff(), 0.01f * 8.0f * 1.0001f);
  for (int c = 0; c < obs.cols(); ++c) {
    const Eigen::ArrayXd z = logits.col(c).cast<double>().array();
    const Eigen::ArrayXd p = (z - z.maxCoeff()).exp() / (z - z.maxCoeff()).exp().sum();
    EXPECT_NEAR(-(p * p.log()).sum(), std::log(5.0), 2e-3);
  }
  // the first hidden layer's 64×18 weight is W with WᵀW = (5/3)² I (orthogonal, tanh gain), bias 0
  const Eigen::Map<const Eigen::MatrixXf> w(m.actor().params().data() + 36, 64, 18);
  const Eigen::MatrixXd wtw = w.cast<double>().transpose() * w.cast<double>();
  EXPECT_LT((wtw - (25.0 / 9.0) * Eigen::MatrixXd::Identity(18, 18)).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_TRUE(m.actor().params().segment(36 + 64 * 18, 64).isZero());
  // the feature norm starts at γ = 1, β = 0
  EXPECT_TRUE(m.actor().params().segment(0, 18).isOnes());
  EXPECT_TRUE(m.actor().params().segment(18, 18).isZero());
}

TEST(MappoValueNorm, InvariantsOfTheRunningStatistics) {
  ValueNorm vn;
  // before any update: μ = 0, σ = 0.1 (the variance floor): de-normalise is × 0.1
  EXPECT_EQ(vn.mean(), 0.0f);
  EXPECT_FLOAT_EQ(vn.stddev(), 0.1f);
  EXPECT_FLOAT_EQ(vn.Denormalize(3.0f), 0.3f);
  // after the first update: μ = batch mean, σ² = max(batch variance, 0.01)
  Eigen::MatrixXf x(1, 4);
  x << -10.0f, -12.0f, -14.0f, -16.0f;  // mean −13, population variance 5
  vn.Update(x);
  EXPECT_NEAR(vn.mean(), -13.0f, 1e-3f);
  EXPECT_NEAR(vn.variance(), 5.0f, 5e-2f);  // s/w − μ² cancels in float: a few ulp of 169
  EXPECT_NEAR(vn.Normalize(vn.Denormalize(0.7f)), 0.7f, 1e-5f);
  // a constant batch: variance floored at 0.01
  ValueNorm c;
  c.Update(Eigen::MatrixXf::Constant(1, 3, 2.0f));
  EXPECT_NEAR(c.mean(), 2.0f, 1e-4f);
  EXPECT_FLOAT_EQ(c.variance(), 0.01f);
  // two updates: close to the average of the two batches' statistics (β ≈ 1)
  ValueNorm two;
  two.Update(Eigen::MatrixXf::Constant(1, 2, 1.0f));
  two.Update(Eigen::MatrixXf::Constant(1, 2, 3.0f));
  EXPECT_NEAR(two.mean(), 2.0f, 1e-3f);
  EXPECT_NEAR(two.variance(), 1.0f, 2e-3f);  // mean of x² = 5, minus 4
  EXPECT_EQ(two.updates(), 2);
  // save/load is bit-exact
  std::stringstream s;
  vn.Save(s);
  ValueNorm back;
  back.Load(s);
  EXPECT_EQ(back.running_mean(), vn.running_mean());
  EXPECT_EQ(back.running_mean_sq(), vn.running_mean_sq());
  EXPECT_EQ(back.debiasing_term(), vn.debiasing_term());
  EXPECT_THROW(ValueNorm(mnemo::agents::ValueNormOptions{1.0, 1e-5, 0.01}), mnemo::InvalidArgument);
}

TEST(MappoReturns, ConstantRewardsAndZeroValuesFollowTheClosedForm) {
  Rng rng(3);
  MAPPOOptions o = MappoTinyOptions(2, 25, 8);
  MAPPO m(4, 12, 5, 3, o, rng);
  MappoBuffer buf = m.MakeBuffer();
  for (int t = 0; t < 25; ++t) buf.rewards(t).setConstant(-1.0f);
  buf.values(0).setZero();
  buf.masks(25).setZero();  // the episode's end is terminal (§B4)
  m.ComputeReturnsAndAdvantages(buf);
  // ret_t = c (1 − 0.9405^{25−t}) / 0.0595 with c = −1, γλ = 0.9405 (§B12)
  for (int t = 0; t < 25; ++t)
    for (int c = 0; c < buf.columns_per_step(); ++c)
      EXPECT_NEAR(buf.returns()(0, t * buf.columns_per_step() + c),
                  -(1.0 - std::pow(0.9405, 25 - t)) / 0.0595, 2e-5)
          << t;
  EXPECT_NEAR(buf.returns()(0, 24 * 6), -1.0, 1e-6);
  EXPECT_NEAR(buf.returns()(0, 23 * 6), -1.9405, 1e-5);
  EXPECT_NEAR(buf.returns()(0, 0), -13.1805, 1e-3);
  // all advantages equal per step and standardised over the whole buffer: mean 0, std 1
  const Eigen::ArrayXf a = buf.advantages().row(0).array();
  EXPECT_NEAR(a.mean(), 0.0f, 1e-5f);
  EXPECT_NEAR(std::sqrt((a - a.mean()).square().mean()), 1.0f, 1e-4f);
}

TEST(MappoReturns, ValuesAreDenormalisedAndMasksCutEpisodes) {
  Rng rng(4);
  MAPPO m(4, 12, 5, 3, MappoTinyOptions(1, 3, 8), rng);
  MappoBuffer buf = m.MakeBuffer();
  const int c = buf.columns_per_step();
  buf.values(0).setConstant(1.0f);  // normalised 1 → dn = 0.1 before any ValueNorm update
  buf.values(1).setConstant(1.0f);
  buf.values(2).setConstant(1.0f);
  buf.values(3).setConstant(1.0f);
  buf.rewards(0).setConstant(-2.0f);
  buf.rewards(1).setConstant(-3.0f);
  buf.rewards(2).setConstant(-4.0f);
  buf.masks(2).setZero();  // an episode ended on step 1: t = 1 does not see t = 2
  buf.masks(3).setOnes();  // bootstrapped from V[3]
  m.ComputeReturnsAndAdvantages(buf);
  const double g = 0.99, gl = 0.99 * 0.95, v = 0.1;
  const double d2 = -4.0 + g * v - v, r2 = d2 + v;            // t = 2
  const double d1 = -3.0 + 0.0 - v, r1 = d1 + v;              // t = 1, mask[2] = 0
  const double d0 = -2.0 + g * v - v, r0 = d0 + gl * d1 + v;  // t = 0
  EXPECT_NEAR(buf.returns()(0, 2 * c), r2, 1e-6);
  EXPECT_NEAR(buf.returns()(0, c), r1, 1e-6);
  EXPECT_NEAR(buf.returns()(0, 0), r0, 1e-6);
}

// The tiny MAPPO of the gradient tests: 2 envs × 2 steps × 2 agents, hidden 6, with a rollout.
struct MappoGradientFixture {
  MAPPOOptions options;
  Rng rng{7};
  MAPPO mappo;
  MappoBuffer buf;
  std::vector<int> all;
  explicit MappoGradientFixture(MAPPOOptions o)
      : options(o), mappo(3, 6, 4, 2, o, rng), buf(mappo.MakeBuffer()) {
    MappoFillRollout(mappo, buf, rng);
    mappo.ComputeReturnsAndAdvantages(buf);
    all.resize(static_cast<std::size_t>(buf.size()));
    std::iota(all.begin(), all.end(), 0);
  }
};

TEST(MappoLosses, HuberAndValueClipGradientMatchesCentralDifferences) {
  MAPPOOptions o = MappoTinyOptions(2, 2, 6);
  o.huber_delta = 0.5;  // so that some errors lie beyond δ
  MappoGradientFixture f(o);
  // V_old: the current values shifted by ±0.5 on even columns (outside the clip 0.2) and ±0.05 on
  // odd ones (inside); targets spread over [−2, 2] so that both Huber pieces occur
  Eigen::MatrixXf v_now(1, f.buf.size());
  f.mappo.Values(f.buf.share_obs().leftCols(f.buf.size()), v_now);
  const int m = f.buf.size();
  for (int t = 0; t < 2; ++t)
    for (int c = 0; c < f.buf.columns_per_step(); ++c) {
      const int j = t * f.buf.columns_per_step() + c;
      f.buf.values(t)(0, c) = v_now(0, j) + ((j % 2 == 0) ? 0.5f : 0.05f) * (j % 4 < 2 ? 1 : -1);
    }
  Eigen::MatrixXf y(1, m);
  for (int j = 0; j < m; ++j) y(0, j) = -2.0f + 4.0f * static_cast<float>(j) / (m - 1);
  f.mappo.ComputeMinibatchGradients(f.buf, f.all, y, nullptr, 0, 0);
  const Eigen::VectorXf grad = f.mappo.critic().grads();
  auto loss = [&]() {
    return f.mappo.ComputeMinibatchGradients(f.buf, f.all, y, nullptr, 0, 0).value_loss;
  };
  const float h = 2e-3f;
  int checked = 0;
  for (Eigen::Index p = 0; p < f.mappo.critic().num_params(); p += 7) {
    const float saved = f.mappo.critic().params()[p];
    f.mappo.critic().params()[p] = saved + h;
    const double up = loss();
    f.mappo.critic().params()[p] = saved - h;
    const double down = loss();
    f.mappo.critic().params()[p] = saved;
    const double fd = (up - down) / (2.0 * h);
    EXPECT_NEAR(grad[p], fd, 2e-3 + 2e-2 * std::abs(fd)) << "critic parameter " << p;
    ++checked;
  }
  EXPECT_GT(checked, 10);
  EXPECT_GT(grad.norm(), 0.0f);
}

TEST(MappoLosses, SurrogateAndEntropyGradientMatchesCentralDifferences) {
  MAPPOOptions o = MappoTinyOptions(2, 2, 6);
  o.entropy_coef = 0.1;  // large enough to matter
  MappoGradientFixture f(o);
  // old log-probs moved off the current ones so that some ratios leave the clip band
  Eigen::MatrixXf lp = f.buf.log_probs();
  for (int t = 0; t < 2; ++t)
    for (int c = 0; c < f.buf.columns_per_step(); ++c) {
      const int j = t * f.buf.columns_per_step() + c;
      f.buf.log_probs(t)(0, c) = lp(0, j) + (j % 3 == 0 ? 0.4f : j % 3 == 1 ? -0.4f : 0.03f);
    }
  const Eigen::MatrixXf y = Eigen::MatrixXf::Zero(1, f.buf.size());
  f.mappo.ComputeMinibatchGradients(f.buf, f.all, y, nullptr, 0, 0);
  const Eigen::VectorXf grad = f.mappo.actor().grads();
  auto loss = [&]() {
    const auto r = f.mappo.ComputeMinibatchGradients(f.buf, f.all, y, nullptr, 0, 0);
    return r.policy_loss - o.entropy_coef * r.entropy;
  };
  const float h = 2e-3f;
  for (Eigen::Index p = 0; p < f.mappo.actor().num_params(); p += 5) {
    const float saved = f.mappo.actor().params()[p];
    f.mappo.actor().params()[p] = saved + h;
    const double up = loss();
    f.mappo.actor().params()[p] = saved - h;
    const double down = loss();
    f.mappo.actor().params()[p] = saved;
    const double fd = (up - down) / (2.0 * h);
    EXPECT_NEAR(grad[p], fd, 2e-3 + 2e-2 * std::abs(fd)) << "actor parameter " << p;
  }
  EXPECT_GT(grad.norm(), 0.0f);
}

TEST(MappoUpdate, OneUpdateImprovesTheSurrogate) {
  MAPPOOptions o = MappoTinyOptions(8, 5, 16);
  o.entropy_coef = 0.0;
  Rng rng(8);
  MAPPO m(3, 9, 5, 3, o, rng);
  MappoBuffer buf = m.MakeBuffer();
  MappoFillRollout(m, buf, rng);
  // L_π at θ_old is −mean(A) = 0 (ρ = 1, A standardised); after the update it is below 0
  std::vector<int> all(static_cast<std::size_t>(buf.size()));
  std::iota(all.begin(), all.end(), 0);
  const Eigen::MatrixXf y = Eigen::MatrixXf::Zero(1, buf.size());
  m.ComputeReturnsAndAdvantages(buf);
  const double before = m.ComputeMinibatchGradients(buf, all, y, nullptr, 0, 0).policy_loss;
  EXPECT_NEAR(before, 0.0, 1e-5);
  const auto stats = m.Update(buf, rng);
  const double after = m.ComputeMinibatchGradients(buf, all, y, nullptr, 0, 0).policy_loss;
  EXPECT_LT(after, before - 0.01) << "update " << stats.update;
}

TEST(MappoUpdate, OneIterationTakesTenActorTenCriticStepsAndTenValueNormUpdates) {
  Rng rng(9);
  MAPPO m(3, 9, 5, 3, MappoTinyOptions(4, 5, 8), rng);  // ppo_epoch 10, one mini-batch
  MappoBuffer buf = m.MakeBuffer();
  MappoFillRollout(m, buf, rng);
  const auto s = m.Update(buf, rng);
  EXPECT_EQ(s.actor_steps, 10);
  EXPECT_EQ(s.critic_steps, 10);
  EXPECT_EQ(s.value_norm_updates, 10);
  EXPECT_EQ(m.actor_optimizer().step_count(), 10);
  EXPECT_EQ(m.critic_optimizer().step_count(), 10);
  EXPECT_EQ(m.value_norm().updates(), 10);
  // two mini-batches: twice as many of each
  MAPPOOptions two = MappoTinyOptions(4, 5, 8);
  two.num_mini_batch = 2;
  MAPPO m2(3, 9, 5, 3, two, rng);
  MappoBuffer b2 = m2.MakeBuffer();
  MappoFillRollout(m2, b2, rng);
  m2.Update(b2, rng);
  EXPECT_EQ(m2.actor_optimizer().step_count(), 20);
  EXPECT_EQ(m2.critic_optimizer().step_count(), 20);
  EXPECT_EQ(m2.value_norm().updates(), 20);
}

TEST(MappoUpdate, CriticValuesOfOneEnvsAgentsAreEqual) {
  Rng rng(10);
  MAPPO m(3, 9, 5, 3, MappoTinyOptions(4, 2, 8), rng);
  MappoBuffer buf = m.MakeBuffer();
  MappoFillRollout(m, buf, rng);  // share_obs is the same column for an env's 3 agents
  for (int t = 0; t < 2; ++t)
    for (int e = 0; e < 4; ++e)
      for (int i = 1; i < 3; ++i) EXPECT_EQ(buf.values(t)(0, e * 3 + i), buf.values(t)(0, e * 3));
}

TEST(MappoUpdate, UpdateDoesNotAllocateAfterWarmUp) {
  if (!mnemo::testing::kAllocationCountingAvailable) GTEST_SKIP() << "no allocation hooks here";
  Rng rng(11);
  MAPPO m(3, 9, 5, 3, MappoTinyOptions(4, 5, 8), rng);
  MappoBuffer buf = m.MakeBuffer();
  MappoFillRollout(m, buf, rng);
  m.Update(buf, rng);  // warm-up
  Eigen::MatrixXf a(1, 12), lp(1, 12), v(1, 12);
  const long n = mnemo::testing::CountAllocations([&] {
    m.Update(buf, rng);
    m.Act(buf.obs(0), rng, a, lp);
    m.Values(buf.share_obs(0), v);
    m.ActDeterministic(buf.obs(0), a);
  });
  EXPECT_EQ(n, 0);
}

TEST(MappoOptions, BadValuesAreRefusedNamingTheField) {
  MAPPOOptions bad = MAPPOOptions::Spread();
  bad.clip_param = 0.0;
  EXPECT_THROW(bad.Validate(), mnemo::InvalidArgument);
  MAPPOOptions mb = MappoTinyOptions(2, 5, 8);
  mb.num_mini_batch = 4;  // 2 × 5 × 3 = 30 rows: 4 does not divide them
  Rng rng(1);
  try {
    MAPPO m(3, 9, 5, 3, mb, rng);
    FAIL() << "num_mini_batch 4 accepted";
  } catch (const mnemo::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("mappo.num_mini_batch"), std::string::npos) << e.what();
  }
}

TEST(MappoUpdate, SaveLoadRoundTripIsBitExact) {
  Rng rng(12);
  MAPPO m(3, 9, 5, 3, MappoTinyOptions(2, 3, 8), rng);
  MappoBuffer buf = m.MakeBuffer();
  MappoFillRollout(m, buf, rng);
  m.Update(buf, rng);
  std::stringstream s;
  m.Save(s);
  Rng other(99);
  MAPPO back(3, 9, 5, 3, MappoTinyOptions(2, 3, 8), other);
  back.Load(s);
  EXPECT_EQ(back.actor().params(), m.actor().params());
  EXPECT_EQ(back.critic().params(), m.critic().params());
  EXPECT_EQ(back.num_updates(), 1);
  EXPECT_EQ(back.value_norm().running_mean(), m.value_norm().running_mean());
  // the next update from the same state gives the same bits
  Rng r1(5), r2(5);
  MappoBuffer b1 = buf, b2 = buf;
  m.Update(b1, r1);
  back.Update(b2, r2);
  EXPECT_EQ(back.actor().params(), m.actor().params());
  // a different architecture is refused
  std::stringstream s2;
  m.Save(s2);
  MAPPO wide(3, 9, 5, 3, MappoTinyOptions(2, 3, 16), other);
  EXPECT_THROW(wide.Load(s2), mnemo::InvalidArgument);
}

}  // namespace
