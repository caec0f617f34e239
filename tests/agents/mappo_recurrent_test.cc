// agents/mappo, the recurrent variant (rmappo; specs/mpe-mappo.md B2, B3, B7, B12): the networks'
// parameter counts (B2: actor 31,081, critic 33,197) and initialisation, the mask reset of the
// carried state, the chunk forward of a whole rollout reproducing the per-step acting outputs
// from the stored initial states, the loss gradients through the GRU and its LayerNorm against
// central differences, B12's chunk count and step counts, the option errors, no allocation after
// warm-up and save/load.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include "agents/mappo/chunks.h"
#include "agents/mappo/mappo.h"
#include "agents/ppo/categorical_policy.h"
#include "core/errors.h"
#include "core/rng.h"
#include "tests/agents/allocation_counting.h"
#include "tests/agents/mappo_fill.h"
#include "tests/support/testing.h"

namespace {

using mnemo::Rng;
using mnemo::agents::MAPPO;
using mnemo::agents::MappoBuffer;
using mnemo::agents::MAPPOOptions;
using mnemo::testing::ExpectThrowsNaming;

// A small rmappo: E envs × T steps, hidden h, chunks of L.
MAPPOOptions RmappoOptions(int envs, int steps, int hidden, int chunk) {
  MAPPOOptions o = MAPPOOptions::Spread();
  o.recurrent = true;
  o.n_rollout_threads = envs;
  o.episode_length = steps;
  o.hidden_size = hidden;
  o.data_chunk_length = chunk;
  return o;
}

// A rollout as the trainer makes it: random observations (share_obs = the env's agents' obs
// concatenated), actions sampled by the recurrent actor at T = 1 from the stored states and
// masks, the critic's values likewise, the new states stored in the next slot; episodes of env e
// end after step `end_step` when (t + e) % 3 == 2, where the next slot's mask is 0 and its states
// are zeroed (B3). mask[0] and the states of slot 0 are what the caller left there.
void RmappoFillRollout(MAPPO& mappo, MappoBuffer& buf, Rng& rng) {
  const int n = buf.num_agents(), e = buf.num_envs(), d = mappo.obs_dim();
  for (int t = 0; t <= buf.num_steps(); ++t) {
    ::mnemo::agents::testing::MappoFillObservations(buf, d, t, rng);
    auto obs = buf.obs(t);
    if (t == buf.num_steps()) {
      Eigen::MatrixXf none(mappo.hidden_size(), 0);
      mappo.Values(buf.share_obs(t), buf.critic_hidden(t), buf.masks(t), buf.values(t), none);
      break;
    }
    mappo.Act(buf.obs(t), buf.actor_hidden(t), buf.masks(t), rng, buf.actions(t), buf.log_probs(t),
              buf.actor_hidden(t + 1));
    mappo.Values(buf.share_obs(t), buf.critic_hidden(t), buf.masks(t), buf.values(t),
                 buf.critic_hidden(t + 1));
    for (int c = 0; c < obs.cols(); ++c)
      buf.rewards(t)(0, c) = static_cast<float>(rng.Uniform(-3.0, -1.0));
    for (int env = 0; env < e; ++env) {
      const bool done = (t + env) % 3 == 2;
      buf.masks(t + 1).middleCols(env * n, n).setConstant(done ? 0.0f : 1.0f);
      if (done) {
        buf.actor_hidden(t + 1).middleCols(env * n, n).setZero();
        buf.critic_hidden(t + 1).middleCols(env * n, n).setZero();
      }
    }
  }
}

// Slot 0 as from the second iteration on: a fresh episode (mask 0) with some leftover state.
void RmappoFreshSlotZero(MappoBuffer& buf, Rng& rng) {
  buf.masks(0).setZero();
  for (auto hs : {buf.actor_hidden(0), buf.critic_hidden(0)})
    for (Eigen::Index j = 0; j < hs.size(); ++j) hs.data()[j] = static_cast<float>(rng.Normal());
}

TEST(RmappoNetworks, ParameterCountsAreTheSpreadSpecs) {
  Rng rng(1);
  MAPPO m(18, 54, 5, 3, RmappoOptions(1, 10, 64, 10), rng);
  EXPECT_EQ(m.actor().num_params(), 31081);  // B2
  EXPECT_EQ(m.critic().num_params(), 33197);
  EXPECT_TRUE(m.actor().recurrent());
  // = the MLP's counts + GRU(64 → 64) 24,960 + LayerNorm(64) 128
  EXPECT_EQ(m.actor().num_params(), 5993 + 24960 + 128);
}

TEST(RmappoNetworks, InitIsOrthogonalGruAndANearlyUniformPolicy) {
  Rng rng(2);
  MAPPO m(18, 54, 5, 3, RmappoOptions(1, 10, 64, 10), rng);
  // the GRU follows the base (5,993 − 325 head parameters): weight_ih 192×64 with
  // WᵀW = I (one orthogonal matrix, gain 1), then weight_hh likewise, then zero biases
  const Eigen::Index gru = 5993 - 325;
  const auto& p = m.actor().params();
  for (int k = 0; k < 2; ++k) {
    const Eigen::Map<const Eigen::MatrixXf> w(p.data() + gru + k * 192 * 64, 192, 64);
    const Eigen::MatrixXd wtw = w.cast<double>().transpose() * w.cast<double>();
    EXPECT_LT((wtw - Eigen::MatrixXd::Identity(64, 64)).cwiseAbs().maxCoeff(), 1e-4) << k;
  }
  EXPECT_TRUE(p.segment(gru + 2 * 192 * 64, 2 * 192).isZero());
  // rnn.norm γ = 1, β = 0
  EXPECT_TRUE(p.segment(gru + 24960, 64).isOnes());
  EXPECT_TRUE(p.segment(gru + 24960 + 64, 64).isZero());
  // entropy ≈ ln 5 from any state (B12)
  Eigen::MatrixXf obs(18, 32), hidden(64, 32), act(1, 32), lp(1, 32);
  for (Eigen::Index j = 0; j < obs.size(); ++j) obs.data()[j] = static_cast<float>(rng.Normal());
  for (Eigen::Index j = 0; j < hidden.size(); ++j)
    hidden.data()[j] = static_cast<float>(rng.Uniform(-1.0, 1.0));
  const Eigen::MatrixXf masks = Eigen::MatrixXf::Ones(1, 32);
  Eigen::MatrixXf none(64, 0);
  m.Act(obs, hidden, masks, rng, act, lp, none);
  for (int j = 0; j < 32; ++j) EXPECT_NEAR(lp(0, j), -std::log(5.0), 0.05) << j;
}

TEST(RmappoRollout, AZeroMaskResetsTheCarriedState) {
  Rng rng(3);
  MAPPO m(4, 12, 5, 3, RmappoOptions(2, 5, 8, 5), rng);
  Eigen::MatrixXf obs(4, 6), h(8, 6), zero = Eigen::MatrixXf::Zero(8, 6);
  for (Eigen::Index j = 0; j < obs.size(); ++j) obs.data()[j] = static_cast<float>(rng.Normal());
  for (Eigen::Index j = 0; j < h.size(); ++j) h.data()[j] = static_cast<float>(rng.Normal());
  const Eigen::MatrixXf ones = Eigen::MatrixXf::Ones(1, 6), zeros = Eigen::MatrixXf::Zero(1, 6);
  Eigen::MatrixXf a(1, 6), lp(1, 6), next_masked(8, 6), next_zero(8, 6), next_carried(8, 6);
  Eigen::MatrixXf v_masked(1, 6), v_zero(1, 6), v_carried(1, 6), nv(8, 0);
  // mask 0 with a state = mask 1 with the zero state; mask 1 with the state differs
  Rng r1(9), r2(9), r3(9);
  Eigen::MatrixXf lp_masked(1, 6), lp_zero(1, 6), lp_carried(1, 6);
  m.Act(obs, h, zeros, r1, a, lp_masked, next_masked);
  m.Act(obs, zero, ones, r2, a, lp_zero, next_zero);
  m.Act(obs, h, ones, r3, a, lp_carried, next_carried);
  EXPECT_EQ(next_masked, next_zero);
  EXPECT_NE(next_masked, next_carried);
  EXPECT_EQ(lp_masked, lp_zero);
  m.Values(obs.replicate(3, 1), h, zeros, v_masked, nv);
  m.Values(obs.replicate(3, 1), zero, ones, v_zero, nv);
  m.Values(obs.replicate(3, 1), h, ones, v_carried, nv);
  EXPECT_EQ(v_masked, v_zero);
  EXPECT_NE(v_masked, v_carried);
  // next_hidden may be the state itself: the state carried in place
  Eigen::MatrixXf in_place = h;
  m.ActDeterministic(obs, in_place, ones, a, in_place);
  EXPECT_EQ(in_place, next_carried);
}

// The chunk forward over the whole rollout, from the stored initial states with the stored
// masks, gives the rollout's own per-step log-probs and values (B7: the reason for storing them).
TEST(RmappoRollout, ChunkForwardReproducesThePerStepActingOutputs) {
  Rng rng(4);
  // 3 envs × 5 steps × 3 agents = 45 steps in chunks of 3: chunks span sequence boundaries
  MAPPO m(4, 12, 5, 3, RmappoOptions(3, 5, 8, 3), rng);
  MappoBuffer buf = m.MakeBuffer();
  RmappoFreshSlotZero(buf, rng);
  RmappoFillRollout(m, buf, rng);
  const mnemo::agents::ChunkLayout& layout = m.chunk_layout();
  ASSERT_EQ(layout.num_chunks(), 15);
  std::vector<int> chunks(15);
  std::iota(chunks.begin(), chunks.end(), 0);
  const Eigen::Index k = 15, l = 3, cols = k * l;
  Eigen::MatrixXf x(4, cols), cin(12, cols), acts(1, cols), h0a(8, k), h0c(8, k), masks(l, k);
  mnemo::agents::GatherChunkSteps(layout, chunks, buf.obs(), x);
  mnemo::agents::GatherChunkSteps(layout, chunks, buf.share_obs(), cin);
  mnemo::agents::GatherChunkSteps(layout, chunks, buf.actions(), acts);
  mnemo::agents::GatherChunkInitialStates(layout, chunks, buf.actor_hidden(), h0a);
  mnemo::agents::GatherChunkInitialStates(layout, chunks, buf.critic_hidden(), h0c);
  mnemo::agents::GatherChunkMasks(layout, chunks, buf.masks(), masks);
  const Eigen::MatrixXf logits = m.actor().Forward(x, h0a, masks);
  Eigen::MatrixXf log_softmax(5, cols), logp(1, cols);
  mnemo::agents::CategoricalLogSoftmax(logits, log_softmax);
  mnemo::agents::CategoricalLogProb(log_softmax, acts, logp, "actions");
  const Eigen::MatrixXf values = m.critic().Forward(cin, h0c, masks);
  int crossing = 0;
  for (Eigen::Index c = 0; c < k; ++c)
    for (Eigen::Index s = 0; s < l; ++s) {
      const Eigen::Index col = layout.RolloutColumn(layout.FlatStart(c) + s);
      EXPECT_NEAR(logp(0, s * k + c), buf.log_probs()(0, col), 2e-6) << c << "," << s;
      EXPECT_NEAR(values(0, s * k + c), buf.values()(0, col), 2e-6) << c << "," << s;
      if (s > 0 && layout.StepOfChunk(c, static_cast<int>(s)).time == 0) ++crossing;
    }
  EXPECT_GT(crossing, 0);  // some chunks do span two sequences
  // RolloutLogits (Mnemo-π's old policy): one step from every stored state, the same log-probs
  const Eigen::MatrixXf rollout_logits = m.RolloutLogits(buf);
  Eigen::MatrixXf rls(5, buf.size()), rlp(1, buf.size());
  mnemo::agents::CategoricalLogSoftmax(rollout_logits, rls);
  mnemo::agents::CategoricalLogProb(rls, buf.actions(), rlp, "actions");
  for (int j = 0; j < buf.size(); ++j) EXPECT_NEAR(rlp(0, j), buf.log_probs()(0, j), 2e-6) << j;
  // ... and so the update's first ratio is 1 (ρ = exp(log π_θ − log π_θold) at θ = θold)
  m.ComputeReturnsAndAdvantages(buf);
  const auto r =
      m.ComputeMinibatchGradients(buf, chunks, Eigen::MatrixXf::Zero(1, cols), nullptr, 0, 0);
  EXPECT_NEAR(r.ratio, 1.0, 1e-6);
  EXPECT_EQ(r.clipfrac, 0.0);
}

// The tiny rmappo of the gradient tests: 2 envs × 3 steps × 2 agents (12 steps, 6 chunks of 2
// that cross sequence boundaries), hidden 6, a rollout with resets and nonzero stored states.
struct RmappoGradientFixture {
  Rng rng{7};
  MAPPO mappo;
  MappoBuffer buf;
  std::vector<int> chunks;
  explicit RmappoGradientFixture(const MAPPOOptions& o)
      : mappo(3, 6, 4, 2, o, rng), buf(mappo.MakeBuffer()) {
    // mask[0] = 1 with random states: the first-iteration case, where the states enter
    for (auto hs : {buf.actor_hidden(0), buf.critic_hidden(0)})
      for (Eigen::Index j = 0; j < hs.size(); ++j)
        hs.data()[j] = static_cast<float>(rng.Uniform(-1.0, 1.0));
    RmappoFillRollout(mappo, buf, rng);
    mappo.ComputeReturnsAndAdvantages(buf);
    chunks.resize(static_cast<std::size_t>(mappo.chunk_layout().num_chunks()));
    std::iota(chunks.begin(), chunks.end(), 0);
  }
};

template <class Loss>
void RmappoExpectGradientNear(Eigen::Map<Eigen::VectorXf> params,
                              const Eigen::VectorXf& grad,
                              Loss loss,
                              int stride,
                              const char* what) {
  const float h = 2e-3f;
  int checked = 0;
  for (Eigen::Index p = 0; p < params.size(); p += stride) {
    const float saved = params[p];
    params[p] = saved + h;
    const double up = loss();
    params[p] = saved - h;
    const double down = loss();
    params[p] = saved;
    const double fd = (up - down) / (2.0 * h);
    EXPECT_NEAR(grad[p], fd, 2e-3 + 2e-2 * std::abs(fd)) << what << " parameter " << p;
    ++checked;
  }
  EXPECT_GT(checked, 20);
  EXPECT_GT(grad.norm(), 0.0f);
}

TEST(RmappoLosses, SurrogateAndEntropyGradientThroughTheGruMatchesCentralDifferences) {
  MAPPOOptions o = RmappoOptions(2, 3, 6, 2);
  o.entropy_coef = 0.1;
  RmappoGradientFixture f(o);
  // old log-probs moved off so that some ratios leave the clip band
  for (int t = 0; t < 3; ++t)
    for (int c = 0; c < f.buf.columns_per_step(); ++c) {
      const int j = t * f.buf.columns_per_step() + c;
      f.buf.log_probs(t)(0, c) += j % 3 == 0 ? 0.4f : j % 3 == 1 ? -0.4f : 0.03f;
    }
  const Eigen::MatrixXf y = Eigen::MatrixXf::Zero(1, f.buf.size());
  f.mappo.ComputeMinibatchGradients(f.buf, f.chunks, y, nullptr, 0, 0);
  const Eigen::VectorXf grad = f.mappo.actor().grads();
  auto loss = [&]() {
    const auto r = f.mappo.ComputeMinibatchGradients(f.buf, f.chunks, y, nullptr, 0, 0);
    return r.policy_loss - o.entropy_coef * r.entropy;
  };
  RmappoExpectGradientNear(f.mappo.actor().params(), grad, loss, 3, "actor");
  // the GRU's own parameters got gradient (weight_hh: the state carried inside the chunks)
  const Eigen::Index gru = f.mappo.actor().num_params() - 4 * 6 - 4 - 2 * 6 - (18 * 6 * 2 + 36);
  EXPECT_GT(grad.segment(gru + 18 * 6, 18 * 6).norm(), 0.0f);
}

TEST(RmappoLosses, ValueLossGradientThroughTheGruMatchesCentralDifferences) {
  MAPPOOptions o = RmappoOptions(2, 3, 6, 2);
  o.huber_delta = 0.5;  // both Huber pieces
  RmappoGradientFixture f(o);
  const int m = f.buf.size();
  // V_old off the current values by ±0.5 (outside the clip) or ±0.05 (inside)
  for (int t = 0; t < 3; ++t)
    for (int c = 0; c < f.buf.columns_per_step(); ++c) {
      const int j = t * f.buf.columns_per_step() + c;
      f.buf.values(t)(0, c) += ((j % 2 == 0) ? 0.5f : 0.05f) * (j % 4 < 2 ? 1.0f : -1.0f);
    }
  Eigen::MatrixXf y(1, m);
  for (int j = 0; j < m; ++j) y(0, j) = -2.0f + 4.0f * static_cast<float>(j) / (m - 1);
  f.mappo.ComputeMinibatchGradients(f.buf, f.chunks, y, nullptr, 0, 0);
  const Eigen::VectorXf grad = f.mappo.critic().grads();
  auto loss = [&]() {
    return f.mappo.ComputeMinibatchGradients(f.buf, f.chunks, y, nullptr, 0, 0).value_loss;
  };
  RmappoExpectGradientNear(f.mappo.critic().params(), grad, loss, 3, "critic");
}

TEST(RmappoUpdate, SpreadIterationHas960ChunksAndTenStepsOfEach) {
  Rng rng(5);
  MAPPOOptions spread = MAPPOOptions::Spread();
  spread.recurrent = true;
  spread.hidden_size = 2;  // the chunk count does not depend on the networks' size
  spread.layer_n = 0;
  MAPPO s(18, 54, 5, 3, spread, rng);
  EXPECT_EQ(s.chunk_layout().num_chunks(), 960);  // B12
  EXPECT_EQ(s.chunks_per_minibatch(), 960);       // num_mini_batch 1
  EXPECT_EQ(s.minibatch_size(), 9600);
  // a small one's update: 10 actor, 10 critic steps, 10 ValueNorm updates (ppo_epoch 10, B12)
  MAPPO m(3, 9, 5, 3, RmappoOptions(2, 5, 8, 5), rng);
  MappoBuffer buf = m.MakeBuffer();
  RmappoFillRollout(m, buf, rng);
  const auto st = m.Update(buf, rng);
  EXPECT_EQ(st.actor_steps, 10);
  EXPECT_EQ(st.critic_steps, 10);
  EXPECT_EQ(st.value_norm_updates, 10);
  EXPECT_EQ(m.actor_optimizer().step_count(), 10);
  // two mini-batches of 3 chunks each (30 steps / 5 = 6 chunks)
  MAPPOOptions two = RmappoOptions(2, 5, 8, 5);
  two.num_mini_batch = 2;
  MAPPO m2(3, 9, 5, 3, two, rng);
  EXPECT_EQ(m2.chunks_per_minibatch(), 3);
  MappoBuffer b2 = m2.MakeBuffer();
  RmappoFillRollout(m2, b2, rng);
  m2.Update(b2, rng);
  EXPECT_EQ(m2.critic_optimizer().step_count(), 20);
}

TEST(RmappoOptions, DataChunkLengthAndVariantMismatchesAreRefusedNamingTheField) {
  MAPPOOptions ok = RmappoOptions(2, 5, 8, 10);
  EXPECT_NO_THROW(ok.Validate());  // recurrent is accepted now
  MAPPOOptions zero = ok;
  zero.data_chunk_length = 0;
  ExpectThrowsNaming([&] { zero.Validate(); }, "mappo.data_chunk_length", "0");
  Rng rng(6);
  MAPPOOptions seven = ok;
  seven.data_chunk_length = 7;  // 2 × 5 × 3 = 30 steps
  ExpectThrowsNaming([&] { MAPPO m(3, 9, 5, 3, seven, rng); }, "mappo.data_chunk_length", "7");
  MAPPOOptions many = RmappoOptions(2, 5, 8, 10);  // 3 chunks
  many.num_mini_batch = 5;
  ExpectThrowsNaming([&] { MAPPO m(3, 9, 5, 3, many, rng); }, "mappo.num_mini_batch", "5");
  // the variants' entry points do not mix
  MAPPO rec(3, 9, 5, 3, ok, rng);
  MAPPOOptions mlp_options = ok;
  mlp_options.recurrent = false;
  MAPPO mlp(3, 9, 5, 3, mlp_options, rng);
  Eigen::MatrixXf obs = Eigen::MatrixXf::Zero(3, 2), h = Eigen::MatrixXf::Zero(8, 2);
  Eigen::MatrixXf masks = Eigen::MatrixXf::Ones(1, 2), a(1, 2), lp(1, 2), none(8, 0);
  ExpectThrowsNaming([&] { rec.actor().Forward(obs); }, "mappo.network.recurrent");
  ExpectThrowsNaming([&] { mlp.Act(obs, h, masks, rng, a, lp, none); }, "mappo.recurrent");
  Eigen::MatrixXf bad_h = Eigen::MatrixXf::Zero(7, 2);
  ExpectThrowsNaming([&] { rec.Act(obs, bad_h, masks, rng, a, lp, none); }, "mappo.act");
  // an MLP checkpoint does not load into the recurrent agent
  std::stringstream s;
  mlp.Save(s);
  EXPECT_THROW(rec.Load(s), mnemo::InvalidArgument);
}

TEST(RmappoUpdate, SaveLoadRoundTripIsBitExactAndNothingAllocatesAfterWarmUp) {
  Rng rng(12);
  MAPPO m(3, 9, 5, 3, RmappoOptions(2, 5, 8, 5), rng);
  MappoBuffer buf = m.MakeBuffer();
  RmappoFillRollout(m, buf, rng);
  m.Update(buf, rng);
  std::stringstream s;
  m.Save(s);
  Rng other(99);
  MAPPO back(3, 9, 5, 3, RmappoOptions(2, 5, 8, 5), other);
  back.Load(s);
  EXPECT_EQ(back.actor().params(), m.actor().params());
  EXPECT_EQ(back.critic().params(), m.critic().params());
  Rng r1(5), r2(5);
  MappoBuffer b1 = buf, b2 = buf;
  m.Update(b1, r1);
  back.Update(b2, r2);
  EXPECT_EQ(back.actor().params(), m.actor().params());
  EXPECT_EQ(back.critic().params(), m.critic().params());
  if (!mnemo::testing::kAllocationCountingAvailable) GTEST_SKIP() << "no allocation hooks here";
  Eigen::MatrixXf a(1, 6), lp(1, 6), v(1, 6), nh(8, 6), none(8, 0);
  const long n = mnemo::testing::CountAllocations([&] {
    m.Update(b1, r1);
    m.Act(b1.obs(0), b1.actor_hidden(0), b1.masks(0), r1, a, lp, nh);
    m.Values(b1.share_obs(0), b1.critic_hidden(0), b1.masks(0), v, nh);
    m.ActDeterministic(b1.obs(0), nh, b1.masks(0), a, nh);
    m.Values(b1.share_obs(0), b1.critic_hidden(0), b1.masks(0), v, none);
    m.RolloutLogits(b1);
  });
  EXPECT_EQ(n, 0);
}

}  // namespace
