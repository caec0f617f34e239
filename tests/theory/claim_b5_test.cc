// Claim B5 ((B5), transport–entropy control): verdicts per reading, the witness recomputed from
// the JSON alone (closed-form W₂² and KL of 1-D Gaussians written out here), determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "tests/support/claim_testing.h"
#include "theory/audit.h"

namespace mnemo::theory {
namespace {

TEST(ClaimB5, UniformConstantRefutedBoundedMomentsHold) {
  const ClaimReport r = testing::RunSingleClaim("B5");
  ASSERT_EQ(r.readings.size(), 3u);
  EXPECT_EQ(r.readings[0].verdict, Verdict::kRefuted);  // as displayed
  EXPECT_EQ(r.readings[1].verdict, Verdict::kHolds);    // c_TE = 2σ'_max²
  EXPECT_EQ(r.readings[2].verdict, Verdict::kRefuted);  // first argument's std
  EXPECT_EQ(r.verdict, Verdict::kHoldsWithCorrection);
  EXPECT_FALSE(r.corrected_statement.empty());
  for (const std::string& path : r.tests)
    EXPECT_TRUE(std::filesystem::exists(testing::RepoRoot() / path));
}

TEST(ClaimB5, WitnessViolatesTheCandidateConstantFromJsonAlone) {
  const ClaimReport r = testing::RunSingleClaim("B5");
  ASSERT_TRUE(r.counterexample.has_value());
  const nlohmann::json& v = r.counterexample->values;
  const double m1 = v["first"]["mean"][0].get<double>(), s1 = v["first"]["std"][0].get<double>();
  const double m2 = v["second"]["mean"][0].get<double>(), s2 = v["second"]["std"][0].get<double>();
  const long double w2 = (long double)(m1 - m2) * (m1 - m2) + (long double)(s1 - s2) * (s1 - s2);
  const long double kl =
      std::log((long double)s2 / s1) +
      ((long double)s1 * s1 + (long double)(m1 - m2) * (m1 - m2)) / (2.0L * s2 * s2) - 0.5L;
  const long double c_te = v["c_TE_candidate"].get<double>();
  EXPECT_NEAR((double)w2, r.counterexample->lhs, 1e-12);
  EXPECT_NEAR((double)(c_te * kl), r.counterexample->rhs, 1e-9);
  EXPECT_GT(w2, 1.5L * c_te * kl);
}

TEST(ClaimB5, SameSeedGivesTheSameLedger) {
  EXPECT_EQ(testing::RunSingleClaim("B5").ToJson().dump(),
            testing::RunSingleClaim("B5").ToJson().dump());
}

}  // namespace
}  // namespace mnemo::theory
