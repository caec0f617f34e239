// The golden vectors of the oracle (docs/oracle-golden.md): the cases, their tolerances, the
// comparison and the writer of DIR.
#include "cli/oracle/golden.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>

#include "cli/common/args.h"
#include "cli/oracle/oracle.h"
#include "core/errors.h"
#include "core/rng.h"

namespace mnemo::oracle {
namespace {

namespace fs = std::filesystem;

// Every op's random cases draw from Rng(kGoldenSeed + its position in GoldenOps()), so that adding
// a case to one op leaves the others' bytes alone.
constexpr std::uint64_t kGoldenSeed = 20261221;

// ---------------------------------------------------------------------------------------------
// Random request values, rounded to 3 decimals so that the stored requests stay readable
// (nlohmann prints the shortest form that round-trips: 0.123, not 0.12299999999999999).

double Round3(double x) {
  const double r = std::round(x * 1000.0) / 1000.0;
  return r == 0.0 ? 0.0 : r;  // no -0
}

Json RandomVector(Rng& rng, int n, double lo, double hi) {
  Json v = Json::array();
  for (int i = 0; i < n; ++i) v.push_back(Round3(rng.Uniform(lo, hi)));
  return v;
}

Json RandomNormalVector(Rng& rng, int n, double scale = 1.0) {
  Json v = Json::array();
  for (int i = 0; i < n; ++i) v.push_back(Round3(scale * rng.Normal()));
  return v;
}

Json RandomMatrix(Rng& rng, int rows, int cols, double lo, double hi) {
  Json m = Json::array();
  for (int i = 0; i < rows; ++i) m.push_back(RandomVector(rng, cols, lo, hi));
  return m;
}

Json RandomNormalMatrix(Rng& rng, int rows, int cols, double scale = 1.0) {
  Json m = Json::array();
  for (int i = 0; i < rows; ++i) m.push_back(RandomNormalVector(rng, cols, scale));
  return m;
}

// A probability vector with entries c_i / Σc, c_i ∈ {1, ..., 20}: sums to 1 within a few ulps.
Json RandomSimplex(Rng& rng, int n) {
  std::vector<double> counts(static_cast<std::size_t>(n));
  double total = 0.0;
  for (double& c : counts) total += (c = 1.0 + static_cast<double>(rng.Below(20)));
  Json p = Json::array();
  for (double c : counts) p.push_back(c / total);
  return p;
}

int RandomSize(Rng& rng, int lo, int hi) {
  return lo + static_cast<int>(rng.Below(static_cast<std::uint64_t>(hi - lo + 1)));
}

// ---------------------------------------------------------------------------------------------
// Building the cases of one op: each request is sent to HandleLine and its answer checked
// against the case's kind.

class CaseList {
 public:
  explicit CaseList(std::string op) : op_(std::move(op)) {}

  // A typical or edge case: must answer ok:true.
  void Ok(const std::string& name, const std::string& kind, const Json& fields) {
    Add(name, kind, fields, "");
  }
  // An error case: must answer ok:false with an error naming `field` ("<field>: ...").
  void Error(const std::string& name, const Json& fields, const std::string& field) {
    Add(name, "error", fields, field);
  }

  std::vector<GoldenCase> Take() { return std::move(cases_); }

 private:
  void Add(const std::string& name,
           const std::string& kind,
           const Json& fields,
           const std::string& error_field) {
    for (const GoldenCase& c : cases_)
      if (c.name == name)
        throw std::logic_error(fmt::format("golden: {}: case name '{}' used twice", op_, name));
    Json request = Json::object();
    request["id"] = fmt::format("{}/{}", op_, name);
    request["op"] = op_;
    for (const auto& [key, value] : fields.items()) request[key] = value;
    GoldenCase c{
        .op = op_, .name = name, .kind = kind, .request_text = request.dump(), .response_text = ""};
    c.response_text = HandleLine(c.request_text);
    const Json response = Json::parse(c.response_text);
    const bool ok = response.at("ok").get<bool>();
    if (kind != "error" && !ok)
      throw std::logic_error(fmt::format("golden: {}/{} ({}) answered ok:false: {}", op_, name,
                                         kind, response.at("error").get<std::string>()));
    if (kind == "error") {
      if (ok)
        throw std::logic_error(
            fmt::format("golden: {}/{} is an error case but answered ok:true", op_, name));
      const std::string error = response.at("error").get<std::string>();
      if (error.rfind(error_field + ":", 0) != 0)
        throw std::logic_error(fmt::format("golden: {}/{}: the error does not name '{}': {}", op_,
                                           name, error_field, error));
    }
    cases_.push_back(std::move(c));
  }

  std::string op_;
  std::vector<GoldenCase> cases_;
};

// ---------------------------------------------------------------------------------------------
// The cases, one function per op (docs/oracle.md has every field).

std::vector<GoldenCase> SimilarityCases(Rng& rng) {
  CaseList cases("similarity");
  const std::array<const char*, 4> kernels = {"mixed", "cosine", "euclidean", "inverse_distance"};
  for (int i = 0; i < 4; ++i) {
    const int d = RandomSize(rng, 1, 4), m = RandomSize(rng, 1, 5);
    cases.Ok(fmt::format("random_{}", kernels[i]), "typical",
             {{"query", RandomNormalVector(rng, d)},
              {"keys", RandomNormalMatrix(rng, m, d)},
              {"kernel", kernels[i]},
              {"alpha", Round3(rng.Uniform01())}});
  }
  {
    const int d = RandomSize(rng, 2, 3), m = RandomSize(rng, 2, 4), p = RandomSize(rng, 1, 3);
    cases.Ok("random_attention", "typical",
             {{"query", RandomNormalVector(rng, d)},
              {"keys", RandomNormalMatrix(rng, m, d)},
              {"kernel", "attention"},
              {"w_query", RandomNormalMatrix(rng, p, d)},
              {"w_key", RandomNormalMatrix(rng, p, d)}});
  }
  cases.Ok("empty_memory", "edge", {{"query", {1, 2}}, {"keys", Json::array()}});
  cases.Ok("one_key", "edge", {{"query", {1, 2}}, {"keys", {{0.5, -1}}}});
  cases.Ok("zero_query", "edge", {{"query", {0, 0}}, {"keys", {{1, 0}, {0, 0}}}});
  cases.Ok("zero_query_cosine", "edge",
           {{"query", {0, 0, 0}}, {"keys", {{1, 2, 3}, {0, 0, 0}}}, {"kernel", "cosine"}});
  cases.Ok("duplicate_keys", "edge",
           {{"query", {0.3, -0.2}}, {"keys", {{1, 1}, {1, 1}, {-2, 0.5}}}});
  cases.Ok("key_equals_query_inverse_distance", "edge",
           {{"query", {1, -1}}, {"keys", {{1, -1}, {2, -1}}}, {"kernel", "inverse_distance"}});
  cases.Ok("tiny_eps_inverse_distance", "edge",
           {{"query", {1, -1}},
            {"keys", {{1, -1}, {1.5, -1}}},
            {"kernel", "inverse_distance"},
            {"eps", 1e-300}});
  cases.Ok("alpha_0", "edge", {{"query", {1, 2}}, {"keys", {{2, 1}, {-1, 0}}}, {"alpha", 0}});
  cases.Ok("alpha_1", "edge", {{"query", {1, 2}}, {"keys", {{2, 1}, {-1, 0}}}, {"alpha", 1}});
  cases.Ok("large_values_euclidean", "edge",
           {{"query", {1e150, 0}}, {"keys", {{-1e150, 0}, {1e150, 1}}}, {"kernel", "euclidean"}});
  cases.Error("missing_query", {{"keys", {{1}}}}, "query");
  cases.Error("ragged_keys", {{"query", {1, 2}}, {"keys", {{1, 2}, {3}}}}, "keys");
  cases.Error("keys_wrong_dimension", {{"query", {1, 2}}, {"keys", {{1, 2, 3}}}}, "keys");
  cases.Error("alpha_above_1", {{"query", {1}}, {"keys", {{1}}}, {"alpha", 1.5}}, "alpha");
  cases.Error("eps_zero", {{"query", {1}}, {"keys", {{1}}}, {"eps", 0}}, "eps");
  cases.Error("unknown_kernel", {{"query", {1}}, {"keys", {{1}}}, {"kernel", "gaussian"}},
              "kernel");
  cases.Error("attention_without_w_query",
              {{"query", {1}}, {"keys", {{1}}}, {"kernel", "attention"}}, "w_query");
  cases.Error("query_entry_not_a_number", {{"query", {1, "x"}}, {"keys", Json::array()}}, "query");
  return cases.Take();
}

std::vector<GoldenCase> RetrieveCases(Rng& rng) {
  CaseList cases("retrieve");
  const std::array<const char*, 4> weightings = {"softmax", "median_softmax", "exp_distance",
                                                 "inverse_distance"};
  for (int i = 0; i < 4; ++i) {
    const int d = RandomSize(rng, 1, 3), m = RandomSize(rng, 2, 6), dv = RandomSize(rng, 1, 3);
    cases.Ok(fmt::format("random_{}", weightings[i]), "typical",
             {{"query", RandomNormalVector(rng, d)},
              {"keys", RandomNormalMatrix(rng, m, d)},
              {"values", RandomNormalMatrix(rng, m, dv)},
              {"weighting", weightings[i]},
              {"temperature", Round3(rng.Uniform(0.2, 2.0))},
              {"k", RandomSize(rng, 0, m)}});
  }
  {
    const int m = 9;
    cases.Ok("random_adaptive_k", "typical",
             {{"query", RandomNormalVector(rng, 2)},
              {"keys", RandomNormalMatrix(rng, m, 2)},
              {"values", RandomNormalMatrix(rng, m, 2)},
              {"k_min", 2},
              {"k_max", 5}});
  }
  cases.Ok("empty_memory", "edge",
           {{"query", {1, 2}}, {"keys", Json::array()}, {"values", Json::array()}});
  cases.Ok("one_item", "edge", {{"query", {1, 2}}, {"keys", {{0, 1}}}, {"values", {{3, -3}}}});
  cases.Ok("k_larger_than_memory", "edge",
           {{"query", {1, 0}}, {"keys", {{1, 0}, {0, 1}}}, {"values", {{1}, {2}}}, {"k", 5}});
  cases.Ok("score_ties_lower_index_first", "edge",
           {{"query", {1, 0}},
            {"keys", {{0, 1}, {2, 0}, {0, 1}, {2, 0}}},
            {"values", {{1}, {2}, {3}, {4}}},
            {"k", 3}});
  cases.Ok("duplicate_keys_different_values", "edge",
           {{"query", {0.5, 0.5}},
            {"keys", {{1, 1}, {1, 1}}},
            {"values", {{1, 0}, {0, 1}}},
            {"weighting", "softmax"}});
  cases.Ok("tiny_temperature", "edge",
           {{"query", {1, 0}},
            {"keys", {{1, 0}, {0.9, 0.1}, {-1, 0}}},
            {"values", {{1}, {2}, {3}}},
            {"temperature", 1e-6}});
  cases.Ok("large_temperature", "edge",
           {{"query", {1, 0}},
            {"keys", {{1, 0}, {0.9, 0.1}, {-1, 0}}},
            {"values", {{1}, {2}, {3}}},
            {"temperature", 1e6}});
  cases.Ok("zero_query", "edge",
           {{"query", {0, 0}}, {"keys", {{1, 0}, {0, 2}}}, {"values", {{1}, {-1}}}});
  cases.Ok(
      "adaptive_k_above_memory", "edge",
      {{"query", {1}}, {"keys", {{1}, {2}}}, {"values", {{1}, {2}}}, {"k_min", 4}, {"k_max", 6}});
  cases.Error("k_and_k_max",
              {{"query", {1}}, {"keys", {{1}}}, {"values", {{1}}}, {"k", 1}, {"k_max", 2}}, "k");
  cases.Error("k_min_without_k_max",
              {{"query", {1}}, {"keys", {{1}}}, {"values", {{1}}}, {"k_min", 1}}, "k_min");
  cases.Error("k_min_above_k_max",
              {{"query", {1}}, {"keys", {{1}}}, {"values", {{1}}}, {"k_min", 3}, {"k_max", 2}},
              "k_min");
  cases.Error("values_rows_mismatch", {{"query", {1}}, {"keys", {{1}, {2}}}, {"values", {{1}}}},
              "values");
  cases.Error("temperature_zero",
              {{"query", {1}}, {"keys", {{1}}}, {"values", {{1}}}, {"temperature", 0}},
              "temperature");
  cases.Error("k_not_integral", {{"query", {1}}, {"keys", {{1}}}, {"values", {{1}}}, {"k", 1.5}},
              "k");
  cases.Error("k_negative", {{"query", {1}}, {"keys", {{1}}}, {"values", {{1}}}, {"k", -1}}, "k");
  cases.Error("unknown_weighting",
              {{"query", {1}}, {"keys", {{1}}}, {"values", {{1}}}, {"weighting", "uniform"}},
              "weighting");
  cases.Error("missing_values", {{"query", {1}}, {"keys", {{1}}}}, "values");
  return cases.Take();
}

std::vector<GoldenCase> FuseGradientCases(Rng& rng) {
  CaseList cases("fuse_gradient");
  for (int i = 0; i < 3; ++i) {
    const int d = RandomSize(rng, 1, 5);
    cases.Ok(fmt::format("random_recursive_{}", i), "typical",
             {{"grad", RandomNormalVector(rng, d)},
              {"grad_hist", RandomNormalVector(rng, d)},
              {"grad_all_prev", RandomNormalVector(rng, d)},
              {"alpha", Round3(rng.Uniform(0.5, 3.0))}});
  }
  for (int i = 0; i < 2; ++i) {
    const int d = RandomSize(rng, 1, 5);
    cases.Ok(fmt::format("random_convex_{}", i), "typical",
             {{"grad", RandomNormalVector(rng, d)},
              {"grad_hist", RandomNormalVector(rng, d)},
              {"form", "convex"}});
  }
  {
    const int d = RandomSize(rng, 2, 4);
    cases.Ok("random_fixed_beta", "typical",
             {{"grad", RandomNormalVector(rng, d)},
              {"grad_hist", RandomNormalVector(rng, d)},
              {"form", "convex"},
              {"beta", Round3(rng.Uniform01())}});
  }
  cases.Ok("zero_grad", "edge", {{"grad", {0, 0}}, {"grad_hist", {1, -1}}, {"form", "convex"}});
  cases.Ok("empty_memory_zero_hist", "edge",
           {{"grad", {1, -2}}, {"grad_hist", {0, 0}}, {"form", "convex"}});
  cases.Ok("both_zero", "edge", {{"grad", {0, 0}}, {"grad_hist", {0, 0}}});
  cases.Ok("aligned", "edge", {{"grad", {1, 2}}, {"grad_hist", {2, 4}}, {"form", "convex"}});
  cases.Ok("opposite", "edge", {{"grad", {1, 2}}, {"grad_hist", {-1, -2}}, {"form", "convex"}});
  cases.Ok("beta_0", "edge", {{"grad", {1, 2}}, {"grad_hist", {3, 4}}, {"beta", 0}});
  cases.Ok("beta_1", "edge",
           {{"grad", {1, 2}}, {"grad_hist", {3, 4}}, {"grad_all_prev", {5, 6}}, {"beta", 1}});
  cases.Ok("large_alpha", "edge",
           {{"grad", {1, 0}}, {"grad_hist", {0.6, 0.8}}, {"alpha", 1e6}, {"form", "convex"}});
  cases.Ok("tiny_eps", "edge", {{"grad", {1, 0}}, {"grad_hist", {0, 1}}, {"eps", 1e-300}});
  cases.Error("eps_too_large", {{"grad", {1}}, {"grad_hist", {1}}, {"eps", 0.7}}, "eps");
  cases.Error("grad_hist_size", {{"grad", {1, 2}}, {"grad_hist", {1}}}, "grad_hist");
  cases.Error("grad_all_prev_size",
              {{"grad", {1, 2}}, {"grad_hist", {1, 2}}, {"grad_all_prev", {1}}}, "grad_all_prev");
  cases.Error("beta_above_1", {{"grad", {1}}, {"grad_hist", {1}}, {"beta", 1.5}}, "beta");
  cases.Error("unknown_form", {{"grad", {1}}, {"grad_hist", {1}}, {"form", "mixture"}}, "form");
  cases.Error("missing_grad", {{"grad_hist", {1}}}, "grad");
  return cases.Take();
}

std::vector<GoldenCase> PerturbActionCases(Rng& rng) {
  CaseList cases("perturb_action");
  for (int i = 0; i < 4; ++i) {
    const int d = RandomSize(rng, 1, 4);
    const double t_max = Round3(rng.Uniform(1.0, 100.0));
    cases.Ok(fmt::format("random_{}", i), "typical",
             {{"action", RandomVector(rng, d, -1.0, 1.0)},
              {"direction", RandomNormalVector(rng, d)},
              {"t", Round3(t_max * rng.Uniform01())},
              {"t_max", t_max},
              {"lambda_min", Round3(rng.Uniform(0.0, 0.05))},
              {"lambda_max", Round3(rng.Uniform(0.05, 0.5))}});
  }
  cases.Ok("zero_direction", "edge", {{"action", {0.5, -0.5}}, {"direction", {0, 0}}, {"t", 1}});
  cases.Ok("t_0", "edge", {{"action", {0.5}}, {"direction", {2}}, {"t", 0}, {"lambda_min", 0.01}});
  cases.Ok("t_max", "edge", {{"action", {0.5}}, {"direction", {-2}}, {"t", 10}, {"t_max", 10}});
  cases.Ok("lambda_min_equals_max", "edge",
           {{"action", {0, 0}},
            {"direction", {3, 4}},
            {"t", 0.5},
            {"lambda_min", 0.2},
            {"lambda_max", 0.2}});
  cases.Ok("tiny_direction", "edge", {{"action", {0}}, {"direction", {1e-12}}, {"t", 1}});
  cases.Error("t_above_t_max", {{"action", {0}}, {"direction", {1}}, {"t", 2}}, "t");
  cases.Error(
      "lambda_max_below_min",
      {{"action", {0}}, {"direction", {1}}, {"t", 0}, {"lambda_min", 0.5}, {"lambda_max", 0.1}},
      "lambda_max");
  cases.Error("t_max_zero", {{"action", {0}}, {"direction", {1}}, {"t", 0}, {"t_max", 0}}, "t_max");
  cases.Error("direction_size", {{"action", {0, 1}}, {"direction", {1}}, {"t", 0}}, "direction");
  cases.Error("missing_t", {{"action", {0}}, {"direction", {1}}}, "t");
  return cases.Take();
}

// gaussian_w2 and gaussian_kl take the same fields.
std::vector<GoldenCase> GaussianPairCases(const std::string& op, Rng& rng) {
  CaseList cases(op);
  for (int i = 0; i < 4; ++i) {
    const int d = RandomSize(rng, 1, 4);
    cases.Ok(fmt::format("random_{}", i), "typical",
             {{"mean_a", RandomNormalVector(rng, d)},
              {"std_a", RandomVector(rng, d, 0.1, 2.0)},
              {"mean_b", RandomNormalVector(rng, d)},
              {"std_b", RandomVector(rng, d, 0.1, 2.0)}});
  }
  // Both orders of one pair: W_2 is symmetric, KL is not.
  const Json a_mean = {0, 1}, a_std = {1, 0.5}, b_mean = {0.5, 0}, b_std = {2, 0.25};
  cases.Ok("pair_a_b", "edge",
           {{"mean_a", a_mean}, {"std_a", a_std}, {"mean_b", b_mean}, {"std_b", b_std}});
  cases.Ok("pair_b_a", "edge",
           {{"mean_a", b_mean}, {"std_a", b_std}, {"mean_b", a_mean}, {"std_b", a_std}});
  cases.Ok("identical", "edge",
           {{"mean_a", {1, 2}}, {"std_a", {0.5, 3}}, {"mean_b", {1, 2}}, {"std_b", {0.5, 3}}});
  cases.Ok("tiny_stds", "edge",
           {{"mean_a", {0}}, {"std_a", {1e-150}}, {"mean_b", {1e-150}}, {"std_b", {2e-150}}});
  cases.Ok("large_means", "edge",
           {{"mean_a", {1e100}}, {"std_a", {1}}, {"mean_b", {-1e100}}, {"std_b", {1}}});
  cases.Error("std_a_negative",
              {{"mean_a", {0, 0}}, {"std_a", {1, -1}}, {"mean_b", {0, 0}}, {"std_b", {1, 1}}},
              "std_a");
  cases.Error("std_b_zero", {{"mean_a", {0}}, {"std_a", {1}}, {"mean_b", {0}}, {"std_b", {0}}},
              "std_b");
  cases.Error("mean_b_size",
              {{"mean_a", {0}}, {"std_a", {1}}, {"mean_b", {0, 1}}, {"std_b", {1, 1}}}, "mean_b");
  cases.Error("std_a_size",
              {{"mean_a", {0, 1}}, {"std_a", {1}}, {"mean_b", {0, 1}}, {"std_b", {1, 1}}}, "std_a");
  cases.Error("empty_mean_a",
              {{"mean_a", Json::array()},
               {"std_a", Json::array()},
               {"mean_b", Json::array()},
               {"std_b", Json::array()}},
              "mean_a");
  cases.Error("missing_std_b", {{"mean_a", {0}}, {"std_a", {1}}, {"mean_b", {0}}}, "std_b");
  return cases.Take();
}

std::vector<GoldenCase> GaussianBarycenterCases(Rng& rng) {
  CaseList cases("gaussian_barycenter");
  for (int i = 0; i < 4; ++i) {
    const int k = RandomSize(rng, 1, 4), d = RandomSize(rng, 1, 3);
    cases.Ok(fmt::format("random_{}", i), "typical",
             {{"means", RandomNormalMatrix(rng, k, d)},
              {"stds", RandomMatrix(rng, k, d, 0.1, 2.0)},
              {"weights", RandomSimplex(rng, k)}});
  }
  cases.Ok("one_component", "edge", {{"means", {{1, -1}}}, {"stds", {{0.5, 2}}}, {"weights", {1}}});
  cases.Ok("one_hot_weights", "edge",
           {{"means", {{1}, {2}, {3}}}, {"stds", {{1}, {2}, {3}}}, {"weights", {0, 1, 0}}});
  cases.Ok("identical_components", "edge",
           {{"means", {{1, 2}, {1, 2}}}, {"stds", {{3, 4}, {3, 4}}}, {"weights", {0.5, 0.5}}});
  cases.Error("weights_do_not_sum_to_1",
              {{"means", {{1}, {2}}}, {"stds", {{1}, {1}}}, {"weights", {0.5, 0.6}}}, "weights");
  cases.Error("negative_weight",
              {{"means", {{1}, {2}}}, {"stds", {{1}, {1}}}, {"weights", {1.5, -0.5}}}, "weights");
  cases.Error("stds_rows", {{"means", {{1}, {2}}}, {"stds", {{1}}}, {"weights", {0.5, 0.5}}},
              "stds");
  cases.Error("std_zero", {{"means", {{1}, {2}}}, {"stds", {{1}, {0}}}, {"weights", {0.5, 0.5}}},
              "stds");
  cases.Error("weights_size", {{"means", {{1}, {2}}}, {"stds", {{1}, {1}}}, {"weights", {1}}},
              "weights");
  cases.Error("empty_means",
              {{"means", Json::array()}, {"stds", Json::array()}, {"weights", Json::array()}},
              "means");
  return cases.Take();
}

std::vector<GoldenCase> GaussianProxCases(Rng& rng) {
  CaseList cases("gaussian_prox");
  for (const char* kl : {"forward", "reverse"}) {
    for (int i = 0; i < 3; ++i) {
      const int d = RandomSize(rng, 1, 3);
      cases.Ok(fmt::format("random_{}_{}", kl, i), "typical",
               {{"mean_hist", RandomNormalVector(rng, d)},
                {"std_hist", RandomVector(rng, d, 0.2, 2.0)},
                {"mean_anchor", RandomNormalVector(rng, d)},
                {"std_anchor", RandomVector(rng, d, 0.2, 2.0)},
                {"rho", Round3(rng.Uniform(0.05, 5.0))},
                {"kl", kl}});
    }
  }
  const Json hist_mean = {1, -0.5}, hist_std = {0.5, 2}, anchor_mean = {-1, 0.5},
             anchor_std = {1, 1};
  for (const char* kl : {"forward", "reverse"}) {
    // ρ → 0 gives π^hist, ρ → ∞ gives π_anchor (gaussian_prox.h), in both directions.
    for (const auto& [label, rho] : {std::pair{"small_rho", 1e-12}, std::pair{"large_rho", 1e12},
                                     std::pair{"huge_rho", 1e300}}) {
      cases.Ok(fmt::format("{}_{}", label, kl), "edge",
               {{"mean_hist", hist_mean},
                {"std_hist", hist_std},
                {"mean_anchor", anchor_mean},
                {"std_anchor", anchor_std},
                {"rho", rho},
                {"kl", kl}});
    }
    cases.Ok(fmt::format("hist_equals_anchor_{}", kl), "edge",
             {{"mean_hist", {0.3}},
              {"std_hist", {0.7}},
              {"mean_anchor", {0.3}},
              {"std_anchor", {0.7}},
              {"rho", 2},
              {"kl", kl}});
  }
  // The reverse prox's profile has two local minima when |m_h − m_a| is large against s_a and √ρ
  // (gaussian_prox.h): (2, 3, 0, 0.01, 0.3) has the wide one global (g ≈ 1.63 at s ≈ 2.97 against
  // 12.93 at s ≈ 0.0116); (14, 0.03, 0, 0.15, 44) the narrow one (195.8 at s ≈ 0.151 against
  // 248.7).
  cases.Ok("reverse_two_minima_wide_wins", "edge",
           {{"mean_hist", {2}},
            {"std_hist", {3}},
            {"mean_anchor", {0}},
            {"std_anchor", {0.01}},
            {"rho", 0.3},
            {"kl", "reverse"}});
  cases.Ok("reverse_two_minima_narrow_wins", "edge",
           {{"mean_hist", {14}},
            {"std_hist", {0.03}},
            {"mean_anchor", {0}},
            {"std_anchor", {0.15}},
            {"rho", 44},
            {"kl", "reverse"}});
  cases.Ok("forward_same_inputs_as_two_minima", "edge",
           {{"mean_hist", {2, 14}},
            {"std_hist", {3, 0.03}},
            {"mean_anchor", {0, 0}},
            {"std_anchor", {0.01, 0.15}},
            {"rho", 0.3},
            {"kl", "forward"}});
  cases.Error("rho_zero",
              {{"mean_hist", {0}},
               {"std_hist", {1}},
               {"mean_anchor", {0}},
               {"std_anchor", {1}},
               {"rho", 0}},
              "rho");
  cases.Error("rho_negative",
              {{"mean_hist", {0}},
               {"std_hist", {1}},
               {"mean_anchor", {0}},
               {"std_anchor", {1}},
               {"rho", -1}},
              "rho");
  cases.Error("missing_rho",
              {{"mean_hist", {0}}, {"std_hist", {1}}, {"mean_anchor", {0}}, {"std_anchor", {1}}},
              "rho");
  cases.Error("unknown_kl",
              {{"mean_hist", {0}},
               {"std_hist", {1}},
               {"mean_anchor", {0}},
               {"std_anchor", {1}},
               {"rho", 1},
               {"kl", "backward"}},
              "kl");
  cases.Error("std_anchor_zero",
              {{"mean_hist", {0}},
               {"std_hist", {1}},
               {"mean_anchor", {0}},
               {"std_anchor", {0}},
               {"rho", 1}},
              "std_anchor");
  cases.Error("mean_anchor_size",
              {{"mean_hist", {0}},
               {"std_hist", {1}},
               {"mean_anchor", {0, 1}},
               {"std_anchor", {1, 1}},
               {"rho", 1}},
              "mean_anchor");
  cases.Error("means_overflow_reverse",
              {{"mean_hist", {1e308}},
               {"std_hist", {1}},
               {"mean_anchor", {-1e308}},
               {"std_anchor", {1}},
               {"rho", 1},
               {"kl", "reverse"}},
              "std");
  return cases.Take();
}

// A cost matrix n × m with entries U[0, 1).
Json RandomCost(Rng& rng, int n, int m) {
  return RandomMatrix(rng, n, m, 0.0, 1.0);
}

std::vector<GoldenCase> SinkhornCases(Rng& rng) {
  CaseList cases("sinkhorn");
  for (int i = 0; i < 4; ++i) {
    const int n = RandomSize(rng, 2, 4), m = RandomSize(rng, 2, 4);
    cases.Ok(fmt::format("random_{}", i), "typical",
             {{"a", RandomSimplex(rng, n)},
              {"b", RandomSimplex(rng, m)},
              {"cost", RandomCost(rng, n, m)},
              {"epsilon", Round3(rng.Uniform(0.05, 1.0))},
              {"domain", i % 2 == 0 ? "log" : "plain"}});
  }
  cases.Ok("one_by_one", "edge", {{"a", {1}}, {"b", {1}}, {"cost", {{0.5}}}});
  cases.Ok("zero_cost", "edge",
           {{"a", {0.25, 0.75}}, {"b", {0.5, 0.5}}, {"cost", {{0, 0}, {0, 0}}}});
  cases.Ok("small_epsilon_log", "edge",
           {{"a", {0.5, 0.5}}, {"b", {0.5, 0.5}}, {"cost", {{0, 1}, {1, 0}}}, {"epsilon", 0.01}});
  cases.Ok("tiny_epsilon_plain_underflows", "edge",
           {{"a", {0.5, 0.5}},
            {"b", {0.5, 0.5}},
            {"cost", {{0, 1}, {1, 0}}},
            {"epsilon", 1e-4},
            {"domain", "plain"}});
  cases.Ok("large_epsilon", "edge",
           {{"a", {0.5, 0.5}}, {"b", {0.25, 0.75}}, {"cost", {{0, 1}, {1, 0}}}, {"epsilon", 1e3}});
  cases.Ok("one_sweep_not_converged", "edge",
           {{"a", {0.2, 0.8}}, {"b", {0.6, 0.4}}, {"cost", {{0, 1}, {1, 0}}}, {"max_iter", 1}});
  cases.Ok("zero_mass_entry", "edge",
           {{"a", {0, 1}}, {"b", {0.5, 0.5}}, {"cost", {{0, 1}, {1, 0}}}});
  cases.Error("a_not_a_probability_vector",
              {{"a", {0.5, 0.6}}, {"b", {0.5, 0.5}}, {"cost", {{0, 1}, {1, 0}}}}, "a");
  cases.Error("b_negative", {{"a", {0.5, 0.5}}, {"b", {1.5, -0.5}}, {"cost", {{0, 1}, {1, 0}}}},
              "b");
  cases.Error("cost_rows", {{"a", {0.5, 0.5}}, {"b", {0.5, 0.5}}, {"cost", {{0, 1}}}}, "cost");
  cases.Error("cost_cols", {{"a", {0.5, 0.5}}, {"b", {0.5, 0.5}}, {"cost", {{0}, {1}}}}, "cost");
  cases.Error("epsilon_zero", {{"a", {1}}, {"b", {1}}, {"cost", {{0}}}, {"epsilon", 0}}, "epsilon");
  cases.Error("max_iter_zero", {{"a", {1}}, {"b", {1}}, {"cost", {{0}}}, {"max_iter", 0}},
              "max_iter");
  cases.Error("unknown_domain", {{"a", {1}}, {"b", {1}}, {"cost", {{0}}}, {"domain", "exp"}},
              "domain");
  cases.Error("missing_cost", {{"a", {1}}, {"b", {1}}}, "cost");
  return cases.Take();
}

std::vector<GoldenCase> CategoricalFuseCases(Rng& rng) {
  CaseList cases("categorical_fuse");
  for (int i = 0; i < 4; ++i) {
    const int n = RandomSize(rng, 2, 5);
    cases.Ok(fmt::format("random_{}", i), "typical",
             {{"p", RandomSimplex(rng, n)},
              {"p_hist", RandomSimplex(rng, n)},
              {"epsilon", Round3(rng.Uniform(0.05, 0.5))}});
  }
  cases.Ok("one_category", "edge", {{"p", {1}}, {"p_hist", {1}}});
  cases.Ok("p_equals_p_hist", "edge", {{"p", {0.2, 0.3, 0.5}}, {"p_hist", {0.2, 0.3, 0.5}}});
  cases.Ok("one_hot", "edge", {{"p", {1, 0, 0}}, {"p_hist", {0, 0, 1}}});
  cases.Ok("small_epsilon_log", "edge",
           {{"p", {0.7, 0.3}}, {"p_hist", {0.1, 0.9}}, {"epsilon", 0.01}});
  cases.Ok("one_sweep_not_converged", "edge",
           {{"p", {0.7, 0.2, 0.1}}, {"p_hist", {0.1, 0.3, 0.6}}, {"max_iter", 1}});
  cases.Ok("plain_domain_underflow_midway", "edge",
           {{"p", {0.7, 0.3}}, {"p_hist", {0.1, 0.9}}, {"epsilon", 1e-4}, {"domain", "plain"}});
  cases.Error("plain_domain_plan_without_mass",
              {{"p", {1, 0}}, {"p_hist", {0, 1}}, {"epsilon", 1e-4}, {"domain", "plain"}}, "fused");
  cases.Error("p_not_a_probability_vector", {{"p", {0.5, 0.6}}, {"p_hist", {0.5, 0.5}}}, "p");
  cases.Error("p_hist_size", {{"p", {0.5, 0.5}}, {"p_hist", {1}}}, "p_hist");
  cases.Error("tol_zero", {{"p", {1}}, {"p_hist", {1}}, {"tol", 0}}, "tol");
  cases.Error("missing_p_hist", {{"p", {1}}}, "p_hist");
  return cases.Take();
}

std::vector<GoldenCase> GaussianSampleFuseCases(Rng& rng) {
  CaseList cases("gaussian_sample_fuse");
  for (int i = 0; i < 4; ++i) {
    const int n = RandomSize(rng, 2, 5), d = RandomSize(rng, 1, 3);
    cases.Ok(fmt::format("random_{}", i), "typical",
             {{"samples_a", RandomNormalMatrix(rng, n, d)},
              {"samples_b", RandomNormalMatrix(rng, n, d)},
              {"epsilon", Round3(rng.Uniform(0.2, 1.0))},
              {"transport", i % 2 == 0 ? "as_written" : "barycentric_projection"},
              {"ddof", i / 2}});
  }
  cases.Ok("two_samples", "edge", {{"samples_a", {{0}, {1}}}, {"samples_b", {{2}, {3}}}});
  cases.Ok("a_equals_b", "edge",
           {{"samples_a", {{0, 1}, {1, 0}, {2, 2}}},
            {"samples_b", {{0, 1}, {1, 0}, {2, 2}}},
            {"transport", "barycentric_projection"}});
  cases.Ok("constant_column_floored", "edge",
           {{"samples_a", {{1, 0}, {1, 1}, {1, 2}}},
            {"samples_b", {{0, 0}, {2, 1}, {4, 2}}},
            {"std_floor", 1e-3}});
  cases.Ok("one_sweep_not_converged", "edge",
           {{"samples_a", {{0}, {1}, {3}}}, {"samples_b", {{1}, {2}, {5}}}, {"max_iter", 1}});
  cases.Error("constant_column_std_zero", {{"samples_a", {{1}, {1}}}, {"samples_b", {{0}, {2}}}},
              "std");
  cases.Error("huge_epsilon_std_zero",
              {{"samples_a", {{0}, {1}}}, {"samples_b", {{0}, {2}}}, {"epsilon", 1e300}}, "std");
  cases.Error("one_sample", {{"samples_a", {{0}}}, {"samples_b", {{1}}}}, "samples_a");
  cases.Error("samples_b_rows", {{"samples_a", {{0}, {1}}}, {"samples_b", {{1}}}}, "samples_b");
  cases.Error("samples_b_cols", {{"samples_a", {{0}, {1}}}, {"samples_b", {{1, 2}, {3, 4}}}},
              "samples_b");
  cases.Error("ddof_2", {{"samples_a", {{0}, {1}}}, {"samples_b", {{1}, {2}}}, {"ddof", 2}},
              "ddof");
  cases.Error("std_floor_negative",
              {{"samples_a", {{0}, {1}}}, {"samples_b", {{1}, {2}}}, {"std_floor", -1}},
              "std_floor");
  cases.Error("unknown_transport",
              {{"samples_a", {{0}, {1}}}, {"samples_b", {{1}, {2}}}, {"transport", "monge"}},
              "transport");
  return cases.Take();
}

using CaseFunction = std::function<std::vector<GoldenCase>(Rng&)>;

// Every golden op and its cases, in Ops() order (checked by GoldenOps()).
const std::vector<std::pair<std::string, CaseFunction>>& CaseTable() {
  static const std::vector<std::pair<std::string, CaseFunction>> table = {
      {"similarity", SimilarityCases},
      {"retrieve", RetrieveCases},
      {"fuse_gradient", FuseGradientCases},
      {"perturb_action", PerturbActionCases},
      {"gaussian_w2", [](Rng& rng) { return GaussianPairCases("gaussian_w2", rng); }},
      {"gaussian_kl", [](Rng& rng) { return GaussianPairCases("gaussian_kl", rng); }},
      {"gaussian_barycenter", GaussianBarycenterCases},
      {"gaussian_prox", GaussianProxCases},
      {"sinkhorn", SinkhornCases},
      {"categorical_fuse", CategoricalFuseCases},
      {"gaussian_sample_fuse", GaussianSampleFuseCases},
  };
  return table;
}

// ---------------------------------------------------------------------------------------------
// Tolerances.

FieldTolerance Exact(std::string field, std::string reason) {
  return {.field = std::move(field),
          .compare = "exact",
          .rtol = 0.0,
          .atol = 0.0,
          .reason = std::move(reason)};
}

FieldTolerance Numeric(std::string field, double rtol, double atol, std::string reason) {
  return {.field = std::move(field),
          .compare = "numeric",
          .rtol = rtol,
          .atol = atol,
          .reason = std::move(reason)};
}

FieldTolerance Informative(std::string field, std::string reason) {
  return {.field = std::move(field),
          .compare = "informative",
          .rtol = 0.0,
          .atol = 0.0,
          .reason = std::move(reason)};
}

// The tolerance of closed forms: a handful of flops per number, so rounding only. atol covers
// results that cancel to near 0 (|x| ≲ 1e-13 from O(1) inputs).
constexpr double kClosedRtol = 1e-12;
constexpr double kClosedAtol = 1e-13;
constexpr const char* kClosedReason = "closed form, a few flops per entry: rounding only";

// Sinkhorn stops once ‖P1 − a‖₁ + ‖Pᵀ1 − b‖₁ ≤ tol (1e-9 in every case here): an implementation
// with another sweep order or stop point lands within a few tol of the reference's plan.
constexpr double kSinkhornAtol = 1e-8;
constexpr const char* kSinkhornReason =
    "iterative (Sinkhorn, stops at marginal error <= tol = 1e-9): another sweep order or stop "
    "point differs by O(tol); atol = 10 tol";

std::vector<FieldTolerance> CommonTolerances() {
  return {Exact("id", "echoed verbatim"),
          Exact("ok", "the outcome of the request"),
          {.field = "error",
           .compare = "error_field",
           .rtol = 0.0,
           .atol = 0.0,
           .reason = "the field named before the first ':' is the contract; the rest is prose"}};
}

std::vector<FieldTolerance> SinkhornReport() {
  return {Exact("iterations",
                "the sweep count of sinkhorn.h (u then v per sweep from u = v = 1, stop test "
                "after each sweep); another sweep order may differ"),
          Numeric("marginal_error", 1e-6, kSinkhornAtol,
                  "the stop test's value: <= tol when converged; set by the last sweep otherwise"),
          Exact("converged", "whether marginal_error <= tol within max_iter sweeps"),
          Informative("message", "free text for people (why Sinkhorn stopped); not compared")};
}

}  // namespace

std::vector<std::string> GoldenOps() {
  std::vector<std::string> names;
  for (const Op& op : Ops())
    if (op.name != "ops") names.emplace_back(op.name);
  std::vector<std::string> table;
  for (const auto& [name, function] : CaseTable()) table.push_back(name);
  MNEMO_CHECK(names == table);  // every op of the contract has cases, in the contract's order
  return names;
}

std::vector<FieldTolerance> GoldenTolerances(std::string_view op) {
  std::vector<FieldTolerance> t = CommonTolerances();
  auto closed = [&](std::initializer_list<const char*> fields) {
    for (const char* f : fields) t.push_back(Numeric(f, kClosedRtol, kClosedAtol, kClosedReason));
  };
  if (op == "similarity") {
    closed({"scores"});
  } else if (op == "retrieve") {
    t.push_back(Exact("indices", "ranks by decreasing score, ties to the lower index"));
    closed({"scores", "weights", "aggregate"});
  } else if (op == "fuse_gradient") {
    closed({"beta", "fused"});
  } else if (op == "perturb_action") {
    closed({"lambda", "action"});
  } else if (op == "gaussian_w2") {
    closed({"w2_squared"});
  } else if (op == "gaussian_kl") {
    closed({"kl"});
  } else if (op == "gaussian_barycenter") {
    closed({"mean", "std"});
  } else if (op == "gaussian_prox") {
    const std::string root =
        "forward: closed form; reverse: s* is a root of g' found numerically (to 4 ulps here), "
        "another root finder stops elsewhere in its last bracket";
    t.push_back(Numeric("mean", 1e-9, kClosedAtol, root));
    t.push_back(Numeric("std", 1e-9, kClosedAtol, root));
    t.push_back(Numeric("objective", kClosedRtol, kClosedAtol,
                        "the minimum value: first-order insensitive to the error in s*"));
    t.push_back(Numeric("w2_squared", 1e-9, kClosedAtol, "a term at s*: as mean and std"));
    t.push_back(Numeric("kl_term", 1e-9, kClosedAtol, "a term at s*: as mean and std"));
  } else if (op == "sinkhorn") {
    t.push_back(Numeric("plan", 0.0, kSinkhornAtol, kSinkhornReason));
    t.push_back(
        Numeric("transport_cost", 1e-7, kSinkhornAtol, "<C, P*>: the plan's error times |C| <= 1"));
    t.push_back(
        Numeric("objective", 1e-7, 1e-7,
                "<C, P*> + eps sum P (log P - 1): the plan's error times |C| + eps|log P|"));
    for (FieldTolerance& f : SinkhornReport()) t.push_back(std::move(f));
  } else if (op == "categorical_fuse") {
    t.push_back(Numeric("fused", 1e-7, kSinkhornAtol, "normalised P*ᵀp: the plan's error"));
    t.push_back(Numeric("plan", 0.0, kSinkhornAtol, kSinkhornReason));
    for (FieldTolerance& f : SinkhornReport()) t.push_back(std::move(f));
  } else if (op == "gaussian_sample_fuse") {
    const char* from_plan = "moments of P*ᵀA: the plan's error times |A| (samples of size <= 5)";
    t.push_back(Numeric("mean", 1e-7, 1e-7, from_plan));
    t.push_back(Numeric("std", 1e-7, 1e-7, from_plan));
    t.push_back(Numeric("transported", 1e-7, 1e-7, from_plan));
    t.push_back(Numeric("plan", 0.0, kSinkhornAtol, kSinkhornReason));
    for (FieldTolerance& f : SinkhornReport()) t.push_back(std::move(f));
    t.push_back(Exact("floored", "a count of coordinates"));
  } else {
    ThrowInvalid("op", fmt::format("has no golden tolerances (got {})", QuoteString(op)));
  }
  return t;
}

std::vector<FieldTolerance> TolerancesFromManifest(const Json& op_entry) {
  std::vector<FieldTolerance> t;
  for (const auto& [field, spec] : op_entry.at("tolerances").items()) {
    FieldTolerance f{
        .field = field, .compare = spec.at("compare").get<std::string>(), .reason = ""};
    if (f.compare == "numeric") {
      f.rtol = spec.at("rtol").get<double>();
      f.atol = spec.at("atol").get<double>();
    }
    f.reason = spec.value("reason", "");
    t.push_back(std::move(f));
  }
  return t;
}

std::vector<GoldenCase> GoldenCases(const std::vector<std::string>& ops) {
  const std::vector<std::string> all = GoldenOps();
  for (const std::string& name : ops)
    if (std::find(all.begin(), all.end(), name) == all.end())
      ThrowInvalid(
          "--ops",
          name == "ops"
              ? std::string("'ops' has no golden cases (its answer, the versions, is in "
                            "manifest.json)")
              : fmt::format("unknown op {}; valid: {}", QuoteString(name), fmt::join(all, ", ")));
  std::vector<GoldenCase> cases;
  const auto& table = CaseTable();
  for (std::size_t i = 0; i < table.size(); ++i) {
    const std::string& name = table[i].first;
    if (!ops.empty() && std::find(ops.begin(), ops.end(), name) == ops.end()) continue;
    Rng rng(kGoldenSeed + i);
    std::vector<GoldenCase> op_cases = table[i].second(rng);
    // Every response field has a tolerance.
    const std::vector<FieldTolerance> tolerances = GoldenTolerances(name);
    for (const GoldenCase& c : op_cases) {
      const Json response = Json::parse(c.response_text);
      for (const auto& [field, value] : response.items())
        if (std::none_of(tolerances.begin(), tolerances.end(),
                         [&](const FieldTolerance& f) { return f.field == field; }))
          throw std::logic_error(fmt::format("golden: {}/{}: response field '{}' has no tolerance",
                                             name, c.name, field));
    }
    for (GoldenCase& c : op_cases) cases.push_back(std::move(c));
  }
  return cases;
}

std::string GoldenLine(const GoldenCase& c) {
  return fmt::format(R"({{"case":{},"kind":{},"request":{},"response":{}}})", QuoteString(c.name),
                     QuoteString(c.kind), c.request_text, c.response_text);
}

Json GoldenManifest(const std::vector<GoldenCase>& cases) {
  Json manifest = Json::object();
  manifest["format"] = "mnemo oracle golden";
  manifest["format_version"] = 1;
  manifest["protocol_version"] = std::string(kProtocolVersion);
  manifest["mnemo_version"] = std::string(MnemoVersion());
  manifest["generator"] = "mnemo oracle golden --out DIR";
  manifest["seed"] = kGoldenSeed;
  manifest["line"] =
      "one case per line: {\"case\": name, \"kind\": typical|edge|error, \"request\": {...}, "
      "\"response\": {...}}";
  manifest["compare"] = {
      {"exact", "JSON equality"},
      {"numeric",
       "entrywise |got - want| <= atol + rtol * |want|, arrays of the same shape; -0.0 = 0"},
      {"error_field", "the text before the first ':' of the error message is equal"},
      {"informative", "not compared"},
      {"fields",
       "every field of the stored response must be in the answer; other answer fields "
       "are ignored (a later minor version may add some)"}};
  Json ops = Json::object();
  for (const std::string& name : GoldenOps()) {
    std::map<std::string, int> counts = {{"typical", 0}, {"edge", 0}, {"error", 0}};
    bool present = false;
    for (const GoldenCase& c : cases)
      if (c.op == name) {
        ++counts[c.kind];
        present = true;
      }
    if (!present) continue;
    Json entry = Json::object();
    entry["file"] = name + ".jsonl";
    entry["cases"] = {
        {"typical", counts["typical"]}, {"edge", counts["edge"]}, {"error", counts["error"]}};
    Json tolerances = Json::object();
    for (const FieldTolerance& f : GoldenTolerances(name)) {
      Json spec = Json::object();
      spec["compare"] = f.compare;
      if (f.compare == "numeric") {
        spec["rtol"] = f.rtol;
        spec["atol"] = f.atol;
      }
      spec["reason"] = f.reason;
      tolerances[f.field] = std::move(spec);
    }
    entry["tolerances"] = std::move(tolerances);
    ops[name] = std::move(entry);
  }
  manifest["ops"] = std::move(ops);
  return manifest;
}

namespace {

void CompareNumeric(const Json& want,
                    const Json& got,
                    const FieldTolerance& f,
                    const std::string& path,
                    std::vector<std::string>& out) {
  if (want.is_array()) {
    if (!got.is_array() || got.size() != want.size()) {
      out.push_back(
          fmt::format("{}: got {}, want an array of size {}", path, Describe(got), want.size()));
      return;
    }
    for (std::size_t i = 0; i < want.size(); ++i)
      CompareNumeric(want[i], got[i], f, fmt::format("{}[{}]", path, i), out);
    return;
  }
  if (!want.is_number() || !got.is_number()) {
    if (want != got)
      out.push_back(fmt::format("{}: got {}, want {}", path, Describe(got), Describe(want)));
    return;
  }
  const double w = want.get<double>(), g = got.get<double>();
  const double diff = std::abs(g - w);
  if (!(diff <= f.atol + f.rtol * std::abs(w)))
    out.push_back(fmt::format("{}: got {}, want {} (|diff| {} > atol {} + rtol {} * |want|)", path,
                              FormatDouble(g), FormatDouble(w), FormatDouble(diff), f.atol,
                              f.rtol));
}

}  // namespace

std::vector<std::string> CompareResponses(const Json& want,
                                          const Json& got,
                                          const std::vector<FieldTolerance>& tolerances) {
  std::vector<std::string> out;
  if (!want.is_object() || !got.is_object()) {
    out.push_back("response: not a JSON object");
    return out;
  }
  for (const auto& [field, value] : want.items()) {
    const auto it = std::find_if(tolerances.begin(), tolerances.end(),
                                 [&](const FieldTolerance& f) { return f.field == field; });
    if (it == tolerances.end()) {
      out.push_back(fmt::format("{}: has no tolerance", field));
      continue;
    }
    if (!got.contains(field)) {
      out.push_back(fmt::format("{}: missing from the answer", field));
      continue;
    }
    const Json& other = got.at(field);
    if (it->compare == "informative") continue;
    if (it->compare == "exact") {
      if (value != other)
        out.push_back(
            fmt::format("{}: got {}, want {}", field, Serialize(other), Serialize(value)));
    } else if (it->compare == "error_field") {
      const auto head = [](const Json& e) {
        const std::string s = e.is_string() ? e.get<std::string>() : std::string();
        return s.substr(0, s.find(':'));
      };
      if (!other.is_string() || head(value) != head(other))
        out.push_back(
            fmt::format("{}: got {}, want the field '{}'", field, Serialize(other), head(value)));
    } else if (it->compare == "numeric") {
      CompareNumeric(value, other, *it, field, out);
    } else {
      out.push_back(fmt::format("{}: unknown comparison '{}'", field, it->compare));
    }
  }
  return out;
}

namespace {

// Writes `text` to `path` (a new file) and fsyncs it; throws std::runtime_error naming the path.
void WriteFileSynced(const fs::path& path, const std::string& text) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0)
    throw std::runtime_error(
        fmt::format("--out: cannot create '{}': {}", path.string(), std::strerror(errno)));
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int error = errno;
      ::close(fd);
      throw std::runtime_error(
          fmt::format("--out: cannot write '{}': {}", path.string(), std::strerror(error)));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0)
    throw std::runtime_error(
        fmt::format("--out: cannot write '{}': {}", path.string(), std::strerror(errno)));
}

void SyncDirectory(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;  // best effort: the files themselves are synced
  ::fsync(fd);
  ::close(fd);
}

// True if every entry of `dir` is a regular file of a golden set (manifest.json, *.jsonl).
bool HoldsOnlyAGoldenSet(const fs::path& dir, std::string& stranger) {
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    const bool ours = entry.is_regular_file() && !entry.is_symlink() &&
                      (name == "manifest.json" || entry.path().extension() == ".jsonl");
    if (!ours) {
      stranger = name;
      return false;
    }
  }
  return true;
}

}  // namespace

void WriteGoldenSet(const std::string& dir, const std::vector<std::string>& ops, bool force) {
  if (dir.empty()) ThrowInvalid("--out", "empty path");
  fs::path target = fs::path(dir);
  if (target.filename().empty()) target = target.parent_path();  // "out/" → "out"
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(parent, ec))
    ThrowInvalid("--out", fmt::format("'{}': the parent directory '{}' does not exist", dir,
                                      parent.string()));
  bool exists = false;
  if (fs::is_symlink(target, ec))
    ThrowInvalid("--out", fmt::format("'{}' is a symbolic link; give the directory itself", dir));
  if (fs::exists(target, ec)) {
    if (!fs::is_directory(target, ec))
      ThrowInvalid("--out", fmt::format("'{}' exists and is not a directory", dir));
    exists = true;
    if (!fs::is_empty(target, ec)) {
      if (!force)
        ThrowInvalid("--out", fmt::format("'{}' is not empty; give --force to replace a previous "
                                          "golden set there",
                                          dir));
      std::string stranger;
      if (!HoldsOnlyAGoldenSet(target, stranger))
        ThrowInvalid("--out", fmt::format("'{}' holds '{}', which is not part of a golden set "
                                          "(manifest.json, *.jsonl); not replacing it, even with "
                                          "--force",
                                          dir, stranger));
    }
  }
  // Generated before anything is written: a failing case leaves the disk untouched.
  const std::vector<GoldenCase> cases = GoldenCases(ops);

  const std::string stem = "." + target.filename().string();
  const fs::path temp = parent / fmt::format("{}.golden-tmp-{}", stem, ::getpid());
  const fs::path old = parent / fmt::format("{}.golden-old-{}", stem, ::getpid());
  fs::remove_all(temp, ec);
  if (!fs::create_directory(temp, ec))
    throw std::runtime_error(
        fmt::format("--out: cannot create '{}': {}", temp.string(), ec ? ec.message() : "exists"));
  try {
    std::map<std::string, std::string> files;
    for (const GoldenCase& c : cases) files[c.op + ".jsonl"] += GoldenLine(c) + "\n";
    for (const auto& [name, text] : files) WriteFileSynced(temp / name, text);
    WriteFileSynced(temp / "manifest.json", GoldenManifest(cases).dump(2) + "\n");
    SyncDirectory(temp);
    if (exists) {
      fs::rename(target, old);
      try {
        fs::rename(temp, target);
      } catch (...) {
        fs::rename(old, target, ec);  // put the old set back
        throw;
      }
      fs::remove_all(old, ec);
    } else {
      fs::rename(temp, target);
    }
    SyncDirectory(parent);
  } catch (const fs::filesystem_error& e) {
    fs::remove_all(temp, ec);
    throw std::runtime_error(fmt::format("--out '{}': {}", dir, e.what()));
  } catch (...) {
    fs::remove_all(temp, ec);
    throw;
  }
}

void AddGoldenCommand(CLI::App& oracle) {
  struct GoldenArgs {
    std::string out;
    std::string ops;
    bool force = false;
  };
  auto args = std::make_shared<GoldenArgs>();
  CLI::App* golden = oracle.add_subcommand(
      "golden",
      "Write the golden vectors of the contract: DIR/<op>.jsonl (request and the oracle's answer "
      "per case) and DIR/manifest.json (versions, counts, tolerances); docs/oracle-golden.md");
  golden->add_option("--out", args->out, "Directory to create (it must not exist, or be empty)")
      ->required()
      ->check(cli::NonEmptyPath());
  golden->add_option("--ops", args->ops, "Comma-separated op names (default: every op but 'ops')");
  golden->add_flag("--force", args->force,
                   "Replace a non-empty DIR that holds only a previous golden set");
  golden->callback([args] {
    std::vector<std::string> ops;
    if (!args->ops.empty()) {
      std::size_t start = 0;
      while (start <= args->ops.size()) {
        const std::size_t comma = std::min(args->ops.find(',', start), args->ops.size());
        const std::string name = args->ops.substr(start, comma - start);
        if (name.empty())
          cli::Fail(fmt::format("mnemo oracle golden: --ops: empty op name in '{}'", args->ops),
                    cli::kExitUsage);
        ops.push_back(name);
        start = comma + 1;
      }
    }
    try {
      WriteGoldenSet(args->out, ops, args->force);
    } catch (const InvalidArgument& e) {
      cli::Fail(fmt::format("mnemo oracle golden: {}", e.what()), cli::kExitUsage);
    } catch (const std::exception& e) {
      cli::Fail(fmt::format("mnemo oracle golden: {}", e.what()), cli::kExitFailure);
    }
  });
}

}  // namespace mnemo::oracle
