// The project's one random number generator. There is no global RNG anywhere: everything that
// samples takes an explicit `Rng&` (or owns one, as every env does), and tests use fixed seeds.
//
// The engine is std::mt19937_64, whose output sequence the C++ standard fixes. The distributions
// are written out below instead of taken from <random> (std::normal_distribution and friends are
// implementation-defined), so the same seed gives the same numbers with every standard library and
// in every reimplementation that follows these formulas:
//   Uniform01()  U = (w >> 11) · 2^-53 for one 64-bit word w: a dyadic rational in [0, 1)
//   Uniform(a,b) a + (b − a) U
//   Normal()     Z = sqrt(−2 log1p(−U1)) cos(2π U2), one pair of uniforms per draw (Box–Muller;
//                the sine partner is discarded so that the stream position never depends on how
//                many normals were drawn before); 1 − U1 ∈ (0, 1] keeps the logarithm finite
//   Below(n)     j ∈ {0, …, n − 1} uniform: words w < 2^64 mod n are rejected, so that the rest is
//                a whole number of copies of {0, …, n − 1}, and j = w mod n
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <iosfwd>
#include <limits>
#include <random>
#include <string>

namespace mnemo {

class Rng {
 public:
  // A UniformRandomBitGenerator of 64-bit words, so an Rng can drive code written for <random>.
  using result_type = std::uint64_t;
  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return std::numeric_limits<result_type>::max(); }

  explicit Rng(std::uint64_t seed = 0) : engine_(seed) {}
  void Seed(std::uint64_t seed) { engine_.seed(seed); }

  // The next raw 64-bit word.
  result_type operator()() { return engine_(); }
  result_type Next() { return engine_(); }

  double Uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double Uniform(double low, double high) { return low + (high - low) * Uniform01(); }
  double Normal();
  // n must be at least 1.
  std::uint64_t Below(std::uint64_t n);

  // The engine's whole state as text (the standard's stream format), for checkpoints; Restore
  // throws InvalidArgument("<field>: …") on text that is not such a state.
  std::string Save() const;
  void Restore(const std::string& state, const std::string& field = "rng state");

  friend bool operator==(const Rng& a, const Rng& b) { return a.engine_ == b.engine_; }

 private:
  std::mt19937_64 engine_;
};

// n draws of N(mean, diag(std²)), one per row: X(p, j) = mean_j + std_j Z, drawn row by row.
// Throws InvalidArgument when the sizes differ, n < 0, or an entry is not finite / std < 0.
Eigen::MatrixXd SampleDiagGaussian(const Eigen::VectorXd& mean,
                                   const Eigen::VectorXd& std,
                                   Eigen::Index n,
                                   Rng& rng);

}  // namespace mnemo
