// Claim C.2 (Lemma C.2): the audit's verdicts per reading, its witnesses recomputed from the JSON
// alone (interpolation: closed-form W₂ of the parameters; mixture: the Gelbrich lower bound from
// the mixture's moments), and determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "tests/support/claim_testing.h"
#include "theory/audit.h"

namespace mnemo::theory {
namespace {

double At(const nlohmann::json& t, const char* field) {
  return t[field][0][0].get<double>();
}

TEST(ClaimC2, AllReadingsWithTheStatedModulusRefutedCorrectionsHold) {
  const ClaimReport r = testing::RunSingleClaim("C.2");
  ASSERT_EQ(r.readings.size(), 6u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(r.readings[k].verdict, Verdict::kRefuted) << r.readings[k].name;
    EXPECT_TRUE(r.readings[k].counterexample.has_value()) << r.readings[k].name;
  }
  EXPECT_EQ(r.readings[4].verdict, Verdict::kHolds);  // triangle inequality, interpolation
  EXPECT_EQ(r.readings[5].verdict, Verdict::kHolds);  // convexity of W₂², mixture
  EXPECT_EQ(r.verdict, Verdict::kRefuted);
  EXPECT_FALSE(r.corrected_statement.empty());
  for (const std::string& path : r.tests)
    EXPECT_TRUE(std::filesystem::exists(testing::RepoRoot() / path));
}

TEST(ClaimC2, WitnessesViolateTheLemmaFromJsonAlone) {
  const ClaimReport r = testing::RunSingleClaim("C.2");
  for (int k = 0; k < 4; ++k) {
    const Witness& w = *r.readings[k].counterexample;
    const nlohmann::json& v = w.values;
    const double eta = v["eta"].get<double>(), gamma_t = v["gamma_T"].get<double>();
    const double lambda = v["lambda_prox"].get<double>();
    // Tπ = π* + γ_T(π − π*) recomputed from π*, π, π'.
    const auto t = [&](const char* which, const char* field) {
      return At(v["target_pi_star"], field) +
             gamma_t * (At(v[which], field) - At(v["target_pi_star"], field));
    };
    EXPECT_NEAR(t("pi", "mean"), At(v["T_pi"], "mean"), 1e-12);
    EXPECT_NEAR(t("pi_prime", "mean"), At(v["T_pi_prime"], "mean"), 1e-9);
    const double d_pi = std::hypot(At(v["pi"], "mean") - At(v["pi_prime"], "mean"),
                                   At(v["pi"], "std") - At(v["pi_prime"], "std"));
    const double rhs = ((1.0 - eta) * gamma_t + eta / (1.0 + lambda)) * d_pi;
    EXPECT_NEAR(rhs, w.rhs, 1e-12 * rhs);
    double lhs = 0.0;
    if (v["reading"] == "interpolation") {
      const auto phi = [&](const char* tp, const char* mp, const char* field) {
        return (1.0 - eta) * At(v[tp], field) + eta * At(v[mp], field);
      };
      lhs = std::hypot(phi("T_pi", "M_pi", "mean") - phi("T_pi_prime", "M_pi_prime", "mean"),
                       phi("T_pi", "M_pi", "std") - phi("T_pi_prime", "M_pi_prime", "std"));
    } else {
      // Gelbrich: W₂ ≥ √(Δmean² + Δsd²) for the mixtures (1−η)Tπ + ηM[π].
      const auto moments = [&](const char* tp, const char* mp) {
        const double ma = At(v[tp], "mean"), sa = At(v[tp], "std");
        const double mb = At(v[mp], "mean"), sb = At(v[mp], "std");
        const double mean = (1.0 - eta) * ma + eta * mb;
        const double var = (1.0 - eta) * (sa * sa + (ma - mean) * (ma - mean)) +
                           eta * (sb * sb + (mb - mean) * (mb - mean));
        return std::pair{mean, std::sqrt(var)};
      };
      const auto [m1, s1] = moments("T_pi", "M_pi");
      const auto [m2, s2] = moments("T_pi_prime", "M_pi_prime");
      lhs = std::hypot(m1 - m2, s1 - s2);
      // The quadrature value is at least the lower bound; Lemma C.1 holds on this pair.
      EXPECT_GE(v["lhs_by_quadrature"].get<double>(), lhs * (1.0 - 1e-9));
      EXPECT_LE(v["W2bar_M_pi_M_pi_prime"].get<double>(),
                v["lemma_C1_bound_on_this_pair"].get<double>());
    }
    EXPECT_NEAR(lhs, w.lhs, 1e-9 * lhs);
    EXPECT_GT(lhs, 1.2 * rhs) << r.readings[k].name;
  }
}

TEST(ClaimC2, SameSeedGivesTheSameLedger) {
  EXPECT_EQ(testing::RunSingleClaim("C.2").ToJson().dump(),
            testing::RunSingleClaim("C.2").ToJson().dump());
}

}  // namespace
}  // namespace mnemo::theory
