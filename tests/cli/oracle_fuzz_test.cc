// Fuzz of every oracle op through HandleLine (in-process): well-formed requests with random and
// extreme finite numbers (zeros, ±1e-300, ±1e300, subnormals, ±DBL_MAX, random magnitudes from
// 1e-300 to 1e300) and sizes from 0 up to a small cap. The contract (docs/oracle.md) is that every
// such line is answered — ok:true with finite numbers, or ok:false with a message naming a field —
// and that nothing aborts the process (a MNEMO_CHECK reached from a request would kill this test).
// The request shapes follow docs/oracle.md's op table; values are drawn to hit the edges.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "cli/oracle/json_io.h"
#include "cli/oracle/ops.h"
#include "cli/oracle/oracle.h"
#include "core/rng.h"

namespace mnemo::oracle {
namespace {

constexpr double kMax = std::numeric_limits<double>::max();
constexpr double kDenormMin = std::numeric_limits<double>::denorm_min();

// One finite number: one time in two from a list of edge values, else ±10^U with U uniform on
// [−300, 300], else a moderate number.
double Number(Rng& rng) {
  static constexpr double kEdges[] = {0.0,     -0.0,  1.0,    -1.0,       0.5,      1e-300,
                                      -1e-300, 1e300, -1e300, 1e-160,     1e160,    1e-8,
                                      1e8,     kMax,  -kMax,  kDenormMin, 2.2e-308, 1e150};
  switch (rng.Below(3)) {
    case 0:
      return kEdges[rng.Below(std::size(kEdges))];
    case 1: {
      const double magnitude = std::pow(10.0, rng.Uniform(-300.0, 300.0));
      return rng.Below(2) == 0 ? magnitude : -magnitude;
    }
    default:
      return rng.Uniform(-3.0, 3.0);
  }
}

double Moderate(Rng& rng) {
  return rng.Uniform(-3.0, 3.0);
}

// A number > 0 most of the time (standard deviations, ρ, ε, τ), sometimes any number.
double Positive(Rng& rng) {
  const double x = std::abs(Number(rng));
  if (rng.Below(8) == 0) return Number(rng);
  return x == 0.0 ? 1e-300 : x;
}

// A size: mostly 0..4, sometimes up to `cap`.
int Size(Rng& rng, int cap) {
  return rng.Below(6) == 0 ? static_cast<int>(rng.Below(cap + 1)) : static_cast<int>(rng.Below(5));
}

Json VectorOf(Rng& rng, int n, double (*draw)(Rng&)) {
  Json v = Json::array();
  for (int i = 0; i < n; ++i) v.push_back(draw(rng));
  return v;
}

Json MatrixOf(Rng& rng, int rows, int cols, double (*draw)(Rng&)) {
  Json m = Json::array();
  for (int i = 0; i < rows; ++i) m.push_back(VectorOf(rng, cols, draw));
  return m;
}

// A probability vector of size n with entries spanning many magnitudes (some zero), normalised in
// double; one time in eight any vector instead.
Json Simplex(Rng& rng, int n) {
  if (rng.Below(8) == 0) return VectorOf(rng, n, Number);
  std::vector<double> w(static_cast<std::size_t>(n));
  double sum = 0.0;
  for (double& x : w) {
    const std::uint64_t kind = rng.Below(4);
    x = kind == 0 ? 0.0 : kind == 1 ? std::pow(10.0, rng.Uniform(-300.0, 0.0)) : rng.Uniform01();
    sum += x;
  }
  if (n > 0 && sum == 0.0) w[0] = sum = 1.0;
  Json v = Json::array();
  for (double x : w) v.push_back(x / sum);
  return v;
}

// Sinkhorn's options, each present one time in two.
void AddSinkhornOptions(Rng& rng, Json& request) {
  if (rng.Below(2) == 0) request["epsilon"] = Positive(rng);
  if (rng.Below(2) == 0) request["max_iter"] = static_cast<int>(1 + rng.Below(60));
  if (rng.Below(2) == 0) request["tol"] = Positive(rng);
  if (rng.Below(2) == 0) request["domain"] = rng.Below(2) == 0 ? "log" : "plain";
}

void AddSimilarityOptions(Rng& rng, Json& request, int d) {
  static constexpr const char* kKernels[] = {"mixed", "cosine", "euclidean", "inverse_distance",
                                             "attention"};
  const char* kernel = kKernels[rng.Below(std::size(kKernels))];
  request["kernel"] = kernel;
  if (rng.Below(2) == 0) request["alpha"] = rng.Below(2) == 0 ? rng.Uniform01() : Number(rng);
  if (rng.Below(2) == 0) request["eps"] = Positive(rng);
  if (std::string(kernel) == "attention") {
    const int rows = 1 + Size(rng, 6);
    request["w_query"] = MatrixOf(rng, rows, d, Number);
    request["w_key"] = MatrixOf(rng, rows, d, Number);
  }
}

// One well-formed request of `op` (shapes consistent, values anywhere).
Json Request(const std::string& op, Rng& rng) {
  Json r = Json::object();
  r["id"] = static_cast<std::int64_t>(rng.Below(1000000));
  r["op"] = op;
  const int cap = 24;
  if (op == "similarity" || op == "retrieve") {
    const int d = 1 + Size(rng, cap);
    const int m = Size(rng, cap);
    r["query"] = VectorOf(rng, d, Number);
    r["keys"] = MatrixOf(rng, m, d, Number);
    AddSimilarityOptions(rng, r, d);
    if (op == "retrieve") {
      r["values"] = MatrixOf(rng, m, 1 + Size(rng, cap), Number);
      static constexpr const char* kWeightings[] = {"softmax", "median_softmax", "exp_distance",
                                                    "inverse_distance"};
      r["weighting"] = kWeightings[rng.Below(std::size(kWeightings))];
      if (rng.Below(2) == 0) r["temperature"] = Positive(rng);
      if (rng.Below(2) == 0) {
        r["k"] = static_cast<int>(rng.Below(m + 2));
      } else if (rng.Below(2) == 0) {
        r["k_min"] = static_cast<int>(rng.Below(4));
        r["k_max"] = static_cast<int>(1 + rng.Below(6));
      }
    }
  } else if (op == "fuse_gradient") {
    const int d = Size(rng, cap);
    r["grad"] = VectorOf(rng, d, Number);
    r["grad_hist"] = VectorOf(rng, d, Number);
    if (rng.Below(2) == 0) r["grad_all_prev"] = VectorOf(rng, d, Number);
    r["form"] = rng.Below(2) == 0 ? "recursive" : "convex";
    if (rng.Below(2) == 0) r["alpha"] = Number(rng);
    if (rng.Below(2) == 0) r["eps"] = rng.Below(2) == 0 ? rng.Uniform(0.0, 0.5) : Positive(rng);
    if (rng.Below(3) == 0) r["beta"] = rng.Below(2) == 0 ? rng.Uniform01() : Number(rng);
  } else if (op == "perturb_action") {
    const int d = Size(rng, cap);
    r["action"] = VectorOf(rng, d, Number);
    r["direction"] = VectorOf(rng, d, Number);
    const double t_max = Positive(rng);
    r["t_max"] = t_max;
    r["t"] = rng.Below(2) == 0 ? t_max * rng.Uniform01() : Number(rng);
    const double lo = Positive(rng);
    r["lambda_min"] = lo;
    const double hi = lo + Positive(rng);
    r["lambda_max"] = rng.Below(2) == 0 && std::isfinite(hi) ? hi : Number(rng);
    if (rng.Below(2) == 0) r["eps"] = Positive(rng);
  } else if (op == "gaussian_w2" || op == "gaussian_kl") {
    const int d = 1 + Size(rng, cap);
    r["mean_a"] = VectorOf(rng, d, Number);
    r["std_a"] = VectorOf(rng, d, Positive);
    r["mean_b"] = VectorOf(rng, d, Number);
    r["std_b"] = VectorOf(rng, d, Positive);
  } else if (op == "gaussian_barycenter") {
    const int k = 1 + Size(rng, cap);
    const int d = 1 + Size(rng, cap);
    r["means"] = MatrixOf(rng, k, d, Number);
    r["stds"] = MatrixOf(rng, k, d, Positive);
    r["weights"] = Simplex(rng, k);
  } else if (op == "gaussian_prox") {
    const int d = 1 + Size(rng, 8);
    r["mean_hist"] = VectorOf(rng, d, Number);
    r["std_hist"] = VectorOf(rng, d, Positive);
    r["mean_anchor"] = VectorOf(rng, d, Number);
    r["std_anchor"] = VectorOf(rng, d, Positive);
    r["rho"] = Positive(rng);
    r["kl"] = rng.Below(2) == 0 ? "forward" : "reverse";
  } else if (op == "sinkhorn") {
    const int n = 1 + Size(rng, cap);
    const int m = 1 + Size(rng, cap);
    r["a"] = Simplex(rng, n);
    r["b"] = Simplex(rng, m);
    r["cost"] = MatrixOf(rng, n, m, Number);
    AddSinkhornOptions(rng, r);
  } else if (op == "categorical_fuse") {
    const int n = 1 + Size(rng, cap);
    r["p"] = Simplex(rng, n);
    r["p_hist"] = Simplex(rng, n);
    AddSinkhornOptions(rng, r);
  } else if (op == "gaussian_sample_fuse") {
    const int n = 2 + Size(rng, 12);
    const int d = 1 + Size(rng, 6);
    r["samples_a"] = MatrixOf(rng, n, d, rng.Below(2) == 0 ? Number : Moderate);
    r["samples_b"] = MatrixOf(rng, n, d, Number);
    static constexpr const char* kTransports[] = {"as_written", "barycentric_projection"};
    r["transport"] = kTransports[rng.Below(2)];
    if (rng.Below(2) == 0) r["ddof"] = static_cast<int>(rng.Below(2));
    if (rng.Below(3) == 0) r["std_floor"] = Positive(rng);
    AddSinkhornOptions(rng, r);
  }
  return r;
}

// Every number in `value` is finite (the serializer promises it; checked on the parsed text).
bool AllFinite(const Json& value) {
  if (value.is_number()) return std::isfinite(value.get<double>());
  if (value.is_array() || value.is_object()) {
    for (const Json& item : value)
      if (!AllFinite(item)) return false;
  }
  return true;
}

TEST(OracleFuzz, EveryWellFormedRequestOfEveryOpIsAnswered) {
  Rng rng(20261221);
  const auto start = std::chrono::steady_clock::now();
  std::map<std::string, std::pair<int, int>> tally;  // op → (ok:true, ok:false)
  constexpr int kPerOp = 1000;
  for (const Op& op : Ops()) {
    const std::string name(op.name);
    for (int trial = 0; trial < kPerOp; ++trial) {
      const Json request = Request(name, rng);
      const std::string line = Serialize(request);
      const std::string answer = HandleLine(line);  // an abort here fails the whole test binary
      Json response;
      ASSERT_NO_THROW(response = Json::parse(answer)) << line << "\n" << answer;
      ASSERT_TRUE(response.is_object()) << answer;
      EXPECT_EQ(response["id"], request["id"]) << answer;
      ASSERT_TRUE(response["ok"].is_boolean()) << answer;
      if (response["ok"].get<bool>()) {
        ++tally[name].first;
        EXPECT_TRUE(AllFinite(response)) << line << "\n" << answer;
      } else {
        ++tally[name].second;
        ASSERT_TRUE(response["error"].is_string()) << answer;
        const std::string error = response["error"].get<std::string>();
        // A message that names a field ("<field>: ..."), and not a bug of ours.
        EXPECT_NE(error.find(": "), std::string::npos) << line << "\n" << error;
        EXPECT_NE(error.rfind("internal error", 0), 0u) << line << "\n" << error;
      }
    }
  }
  // The fuzz has power: every op (except the field-less `ops`) is answered both ways.
  for (const auto& [name, counts] : tally) {
    EXPECT_GT(counts.first, 0) << name << " never succeeded";
    if (name != "ops") EXPECT_GT(counts.second, 0) << name << " never failed";
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  RecordProperty("seconds", fmt::format("{:.2f}", seconds));
}

// The three requests of the issue that used to abort the stream (SIGABRT from a MNEMO_CHECK in the
// reverse prox), now answered with the closed-form limits they approach: for ρ → ∞ the prox is the
// anchor, and for σ_hist = 1e160 ≫ √ρ, σ_anchor it is the history (ρ/σ_hist² = 1e-320).
TEST(OracleFuzz, ExtremeReverseProxRequestsAreAnswered) {
  const auto ask = [](const std::string& line) { return Json::parse(HandleLine(line)); };
  const Json a = ask(R"({"id":1,"op":"gaussian_prox","mean_hist":[0],"std_hist":[1],)"
                     R"("mean_anchor":[0],"std_anchor":[1],"rho":1e300,"kl":"reverse"})");
  ASSERT_TRUE(a["ok"].get<bool>()) << a.dump();
  EXPECT_EQ(a["mean"][0].get<double>(), 0.0);
  EXPECT_EQ(a["std"][0].get<double>(), 1.0);
  const Json b = ask(R"({"id":2,"op":"gaussian_prox","mean_hist":[0],"std_hist":[0.5],)"
                     R"("mean_anchor":[0],"std_anchor":[2],"rho":1e250,"kl":"reverse"})");
  ASSERT_TRUE(b["ok"].get<bool>()) << b.dump();
  // s* − s_a ≈ (s_h − s_a) s_a²/ρ = −6e-250: s* rounds to the anchor's σ.
  EXPECT_EQ(b["std"][0].get<double>(), 2.0);
  EXPECT_EQ(b["mean"][0].get<double>(), 0.0);
  const Json c = ask(R"({"id":3,"op":"gaussian_prox","mean_hist":[0],"std_hist":[1e160],)"
                     R"("mean_anchor":[0],"std_anchor":[1],"rho":1,"kl":"reverse"})");
  ASSERT_TRUE(c["ok"].get<bool>()) << c.dump();
  // s* = s_h + O(ρ/s_h) = s_h to double precision; the objective is then ρ KL(anchor ‖ hist) =
  // log(1e160) + 1/(2·1e320) − ½.
  EXPECT_EQ(c["std"][0].get<double>(), 1e160);
  EXPECT_NEAR(c["objective"].get<double>(), 160.0 * std::log(10.0) - 0.5, 1e-12);
}

}  // namespace
}  // namespace mnemo::oracle
