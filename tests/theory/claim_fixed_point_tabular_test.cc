// The tabular readings of the fixed-point claim and of Lemma C.1 (issue 15): verdicts per reading
// and the witnesses rebuilt from the ledger's JSON alone (the MDP's P, r, γ, the memory, λ, c, η),
// with the operator of theory/categorical_memory_operator.h.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "tests/support/claim_testing.h"
#include "theory/audit.h"
#include "theory/categorical_memory_operator.h"
#include "theory/tabular_mdp.h"

namespace mnemo::theory {
namespace {

using Eigen::MatrixXd;

const ClaimReport& FixedPointTabularReport() {
  static const ClaimReport report = testing::RunSingleClaim("fixed-point");
  return report;
}

const ClaimReport& C1TabularReport() {
  static const ClaimReport report = testing::RunSingleClaim("C.1");
  return report;
}

std::vector<const ReadingReport*> ReadingsStartingWith(const ClaimReport& r,
                                                       const std::string& prefix) {
  std::vector<const ReadingReport*> out;
  for (const ReadingReport& reading : r.readings)
    if (reading.name.rfind(prefix, 0) == 0) out.push_back(&reading);
  return out;
}

MatrixXd FixedPointTabularMatrix(const nlohmann::json& rows) {
  MatrixXd m(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows[0].size()));
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) m(i, j) = rows[i][j].get<double>();
  return m;
}

// The joint operator of a witness, from its JSON alone.
TabularJointOperator FixedPointTabularPhi(const nlohmann::json& v) {
  TabularJointOperator phi;
  const nlohmann::json& mdp = v["mdp"];
  phi.mdp.S = mdp["S"].get<Eigen::Index>();
  phi.mdp.A = mdp["A"].get<Eigen::Index>();
  phi.mdp.gamma = mdp["gamma"].get<double>();
  phi.mdp.P = FixedPointTabularMatrix(mdp["P"]);
  phi.mdp.r = FixedPointTabularMatrix(mdp["r"]);
  phi.update = v["policy_update"].get<std::string>() == "soft-PI"
                   ? TabularPolicyUpdate::kSoftPolicyIteration
                   : TabularPolicyUpdate::kExactPolicyIteration;
  phi.temperature = v["temperature"].get<double>();
  phi.memory_options.lambda_prox = v["lambda_prox"].get<double>();
  phi.memory_options.cost = v["transport_cost_c"].get<double>();
  phi.memory_options.direction =
      v["kl"].get<std::string>() == "reverse" ? CategoricalKL::kReverse : CategoricalKL::kForward;
  phi.Validate();
  return phi;
}

TEST(ClaimFixedPointTabular, ReadingsAndVerdicts) {
  const ClaimReport& r = FixedPointTabularReport();
  const auto tabular = ReadingsStartingWith(r, "tabular:");
  ASSERT_EQ(tabular.size(), 7u);
  EXPECT_EQ(tabular[0]->verdict, Verdict::kRefuted);  // soft PI, reverse: ν ≠ π* moves π*
  EXPECT_EQ(tabular[1]->verdict, Verdict::kRefuted);  // soft PI, forward
  EXPECT_EQ(tabular[2]->verdict, Verdict::kRefuted);  // exact PI: λ < c moves π*
  EXPECT_EQ(tabular[3]->verdict, Verdict::kRefuted);  // greedy flips exist
  EXPECT_EQ(tabular[4]->verdict, Verdict::kHolds);    // EMA at the same state keeps π*
  EXPECT_EQ(tabular[5]->verdict, Verdict::kRefuted);  // EMA across states does not
  EXPECT_EQ(tabular[6]->verdict, Verdict::kHolds);    // η_t → 0, rate η_t B*
  for (const std::size_t k : {0u, 1u, 2u, 3u, 5u})
    EXPECT_TRUE(tabular[k]->counterexample.has_value()) << k;
  EXPECT_EQ(r.verdict, Verdict::kRefuted);  // every operator-level reading is refuted
}

// Rebuild Φ_η π* from the JSON: T fixes π*, and max_s TV(Φ_η π*, π*) is the witness's lhs.
TEST(ClaimFixedPointTabular, ConstantMixingWitnessesRebuildFromJsonAlone) {
  const auto tabular = ReadingsStartingWith(FixedPointTabularReport(), "tabular:");
  ASSERT_EQ(tabular.size(), 7u);
  for (const std::size_t k : {0u, 1u, 2u, 5u}) {
    ASSERT_TRUE(tabular[k]->counterexample.has_value()) << k;
    const Witness& w = *tabular[k]->counterexample;
    const TabularJointOperator phi = FixedPointTabularPhi(w.values);
    const MatrixXd pi_star = FixedPointTabularMatrix(w.values["pi_star"]);
    const MatrixXd nu = FixedPointTabularMatrix(w.values["memory_nu"]);
    const double eta = w.values["eta"].get<double>();
    EXPECT_LE(MaxStateTV(phi.PolicyUpdate(pi_star), pi_star), 1e-12) << k;  // Tπ* = π*
    const double gap = MaxStateTV(phi.Apply(pi_star, nu, eta), pi_star);
    EXPECT_NEAR(gap, w.lhs, 1e-12) << k;
    EXPECT_GT(gap, 1e3 * w.values["tolerance"].get<double>()) << k;
    // The limit in the JSON is a fixed point of Φ_η (fixed memory; for the smoothed EMA the memory
    // at the limit is W e with e = π_η, so only the fixed-memory ones are checked here).
    if (k != 5u) {
      const MatrixXd limit = FixedPointTabularMatrix(w.values["limit_pi_eta"]);
      EXPECT_LE(MaxStateTV(phi.Apply(limit, nu, eta), limit), 1e-10) << k;
      EXPECT_NEAR(MaxStateTV(limit, pi_star), w.values["bias_max_tv"].get<double>(), 1e-15) << k;
    }
  }
  // Exact PI: the gap follows (R2), η·max_s(1 − min(1, max(ν(a*|s), λ/c))), with λ < c.
  const Witness& w = *tabular[2]->counterexample;
  const MatrixXd pi_star = FixedPointTabularMatrix(w.values["pi_star"]);
  const MatrixXd nu = FixedPointTabularMatrix(w.values["memory_nu"]);
  const double lambda = w.values["lambda_prox"].get<double>(), c = w.values["transport_cost_c"];
  EXPECT_LT(lambda, c);
  double predicted = 0.0;
  for (Eigen::Index s = 0; s < pi_star.rows(); ++s) {
    Eigen::Index a = 0;
    pi_star.row(s).maxCoeff(&a);
    EXPECT_EQ(pi_star(s, a), 1.0);
    predicted = std::max(predicted, 1.0 - std::min(1.0, std::max(nu(s, a), lambda / c)));
  }
  EXPECT_NEAR(w.lhs, w.values["eta"].get<double>() * predicted, 1e-14);
}

// The flip witness: its limit is a fixed point of Φ_η and its greedy actions differ from π*'s at
// exactly the listed states; the shrunk MDP is a small one.
TEST(ClaimFixedPointTabular, FlipWitnessRebuildsFromJsonAlone) {
  const auto tabular = ReadingsStartingWith(FixedPointTabularReport(), "tabular:");
  ASSERT_EQ(tabular.size(), 7u);
  ASSERT_TRUE(tabular[3]->counterexample.has_value());
  const Witness& w = *tabular[3]->counterexample;
  const TabularJointOperator phi = FixedPointTabularPhi(w.values);
  const MatrixXd pi_star = FixedPointTabularMatrix(w.values["pi_star"]);
  const MatrixXd nu = FixedPointTabularMatrix(w.values["memory_nu"]);
  const MatrixXd limit = FixedPointTabularMatrix(w.values["limit_pi_eta"]);
  const double eta = w.values["eta"].get<double>();
  EXPECT_LE(MaxStateTV(phi.PolicyUpdate(pi_star), pi_star), 1e-12);
  EXPECT_LE(MaxStateTV(phi.Apply(limit, nu, eta), limit), 1e-10);
  const Eigen::VectorXi a = GreedyActions(limit), a_star = GreedyActions(pi_star);
  std::vector<int> flipped;
  for (Eigen::Index s = 0; s < limit.rows(); ++s)
    if (a(s) != a_star(s)) flipped.push_back(static_cast<int>(s));
  EXPECT_EQ(flipped, w.values["flipped_states"].get<std::vector<int>>());
  EXPECT_EQ(w.lhs, static_cast<double>(flipped.size()));
  EXPECT_GT(w.lhs, 0.0);
  EXPECT_LE(phi.mdp.S * phi.mdp.A, 6);
  const double loss = (phi.Value(pi_star) - phi.Value(limit)).cwiseAbs().maxCoeff();
  EXPECT_NEAR(loss, w.values["value_loss"].get<double>(), 1e-9 * (1.0 + loss));
}

TEST(ClaimFixedPointTabular, GaussianReadingsComeFirstAndAreUnchanged) {
  const ClaimReport& r = FixedPointTabularReport();
  ASSERT_GE(r.readings.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) EXPECT_NE(r.readings[k].name.rfind("tabular:", 0), 0u) << k;
}

// C.1, categorical reading: the witness ratio from the JSON alone.
TEST(ClaimC1Tabular, CategoricalReadingsRefutedWithRebuildableWitness) {
  const ClaimReport& r = C1TabularReport();
  const auto tabular = ReadingsStartingWith(r, "categorical:");
  ASSERT_EQ(tabular.size(), 3u);
  EXPECT_EQ(tabular[0]->verdict, Verdict::kRefuted);  // reverse KL, TV and W1
  EXPECT_EQ(tabular[1]->verdict, Verdict::kRefuted);  // forward KL
  EXPECT_EQ(tabular[2]->verdict, Verdict::kHolds);    // corrected: two-action modulus formula
  EXPECT_EQ(r.verdict, Verdict::kRefuted);
  for (const std::size_t k : {0u, 1u}) {
    ASSERT_TRUE(tabular[k]->counterexample.has_value()) << k;
    const Witness& w = *tabular[k]->counterexample;
    CategoricalMemoryOptions o;
    o.lambda_prox = w.values["lambda_prox"].get<double>();
    o.cost = w.values["transport_cost_c"].get<double>();
    o.direction = w.values["kl"].get<std::string>() == "reverse" ? CategoricalKL::kReverse
                                                                 : CategoricalKL::kForward;
    const auto vec = [](const nlohmann::json& x) {
      const std::vector<double> d = x.get<std::vector<double>>();
      return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(d.data(), Eigen::Index(d.size())));
    };
    const Eigen::VectorXd nu = vec(w.values["memory_nu"]), pi = vec(w.values["pi"]),
                          pi_prime = vec(w.values["pi_prime"]);
    const double lhs =
        TotalVariation(CategoricalMemoryStep(pi, nu, o), CategoricalMemoryStep(pi_prime, nu, o));
    EXPECT_NEAR(lhs, w.lhs, 1e-12 * (1.0 + lhs)) << k;
    EXPECT_NEAR(w.rhs, TotalVariation(pi, pi_prime) / (1.0 + o.lambda_prox), 1e-15) << k;
    EXPECT_GT(w.lhs, w.rhs) << k;
    // The two outputs are the minimisers (no worse than NLopt's), so the violation is not an
    // artefact of the closed form.
    for (const Eigen::VectorXd* anchor : {&pi, &pi_prime}) {
      const Eigen::VectorXd exact = CategoricalMemoryStep(*anchor, nu, o);
      const Eigen::VectorXd oracle = NloptCategoricalMemoryStep(*anchor, nu, o, 4, 11u);
      EXPECT_LE(CategoricalMemoryObjective(exact, *anchor, nu, o),
                CategoricalMemoryObjective(oracle, *anchor, nu, o) + 1e-12)
          << k;
    }
  }
}

}  // namespace
}  // namespace mnemo::theory
