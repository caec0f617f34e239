// Claim B.2 (Lemma B.2): the audit computes the verdict per reading, its witnesses violate the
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

struct Common {
  long double beta, sk, rho, sigma2, mean_sq, chi;
};

Common CommonPart(const nlohmann::json& v) {
  Common c{};
  c.beta = v["beta_mix"].get<double>();
  c.sk = v["sqrt_kappa"].get<double>();
  c.rho = v["rho_corr"].get<double>();
  c.sigma2 = v["sigma2_noise"].get<double>();
  const auto g = v["g"].get<std::vector<double>>(), b = v["b"].get<std::vector<double>>();
  c.mean_sq = 0;
  for (std::size_t j = 0; j < g.size(); ++j) {
    const long double m = g[j] + c.beta * b[j];  // (1 − β)g + β(g + b)
    c.mean_sq += m * m;
  }
  c.chi = (1 - c.beta) * (1 - c.beta) + c.beta * c.beta * c.sk * c.sk +
          2 * c.beta * (1 - c.beta) * c.rho * c.sk;
  return c;
}

TEST(ClaimB2, EqualityReadingHoldsOthersFailCorrectionHolds) {
  const ClaimReport r = testing::RunSingleClaim("B.2");
  EXPECT_EQ(r.id, "B.2");
  ASSERT_EQ(r.readings.size(), 4u);
  EXPECT_EQ(r.readings[0].verdict, Verdict::kHolds);    // RE
  EXPECT_EQ(r.readings[1].verdict, Verdict::kRefuted);  // RV
  EXPECT_EQ(r.readings[2].verdict, Verdict::kRefuted);  // RC
  EXPECT_EQ(r.readings[3].verdict, Verdict::kHolds);    // corrected
  EXPECT_EQ(r.verdict, Verdict::kHoldsWithCorrection);
  for (const std::string& path : r.tests)
    EXPECT_TRUE(std::filesystem::exists(testing::RepoRoot() / path));
}

// RV: E‖d‖² = ‖g + βb‖² + (1 − β)²a + β²b_ζ + 2β(1 − β)ρ√(a b_ζ) from the JSON.
TEST(ClaimB2, VectorBoundsWitnessViolatesFromJsonAlone) {
  const ClaimReport r = testing::RunSingleClaim("B.2");
  ASSERT_TRUE(r.readings[1].counterexample.has_value());
  const Witness& w = *r.readings[1].counterexample;
  const Common c = CommonPart(w.values);
  const long double sa = w.values["std_xi_norm"].get<double>();
  const long double sb = w.values["std_zeta_norm"].get<double>();
  EXPECT_LE(sa * sa, c.sigma2);               // E‖ξ‖² ≤ σ²
  EXPECT_LE(sb, c.sk * std::sqrt(c.sigma2));  // E‖ζ‖² ≤ κσ²
  EXPECT_LT(c.sk, 1.0L);
  EXPECT_LT(c.rho, 0.0L);
  const long double trace = (1 - c.beta) * (1 - c.beta) * sa * sa + c.beta * c.beta * sb * sb +
                            2 * c.beta * (1 - c.beta) * c.rho * sa * sb;
  const long double lhs = c.mean_sq + trace, rhs = c.mean_sq + c.chi * c.sigma2;
  EXPECT_NEAR(static_cast<double>(lhs), w.lhs, 1e-12 * w.lhs);
  EXPECT_NEAR(static_cast<double>(rhs), w.rhs, 1e-12 * w.rhs);
  EXPECT_GT(lhs, rhs + 1e-6L);
}

// RC: d = 2, std ξ and std ζ from the rational points t, Corr(ξ_j, ζ_j) = ρ, from the JSON.
TEST(ClaimB2, CoordinatewiseWitnessViolatesFromJsonAlone) {
  const ClaimReport r = testing::RunSingleClaim("B.2");
  ASSERT_TRUE(r.readings[2].counterexample.has_value());
  const Witness& w = *r.readings[2].counterexample;
  const Common c = CommonPart(w.values);
  const long double tx = w.values["t_xi"].get<double>(), tz = w.values["t_zeta"].get<double>();
  const long double p[2] = {(1 - tx * tx) / (1 + tx * tx), 2 * tx / (1 + tx * tx)};
  const long double q[2] = {c.sk * (1 - tz * tz) / (1 + tz * tz), c.sk * 2 * tz / (1 + tz * tz)};
  EXPECT_NEAR(static_cast<double>(p[0] * p[0] + p[1] * p[1]), 1.0, 1e-15);  // E‖ξ‖² = σ² = 1
  EXPECT_NEAR(static_cast<double>(q[0] * q[0] + q[1] * q[1]), static_cast<double>(c.sk * c.sk),
              1e-15);  // E‖ζ‖² = κσ²
  long double trace = 0;
  for (int j = 0; j < 2; ++j)
    trace += (1 - c.beta) * (1 - c.beta) * p[j] * p[j] + c.beta * c.beta * q[j] * q[j] +
             2 * c.beta * (1 - c.beta) * c.rho * p[j] * q[j];
  const long double lhs = c.mean_sq + trace, rhs = c.mean_sq + c.chi * c.sigma2;
  EXPECT_NEAR(static_cast<double>(lhs), w.lhs, 1e-12 * w.lhs);
  EXPECT_GT(lhs, rhs + 1e-6L);
}

TEST(ClaimB2, SameSeedSameLedger) {
  EXPECT_EQ(testing::RunSingleClaim("B.2").ToJson().dump(),
            testing::RunSingleClaim("B.2").ToJson().dump());
}

}  // namespace
}  // namespace mnemo::theory
