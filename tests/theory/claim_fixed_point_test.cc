// Claim fixed-point (abstract): verdicts per reading, the witness recomputed from the JSON alone
// (π* and ν in it; Φ_η π* = (1−η)π* + ηM_π[π*] with the reference prox), determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "reference/gaussian_prox.h"
#include "tests/support/claim_testing.h"
#include "theory/audit.h"

namespace mnemo::theory {
namespace {

// The claim's report, computed once for this file's tests (the claim takes seconds, and minutes
// under ASan).
const ClaimReport& FixedPointReport() {
  static const ClaimReport report = testing::RunSingleClaim("fixed-point");
  return report;
}

TEST(ClaimFixedPoint, OperatorReadingsRefutedConsistentMemoryAndIterationHold) {
  const ClaimReport& r = FixedPointReport();
  ASSERT_GE(r.readings.size(), 5u);  // + the tabular readings (claim_fixed_point_tabular_test.cc)
  EXPECT_EQ(r.readings[0].verdict, Verdict::kRefuted);  // reverse KL
  EXPECT_EQ(r.readings[1].verdict, Verdict::kRefuted);  // forward KL
  EXPECT_EQ(r.readings[2].verdict, Verdict::kRefuted);  // Lemma C.2's modulus
  EXPECT_EQ(r.readings[3].verdict, Verdict::kHolds);    // ν = π*
  EXPECT_EQ(r.readings[4].verdict, Verdict::kHolds);    // η_t → 0
  EXPECT_EQ(r.verdict, Verdict::kRefuted);
  EXPECT_FALSE(r.corrected_statement.empty());
  for (const std::string& path : r.tests)
    EXPECT_TRUE(std::filesystem::exists(testing::RepoRoot() / path));
}

TEST(ClaimFixedPoint, WitnessMovesPiStarFromJsonAlone) {
  const ClaimReport& r = FixedPointReport();
  ASSERT_TRUE(r.counterexample.has_value());
  const nlohmann::json& v = r.counterexample->values;
  const ProxKL dir = ParseProxKL(v["kl"].get<std::string>());
  const double eta = v["eta"].get<double>(), lambda = v["lambda_prox"].get<double>();
  const nlohmann::json &star = v["pi_star"], &nu = v["memory_nu"];
  double sum = 0.0;
  for (std::size_t s = 0; s < star["mean"].size(); ++s)
    for (std::size_t j = 0; j < star["mean"][s].size(); ++j) {
      const auto g = [&](const nlohmann::json& t) {
        return DiagGaussian{Eigen::VectorXd::Constant(1, t["mean"][s][j].get<double>()),
                            Eigen::VectorXd::Constant(1, t["std"][s][j].get<double>())};
      };
      const DiagGaussian m = GaussianProx(g(nu), g(star), lambda, dir).minimiser;  // M_π[π*]
      const double dm = eta * (m.mean(0) - g(star).mean(0));  // Φπ* − π* = η(M[π*] − π*)
      const double ds = eta * (m.std(0) - g(star).std(0));
      sum += dm * dm + ds * ds;
    }
  const double gap = std::sqrt(sum / static_cast<double>(star["mean"].size()));
  EXPECT_NEAR(gap, r.counterexample->lhs, 1e-12 * (1.0 + gap));
  EXPECT_GT(gap, 1e3 * v["tolerance"].get<double>());
  EXPECT_EQ(r.counterexample->rhs, 0.0);
}

TEST(ClaimFixedPoint, SameSeedGivesTheSameLedger) {
  EXPECT_EQ(FixedPointReport().ToJson().dump(),
            testing::RunSingleClaim("fixed-point").ToJson().dump());
}

}  // namespace
}  // namespace mnemo::theory
