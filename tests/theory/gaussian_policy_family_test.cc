// Defining properties of the Gaussian policy family: W̄₂ is the closed-form state-averaged W₂ (a
// metric), and the target contraction has modulus exactly c and the target as its fixed point.
#include "theory/gaussian_policy_family.h"

#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <boost/math/distributions/normal.hpp>
#include <boost/math/quadrature/tanh_sinh.hpp>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"

namespace mnemo::theory {
namespace {

// Fixed RapidCheck seed unless RC_PARAMS is already set (deep mode locally).
const bool kGaussianPolicyFamilyRcSeeded = [] {
  return setenv("RC_PARAMS", "seed=5404", /*overwrite=*/0) == 0;
}();

using Eigen::MatrixXd;
using Eigen::VectorXd;

// A random probability vector over S states (Dirichlet(1, …, 1)).
VectorXd RandomStateDistribution(Eigen::Index S, Rng& rng) {
  VectorXd d(S);
  for (Eigen::Index s = 0; s < S; ++s) d(s) = -std::log1p(-rng.Uniform01());
  return d / d.sum();
}

struct GaussianPolicyFamilyInstance {
  GaussianPolicyTable pi, pi_prime, target;
  VectorXd state_distribution;
  double c;
};

GaussianPolicyFamilyInstance GaussianPolicyFamilyDrawInstance() {
  const auto S = *rc::gen::inRange<int>(1, 10);
  const auto d = *rc::gen::inRange<int>(1, 5);
  const double c = *rc::gen::inRange<int>(0, 1000) / 1000.0;  // c ∈ {0, 0.001, …, 0.999}
  Rng rng(*rc::gen::arbitrary<std::uint64_t>());
  GaussianPolicyFamilyInstance in;
  in.pi = RandomGaussianPolicyTable(S, d, rng, 3.0, 2.0);
  in.pi_prime = RandomGaussianPolicyTable(S, d, rng, 3.0, 0.5);
  in.target = RandomGaussianPolicyTable(S, d, rng);
  in.state_distribution = RandomStateDistribution(S, rng);
  in.c = c;
  return in;
}

RC_GTEST_PROP(GaussianPolicyFamilyLaws, TargetContractionHasModulusExactlyC, ()) {
  const GaussianPolicyFamilyInstance in = GaussianPolicyFamilyDrawInstance();
  const TargetContraction T(in.target, in.c);
  const double before = StateAveragedW2(in.pi, in.pi_prime, in.state_distribution);
  const double after = StateAveragedW2(T.Apply(in.pi), T.Apply(in.pi_prime), in.state_distribution);
  // W̄₂(Tπ, Tπ') = c W̄₂(π, π'), exactly (up to round-off), for every reference distribution d.
  RC_ASSERT(std::abs(after - in.c * before) <= 1e-12 * (1.0 + before));
  // Per state too: W₂(Tπ(·|s), Tπ'(·|s)) = c W₂(π(·|s), π'(·|s)).
  const VectorXd per_before = PerStateW2Squared(in.pi, in.pi_prime);
  const VectorXd per_after = PerStateW2Squared(T.Apply(in.pi), T.Apply(in.pi_prime));
  RC_ASSERT((per_after - in.c * in.c * per_before).cwiseAbs().maxCoeff() <=
            1e-12 * (1.0 + per_before.maxCoeff()));
}

RC_GTEST_PROP(GaussianPolicyFamilyLaws, TargetIsTheFixedPointAndIteratesConvergeGeometrically, ()) {
  const GaussianPolicyFamilyInstance in = GaussianPolicyFamilyDrawInstance();
  const TargetContraction T(in.target, in.c);
  const GaussianPolicyTable fixed = T.Apply(in.target);
  RC_ASSERT(fixed.mean == in.target.mean);  // T π* = π*, bit for bit
  RC_ASSERT(fixed.std == in.target.std);
  // W̄₂(T^k π, π*) = c^k W̄₂(π, π*), and k single applications agree with the closed form T^k.
  const double initial = StateAveragedW2(in.pi, in.target, in.state_distribution);
  GaussianPolicyTable iterate = in.pi;
  for (int k = 1; k <= 8; ++k) {
    iterate = T.Apply(iterate);
    const GaussianPolicyTable closed = T.ApplyPower(in.pi, k);
    RC_ASSERT(StateAveragedW2(iterate, closed) <= 1e-12 * (1.0 + initial));
    const double distance = StateAveragedW2(iterate, in.target, in.state_distribution);
    RC_ASSERT(std::abs(distance - std::pow(in.c, k) * initial) <= 1e-12 * (1.0 + initial));
    RC_ASSERT((iterate.std.array() > 0.0).all());
  }
}

RC_GTEST_PROP(GaussianPolicyFamilyLaws, StateAveragedW2IsAMetric, ()) {
  const GaussianPolicyFamilyInstance in = GaussianPolicyFamilyDrawInstance();
  const VectorXd& d = in.state_distribution;
  const double ab = StateAveragedW2(in.pi, in.pi_prime, d);
  const double ba = StateAveragedW2(in.pi_prime, in.pi, d);
  const double ac = StateAveragedW2(in.pi, in.target, d);
  const double cb = StateAveragedW2(in.target, in.pi_prime, d);
  RC_ASSERT(ab == ba);                                 // symmetry
  RC_ASSERT(StateAveragedW2(in.pi, in.pi, d) == 0.0);  // identity
  RC_ASSERT(ab <= ac + cb + 1e-12 * (1.0 + ac + cb));  // triangle inequality
  RC_ASSERT(ab > 0.0);                                 // distinct random tables, d > 0 a.s.
}

// An independent derivation of the 1-D closed form: W₂² = ∫₀¹ (F^{-1}(u) − G^{-1}(u))² du with the
// Boost normal quantiles and tanh-sinh quadrature (which handles the endpoint singularities).
TEST(GaussianPolicyFamily, OneDimensionalW2MatchesQuantileIntegral) {
  const VectorXd mean = (VectorXd(3) << 0.0, -1.5, 2.0).finished();
  const VectorXd std = (VectorXd(3) << 1.0, 0.3, 2.5).finished();
  const VectorXd mean_prime = (VectorXd(3) << 0.5, 1.0, 2.0).finished();
  const VectorXd std_prime = (VectorXd(3) << 2.0, 0.3, 0.1).finished();
  const auto pi = GaussianPolicyTable::OneDimensional(mean, std);
  const auto pi_prime = GaussianPolicyTable::OneDimensional(mean_prime, std_prime);
  const VectorXd closed = PerStateW2Squared(pi, pi_prime);
  boost::math::quadrature::tanh_sinh<double> integrator;
  for (Eigen::Index s = 0; s < 3; ++s) {
    const boost::math::normal f(mean(s), std(s)), g(mean_prime(s), std_prime(s));
    const double integral = integrator.integrate(
        [&](double u) {
          const double diff = boost::math::quantile(f, u) - boost::math::quantile(g, u);
          return diff * diff;
        },
        0.0, 1.0);
    EXPECT_NEAR(closed(s), integral, 1e-9 * (1.0 + integral)) << "state " << s;
  }
}

TEST(GaussianPolicyFamily, UniformAverageEqualsExplicitUniformDistribution) {
  Rng rng(41);
  const auto a = RandomGaussianPolicyTable(5, 2, rng);
  const auto b = RandomGaussianPolicyTable(5, 2, rng);
  EXPECT_NEAR(StateAveragedW2(a, b), StateAveragedW2(a, b, VectorXd::Constant(5, 0.2)), 1e-15);
  // A point mass on one state gives that state's W₂.
  VectorXd point = VectorXd::Zero(5);
  point(3) = 1.0;
  EXPECT_NEAR(StateAveragedW2(a, b, point), std::sqrt(PerStateW2Squared(a, b)(3)), 1e-15);
}

TEST(GaussianPolicyFamily, ConvertsToAndFromReferenceDiagGaussians) {
  Rng rng(42);
  const auto a = RandomGaussianPolicyTable(4, 3, rng);
  std::vector<DiagGaussian> states;
  for (Eigen::Index s = 0; s < a.num_states(); ++s) states.push_back(a.At(s));
  const auto b = GaussianPolicyTable::FromStates(states);
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.std, b.std);
  EXPECT_EQ(states[2].mean, a.mean.row(2).transpose());
}

TEST(GaussianPolicyFamily, InvalidInputIsRejectedNamingTheField) {
  Rng rng(43);
  const auto a = RandomGaussianPolicyTable(3, 2, rng);
  GaussianPolicyTable bad = a;
  bad.std(1, 0) = 0.0;
  EXPECT_THROW(bad.Validate(), InvalidArgument);
  EXPECT_THROW(TargetContraction(a, 1.0), InvalidArgument);
  EXPECT_THROW(TargetContraction(a, -0.1), InvalidArgument);
  EXPECT_THROW(StateAveragedW2(a, RandomGaussianPolicyTable(4, 2, rng)), InvalidArgument);
  EXPECT_THROW(StateAveragedW2(a, a, VectorXd::Constant(3, 0.5)), InvalidArgument);
  try {
    TargetContraction(a, 1.5);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("modulus"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mnemo::theory
