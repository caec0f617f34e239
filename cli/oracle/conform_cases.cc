#include "cli/oracle/conform_cases.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/float32.h"

namespace mnemo::oracle {
namespace {

// ---------------------------------------------------------------------------------------------
// Float32-exact numbers.

// A multiple of 1/16 in [−scale, scale] (exact in float for |scale| < 2^19).
double CaseDyadic(Rng& rng, double scale) {
  const auto range = static_cast<std::uint64_t>(16.0 * scale);
  return (static_cast<double>(rng.Below(2 * range + 1)) - static_cast<double>(range)) / 16.0;
}

// Half dyadic (short to read, creates ties and duplicates), half float-rounded normal.
double CaseCoordinate(Rng& rng, double scale) {
  if (rng.Below(2) == 0) return CaseDyadic(rng, scale);
  return RoundToFloat32(scale * rng.Normal());
}

// A positive number around `scale` (std entries, temperatures, T_max).
double CasePositive(Rng& rng, double scale) {
  if (rng.Below(2) == 0) return static_cast<double>(1 + rng.Below(32)) / 16.0 * scale;
  return RoundToFloat32(scale * std::exp(0.7 * rng.Normal()));
}

Json CaseVector(Rng& rng, long n, double scale) {
  Json v = Json::array();
  for (long i = 0; i < n; ++i) v.push_back(CaseCoordinate(rng, scale));
  return v;
}

Json CasePositiveVector(Rng& rng, long n, double scale) {
  Json v = Json::array();
  for (long i = 0; i < n; ++i) v.push_back(CasePositive(rng, scale));
  return v;
}

Json CaseZeros(long n) {
  Json v = Json::array();
  for (long i = 0; i < n; ++i) v.push_back(0.0);
  return v;
}

Json CaseMatrix(Rng& rng, long rows, long cols, double scale, bool positive = false) {
  Json m = Json::array();
  for (long r = 0; r < rows; ++r)
    m.push_back(positive ? CasePositiveVector(rng, cols, scale) : CaseVector(rng, cols, scale));
  return m;
}

// A probability vector of n entries, multiples of 1/64 summing to exactly 1; `positive` keeps
// every entry > 0.
Json CaseProbabilities(Rng& rng, long n, bool positive) {
  std::vector<int> units(static_cast<std::size_t>(n), positive ? 1 : 0);
  for (int left = 64 - (positive ? static_cast<int>(n) : 0); left > 0; --left)
    ++units[static_cast<std::size_t>(rng.Below(static_cast<std::uint64_t>(n)))];
  Json v = Json::array();
  for (int u : units) v.push_back(u / 64.0);
  return v;
}

long CaseSize(Rng& rng, long lo, long hi) {
  return lo + static_cast<long>(rng.Below(static_cast<std::uint64_t>(hi - lo + 1)));
}

template <typename T, std::size_t N>
const T& CasePick(Rng& rng, const T (&options)[N]) {
  return options[rng.Below(N)];
}

// ---------------------------------------------------------------------------------------------
// Random requests per op.

void AddSimilarityFields(Rng& rng, Json& r, long ds, long m) {
  static const char* const kKernels[] = {"mixed", "cosine", "euclidean", "inverse_distance",
                                         "attention"};
  const std::string kernel = CasePick(rng, kKernels);
  if (kernel != "mixed" || rng.Below(2) == 0) r["kernel"] = kernel;
  r["query"] = rng.Below(8) == 0 ? CaseZeros(ds) : CaseVector(rng, ds, 2.0);
  Json keys = CaseMatrix(rng, m, ds, 2.0);
  if (m >= 2 && rng.Below(3) == 0) keys[rng.Below(m)] = keys[rng.Below(m)];  // duplicate keys
  if (m >= 1 && rng.Below(8) == 0) keys[rng.Below(m)] = CaseZeros(ds);
  if (m >= 1 && rng.Below(8) == 0) keys[rng.Below(m)] = r["query"];  // distance 0
  r["keys"] = std::move(keys);
  if (rng.Below(2) == 0) r["alpha"] = static_cast<double>(rng.Below(17)) / 16.0;
  if (rng.Below(4) == 0) {
    static const double kEps[] = {1e-12, 1e-6, 1e-3, 0.5};
    r["eps"] = RoundToFloat32(CasePick(rng, kEps));
  }
  if (kernel == "attention") {
    const long d = CaseSize(rng, 1, 3);
    r["w_query"] = CaseMatrix(rng, d, ds, 1.0);
    r["w_key"] = CaseMatrix(rng, d, ds, 1.0);
  }
}

Json RandomSimilarity(Rng& rng) {
  Json r = Json::object();
  AddSimilarityFields(rng, r, CaseSize(rng, 1, 4), CaseSize(rng, 0, 6));
  return r;
}

Json RandomRetrieve(Rng& rng) {
  Json r = Json::object();
  const long m = CaseSize(rng, 0, 7);
  AddSimilarityFields(rng, r, CaseSize(rng, 1, 4), m);
  r["values"] = CaseMatrix(rng, m, CaseSize(rng, 1, 3), 2.0);
  static const char* const kWeightings[] = {"softmax", "median_softmax", "exp_distance",
                                            "inverse_distance"};
  if (rng.Below(4) != 0) r["weighting"] = CasePick(rng, kWeightings);
  if (rng.Below(2) == 0) r["temperature"] = CasePositive(rng, 1.0);
  switch (rng.Below(3)) {
    case 0:
      break;  // all items
    case 1:
      r["k"] = CaseSize(rng, 1, m + 2);  // k may exceed the memory
      break;
    default: {
      const long k_max = CaseSize(rng, 1, 4);
      r["k_max"] = k_max;
      r["k_min"] = CaseSize(rng, 0, k_max);
    }
  }
  return r;
}

Json RandomFuseGradient(Rng& rng) {
  Json r = Json::object();
  const long d = CaseSize(rng, 1, 5);
  if (rng.Below(2) == 0) r["form"] = rng.Below(2) == 0 ? "recursive" : "convex";
  r["grad"] = rng.Below(10) == 0 ? CaseZeros(d) : CaseVector(rng, d, 2.0);
  r["grad_hist"] = rng.Below(6) == 0 ? CaseZeros(d) : CaseVector(rng, d, 2.0);
  if (rng.Below(2) == 0) r["grad_all_prev"] = CaseVector(rng, d, 2.0);
  if (rng.Below(2) == 0) r["alpha"] = CaseDyadic(rng, 4.0);
  if (rng.Below(3) == 0) {
    static const double kEps[] = {1e-12, 1e-3, 0.25};
    r["eps"] = RoundToFloat32(CasePick(rng, kEps));
  }
  if (rng.Below(4) == 0) r["beta"] = static_cast<double>(rng.Below(17)) / 16.0;
  return r;
}

Json RandomPerturbAction(Rng& rng) {
  Json r = Json::object();
  const long d = CaseSize(rng, 1, 5);
  r["action"] = CaseVector(rng, d, 1.0);
  r["direction"] = rng.Below(8) == 0 ? CaseZeros(d) : CaseVector(rng, d, 2.0);
  const double t_max = rng.Below(3) == 0 ? 1.0 : static_cast<double>(1 + rng.Below(64));
  if (t_max != 1.0) r["t_max"] = t_max;
  r["t"] = t_max * static_cast<double>(rng.Below(9)) / 8.0;
  const double lambda_min = static_cast<double>(rng.Below(5)) / 16.0;
  if (rng.Below(2) == 0) {
    r["lambda_min"] = lambda_min;
    r["lambda_max"] = lambda_min + static_cast<double>(rng.Below(9)) / 16.0;
  }
  if (rng.Below(4) == 0) r["eps"] = RoundToFloat32(rng.Below(2) == 0 ? 1e-12 : 1e-3);
  return r;
}

Json RandomGaussianPair(Rng& rng) {
  Json r = Json::object();
  const long d = CaseSize(rng, 1, 4);
  r["mean_a"] = CaseVector(rng, d, 2.0);
  r["std_a"] = CasePositiveVector(rng, d, 1.0);
  if (rng.Below(8) == 0) {
    r["mean_b"] = r["mean_a"];
    r["std_b"] = r["std_a"];
  } else {
    r["mean_b"] = CaseVector(rng, d, 2.0);
    r["std_b"] = CasePositiveVector(rng, d, 1.0);
  }
  return r;
}

Json RandomBarycenter(Rng& rng) {
  Json r = Json::object();
  const long k = CaseSize(rng, 1, 4), d = CaseSize(rng, 1, 3);
  r["means"] = CaseMatrix(rng, k, d, 2.0);
  r["stds"] = CaseMatrix(rng, k, d, 1.0, /*positive=*/true);
  r["weights"] = CaseProbabilities(rng, k, /*positive=*/false);
  return r;
}

Json RandomProx(Rng& rng) {
  Json r = Json::object();
  const long d = CaseSize(rng, 1, 3);
  r["mean_hist"] = CaseVector(rng, d, 2.0);
  r["std_hist"] = CasePositiveVector(rng, d, 1.0);
  r["mean_anchor"] = CaseVector(rng, d, 2.0);
  r["std_anchor"] = CasePositiveVector(rng, d, 1.0);
  r["rho"] = rng.Below(10) == 0 ? RoundToFloat32(rng.Below(2) == 0 ? 1e-8 : 1e8)
                                : std::ldexp(1.0, static_cast<int>(rng.Below(13)) - 6);
  if (rng.Below(3) != 0) r["kl"] = rng.Below(2) == 0 ? "forward" : "reverse";
  return r;
}

void AddSinkhornFields(Rng& rng, Json& r) {
  if (rng.Below(2) == 0) {
    static const double kEpsilons[] = {0.05, 0.25, 0.5, 1.0};
    r["epsilon"] = RoundToFloat32(CasePick(rng, kEpsilons));
  }
  if (rng.Below(3) == 0) r["domain"] = rng.Below(2) == 0 ? "log" : "plain";
}

Json RandomSinkhorn(Rng& rng) {
  Json r = Json::object();
  const long n = CaseSize(rng, 1, 4), m = CaseSize(rng, 1, 4);
  r["a"] = CaseProbabilities(rng, n, true);
  r["b"] = CaseProbabilities(rng, m, true);
  Json cost = Json::array();
  for (long i = 0; i < n; ++i) {
    Json row = Json::array();
    for (long j = 0; j < m; ++j) row.push_back(static_cast<double>(rng.Below(33)) / 16.0);
    cost.push_back(std::move(row));
  }
  r["cost"] = std::move(cost);
  AddSinkhornFields(rng, r);
  return r;
}

Json RandomCategoricalFuse(Rng& rng) {
  Json r = Json::object();
  const long n = CaseSize(rng, 1, 4);
  r["p"] = CaseProbabilities(rng, n, rng.Below(2) == 0);
  r["p_hist"] = CaseProbabilities(rng, n, rng.Below(2) == 0);
  AddSinkhornFields(rng, r);
  return r;
}

Json RandomSampleFuse(Rng& rng) {
  Json r = Json::object();
  const long n = CaseSize(rng, 2, 4), d = CaseSize(rng, 1, 2);
  r["samples_a"] = CaseMatrix(rng, n, d, 1.0);
  r["samples_b"] = CaseMatrix(rng, n, d, 1.0);
  if (rng.Below(2) == 0)
    r["transport"] = rng.Below(2) == 0 ? "as_written" : "barycentric_projection";
  if (rng.Below(2) == 0) r["ddof"] = static_cast<int>(rng.Below(2));
  if (rng.Below(4) == 0) r["std_floor"] = 0.0625;
  AddSinkhornFields(rng, r);
  return r;
}

// A likely-invalid variant: one field removed, retyped, resized or negated.
void Mutate(Rng& rng, Json& r) {
  std::vector<std::string> fields;
  for (auto& [key, value] : r.items())
    if (key != "op") fields.push_back(key);
  if (fields.empty()) return;
  const std::string field = fields[rng.Below(fields.size())];
  Json& value = r[field];
  switch (rng.Below(4)) {
    case 0:
      r.erase(field);
      return;
    case 1:
      value = "x";
      return;
    case 2:
      if (value.is_array()) {
        if (!value.empty() && value[0].is_array()) {
          value[0].push_back(1.0);  // a ragged row
        } else {
          value.push_back(0.5);  // one entry too many
        }
        return;
      }
      value = -1.0;
      return;
    default:
      if (value.is_number()) {
        value = -value.get<double>() - 1.0;
      } else if (value.is_array() && !value.empty()) {
        Json* leaf = &value[0];
        if (leaf->is_array() && !leaf->empty()) leaf = &(*leaf)[0];
        if (leaf->is_number()) *leaf = -leaf->get<double>() - 1.0;
      } else {
        value = 0.0;
      }
  }
}

std::vector<Json> ParseCases(std::string_view op, std::initializer_list<const char*> texts) {
  std::vector<Json> cases;
  for (const char* text : texts) {
    Json request = Json::object();
    request["op"] = std::string(op);
    const Json fields = Json::parse(text);
    for (const auto& [key, value] : fields.items()) request[key] = value;
    cases.push_back(std::move(request));
  }
  return cases;
}

}  // namespace

std::vector<std::string> ConformOps() {
  return {"similarity",  "retrieve",         "fuse_gradient",       "perturb_action",
          "gaussian_w2", "gaussian_kl",      "gaussian_barycenter", "gaussian_prox",
          "sinkhorn",    "categorical_fuse", "gaussian_sample_fuse"};
}

std::vector<Json> EdgeCases(std::string_view op) {
  if (op == "similarity")
    return ParseCases(
        op,
        {R"({"query":[0,0],"keys":[[0,0],[1,0]],"kernel":"cosine"})",
         R"({"query":[0,0],"keys":[[0,0],[1,0]]})", R"({"query":[1,2],"keys":[[1,2],[1,2],[0,1]]})",
         R"({"query":[1],"keys":[]})",
         R"({"query":[0.5,0.5],"keys":[[0.5,0.5],[1,0]],"kernel":"inverse_distance","eps":1e-12})",
         R"({"query":[1,-1],"keys":[[2,0.5]],"kernel":"euclidean"})",
         R"({"query":[1,0],"keys":[[1,0],[0,1]],"kernel":"attention","w_query":[[1,0]],"w_key":[[0.5,0.5]]})",
         R"({"query":[1,2],"keys":[[1]]})", R"({"query":[1],"keys":[[1]],"alpha":2})",
         R"({"query":[1],"keys":[[1]],"kernel":"nope"})", R"({"query":[1]})"});
  if (op == "retrieve")
    return ParseCases(
        op,
        {R"({"query":[1,0],"keys":[],"values":[]})",
         R"({"query":[1,0],"keys":[[0,1]],"values":[[2]]})",
         R"({"query":[1,0],"keys":[[0,1],[1,1]],"values":[[1],[2]],"k":5})",
         R"({"query":[1,0],"keys":[[0,1],[0,-1],[0,1]],"values":[[1],[2],[3]],"k":2})",
         R"({"query":[1,1],"keys":[[1,1],[1,1],[1,1]],"values":[[1,0],[2,0],[3,1]],"k":1})",
         R"({"query":[0.5],"keys":[[0],[0.25],[1],[2],[-1]],"values":[[1],[2],[3],[4],[5]],"k_min":1,"k_max":2})",
         R"({"query":[1,2],"keys":[[1,2],[0,1],[2,2]],"values":[[1],[2],[3]],"weighting":"median_softmax"})",
         R"({"query":[1,2],"keys":[[1,2],[0,1],[2,2]],"values":[[1],[2],[3]],"weighting":"exp_distance","temperature":0.5})",
         R"({"query":[1,2],"keys":[[1,2],[0,1],[2,2]],"values":[[1],[2],[3]],"weighting":"inverse_distance","kernel":"inverse_distance","eps":1e-12})",
         R"({"query":[1],"keys":[[1]],"values":[[1]],"k":1,"k_max":2})",
         R"({"query":[1],"keys":[[1]],"values":[[1]],"k_min":1})",
         R"({"query":[1],"keys":[[1],[2]],"values":[[1]]})",
         R"({"query":[1],"keys":[[1]],"values":[[1]],"temperature":0})"});
  if (op == "fuse_gradient")
    return ParseCases(
        op, {R"({"grad":[1,2],"grad_hist":[0,0]})",
             R"({"grad":[0,0],"grad_hist":[1,2],"form":"convex"})",
             R"({"grad":[1,0],"grad_hist":[-1,0],"form":"convex"})",
             R"({"grad":[1,0.5],"grad_hist":[1,0.5],"grad_all_prev":[2,2]})",
             R"({"grad":[1,-2],"grad_hist":[0.5,1],"eps":1e-12,"alpha":4})",
             R"({"grad":[1,2],"grad_hist":[3,4],"beta":0,"form":"convex"})",
             R"({"grad":[1,2],"grad_hist":[3,4],"beta":1,"grad_all_prev":[5,6]})",
             R"({"grad":[1],"grad_hist":[1],"eps":0.5})", R"({"grad":[1,2],"grad_hist":[1]})",
             R"({"grad":[1],"grad_hist":[1],"beta":1.5})"});
  if (op == "perturb_action")
    return ParseCases(
        op, {R"({"action":[0.5,-0.5],"direction":[0,0],"t":0.5})",
             R"({"action":[0.5],"direction":[2],"t":0})",
             R"({"action":[0.5,1],"direction":[3,4],"t":8,"t_max":8})",
             R"({"action":[1],"direction":[1],"t":1,"lambda_min":0.25,"lambda_max":0.25})",
             R"({"action":[1],"direction":[1e-6],"t":1,"eps":1e-12})",
             R"({"action":[1],"direction":[1],"t":2})",
             R"({"action":[1],"direction":[1],"t":0.5,"lambda_min":0.5,"lambda_max":0.25})",
             R"({"action":[1],"direction":[1],"t":0.5,"eps":0})"});
  if (op == "gaussian_w2" || op == "gaussian_kl")
    return ParseCases(op, {R"({"mean_a":[1,2],"std_a":[0.5,1],"mean_b":[1,2],"std_b":[0.5,1]})",
                           R"({"mean_a":[0],"std_a":[1],"mean_b":[0.25],"std_b":[0.75]})",
                           R"({"mean_a":[0],"std_a":[0.001],"mean_b":[1],"std_b":[100]})",
                           R"({"mean_a":[0],"std_a":[100],"mean_b":[1],"std_b":[0.001]})",
                           R"({"mean_a":[0],"std_a":[0],"mean_b":[0],"std_b":[1]})",
                           R"({"mean_a":[0,1],"std_a":[1,1],"mean_b":[0],"std_b":[1]})",
                           R"({"mean_a":[],"std_a":[],"mean_b":[],"std_b":[]})"});
  if (op == "gaussian_barycenter")
    return ParseCases(op, {R"({"means":[[1,2]],"stds":[[0.5,1]],"weights":[1]})",
                           R"({"means":[[1],[3]],"stds":[[1],[2]],"weights":[0,1]})",
                           R"({"means":[[1],[3]],"stds":[[1],[2]],"weights":[0.5,0.5]})",
                           R"({"means":[[1],[3]],"stds":[[1],[2]],"weights":[0.5,0.25]})",
                           R"({"means":[[1],[3]],"stds":[[1],[-2]],"weights":[0.5,0.5]})"});
  if (op == "gaussian_prox")
    return ParseCases(
        op,
        {R"({"mean_hist":[1],"std_hist":[0.5],"mean_anchor":[-1],"std_anchor":[2],"rho":1e-8})",
         R"({"mean_hist":[1],"std_hist":[0.5],"mean_anchor":[-1],"std_anchor":[2],"rho":1e-8,"kl":"reverse"})",
         R"({"mean_hist":[1],"std_hist":[0.5],"mean_anchor":[-1],"std_anchor":[2],"rho":1e8})",
         R"({"mean_hist":[1],"std_hist":[0.5],"mean_anchor":[-1],"std_anchor":[2],"rho":1e8,"kl":"reverse"})",
         R"({"mean_hist":[1,2],"std_hist":[1,1],"mean_anchor":[1,2],"std_anchor":[1,1],"rho":1})",
         R"({"mean_hist":[1,2],"std_hist":[1,1],"mean_anchor":[1,2],"std_anchor":[1,1],"rho":1,"kl":"reverse"})",
         R"({"mean_hist":[2],"std_hist":[3],"mean_anchor":[0],"std_anchor":[0.01],"rho":0.3,"kl":"reverse"})",
         R"({"mean_hist":[14],"std_hist":[0.03],"mean_anchor":[0],"std_anchor":[0.15],"rho":44,"kl":"reverse"})",
         R"({"mean_hist":[2],"std_hist":[3],"mean_anchor":[0],"std_anchor":[0.01],"rho":0.3,"kl":"forward"})",
         R"({"mean_hist":[1],"std_hist":[1],"mean_anchor":[0],"std_anchor":[1],"rho":0})",
         R"({"mean_hist":[1],"std_hist":[1],"mean_anchor":[0],"std_anchor":[1],"rho":1,"kl":"sideways"})",
         R"({"mean_hist":[1],"std_hist":[1],"mean_anchor":[0],"std_anchor":[-1],"rho":1})"});
  if (op == "sinkhorn")
    return ParseCases(
        op,
        {R"({"a":[1],"b":[1],"cost":[[0.5]]})",
         R"({"a":[0.5,0.5],"b":[0.5,0.5],"cost":[[0,1],[1,0]]})",
         R"({"a":[0.5,0.5],"b":[0.25,0.75],"cost":[[0,0],[0,0]]})",
         R"({"a":[0.5,0.5],"b":[0.5,0.5],"cost":[[0,1],[1,0]],"max_iter":1})",
         R"({"a":[0.5,0.5],"b":[0.5,0.5],"cost":[[0,1],[1,0]],"domain":"plain","epsilon":0.5})",
         R"({"a":[0.5,0.25],"b":[1],"cost":[[0],[0]]})", R"({"a":[1],"b":[1],"cost":[[0.5,1]]})"});
  if (op == "categorical_fuse")
    return ParseCases(op, {R"({"p":[0.5,0.5],"p_hist":[0.5,0.5]})", R"({"p":[1,0],"p_hist":[0,1]})",
                           R"({"p":[0.25,0.75],"p_hist":[0.5,0.5],"domain":"plain","epsilon":0.5})",
                           R"({"p":[1],"p_hist":[1]})", R"({"p":[0.5,0.25],"p_hist":[0.5,0.5]})",
                           R"({"p":[0.5,0.5],"p_hist":[1]})"});
  if (op == "gaussian_sample_fuse")
    return ParseCases(
        op,
        {R"({"samples_a":[[1],[1]],"samples_b":[[0],[2]]})",
         R"({"samples_a":[[1],[1]],"samples_b":[[0],[2]],"std_floor":0.0625})",
         R"({"samples_a":[[0,1],[1,0]],"samples_b":[[0,0],[1,1]],"transport":"barycentric_projection","ddof":1})",
         R"({"samples_a":[[1]],"samples_b":[[1]]})",
         R"({"samples_a":[[1],[2]],"samples_b":[[1]]})"});
  return {};
}

Json RandomCase(std::string_view op, Rng& rng, double invalid_share) {
  Json r;
  if (op == "similarity")
    r = RandomSimilarity(rng);
  else if (op == "retrieve")
    r = RandomRetrieve(rng);
  else if (op == "fuse_gradient")
    r = RandomFuseGradient(rng);
  else if (op == "perturb_action")
    r = RandomPerturbAction(rng);
  else if (op == "gaussian_w2" || op == "gaussian_kl")
    r = RandomGaussianPair(rng);
  else if (op == "gaussian_barycenter")
    r = RandomBarycenter(rng);
  else if (op == "gaussian_prox")
    r = RandomProx(rng);
  else if (op == "sinkhorn")
    r = RandomSinkhorn(rng);
  else if (op == "categorical_fuse")
    r = RandomCategoricalFuse(rng);
  else if (op == "gaussian_sample_fuse")
    r = RandomSampleFuse(rng);
  else
    r = Json::object();
  if (rng.Uniform01() < invalid_share) Mutate(rng, r);
  Json request = Json::object();
  request["op"] = std::string(op);
  for (auto& [key, value] : r.items()) request[key] = std::move(value);
  return request;
}

std::vector<std::vector<FieldAxis>> ShapeGroups(std::string_view op) {
  using G = std::vector<FieldAxis>;
  if (op == "similarity")
    return {G{{"keys", 0}}, G{{"query", 0}, {"keys", 1}, {"w_query", 1}, {"w_key", 1}},
            G{{"w_query", 0}, {"w_key", 0}}};
  if (op == "retrieve")
    return {G{{"keys", 0}, {"values", 0}},
            G{{"query", 0}, {"keys", 1}, {"w_query", 1}, {"w_key", 1}},
            G{{"w_query", 0}, {"w_key", 0}}, G{{"values", 1}}};
  if (op == "fuse_gradient") return {G{{"grad", 0}, {"grad_hist", 0}, {"grad_all_prev", 0}}};
  if (op == "perturb_action") return {G{{"action", 0}, {"direction", 0}}};
  if (op == "gaussian_w2" || op == "gaussian_kl")
    return {G{{"mean_a", 0}, {"std_a", 0}, {"mean_b", 0}, {"std_b", 0}}};
  if (op == "gaussian_barycenter")
    return {G{{"means", 0}, {"stds", 0}, {"weights", 0}}, G{{"means", 1}, {"stds", 1}}};
  if (op == "gaussian_prox")
    return {G{{"mean_hist", 0}, {"std_hist", 0}, {"mean_anchor", 0}, {"std_anchor", 0}}};
  if (op == "sinkhorn") return {G{{"a", 0}, {"cost", 0}}, G{{"b", 0}, {"cost", 1}}};
  if (op == "categorical_fuse") return {G{{"p", 0}, {"p_hist", 0}}};
  if (op == "gaussian_sample_fuse")
    return {G{{"samples_a", 0}, {"samples_b", 0}}, G{{"samples_a", 1}, {"samples_b", 1}}};
  return {};
}

long GroupSize(const Json& request, const std::vector<FieldAxis>& group) {
  for (const FieldAxis& fa : group) {
    const auto it = request.find(std::string(fa.field));
    if (it == request.end() || !it->is_array()) continue;
    if (fa.axis == 0) return static_cast<long>(it->size());
    if (!it->empty() && (*it)[0].is_array()) return static_cast<long>((*it)[0].size());
  }
  return -1;
}

Json RemoveGroupEntry(const Json& request, const std::vector<FieldAxis>& group, long j) {
  Json result = request;
  for (const FieldAxis& fa : group) {
    const auto it = result.find(std::string(fa.field));
    if (it == result.end() || !it->is_array()) continue;
    if (fa.axis == 0) {
      if (j < static_cast<long>(it->size())) it->erase(static_cast<std::size_t>(j));
    } else {
      for (Json& row : *it)
        if (row.is_array() && j < static_cast<long>(row.size()))
          row.erase(static_cast<std::size_t>(j));
    }
  }
  return result;
}

bool IsIntegerField(std::string_view /*op*/, std::string_view field) {
  return field == "indices" || field == "iterations" || field == "floored";
}

bool IsUncomparedField(std::string_view /*op*/, std::string_view field) {
  // Sinkhorn's stopping point: the sweep count, its residual and the text depend on rounding;
  // `converged` and the plan are compared.
  return field == "iterations" || field == "marginal_error" || field == "message";
}

}  // namespace mnemo::oracle
