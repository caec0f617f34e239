// Environment steps per second, against the raw physics on the same model.
//   BM_EnvStep/<id>   Env::Step of the bare task (no TimeLimit): validation, ctrl, frame_skip ×
//                     mj_step, mj_rnePostConstraint, observation, reward, info.
//   BM_RawStep/<id>   the physics alone on a copy of the same model: ctrl, frame_skip × mj_step,
//                     mj_rnePostConstraint.
// Both cycle through the same 1024 random actions and never reset (a terminated task keeps
// stepping), so they run the same physics; overhead = EnvStep / RawStep − 1 (compare within one
// run).
#include <benchmark/benchmark.h>
#include <mujoco/mujoco.h>

#include <string>
#include <vector>

#include "core/rng.h"
#include "envs/mujoco/mujoco_env.h"
#include "envs/registry.h"
#include "envs/vector_env.h"

namespace {

using mnemo::envs::MujocoEnv;

const std::vector<std::string>& MujocoIds() {
  static const std::vector<std::string> ids = {
      "Hopper-v4",   "Walker2d-v4",       "HalfCheetah-v4",      "Ant-v4",
      "Swimmer-v4",  "Reacher-v4",        "InvertedPendulum-v4", "InvertedDoublePendulum-v4",
      "Humanoid-v4", "HumanoidStandup-v4"};
  return ids;
}

std::vector<Eigen::VectorXd> Actions(const mnemo::envs::Space& space) {
  mnemo::Rng rng(42);
  std::vector<Eigen::VectorXd> actions(1024, Eigen::VectorXd(space.dim()));
  for (auto& a : actions)
    for (int i = 0; i < space.dim(); ++i) a(i) = rng.Uniform(space.low()(i), space.high()(i));
  return actions;
}

void BM_EnvStep(benchmark::State& state, const std::string& id) {
  auto env = mnemo::envs::MakeUnlimited(id);
  env->Reset(0);
  const auto actions = Actions(env->action_space());
  std::size_t t = 0;
  for (auto _ : state) {
    auto result = env->Step(actions[t++ & 1023]);
    benchmark::DoNotOptimize(result.reward);
  }
  state.SetItemsProcessed(state.iterations());
}

// Box2D and classic tasks: Make(id) (TimeLimit on), reset whenever an episode ends (resets
// included in the time, as in training), the same cycled random actions (discrete: index mod n).
void BM_EpisodeStep(benchmark::State& state, const std::string& id) {
  auto env = mnemo::envs::Make(id);
  env->Reset(0);
  const mnemo::envs::Space& space = env->action_space();
  std::vector<Eigen::VectorXd> actions;
  if (space.is_discrete()) {
    for (int k = 0; k < 1024; ++k)
      actions.push_back(Eigen::VectorXd::Constant(1, (k * 7 + k / 3) % space.n()));
  } else {
    actions = Actions(space);
  }
  std::size_t t = 0;
  for (auto _ : state) {
    auto result = env->Step(actions[t++ & 1023]);
    if (result.terminated || result.truncated) env->Reset();
    benchmark::DoNotOptimize(result.reward);
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_RawStep(benchmark::State& state, const std::string& id) {
  auto env = mnemo::envs::MakeUnlimited(id);
  env->Reset(0);
  auto& task = dynamic_cast<MujocoEnv&>(*env);
  mjModel* m = mj_copyModel(nullptr, task.model());
  mjData* d = mj_copyData(nullptr, m, task.data());
  const auto actions = Actions(env->action_space());
  const int frame_skip = task.frame_skip();
  std::size_t t = 0;
  for (auto _ : state) {
    const Eigen::VectorXd& a = actions[t++ & 1023];
    for (int i = 0; i < m->nu; ++i) d->ctrl[i] = a(i);
    for (int k = 0; k < frame_skip; ++k) mj_step(m, d);
    mj_rnePostConstraint(m, d);
    benchmark::DoNotOptimize(d->qpos[0]);
  }
  state.SetItemsProcessed(state.iterations());
  mj_deleteData(d);
  mj_deleteModel(m);
}

void BM_VectorStep(benchmark::State& state, const std::string& id) {
  const int n = static_cast<int>(state.range(0)), threads = static_cast<int>(state.range(1));
  auto vec = mnemo::envs::MakeVector(id, n, {}, {threads});
  vec->Reset(0);
  const auto actions = Actions(vec->single_action_space());
  Eigen::MatrixXd batch(n, vec->single_action_space().dim());
  std::size_t t = 0;
  for (auto _ : state) {
    for (int i = 0; i < n; ++i) batch.row(i) = actions[(t + 7 * i) & 1023].transpose();
    ++t;
    auto result = vec->Step(batch);
    benchmark::DoNotOptimize(result.rewards.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
}

const bool registered = [] {
  for (const std::string& id : MujocoIds()) {
    bool known = false;  // the ids not yet registered in this build are skipped
    for (const auto& spec : mnemo::envs::RegisteredEnvs()) known = known || spec.id == id;
    if (!known) continue;
    benchmark::RegisterBenchmark(("BM_EnvStep/" + id).c_str(), BM_EnvStep, id);
    benchmark::RegisterBenchmark(("BM_RawStep/" + id).c_str(), BM_RawStep, id);
  }
  for (const std::string id :
       {"BipedalWalker-v3", "BipedalWalkerHardcore-v3", "LunarLander-v2",
        "LunarLanderContinuous-v2", "Pendulum-v1", "MountainCarContinuous-v0", "CartPole-v1"})
    benchmark::RegisterBenchmark(("BM_EpisodeStep/" + id).c_str(), BM_EpisodeStep, id);
  for (const std::string id : {"Ant-v4", "Humanoid-v4"})
    benchmark::RegisterBenchmark(("BM_VectorStep/" + id).c_str(), BM_VectorStep, id)
        ->ArgNames({"envs", "threads"})
        ->Args({4, 1})
        ->Args({4, 2})
        ->UseRealTime();
  // PPO's rollouts (issue: 8 HalfCheetah copies, two threads at least 1.7× one).
  benchmark::RegisterBenchmark("BM_VectorStep/HalfCheetah-v4", BM_VectorStep, "HalfCheetah-v4")
      ->ArgNames({"envs", "threads"})
      ->Args({8, 1})
      ->Args({8, 2})
      ->UseRealTime();
  return true;
}();

}  // namespace
