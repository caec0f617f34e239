// The suite file (experiments/suite.h): parsing, the errors that name field and value, the cells,
// their ids and pairs, the manifest, and telling two suites apart.
#include "experiments/suite.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "core/errors.h"

namespace mnemo::experiments {
namespace {

const char* kSuiteMinimal = R"(
name: tiny
entries:
  - algo: td3
    envs: [Pendulum-v1]
    steps: 1000
)";

// The message of the InvalidArgument that parsing `text` throws ("" if none).
std::string SuiteParseError(const std::string& text) {
  try {
    ParseSuite(text, "s.yaml");
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

std::string SuiteWith(const std::string& entry_lines) {
  return "name: tiny\nentries:\n  - algo: td3\n    envs: [Pendulum-v1]\n    steps: 1000\n" +
         entry_lines;
}

TEST(Suite, DefaultsAreThePaperSeedsAndBothArms) {
  const Suite s = ParseSuite(kSuiteMinimal, "s.yaml");
  EXPECT_EQ(s.name, "tiny");
  EXPECT_EQ(s.seeds, (std::vector<std::uint64_t>{123, 321, 666}));  // the paper's seeds
  ASSERT_EQ(s.entries.size(), 1u);
  EXPECT_EQ(s.entries[0].mnemo, (std::vector<bool>{false, true}));
  EXPECT_FALSE(s.protocol.eval_every.has_value());
  EXPECT_FALSE(s.paper.has_value());
  // 1 env × 3 seeds × 2 arms.
  EXPECT_EQ(SuiteCells(s).size(), 6u);
}

TEST(Suite, CellCountIsTheProductOfEnvsSeedsAndArms) {
  const Suite s = ParseSuite(R"(
name: grid
seeds: [1, 2, 3, 4]
entries:
  - algo: td3
    envs: [Pendulum-v1, Hopper-v4, MinAtar/Breakout-v1]
    steps: 100
  - algo: ppo
    envs: [CartPole-v1]
    steps: 200
    mnemo: [true]
)",
                             "s.yaml");
  const std::vector<Cell> cells = SuiteCells(s);
  EXPECT_EQ(cells.size(), 3u * 4u * 2u + 1u * 4u * 1u);
  std::set<std::string> ids;
  for (const Cell& c : cells) {
    EXPECT_TRUE(ids.insert(c.id).second) << c.id << " twice";
    EXPECT_EQ(c.dir, "cells/" + c.id);
    EXPECT_EQ(c.id.find('/'), std::string::npos) << c.id;
  }
}

TEST(Suite, CellIdSpellsAlgoMnemoEnvAndSeed) {
  EXPECT_EQ(CellId("td3", true, "Pendulum-v1", 123), "td3+mnemo__Pendulum-v1__s123");
  EXPECT_EQ(CellId("ppo", false, "MinAtar/Breakout-v1", 7), "ppo__MinAtar_Breakout-v1__s7");
}

TEST(Suite, PairsJoinExactlyABaselineAndItsMnemoTwin) {
  const Suite s = ParseSuite(R"(
name: pairs
seeds: [5, 6]
entries:
  - algo: ddpg
    envs: [Pendulum-v1, Reacher-v4]
    steps: 300
    set: {ddpg.learning_starts: 100}
)",
                             "s.yaml");
  // Per (pair, seed): one baseline and one + Mnemo cell, alike in everything but mnemo.
  std::map<std::pair<std::string, std::uint64_t>, std::vector<Cell>> by_pair;
  for (const Cell& c : SuiteCells(s)) by_pair[{c.pair, c.seed}].push_back(c);
  EXPECT_EQ(by_pair.size(), 4u);
  for (const auto& [key, cells] : by_pair) {
    ASSERT_EQ(cells.size(), 2u) << key.first;
    EXPECT_NE(cells[0].mnemo, cells[1].mnemo);
    EXPECT_EQ(cells[0].pair, cells[0].algo + "|" + cells[0].env);
    EXPECT_EQ(cells[0].algo, cells[1].algo);
    EXPECT_EQ(cells[0].env, cells[1].env);
    EXPECT_EQ(cells[0].steps, cells[1].steps);
    EXPECT_EQ(cells[0].set, cells[1].set);
    // Their train commands differ in --mnemo only.
    std::vector<std::string> a = TrainArguments(cells[0], "D"), b = TrainArguments(cells[1], "D");
    std::erase(a, "--mnemo");
    std::erase(b, "--mnemo");
    EXPECT_EQ(a, b);
  }
}

TEST(Suite, ProtocolAndSetBecomeTrainKeysOfEveryCell) {
  const Suite s = ParseSuite(R"(
name: proto
seeds: [9]
protocol: {eval_every: 500, eval_episodes: 4, checkpoint_every: 250}
entries:
  - algo: td3
    envs: [Pendulum-v1]
    steps: 2000
    set: {td3.learning_starts: 300, td3.batch_size: 64}
    mnemo: [true]
)",
                             "s.yaml");
  const std::vector<Cell> cells = SuiteCells(s);
  ASSERT_EQ(cells.size(), 1u);
  const std::vector<std::string> args = TrainArguments(cells[0], "out/cells/x");
  const std::vector<std::string> expected = {"train",       "--algo",
                                             "td3",         "--env",
                                             "Pendulum-v1", "--steps",
                                             "2000",        "--seed",
                                             "9",           "--mnemo",
                                             "--set",       "train.eval_every=500",
                                             "--set",       "train.eval_episodes=4",
                                             "--set",       "train.checkpoint_every=250",
                                             "--set",       "td3.learning_starts=300",
                                             "--set",       "td3.batch_size=64",
                                             "--out",       "out/cells/x",
                                             "--force"};
  EXPECT_EQ(args, expected);
}

TEST(Suite, EntryProtocolOverridesTheSuitesFieldByField) {
  const Suite s = ParseSuite(R"(
name: proto2
seeds: [1]
protocol: {eval_every: 500, eval_episodes: 4}
entries:
  - {algo: td3, envs: [Pendulum-v1], steps: 10, mnemo: [false]}
  - {algo: ppo, envs: [Pendulum-v1], steps: 10, mnemo: [false], protocol: {eval_every: 9000}}
)",
                             "s.yaml");
  const std::vector<Cell> cells = SuiteCells(s);
  ASSERT_EQ(cells.size(), 2u);
  using Set = std::vector<std::pair<std::string, std::string>>;
  EXPECT_EQ(cells[0].set, (Set{{"train.eval_every", "500"}, {"train.eval_episodes", "4"}}));
  EXPECT_EQ(cells[1].set, (Set{{"train.eval_every", "9000"}, {"train.eval_episodes", "4"}}));
}

TEST(Suite, EntryResourcesOverrideTheSuitesFieldByField) {
  const Suite s = ParseSuite(R"(
name: res
resources: {cpus: 2, mem: 3G, time: "02:00:00"}
entries:
  - algo: td3
    envs: [Pendulum-v1]
    steps: 10
    resources: {time: "00:05:00"}
  - algo: ppo
    envs: [Pendulum-v1]
    steps: 10
)",
                             "s.yaml");
  EXPECT_EQ(s.entries[0].resources.cpus, 2);
  EXPECT_EQ(s.entries[0].resources.mem, "3G");
  EXPECT_EQ(s.entries[0].resources.time, "00:05:00");
  EXPECT_EQ(s.entries[1].resources.time, "02:00:00");
}

TEST(Suite, PaperNumbersGoIntoTheManifest) {
  const Suite s = ParseSuite(R"(
name: withpaper
seeds: [1]
entries:
  - algo: td3
    envs: [Hopper-v4]
    steps: 10
paper:
  source: "Table 1"
  results:
    - {algo: td3, env: Hopper-v4, label: "MuJoCo - Hopper", mnemo: true, mean: 3089.0, std: 748.61, budget: "not stated"}
)",
                             "s.yaml");
  ASSERT_TRUE(s.paper.has_value());
  ASSERT_EQ(s.paper->results.size(), 1u);
  EXPECT_TRUE(s.paper->results[0].mnemo);
  // The manifest is JSON (read here with yaml-cpp, whose flow style JSON is) with the contract's
  // fields.
  const YAML::Node m = YAML::Load(ManifestJson(s));
  EXPECT_EQ(m["suite"].as<std::string>(), "withpaper");
  ASSERT_EQ(m["cells"].size(), 2u);
  for (const YAML::Node& c : m["cells"]) {
    for (const char* key : {"id", "algo", "env", "mnemo", "seed", "steps", "pair", "dir"})
      EXPECT_TRUE(c[key].IsDefined()) << key;
    EXPECT_EQ(c["dir"].as<std::string>(), "cells/" + c["id"].as<std::string>());
    EXPECT_EQ(c["pair"].as<std::string>(), "td3|Hopper-v4");
  }
  EXPECT_FALSE(m["cells"][0]["mnemo"].as<bool>());
  EXPECT_TRUE(m["cells"][1]["mnemo"].as<bool>());
  EXPECT_DOUBLE_EQ(m["paper"][0]["mean"].as<double>(), 3089.0);
  EXPECT_DOUBLE_EQ(m["paper"][0]["std"].as<double>(), 748.61);
  EXPECT_EQ(m["paper"][0]["label"].as<std::string>(), "MuJoCo - Hopper");
  EXPECT_EQ(m["paper_source"].as<std::string>(), "Table 1");
}

TEST(Suite, JsonStringEscapesQuotesBackslashesAndControls) {
  EXPECT_EQ(JsonString("a\"b\\c\n\x01"), "\"a\\\"b\\\\c\\n\\u0001\"");
  // Reads back to the original text.
  EXPECT_EQ(YAML::Load(JsonString("x \"y\" \\ z")).as<std::string>(), "x \"y\" \\ z");
}

TEST(Suite, ErrorsNameTheFieldAndTheValue) {
  struct Case {
    std::string text, must_contain;
  };
  const std::vector<Case> cases = {
      {"name: x\nentries:\n  - algo: sac\n    envs: [Pendulum-v1]\n    steps: 1\n",
       "entries[0].algo: unknown algorithm (got sac)"},
      {SuiteWith("    stepz: 3\n"), "entries[0].stepz: unknown key"},
      {"name: x\nfoo: 1\nentries: []\n", "foo: unknown key"},
      {"entries:\n  - {algo: td3, envs: [P], steps: 1}\n", "name: required"},
      {"name: 'a b'\nentries:\n  - {algo: td3, envs: [P], steps: 1}\n", "(got a b)"},
      {"name: x\nentries:\n  - {algo: td3, envs: [P], steps: 0}\n",
       "entries[0].steps: must be in [1, "},
      {"name: x\nentries:\n  - {algo: td3, envs: [P], steps: 1e3}\n",
       "entries[0].steps: must be a whole number (got 1e3)"},
      {"name: x\nseeds: [1, -2]\nentries:\n  - {algo: td3, envs: [P], steps: 1}\n",
       "seeds[1]: must be an integer >= 0 (got -2)"},
      {"name: x\nseeds: [4, 4]\nentries:\n  - {algo: td3, envs: [P], steps: 1}\n",
       "seeds[1]: duplicate seed (got 4)"},
      {"name: x\nentries:\n  - {algo: td3, envs: [], steps: 1}\n",
       "entries[0].envs: must be a non-empty list"},
      {"name: x\nentries:\n  - {algo: td3, envs: [P, P], steps: 1}\n",
       "entries[0].envs[1]: duplicate env id (got P)"},
      {"name: x\nentries:\n  - {algo: td3, envs: ['a b'], steps: 1}\n",
       "entries[0].envs[0]: not an env id"},
      {SuiteWith("    set: {train.seed: 3}\n"), "entries[0].set.train.seed: set by the suite"},
      {SuiteWith("    set: {train.eval_every: 3}\n"),
       "entries[0].set.train.eval_every: part of the protocol: use protocol.*"},
      {SuiteWith("    protocol: {eval_everyy: 3}\n"),
       "entries[0].protocol.eval_everyy: unknown key"},
      {SuiteWith("    mnemo: [yes]\n"), "entries[0].mnemo[0]: must be true or false (got yes)"},
      {SuiteWith("    mnemo: [true, true]\n"), "entries[0].mnemo[1]: duplicate"},
      {SuiteWith("    resources: {cpus: 0}\n"), "entries[0].resources.cpus: must be in [1, "},
      {SuiteWith("    resources: {mem: lots}\n"),
       "entries[0].resources.mem: must be a Slurm size such as 2G or 4096M (got lots)"},
      {SuiteWith("    resources: {time: '1:2:3:4'}\n"),
       "entries[0].resources.time: must be a Slurm time"},
      {"name: x\nprotocol: {eval_episodes: 0}\nentries:\n  - {algo: td3, envs: [P], steps: 1}\n",
       "protocol.eval_episodes: must be in [1, "},
      {"name: x\nentries:\n  - {algo: td3, envs: [P], steps: 1}\n  - {algo: td3, envs: [P], "
       "steps: 2}\n",
       "entries[1]: cell td3__P__s123 is already in an earlier entry"},
      {"name: x\nentries:\n  - {algo: td3, envs: [P], steps: 1}\npaper:\n  results:\n    - "
       "{algo: td3, env: P, mean: 1, std: -1}\n",
       "paper.results[0].std: must be >= 0 (got -1)"},
      {"name: x\nentries:\n  - {algo: td3, envs: [P], steps: 1}\npaper:\n  results:\n    - "
       "{algo: td3, env: P, mean: nan, std: 1}\n",
       "paper.results[0].mean: must be a finite number (got nan)"},
      {"name: [x\n", "not valid YAML"},
      {"- a\n- b\n", "a suite is a YAML mapping"},
  };
  for (const Case& c : cases) {
    const std::string message = SuiteParseError(c.text);
    EXPECT_NE(message.find(c.must_contain), std::string::npos)
        << "suite:\n"
        << c.text << "\nmessage: " << message << "\nexpected to contain: " << c.must_contain;
    EXPECT_EQ(message.rfind("s.yaml", 0), 0u) << message;  // the file is named first
  }
}

TEST(Suite, ErrorsGiveTheLineOfTheOffendingNode) {
  const std::string message = SuiteParseError(SuiteWith("    steps2: 3\n"));
  // The unknown key is on line 6 of the text (1-based).
  EXPECT_NE(message.find("s.yaml:6:"), std::string::npos) << message;
}

TEST(Suite, UnknownEnvIdIsRefusedWithANearMiss) {
  const Suite s = ParseSuite(
      "name: x\nentries:\n  - {algo: td3, envs: [Pendulum-v1, pendulum-v0], steps: 1}\n", "s.yaml");
  const std::set<std::string> known = {"Pendulum-v1", "Hopper-v4"};
  try {
    CheckEnvIds(s, known, "s.yaml", "`mnemo env list`");
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("entries[0].envs[1]: unknown env id (got pendulum-v0"), std::string::npos)
        << m;
    EXPECT_NE(m.find("did you mean Pendulum-v1?"), std::string::npos) << m;
  }
  const Suite ok = ParseSuite(kSuiteMinimal, "s.yaml");
  EXPECT_NO_THROW(CheckEnvIds(ok, known, "s.yaml", "list"));
}

TEST(Suite, DifferenceNamesTheChangedCellAndValue) {
  const Suite a = ParseSuite(kSuiteMinimal, "a.yaml");
  EXPECT_EQ(DescribeDifference(a, "A", a, "B"), "");
  // Comments and layout are not differences.
  const Suite a2 = ParseSuite(
      "# a comment\nname: tiny\nentries: [{algo: td3, envs: [Pendulum-v1], steps: 1000}]\n", "b");
  EXPECT_EQ(DescribeDifference(a, "A", a2, "B"), "");

  Suite b = a;
  b.entries[0].steps = 2000;
  const std::string d = DescribeDifference(a, "A", b, "B");
  EXPECT_NE(d.find("cell td3__Pendulum-v1__s123"), std::string::npos) << d;
  EXPECT_NE(d.find("--steps 1000"), std::string::npos) << d;
  EXPECT_NE(d.find("--steps 2000"), std::string::npos) << d;

  Suite c = a;
  c.seeds.push_back(7);
  const std::string dc = DescribeDifference(a, "A", c, "B");
  EXPECT_NE(dc.find("__s7"), std::string::npos) << dc;
  EXPECT_NE(dc.find("in B but not in A"), std::string::npos) << dc;
}

// The shipped suites parse, and their budgets are what their comments promise.
TEST(Suite, ShippedSuitesParse) {
  const std::string dir = std::string(MNEMO_SOURCE_DIR) + "/experiments/suites/";
  for (const char* name : {"smoke.yaml", "small.yaml", "paper.yaml"}) {
    SCOPED_TRACE(name);
    Suite s;
    ASSERT_NO_THROW(s = LoadSuiteFile(dir + name)) << name;
    EXPECT_FALSE(SuiteCells(s).empty());
  }
  const Suite smoke = LoadSuiteFile(dir + "smoke.yaml");
  // smoke: every entry with both arms (it proves the pairs flow through the pipeline).
  for (const SuiteEntry& e : smoke.entries) EXPECT_EQ(e.mnemo, (std::vector<bool>{false, true}));
  const Suite paper = LoadSuiteFile(dir + "paper.yaml");
  EXPECT_EQ(paper.seeds, (std::vector<std::uint64_t>{123, 321, 666}));
  ASSERT_TRUE(paper.paper.has_value());
  // Tables 1-2: 10 DDPG/TD3 rows and 17 PPO rows, each with and without Mnemo.
  EXPECT_EQ(paper.paper->results.size(), 2u * (10u + 17u));
}

TEST(Suite, UnreadableFileIsNamed) {
  try {
    LoadSuiteFile("/nonexistent/suite.yaml");
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/suite.yaml: cannot read"),
              std::string::npos);
  }
}

}  // namespace
}  // namespace mnemo::experiments
