// The statistics of `mnemo experiment report`: interquartile mean, stratified-bootstrap confidence
// intervals, probability of improvement, Welch's t-test and performance profiles.
//
// Scores are grouped by task: `TaskScores s` holds s[m] = the final scores of the runs (seeds) of
// task m. The aggregate definitions follow Agarwal, Schwarzer, Castro, Courville & Bellemare,
// "Deep Reinforcement Learning at the Edge of the Statistical Precipice", NeurIPS 2021 (and its
// library rliable):
//   IQM(x)        = mean of the middle 50% of the sorted runs, i.e. scipy's trim_mean(x, 0.25):
//                   ⌊n/4⌋ runs are cut from each end (n < 4 cuts nothing: the IQM is the mean);
//   stratified bootstrap (their §4.1): a replicate draws, for every task m independently, n_m runs
//                   with replacement from that task's n_m runs (tasks are strata, never resampled);
//                   the (1−α) interval is the percentile interval of the statistic over the
//                   replicates;
//   P(X > Y)      = (1/M) Σ_m (1/(n_m k_m)) Σ_i Σ_j S(x_{m,i}, y_{m,j}), S = 1 if x > y, ½ if x =
//   y,
//                   0 otherwise (the Mann–Whitney U statistic divided by n·k, averaged over tasks);
//   performance profile  F(τ) = fraction of all runs whose (normalised) score is > τ.
// Welch's t-test: t = (x̄ − ȳ) / √(s_x²/n + s_y²/k), Welch–Satterthwaite
//   ν = (s_x²/n + s_y²/k)² / ((s_x²/n)²/(n−1) + (s_y²/k)²/(k−1)), two-sided p = 2·P(T_ν > |t|)
//   (Welch 1947; Student's t distribution from Boost.Math).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/rng.h"

namespace mnemo::experiments {

using TaskScores = std::vector<std::vector<double>>;  // [task][run]

double Mean(const std::vector<double>& x);
// Sample standard deviation (divisor n − 1); 0 for a single value.
double SampleStd(const std::vector<double>& x);
// The mean of the middle 50% (scipy.stats.trim_mean(x, 0.25)). Throws InvalidArgument when empty.
double InterquartileMean(std::vector<double> x);
// Every run of every task in one list, task by task.
std::vector<double> Pooled(const TaskScores& scores);

struct Interval {
  double lo = 0.0;
  double hi = 0.0;
};

struct BootstrapOptions {
  int resamples = 2000;      // replicates (rliable's default is 2000 too)
  double confidence = 0.95;  // the interval's coverage 1 − α, in (0, 1)
  void Validate() const;
};

// Percentile interval of `statistic` over stratified-bootstrap replicates of `scores` (every task
// must have at least one run). Draws from `rng` only.
Interval StratifiedBootstrapInterval(const TaskScores& scores,
                                     const std::function<double(const TaskScores&)>& statistic,
                                     const BootstrapOptions& options,
                                     Rng& rng);

// The IQM of all runs pooled, and its stratified-bootstrap interval.
double AggregateIqm(const TaskScores& scores);
Interval AggregateIqmInterval(const TaskScores& scores, const BootstrapOptions& options, Rng& rng);

// P(X > Y) averaged over tasks; x and y list the same tasks (x[m], y[m] non-empty).
double ProbabilityOfImprovement(const TaskScores& x, const TaskScores& y);
// Its interval: each replicate resamples x's and y's runs within every task independently.
Interval ProbabilityOfImprovementInterval(const TaskScores& x,
                                          const TaskScores& y,
                                          const BootstrapOptions& options,
                                          Rng& rng);

struct WelchResult {
  double t = 0.0;
  double df = 0.0;
  double p = 1.0;
  // False when both samples have zero variance (t is undefined): p is then NaN and the test says
  // nothing.
  bool defined = false;
};
// Needs at least two values in each sample (InvalidArgument otherwise).
WelchResult WelchTTest(const std::vector<double>& x, const std::vector<double>& y);

// F(τ) for each τ of `taus`: the fraction of `runs` strictly above τ.
std::vector<double> PerformanceProfile(const std::vector<double>& runs,
                                       const std::vector<double>& taus);

// The two-sided (1−α) Student-t interval of the mean of x (x̄ ± t_{1−α/2, n−1} s/√n); n = 1 gives
// [x̄, x̄].
Interval MeanInterval(const std::vector<double>& x, double confidence);

}  // namespace mnemo::experiments
