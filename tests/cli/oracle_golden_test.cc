// The golden vectors of the oracle (cli/oracle/golden.h, docs/oracle-golden.md): the checked-in set
// in tests/data/oracle_golden/ is what the generator writes today, every stored request is still
// answered as stored, the manifest matches the files, and the comparison can fail.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli/oracle/golden.h"
#include "cli/oracle/oracle.h"
#include "core/errors.h"

namespace mnemo::oracle {
namespace {

namespace fs = std::filesystem;

fs::path GoldenDataDir() {
  return fs::path(MNEMO_SOURCE_DIR) / "tests" / "data" / "oracle_golden";
}

struct GoldenStoredCase {
  std::string name, kind, request_text;
  Json request, response;
};

std::vector<std::string> GoldenReadLines(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

std::vector<GoldenStoredCase> GoldenReadFile(const fs::path& path) {
  std::vector<GoldenStoredCase> cases;
  for (const std::string& line : GoldenReadLines(path)) {
    const Json j = Json::parse(line);
    // The request's own text, as stored: between "request": and ,"response":.
    const std::size_t begin = line.find("\"request\":") + 10;
    const std::size_t end = line.rfind(",\"response\":");
    cases.push_back({.name = j.at("case").get<std::string>(),
                     .kind = j.at("kind").get<std::string>(),
                     .request_text = line.substr(begin, end - begin),
                     .request = j.at("request"),
                     .response = j.at("response")});
  }
  return cases;
}

Json GoldenReadManifest() {
  std::ifstream in(GoldenDataDir() / "manifest.json");
  return Json::parse(in);
}

std::string GoldenJoin(const std::vector<std::string>& lines) {
  std::string s;
  for (const std::string& l : lines) s += l + "\n";
  return s;
}

// (1) The generator, run in-process, writes the stored requests byte for byte, and answers within
// the manifest's tolerances.
TEST(OracleGolden, RegeneratingGivesTheStoredRequestsAndResponses) {
  const Json manifest = GoldenReadManifest();
  const std::vector<GoldenCase> fresh = GoldenCases();
  std::map<std::string, std::vector<const GoldenCase*>> by_op;
  for (const GoldenCase& c : fresh) by_op[c.op].push_back(&c);
  ASSERT_EQ(by_op.size(), GoldenOps().size());
  for (const auto& [op, cases] : by_op) {
    SCOPED_TRACE(op);
    const std::vector<GoldenStoredCase> stored = GoldenReadFile(GoldenDataDir() / (op + ".jsonl"));
    ASSERT_EQ(stored.size(), cases.size());
    const std::vector<FieldTolerance> tolerances =
        TolerancesFromManifest(manifest.at("ops").at(op));
    for (std::size_t i = 0; i < stored.size(); ++i) {
      SCOPED_TRACE(stored[i].name);
      EXPECT_EQ(cases[i]->name, stored[i].name);
      EXPECT_EQ(cases[i]->kind, stored[i].kind);
      EXPECT_EQ(cases[i]->request_text, stored[i].request_text);
      const std::vector<std::string> diffs =
          CompareResponses(stored[i].response, Json::parse(cases[i]->response_text), tolerances);
      EXPECT_TRUE(diffs.empty()) << GoldenJoin(diffs);
    }
  }
}

// (2) Every stored request, sent to HandleLine, is answered as stored (within tolerance).
TEST(OracleGolden, EveryStoredRequestIsAnsweredAsStored) {
  const Json manifest = GoldenReadManifest();
  int checked = 0;
  for (const auto& [op, entry] : manifest.at("ops").items()) {
    SCOPED_TRACE(op);
    const std::vector<FieldTolerance> tolerances = TolerancesFromManifest(entry);
    for (const GoldenStoredCase& c :
         GoldenReadFile(GoldenDataDir() / entry.at("file").get<std::string>())) {
      SCOPED_TRACE(c.name);
      const Json answer = Json::parse(HandleLine(c.request.dump()));
      const std::vector<std::string> diffs = CompareResponses(c.response, answer, tolerances);
      EXPECT_TRUE(diffs.empty()) << GoldenJoin(diffs);
      // The kinds keep their promise: errors are ok:false naming a field, the rest ok:true.
      EXPECT_EQ(c.response.at("ok").get<bool>(), c.kind != "error");
      ++checked;
    }
  }
  EXPECT_GT(checked, 100);
}

// (3) The manifest lists every op of the contract but `ops`, with the counts of its file, and a
// tolerance for every field that occurs in a stored response.
TEST(OracleGolden, ManifestListsEveryOpWithTheFilesCounts) {
  const Json manifest = GoldenReadManifest();
  EXPECT_EQ(manifest.at("protocol_version").get<std::string>(), std::string(kProtocolVersion));
  EXPECT_EQ(manifest.at("mnemo_version").get<std::string>(), std::string(MnemoVersion()));
  std::size_t total_bytes = 0;
  for (const Op& op : Ops()) {
    const std::string name(op.name);
    if (name == "ops") {
      EXPECT_FALSE(manifest.at("ops").contains(name));
      continue;
    }
    SCOPED_TRACE(name);
    ASSERT_TRUE(manifest.at("ops").contains(name));
    const Json& entry = manifest.at("ops").at(name);
    const fs::path file = GoldenDataDir() / entry.at("file").get<std::string>();
    total_bytes += fs::file_size(file);
    std::map<std::string, int> counts;
    for (const GoldenStoredCase& c : GoldenReadFile(file)) {
      ++counts[c.kind];
      for (const auto& [field, value] : c.response.items())
        EXPECT_TRUE(entry.at("tolerances").contains(field)) << field;
    }
    for (const char* kind : {"typical", "edge", "error"}) {
      EXPECT_EQ(entry.at("cases").at(kind).get<int>(), counts[kind]) << kind;
      EXPECT_GT(counts[kind], 0) << kind;
    }
  }
  EXPECT_EQ(manifest.at("ops").size(), Ops().size() - 1);
  EXPECT_LT(total_bytes, 1000u * 1000u);
}

// (4) The comparison detects a stored number moved outside its tolerance (and accepts one moved
// inside it), and a changed integer, boolean or error field.
TEST(OracleGolden, ComparisonDetectsAMutatedNumber) {
  const Json manifest = GoldenReadManifest();
  const std::vector<FieldTolerance> w2 =
      TolerancesFromManifest(manifest.at("ops").at("gaussian_w2"));
  const std::vector<GoldenStoredCase> cases = GoldenReadFile(GoldenDataDir() / "gaussian_w2.jsonl");
  ASSERT_FALSE(cases.empty());
  const Json& want = cases.front().response;
  const double x = want.at("w2_squared").get<double>();
  ASSERT_GT(x, 0.0);
  Json inside = want, outside = want;
  inside["w2_squared"] = x * (1.0 + 1e-14);
  outside["w2_squared"] = x * (1.0 + 1e-9);
  EXPECT_TRUE(CompareResponses(want, inside, w2).empty());
  const std::vector<std::string> diffs = CompareResponses(want, outside, w2);
  ASSERT_EQ(diffs.size(), 1u);
  EXPECT_EQ(diffs[0].rfind("w2_squared:", 0), 0u) << diffs[0];

  // A plan entry of a Sinkhorn case, nested two levels deep.
  const std::vector<FieldTolerance> sk = TolerancesFromManifest(manifest.at("ops").at("sinkhorn"));
  const Json plan_want = GoldenReadFile(GoldenDataDir() / "sinkhorn.jsonl").front().response;
  Json plan_got = plan_want;
  plan_got["plan"][0][1] = plan_want["plan"][0][1].get<double>() + 1e-6;
  const std::vector<std::string> plan_diffs = CompareResponses(plan_want, plan_got, sk);
  ASSERT_EQ(plan_diffs.size(), 1u);
  EXPECT_EQ(plan_diffs[0].rfind("plan[0][1]:", 0), 0u) << plan_diffs[0];
  Json iterations = plan_want;
  iterations["iterations"] = plan_want["iterations"].get<int>() + 1;
  EXPECT_EQ(CompareResponses(plan_want, iterations, sk).size(), 1u);
  Json converged = plan_want;
  converged["converged"] = !plan_want["converged"].get<bool>();
  EXPECT_EQ(CompareResponses(plan_want, converged, sk).size(), 1u);
  Json message = plan_want;
  message["message"] = "another text";  // informative: not compared
  EXPECT_TRUE(CompareResponses(plan_want, message, sk).empty());
  Json missing = plan_want;
  missing.erase("objective");
  EXPECT_EQ(CompareResponses(plan_want, missing, sk).size(), 1u);

  // An error names another field.
  const Json error_want = Json::parse(R"({"id":1,"ok":false,"error":"std_a: must be > 0"})");
  EXPECT_TRUE(CompareResponses(error_want,
                               Json::parse(R"({"id":1,"ok":false,"error":"std_a: other words"})"),
                               w2)
                  .empty());
  EXPECT_EQ(CompareResponses(error_want,
                             Json::parse(R"({"id":1,"ok":false,"error":"std_b: must be > 0"})"), w2)
                .size(),
            1u);
}

// The generator checks the kinds while it builds them and refuses unknown op names.
TEST(OracleGolden, UnknownOrOpsNameIsRefusedNamingOps) {
  EXPECT_THROW(GoldenCases({"simlarity"}), InvalidArgument);
  try {
    GoldenCases({"ops"});
    ADD_FAILURE() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("--ops:", 0), 0u) << e.what();
  }
  const std::vector<GoldenCase> one = GoldenCases({"gaussian_kl"});
  ASSERT_FALSE(one.empty());
  for (const GoldenCase& c : one) EXPECT_EQ(c.op, "gaussian_kl");
}

// The writer refuses an existing non-empty directory without --force, and with --force anything
// that is not a previous golden set; with --force it replaces a golden set.
TEST(OracleGolden, WriterRefusesNonEmptyDirectoryUnlessForcedOverAGoldenSet) {
  const fs::path root =
      fs::temp_directory_path() / ("mnemo_golden_test_" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root);
  const fs::path out = root / "set";
  WriteGoldenSet(out.string(), {"gaussian_w2"}, false);
  EXPECT_TRUE(fs::exists(out / "manifest.json"));
  EXPECT_TRUE(fs::exists(out / "gaussian_w2.jsonl"));
  EXPECT_THROW(WriteGoldenSet(out.string(), {"gaussian_kl"}, false), InvalidArgument);
  EXPECT_TRUE(fs::exists(out / "gaussian_w2.jsonl"));  // untouched
  WriteGoldenSet(out.string(), {"gaussian_kl"}, true);
  EXPECT_TRUE(fs::exists(out / "gaussian_kl.jsonl"));
  EXPECT_FALSE(fs::exists(out / "gaussian_w2.jsonl"));
  std::ofstream(out / "notes.txt") << "mine\n";
  EXPECT_THROW(WriteGoldenSet(out.string(), {"gaussian_kl"}, true), InvalidArgument);
  EXPECT_TRUE(fs::exists(out / "notes.txt"));
  // No temporary is left beside it.
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(root)) ++entries;
  EXPECT_EQ(entries, 1);
  fs::remove_all(root);
}

}  // namespace
}  // namespace mnemo::oracle
