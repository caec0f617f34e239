// Claim C.3 (Theorem C.3, remarks (i) and (iv)): verdicts per reading, the remark (iv) witness
// recomputed from the JSON alone (the MDP and both policies are in it), determinism.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tests/support/claim_testing.h"
#include "theory/audit.h"
#include "theory/tabular_mdp.h"

namespace mnemo::theory {
namespace {

Eigen::MatrixXd Matrix(const nlohmann::json& rows) {
  Eigen::MatrixXd x(rows.size(), rows[0].size());
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (std::size_t j = 0; j < rows[i].size(); ++j) x(i, j) = rows[i][j].get<double>();
  return x;
}

TEST(ClaimC3, ConclusionHoldsProofStepAndRemarkFourFail) {
  const ClaimReport r = testing::RunSingleClaim("C.3");
  ASSERT_EQ(r.readings.size(), 7u);
  EXPECT_EQ(r.readings[0].verdict, Verdict::kHolds);     // reverse KL, η_t = (t+1)^-0.7
  EXPECT_EQ(r.readings[1].verdict, Verdict::kHolds);     // forward KL
  EXPECT_EQ(r.readings[2].verdict, Verdict::kHolds);     // η_t = (t+1)^-0.4
  EXPECT_EQ(r.readings[3].verdict, Verdict::kIllPosed);  // mixture reading
  EXPECT_EQ(r.readings[4].verdict, Verdict::kRefuted);   // proof step Φπ* = π*
  EXPECT_EQ(r.readings[5].verdict, Verdict::kHolds);     // remark (i)
  EXPECT_EQ(r.readings[6].verdict, Verdict::kRefuted);   // remark (iv)
  EXPECT_EQ(r.verdict, Verdict::kHoldsWithCorrection);
  EXPECT_FALSE(r.corrected_statement.empty());
  for (const std::string& path : r.tests)
    EXPECT_TRUE(std::filesystem::exists(testing::RepoRoot() / path));
}

TEST(ClaimC3, RemarkFourWitnessFromJsonAlone) {
  const ClaimReport r = testing::RunSingleClaim("C.3");
  ASSERT_TRUE(r.counterexample.has_value());
  const nlohmann::json& v = r.counterexample->values;
  TabularMdp mdp;
  mdp.S = v["mdp"]["S"].get<Eigen::Index>();
  mdp.A = v["mdp"]["A"].get<Eigen::Index>();
  mdp.gamma = v["mdp"]["gamma"].get<double>();
  mdp.P = Matrix(v["mdp"]["P"]);
  mdp.r = Matrix(v["mdp"]["r"]);
  const Eigen::MatrixXd pi1 = Matrix(v["pi1_matrix"]), pi2 = Matrix(v["pi2_matrix"]);
  const double step = v["kl_step_eta"].get<double>();
  const Eigen::MatrixXd t1 = KlProximalStep(mdp, pi1, step), t2 = KlProximalStep(mdp, pi2, step);
  EXPECT_EQ((t1 - pi1).cwiseAbs().maxCoeff(), 0.0);  // both are fixed points
  EXPECT_EQ((t2 - pi2).cwiseAbs().maxCoeff(), 0.0);
  const double ratio = (t1 - t2).cwiseAbs().sum() / (pi1 - pi2).cwiseAbs().sum();
  EXPECT_EQ(ratio, r.counterexample->lhs);
  EXPECT_GE(ratio, 1.0);  // γ_T < 1 would need ratio < 1
}

TEST(ClaimC3, SameSeedGivesTheSameLedger) {
  EXPECT_EQ(testing::RunSingleClaim("C.3").ToJson().dump(),
            testing::RunSingleClaim("C.3").ToJson().dump());
}

}  // namespace
}  // namespace mnemo::theory
