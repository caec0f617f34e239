// Claim C.1 (Lemma C.1): the audit computes a verdict per reading, its witness violates the lemma
// as written when recomputed from the JSON alone (reference prox and closed-form W₂, not the
// checker), and the same seed gives the same ledger.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "reference/gaussian_prox.h"
#include "reference/gaussian_w2.h"
#include "tests/support/claim_testing.h"
#include "theory/audit.h"

namespace mnemo::theory {
namespace {

// Per state (rows of the JSON tables) and coordinate, the prox of ν anchored at π.
double W2BarOfProxes(const nlohmann::json& v, ProxKL dir) {
  const nlohmann::json &nu = v["memory_nu"], &pi = v["pi"], &pp = v["pi_prime"];
  const double lambda = v["lambda_prox"].get<double>();
  double sum = 0.0;
  const std::size_t states = nu["mean"].size();
  for (std::size_t s = 0; s < states; ++s)
    for (std::size_t j = 0; j < nu["mean"][s].size(); ++j) {
      const auto g = [&](const nlohmann::json& t) {
        return DiagGaussian{Eigen::VectorXd::Constant(1, t["mean"][s][j].get<double>()),
                            Eigen::VectorXd::Constant(1, t["std"][s][j].get<double>())};
      };
      sum += GaussianW2Squared(GaussianProx(g(nu), g(pi), lambda, dir).minimiser,
                               GaussianProx(g(nu), g(pp), lambda, dir).minimiser);
    }
  return std::sqrt(sum / static_cast<double>(states));  // uniform state distribution
}

double W2Bar(const nlohmann::json& a, const nlohmann::json& b) {
  double sum = 0.0;
  const std::size_t states = a["mean"].size();
  for (std::size_t s = 0; s < states; ++s)
    for (std::size_t j = 0; j < a["mean"][s].size(); ++j) {
      const double dm = a["mean"][s][j].get<double>() - b["mean"][s][j].get<double>();
      const double ds = a["std"][s][j].get<double>() - b["std"][s][j].get<double>();
      sum += dm * dm + ds * ds;
    }
  return std::sqrt(sum / static_cast<double>(states));
}

TEST(ClaimC1, BothKlReadingsRefutedCorrectedModulusHolds) {
  const ClaimReport r = testing::RunSingleClaim("C.1");
  EXPECT_EQ(r.id, "C.1");
  ASSERT_GE(r.readings.size(), 5u);  // + the tabular readings (claim_fixed_point_tabular_test.cc)
  EXPECT_EQ(r.readings[0].verdict, Verdict::kRefuted);  // reverse KL (App. C)
  EXPECT_EQ(r.readings[1].verdict, Verdict::kRefuted);  // forward KL (eq. 15)
  EXPECT_EQ(r.readings[2].verdict, Verdict::kRefuted);  // tie: M_π jumps
  EXPECT_EQ(r.readings[3].verdict, Verdict::kRefuted);  // remark (ii)
  EXPECT_EQ(r.readings[4].verdict, Verdict::kHolds);    // corrected: ‖J v‖
  EXPECT_EQ(r.verdict, Verdict::kRefuted);
  EXPECT_FALSE(r.corrected_statement.empty());
  for (const std::string& path : r.tests)
    EXPECT_TRUE(std::filesystem::exists(testing::RepoRoot() / path));
}

TEST(ClaimC1, WitnessesViolateTheLemmaFromJsonAlone) {
  const ClaimReport r = testing::RunSingleClaim("C.1");
  for (int k : {0, 1, 2}) {
    ASSERT_TRUE(r.readings[k].counterexample.has_value()) << k;
    const Witness& w = *r.readings[k].counterexample;
    const nlohmann::json& v = w.values;
    EXPECT_EQ(v["eps_retrieval"].get<double>(), 0.0);
    const ProxKL dir = ParseProxKL(v["kl"].get<std::string>());
    const double lhs = W2BarOfProxes(v, dir);
    const double rhs = W2Bar(v["pi"], v["pi_prime"]) / (1.0 + v["lambda_prox"].get<double>());
    EXPECT_NEAR(lhs, w.lhs, 1e-12 * (1.0 + w.lhs));
    EXPECT_NEAR(rhs, w.rhs, 1e-12 * (1.0 + w.rhs));
    EXPECT_GT(lhs, 2.0 * rhs) << k;  // violated by a wide margin, not by round-off
  }
}

TEST(ClaimC1, SameSeedGivesTheSameLedger) {
  EXPECT_EQ(testing::RunSingleClaim("C.1").ToJson().dump(),
            testing::RunSingleClaim("C.1").ToJson().dump());
  EXPECT_EQ(testing::RunSingleClaim("C.1", 7).verdict, Verdict::kRefuted);
}

}  // namespace
}  // namespace mnemo::theory
