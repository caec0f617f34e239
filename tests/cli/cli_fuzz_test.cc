// Issue 9, "Fuzzing the whole command line": every subcommand of the real binary is run with a
// generated set of bad arguments (unknown flags, wrong types, out-of-range and non-finite numbers,
// missing values, missing / directory / FIFO / device / empty paths). Each run must end by itself
// within a few seconds with a usage error (exit 2, never a signal or a status >= 128), say which
// argument is wrong, print no sanitizer report, and change no file in the sandbox it runs in.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <string>
#include <vector>

#include "tests/cli/run_binary.h"

namespace {

using mnemo::clitest::Changed;
using mnemo::clitest::HasSanitizerReport;
using mnemo::clitest::MakeCharDevice;
using mnemo::clitest::RunMnemo;
using mnemo::clitest::RunOptions;
using mnemo::clitest::RunResult;
using mnemo::clitest::Snapshot;
using mnemo::clitest::TempDir;
using mnemo::clitest::WriteFile;

enum class Kind { kUint, kInt, kEnum, kClaim, kOption, kOutput, kInput, kEnvId };

struct OptionSpec {
  std::string flag;  // "" for the positional ID
  Kind kind;
};

struct CommandSpec {
  std::vector<std::string> words;  // e.g. {"env", "rollout"}
  std::vector<std::string> base;   // valid arguments the bad one is added to
  std::vector<OptionSpec> options;
};

struct Case {
  std::vector<std::string> args;
  std::vector<std::string> names;  // the message must contain one of these
};

std::vector<std::string> BadValues(Kind kind, const TempDir& box, bool have_devices) {
  const std::vector<std::string> numbers = {
      "-1", "1e400", "inf", "nan", "abc", "", "99999999999999999999999", "1.5", "0x10", "-inf"};
  switch (kind) {
    case Kind::kUint:
      return numbers;
    case Kind::kInt:
      return {"-1", "0", "1e400", "inf", "nan", "abc", "", "99999999999", "1.5", "-2147483649"};
    case Kind::kEnum:
      return {"", "nope", "DEFAULT ", "1", "deep\n"};
    case Kind::kClaim:
      return {"", "nope", "B.9", "B55", ".", "fixed_point"};
    case Kind::kOption:
      return {"",
              "=",
              "novalue",
              "=1",
              "ctrl_cost_weight=inf",
              "ctrl_cost_weight=-inf",
              "ctrl_cost_weight=nan",
              "ctrl_cost_weight=1e400",
              "ctrl_cost_weight=abc",
              "healthy_z_range=1,0",
              "healthy_z_range=0.7,1e400",
              "max_episode_steps=-1",
              "max_episode_steps=1.5",
              "max_episode_steps=1e12",
              "no_such_option=1",
              "terminate_when_unhealthy=maybe"};
    case Kind::kOutput: {
      std::vector<std::string> paths = {"", box.path(), box / "dir", box / "missing/out.txt",
                                        box / "input.jsonl/x"};
      return paths;
    }
    case Kind::kInput: {
      std::vector<std::string> paths = {"", box.path(), box / "dir", box / "missing.jsonl",
                                        box / "input.jsonl/x"};
      if (have_devices) paths.push_back(box / "input.jsonl");  // with --output the same file
      return paths;
    }
    case Kind::kEnvId:
      return {"", "Hopper-v9", "hopper-v4", "-", "../Hopper-v4", "Hopper-v4\n"};
  }
  return {};
}

std::vector<Case> GenerateCases(const TempDir& box, bool have_devices) {
  const std::vector<CommandSpec> commands = {
      {{"audit"},
       {"--claim", "B5"},
       {{"--claim", Kind::kClaim},
        {"--depth", Kind::kEnum},
        {"--seed", Kind::kUint},
        {"--json", Kind::kOutput},
        {"--markdown", Kind::kOutput}}},
      {{"env", "list"}, {}, {}},
      {{"env", "describe"}, {"Hopper-v4"}, {{"", Kind::kEnvId}, {"-o", Kind::kOption}}},
      {{"env", "rollout"},
       {"Hopper-v4", "--episodes", "1", "--max-steps", "5"},
       {{"", Kind::kEnvId},
        {"--policy", Kind::kEnum},
        {"--episodes", Kind::kInt},
        {"--max-steps", Kind::kInt},
        {"--seed", Kind::kUint},
        {"-o", Kind::kOption},
        {"--csv", Kind::kOutput}}},
      {{"oracle"},
       {"--input", box / "input.jsonl", "--output", box / "out.jsonl"},
       {{"--input", Kind::kInput}, {"--output", Kind::kOutput}}},
  };
  std::vector<Case> cases;
  for (const CommandSpec& command : commands) {
    const auto with = [&](std::vector<std::string> extra, std::vector<std::string> names,
                          bool keep_base = true) {
      Case c;
      c.args = command.words;
      std::vector<std::string> base = keep_base ? command.base : std::vector<std::string>{};
      // A bad positional id replaces the valid one.
      if (!extra.empty() && !keep_base) base.clear();
      c.args.insert(c.args.end(), base.begin(), base.end());
      c.args.insert(c.args.end(), extra.begin(), extra.end());
      c.names = std::move(names);
      cases.push_back(std::move(c));
    };
    // Unknown flags, a value given to a flag that takes none, stray words.
    with({"--bogus"}, {"--bogus"});
    with({"--bogus=1"}, {"--bogus"});
    with({"-z"}, {"-z"});
    with({"stray", "words"}, {"stray"});
    for (const OptionSpec& option : command.options) {
      if (option.flag.empty()) {
        std::vector<std::string> rest(command.base.begin() + 1, command.base.end());
        for (const std::string& value : BadValues(option.kind, box, have_devices)) {
          std::vector<std::string> extra = {value};
          extra.insert(extra.end(), rest.begin(), rest.end());
          with(extra, {"'" + value.substr(0, value.find('\n')), "ID"}, false);
        }
        continue;
      }
      // A missing value: the flag last.
      with({option.flag}, {option.flag});
      for (const std::string& value : BadValues(option.kind, box, have_devices)) {
        std::vector<std::string> names = {option.flag};
        if (option.kind == Kind::kOption && value.find('=') != std::string::npos &&
            value.find('=') > 0)
          names.push_back(value.substr(0, value.find('=')));
        with({option.flag, value}, names);
        // The same bad value in the --flag=value spelling.
        if (option.flag.rfind("--", 0) == 0) with({option.flag + "=" + value}, names);
      }
    }
    // A FIFO or a device as an output next to a bad argument: the argument is refused before the
    // output is opened (opening a FIFO would wait for a reader).
    for (const OptionSpec& option : command.options) {
      if (option.kind != Kind::kOutput) continue;
      for (const std::string& target : {box / "fifo", box / "null"}) {
        if (target == box / "null" && !have_devices) continue;
        with({option.flag, target, "--bogus"}, {"--bogus", option.flag});
      }
    }
  }
  // The top level.
  cases.push_back({{"orcale"}, {"orcale"}});
  cases.push_back({{"--bogus"}, {"--bogus"}});
  cases.push_back({{"env", "nope"}, {"nope"}});
  cases.push_back({{""}, {"''"}});
  return cases;
}

TEST(CliFuzz, EveryBadArgumentIsAnsweredCleanly) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  TempDir box("fuzz");
  WriteFile(box / "input.jsonl", "{\"id\":1,\"op\":\"ops\"}\n");
  std::filesystem::create_directory(box / "dir");
  ASSERT_EQ(mkfifo((box / "fifo").c_str(), 0600), 0);
  const bool have_devices = MakeCharDevice(box / "null", 1, 3);
  WriteFile(box / "unreadable.jsonl", "{}\n");
  chmod((box / "unreadable.jsonl").c_str(), 0);

  const std::vector<Case> cases = GenerateCases(box, have_devices);
  ASSERT_GT(cases.size(), 150u);
  const auto before = Snapshot(box.path());
  int failures = 0;
  for (const Case& c : cases) {
    RunOptions options;
    options.cwd = box.path();  // a stray relative write would land in the sandbox
    options.timeout_seconds = 5;
    const RunResult run = RunMnemo(c.args, options);
    std::string line;
    for (const std::string& a : c.args) line += "'" + a + "' ";
    bool named = false;
    for (const std::string& name : c.names) named |= run.err.find(name) != std::string::npos;
    const bool ok = run.Exited() && run.exit_code == 2 && !HasSanitizerReport(run.err) && named &&
                    run.out.empty();
    EXPECT_TRUE(ok) << "mnemo " << line << "\n" << run.Describe();
    const auto after = Snapshot(box.path());
    EXPECT_EQ(Changed(before, after), std::vector<std::string>{}) << "mnemo " << line;
    if (!ok && ++failures > 20) break;  // enough to see the pattern
  }
}

}  // namespace
