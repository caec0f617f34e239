// DDPG learns Pendulum-v1 (label slow), with the minimal loop of learning_loop.h and RLtools'
// Pendulum settings carried over from TD3 (64-64, batch 100, replay 10,000, 100 warm-up steps,
// Adam lr 1e-3 ε 1e-7, exploration 0.1) with CleanRL's DDPG cadence (actor and targets every 2nd
// update), 20,000 steps, seeds 0, 1, 2; deterministic evaluation of 5 episodes every 2,000 steps
// against the random policy on the same episodes.
#include <gtest/gtest.h>

#include "agents/ddpg/ddpg.h"
#include "tests/agents/learning_loop.h"

namespace mnemo::agents {
namespace {

TEST(DDPGLearning, PendulumWithinTwentyThousandSteps) {
  DDPGOptions o = DDPGOptions::CleanRLDefaults();
  o.actor_hidden = o.critic_hidden = {64, 64};
  o.actor_optimizer = o.critic_optimizer = {1e-3, 0.9, 0.999, 1e-7};
  o.batch_size = 100;
  o.buffer_size = 10'000;
  o.learning_starts = 100;
  for (std::uint64_t seed : {0u, 1u, 2u}) {
    mnemo::testing::LoopSettings s;
    s.env_id = "Pendulum-v1";
    s.learning_starts = o.learning_starts;
    s.buffer_size = o.buffer_size;
    s.batch_size = o.batch_size;
    s.seed = seed;
    const mnemo::testing::LearningCurve curve = mnemo::testing::TrainAndEvaluate(
        s,
        [&](int obs, const Eigen::VectorXd& low, const Eigen::VectorXd& high, Rng& init) {
          return DDPG(obs, low, high, o, init);
        },
        "DDPG");
    EXPECT_GT(curve.final_return(), 0.4 * curve.random_return)
        << "seed " << seed << ": random " << curve.random_return << ", trained "
        << curve.final_return();
  }
}

}  // namespace
}  // namespace mnemo::agents
