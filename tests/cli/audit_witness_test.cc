// `mnemo audit --emit-witnesses DIR` (cli/audit/witnesses.h, docs/audit-witnesses.md), through the
// real binary: the scripts are deterministic, every refuted/corrected claim gets a script or a
// stated reason, the scripts pass with Debian's python3, and a mutated witness number makes its
// script fail.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "tests/cli/run_binary.h"
#include "tests/support/testing.h"

namespace mnemo::clitest {
namespace {

namespace fs = std::filesystem;

// B.1, B.2, B5, C.1 and fusion-forms have templates for all their refuted readings, E for none
// (listed with a reason). A subset
// of quick claims keeps the test at a few seconds; tests/witnesses/ runs the whole ledger, every
// script and a mutation of each.
const std::vector<std::string> kWitnessClaims = {"--claim", "B5",           "--claim", "B.1",
                                                 "--claim", "B.2",          "--claim", "C.1",
                                                 "--claim", "fusion-forms", "--claim", "E"};

std::string WitnessReadFile(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path WitnessTempDir(const std::string& tag) {
  const fs::path dir =
      fs::temp_directory_path() / ("mnemo_witness_test_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

RunResult WitnessEmit(const fs::path& dir) {
  std::vector<std::string> args = {"audit"};
  args.insert(args.end(), kWitnessClaims.begin(), kWitnessClaims.end());
  args.push_back("--emit-witnesses");
  args.push_back(dir.string());
  return RunMnemo(args, RunOptions().Timeout(300));
}

// True if /usr/bin/python3 runs and imports numpy.
bool WitnessPythonWorks() {
  if (!fs::exists("/usr/bin/python3")) return false;
  const RunResult r = RunBinary("/usr/bin/python3", {"-c", "import numpy, fractions"});
  return r.Exited() && r.exit_code == 0;
}

TEST(AuditWitness, GenerationIsDeterministicAndListsEveryClaim) {
  const fs::path a = WitnessTempDir("a"), b = WitnessTempDir("b");
  const RunResult ra = WitnessEmit(a);
  ASSERT_TRUE(ra.Exited() && ra.exit_code == 0) << ra.Describe() << ra.err;
  const RunResult rb = WitnessEmit(b);
  ASSERT_TRUE(rb.Exited() && rb.exit_code == 0) << rb.Describe() << rb.err;
  for (const char* file : {"B5.py", "B_1.py", "B_2.py", "C_1.py", "fusion_forms.py", "index.txt"}) {
    ASSERT_TRUE(fs::exists(a / file)) << file;
    EXPECT_EQ(WitnessReadFile(a / file), WitnessReadFile(b / file)) << file;
  }
  EXPECT_FALSE(fs::exists(a / "E.py"));
  const std::string index = WitnessReadFile(a / "index.txt");
  EXPECT_NE(index.find("B5: B5.py (2 reading(s))"), std::string::npos) << index;
  EXPECT_NE(index.find("B.1: B_1.py (1 reading(s))"), std::string::npos) << index;
  // C.1: forward, reverse, the reverse prox's tie, remark (ii) and both categorical readings.
  EXPECT_NE(index.find("C.1: C_1.py (6 reading(s))"), std::string::npos) << index;
  EXPECT_EQ(index.find("C.1 / "), std::string::npos) << index;  // no reading left without one
  EXPECT_NE(index.find("B.2: B_2.py (2 reading(s))"), std::string::npos) << index;
  EXPECT_NE(index.find("fusion-forms: fusion_forms.py (3 reading(s))"), std::string::npos) << index;
  EXPECT_NE(index.find("E: no portable witness: certified lower bounds"), std::string::npos)
      << index;
  // The command prints the index too.
  EXPECT_NE(ra.out.find("E: no portable witness: "), std::string::npos) << ra.out;
  // The scripts carry the ledger's numbers, the generator's templates none of them: B5's
  // candidate constant appears in the script only inside the embedded witness.
  const std::string b5 = WitnessReadFile(a / "B5.py");
  EXPECT_NE(b5.find("\"c_TE_candidate\": 100000000.0"), std::string::npos);
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(AuditWitness, ScriptsReproduceAndAMutatedNumberFails) {
  if (!WitnessPythonWorks()) {
    MNEMO_SKIP_OR_FAIL("/usr/bin/python3 with numpy is not available");
    return;
  }
  const fs::path dir = WitnessTempDir("m");
  const RunResult r = WitnessEmit(dir);
  ASSERT_TRUE(r.Exited() && r.exit_code == 0) << r.Describe() << r.err;
  for (const char* file : {"B5.py", "B_1.py", "B_2.py", "C_1.py", "fusion_forms.py"}) {
    const RunResult py =
        RunBinary("/usr/bin/python3", {(dir / file).string()}, RunOptions().Timeout(60));
    EXPECT_TRUE(py.Exited() && py.exit_code == 0) << file << ": " << py.Describe() << "\n"
                                                  << py.out << py.err;
  }
  // One witness value edited: B.1's beta (the violation's lhs no longer matches the ledger's), B5's
  // stored c_TE (no longer 2 max sigma^2), B.2's rho (the cross moment and chi change), C.1's
  // lambda (M_pi and both sides change), fusion-forms' fixed beta (eq. 9 and the convex form
  // change).
  struct Mutation {
    const char* file;
    const char* key;
  };
  for (const Mutation& m :
       {Mutation{"B_1.py", "beta_mix"}, Mutation{"B5.py", "c_TE"}, Mutation{"B_2.py", "rho_corr"},
        Mutation{"C_1.py", "lambda_prox"}, Mutation{"fusion_forms.py", "beta_fixed"}}) {
    SCOPED_TRACE(m.file);
    std::string text = WitnessReadFile(dir / m.file);
    const std::regex number("(\"" + std::string(m.key) + "\": )([-0-9.eE+]+)");
    std::smatch match;
    ASSERT_TRUE(std::regex_search(text, match, number)) << m.key;
    const double value = std::stod(match[2].str());
    const std::string mutated = match[1].str() + std::to_string(value * 0.5);
    text.replace(static_cast<std::size_t>(match.position(0)),
                 static_cast<std::size_t>(match.length(0)), mutated);
    const fs::path path = dir / (std::string("mutated_") + m.file);
    std::ofstream(path) << text;
    const RunResult py = RunBinary("/usr/bin/python3", {path.string()}, RunOptions().Timeout(60));
    ASSERT_TRUE(py.Exited()) << py.Describe();
    EXPECT_NE(py.exit_code, 0) << py.out;
    EXPECT_NE(py.out.find("FAIL"), std::string::npos) << py.out;
  }
  fs::remove_all(dir);
}

TEST(AuditWitness, AFileInPlaceOfTheDirectoryIsRefusedBeforeTheAudit) {
  const fs::path file = WitnessTempDir("f");
  std::ofstream(file) << "x";
  const RunResult r = RunMnemo({"audit", "--claim", "B5", "--emit-witnesses", file.string()},
                               RunOptions().Timeout(60));
  EXPECT_TRUE(r.Exited() && r.exit_code == 2) << r.Describe();
  EXPECT_NE(r.err.find("--emit-witnesses"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("claims checked"), std::string::npos) << r.out;  // no claim ran
  fs::remove(file);
}

}  // namespace
}  // namespace mnemo::clitest
