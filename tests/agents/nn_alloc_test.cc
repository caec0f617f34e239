// agents/nn does not touch the heap inside an update step: after a first step with the largest
// batch, forward, backward, clipping, Adam and Polyak run with zero calls to malloc.
//
// The counting hooks are in allocation_hooks.h; this file is the one that includes it (defines
// them) for tests_agents.
#include <gtest/gtest.h>

#include <atomic>
#include <cstddef>
#include <cstdlib>

#include "agents/nn/adam.h"
#include "agents/nn/init.h"
#include "agents/nn/mlp.h"
#include "agents/nn/param_ops.h"
#include "tests/agents/allocation_counting.h"
#include "tests/agents/allocation_hooks.h"

namespace mnemo::nn {
namespace {

// The nn part of a DDPG/TD3 update, with the shapes of `obs`, `act`, `hidden` and batch B.
class UpdateRig {
 public:
  UpdateRig(int obs, int act, int hidden, Eigen::Index batch)
      : obs_(obs),
        act_(act),
        actor_(ActorOptions(obs, act, hidden)),
        critic_(CriticOptions(obs, act, hidden)),
        actor_target_(actor_.options()),
        critic_target_(critic_.options()),
        actor_adam_(actor_),
        critic_adam_(critic_),
        obs_batch_(obs, batch),
        critic_in_(obs + act, batch),
        target_q_(1, batch),
        dq_(1, batch),
        da_(act, batch),
        one_obs_(obs, 1) {
    Rng rng(1);
    InitPyTorchDefault(actor_, rng);
    InitPyTorchDefault(critic_, rng);
    actor_target_.CopyParamsFrom(actor_);
    critic_target_.CopyParamsFrom(critic_);
    for (Eigen::Index i = 0; i < critic_in_.size(); ++i)
      critic_in_.data()[i] = static_cast<float>(rng.Normal());
    obs_batch_ = critic_in_.topRows(obs);
    target_q_.setConstant(0.5f);
    one_obs_ = obs_batch_.col(0);
  }

  void Step() {
    const auto batch = static_cast<float>(critic_in_.cols());
    // Critic: L = mean (Q − y)², dL/dQ = 2 (Q − y) / B.
    const auto q = critic_.Forward(critic_in_);
    dq_ = (2.0f / batch) * (q - target_q_);
    critic_.Backward(dq_, ParamGrad::kOverwrite);
    ClipGradNorm(critic_.grads(), 10.0);
    critic_adam_.Step(critic_);
    // Actor: L = −mean Q(s, π(s)): dL/da = −∂Q/∂a / B through the critic's input.
    critic_in_.bottomRows(act_) = actor_.Forward(obs_batch_);
    critic_.Forward(critic_in_);
    dq_.setConstant(-1.0f / batch);
    critic_.Backward(dq_, ParamGrad::kSkip, /*want_input_grad=*/true);
    da_ = critic_.input_grad().bottomRows(act_);
    actor_.Backward(da_, ParamGrad::kOverwrite);
    actor_adam_.Step(actor_);
    PolyakUpdate(actor_, actor_target_, 0.005);
    PolyakUpdate(critic_, critic_target_, 0.005);
    // Acting: a batch of one through the same actor.
    actor_.Forward(one_obs_);
    actor_target_.Forward(obs_batch_);
  }

 private:
  static MlpOptions ActorOptions(int obs, int act, int hidden) {
    MlpOptions o;
    o.input_dim = obs;
    o.hidden = {hidden, hidden};
    o.output_dim = act;
    o.head = OutputHead::kScaledTanh;
    o.action_low.assign(static_cast<std::size_t>(act), -2.0f);
    o.action_high.assign(static_cast<std::size_t>(act), 2.0f);
    return o;
  }
  static MlpOptions CriticOptions(int obs, int act, int hidden) {
    MlpOptions o;
    o.input_dim = obs + act;
    o.hidden = {hidden, hidden};
    o.output_dim = 1;
    return o;
  }

  int obs_, act_;
  Mlp actor_, critic_, actor_target_, critic_target_;
  Adam actor_adam_, critic_adam_;
  Eigen::MatrixXf obs_batch_, critic_in_, target_q_, dq_, da_, one_obs_;
};

long AllocationsDuring(UpdateRig& rig, int steps) {
  return mnemo::testing::CountAllocations([&] {
    for (int s = 0; s < steps; ++s) rig.Step();
  });
}

TEST(NnAllocation, CountingSeesAnEigenAllocation) {
  // The counter itself works: an Eigen matrix of 1000 floats is one malloc.
  if (!MNEMO_ALLOC_COUNTING) GTEST_SKIP() << "malloc cannot be counted under this build";
  const long n = mnemo::testing::CountAllocations([] {
    Eigen::MatrixXf m(10, 100);
    m.setZero();
    // The buffer escapes (an empty asm that may read it), or GCC may fold m(3, 3) to 0 and drop
    // the malloc/free pair altogether (it did, in one unity batch).
    asm volatile("" : : "g"(m.data()) : "memory");
    EXPECT_EQ(m(3, 3), 0.0f);
  });
  EXPECT_EQ(n, 1);
}

TEST(NnAllocation, UpdateStepDoesNotAllocateAfterTheFirst) {
  if (!MNEMO_ALLOC_COUNTING) GTEST_SKIP() << "malloc cannot be counted under this build";
  for (int hidden : {64, 256}) {
    UpdateRig rig(hidden == 64 ? 3 : 11, hidden == 64 ? 1 : 3, hidden, 256);
    rig.Step();  // grows the workspaces
    EXPECT_EQ(AllocationsDuring(rig, 3), 0) << "hidden " << hidden;
  }
}

}  // namespace
}  // namespace mnemo::nn
