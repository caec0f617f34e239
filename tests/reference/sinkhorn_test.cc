// Properties of the entropic OT solver (eq. 16; Alg. 3 line 24): marginals, the Gibbs form
// P = diag(u) K diag(v), agreement of the two domains, the ε → 0 limit against exact OT, and the
// reporting of numerical outcomes and bad input.
#include "reference/sinkhorn.h"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <numeric>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"
#include "tests/support/testing.h"

namespace mnemo {
namespace {

using ::mnemo::testing::DoubleInRange;

// Fixed RapidCheck seed unless RC_PARAMS is already set (deep mode locally).
const bool kSinkhornRapidCheckSeed = [] { return setenv("RC_PARAMS", "seed=1602", 0) == 0; }();

using ::mnemo::testing::RandomSimplex;

// Points in [0, 1]^dim, one per row.
Eigen::MatrixXd RandomPoints(Eigen::Index n, Eigen::Index dim, Rng& rng) {
  Eigen::MatrixXd x(n, dim);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index k = 0; k < dim; ++k) x(i, k) = rng.Uniform01();
  return x;
}

// C_ij = ‖x_i − y_j‖².
Eigen::MatrixXd SquaredDistances(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y) {
  Eigen::MatrixXd c(x.rows(), y.rows());
  for (Eigen::Index i = 0; i < x.rows(); ++i)
    for (Eigen::Index j = 0; j < y.rows(); ++j) c(i, j) = (x.row(i) - y.row(j)).squaredNorm();
  return c;
}

SinkhornOptions SinkhornTestOptions(double epsilon,
                                    SinkhornDomain domain,
                                    double tol = 1e-12,
                                    int max_iter = 100000) {
  SinkhornOptions o;
  o.epsilon = epsilon;
  o.domain = domain;
  o.tol = tol;
  o.max_iter = max_iter;
  return o;
}

void ExpectAllFinite(const SinkhornResult& r) {
  EXPECT_TRUE(r.plan.allFinite());
  EXPECT_TRUE(r.f.allFinite());
  EXPECT_TRUE(r.g.allFinite());
  EXPECT_TRUE(std::isfinite(r.transport_cost));
  EXPECT_TRUE(std::isfinite(r.objective));
  EXPECT_TRUE(std::isfinite(r.marginal_error));
}

struct SinkhornInstance {
  Eigen::VectorXd a, b;
  Eigen::MatrixXd cost;
};

SinkhornInstance RandomInstance(Eigen::Index n, Eigen::Index m, Rng& rng) {
  SinkhornInstance inst;
  inst.a = RandomSimplex(n, rng);
  inst.b = RandomSimplex(m, rng);
  inst.cost = SquaredDistances(RandomPoints(n, 2, rng), RandomPoints(m, 2, rng));
  return inst;
}

class SinkhornDomainTest : public ::testing::TestWithParam<SinkhornDomain> {};

TEST_P(SinkhornDomainTest, PlanHasRequestedMarginals) {
  Rng rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Index n = 1 + trial % 7;
    const Eigen::Index m = 1 + (3 * trial) % 9;
    const SinkhornInstance inst = RandomInstance(n, m, rng);
    for (double eps : {1.0, 0.1, 0.05}) {
      const SinkhornResult r =
          Sinkhorn(inst.a, inst.b, inst.cost, SinkhornTestOptions(eps, GetParam()));
      ASSERT_TRUE(r.converged) << r.message;
      ExpectAllFinite(r);
      EXPECT_GE(r.plan.minCoeff(), 0.0);
      EXPECT_LE((r.plan.rowwise().sum() - inst.a).lpNorm<1>(), 1e-12);
      EXPECT_LE((r.plan.colwise().sum().transpose() - inst.b).lpNorm<1>(), 1e-12);
      EXPECT_LE(r.marginal_error, 1e-12);
      EXPECT_GE(r.iterations, 1);
    }
  }
}

TEST_P(SinkhornDomainTest, PlanIsDiagUKDiagV) {
  // Gibbs form: L_ij = log P_ij + C_ij/ε = log u_i + log v_j, so the double difference
  // L_ij − L_i0 − L_0j + L_00 vanishes; and the reported potentials reproduce the plan.
  Rng rng(12);
  for (int trial = 0; trial < 10; ++trial) {
    const SinkhornInstance inst = RandomInstance(2 + trial % 5, 3 + trial % 4, rng);
    const double eps = trial % 2 == 0 ? 0.1 : 0.5;
    const SinkhornResult r =
        Sinkhorn(inst.a, inst.b, inst.cost, SinkhornTestOptions(eps, GetParam()));
    ASSERT_TRUE(r.converged) << r.message;
    const Eigen::MatrixXd l = r.plan.array().log().matrix() + inst.cost / eps;
    for (Eigen::Index i = 0; i < l.rows(); ++i)
      for (Eigen::Index j = 0; j < l.cols(); ++j) {
        EXPECT_NEAR(l(i, j) - l(i, 0) - l(0, j) + l(0, 0), 0.0, 1e-10) << i << "," << j;
        // P_ij = exp((f_i + g_j − C_ij)/ε)
        EXPECT_NEAR(r.plan(i, j), std::exp((r.f(i) + r.g(j) - inst.cost(i, j)) / eps),
                    1e-12 * r.plan(i, j) + 1e-300);
      }
  }
}

TEST_P(SinkhornDomainTest, TransportCostAndObjectiveMatchTheirDefinitions) {
  Rng rng(13);
  const SinkhornInstance inst = RandomInstance(5, 4, rng);
  const double eps = 0.2;
  const SinkhornResult r =
      Sinkhorn(inst.a, inst.b, inst.cost, SinkhornTestOptions(eps, GetParam()));
  ASSERT_TRUE(r.converged) << r.message;
  double cost = 0.0, neg_entropy = 0.0;
  for (Eigen::Index i = 0; i < 5; ++i)
    for (Eigen::Index j = 0; j < 4; ++j) {
      cost += inst.cost(i, j) * r.plan(i, j);
      neg_entropy += r.plan(i, j) * (std::log(r.plan(i, j)) - 1.0);
    }
  EXPECT_NEAR(r.transport_cost, cost, 1e-14);
  EXPECT_NEAR(r.objective, cost + eps * neg_entropy, 1e-14);
}

TEST_P(SinkhornDomainTest, PlanMinimisesObjectiveAlongFeasibleDirections) {
  // P* minimises ⟨C,P⟩ + ε Σ P(log P − 1) over U(a,b): moving mass δ around any 2×2 cycle
  // (+δ at (i,j),(k,l); −δ at (i,l),(k,j)) keeps the marginals and must not lower the objective.
  // With the opposite sign of the entropy (eq. 16 read literally) this fails.
  Rng rng(14);
  const SinkhornInstance inst = RandomInstance(4, 5, rng);
  const double eps = 0.3;
  const SinkhornResult r =
      Sinkhorn(inst.a, inst.b, inst.cost, SinkhornTestOptions(eps, GetParam(), 1e-14));
  ASSERT_TRUE(r.converged) << r.message;
  auto objective = [&](const Eigen::MatrixXd& p) {
    return (inst.cost.cwiseProduct(p)).sum() + eps * (p.array() * (p.array().log() - 1.0)).sum();
  };
  const double base = objective(r.plan);
  const double delta = 1e-4;
  for (Eigen::Index i = 0; i < 4; ++i)
    for (Eigen::Index k = i + 1; k < 4; ++k)
      for (Eigen::Index j = 0; j < 5; ++j)
        for (Eigen::Index l = j + 1; l < 5; ++l)
          for (double s : {delta, -delta}) {
            Eigen::MatrixXd p = r.plan;
            p(i, j) += s;
            p(k, l) += s;
            p(i, l) -= s;
            p(k, j) -= s;
            ASSERT_GT(p.minCoeff(), 0.0);
            EXPECT_GT(objective(p), base);
          }
}

INSTANTIATE_TEST_SUITE_P(Domains,
                         SinkhornDomainTest,
                         ::testing::Values(SinkhornDomain::kPlain, SinkhornDomain::kLog),
                         [](const auto& info) { return std::string(ToString(info.param)); });

TEST(Sinkhorn, LogAndPlainDomainsAgree) {
  Rng rng(21);
  for (int trial = 0; trial < 20; ++trial) {
    const SinkhornInstance inst = RandomInstance(1 + trial % 6, 1 + (5 * trial) % 7, rng);
    for (double eps : {1.0, 0.1, 0.05}) {
      const SinkhornResult plain = Sinkhorn(
          inst.a, inst.b, inst.cost, SinkhornTestOptions(eps, SinkhornDomain::kPlain, 1e-13));
      const SinkhornResult log = Sinkhorn(inst.a, inst.b, inst.cost,
                                          SinkhornTestOptions(eps, SinkhornDomain::kLog, 1e-13));
      ASSERT_TRUE(plain.converged) << plain.message;
      ASSERT_TRUE(log.converged) << log.message;
      EXPECT_LE((plain.plan - log.plan).lpNorm<Eigen::Infinity>(), 1e-12);
      EXPECT_NEAR(plain.transport_cost, log.transport_cost, 1e-12);
      EXPECT_NEAR(plain.objective, log.objective, 1e-12);
      // Both start from v = 1 with the same update order, so they run the same sweeps.
      EXPECT_EQ(plain.iterations, log.iterations);
    }
  }
}

// Exact OT on the line for a convex cost of x − y: the monotone (north-west corner) coupling of
// the sorted supports.
double ExactOt1D(const Eigen::VectorXd& x,
                 const Eigen::VectorXd& a,
                 const Eigen::VectorXd& y,
                 const Eigen::VectorXd& b) {
  std::vector<Eigen::Index> ix(x.size()), iy(y.size());
  std::iota(ix.begin(), ix.end(), 0);
  std::iota(iy.begin(), iy.end(), 0);
  std::sort(ix.begin(), ix.end(), [&](auto p, auto q) { return x(p) < x(q); });
  std::sort(iy.begin(), iy.end(), [&](auto p, auto q) { return y(p) < y(q); });
  double total = 0.0;
  std::size_t i = 0, j = 0;
  double ra = a(ix[0]), rb = b(iy[0]);
  while (i < ix.size() && j < iy.size()) {
    const double mass = std::min(ra, rb);
    total += mass * (x(ix[i]) - y(iy[j])) * (x(ix[i]) - y(iy[j]));
    ra -= mass;
    rb -= mass;
    if (ra <= rb) {
      if (++i < ix.size()) ra = a(ix[i]);
    } else {
      if (++j < iy.size()) rb = b(iy[j]);
    }
  }
  return total;
}

// Exact OT with uniform marginals and n = m: an optimal vertex of the Birkhoff polytope is a
// permutation matrix / n, so brute force over permutations.
double ExactOtUniform(const Eigen::MatrixXd& cost) {
  const int n = static_cast<int>(cost.rows());
  std::vector<int> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  double best = INFINITY;
  do {
    double c = 0.0;
    for (int i = 0; i < n; ++i) c += cost(i, perm[i]);
    best = std::min(best, c / n);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

double Entropy(const Eigen::VectorXd& p) {
  double h = 0.0;
  for (Eigen::Index i = 0; i < p.size(); ++i)
    if (p(i) > 0.0) h -= p(i) * std::log(p(i));
  return h;
}

TEST(Sinkhorn, TransportCostApproachesExactOTAsEpsilonShrinks) {
  // OT ≤ ⟨C, P_ε⟩ ≤ OT + ε min(H(a), H(b)): P_ε is feasible, and comparing its objective with the
  // exact plan P₀ (H(P₀) ≥ max(H(a), H(b)), H(P_ε) ≤ H(a) + H(b)) bounds the gap.
  Rng rng(31);
  for (int trial = 0; trial < 6; ++trial) {
    const Eigen::Index n = 2 + trial % 4, m = 3 + trial % 3;
    const Eigen::VectorXd x = RandomPoints(n, 1, rng).col(0);
    const Eigen::VectorXd y = RandomPoints(m, 1, rng).col(0);
    const Eigen::VectorXd a = RandomSimplex(n, rng), b = RandomSimplex(m, rng);
    const Eigen::MatrixXd cost = SquaredDistances(x, y);
    const double exact = ExactOt1D(x, a, y, b);
    const double bound = std::min(Entropy(a), Entropy(b));
    double previous_gap = INFINITY;
    for (double eps : {1.0, 0.1, 0.01, 0.001}) {
      const SinkhornResult r =
          Sinkhorn(a, b, cost, SinkhornTestOptions(eps, SinkhornDomain::kLog, 1e-12));
      ASSERT_TRUE(r.converged) << r.message;
      const double gap = r.transport_cost - exact;
      EXPECT_GE(gap, -1e-11) << "eps " << eps;
      EXPECT_LE(gap, eps * bound + 1e-11) << "eps " << eps;
      EXPECT_LE(gap, previous_gap + 1e-12) << "eps " << eps;
      previous_gap = gap;
    }
  }
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::Index n = 3 + trial;
    const Eigen::MatrixXd cost = SquaredDistances(RandomPoints(n, 2, rng), RandomPoints(n, 2, rng));
    const Eigen::VectorXd u = Eigen::VectorXd::Constant(n, 1.0 / static_cast<double>(n));
    const double exact = ExactOtUniform(cost);
    // Near-tied assignments make Sinkhorn slow below ε ≈ 0.03 here (10⁶ sweeps do not reach
    // 1e-12), so this part stops at 0.05; the 1-D part above goes to 1e-3.
    for (double eps : {0.2, 0.1, 0.05}) {
      const SinkhornResult r =
          Sinkhorn(u, u, cost, SinkhornTestOptions(eps, SinkhornDomain::kLog, 1e-12));
      ASSERT_TRUE(r.converged) << r.message;
      EXPECT_GE(r.transport_cost - exact, -1e-11);
      EXPECT_LE(r.transport_cost - exact, eps * Entropy(u) + 1e-11);
    }
  }
}

TEST(Sinkhorn, IterationCapReportsNotConverged) {
  Rng rng(41);
  const SinkhornInstance inst = RandomInstance(6, 5, rng);
  for (SinkhornDomain domain : {SinkhornDomain::kPlain, SinkhornDomain::kLog}) {
    const SinkhornResult r =
        Sinkhorn(inst.a, inst.b, inst.cost, SinkhornTestOptions(0.05, domain, 1e-15, 2));
    EXPECT_FALSE(r.converged);
    EXPECT_EQ(r.iterations, 2);
    EXPECT_GT(r.marginal_error, 1e-15);
    EXPECT_NE(r.message.find("max_iter"), std::string::npos) << r.message;
    ExpectAllFinite(r);
    // The column marginal is exact after each sweep (v is updated last).
    EXPECT_LE((r.plan.colwise().sum().transpose() - inst.b).lpNorm<1>(), 1e-14);
  }
}

TEST(Sinkhorn, PlainDomainUnderflowIsReported) {
  Rng rng(51);
  SinkhornInstance inst = RandomInstance(4, 4, rng);
  inst.cost.array() += 1.0;  // every C_ij ≥ 1, so K = exp(−C/ε) = 0 for ε = 1e-3
  const SinkhornResult plain =
      Sinkhorn(inst.a, inst.b, inst.cost, SinkhornTestOptions(1e-3, SinkhornDomain::kPlain));
  EXPECT_FALSE(plain.converged);
  EXPECT_NE(plain.message.find("underflow"), std::string::npos) << plain.message;
  EXPECT_NE(plain.message.find("log domain"), std::string::npos) << plain.message;
  ExpectAllFinite(plain);

  // Underflow after some successful sweeps: the last finite iterate is returned.
  SinkhornInstance mild = RandomInstance(6, 6, rng);
  mild.cost *= 20.0;
  const SinkhornResult late =
      Sinkhorn(mild.a, mild.b, mild.cost, SinkhornTestOptions(5e-3, SinkhornDomain::kPlain));
  if (!late.converged) {
    EXPECT_NE(late.message.find("log domain"), std::string::npos) << late.message;
  }
  ExpectAllFinite(late);

  const SinkhornResult log =
      Sinkhorn(inst.a, inst.b, inst.cost, SinkhornTestOptions(1e-3, SinkhornDomain::kLog));
  ASSERT_TRUE(log.converged) << log.message;
  ExpectAllFinite(log);
  EXPECT_LE(log.marginal_error, 1e-12);
}

TEST(Sinkhorn, NegativeCostOverflowIsReportedInPlainDomain) {
  // exp(−C/ε) overflows for C = −10, ε = 0.01; the plan is invariant to a constant shift of C, so
  // the log domain solves it.
  const Eigen::VectorXd a = Eigen::Vector2d(0.5, 0.5), b = Eigen::Vector2d(0.3, 0.7);
  Eigen::MatrixXd cost(2, 2);
  cost << -10.0, -9.0, -9.5, -10.0;
  const SinkhornResult plain =
      Sinkhorn(a, b, cost, SinkhornTestOptions(0.01, SinkhornDomain::kPlain));
  EXPECT_FALSE(plain.converged);
  EXPECT_NE(plain.message.find("log domain"), std::string::npos) << plain.message;
  ExpectAllFinite(plain);
  const SinkhornResult log = Sinkhorn(a, b, cost, SinkhornTestOptions(0.01, SinkhornDomain::kLog));
  ASSERT_TRUE(log.converged) << log.message;
  const SinkhornResult shifted = Sinkhorn(a, b, (cost.array() + 10.0).matrix(),
                                          SinkhornTestOptions(0.01, SinkhornDomain::kPlain));
  ASSERT_TRUE(shifted.converged) << shifted.message;
  EXPECT_LE((log.plan - shifted.plan).lpNorm<Eigen::Infinity>(), 1e-12);
}

TEST(Sinkhorn, LogDomainPlanOverflowIsReported) {
  // The potentials are finite (f ≈ C₁₁ ≈ −7.4e11) but f + g − C is rounded to a multiple of
  // ulp(7.4e11) ≈ 1.2e-4, which divided by ε = 1e-8 exceeds the ≈ 709.78 where exp overflows.
  const Eigen::VectorXd a = Eigen::VectorXd::Ones(1), b = Eigen::Vector2d(0.5, 0.5);
  Eigen::MatrixXd cost(1, 2);
  cost << -743498570310.8352, 801575730181.4777;
  const SinkhornResult log = Sinkhorn(a, b, cost, SinkhornTestOptions(1e-8, SinkhornDomain::kLog));
  EXPECT_FALSE(log.converged);
  EXPECT_NE(log.message.find("log-domain overflow"), std::string::npos) << log.message;
  ExpectAllFinite(log);
}

TEST(Sinkhorn, ZeroMarginalEntriesGiveZeroRows) {
  Rng rng(61);
  SinkhornInstance inst = RandomInstance(5, 6, rng);
  inst.a(1) = 0.0;
  inst.a(4) = 0.0;
  inst.a /= inst.a.sum();
  inst.b(0) = 0.0;
  inst.b /= inst.b.sum();
  for (SinkhornDomain domain : {SinkhornDomain::kPlain, SinkhornDomain::kLog}) {
    const SinkhornResult r = Sinkhorn(inst.a, inst.b, inst.cost, SinkhornTestOptions(0.1, domain));
    ASSERT_TRUE(r.converged) << r.message;
    ExpectAllFinite(r);
    EXPECT_EQ(r.plan.row(1).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(r.plan.row(4).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(r.plan.col(0).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(r.f(1), 0.0);
    EXPECT_EQ(r.f(4), 0.0);
    EXPECT_EQ(r.g(0), 0.0);
    EXPECT_LE(r.marginal_error, 1e-12);
  }
  // Point masses: the only coupling is a bᵀ-shaped single row.
  const Eigen::VectorXd delta = Eigen::Vector3d(0.0, 1.0, 0.0);
  const SinkhornResult r =
      Sinkhorn(delta, inst.b, inst.cost.topRows(3), SinkhornTestOptions(0.1, SinkhornDomain::kLog));
  ASSERT_TRUE(r.converged) << r.message;
  EXPECT_LE((r.plan.row(1).transpose() - inst.b).lpNorm<Eigen::Infinity>(), 1e-15);
}

TEST(Sinkhorn, BadInputThrowsNamingField) {
  const Eigen::VectorXd a = Eigen::Vector2d(0.5, 0.5);
  const Eigen::VectorXd b = Eigen::Vector3d(0.2, 0.3, 0.5);
  const Eigen::MatrixXd cost = Eigen::MatrixXd::Ones(2, 3);
  auto message = [](auto&& call) -> std::string {
    try {
      call();
    } catch (const InvalidArgument& e) {
      return e.what();
    }
    return "(no throw)";
  };
  auto starts_with = [](const std::string& s, const std::string& prefix) {
    return s.rfind(prefix, 0) == 0;
  };
  SinkhornOptions ok;
  EXPECT_PRED2(starts_with, message([&] { Sinkhorn(Eigen::Vector2d(0.5, 0.6), b, cost, ok); }),
               "a:");
  EXPECT_PRED2(starts_with, message([&] { Sinkhorn(Eigen::Vector2d(1.5, -0.5), b, cost, ok); }),
               "a:");
  EXPECT_PRED2(starts_with, message([&] { Sinkhorn(Eigen::VectorXd(), b, cost, ok); }), "a:");
  EXPECT_PRED2(starts_with, message([&] { Sinkhorn(a, Eigen::Vector3d(0.2, NAN, 0.8), cost, ok); }),
               "b:");
  EXPECT_PRED2(starts_with, message([&] { Sinkhorn(a, b, Eigen::MatrixXd::Ones(3, 2), ok); }),
               "cost:");
  Eigen::MatrixXd bad_cost = cost;
  bad_cost(1, 2) = INFINITY;
  EXPECT_PRED2(starts_with, message([&] { Sinkhorn(a, b, bad_cost, ok); }), "cost:");
  SinkhornOptions o = ok;
  o.epsilon = 0.0;
  EXPECT_PRED2(starts_with, message([&] { Sinkhorn(a, b, cost, o); }), "epsilon:");
  o = ok;
  o.epsilon = NAN;
  EXPECT_PRED2(starts_with, message([&] { Sinkhorn(a, b, cost, o); }), "epsilon:");
  o = ok;
  o.max_iter = 0;
  EXPECT_PRED2(starts_with, message([&] { Sinkhorn(a, b, cost, o); }), "max_iter:");
  o = ok;
  o.tol = -1.0;
  EXPECT_PRED2(starts_with, message([&] { Sinkhorn(a, b, cost, o); }), "tol:");
  EXPECT_PRED2(starts_with, message([&] { ParseSinkhornDomain("stabilised"); }), "domain:");
  EXPECT_PRED2(starts_with, message([&] { ParseSinkhornDomain("x", "sinkhorn.domain"); }),
               "sinkhorn.domain:");
  // The message carries the offending value.
  o = ok;
  o.max_iter = -3;
  EXPECT_NE(message([&] { o.Validate(); }).find("-3"), std::string::npos);
}

TEST(Sinkhorn, DomainNamesRoundTrip) {
  for (SinkhornDomain d : {SinkhornDomain::kLog, SinkhornDomain::kPlain})
    EXPECT_EQ(ParseSinkhornDomain(ToString(d)), d);
  EXPECT_EQ(SinkhornOptions{}.domain, SinkhornDomain::kLog);
}

// ---- RapidCheck laws -------------------------------------------------------------------------

using ::mnemo::testing::DrawSimplex;

Eigen::MatrixXd DrawCost(int n, int m) {
  const auto w = *rc::gen::container<std::vector<double>>(n * m, DoubleInRange(0.0, 2.0));
  return Eigen::Map<const Eigen::MatrixXd>(w.data(), n, m);
}

RC_GTEST_PROP(SinkhornLaws, PlanIsInvariantToRowAndColumnCostShifts, ()) {
  // C_ij + α_i + β_j changes ⟨C, P⟩ by a constant on U(a, b), so P* is unchanged.
  const int n = *rc::gen::inRange(1, 7);
  const int m = *rc::gen::inRange(1, 7);
  const Eigen::VectorXd a = DrawSimplex(n), b = DrawSimplex(m);
  const Eigen::MatrixXd cost = DrawCost(n, m);
  const auto alpha = *rc::gen::container<std::vector<double>>(n, DoubleInRange(-1.0, 1.0));
  const auto beta = *rc::gen::container<std::vector<double>>(m, DoubleInRange(-1.0, 1.0));
  Eigen::MatrixXd shifted = cost;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) shifted(i, j) += alpha[i] + beta[j];
  const double eps = *DoubleInRange(0.25, 2.0);  // cycle costs ≤ 4: well-conditioned iteration
  const SinkhornResult r0 =
      Sinkhorn(a, b, cost, SinkhornTestOptions(eps, SinkhornDomain::kLog, 1e-13));
  const SinkhornResult r1 =
      Sinkhorn(a, b, shifted, SinkhornTestOptions(eps, SinkhornDomain::kLog, 1e-13));
  RC_ASSERT(r0.converged);
  RC_ASSERT(r1.converged);
  RC_ASSERT((r0.plan - r1.plan).lpNorm<Eigen::Infinity>() <= 1e-11);
}

RC_GTEST_PROP(SinkhornLaws, SwappingMarginalsTransposesThePlan, ()) {
  const int n = *rc::gen::inRange(1, 7);
  const int m = *rc::gen::inRange(1, 7);
  const Eigen::VectorXd a = DrawSimplex(n), b = DrawSimplex(m);
  const Eigen::MatrixXd cost = DrawCost(n, m);
  const double eps = *DoubleInRange(0.25, 2.0);
  const auto domain = *rc::gen::element(SinkhornDomain::kLog, SinkhornDomain::kPlain);
  const SinkhornResult r = Sinkhorn(a, b, cost, SinkhornTestOptions(eps, domain, 1e-13));
  const SinkhornResult rt =
      Sinkhorn(b, a, cost.transpose(), SinkhornTestOptions(eps, domain, 1e-13));
  RC_ASSERT(r.converged);
  RC_ASSERT(rt.converged);
  RC_ASSERT((r.plan - rt.plan.transpose()).lpNorm<Eigen::Infinity>() <= 1e-11);
  RC_ASSERT(std::abs(r.objective - rt.objective) <= 1e-11);
}

RC_GTEST_PROP(SinkhornLaws, MarginalsHoldAfterConvergence, ()) {
  const int n = *rc::gen::inRange(1, 9);
  const int m = *rc::gen::inRange(1, 9);
  const Eigen::VectorXd a = DrawSimplex(n), b = DrawSimplex(m);
  const Eigen::MatrixXd cost = DrawCost(n, m);
  const double eps = *DoubleInRange(0.25, 2.0);
  const auto domain = *rc::gen::element(SinkhornDomain::kLog, SinkhornDomain::kPlain);
  const SinkhornResult r = Sinkhorn(a, b, cost, SinkhornTestOptions(eps, domain, 1e-12));
  RC_ASSERT(r.converged);
  RC_ASSERT(r.plan.minCoeff() >= 0.0);
  RC_ASSERT((r.plan.rowwise().sum() - a).lpNorm<1>() +
                (r.plan.colwise().sum().transpose() - b).lpNorm<1>() <=
            1e-12);
}

}  // namespace
}  // namespace mnemo
