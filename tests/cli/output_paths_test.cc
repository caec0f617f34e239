// Issue 9 items 1-4: where `mnemo audit`, `mnemo oracle` and `mnemo env rollout` write their
// results (cli/common/output_file.h), run on the real binary. Devices are made with mknod in a
// temporary folder (1,3 = null, 1,7 = full; Linux devices.txt), never the machine's /dev/null.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "tests/cli/run_binary.h"

namespace {

using mnemo::clitest::Changed;
using mnemo::clitest::MakeCharDevice;
using mnemo::clitest::ReadFile;
using mnemo::clitest::RunMnemo;
using mnemo::clitest::RunOptions;
using mnemo::clitest::RunResult;
using mnemo::clitest::Snapshot;
using mnemo::clitest::TempDir;
using mnemo::clitest::WriteFile;

using mnemo::clitest::Contains;

mode_t TypeOf(const std::string& path) {
  struct stat st {};
  if (lstat(path.c_str(), &st) != 0) return 0;
  return st.st_mode & S_IFMT;
}

// The files of `dir` (names only), to show that no temporary is left behind.
std::vector<std::string> Names(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

const char* kOpsRequest = "{\"id\":1,\"op\":\"ops\"}\n";

TEST(CliOutput, AuditWritesThroughASymlinkAndKeepsTheLink) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  TempDir dir("symlink");
  WriteFile(dir / "real.json", "old\n");
  std::filesystem::create_symlink("real.json", dir / "link.json");
  const RunResult run = RunMnemo({"audit", "--claim", "B5", "--json", dir / "link.json"});
  ASSERT_EQ(run.exit_code, 0) << run.Describe();
  EXPECT_EQ(TypeOf(dir / "link.json"), S_IFLNK);
  const nlohmann::json ledger = nlohmann::json::parse(ReadFile(dir / "real.json"));
  EXPECT_EQ(ledger["claims"][0]["id"], "B5");
  EXPECT_EQ(Names(dir.path()), (std::vector<std::string>{"link.json", "real.json"}));
  // A dangling link is written through as well: its target is created.
  std::filesystem::create_symlink("made.md", dir / "dangling.md");
  const RunResult md = RunMnemo({"audit", "--claim", "B5", "--markdown", dir / "dangling.md"});
  ASSERT_EQ(md.exit_code, 0) << md.Describe();
  EXPECT_EQ(TypeOf(dir / "dangling.md"), S_IFLNK);
  EXPECT_TRUE(Contains(ReadFile(dir / "made.md"), "B5"));
}

TEST(CliOutput, ReplacedFileKeepsItsPermissions) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  TempDir dir("mode");
  WriteFile(dir / "answers.jsonl", "old\n");
  chmod((dir / "answers.jsonl").c_str(), 0640);
  RunOptions options;
  options.stdin_data = kOpsRequest;
  const RunResult run = RunMnemo({"oracle", "--output", dir / "answers.jsonl"}, options);
  ASSERT_EQ(run.exit_code, 0) << run.Describe();
  struct stat st {};
  ASSERT_EQ(stat((dir / "answers.jsonl").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640u);
  EXPECT_EQ(nlohmann::json::parse(ReadFile(dir / "answers.jsonl"))["ok"], true);
  EXPECT_EQ(Names(dir.path()), (std::vector<std::string>{"answers.jsonl"}));
}

TEST(CliOutput, CharacterDeviceIsWrittenDirectlyNotReplaced) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  TempDir dir("device");
  if (!MakeCharDevice(dir / "null", 1, 3)) MNEMO_SKIP_OR_FAIL("mknod needs CAP_MKNOD");
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"audit", "--claim", "B5", "--json", dir / "null"},
        std::vector<std::string>{"audit", "--claim", "B5", "--markdown", dir / "null"},
        std::vector<std::string>{"env", "rollout", "CartPole-v1", "--episodes", "1", "--csv",
                                 dir / "null"}}) {
    const RunResult run = RunMnemo(args);
    EXPECT_EQ(run.exit_code, 0) << args[0] << " " << run.Describe();
    EXPECT_EQ(TypeOf(dir / "null"), S_IFCHR) << args[0] << " replaced the device";
  }
  RunOptions options;
  options.stdin_data = kOpsRequest;
  EXPECT_EQ(RunMnemo({"oracle", "--output", dir / "null"}, options).exit_code, 0);
  EXPECT_EQ(TypeOf(dir / "null"), S_IFCHR);
  EXPECT_EQ(Names(dir.path()), (std::vector<std::string>{"null"}));
}

TEST(CliOutput, FifoIsWrittenDirectly) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  TempDir dir("fifo");
  ASSERT_EQ(mkfifo((dir / "pipe").c_str(), 0600), 0);
  std::string received;
  std::thread reader([&] { received = ReadFile(dir / "pipe"); });  // open blocks for the writer
  const RunResult run = RunMnemo({"audit", "--claim", "B5", "--json", dir / "pipe"});
  reader.join();
  ASSERT_EQ(run.exit_code, 0) << run.Describe();
  EXPECT_EQ(nlohmann::json::parse(received)["claims"][0]["id"], "B5");
  EXPECT_EQ(TypeOf(dir / "pipe"), S_IFIFO);
  EXPECT_EQ(Names(dir.path()), (std::vector<std::string>{"pipe"}));
}

TEST(CliOutput, UnusablePathsAreRefusedBeforeTheWorkStarts) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  TempDir dir("refused");
  WriteFile(dir / "keep.txt", "keep\n");
  const auto before = Snapshot(dir.path());
  struct Case {
    std::vector<std::string> args;
    std::string option, problem;
  };
  const std::vector<Case> cases = {
      // Without --claim the whole audit would run for ~10 s before writing.
      {{"audit", "--json", dir.path()}, "--json", "is a directory"},
      {{"audit", "--depth", "deep", "--markdown", dir.path()}, "--markdown", "is a directory"},
      {{"audit", "--json", dir / "no/such/dir/x.json"}, "--json", "No such file or directory"},
      {{"audit", "--json", dir / "keep.txt/x.json"}, "--json", "Not a directory"},
      {{"audit", "--json", dir / "same.json", "--markdown", dir / "same.json"},
       "--markdown",
       "the same file"},
      {{"audit", "--json", ""}, "--json", "empty path"},
      {{"oracle", "--output", ""}, "--output", "empty path"},
      {{"env", "rollout", "Hopper-v4", "--csv", ""}, "--csv", "empty path"},
      {{"env", "rollout", "Hopper-v4", "--csv", dir.path()}, "--csv", "is a directory"},
      {{"oracle", "--output", dir.path()}, "--output", "is a directory"},
      {{"oracle", "--input", dir.path()}, "--input", "is a directory"},
      {{"oracle", "--input", "."}, "--input", "is a directory"},
      {{"oracle", "--input", dir / "missing.jsonl"}, "--input", "No such file or directory"},
  };
  for (const Case& c : cases) {
    const RunResult run = RunMnemo(c.args, RunOptions().Cwd(dir.path()).Timeout(5));
    EXPECT_EQ(run.exit_code, 2) << c.args[0] << " " << c.option << " " << run.Describe();
    EXPECT_TRUE(Contains(run.err, c.option) && Contains(run.err, c.problem))
        << c.option << ": " << run.err;
    EXPECT_LT(run.seconds, 3.0) << c.option << ": the work started before the check";
    EXPECT_EQ(run.out, "") << c.option;
  }
  EXPECT_EQ(Changed(before, Snapshot(dir.path())), std::vector<std::string>{});
}

TEST(CliOutput, WriteErrorsExitNonZeroWithTheReason) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  TempDir dir("full");
  if (!MakeCharDevice(dir / "full", 1, 7)) MNEMO_SKIP_OR_FAIL("mknod needs CAP_MKNOD");
  const std::string full = dir / "full";
  struct Case {
    std::vector<std::string> args;
    bool stdout_to_full;
    std::string names;
  };
  const std::vector<Case> cases = {
      {{"oracle", "--output", full}, false, "--output"},
      {{"oracle"}, true, "standard output"},
      {{"env", "rollout", "Hopper-v4", "--episodes", "1", "--csv", full}, false, "--csv"},
      {{"env", "rollout", "Hopper-v4", "--episodes", "1"}, true, "standard output"},
      {{"env", "list"}, true, "standard output"},
      {{"audit", "--claim", "B5", "--json", full}, false, "--json"},
      {{"audit", "--claim", "B5", "--markdown", full}, false, "--markdown"},
      {{"audit", "--list"}, true, "standard output"},
      {{"--help"}, true, "standard output"},
  };
  for (const Case& c : cases) {
    RunOptions options;
    options.stdin_data = kOpsRequest;
    if (c.stdout_to_full) options.stdout_path = full;
    const RunResult run = RunMnemo(c.args, options);
    EXPECT_EQ(run.exit_code, 1) << c.args[0] << " " << c.names << " " << run.Describe();
    EXPECT_TRUE(Contains(run.err, c.names) && Contains(run.err, "No space left on device"))
        << c.args[0] << ": " << run.err;
  }
  EXPECT_EQ(Names(dir.path()), (std::vector<std::string>{"full"}));
}

TEST(CliOutput, OracleRefusesToWriteOverItsInput) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  TempDir dir("same");
  const std::string requests = dir / "requests.jsonl";
  WriteFile(requests, kOpsRequest);
  std::filesystem::create_symlink("requests.jsonl", dir / "link.jsonl");
  std::filesystem::create_hard_link(requests, dir / "hard.jsonl");
  for (const std::string& output : {requests, dir / "link.jsonl", dir / "hard.jsonl"}) {
    const RunResult run = RunMnemo({"oracle", "--input", requests, "--output", output});
    EXPECT_EQ(run.exit_code, 2) << output << run.Describe();
    EXPECT_TRUE(Contains(run.err, "same file")) << run.err;
  }
  const RunResult piped = RunMnemo({"oracle", "--output", requests},
                                   RunOptions().StdinFile(requests));  // --output f < f
  EXPECT_EQ(piped.exit_code, 2) << piped.Describe();
  EXPECT_EQ(ReadFile(requests), kOpsRequest);
  // A different output is fine, and the answer arrives.
  const RunResult ok = RunMnemo({"oracle", "--input", requests, "--output", dir / "out.jsonl"});
  ASSERT_EQ(ok.exit_code, 0) << ok.Describe();
  EXPECT_EQ(nlohmann::json::parse(ReadFile(dir / "out.jsonl"))["id"], 1);
}

TEST(CliOutput, InterruptedOracleLeavesNoTemporaryAndKeepsTheOldFile) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  TempDir dir("interrupt");
  WriteFile(dir / "answers.jsonl", "previous answers\n");
  ASSERT_EQ(mkfifo((dir / "requests").c_str(), 0600), 0);
  // Hold the FIFO open for writing (O_RDWR does not wait for a reader) and send nothing: the oracle
  // waits for its first request with its temporary open. SIGTERM goes once the temporary is there,
  // however long the (sanitized, loaded) binary took to start.
  const int fifo = open((dir / "requests").c_str(), O_RDWR);
  ASSERT_GE(fifo, 0) << std::strerror(errno);
  const auto temporary_exists = [&] {
    for (const std::string& name : Names(dir.path()))
      if (name.rfind(".answers.jsonl.tmp", 0) == 0) return true;
    return false;
  };
  RunOptions options;
  options.timeout_seconds = 60.0;
  options.interrupt_when = temporary_exists;
  options.interrupt_signal = SIGTERM;
  const RunResult run =
      RunMnemo({"oracle", "--input", dir / "requests", "--output", dir / "answers.jsonl"}, options);
  close(fifo);
  EXPECT_TRUE(run.interrupted) << "the oracle writes a regular file through a temporary\n"
                               << run.Describe();
  EXPECT_FALSE(run.timed_out);
  EXPECT_EQ(run.signal, SIGTERM) << run.Describe();
  EXPECT_EQ(ReadFile(dir / "answers.jsonl"), "previous answers\n");
  EXPECT_EQ(Names(dir.path()), (std::vector<std::string>{"answers.jsonl", "requests"}));
}

}  // namespace
