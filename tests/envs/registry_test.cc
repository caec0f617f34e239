// The registry and the option parser (envs/registry.h, envs/options.h).
#include "envs/registry.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "core/errors.h"
#include "envs/wrappers/time_limit.h"

namespace mnemo::envs {
namespace {

TEST(Registry, EveryIssueTaskIsRegistered) {
  for (const char* id :
       {"Hopper-v4", "Walker2d-v4", "HalfCheetah-v4", "Ant-v4", "Swimmer-v4", "Reacher-v4",
        "InvertedPendulum-v4", "InvertedDoublePendulum-v4", "Humanoid-v4", "HumanoidStandup-v4",
        "BipedalWalker-v3", "BipedalWalkerHardcore-v3", "LunarLander-v2",
        "LunarLanderContinuous-v2", "Pendulum-v1", "MountainCarContinuous-v0", "CartPole-v1"}) {
    EXPECT_NO_THROW(FindEnv(id)) << id;
    auto env = Make(id);
    EXPECT_EQ(env->id(), id);
  }
}

// The built-ins are registered on first use (builtin_envs.h); two threads racing to that first use
// see one complete table (ThreadSanitizer runs this in CI: label envs, name *Concurrent*).
TEST(Registry, ConcurrentFirstUseSeesEveryIdOnce) {
  std::vector<std::size_t> counts(4, 0);
  std::vector<std::thread> threads;
  for (std::size_t t = 0; t < counts.size(); ++t)
    threads.emplace_back([&counts, t] { counts[t] = RegisteredEnvs().size(); });
  for (auto& thread : threads) thread.join();
  for (const std::size_t count : counts) EXPECT_EQ(count, counts[0]);
  EXPECT_GE(counts[0], 28u);  // 10 MuJoCo tasks × (v4, v5) + 4 Box2D + 4 classic ids
}

TEST(Registry, NegativeMaxEpisodeStepsIsRefusedNamingTheOption) {
  try {
    Make("Pendulum-v1", Options::Parse({"max_episode_steps=-1"}));
    FAIL() << "a negative limit was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("max_episode_steps"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("-1"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(Make("Pendulum-v1", Options::Parse({"max_episode_steps=0"})));
}

TEST(Registry, RegisteringAnIdTwiceIsRefused) {
  EnvSpec spec = FindEnv("Pendulum-v1");
  EXPECT_THROW(RegisterEnv(spec), std::logic_error);
}

TEST(Registry, UnknownIdListsTheRegisteredOnes) {
  try {
    Make("Hopper-v9");
    FAIL();
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("Hopper-v9"), std::string::npos) << what;
    EXPECT_NE(what.find("Hopper-v4"), std::string::npos) << what;
    EXPECT_NE(what.find("CartPole-v1"), std::string::npos) << what;
  }
}

TEST(Registry, MakeAppliesTheTimeLimitAndMaxEpisodeStepsOverridesIt) {
  auto env = Make("Hopper-v4");
  auto* limit = dynamic_cast<TimeLimit*>(env.get());
  ASSERT_NE(limit, nullptr);
  EXPECT_EQ(limit->max_episode_steps(), 1000);
  auto shorter = Make("Hopper-v4", {{"max_episode_steps", 7.0}});
  EXPECT_EQ(dynamic_cast<TimeLimit&>(*shorter).max_episode_steps(), 7);
  auto none = Make("Hopper-v4", {{"max_episode_steps", 0.0}});
  EXPECT_EQ(dynamic_cast<TimeLimit*>(none.get()), nullptr);
  EXPECT_EQ(dynamic_cast<TimeLimit*>(MakeUnlimited("Hopper-v4").get()), nullptr);
}

TEST(Options, ParseReadsBoolsNumbersRangesAndStrings) {
  const Options o = Options::Parse({"a=true", "b=False", "c=0.25", "d=0.7,inf", "e=ant.xml"});
  EXPECT_EQ(std::get<bool>(o.values().at("a")), true);
  EXPECT_EQ(std::get<bool>(o.values().at("b")), false);
  EXPECT_EQ(std::get<double>(o.values().at("c")), 0.25);
  EXPECT_EQ(std::get<Range>(o.values().at("d")).low, 0.7);
  EXPECT_EQ(std::get<Range>(o.values().at("d")).high, std::numeric_limits<double>::infinity());
  EXPECT_EQ(std::get<std::string>(o.values().at("e")), "ant.xml");
  EXPECT_THROW(Options::Parse({"novalue"}), InvalidArgument);
  EXPECT_THROW(Options::Parse({"=3"}), InvalidArgument);
  EXPECT_THROW(Options::Parse({"r=1,x"}), InvalidArgument);
}

TEST(Options, ReaderRejectsWrongKindsAndReversedRanges) {
  const Options o{{"n", 2.5}, {"r", Range{2.0, 1.0}}, {"s", std::string("x")}};
  OptionReader reader(o, "Test-v0");
  int n = 0;
  EXPECT_THROW(reader.Read("n", &n), InvalidArgument);  // not integral
  Range r;
  EXPECT_THROW(reader.Read("r", &r), InvalidArgument);  // low > high
  double d = 0;
  EXPECT_THROW(reader.Read("s", &d), InvalidArgument);  // a string for a number
}

}  // namespace
}  // namespace mnemo::envs
