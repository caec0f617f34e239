// Properties of the policy evolution trace H_t with fixed capacity (Definition 4.1, eq. 6;
// Appendix D).
#include "reference/evolution_trace.h"

#include <gtest/gtest.h>

#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "reference/retrieval.h"
#include "tests/support/testing.h"

namespace mnemo {
namespace {

using ::mnemo::testing::ExpectThrowsNaming;

Eigen::VectorXd State(double x) {
  return Eigen::Vector2d(x, -x);
}

// The signals held by `trace`, by index.
std::vector<int> Signals(const EvolutionTrace<int>& trace) {
  std::vector<int> out;
  for (std::size_t i = 0; i < trace.size(); ++i) out.push_back(trace.signal(i));
  return out;
}

TEST(EvolutionTrace, KeepsEverythingBelowCapacityInPushOrder) {
  for (Eviction eviction : {Eviction::kFifo, Eviction::kReservoir}) {
    EvolutionTrace<int> trace({.capacity = 5, .eviction = eviction, .seed = 3});
    for (int t = 0; t < 5; ++t) trace.Push(State(t), t);
    EXPECT_EQ(Signals(trace), (std::vector<int>{0, 1, 2, 3, 4}));
    for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(trace.state(i), State(static_cast<double>(i)));
  }
}

TEST(EvolutionTrace, FifoEvictsOldest) {
  EvolutionTrace<int> trace({.capacity = 3, .eviction = Eviction::kFifo});
  for (int t = 0; t < 10; ++t) {
    trace.Push(State(t), t);
    // the min(t + 1, 3) newest items, oldest first
    std::vector<int> expected;
    for (int u = std::max(0, t - 2); u <= t; ++u) expected.push_back(u);
    EXPECT_EQ(Signals(trace), expected) << "after push " << t;
    for (std::size_t i = 0; i < trace.size(); ++i)
      EXPECT_EQ(trace.state(i), State(trace.signal(i)));  // state and signal stay paired
  }
  EXPECT_EQ(trace.pushes(), 10u);
}

TEST(EvolutionTrace, SizeNeverExceedsCapacity) {
  for (Eviction eviction : {Eviction::kFifo, Eviction::kReservoir})
    for (std::size_t capacity : {1, 2, 7}) {
      EvolutionTrace<int> trace({.capacity = capacity, .eviction = eviction, .seed = 1});
      for (int t = 0; t < 30; ++t) {
        trace.Push(State(t), t);
        EXPECT_EQ(trace.size(), std::min<std::size_t>(capacity, static_cast<std::size_t>(t) + 1));
        EXPECT_EQ(trace.pushes(), static_cast<std::uint64_t>(t) + 1);
      }
    }
}

TEST(EvolutionTrace, CapacityZeroKeepsNothing) {
  for (Eviction eviction : {Eviction::kFifo, Eviction::kReservoir}) {
    EvolutionTrace<int> trace({.capacity = 0, .eviction = eviction});
    for (int t = 0; t < 4; ++t) trace.Push(State(t), t);
    EXPECT_TRUE(trace.empty());
    EXPECT_EQ(trace.size(), 0u);
    EXPECT_EQ(trace.pushes(), 4u);
    const Eigen::MatrixXd keys = trace.States();
    EXPECT_EQ(keys.rows(), 0);
    // retrieval from it is the empty result
    const RetrievalResult r = Retrieve(State(0.5), keys, Eigen::MatrixXd(0, 3));
    EXPECT_TRUE(r.empty);
    EXPECT_EQ(r.aggregate, Eigen::Vector3d::Zero());
  }
}

TEST(EvolutionTrace, ReservoirIsUniform) {
  // Algorithm R keeps each of the N pushed items with probability M / N. Over R independent traces
  // (seeds 0..R−1) the inclusion counts c_i have mean R p, p = M / N, and the covariance of a
  // uniform M-subset's indicators, p(1 − p)(N / (N − 1))(I − 11ᵀ/N) per trace. So
  //   X = Σ_i (c_i − R p)² (N − 1) / (N R p (1 − p))  ~  χ²_{N−1}
  // approximately (R p = 5000 per cell). The threshold is the χ²_{N−1} quantile at 1 − 1e-6: a
  // correct reservoir fails with probability 1e-6 (and the fixed seeds make the outcome fixed);
  // keeping the n-th item with probability M/(n+1) instead gives X in the thousands.
  constexpr int kN = 20, kM = 5, kTrials = 20000;
  std::vector<double> count(kN, 0.0);
  for (int trial = 0; trial < kTrials; ++trial) {
    EvolutionTrace<int> trace({.capacity = kM,
                               .eviction = Eviction::kReservoir,
                               .seed = static_cast<std::uint64_t>(trial)});
    for (int t = 0; t < kN; ++t) trace.Push(State(t), t);
    ASSERT_EQ(trace.size(), static_cast<std::size_t>(kM));
    for (int s : Signals(trace)) count[static_cast<std::size_t>(s)] += 1.0;
  }
  const double p = static_cast<double>(kM) / kN;
  double x = 0.0;
  for (double c : count) x += (c - kTrials * p) * (c - kTrials * p);
  x *= (kN - 1.0) / (kN * kTrials * p * (1.0 - p));
  const boost::math::chi_squared chi2(kN - 1);
  const double threshold = boost::math::quantile(boost::math::complement(chi2, 1e-6));
  EXPECT_LT(x, threshold) << "counts far from uniform; first " << count.front() << ", last "
                          << count.back() << ", expected " << kTrials * p;
  // and a one-sided check that the statistic is not suspiciously tiny (a broken test that always
  // gives exact counts): P(χ²_19 < q) = 1e-6
  EXPECT_GT(x, boost::math::quantile(chi2, 1e-6));
}

TEST(EvolutionTrace, ReservoirIsDeterministicForASeed) {
  auto run = [](std::uint64_t seed) {
    EvolutionTrace<int> trace({.capacity = 4, .eviction = Eviction::kReservoir, .seed = seed});
    for (int t = 0; t < 100; ++t) trace.Push(State(t), t);
    return Signals(trace);
  };
  EXPECT_EQ(run(9), run(9));
  EXPECT_NE(run(9), run(10));
}

TEST(EvolutionTrace, ClearRestartsTheTrace) {
  EvolutionTrace<int> trace({.capacity = 3, .eviction = Eviction::kReservoir, .seed = 4});
  for (int t = 0; t < 50; ++t) trace.Push(State(t), t);
  const std::vector<int> first = Signals(trace);
  trace.Clear();
  EXPECT_TRUE(trace.empty());
  EXPECT_EQ(trace.pushes(), 0u);
  trace.Push(Eigen::Vector3d(1, 2, 3), 0);  // the state dimension is free again
  trace.Clear();
  for (int t = 0; t < 50; ++t) trace.Push(State(t), t);
  EXPECT_EQ(Signals(trace), first);  // the Rng was reseeded
}

TEST(EvolutionTrace, StatesAreRowsOldestFirst) {
  EvolutionTrace<int> trace({.capacity = 4});
  EXPECT_EQ(trace.States().size(), 0);
  for (int t = 0; t < 6; ++t) trace.Push(State(t), t);
  const Eigen::MatrixXd keys = trace.States();
  ASSERT_EQ(keys.rows(), 4);
  ASSERT_EQ(keys.cols(), 2);
  for (Eigen::Index i = 0; i < 4; ++i)
    EXPECT_EQ(keys.row(i).transpose(), State(static_cast<double>(i + 2)));
}

TEST(EvolutionTrace, RetrievalTiesFavourOlderItems) {
  // Three pushes of the same state: retrieval with k = 1 returns the oldest surviving one.
  EvolutionTrace<Eigen::VectorXd> trace({.capacity = 4});
  for (int t = 0; t < 6; ++t)
    trace.Push(State(t % 2 == 0 ? 1.0 : 5.0), Eigen::VectorXd::Constant(1, t));
  // surviving: t = 2, 3, 4, 5 — states 1, 5, 1, 5
  Eigen::MatrixXd values(4, 1);
  for (std::size_t i = 0; i < 4; ++i) values.row(static_cast<Eigen::Index>(i)) = trace.signal(i);
  RetrievalOptions options;
  options.k = 1;
  const RetrievalResult r = Retrieve(State(1.0), trace.States(), values, options);
  ASSERT_EQ(r.indices, std::vector<std::size_t>{0});
  EXPECT_EQ(r.aggregate(0), 2.0);
}

TEST(EvolutionTrace, BadInputThrowsNamingField) {
  EvolutionTrace<int> trace;
  ExpectThrowsNaming([&] { trace.Push(Eigen::Vector2d(std::nan(""), 0.0), 0); }, "state");
  trace.Push(State(1.0), 1);
  ExpectThrowsNaming([&] { trace.Push(Eigen::Vector3d(1, 2, 3), 2); }, "state");
  EXPECT_EQ(trace.size(), 1u);
  EXPECT_EQ(trace.pushes(), 1u);  // rejected pushes are not counted
}

}  // namespace
}  // namespace mnemo
