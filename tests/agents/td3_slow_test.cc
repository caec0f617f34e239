// TD3 learns Pendulum-v1 (label slow), with the minimal loop of learning_loop.h and
// TD3Options::RLtoolsPendulum() (64-64, batch 100, replay 10,000, 100 warm-up steps, lr 1e-3),
// 20,000 steps, seeds 0, 1, 2; deterministic evaluation of 5 episodes every 2,000 steps. The
// random policy is measured on the same evaluation episodes as the baseline (about −1100 to
// −1225 per episode for Pendulum).
#include <gtest/gtest.h>

#include "agents/td3/td3.h"
#include "tests/agents/learning_loop.h"

namespace mnemo::agents {
namespace {

TEST(TD3Learning, PendulumWithinTwentyThousandSteps) {
  const TD3Options o = TD3Options::RLtoolsPendulum();
  for (std::uint64_t seed : {0u, 1u, 2u}) {
    mnemo::testing::LoopSettings s;
    s.env_id = "Pendulum-v1";
    s.steps = 20'000;
    s.learning_starts = o.learning_starts;
    s.buffer_size = o.buffer_size;
    s.batch_size = o.batch_size;
    s.seed = seed;
    const mnemo::testing::LearningCurve curve = mnemo::testing::TrainAndEvaluate(
        s,
        [&](int obs, const Eigen::VectorXd& low, const Eigen::VectorXd& high, Rng& init) {
          return TD3(obs, low, high, o, init);
        },
        "TD3");
    // Clearly above random: at least 60% of the way from the random policy's return to 0 (the
    // best possible; a trained TD3 reaches about −150 to −250, RLtools about −145 at this budget).
    EXPECT_GT(curve.final_return(), 0.4 * curve.random_return)
        << "seed " << seed << ": random " << curve.random_return << ", trained "
        << curve.final_return();
  }
}

}  // namespace
}  // namespace mnemo::agents
