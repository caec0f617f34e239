// Claim B.3 (Theorem B.3): the audit computes the verdict per reading, each refuting witness
// violates (18) when recomputed from the JSON alone (independently of the checker: a direct
// long-double recursion of E u_t and Var u_t, or the deterministic trajectory), and the same seed
// gives the same ledger.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "tests/support/claim_testing.h"
#include "theory/audit.h"

namespace mnemo::theory {
namespace {

using LD = long double;

LD Get(const nlohmann::json& v, const char* key) {
  return v[key].get<double>();
}

LD Chi(LD beta, LD sk, LD rho) {
  return (1 - beta) * (1 - beta) + beta * beta * sk * sk + 2 * beta * (1 - beta) * rho * sk;
}

// min_{t<T} E g_t² for u_{t+1} = (1 − ηλ)u_t ± η n_t on one coordinate, Var n = var_n, no bias.
LD MinSecondMoment(LD lambda, LD u0, LD eta, LD var_n, int T, std::vector<LD>* per_t = nullptr) {
  LD m = u0, v = 0, best = std::numeric_limits<LD>::infinity();
  for (int t = 0; t < T; ++t) {
    const LD e = lambda * lambda * (m * m + v);
    if (per_t) per_t->push_back(e);
    best = std::min(best, e);
    m *= 1 - eta * lambda;
    v = (1 - eta * lambda) * (1 - eta * lambda) * v + eta * eta * var_n;
  }
  return best;
}

// Var n for n = (1 − β)ξ + βζ, ξ = s_ξ e, ζ = s_ζ(ρe + √(1 − ρ²)e').
LD NoiseVariance(LD beta, LD s_xi, LD s_zeta, LD rho) {
  return (1 - beta) * (1 - beta) * s_xi * s_xi + beta * beta * s_zeta * s_zeta +
         2 * beta * (1 - beta) * rho * s_xi * s_zeta;
}

TEST(ClaimB3, AsWrittenRefutedProofDescentWithEqualitiesHoldsCorrectionHolds) {
  const ClaimReport r = testing::RunSingleClaim("B.3");
  EXPECT_EQ(r.id, "B.3");
  ASSERT_EQ(r.readings.size(), 7u);
  EXPECT_EQ(r.readings[0].verdict, Verdict::kRefuted);  // R1 ascent, J* = sup J
  EXPECT_EQ(r.readings[1].verdict, Verdict::kRefuted);  // R2 ascent, J* = inf J
  EXPECT_EQ(r.readings[2].verdict, Verdict::kHolds);    // R3a descent, equalities
  EXPECT_EQ(r.readings[3].verdict, Verdict::kRefuted);  // R3b descent, bounds
  EXPECT_EQ(r.readings[4].verdict, Verdict::kRefuted);  // R3c descent, coordinatewise
  EXPECT_EQ(r.readings[5].verdict, Verdict::kHolds);    // R4 corrected
  EXPECT_EQ(r.readings[6].verdict, Verdict::kRefuted);  // R5 one-sided (A1)
  EXPECT_EQ(r.verdict, Verdict::kRefuted);
  EXPECT_FALSE(r.corrected_statement.empty());
  for (const std::string& path : r.tests)
    EXPECT_TRUE(std::filesystem::exists(testing::RepoRoot() / path));
}

TEST(ClaimB3, AscentSupWitnessViolatesFromJsonAlone) {
  const ClaimReport report = testing::RunSingleClaim("B.3");
  ASSERT_TRUE(report.readings[0].counterexample.has_value());
  const Witness& w = *report.readings[0].counterexample;
  const nlohmann::json& v = w.values;
  const LD lambda = Get(v, "lambda"), L = Get(v, "L"), eta = Get(v, "eta"), u0 = Get(v, "theta0");
  const LD beta = Get(v, "beta_mix"), sk = Get(v, "sqrt_kappa"), rho = Get(v, "rho_corr");
  const LD sx = Get(v, "std_xi"), sz = Get(v, "std_zeta"), sigma2 = Get(v, "sigma2_noise");
  const int T = v["T"].get<int>();
  EXPECT_LE(eta, 1 / (2 * L));
  EXPECT_EQ(lambda, L);
  EXPECT_LE(sx * sx, sigma2);
  EXPECT_LT(sk, 1.0L);
  const LD lhs = MinSecondMoment(lambda, u0, eta, NoiseVariance(beta, sx, sz, rho), T);
  const LD j0 = -lambda * u0 * u0 / 2, j_star = 0;  // sup J = J(θ*) = 0
  const LD rhs = 2 * (j0 - j_star) / (eta * T) + L * eta * Chi(beta, sk, rho) * sigma2;  // B = 0
  EXPECT_NEAR(static_cast<double>(lhs), w.lhs, 1e-12 * std::abs(w.lhs));
  EXPECT_GT(lhs, rhs + 1e-6L);
}

TEST(ClaimB3, AscentInfWitnessViolatesFromJsonAlone) {
  const ClaimReport report = testing::RunSingleClaim("B.3");
  ASSERT_TRUE(report.readings[1].counterexample.has_value());
  const Witness& w = *report.readings[1].counterexample;
  const nlohmann::json& v = w.values;
  LD theta = Get(v, "theta0");
  const LD eta = Get(v, "eta");
  const int T = v["T"].get<int>();
  EXPECT_LE(eta, 0.5L);  // 1/(2L), L = 1
  const auto h = [](LD x) { return std::abs(x) <= 1 ? x * x / 2 : std::abs(x) - 0.5L; };
  const LD j0 = h(theta);
  LD lhs = std::numeric_limits<LD>::infinity();
  for (int t = 0; t < T; ++t) {
    const LD g = std::clamp(theta, -1.0L, 1.0L);  // h'(θ)
    lhs = std::min(lhs, g * g);
    theta += eta * g;  // ascent
  }
  const LD rhs = 2 * (j0 - 0) / (eta * T);  // inf J = 0, σ = B = 0
  EXPECT_NEAR(static_cast<double>(lhs), w.lhs, 1e-12 * std::abs(w.lhs));
  EXPECT_GT(lhs, rhs + 1e-6L);
}

TEST(ClaimB3, DescentBoundsWitnessViolatesFromJsonAlone) {
  const ClaimReport report = testing::RunSingleClaim("B.3");
  ASSERT_TRUE(report.readings[3].counterexample.has_value());
  const Witness& w = *report.readings[3].counterexample;
  const nlohmann::json& v = w.values;
  const LD L = Get(v, "L"), eta = Get(v, "eta"), u0 = Get(v, "theta0");
  const LD beta = Get(v, "beta_mix"), sk = Get(v, "sqrt_kappa"), rho = Get(v, "rho_corr");
  const LD sx = Get(v, "std_xi"), sz = Get(v, "std_zeta"), sigma2 = Get(v, "sigma2_noise");
  const int T = v["T"].get<int>();
  EXPECT_LE(eta, 1 / (2 * L));
  EXPECT_LE(sx * sx, sigma2);             // E ξ² ≤ σ²
  EXPECT_LE(sz, sk * std::sqrt(sigma2));  // E ζ² ≤ κσ²
  EXPECT_LT(rho, 0.0L);
  const LD lhs = MinSecondMoment(L, u0, eta, NoiseVariance(beta, sx, sz, rho), T);
  const LD rhs = 2 * (L * u0 * u0 / 2) / (eta * T) + L * eta * Chi(beta, sk, rho) * sigma2;
  EXPECT_NEAR(static_cast<double>(lhs), w.lhs, 1e-12 * w.lhs);
  EXPECT_GT(lhs, rhs + 1e-6L);
}

TEST(ClaimB3, DescentCoordinatewiseWitnessViolatesFromJsonAlone) {
  const ClaimReport report = testing::RunSingleClaim("B.3");
  ASSERT_TRUE(report.readings[4].counterexample.has_value());
  const Witness& w = *report.readings[4].counterexample;
  const nlohmann::json& v = w.values;
  const LD L = Get(v, "L"), eta = Get(v, "eta"), beta = Get(v, "beta_mix");
  const LD sk = Get(v, "sqrt_kappa"), rho = Get(v, "rho_corr");
  const LD tx = Get(v, "t_xi"), tz = Get(v, "t_zeta");
  const auto u0 = v["theta0"].get<std::vector<double>>();
  const int T = v["T"].get<int>();
  const LD p[2] = {(1 - tx * tx) / (1 + tx * tx), 2 * tx / (1 + tx * tx)};
  const LD q[2] = {sk * (1 - tz * tz) / (1 + tz * tz), sk * 2 * tz / (1 + tz * tz)};
  std::vector<LD> e0, e1;
  MinSecondMoment(L, u0[0], eta, NoiseVariance(beta, p[0], q[0], rho), T, &e0);
  MinSecondMoment(L, u0[1], eta, NoiseVariance(beta, p[1], q[1], rho), T, &e1);
  LD lhs = std::numeric_limits<LD>::infinity();
  for (int t = 0; t < T; ++t) lhs = std::min(lhs, e0[t] + e1[t]);  // E‖g_t‖², coordinates add
  const LD gap = L * (u0[0] * u0[0] + u0[1] * u0[1]) / 2;
  const LD rhs = 2 * gap / (eta * T) + L * eta * Chi(beta, sk, rho) * 1;  // σ² = 1
  EXPECT_NEAR(static_cast<double>(lhs), w.lhs, 1e-12 * w.lhs);
  EXPECT_GT(lhs, rhs + 1e-6L);
}

TEST(ClaimB3, OneSidedSmoothnessWitnessViolatesFromJsonAlone) {
  const ClaimReport report = testing::RunSingleClaim("B.3");
  ASSERT_TRUE(report.readings[6].counterexample.has_value());
  const Witness& w = *report.readings[6].counterexample;
  const nlohmann::json& v = w.values;
  const LD eta = Get(v, "eta"), l1 = Get(v, "L_one_sided"), u0 = Get(v, "theta0");
  const int T = v["T"].get<int>();
  EXPECT_LE(eta, 1 / (2 * l1) * (1 + 1e-15L));
  LD theta = u0, lhs = std::numeric_limits<LD>::infinity();
  for (int t = 0; t < T; ++t) {
    lhs = std::min(lhs, theta * theta);                       // g = J'(θ) = −θ
    EXPECT_LE(std::abs(theta), std::abs(u0) * (1 + 1e-15L));  // ‖g_t‖ ≤ G = |θ₀|
    theta += eta * (-theta);
  }
  const LD rhs = 2 * (0 - (-u0 * u0 / 2)) / (eta * T);  // 2(J* − J(θ₀))/(ηT)
  EXPECT_GT(lhs, rhs + 1e-6L);
}

TEST(ClaimB3, SameSeedSameLedger) {
  EXPECT_EQ(testing::RunSingleClaim("B.3").ToJson().dump(),
            testing::RunSingleClaim("B.3").ToJson().dump());
}

}  // namespace
}  // namespace mnemo::theory
