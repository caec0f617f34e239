// Cross-check of Sinkhorn (both domains) against POT 0.8.2's ot.sinkhorn (methods 'sinkhorn' and
// 'sinkhorn_log') and ot.sinkhorn2, run through $MNEMO_POT_PYTHON (Debian's /usr/bin/python3).
// The instance goes to POT as a JSON file and the plan comes back as repr() floats, one per line;
// nothing passes through a shell string except two file paths.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include "core/rng.h"
#include "reference/sinkhorn.h"
#include "tests/support/testing.h"

namespace mnemo {
namespace {

namespace fs = std::filesystem;

constexpr const char* kPotScript = R"PY(
import json, sys
import numpy as np
import ot
with open(sys.argv[1]) as fh:
    instances = json.load(fh)
out = []
for inst in instances:
    a = np.array(inst["a"], dtype=np.float64)
    b = np.array(inst["b"], dtype=np.float64)
    M = np.array(inst["M"], dtype=np.float64).reshape(len(a), len(b))
    reg = float(inst["reg"])
    for method in ("sinkhorn", "sinkhorn_log"):
        plan, log = ot.sinkhorn(a, b, M, reg, method=method, numItermax=1000000, stopThr=1e-13,
                                log=True, warn=False)
        cost = ot.sinkhorn2(a, b, M, reg, method=method, numItermax=1000000, stopThr=1e-13,
                            warn=False)
        out.append(method)
        out.append(repr(int(log["niter"])))
        out.append(repr(float(cost)))
        out.extend(repr(float(x)) for x in np.asarray(plan).ravel(order="C"))
with open(sys.argv[2], "w") as fh:
    fh.write("\n".join(out) + "\n")
)PY";

struct SinkhornPotInstance {
  Eigen::VectorXd a, b;
  Eigen::MatrixXd cost;
  double reg = 0.0;
};

struct PotSolution {
  std::string method;
  long niter = 0;
  double cost = 0.0;
  Eigen::MatrixXd plan;
};

class PotRunner {
 public:
  // Empty string if POT can be run; otherwise the reason to skip.
  std::string Unavailable() {
    const char* python = std::getenv("MNEMO_POT_PYTHON");
    if (python == nullptr || std::string(python).empty())
      return "MNEMO_POT_PYTHON is not set (ctest sets it to /usr/bin/python3 when found)";
    python_ = python;
    dir_ = fs::temp_directory_path() / ("mnemo_sinkhorn_pot_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    script_ = dir_ / "pot_sinkhorn.py";
    std::ofstream(script_) << kPotScript;
    const fs::path probe = dir_ / "probe.py";
    std::ofstream(probe) << "import ot\n";
    if (std::system((Command(probe, {}) + " >/dev/null 2>&1").c_str()) != 0)
      return "`import ot` fails under " + python_ + " (install Debian's python3-pot)";
    return "";
  }

  ~PotRunner() {
    std::error_code ignored;
    if (!dir_.empty()) fs::remove_all(dir_, ignored);
  }

  // Solves every instance with both POT methods in one Python process (importing ot is slow).
  std::vector<std::vector<PotSolution>> Solve(const std::vector<SinkhornPotInstance>& instances) {
    const fs::path in = dir_ / "instances.json";
    const fs::path out = dir_ / "plans.txt";
    {
      std::ofstream json(in);
      json << std::setprecision(17);
      auto write_array = [&](const Eigen::VectorXd& v) {
        json << "[";
        for (Eigen::Index k = 0; k < v.size(); ++k) json << (k ? ", " : "") << v(k);
        json << "]";
      };
      json << "[";
      for (std::size_t k = 0; k < instances.size(); ++k) {
        const SinkhornPotInstance& inst = instances[k];
        json << (k ? ",\n" : "") << "{\"a\": ";
        write_array(inst.a);
        json << ", \"b\": ";
        write_array(inst.b);
        json << ", \"M\": ";
        const Eigen::MatrixXd ct = inst.cost.transpose();  // column-major Cᵀ = row-major C
        write_array(Eigen::Map<const Eigen::VectorXd>(ct.data(), ct.size()));
        json << ", \"reg\": " << inst.reg << "}";
      }
      json << "]\n";
    }
    const int status = std::system(Command(script_, {in, out}).c_str());
    EXPECT_EQ(status, 0) << "POT script failed";
    std::vector<std::vector<PotSolution>> solutions;
    if (status != 0) return solutions;
    std::ifstream result(out);
    for (const SinkhornPotInstance& inst : instances) {
      std::vector<PotSolution> both;
      for (int s = 0; s < 2; ++s) {
        PotSolution sol;
        std::string line;
        if (!std::getline(result, sol.method)) return solutions;
        std::getline(result, line);
        sol.niter = std::stol(line);
        std::getline(result, line);
        sol.cost = std::stod(line);
        sol.plan.resize(inst.a.size(), inst.b.size());
        for (Eigen::Index i = 0; i < inst.a.size(); ++i)
          for (Eigen::Index j = 0; j < inst.b.size(); ++j) {
            std::getline(result, line);
            sol.plan(i, j) = std::stod(line);
          }
        both.push_back(sol);
      }
      solutions.push_back(both);
    }
    return solutions;
  }

 private:
  std::string Command(const fs::path& script, const std::vector<fs::path>& args) const {
    // Paths are single-quoted; they come from temp_directory_path() and contain no quotes.
    std::string cmd = "'" + python_ + "' '" + script.string() + "'";
    for (const auto& p : args) cmd += " '" + p.string() + "'";
    return cmd + " 2>&1";  // POT errors go to the test log
  }

  std::string python_;
  fs::path dir_, script_;
};

using ::mnemo::testing::RandomSimplex;

Eigen::MatrixXd RandomSquaredDistances(Eigen::Index n, Eigen::Index m, Rng& rng) {
  Eigen::MatrixXd x(n, 2), y(m, 2);
  for (Eigen::Index i = 0; i < n; ++i) x.row(i) << rng.Uniform01(), rng.Uniform01();
  for (Eigen::Index j = 0; j < m; ++j) y.row(j) << rng.Uniform01(), rng.Uniform01();
  Eigen::MatrixXd c(n, m);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < m; ++j) c(i, j) = (x.row(i) - y.row(j)).squaredNorm();
  return c;
}

SinkhornResult Ours(const SinkhornPotInstance& inst, SinkhornDomain domain) {
  SinkhornOptions options;
  options.epsilon = inst.reg;
  options.domain = domain;
  options.tol = 1e-13;
  options.max_iter = 1000000;
  return Sinkhorn(inst.a, inst.b, inst.cost, options);
}

TEST(SinkhornPot, PlanAndTransportCostMatchPot) {
  PotRunner pot;
  if (const std::string why = pot.Unavailable(); !why.empty()) MNEMO_SKIP_OR_FAIL(why);
  Rng rng(2024);
  std::vector<SinkhornPotInstance> instances;
  for (Eigen::Index n : {3, 8, 16})
    for (Eigen::Index m : {3, 8, 16})
      for (double eps : {1.0, 0.1, 0.05}) {
        SinkhornPotInstance inst;
        inst.a = RandomSimplex(n, rng);
        inst.b = RandomSimplex(m, rng);
        inst.cost = RandomSquaredDistances(n, m, rng);
        inst.reg = eps;
        instances.push_back(inst);
      }
  const std::vector<std::vector<PotSolution>> ref = pot.Solve(instances);
  ASSERT_EQ(ref.size(), instances.size());
  for (std::size_t k = 0; k < instances.size(); ++k) {
    const SinkhornPotInstance& inst = instances[k];
    ASSERT_EQ(ref[k].size(), 2u);
    for (SinkhornDomain domain : {SinkhornDomain::kPlain, SinkhornDomain::kLog}) {
      const SinkhornResult ours = Ours(inst, domain);
      ASSERT_TRUE(ours.converged) << ours.message;
      for (const PotSolution& sol : ref[k]) {
        SCOPED_TRACE(::testing::Message() << "n=" << inst.a.size() << " m=" << inst.b.size()
                                          << " eps=" << inst.reg << " ours=" << ToString(domain)
                                          << " pot=" << sol.method << " niter=" << sol.niter);
        ASSERT_LT(sol.niter, 1000000 - 1) << "POT did not converge";
        EXPECT_LE((ours.plan - sol.plan).lpNorm<Eigen::Infinity>(), 1e-9);
        EXPECT_NEAR(ours.transport_cost, sol.cost, 1e-9);
        EXPECT_NEAR((inst.cost.cwiseProduct(sol.plan)).sum(), sol.cost, 1e-12);  // sinkhorn2
      }
    }
  }
}

TEST(SinkhornPot, ReferenceInstanceOfTheAnchors) {
  // a = [.5, .5] at x = [0, 1], b = [.25, .75] at y = [0, 2]: M = [[0, 4], [1, 1]]. libraries.md
  // section 6 quotes sinkhorn2 = 1.533668492511, 1.499999999998, 1.499999998604 for reg = 1, 0.1,
  // 0.01, computed with POT's default stopThr = 1e-9: those plans are within ~1e-9 of the converged
  // ones, so the quoted costs are within ~2 max(M) 1e-9 = 8e-9 (observed: 3.3e-11 and 1.4e-9).
  // The live POT run at stopThr = 1e-13 is compared at 1e-12.
  PotRunner pot;
  if (const std::string why = pot.Unavailable(); !why.empty()) MNEMO_SKIP_OR_FAIL(why);
  std::vector<SinkhornPotInstance> instances;
  for (double reg : {1.0, 0.1, 0.01}) {
    SinkhornPotInstance inst;
    inst.a = Eigen::Vector2d(0.5, 0.5);
    inst.b = Eigen::Vector2d(0.25, 0.75);
    inst.cost.resize(2, 2);
    inst.cost << 0.0, 4.0, 1.0, 1.0;
    inst.reg = reg;
    instances.push_back(inst);
  }
  const std::vector<std::vector<PotSolution>> ref = pot.Solve(instances);
  ASSERT_EQ(ref.size(), instances.size());
  const double quoted[] = {1.533668492511, 1.499999999998, 1.499999998604};
  for (std::size_t k = 0; k < instances.size(); ++k) {
    const SinkhornResult ours = Ours(instances[k], SinkhornDomain::kLog);
    ASSERT_TRUE(ours.converged) << ours.message;
    for (const PotSolution& sol : ref[k])
      EXPECT_NEAR(ours.transport_cost, sol.cost, 1e-12) << instances[k].reg << " " << sol.method;
    EXPECT_NEAR(ours.transport_cost, quoted[k], 8e-9) << instances[k].reg;
  }
}

}  // namespace
}  // namespace mnemo
