#include "experiments/stats.h"

#include <algorithm>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <limits>
#include <string>

#include "core/errors.h"

namespace mnemo::experiments {

namespace {

void RequireTasks(const TaskScores& scores, const std::string& field) {
  if (scores.empty()) ThrowInvalid(field, "no tasks");
  for (std::size_t m = 0; m < scores.size(); ++m)
    if (scores[m].empty()) ThrowInvalid(field, "task " + std::to_string(m) + " has no runs");
}

// The q-quantile of sorted values, linear interpolation between order statistics (numpy's
// default "linear" method: position q·(n−1)).
double SortedQuantile(const std::vector<double>& sorted, double q) {
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(pos));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  const double frac = pos - static_cast<double>(below);
  return sorted[below] + frac * (sorted[above] - sorted[below]);
}

Interval PercentileInterval(std::vector<double> replicates, double confidence) {
  std::sort(replicates.begin(), replicates.end());
  const double alpha = 1.0 - confidence;
  return {SortedQuantile(replicates, alpha / 2.0), SortedQuantile(replicates, 1.0 - alpha / 2.0)};
}

// One stratified replicate: n_m draws with replacement within each task m.
void Resample(const TaskScores& scores, Rng& rng, TaskScores& out) {
  out.resize(scores.size());
  for (std::size_t m = 0; m < scores.size(); ++m) {
    const std::vector<double>& runs = scores[m];
    out[m].resize(runs.size());
    for (double& v : out[m]) v = runs[rng.Below(runs.size())];
  }
}

// P(X > Y) on one task: (1/(n k)) Σ_i Σ_j S(x_i, y_j).
double TaskProbabilityOfImprovement(const std::vector<double>& x, const std::vector<double>& y) {
  double wins = 0.0;
  for (double xi : x)
    for (double yj : y) wins += xi > yj ? 1.0 : (xi == yj ? 0.5 : 0.0);  // S(x_i, y_j)
  return wins / (static_cast<double>(x.size()) * static_cast<double>(y.size()));
}

}  // namespace

double Mean(const std::vector<double>& x) {
  if (x.empty()) ThrowInvalid("scores", "no values");
  double sum = 0.0;
  for (double v : x) sum += v;
  return sum / static_cast<double>(x.size());
}

double SampleStd(const std::vector<double>& x) {
  const double mean = Mean(x);
  if (x.size() < 2) return 0.0;
  double ss = 0.0;
  for (double v : x) ss += (v - mean) * (v - mean);
  return std::sqrt(ss / static_cast<double>(x.size() - 1));  // s = √(Σ(x−x̄)²/(n−1))
}

double InterquartileMean(std::vector<double> x) {
  if (x.empty()) ThrowInvalid("scores", "the interquartile mean of no values");
  std::sort(x.begin(), x.end());
  const std::size_t cut = x.size() / 4;  // ⌊0.25 n⌋ from each end (trim_mean(x, 0.25))
  double sum = 0.0;
  for (std::size_t i = cut; i < x.size() - cut; ++i) sum += x[i];
  return sum / static_cast<double>(x.size() - 2 * cut);
}

std::vector<double> Pooled(const TaskScores& scores) {
  std::vector<double> all;
  for (const auto& task : scores) all.insert(all.end(), task.begin(), task.end());
  return all;
}

void BootstrapOptions::Validate() const {
  if (resamples < 1)
    ThrowInvalid("bootstrap.resamples", "must be >= 1, got " + std::to_string(resamples));
  if (!(confidence > 0.0 && confidence < 1.0))
    ThrowInvalid("bootstrap.confidence", "must be in (0, 1), got " + FormatNumber(confidence));
}

Interval StratifiedBootstrapInterval(const TaskScores& scores,
                                     const std::function<double(const TaskScores&)>& statistic,
                                     const BootstrapOptions& options,
                                     Rng& rng) {
  options.Validate();
  RequireTasks(scores, "scores");
  std::vector<double> replicates(static_cast<std::size_t>(options.resamples));
  TaskScores sample;
  for (double& r : replicates) {
    Resample(scores, rng, sample);
    r = statistic(sample);
  }
  return PercentileInterval(std::move(replicates), options.confidence);
}

double AggregateIqm(const TaskScores& scores) {
  RequireTasks(scores, "scores");
  return InterquartileMean(Pooled(scores));
}

Interval AggregateIqmInterval(const TaskScores& scores, const BootstrapOptions& options, Rng& rng) {
  return StratifiedBootstrapInterval(
      scores, [](const TaskScores& s) { return AggregateIqm(s); }, options, rng);
}

double ProbabilityOfImprovement(const TaskScores& x, const TaskScores& y) {
  RequireTasks(x, "x");
  RequireTasks(y, "y");
  if (x.size() != y.size())
    ThrowInvalid("y",
                 "has " + std::to_string(y.size()) + " tasks, x has " + std::to_string(x.size()));
  double sum = 0.0;
  for (std::size_t m = 0; m < x.size(); ++m) sum += TaskProbabilityOfImprovement(x[m], y[m]);
  return sum / static_cast<double>(x.size());  // the mean over tasks
}

Interval ProbabilityOfImprovementInterval(const TaskScores& x,
                                          const TaskScores& y,
                                          const BootstrapOptions& options,
                                          Rng& rng) {
  options.Validate();
  (void)ProbabilityOfImprovement(x, y);  // validates the shapes
  std::vector<double> replicates(static_cast<std::size_t>(options.resamples));
  TaskScores xs, ys;
  for (double& r : replicates) {
    Resample(x, rng, xs);
    Resample(y, rng, ys);
    r = ProbabilityOfImprovement(xs, ys);
  }
  return PercentileInterval(std::move(replicates), options.confidence);
}

WelchResult WelchTTest(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() < 2)
    ThrowInvalid("x", "Welch's t-test needs >= 2 values, got " + std::to_string(x.size()));
  if (y.size() < 2)
    ThrowInvalid("y", "Welch's t-test needs >= 2 values, got " + std::to_string(y.size()));
  const double n = static_cast<double>(x.size());
  const double k = static_cast<double>(y.size());
  const double sx = SampleStd(x), sy = SampleStd(y);
  const double vx = sx * sx / n;  // s_x²/n
  const double vy = sy * sy / k;  // s_y²/k
  WelchResult r;
  if (vx + vy == 0.0) {
    r.t = std::numeric_limits<double>::quiet_NaN();
    r.df = std::numeric_limits<double>::quiet_NaN();
    r.p = std::numeric_limits<double>::quiet_NaN();
    return r;
  }
  r.defined = true;
  r.t = (Mean(x) - Mean(y)) / std::sqrt(vx + vy);  // t
  r.df = (vx + vy) * (vx + vy) /
         (vx * vx / (n - 1.0) + vy * vy / (k - 1.0));  // ν (Welch–Satterthwaite)
  const boost::math::students_t dist(r.df);
  r.p = 2.0 * boost::math::cdf(boost::math::complement(dist, std::fabs(r.t)));  // 2·P(T_ν > |t|)
  return r;
}

std::vector<double> PerformanceProfile(const std::vector<double>& runs,
                                       const std::vector<double>& taus) {
  if (runs.empty()) ThrowInvalid("runs", "a performance profile of no runs");
  std::vector<double> f;
  f.reserve(taus.size());
  for (double tau : taus) {
    std::size_t above = 0;
    for (double v : runs) above += v > tau ? 1 : 0;
    f.push_back(static_cast<double>(above) / static_cast<double>(runs.size()));  // F(τ)
  }
  return f;
}

Interval MeanInterval(const std::vector<double>& x, double confidence) {
  if (!(confidence > 0.0 && confidence < 1.0))
    ThrowInvalid("confidence", "must be in (0, 1), got " + FormatNumber(confidence));
  const double mean = Mean(x);
  if (x.size() < 2) return {mean, mean};
  const double n = static_cast<double>(x.size());
  const boost::math::students_t dist(n - 1.0);
  const double q = boost::math::quantile(dist, 1.0 - (1.0 - confidence) / 2.0);  // t_{1−α/2, n−1}
  const double half = q * SampleStd(x) / std::sqrt(n);
  return {mean - half, mean + half};
}

}  // namespace mnemo::experiments
