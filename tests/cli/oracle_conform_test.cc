// `mnemo oracle conform` (docs/oracle-conformance.md), run as the real binary against candidates:
// the fast backend (passes at float tolerances, fails at double ones), the reference itself
// (exact), a numpy candidate (passes), a broken one (caught, shrunk to one dimension, for the right
// ops), and candidates that crash, hang, flood, answer out of order or answer garbage, each
// reported as such within a bounded time. Case counts are small: under the asan preset the binary
// is the ASan build.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli/oracle/json_io.h"
#include "cli/oracle/oracle.h"
#include "tests/cli/run_binary.h"
#include "tests/support/testing.h"

namespace mnemo::oracle {
namespace {

std::string ConformCandidatePath(const std::string& name) {
  return std::string(MNEMO_SOURCE_DIR) + "/tests/cli/conform_candidates/" + name;
}

std::string ConformQuoted(const std::string& s) {
  return "'" + s + "'";
}

// A python3 that can run the candidates (with numpy when asked), or "".
std::string ConformPython(bool numpy) {
  std::vector<std::string> interpreters;
  if (const char* pot = std::getenv("MNEMO_POT_PYTHON"); pot != nullptr && *pot != '\0')
    interpreters.emplace_back(pot);
  interpreters.emplace_back("/usr/bin/python3");
  interpreters.emplace_back("python3");
  for (const std::string& python : interpreters) {
    const std::string probe =
        ConformQuoted(python) + (numpy ? " -c 'import numpy'" : " -c 'import json'");
    const clitest::RunResult r = clitest::RunBinary("/bin/sh", {"-c", probe + " 2>/dev/null"},
                                                    clitest::RunOptions().Timeout(30));
    if (r.Exited() && r.exit_code == 0) return python;
  }
  return "";
}

#define CONFORM_REQUIRE_PYTHON(var, numpy)                                             \
  const std::string var = ConformPython(numpy);                                        \
  if (var.empty()) {                                                                   \
    MNEMO_SKIP_OR_FAIL(numpy ? "no python3 with numpy (apt-get install python3-numpy)" \
                             : "no python3");                                          \
    return;                                                                            \
  }

// The per-op rows of the report's table: op → {cases, passes, refused, mismatches}.
std::map<std::string, std::vector<long>> ConformTable(const std::string& report) {
  std::map<std::string, std::vector<long>> rows;
  std::istringstream in(report);
  std::string line;
  bool in_table = false;
  while (std::getline(in, line)) {
    if (line.rfind("op ", 0) == 0) {
      in_table = true;
      continue;
    }
    if (!in_table || line.rfind("result:", 0) == 0) continue;
    std::istringstream fields(line);
    std::string op;
    long cases = 0, passes = 0, refused = 0, mismatches = 0;
    if (fields >> op >> cases >> passes >> refused >> mismatches)
      rows[op] = {cases, passes, refused, mismatches};
  }
  return rows;
}

// The JSON of the "  request:   {...}" line that follows "shrunk in" for `op`'s MISMATCH block.
Json ConformShrunkRequest(const std::string& report, const std::string& op) {
  const std::size_t block = report.find("MISMATCH " + op + ",");
  if (block == std::string::npos) return nullptr;
  const std::size_t shrunk = report.find("shrunk in", block);
  if (shrunk == std::string::npos) return nullptr;
  const std::string marker = "request:   ";
  const std::size_t at = report.find(marker, shrunk);
  if (at == std::string::npos) return nullptr;
  const std::size_t start = at + marker.size();
  return Json::parse(report.substr(start, report.find('\n', start) - start));
}

std::string ConformFastCandidate() {
  return ConformQuoted(clitest::MnemoBinary()) + " oracle --backend fast";
}

TEST(OracleConform, FastBackendPassesAtFloatTolerances) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const clitest::RunResult r =
      clitest::RunMnemo({"oracle", "conform", "--candidate", ConformFastCandidate(), "--cases",
                         "20", "--rtol", "1e-5", "--atol", "1e-6"},
                        clitest::RunOptions().Timeout(120));
  ASSERT_TRUE(r.Exited()) << r.Describe();
  EXPECT_EQ(r.exit_code, 0) << r.Describe();
  EXPECT_TRUE(clitest::Contains(r.out, "result: PASS")) << r.out;
  const auto table = ConformTable(r.out);
  for (const char* op :
       {"similarity", "retrieve", "fuse_gradient", "perturb_action", "gaussian_prox"}) {
    ASSERT_TRUE(table.count(op)) << op << "\n" << r.out;
    const std::vector<long>& row = table.at(op);
    EXPECT_GT(row[0], 20) << op;      // the edge cases and 20 random ones
    EXPECT_EQ(row[1], row[0]) << op;  // all pass
    EXPECT_GT(row[1], row[2]) << op;  // and not only by both refusing
    EXPECT_GT(row[2], 0) << op;       // invalid requests were sent too
  }
  EXPECT_EQ(table.size(), 5u) << r.out;  // the fast backend claims exactly these
  EXPECT_FALSE(clitest::HasSanitizerReport(r.err)) << r.err;
}

TEST(OracleConform, FastBackendFailsAtDoubleTolerances) {
  // The float32 kernels differ from the double reference by ~1e-8 relative: at 1e-9 the harness
  // must see it (the comparison is not vacuous) and shrink it.
  MNEMO_REQUIRE_MNEMO_BINARY();
  const clitest::RunResult r =
      clitest::RunMnemo({"oracle", "conform", "--candidate", ConformFastCandidate(), "--ops",
                         "fuse_gradient", "--cases", "10", "--rtol", "1e-9", "--atol", "1e-12"},
                        clitest::RunOptions().Timeout(120));
  ASSERT_TRUE(r.Exited()) << r.Describe();
  EXPECT_EQ(r.exit_code, 1) << r.Describe();
  EXPECT_TRUE(clitest::Contains(r.out, "MISMATCH fuse_gradient")) << r.out;
  const Json shrunk = ConformShrunkRequest(r.out, "fuse_gradient");
  ASSERT_TRUE(shrunk.is_object()) << r.out;
  EXPECT_EQ(shrunk["grad"].size(), 1u) << shrunk.dump();
  EXPECT_TRUE(clitest::Contains(r.out, "result: FAIL (mismatches in fuse_gradient)")) << r.out;
}

TEST(OracleConform, ReferenceAgainstItselfAgreesBitForBit) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const clitest::RunResult r = clitest::RunMnemo(
      {"oracle", "conform", "--candidate", ConformQuoted(clitest::MnemoBinary()) + " oracle",
       "--cases", "8", "--rtol", "0", "--atol", "0"},
      clitest::RunOptions().Timeout(120));
  ASSERT_TRUE(r.Exited()) << r.Describe();
  EXPECT_EQ(r.exit_code, 0) << r.Describe();
  const auto table = ConformTable(r.out);
  EXPECT_EQ(table.size(), 11u) << r.out;  // every reference op but `ops`
  for (const auto& [op, row] : table) EXPECT_EQ(row[3], 0) << op;
}

TEST(OracleConform, SameSeedSendsTheSameRequests) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const std::vector<std::string> args = {
      "oracle",  "conform", "--candidate", ConformFastCandidate(),
      "--cases", "15",      "--seed",      "7",
      "--rtol",  "1e-9",    "--atol",      "1e-12"};
  const clitest::RunResult a = clitest::RunMnemo(args, clitest::RunOptions().Timeout(120));
  const clitest::RunResult b = clitest::RunMnemo(args, clitest::RunOptions().Timeout(120));
  ASSERT_TRUE(a.Exited() && b.Exited()) << a.Describe() << b.Describe();
  EXPECT_EQ(a.exit_code, 1);  // float vs double at 1e-9: mismatches, shrunk the same way twice
  EXPECT_EQ(a.out, b.out);
}

TEST(OracleConform, NumpyCandidatePasses) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  CONFORM_REQUIRE_PYTHON(python, true);
  const clitest::RunResult r = clitest::RunMnemo(
      {"oracle", "conform", "--candidate",
       ConformQuoted(python) + " " + ConformQuoted(ConformCandidatePath("numpy_gaussians.py")),
       "--cases", "40"},
      clitest::RunOptions().Timeout(120));
  ASSERT_TRUE(r.Exited()) << r.Describe();
  EXPECT_EQ(r.exit_code, 0) << r.Describe();
  const auto table = ConformTable(r.out);
  ASSERT_EQ(table.size(), 3u) << r.out;
  for (const char* op : {"gaussian_w2", "gaussian_kl", "gaussian_barycenter"}) {
    ASSERT_TRUE(table.count(op)) << r.out;
    EXPECT_EQ(table.at(op)[3], 0) << op;
    EXPECT_GT(table.at(op)[1], table.at(op)[2]) << op;  // valid requests passed, not only errors
  }
}

TEST(OracleConform, BrokenCandidateIsCaughtAndShrunkToOneDimension) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  CONFORM_REQUIRE_PYTHON(python, true);
  const clitest::RunResult r = clitest::RunMnemo(
      {"oracle", "conform", "--candidate",
       ConformQuoted(python) + " " + ConformQuoted(ConformCandidatePath("numpy_gaussians.py")) +
           " --broken",
       "--cases", "30"},
      clitest::RunOptions().Timeout(120));
  ASSERT_TRUE(r.Exited()) << r.Describe();
  EXPECT_EQ(r.exit_code, 1) << r.Describe();
  EXPECT_TRUE(clitest::Contains(r.out, "result: FAIL (mismatches in gaussian_w2, gaussian_kl)"))
      << r.out;
  EXPECT_FALSE(clitest::Contains(r.out, "MISMATCH gaussian_barycenter")) << r.out;
  const auto table = ConformTable(r.out);
  ASSERT_TRUE(table.count("gaussian_barycenter")) << r.out;
  EXPECT_EQ(table.at("gaussian_barycenter")[3], 0);

  for (const char* op : {"gaussian_w2", "gaussian_kl"}) {
    const Json shrunk = ConformShrunkRequest(r.out, op);
    ASSERT_TRUE(shrunk.is_object()) << op << "\n" << r.out;
    EXPECT_EQ(shrunk["op"], op);
    for (const char* field : {"mean_a", "std_a", "mean_b", "std_b"})
      EXPECT_EQ(shrunk[field].size(), 1u) << op << " " << shrunk.dump();
  }
  // The shrunk w2 case still shows the planted bug: the candidate's value is ‖Δμ‖² − ‖Δσ‖², i.e.
  // the reference's with the std term's sign flipped; and it needs a std difference to show.
  const Json w2 = ConformShrunkRequest(r.out, "gaussian_w2");
  EXPECT_NE(w2["std_a"][0].get<double>(), w2["std_b"][0].get<double>()) << w2.dump();
  // The shrunk KL case's candidate answer is the reference's KL(b ‖ a): the swapped direction.
  Json kl = ConformShrunkRequest(r.out, "gaussian_kl");
  const std::size_t block = r.out.find("MISMATCH gaussian_kl,");
  const std::size_t cand_at = r.out.find("candidate: ", r.out.find("shrunk in", block));
  ASSERT_NE(cand_at, std::string::npos);
  const std::size_t cand_start = cand_at + std::string("candidate: ").size();
  const Json candidate =
      Json::parse(r.out.substr(cand_start, r.out.find('\n', cand_start) - cand_start));
  Json swapped = kl;
  swapped["mean_a"] = kl["mean_b"];
  swapped["std_a"] = kl["std_b"];
  swapped["mean_b"] = kl["mean_a"];
  swapped["std_b"] = kl["std_a"];
  const Json reverse = Json::parse(HandleLine(Serialize(swapped)));
  ASSERT_TRUE(reverse["ok"].get<bool>()) << reverse.dump();
  EXPECT_NEAR(candidate["kl"].get<double>(), reverse["kl"].get<double>(),
              1e-12 * std::abs(reverse["kl"].get<double>()));
}

clitest::RunResult ConformMisbehaving(const std::string& python,
                                      const std::string& mode,
                                      std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {"oracle",
                                   "conform",
                                   "--candidate",
                                   ConformQuoted(python) + " " +
                                       ConformQuoted(ConformCandidatePath("misbehaving.py")) +
                                       " --mode " + mode + " --after 2",
                                   "--cases",
                                   "5"};
  args.insert(args.end(), extra.begin(), extra.end());
  return clitest::RunMnemo(args, clitest::RunOptions().Timeout(60));
}

TEST(OracleConform, ExitingCandidateIsACrashWithItsStatusAndLastRequest) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  CONFORM_REQUIRE_PYTHON(python, false);
  const clitest::RunResult r = ConformMisbehaving(python, "exit");
  ASSERT_TRUE(r.Exited()) << r.Describe();
  EXPECT_EQ(r.exit_code, 4) << r.Describe();
  EXPECT_TRUE(clitest::Contains(r.out, "CRASH: the candidate exited with status 3 after 3 answers"))
      << r.out;
  // The handshake (id 0) and two answers (ids 1, 2): request 3 is the last one sent.
  EXPECT_TRUE(clitest::Contains(r.out, "last request sent: {\"id\":3,\"op\":\"gaussian_w2\""))
      << r.out;
}

TEST(OracleConform, SegfaultingCandidateIsACrashNamingTheSignal) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  CONFORM_REQUIRE_PYTHON(python, false);
  const clitest::RunResult r = ConformMisbehaving(python, "segv");
  ASSERT_TRUE(r.Exited()) << r.Describe();
  EXPECT_EQ(r.exit_code, 4) << r.Describe();
  EXPECT_TRUE(clitest::Contains(r.out, "CRASH")) << r.out;
  EXPECT_TRUE(clitest::Contains(r.out, "signal 11")) << r.out;
}

TEST(OracleConform, HangingCandidateTimesOutAndIsKilledWithinBoundedTime) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  CONFORM_REQUIRE_PYTHON(python, false);
  const clitest::RunResult r = ConformMisbehaving(python, "hang", {"--timeout", "1"});
  // The candidate sleeps for an hour with our stderr: had the harness not killed it, RunBinary
  // would still be waiting for that stream to close (and report timed_out at 60 s).
  ASSERT_TRUE(r.Exited()) << r.Describe();
  EXPECT_EQ(r.exit_code, 5) << r.Describe();
  EXPECT_TRUE(clitest::Contains(r.out, "TIMEOUT: no answer within 1 s (after 3 answers)")) << r.out;
  EXPECT_LT(r.seconds, 20.0);  // start-up + 3 answers + the 1 s timeout + the kill
}

TEST(OracleConform, FloodingCandidateIsStoppedAtTheLineCap) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  CONFORM_REQUIRE_PYTHON(python, false);
  const clitest::RunResult r = ConformMisbehaving(python, "flood", {"--max-line-bytes", "65536"});
  ASSERT_TRUE(r.Exited()) << r.Describe();
  EXPECT_EQ(r.exit_code, 3) << r.Describe();
  EXPECT_TRUE(clitest::Contains(
      r.out, "FLOOD: the candidate wrote more than 65536 bytes without a newline"))
      << r.out;
  EXPECT_LT(r.seconds, 20.0);
}

TEST(OracleConform, StaleAnswerIsReportedOutOfOrder) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  CONFORM_REQUIRE_PYTHON(python, false);
  const clitest::RunResult r = ConformMisbehaving(python, "out_of_order");
  ASSERT_TRUE(r.Exited()) << r.Describe();
  EXPECT_EQ(r.exit_code, 3) << r.Describe();
  EXPECT_TRUE(
      clitest::Contains(r.out, "OUT OF ORDER: expected the answer to id 3, got one with id 2"))
      << r.out;
}

TEST(OracleConform, NonJsonAnswerIsMalformed) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  CONFORM_REQUIRE_PYTHON(python, false);
  const clitest::RunResult r = ConformMisbehaving(python, "malformed");
  ASSERT_TRUE(r.Exited()) << r.Describe();
  EXPECT_EQ(r.exit_code, 3) << r.Describe();
  EXPECT_TRUE(clitest::Contains(r.out, "MALFORMED answer: not JSON")) << r.out;
  EXPECT_TRUE(clitest::Contains(r.out, "the answer: this is not JSON")) << r.out;
}

TEST(OracleConform, DeeplyNestedAnswerIsMalformedNotAStackOverflow) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  CONFORM_REQUIRE_PYTHON(python, false);
  const clitest::RunResult r = ConformMisbehaving(python, "deep");
  ASSERT_TRUE(r.Exited()) << r.Describe();
  EXPECT_EQ(r.exit_code, 3) << r.Describe();
  EXPECT_TRUE(clitest::Contains(r.out, "MALFORMED answer: nested deeper than 64 levels")) << r.out;
}

TEST(OracleConform, CandidateThatCannotStartIsACrash) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const clitest::RunResult r = clitest::RunMnemo(
      {"oracle", "conform", "--candidate", "/nonexistent/conform-candidate", "--cases", "1"},
      clitest::RunOptions().Timeout(60));
  ASSERT_TRUE(r.Exited()) << r.Describe();
  EXPECT_EQ(r.exit_code, 4) << r.Describe();
  EXPECT_TRUE(clitest::Contains(r.out, "exited with status 127 after 0 answers")) << r.out;
}

TEST(OracleConform, OpsOptionIsCheckedAgainstTheHarnessAndTheCandidate) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  // Known to the harness but not served by the fast backend.
  const clitest::RunResult unclaimed = clitest::RunMnemo(
      {"oracle", "conform", "--candidate", ConformFastCandidate(), "--ops", "gaussian_kl"},
      clitest::RunOptions().Timeout(60));
  ASSERT_TRUE(unclaimed.Exited()) << unclaimed.Describe();
  EXPECT_EQ(unclaimed.exit_code, 2);
  EXPECT_TRUE(
      clitest::Contains(unclaimed.out, "--ops: the candidate does not claim \"gaussian_kl\""))
      << unclaimed.out;
  // Unknown to the harness: refused before the candidate starts.
  const clitest::RunResult unknown = clitest::RunMnemo(
      {"oracle", "conform", "--candidate", ConformFastCandidate(), "--ops", "similarity,simlarity"},
      clitest::RunOptions().Timeout(60));
  ASSERT_TRUE(unknown.Exited()) << unknown.Describe();
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_TRUE(clitest::Contains(unknown.err, "--ops: unknown op \"simlarity\"")) << unknown.err;
}

TEST(OracleConform, BadOptionsNameTheOptionAndValue) {
  MNEMO_REQUIRE_MNEMO_BINARY();
  const clitest::RunResult rtol = clitest::RunMnemo(
      {"oracle", "conform", "--candidate", ConformFastCandidate(), "--rtol", "-1"});
  ASSERT_TRUE(rtol.Exited()) << rtol.Describe();
  EXPECT_EQ(rtol.exit_code, 2);
  EXPECT_TRUE(clitest::Contains(rtol.err, "--rtol: must be finite and >= 0 (got -1)")) << rtol.err;
  const clitest::RunResult timeout = clitest::RunMnemo(
      {"oracle", "conform", "--candidate", ConformFastCandidate(), "--timeout", "0"});
  EXPECT_EQ(timeout.exit_code, 2);
  EXPECT_TRUE(clitest::Contains(timeout.err, "--timeout: must be in (0, 86400] seconds (got 0)"))
      << timeout.err;
  const clitest::RunResult missing = clitest::RunMnemo({"oracle", "conform"});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_TRUE(clitest::Contains(missing.err, "--candidate")) << missing.err;
}

}  // namespace
}  // namespace mnemo::oracle
