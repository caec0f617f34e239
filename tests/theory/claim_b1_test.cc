// Claim B.1 (Lemma B.1): the audit computes the verdict per reading, its witness violates the
// lemma as written when recomputed from the JSON alone (independently of the checker), and the
// same seed gives the same ledger.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "tests/support/claim_testing.h"
#include "theory/audit.h"

namespace mnemo::theory {
namespace {

TEST(ClaimB1, EqualityReadingHoldsBoundsReadingFailsCorrectionHolds) {
  const ClaimReport r = testing::RunSingleClaim("B.1");
  EXPECT_EQ(r.id, "B.1");
  ASSERT_EQ(r.readings.size(), 3u);
  EXPECT_EQ(r.readings[0].verdict, Verdict::kHolds);    // R1: equalities
  EXPECT_EQ(r.readings[1].verdict, Verdict::kRefuted);  // R2: (A2)'s bounds
  EXPECT_TRUE(r.readings[1].counterexample.has_value());
  EXPECT_EQ(r.readings[2].verdict, Verdict::kHolds);  // corrected statement
  EXPECT_EQ(r.verdict, Verdict::kHoldsWithCorrection);
  EXPECT_FALSE(r.corrected_statement.empty());
  for (const std::string& path : r.tests)
    EXPECT_TRUE(std::filesystem::exists(testing::RepoRoot() / path));
}

// Var((1 − β)ĝ + βḡ)/Var ĝ from the witness's numbers, in long double.
TEST(ClaimB1, WitnessViolatesStatementFromJsonAlone) {
  const ClaimReport r = testing::RunSingleClaim("B.1");
  ASSERT_TRUE(r.counterexample.has_value());
  const nlohmann::json& v = r.counterexample->values;
  const long double beta = v["beta_mix"].get<double>(), rho = v["rho_corr"].get<double>();
  const long double sk = v["sqrt_kappa"].get<double>(), sigma2 = v["sigma2_noise"].get<double>();
  const long double sx = v["std_xi"].get<double>(), sz = v["std_zeta"].get<double>();
  // The lemma's hypotheses: (A2) with κ < 1, and (B.1c)'s ρ ≥ 0, β ∈ (0, 1).
  EXPECT_LT(sk, 1.0L);
  EXPECT_GE(rho, 0.0L);
  EXPECT_LE(rho, 1.0L);
  EXPECT_GT(beta, 0.0L);
  EXPECT_LT(beta, 1.0L);
  EXPECT_LE(sx * sx, sigma2);             // Var ξ ≤ σ²
  EXPECT_LE(sz, sk * std::sqrt(sigma2));  // Var ζ ≤ κσ²
  const long double var_d = (1 - beta) * (1 - beta) * sx * sx + beta * beta * sz * sz +
                            2 * beta * (1 - beta) * rho * sx * sz;  // Var d
  const long double ratio = var_d / (sx * sx);
  const long double chi =
      (1 - beta) * (1 - beta) + beta * beta * sk * sk + 2 * beta * (1 - beta) * rho * sk;
  EXPECT_NEAR(static_cast<double>(ratio), r.counterexample->lhs, 1e-12 * r.counterexample->lhs);
  EXPECT_EQ(r.counterexample->rhs, 1.0);
  EXPECT_GT(ratio, 1.0L + 1e-6L);  // (B.1b)'s upper end, and (B.1c)
  EXPECT_GT(ratio, chi + 1e-6L);   // (B.1a)
}

TEST(ClaimB1, SameSeedSameLedger) {
  EXPECT_EQ(testing::RunSingleClaim("B.1").ToJson().dump(),
            testing::RunSingleClaim("B.1").ToJson().dump());
}

}  // namespace
}  // namespace mnemo::theory
