// The wrappers (envs/wrappers/): ClipAction, RescaleAction, RunningMeanStd, NormalizeObservation,
// NormalizeReward, RecordEpisodeStatistics, with Hopper-v4 and a deterministic fake env inside.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "core/errors.h"
#include "core/rng.h"
#include "envs/registry.h"
#include "envs/wrappers/clip_action.h"
#include "envs/wrappers/normalize_observation.h"
#include "envs/wrappers/normalize_reward.h"
#include "envs/wrappers/record_episode_statistics.h"
#include "envs/wrappers/rescale_action.h"
#include "envs/wrappers/running_mean_std.h"
#include "envs/wrappers/time_limit.h"
#include "tests/envs/env_testing.h"
#include "tests/envs/fake_env.h"

namespace mnemo::envs {
namespace {

using testing::FakeEnv;

Eigen::VectorXd UniformVector(Rng& rng, const Eigen::VectorXd& low, const Eigen::VectorXd& high) {
  Eigen::VectorXd x(low.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) x(i) = rng.Uniform(low(i), high(i));
  return x;
}

Eigen::VectorXd UniformVector(Rng& rng, int dim, double low, double high) {
  return UniformVector(rng, Eigen::VectorXd::Constant(dim, low),
                       Eigen::VectorXd::Constant(dim, high));
}

// Bit patterns, so that −0.0 ≠ 0.0 and a NaN equals itself.
std::vector<std::uint64_t> Bits(const Eigen::VectorXd& x) {
  std::vector<std::uint64_t> bits;
  for (Eigen::Index i = 0; i < x.size(); ++i) bits.push_back(std::bit_cast<std::uint64_t>(x(i)));
  return bits;
}

template <typename F>
std::string InvalidMessage(F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

// ---------------------------------------------------------------------------------- ClipAction

TEST(ClipAction, NeverPassesAnOutOfBoundsAction) {
  auto fake = std::make_unique<FakeEnv>();
  FakeEnv* inner = fake.get();
  ClipAction env(std::move(fake));
  const Space& space = inner->action_space();
  EXPECT_EQ(env.action_space().low(), space.low());
  EXPECT_EQ(env.action_space().high(), space.high());
  env.Reset(1);
  Rng rng(2);
  for (int k = 0; k < 2000; ++k) {
    // Mostly far outside the bounds, sometimes inside, sometimes exactly on them.
    Eigen::VectorXd a = UniformVector(rng, 2, -1e3, 1e3);
    if (k % 4 == 0) a = UniformVector(rng, space.low(), space.high());
    if (k % 7 == 0) a(k % 2) = (k % 3 == 0) ? space.low()(k % 2) : space.high()(k % 2);
    env.Step(a);
    const Eigen::VectorXd& passed = inner->last_action();
    ASSERT_TRUE(space.Contains(passed)) << "step " << k << ": " << passed.transpose();
    for (int i = 0; i < 2; ++i) {
      const double expected = a(i) < space.low()(i)    ? space.low()(i)
                              : a(i) > space.high()(i) ? space.high()(i)
                                                       : a(i);  // in bounds: unchanged
      ASSERT_EQ(passed(i), expected) << "step " << k << " entry " << i;
    }
  }
}

TEST(ClipAction, HopperStepsAsWithTheClippedAction) {
  ClipAction clipped(Make("Hopper-v4"));
  auto plain = Make("Hopper-v4");
  ASSERT_EQ(clipped.Reset(4), plain->Reset(4));
  Rng rng(9);
  for (int t = 0; t < 50; ++t) {
    const Eigen::VectorXd a = UniformVector(rng, 3, -3.0, 3.0);
    const StepResult rc = clipped.Step(a);
    const StepResult rp = plain->Step(a.cwiseMax(-1.0).cwiseMin(1.0));
    ASSERT_EQ(rc.observation, rp.observation) << t;
    ASSERT_EQ(rc.reward, rp.reward) << t;
    ASSERT_EQ(rc.info, rp.info) << t;  // reward_ctrl saw the clipped action
    ASSERT_EQ(rc.terminated, rp.terminated);
    if (rc.terminated) break;
  }
}

TEST(ClipAction, RejectsNonFiniteAndWrongSizeActionsWithoutStepping) {
  auto fake = std::make_unique<FakeEnv>();
  FakeEnv* inner = fake.get();
  ClipAction env(std::move(fake));
  env.Reset(0);
  for (const Eigen::VectorXd& bad : {Eigen::VectorXd(Eigen::Vector2d(std::nan(""), 0.0)),
                                     Eigen::VectorXd(Eigen::Vector2d(0.0, INFINITY)),
                                     Eigen::VectorXd(Eigen::Vector3d::Zero())}) {
    const std::string message = InvalidMessage([&] { env.Step(bad); });
    EXPECT_NE(message.find("action"), std::string::npos) << message;
    EXPECT_EQ(inner->steps(), 0);
  }
}

// ------------------------------------------------------------------------------- RescaleAction

TEST(RescaleAction, MapsBoundsToBoundsAndIsAffine) {
  auto fake = std::make_unique<FakeEnv>();
  const Space inner_space = fake->action_space();  // [−1, 1] × [−2, 3]
  const Eigen::Vector2d min(-0.5, 10.0), max(0.25, 20.0);
  RescaleAction env(std::move(fake), min, max);
  EXPECT_EQ(env.action_space().low(), Eigen::VectorXd(min));
  EXPECT_EQ(env.action_space().high(), Eigen::VectorXd(max));
  EXPECT_EQ(env.Transform(min), inner_space.low());   // exactly
  EXPECT_EQ(env.Transform(max), inner_space.high());  // exactly
  // Coordinate-wise corners, too.
  EXPECT_EQ(env.Transform(Eigen::Vector2d(min(0), max(1))),
            Eigen::VectorXd(Eigen::Vector2d(inner_space.low()(0), inner_space.high()(1))));
  Rng rng(3);
  const Eigen::VectorXd scale =
      (inner_space.high() - inner_space.low()).cwiseQuotient(Eigen::VectorXd(max - min));
  for (int k = 0; k < 1000; ++k) {
    const Eigen::VectorXd a = UniformVector(rng, min, max), b = UniformVector(rng, min, max);
    const double lambda = rng.Uniform(-0.5, 1.5);
    const Eigen::VectorXd fa = env.Transform(a), fb = env.Transform(b);
    // f(λa + (1−λ)b) = λ f(a) + (1−λ) f(b): a few roundings of values of order 10.
    const Eigen::VectorXd lhs = env.Transform(lambda * a + (1 - lambda) * b);
    const Eigen::VectorXd rhs = lambda * fa + (1 - lambda) * fb;
    ASSERT_LT((lhs - rhs).cwiseAbs().maxCoeff(), 1e-13) << k;
    // and its slope is (high − low) / (max − min), its offset low − slope · min.
    const Eigen::VectorXd expected =
        inner_space.low() + scale.cwiseProduct(a - Eigen::VectorXd(min));
    ASSERT_LT((fa - expected).cwiseAbs().maxCoeff(), 1e-14) << k;
    // Inside [min, max] ↦ inside [low, high].
    ASSERT_TRUE(inner_space.Contains(fa)) << k;
  }
}

TEST(RescaleAction, HopperInUnitIntervalIsHopperInItsOwnBounds) {
  RescaleAction rescaled(Make("Hopper-v4"), 0.0, 1.0);
  auto plain = Make("Hopper-v4");
  EXPECT_EQ(rescaled.action_space().ToString(), "Box(0.0, 1.0, (3,), float32)");
  ASSERT_EQ(rescaled.Reset(6), plain->Reset(6));
  Rng rng(1);
  for (int t = 0; t < 30; ++t) {
    // Dyadic u = k/16, for which both 2u − 1 and lerp(−1, 1, u) are exact.
    Eigen::VectorXd u(3);
    for (int i = 0; i < 3; ++i) u(i) = static_cast<double>(rng.Below(17)) / 16.0;
    const StepResult a = rescaled.Step(u), b = plain->Step(2.0 * u.array() - 1.0);
    ASSERT_EQ(a.observation, b.observation) << t;
    ASSERT_EQ(a.reward, b.reward) << t;
    if (a.terminated) break;
  }
}

TEST(RescaleAction, RejectsBadBoundsNamingThem) {
  EXPECT_NE(InvalidMessage([] {
              RescaleAction(std::make_unique<FakeEnv>(), 1.0, 1.0);
            }).find("min_action"),
            std::string::npos);
  EXPECT_NE(InvalidMessage([] {
              RescaleAction(std::make_unique<FakeEnv>(), 2.0, -1.0);
            }).find("min_action"),
            std::string::npos);
  EXPECT_NE(InvalidMessage([] {
              RescaleAction(std::make_unique<FakeEnv>(), Eigen::Vector3d(0, 0, 0),
                            Eigen::Vector3d(1, 1, 1));
            }).find("min_action"),
            std::string::npos);
  EXPECT_NE(InvalidMessage([] {
              RescaleAction(std::make_unique<FakeEnv>(), 0.0, INFINITY);
            }).find("min_action"),
            std::string::npos);
  RescaleAction env(std::make_unique<FakeEnv>(), 0.0, 1.0);
  env.Reset(0);
  EXPECT_NE(InvalidMessage([&] { env.Step(Eigen::Vector2d(std::nan(""), 0.5)); }).find("action"),
            std::string::npos);
}

// ------------------------------------------------------------------------------ RunningMeanStd

TEST(RunningMeanStd, StartsAtGymnasiumsPriorAndFollowsItsFormula) {
  RunningMeanStd rms(2);
  EXPECT_EQ(rms.mean(), Eigen::VectorXd::Zero(2));
  EXPECT_EQ(rms.var(), Eigen::VectorXd::Ones(2));
  EXPECT_EQ(rms.count(), 1e-4);
  const Eigen::Vector2d x(3.0, -2.0);
  rms.Update(Eigen::VectorXd(x));
  // δ = x, n' = 1.0001, mean = x / n', var = (1e-4 + x² · 1e-4 / n') / n'.
  const double n = 1e-4 + 1.0;
  EXPECT_EQ(rms.count(), n);
  for (int j = 0; j < 2; ++j) {
    EXPECT_DOUBLE_EQ(rms.mean()(j), x(j) / n);
    EXPECT_DOUBLE_EQ(rms.var()(j), (1e-4 + x(j) * x(j) * 1e-4 / n) / n);
  }
}

TEST(RunningMeanStd, SingleSampleUpdateIsABatchOfOne) {
  RunningMeanStd a(3), b(3);
  Rng rng(4);
  for (int k = 0; k < 50; ++k) {
    const Eigen::VectorXd x = UniformVector(rng, 3, -5.0, 5.0);
    a.Update(x);
    b.UpdateBatch(x.transpose());
    ASSERT_TRUE(a == b) << k;
  }
}

// The parallel update over batches of any sizes equals the two-pass mean and (population)
// variance of everything seen, the prior included as a pseudo-sample of weight 1e-4 with mean 0
// and variance 1.
TEST(RunningMeanStd, ParallelUpdateEqualsTwoPassStatisticsOfEverythingSeen) {
  RunningMeanStd rms(3);
  Rng rng(8);
  std::vector<Eigen::VectorXd> seen;
  const Eigen::Vector3d offset(5.0, -100.0, 0.0), scale(1.0, 10.0, 1e-3);
  for (int batch_size : {1, 3, 7, 1, 1, 64, 2, 200, 5, 1}) {
    Eigen::MatrixXd batch(batch_size, 3);
    for (int r = 0; r < batch_size; ++r) {
      Eigen::VectorXd x(3);
      for (int j = 0; j < 3; ++j) x(j) = offset(j) + scale(j) * rng.Normal();
      batch.row(r) = x.transpose();
      seen.push_back(x);
    }
    if (batch_size == 1)
      rms.Update(batch.row(0).transpose());
    else
      rms.UpdateBatch(batch);

    const double prior = 1e-4, total = prior + static_cast<double>(seen.size());
    EXPECT_NEAR(rms.count(), total, 1e-12);  // summed batch by batch: a few roundings
    for (int j = 0; j < 3; ++j) {
      double sum = 0.0;  // pass 1: mean (the prior's mean is 0)
      for (const auto& x : seen) sum += x(j);
      const double mean = sum / total;
      double m2 = prior * (1.0 + mean * mean);  // pass 2: Σ w (x − mean)², prior: w (var + mean²)
      for (const auto& x : seen) m2 += (x(j) - mean) * (x(j) - mean);
      const double var = m2 / total;
      EXPECT_NEAR(rms.mean()(j), mean, 1e-12 * (std::abs(mean) + scale(j))) << j;
      EXPECT_NEAR(rms.var()(j), var, 1e-11 * var) << j;
    }
  }
}

TEST(RunningMeanStd, HexadecimalNumbersRoundTripBitExactly) {
  for (const double x : {0.0, -0.0, 4.9e-324, -2.2250738585072009e-308, 2.2250738585072014e-308,
                         1.7976931348623157e308, -1.0 / 3.0, 0.1, 1e-4, 3.141592653589793}) {
    std::stringstream text;
    text << stats_io::FormatHex(x) << "\n";
    const double y = stats_io::ReadFinite(text, "test", "x");
    EXPECT_EQ(std::bit_cast<std::uint64_t>(y), std::bit_cast<std::uint64_t>(x))
        << stats_io::FormatHex(x);
  }
}

TEST(RunningMeanStd, SaveLoadRoundTripIsBitExact) {
  RunningMeanStd rms(5);
  // Extreme values: subnormal, −0, huge, tiny, ordinary.
  Eigen::MatrixXd batch(2, 5);
  batch << 4.9e-324, -0.0, 1e150, 1e-300, 0.1, -4.9e-324, -0.0, -1e150, 3e-300, 1.0 / 3.0;
  rms.UpdateBatch(batch);
  rms.Update(batch.row(1).transpose());
  std::stringstream text;
  rms.Save(text);
  RunningMeanStd loaded(5);
  loaded.Load(text, "test");
  EXPECT_EQ(Bits(loaded.mean()), Bits(rms.mean()));
  EXPECT_EQ(Bits(loaded.var()), Bits(rms.var()));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(loaded.count()),
            std::bit_cast<std::uint64_t>(rms.count()));
  // A decimal file with 17 significant digits reads back exactly, too.
  std::ostringstream decimal;
  decimal << "running_mean_std 5\ncount " << FormatNumber(rms.count()) << "\nmean";
  for (int j = 0; j < 5; ++j) decimal << " " << FormatNumber(rms.mean()(j));
  decimal << "\nvar";
  for (int j = 0; j < 5; ++j) decimal << " " << FormatNumber(rms.var()(j));
  decimal << "\nend\n";
  std::istringstream decimal_in(decimal.str());
  RunningMeanStd from_decimal(5);
  from_decimal.Load(decimal_in, "test");
  EXPECT_EQ(Bits(from_decimal.mean()), Bits(rms.mean()));
  EXPECT_EQ(Bits(from_decimal.var()), Bits(rms.var()));
}

// ------------------------------------------------------------------------ NormalizeObservation

TEST(NormalizeObservation, ReturnsTheObservationNormalisedByStatisticsThatIncludeIt) {
  NormalizeObservation env(Make("Hopper-v4"));
  auto raw = Make("Hopper-v4");
  EXPECT_EQ(env.observation_space().dim(), 11);
  EXPECT_FALSE(env.observation_space().bounded());
  RunningMeanStd expected_stats(11);
  const auto check = [&](const Eigen::VectorXd& normalized, const Eigen::VectorXd& x) {
    expected_stats.Update(x);
    ASSERT_TRUE(env.statistics() == expected_stats);
    for (int i = 0; i < 11; ++i)
      ASSERT_EQ(normalized(i),
                (x(i) - expected_stats.mean()(i)) / std::sqrt(expected_stats.var()(i) + 1e-8));
  };
  check(env.Reset(3), raw->Reset(3));  // reset observations count too
  Rng rng(5);
  int resets = 0;
  for (int t = 0; t < 300; ++t) {
    const Eigen::VectorXd a = UniformVector(rng, 3, -1.0, 1.0);
    const StepResult r = env.Step(a), x = raw->Step(a);
    check(r.observation, x.observation);
    ASSERT_EQ(r.reward, x.reward);
    ASSERT_EQ(r.terminated, x.terminated);
    if (r.terminated || r.truncated) {
      check(env.Reset(), raw->Reset());
      ++resets;
    }
  }
  EXPECT_GT(resets, 0);
  EXPECT_GT(env.statistics().count(), 300.0);
}

TEST(NormalizeObservation, FrozenStatisticsStayFixed) {
  NormalizeObservation env(Make("Hopper-v4"));
  auto raw = Make("Hopper-v4");
  env.Reset(1);
  Rng rng(2);
  for (int t = 0; t < 40; ++t) env.Step(UniformVector(rng, 3, -1.0, 1.0));
  env.set_update(false);
  const RunningMeanStd frozen = env.statistics();
  const auto normalized = [&](const Eigen::VectorXd& x) {
    return Eigen::VectorXd((x - frozen.mean()).array() / (frozen.var().array() + 1e-8).sqrt());
  };
  ASSERT_EQ(env.Reset(7), normalized(raw->Reset(7)));
  for (int t = 0; t < 40; ++t) {
    const Eigen::VectorXd a = UniformVector(rng, 3, -1.0, 1.0);
    const StepResult r = env.Step(a);
    ASSERT_EQ(r.observation, normalized(raw->Step(a).observation)) << t;
    if (r.terminated) break;
  }
  EXPECT_TRUE(env.statistics() == frozen);
}

// Trains one wrapper, saves it, loads into a fresh one: the statistics are bit-identical and the
// two then produce bit-identical outputs (still updating).
TEST(NormalizeObservation, SaveThenLoadGivesIdenticalOutputsAfterwards) {
  NormalizeObservation trained(Make("Hopper-v4"));
  trained.Reset(11);
  Rng rng(12);
  for (int t = 0; t < 150; ++t) {
    if (trained.Step(UniformVector(rng, 3, -1.0, 1.0)).terminated) trained.Reset();
  }
  std::stringstream file;
  trained.SaveStatistics(file);
  NormalizeObservation restored(Make("Hopper-v4"));
  restored.LoadStatistics(file);
  EXPECT_EQ(Bits(restored.statistics().mean()), Bits(trained.statistics().mean()));
  EXPECT_EQ(Bits(restored.statistics().var()), Bits(trained.statistics().var()));
  EXPECT_EQ(restored.statistics().count(), trained.statistics().count());
  std::ostringstream again;
  restored.SaveStatistics(again);
  EXPECT_EQ(again.str(), file.str());

  ASSERT_EQ(Bits(trained.Reset(99)), Bits(restored.Reset(99)));
  for (int t = 0; t < 100; ++t) {
    const Eigen::VectorXd a = UniformVector(rng, 3, -1.0, 1.0);
    const StepResult x = trained.Step(a), y = restored.Step(a);
    ASSERT_EQ(Bits(x.observation), Bits(y.observation)) << t;
    if (x.terminated) {
      ASSERT_EQ(Bits(trained.Reset()), Bits(restored.Reset()));
    }
  }
  EXPECT_TRUE(trained.statistics() == restored.statistics());
}

// Each malformed file is rejected with a message naming what is wrong, and leaves the
// statistics exactly as they were.
TEST(NormalizeObservation, MalformedStatisticsAreRejectedNamingTheProblem) {
  NormalizeObservation env(std::make_unique<FakeEnv>());  // 3 entries
  env.Reset(0);
  env.Step(Eigen::Vector2d(0.5, 0.5));
  const RunningMeanStd before = env.statistics();
  const std::string good =
      "normalize_observation 1\nrunning_mean_std 3\ncount 0x1p+1\nmean 0x1p+0 0x0p+0 -0x1.8p+1\n"
      "var 0x1p-2 0x1p+0 0x1p+3\nend\n";
  {
    NormalizeObservation other(std::make_unique<FakeEnv>());
    std::istringstream in(good);
    other.LoadStatistics(in);  // the reference file itself is fine
    EXPECT_EQ(other.statistics().mean()(2), -3.0);
    EXPECT_EQ(other.statistics().var()(0), 0.25);
  }
  const auto replace = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "unexpected end of input"},
      {replace("normalize_observation", "normalize_reward"), "expected \"normalize_observation\""},
      {replace("observation 1", "observation 2"), "format version \"2\""},
      {replace("running_mean_std 3", "running_mean_std 11"), "dimension 11"},
      {replace("running_mean_std 3", "running_mean_std three"), "dimension \"three\""},
      {replace("count 0x1p+1", "count abc"), "count: \"abc\" is not a number"},
      {replace("count 0x1p+1", "count 0x0p+0"), "count must be > 0"},
      {replace("count 0x1p+1", "count -1"), "count must be > 0"},
      {replace("count 0x1p+1", "count 1e999"), "count: \"1e999\" is out of the range"},
      {replace("-0x1.8p+1", "nan"), "mean[2] must be finite"},
      {replace("-0x1.8p+1", "0x1.8q+1"), "mean[2]: \"0x1.8q+1\" is not a number"},
      {replace(" -0x1.8p+1", ""), "mean[2]: \"var\" is not a number"},
      {replace("0x1p-2", "-0x1p-2"), "var[0] must be >= 0"},
      {replace("var 0x1p-2 0x1p+0 0x1p+3\nend\n", "var 0x1p-2 0x1p+0"),
       "unexpected end of input (expected var[2])"},
      {replace("end\n", ""), "unexpected end of input (expected \"end\")"},
      {replace("end", "0x1p+0"), "expected \"end\", got \"0x1p+0\""},
      {replace("\nmean", "\nmen"), "expected \"mean\", got \"men\""},
  };
  for (const auto& [text, expected] : cases) {
    std::istringstream in(text);
    const std::string message = InvalidMessage([&] { env.LoadStatistics(in); });
    EXPECT_NE(message.find("NormalizeObservation statistics"), std::string::npos) << message;
    EXPECT_NE(message.find(expected), std::string::npos)
        << "file:\n"
        << text << "\nmessage: " << message << "\nexpected: " << expected;
    EXPECT_TRUE(env.statistics() == before) << "a failed load changed the statistics: " << text;
  }
}

// ----------------------------------------------------------------------------- NormalizeReward

// R_t = R_{t−1} γ (1 − d_t) + r_t, var from a RunningMeanStd of the R_t, reward r_t / sqrt(var +
// ε); everything else passes through. d_t includes truncation by default, not in Gymnasium's mode.
TEST(NormalizeReward, FollowsTheDiscountedReturnRecursion) {
  for (const bool reset_on_truncation : {true, false}) {
    SCOPED_TRACE(reset_on_truncation ? "reset on truncation" : "Gymnasium: terminated only");
    const double gamma = 0.9;
    // The task would terminate at t = 4, but the TimeLimit of 3 truncates every episode first.
    NormalizeReward env(std::make_unique<TimeLimit>(std::make_unique<FakeEnv>(4), 3),
                        NormalizeRewardOptions{gamma, 1e-8, reset_on_truncation});
    TimeLimit raw(std::make_unique<FakeEnv>(4), 3);
    env.Reset(2);
    raw.Reset(2);
    RunningMeanStd returns(1);
    double R = 0.0;
    Rng rng(3);
    int terminations = 0, truncations = 0;
    for (int t = 0; t < 40; ++t) {
      const Eigen::VectorXd a = UniformVector(rng, Eigen::Vector2d(-1, -2), Eigen::Vector2d(1, 3));
      const StepResult r = env.Step(a), x = raw.Step(a);
      const bool done = x.terminated || (reset_on_truncation && x.truncated);
      R = R * gamma * (done ? 0.0 : 1.0) + x.reward;
      returns.Update(Eigen::VectorXd::Constant(1, R));
      ASSERT_EQ(env.discounted_return(), R) << t;
      ASSERT_TRUE(env.statistics() == returns) << t;
      ASSERT_EQ(r.reward, x.reward / std::sqrt(returns.var()(0) + 1e-8)) << t;
      ASSERT_EQ(r.observation, x.observation);
      ASSERT_EQ(r.info, x.info);
      ASSERT_EQ(r.terminated, x.terminated);
      ASSERT_EQ(r.truncated, x.truncated);
      if (x.terminated || x.truncated) {
        // The ending step's R is its reward alone when d_t = 1.
        if (done) {
          ASSERT_EQ(env.discounted_return(), x.reward);
        }
        terminations += x.terminated;
        truncations += x.truncated && !x.terminated;
        env.Reset();
        raw.Reset();
        ASSERT_EQ(env.discounted_return(), R);  // Reset leaves R alone
      }
    }
    EXPECT_EQ(terminations, 0);  // terminate_at = 4 > the limit of 3: only truncations
    EXPECT_GT(truncations, 5);
  }
}

TEST(NormalizeReward, TerminationResetsTheReturnInBothModes) {
  for (const bool reset_on_truncation : {true, false}) {
    NormalizeReward env(std::make_unique<FakeEnv>(3),
                        NormalizeRewardOptions{0.99, 1e-8, reset_on_truncation});
    FakeEnv raw(3);
    env.Reset(5);
    raw.Reset(5);
    double R = 0.0;
    for (int t = 0; t < 9; ++t) {
      const StepResult r = env.Step(Eigen::Vector2d(0.3, -0.2));
      const StepResult x = raw.Step(Eigen::Vector2d(0.3, -0.2));
      R = x.terminated ? x.reward : R * 0.99 + x.reward;
      ASSERT_EQ(env.discounted_return(), R) << t;
      ASSERT_EQ(r.terminated, (t + 1) % 3 == 0);
      if (r.terminated) {
        env.Reset();
        raw.Reset();
      }
    }
  }
}

TEST(NormalizeReward, FrozenStatisticsAndSaveLoadGiveIdenticalOutputs) {
  NormalizeReward trained(Make("Hopper-v4"));
  trained.Reset(21);
  Rng rng(22);
  for (int t = 0; t < 120; ++t)
    if (trained.Step(UniformVector(rng, 3, -1.0, 1.0)).terminated) trained.Reset();
  std::stringstream file;
  trained.SaveStatistics(file);
  NormalizeReward restored(Make("Hopper-v4"));
  restored.LoadStatistics(file);
  EXPECT_TRUE(restored.statistics() == trained.statistics());
  EXPECT_EQ(restored.discounted_return(), trained.discounted_return());
  trained.Reset(5);
  restored.Reset(5);
  for (int t = 0; t < 60; ++t) {
    const Eigen::VectorXd a = UniformVector(rng, 3, -1.0, 1.0);
    const StepResult x = trained.Step(a), y = restored.Step(a);
    ASSERT_EQ(std::bit_cast<std::uint64_t>(x.reward), std::bit_cast<std::uint64_t>(y.reward)) << t;
    if (x.terminated) trained.Reset(), restored.Reset();
  }
  // Frozen: the statistics do not move and the reward is divided by the frozen σ.
  trained.set_update(false);
  const RunningMeanStd frozen = trained.statistics();
  auto raw = Make("Hopper-v4");
  trained.Reset(8);
  raw->Reset(8);
  for (int t = 0; t < 30; ++t) {
    const Eigen::VectorXd a = UniformVector(rng, 3, -1.0, 1.0);
    const StepResult x = trained.Step(a), y = raw->Step(a);
    ASSERT_EQ(x.reward, y.reward / std::sqrt(frozen.var()(0) + 1e-8)) << t;
    if (x.terminated) break;
  }
  EXPECT_TRUE(trained.statistics() == frozen);
}

TEST(NormalizeReward, MalformedStatisticsAreRejectedNamingTheProblem) {
  NormalizeReward env(std::make_unique<FakeEnv>());
  env.Reset(0);
  env.Step(Eigen::Vector2d(0.5, 0.5));
  const RunningMeanStd before = env.statistics();
  const double return_before = env.discounted_return();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"normalize_observation 1\n", "expected \"normalize_reward\""},
      {"normalize_reward 1\nreturn x\n", "return: \"x\" is not a number"},
      {"normalize_reward 1\nreturn 0x1p+0\nrunning_mean_std 2\n", "dimension 2"},
      {"normalize_reward 1\nreturn 0x1p+0\nrunning_mean_std 1\ncount 0x1p+0\nmean 0x0p+0\n"
       "var -0x1p+0\nend\n",
       "var[0] must be >= 0"},
      {"normalize_reward 1\nreturn 0x1p+0\nrunning_mean_std 1\ncount 0x1p+0\nmean 0x0p+0\n"
       "var 0x1p+0\n",
       "expected \"end\""},
  };
  for (const auto& [text, expected] : cases) {
    std::istringstream in(text);
    const std::string message = InvalidMessage([&] { env.LoadStatistics(in); });
    EXPECT_NE(message.find("NormalizeReward statistics"), std::string::npos) << message;
    EXPECT_NE(message.find(expected), std::string::npos) << message << " / " << expected;
    EXPECT_TRUE(env.statistics() == before);
    EXPECT_EQ(env.discounted_return(), return_before);
  }
}

TEST(NormalizeReward, RejectsBadOptions) {
  EXPECT_NE(InvalidMessage([] { NormalizeReward(std::make_unique<FakeEnv>(), 1.5); }).find("gamma"),
            std::string::npos);
  EXPECT_NE(InvalidMessage([] {
              NormalizeReward(std::make_unique<FakeEnv>(), 0.9, -1.0);
            }).find("epsilon"),
            std::string::npos);
}

// --------------------------------------------------------------------- RecordEpisodeStatistics

// Sums the rewards exactly, counts the steps, reports on the ending step only (termination by the
// task, or truncation by the TimeLimit inside it), keeps the last N in order.
TEST(RecordEpisodeStatistics, RecordsExactReturnsAndLengthsOfEndedEpisodes) {
  // The task terminates at t = 5: with a limit of 7 every episode terminates, with a limit of 4
  // every one is truncated.
  for (const int limit : {7, 4}) {
    RecordEpisodeStatistics env(std::make_unique<TimeLimit>(std::make_unique<FakeEnv>(5), limit),
                                /*buffer_length=*/3);
    env.Reset(1);
    double sum = 0.0;
    int length = 0;
    std::vector<double> returns;
    std::vector<int> lengths;
    Rng rng(4);
    for (int t = 0; t < 40; ++t) {
      const StepResult r =
          env.Step(UniformVector(rng, Eigen::Vector2d(-1, -2), Eigen::Vector2d(1, 3)));
      sum += r.reward;
      ++length;
      const bool ended = r.terminated || r.truncated;
      ASSERT_EQ(r.info.count("episode_return") == 1, ended) << t;
      ASSERT_EQ(r.info.count("episode_length") == 1, ended) << t;
      ASSERT_EQ(r.info.count("episode_time") == 1, ended) << t;
      if (ended) {
        EXPECT_EQ(r.terminated, limit == 7) << t;     // the task ends at t = 5 < 7
        EXPECT_EQ(r.truncated, limit == 4) << t;      // the TimeLimit ends it at 4 < 5
        EXPECT_EQ(r.info.at("episode_return"), sum);  // exact: the same sum in the same order
        EXPECT_EQ(r.info.at("episode_length"), length);
        EXPECT_EQ(length, limit == 7 ? 5 : 4);
        EXPECT_DOUBLE_EQ(r.info.at("episode_time"), length * 0.05);
        returns.push_back(sum);
        lengths.push_back(length);
        sum = 0.0;
        length = 0;
        env.Reset();
      }
    }
    ASSERT_GE(returns.size(), 5u);
    EXPECT_EQ(env.episode_count(), static_cast<long>(returns.size()));
    ASSERT_EQ(env.return_queue().size(), 3u);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(env.return_queue()[k], returns[returns.size() - 3 + k]);
      EXPECT_EQ(env.length_queue()[k], lengths[lengths.size() - 3 + k]);
    }
  }
}

TEST(RecordEpisodeStatistics, HopperTruncatedByItsTimeLimit) {
  RecordEpisodeStatistics env(Make("Hopper-v4", {{"max_episode_steps", 30.0}}));
  env.Reset(3);
  double sum = 0.0;
  int length = 0, truncations = 0;
  for (int t = 0; t < 95; ++t) {
    const StepResult r = env.Step(Eigen::VectorXd::Zero(3));  // standing still: healthy
    sum += r.reward;
    ++length;
    ASSERT_FALSE(r.terminated);
    if (r.truncated) {
      ++truncations;
      EXPECT_EQ(length, 30);
      EXPECT_EQ(r.info.at("episode_return"), sum);
      EXPECT_EQ(r.info.at("episode_length"), 30.0);
      EXPECT_DOUBLE_EQ(r.info.at("episode_time"), 30 * 0.008);  // dt = 0.002 · 4
      sum = 0.0;
      length = 0;
      env.Reset();
    } else {
      EXPECT_EQ(r.info.count("episode_return"), 0u);
    }
  }
  EXPECT_EQ(truncations, 3);
  EXPECT_EQ(env.return_queue().size(), 3u);
  // An episode reset before its end is not recorded, and the counters restart.
  env.Step(Eigen::VectorXd::Zero(3));
  env.Reset();
  EXPECT_EQ(env.episode_length(), 0);
  EXPECT_EQ(env.episode_return(), 0.0);
  EXPECT_EQ(env.episode_count(), 3);
}

TEST(RecordEpisodeStatistics, RejectsANonPositiveBufferLength) {
  EXPECT_NE(InvalidMessage([] {
              RecordEpisodeStatistics(std::make_unique<FakeEnv>(), 0);
            }).find("buffer_length"),
            std::string::npos);
}

}  // namespace
}  // namespace mnemo::envs
