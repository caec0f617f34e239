// The oracle's contract (docs/oracle.md), checked line by line through HandleLine / RunOracle:
// every op answers what a direct call to the reference returns, bit for bit after the round trip
// through 17-digit text; bad lines are answered ok:false and never stop the stream.
#include "cli/oracle/oracle.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cli/oracle/command.h"
#include "cli/oracle/json_io.h"
#include "cli/oracle/ops.h"
#include "core/errors.h"
#include "core/rng.h"
#include "reference/categorical_fusion.h"
#include "reference/gaussian_barycenter.h"
#include "reference/gaussian_kl.h"
#include "reference/gaussian_prox.h"
#include "reference/gaussian_sample_fusion.h"
#include "reference/gaussian_w2.h"
#include "reference/gradient_fusion.h"
#include "reference/perturbed_action.h"
#include "reference/retrieval.h"
#include "reference/sinkhorn.h"
#include "reference/state_similarity.h"
#include "tests/support/testing.h"

namespace mnemo::oracle {
namespace {

// ---------------------------------------------------------------------------------------------
// Helpers.

// A request line, written with the oracle's own serializer so that every double in it is exact.
std::string Line(const Json& request) {
  return Serialize(request);
}

// The parsed response to one request.
Json Call(const Json& request) {
  return Json::parse(HandleLine(Line(request)));
}
Json CallLine(const std::string& line) {
  return Json::parse(HandleLine(line));
}

std::uint64_t Bits(double x) {
  return std::bit_cast<std::uint64_t>(x);
}

// Bitwise equality of a parsed number with the reference's double.
void ExpectSameDouble(const Json& value, double expected, const std::string& what) {
  ASSERT_TRUE(value.is_number()) << what << ": " << value.dump();
  EXPECT_EQ(Bits(value.get<double>()), Bits(expected))
      << what << ": got " << FormatDouble(value.get<double>()) << ", expected "
      << FormatDouble(expected);
}

void ExpectSameVector(const Json& value, const Eigen::VectorXd& expected, const std::string& what) {
  ASSERT_TRUE(value.is_array()) << what;
  ASSERT_EQ(value.size(), static_cast<std::size_t>(expected.size())) << what;
  for (Eigen::Index i = 0; i < expected.size(); ++i)
    ExpectSameDouble(value[static_cast<std::size_t>(i)], expected(i),
                     fmt::format("{}[{}]", what, i));
}

void ExpectSameMatrix(const Json& value, const Eigen::MatrixXd& expected, const std::string& what) {
  ASSERT_TRUE(value.is_array()) << what;
  ASSERT_EQ(value.size(), static_cast<std::size_t>(expected.rows())) << what;
  for (Eigen::Index i = 0; i < expected.rows(); ++i)
    ExpectSameVector(value[static_cast<std::size_t>(i)], expected.row(i).transpose(),
                     fmt::format("{}[{}]", what, i));
}

// An answer with ok:true; prints the error otherwise.
void ExpectOk(const Json& response) {
  ASSERT_TRUE(response.contains("ok"));
  ASSERT_TRUE(response["ok"].get<bool>()) << response.value("error", std::string("(no error)"));
}

// An ok:false answer whose error contains `fragment`.
void ExpectError(const Json& response, const std::string& fragment) {
  ASSERT_TRUE(response.contains("ok"));
  ASSERT_FALSE(response["ok"].get<bool>()) << response.dump();
  ASSERT_TRUE(response["error"].is_string());
  EXPECT_NE(response["error"].get<std::string>().find(fragment), std::string::npos)
      << "error: " << response["error"].get<std::string>() << "\nexpected to contain: " << fragment;
}

Eigen::VectorXd RandomVector(Rng& rng, Eigen::Index n, double lo = -2, double hi = 2) {
  Eigen::VectorXd v(n);
  for (Eigen::Index i = 0; i < n; ++i) v(i) = rng.Uniform(lo, hi);
  return v;
}

Eigen::MatrixXd RandomMatrix(
    Rng& rng, Eigen::Index rows, Eigen::Index cols, double lo = -2, double hi = 2) {
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i)
    for (Eigen::Index j = 0; j < cols; ++j) m(i, j) = rng.Uniform(lo, hi);
  return m;
}

Eigen::VectorXd RandomSimplex(Rng& rng, Eigen::Index n) {
  Eigen::VectorXd p = RandomVector(rng, n, 0.1, 1.0);
  return p / p.sum();
}

Eigen::VectorXd Vec(std::initializer_list<double> values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (const double x : values) v(i++) = x;
  return v;
}

// ---------------------------------------------------------------------------------------------
// Every op agrees with a direct call to the reference.

TEST(OracleOps, SimilarityMatchesReferenceForEveryKernel) {
  Rng rng(11);
  const Eigen::VectorXd query = RandomVector(rng, 3);
  const Eigen::MatrixXd keys = RandomMatrix(rng, 5, 3);
  for (const char* kernel : {"mixed", "cosine", "euclidean", "inverse_distance", "attention"}) {
    SimilarityOptions options;
    options.kernel = ParseSimilarityKernel(kernel);
    options.alpha = 0.3;
    Json request = {{"id", kernel}, {"op", "similarity"},     {"kernel", kernel},
                    {"alpha", 0.3}, {"query", ToJson(query)}, {"keys", ToJson(keys)}};
    if (options.kernel == SimilarityKernel::kAttention) {
      options.w_query = RandomMatrix(rng, 2, 3);
      options.w_key = RandomMatrix(rng, 2, 3);
      request["w_query"] = ToJson(options.w_query);
      request["w_key"] = ToJson(options.w_key);
    }
    const Json response = Call(request);
    ExpectOk(response);
    ExpectSameVector(response["scores"], SimilarityScores(query, keys, options), kernel);
  }
}

TEST(OracleOps, RetrieveMatchesReferenceForEveryWeighting) {
  Rng rng(12);
  const Eigen::VectorXd query = RandomVector(rng, 2);
  const Eigen::MatrixXd keys = RandomMatrix(rng, 6, 2);
  const Eigen::MatrixXd values = RandomMatrix(rng, 6, 3);
  for (const char* weighting : {"softmax", "median_softmax", "exp_distance", "inverse_distance"}) {
    RetrievalOptions options;
    options.weighting = ParseWeighting(weighting);
    options.temperature = 0.7;
    options.k = 4;
    const Json response = Call({{"id", 1},
                                {"op", "retrieve"},
                                {"weighting", weighting},
                                {"temperature", 0.7},
                                {"k", 4},
                                {"query", ToJson(query)},
                                {"keys", ToJson(keys)},
                                {"values", ToJson(values)}});
    ExpectOk(response);
    const RetrievalResult expected = Retrieve(query, keys, values, options);
    ASSERT_EQ(response["indices"].size(), expected.indices.size());
    for (std::size_t i = 0; i < expected.indices.size(); ++i)
      EXPECT_EQ(response["indices"][i].get<std::size_t>(), expected.indices[i]);
    ExpectSameVector(response["scores"], expected.scores, "scores");
    ExpectSameVector(response["weights"], expected.weights, "weights");
    ExpectSameVector(response["aggregate"], expected.aggregate, "aggregate");
  }
}

TEST(OracleOps, RetrieveAdaptiveKMatchesEquation20) {
  Rng rng(13);
  const Eigen::VectorXd query = RandomVector(rng, 2);
  const Eigen::MatrixXd keys = RandomMatrix(rng, 10, 2);
  const Eigen::MatrixXd values = RandomMatrix(rng, 10, 1);
  const Json response = Call({{"op", "retrieve"},
                              {"k_min", 1},
                              {"k_max", 5},
                              {"query", ToJson(query)},
                              {"keys", ToJson(keys)},
                              {"values", ToJson(values)}});
  ExpectOk(response);
  EXPECT_EQ(response["indices"].size(), AdaptiveK(10, 1, 5));  // ⌊√10⌋ = 3
}

TEST(OracleOps, RetrieveFromAnEmptyTraceIsValid) {
  const Json response = Call({{"op", "retrieve"},
                              {"query", ToJson(Vec({1.0, 2.0}))},
                              {"keys", Json::array()},
                              {"values", Json::array()}});
  ExpectOk(response);
  EXPECT_TRUE(response["indices"].empty());
  EXPECT_TRUE(response["weights"].empty());
}

TEST(OracleOps, FuseGradientMatchesReferenceInBothForms) {
  Rng rng(14);
  const Eigen::VectorXd grad = RandomVector(rng, 4);
  const Eigen::VectorXd grad_hist = RandomVector(rng, 4);
  const Eigen::VectorXd grad_all_prev = RandomVector(rng, 4);
  for (const char* form : {"recursive", "convex"}) {
    GradientFusionOptions options;
    options.form = ParseFusionForm(form);
    options.alpha = 2.5;
    const Json response = Call({{"op", "fuse_gradient"},
                                {"form", form},
                                {"alpha", 2.5},
                                {"grad", ToJson(grad)},
                                {"grad_hist", ToJson(grad_hist)},
                                {"grad_all_prev", ToJson(grad_all_prev)}});
    ExpectOk(response);
    const FusedGradient expected = FuseGradient(grad, grad_hist, grad_all_prev, options);
    ExpectSameDouble(response["beta"], expected.beta, "beta");
    ExpectSameVector(response["fused"], expected.fused, "fused");
  }
}

TEST(OracleOps, FuseGradientDefaultsToZeroPreviousAndAcceptsFixedBeta) {
  const Eigen::VectorXd grad = Vec({1.0, -2.0});
  const Eigen::VectorXd grad_hist = Vec({0.5, 0.5});
  GradientFusionOptions options;
  options.beta = 0.3;
  const Json response = Call({{"op", "fuse_gradient"},
                              {"beta", 0.3},
                              {"grad", ToJson(grad)},
                              {"grad_hist", ToJson(grad_hist)}});
  ExpectOk(response);
  const FusedGradient expected = FuseGradient(grad, grad_hist, Eigen::VectorXd::Zero(2), options);
  ExpectSameDouble(response["beta"], 0.3, "beta");
  ExpectSameVector(response["fused"], expected.fused, "fused");
}

TEST(OracleOps, PerturbActionMatchesReference) {
  const Eigen::VectorXd action = Vec({0.1, -0.2, 0.3});
  const Eigen::VectorXd direction = Vec({1.0, 2.0, -0.5});
  PerturbationSchedule schedule{.lambda_min = 0.01, .lambda_max = 0.2, .t_max = 80, .eps = 1e-6};
  const Json response = Call({{"op", "perturb_action"},
                              {"action", ToJson(action)},
                              {"direction", ToJson(direction)},
                              {"lambda_min", 0.01},
                              {"lambda_max", 0.2},
                              {"t", 30},
                              {"t_max", 80},
                              {"eps", 1e-6}});
  ExpectOk(response);
  const PerturbedAction expected = PerturbAction(action, direction, 30, schedule);
  ExpectSameDouble(response["lambda"], expected.lambda, "lambda");
  ExpectSameVector(response["action"], expected.action, "action");
}

TEST(OracleOps, GaussianW2AndKLMatchReference) {
  Rng rng(15);
  const DiagGaussian a{.mean = RandomVector(rng, 3), .std = RandomVector(rng, 3, 0.2, 2.0)};
  const DiagGaussian b{.mean = RandomVector(rng, 3), .std = RandomVector(rng, 3, 0.2, 2.0)};
  const Json fields = {{"mean_a", ToJson(a.mean)},
                       {"std_a", ToJson(a.std)},
                       {"mean_b", ToJson(b.mean)},
                       {"std_b", ToJson(b.std)}};
  Json w2 = fields;
  w2["op"] = "gaussian_w2";
  Json kl = fields;
  kl["op"] = "gaussian_kl";
  const Json w2_response = Call(w2);
  const Json kl_response = Call(kl);
  ExpectOk(w2_response);
  ExpectOk(kl_response);
  ExpectSameDouble(w2_response["w2_squared"], GaussianW2Squared(a, b), "w2_squared");
  ExpectSameDouble(kl_response["kl"], GaussianKL(a, b), "kl");  // KL(a ‖ b), not KL(b ‖ a)
}

TEST(OracleOps, GaussianBarycenterMatchesReference) {
  Rng rng(16);
  const Eigen::MatrixXd means = RandomMatrix(rng, 4, 2);
  const Eigen::MatrixXd stds = RandomMatrix(rng, 4, 2, 0.1, 1.5);
  const Eigen::VectorXd weights = RandomSimplex(rng, 4);
  const Json response = Call({{"op", "gaussian_barycenter"},
                              {"means", ToJson(means)},
                              {"stds", ToJson(stds)},
                              {"weights", ToJson(weights)}});
  ExpectOk(response);
  std::vector<DiagGaussian> components;
  for (Eigen::Index i = 0; i < 4; ++i)
    components.push_back({.mean = means.row(i).transpose(), .std = stds.row(i).transpose()});
  const DiagGaussian expected = GaussianBarycenter(components, weights);
  ExpectSameVector(response["mean"], expected.mean, "mean");
  ExpectSameVector(response["std"], expected.std, "std");
}

TEST(OracleOps, GaussianProxMatchesReferenceInBothDirections) {
  Rng rng(17);
  const DiagGaussian hist{.mean = RandomVector(rng, 3), .std = RandomVector(rng, 3, 0.3, 1.5)};
  const DiagGaussian anchor{.mean = RandomVector(rng, 3), .std = RandomVector(rng, 3, 0.3, 1.5)};
  for (const char* kl : {"forward", "reverse"}) {
    const Json response = Call({{"op", "gaussian_prox"},
                                {"mean_hist", ToJson(hist.mean)},
                                {"std_hist", ToJson(hist.std)},
                                {"mean_anchor", ToJson(anchor.mean)},
                                {"std_anchor", ToJson(anchor.std)},
                                {"rho", 0.8},
                                {"kl", kl}});
    ExpectOk(response);
    const GaussianProxResult expected = GaussianProx(hist, anchor, 0.8, ParseProxKL(kl));
    ExpectSameVector(response["mean"], expected.minimiser.mean, "mean");
    ExpectSameVector(response["std"], expected.minimiser.std, "std");
    ExpectSameDouble(response["objective"], expected.objective, "objective");
  }
}

TEST(OracleOps, SinkhornMatchesReferenceInBothDomains) {
  Rng rng(18);
  const Eigen::VectorXd a = RandomSimplex(rng, 3);
  const Eigen::VectorXd b = RandomSimplex(rng, 4);
  const Eigen::MatrixXd cost = RandomMatrix(rng, 3, 4, 0.0, 1.0);
  for (const char* domain : {"log", "plain"}) {
    SinkhornOptions options;
    options.epsilon = 0.2;
    options.max_iter = 500;
    options.tol = 1e-10;
    options.domain = ParseSinkhornDomain(domain);
    const Json response = Call({{"op", "sinkhorn"},
                                {"a", ToJson(a)},
                                {"b", ToJson(b)},
                                {"cost", ToJson(cost)},
                                {"epsilon", 0.2},
                                {"max_iter", 500},
                                {"tol", 1e-10},
                                {"domain", domain}});
    ExpectOk(response);
    const SinkhornResult expected = Sinkhorn(a, b, cost, options);
    ExpectSameMatrix(response["plan"], expected.plan, "plan");
    ExpectSameDouble(response["transport_cost"], expected.transport_cost, "transport_cost");
    ExpectSameDouble(response["marginal_error"], expected.marginal_error, "marginal_error");
    EXPECT_EQ(response["iterations"].get<int>(), expected.iterations);
    EXPECT_EQ(response["converged"].get<bool>(), expected.converged);
  }
}

TEST(OracleOps, CategoricalFuseMatchesReference) {
  Rng rng(19);
  const Eigen::VectorXd p = RandomSimplex(rng, 4);
  const Eigen::VectorXd p_hist = RandomSimplex(rng, 4);
  SinkhornOptions options;
  options.epsilon = 0.3;
  const Json response = Call(
      {{"op", "categorical_fuse"}, {"p", ToJson(p)}, {"p_hist", ToJson(p_hist)}, {"epsilon", 0.3}});
  ExpectOk(response);
  const CategoricalFusionResult expected = CategoricalFuse(p, p_hist, options);
  ExpectSameVector(response["fused"], expected.fused, "fused");
  ExpectSameMatrix(response["plan"], expected.sinkhorn.plan, "plan");
}

TEST(OracleOps, GaussianSampleFuseMatchesReferenceForBothTransports) {
  Rng rng(20);
  const Eigen::MatrixXd samples_a = RandomMatrix(rng, 5, 2);
  const Eigen::MatrixXd samples_b = RandomMatrix(rng, 5, 2);
  for (const char* transport : {"as_written", "barycentric_projection"}) {
    GaussianSampleFusionOptions options;
    options.sinkhorn.epsilon = 0.5;
    options.transport = std::string(transport) == "as_written"
                            ? SampleTransport::kAsWritten
                            : SampleTransport::kBarycentricProjection;
    options.ddof = 1;
    const Json response = Call({{"op", "gaussian_sample_fuse"},
                                {"samples_a", ToJson(samples_a)},
                                {"samples_b", ToJson(samples_b)},
                                {"epsilon", 0.5},
                                {"transport", transport},
                                {"ddof", 1}});
    ExpectOk(response);
    const GaussianSampleFusionResult expected = GaussianSampleFuse(samples_a, samples_b, options);
    ExpectSameVector(response["mean"], expected.fused.mean, "mean");
    ExpectSameVector(response["std"], expected.fused.std, "std");
    ExpectSameMatrix(response["transported"], expected.transported, "transported");
  }
}

TEST(OracleOps, OpsListsEveryOpAndTheVersion) {
  const Json response = Call({{"id", 0}, {"op", "ops"}});
  ExpectOk(response);
  std::vector<std::string> listed;
  for (const auto& name : response["ops"]) listed.push_back(name.get<std::string>());
  std::vector<std::string> table;
  for (const Op& op : Ops()) table.emplace_back(op.name);
  EXPECT_EQ(listed, table);
  for (const char* name : {"similarity", "retrieve", "fuse_gradient", "perturb_action",
                           "gaussian_w2", "gaussian_kl", "gaussian_barycenter", "gaussian_prox",
                           "sinkhorn", "categorical_fuse", "gaussian_sample_fuse", "ops"})
    EXPECT_NE(FindOp(name), nullptr) << name;
  EXPECT_EQ(response["version"].get<std::string>(), std::string(kProtocolVersion));
}

TEST(OracleOps, HelpTableNamesEveryOpAndTheDocs) {
  const std::string table = OpTable();
  for (const Op& op : Ops()) EXPECT_NE(table.find(op.name), std::string::npos) << op.name;
  EXPECT_NE(table.find("docs/oracle.md"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Ids and the stream.

TEST(OracleStream, IdsEchoVerbatim) {
  for (const char* id : {R"(7)", R"(-3)", R"(18446744073709551615)", R"(0.25)", R"("abc")",
                         R"(null)", R"({"run":"x","step":[1,2]})", R"([1,"two"])", R"(true)"}) {
    const Json sent = Json::parse(id);
    const Json response = CallLine(fmt::format(R"({{"id":{},"op":"ops"}})", id));
    ExpectOk(response);
    EXPECT_EQ(response["id"], sent) << id;
  }
  // The id also comes back on failures.
  EXPECT_EQ(CallLine(R"({"id":"x","op":"nope"})")["id"], "x");
}

TEST(OracleStream, MissingIdAnswersNull) {
  const Json response = CallLine(R"({"op":"ops"})");
  ExpectOk(response);
  ASSERT_TRUE(response.contains("id"));
  EXPECT_TRUE(response["id"].is_null());
}

TEST(OracleStream, IdAndOkComeFirst) {
  const std::string text = HandleLine(R"({"op":"ops","id":5})");
  EXPECT_EQ(text.rfind(R"({"id":5,"ok":true,)", 0), 0u) << text;
}

TEST(OracleStream, BadLinesDoNotStopTheStream) {
  std::istringstream in(R"({"id":1,"op":"ops"})"
                        "\n{this is not json\n"
                        R"({"id":3,"op":"ops"})"
                        "\n");
  std::ostringstream out;
  RunOracle(in, out);
  std::istringstream lines(out.str());
  std::vector<Json> answers;
  for (std::string line; std::getline(lines, line);) answers.push_back(Json::parse(line));
  ASSERT_EQ(answers.size(), 3u);
  EXPECT_EQ(answers[0]["id"], 1);
  EXPECT_TRUE(answers[0]["ok"].get<bool>());
  EXPECT_TRUE(answers[1]["id"].is_null());
  ExpectError(answers[1], "malformed JSON");
  EXPECT_EQ(answers[2]["id"], 3);
  EXPECT_TRUE(answers[2]["ok"].get<bool>());
}

TEST(OracleStream, BlankLinesAreSkippedAndCrlfIsAccepted) {
  std::istringstream in("\n   \n{\"id\":1,\"op\":\"ops\"}\r\n\t\n{\"id\":2,\"op\":\"ops\"}");
  std::ostringstream out;
  RunOracle(in, out);
  std::istringstream lines(out.str());
  std::vector<Json> answers;
  for (std::string line; std::getline(lines, line);) answers.push_back(Json::parse(line));
  ASSERT_EQ(answers.size(), 2u);  // the last line has no newline and is still answered
  EXPECT_EQ(answers[0]["id"], 1);
  EXPECT_EQ(answers[1]["id"], 2);
}

TEST(OracleStream, NonObjectRequestsAreRejected) {
  for (const char* line : {"[1,2]", "3", "\"ops\"", "null"}) {
    const Json response = CallLine(line);
    ExpectError(response, "request: must be a JSON object");
    EXPECT_TRUE(response["id"].is_null());
  }
}

TEST(OracleStream, DeeplyNestedLinesAreRejectedWithoutCrashing) {
  // 10^5 levels would overflow the stack of a recursive parser or copier.
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  for (const std::string& line : {fmt::format(R"({{"id":{},"op":"ops"}})", deep),
                                  fmt::format(R"({{"id":1,"junk":{},"op":"ops"}})", deep)}) {
    const Json response = CallLine(line);
    ExpectError(response, "nested deeper than");
    EXPECT_TRUE(response["id"].is_null());
  }
  // Brackets inside strings do not count.
  const Json response = CallLine(fmt::format(R"({{"id":"{}","op":"ops"}})", std::string(500, '[')));
  ExpectOk(response);
}

TEST(OracleStream, GarbageBytesGiveValidJson) {
  // Invalid UTF-8 inside and outside strings: the answer must still parse.
  for (const std::string& line :
       {std::string("{\"op\":\"\xff\xfe\"}"), std::string("\xc3\x28"),
        std::string("{\"id\":\"\xe2\x82\",\"op\":1}"), std::string("\x00\x01", 2)}) {
    const std::string text = HandleLine(line);
    Json response;
    ASSERT_NO_THROW(response = Json::parse(text)) << text;
    EXPECT_FALSE(response["ok"].get<bool>());
  }
}

// ---------------------------------------------------------------------------------------------
// Errors name the field.

TEST(OracleErrors, UnknownOpListsValidOps) {
  const Json response = CallLine(R"({"id":1,"op":"simlarity"})");
  ExpectError(response, "op: unknown op \"simlarity\"");
  for (const Op& op : Ops()) ExpectError(response, std::string(op.name));
}

TEST(OracleErrors, MissingFieldNamesField) {
  ExpectError(CallLine(R"({"id":1})"), "op: required");
  ExpectError(CallLine(R"({"op":"similarity","keys":[[1,2]]})"), "query: required");
  ExpectError(CallLine(R"({"op":"gaussian_w2","mean_a":[0],"std_a":[1],"mean_b":[0]})"),
              "std_b: required");
  ExpectError(CallLine(R"({"op":"perturb_action","action":[0],"direction":[1]})"), "t: required");
  ExpectError(CallLine(R"({"op":"similarity","kernel":"attention","query":[1],"keys":[[1]]})"),
              "w_query: required");
}

TEST(OracleErrors, WrongTypeNamesField) {
  ExpectError(CallLine(R"({"op":"similarity","alpha":"0.5","query":[1],"keys":[[1]]})"),
              "alpha: must be a number (got string \"0.5\")");
  ExpectError(CallLine(R"({"op":"similarity","query":3,"keys":[[1]]})"),
              "query: must be an array of numbers (got number 3)");
  ExpectError(CallLine(R"({"op":"similarity","query":[1,true],"keys":[[1,2]]})"),
              "query: entry [1] must be a number (got boolean true)");
  ExpectError(CallLine(R"({"op":"similarity","query":[1],"keys":[1]})"),
              "keys: row [0] must be an array of numbers");
  ExpectError(CallLine(R"({"op":7})"), "op: must be a string (got number 7)");
  ExpectError(CallLine(R"({"op":"similarity","kernel":3,"query":[1],"keys":[[1]]})"),
              "kernel: must be a string");
  ExpectError(CallLine(R"({"op":"retrieve","k":1.5,"query":[1],"keys":[[1]],"values":[[1]]})"),
              "k: must be a non-negative integer (got number 1.5)");
  ExpectError(CallLine(R"({"op":"retrieve","k":-1,"query":[1],"keys":[[1]],"values":[[1]]})"),
              "k: must be a non-negative integer");
}

TEST(OracleErrors, BadValuesNameFieldAndValue) {
  ExpectError(
      CallLine(
          R"({"op":"gaussian_w2","mean_a":[0,1],"std_a":[1,-1],"mean_b":[0,0],"std_b":[1,1]})"),
      "std_a: entry [1] must be > 0 (got -1)");
  ExpectError(CallLine(R"({"op":"fuse_gradient","grad":[1,2],"grad_hist":[1]})"),
              "grad_hist: has size 1, expected 2");
  ExpectError(CallLine(R"({"op":"sinkhorn","a":[0.5,0.5],"b":[1],"cost":[[0],[1],[2]]})"),
              "cost: has 3 rows, expected 2");
  ExpectError(CallLine(R"({"op":"gaussian_prox","mean_hist":[0],"std_hist":[1],)"
                       R"("mean_anchor":[0],"std_anchor":[1],"rho":0})"),
              "rho:");
  ExpectError(CallLine(R"({"op":"sinkhorn","a":[1],"b":[1],"cost":[[0]],"domain":"linear"})"),
              "domain");
  ExpectError(CallLine(R"({"op":"retrieve","k":2,"k_max":3,"query":[1],"keys":[[1]],)"
                       R"("values":[[1]]})"),
              "k: give either k or k_min/k_max");
}

TEST(OracleErrors, NonFiniteInputRejected) {
  // JSON has no NaN or infinity; an overflowing literal is refused at parse time...
  ExpectError(CallLine(R"({"id":1,"op":"similarity","query":[1e999],"keys":[[1]]})"),
              "malformed JSON");
  ExpectError(CallLine(R"({"id":1,"op":"similarity","query":[NaN],"keys":[[1]]})"),
              "malformed JSON");
  // ...and a non-finite number that reaches a reader (a request built in memory) names the field.
  Json request = {{"query", {1.0, std::numeric_limits<double>::infinity()}}};
  try {
    ReadVector(request, "query");
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("query: entry [1] must be finite (got inf)"),
              std::string::npos)
        << e.what();
  }
  request["alpha"] = std::nan("");
  EXPECT_THROW(ReadDouble(request, "alpha", 0.5), InvalidArgument);
}

TEST(OracleErrors, NonFiniteOutputIsNeverPrinted) {
  // The serializer refuses NaN and infinities and names the field and the entry.
  Json response = {{"id", 1}, {"ok", true}, {"plan", {{0.5, 0.5}, {std::nan(""), 0.0}}}};
  try {
    Serialize(response);
    FAIL() << "no exception";
  } catch (const NonFiniteOutput& e) {
    EXPECT_EQ(e.field(), "plan");
    EXPECT_NE(std::string(e.what()).find("plan: output entry [1][0] is not finite"),
              std::string::npos)
        << e.what();
  }
  // A request whose exact answer overflows (KL with σ_b = 1e-300) is answered ok:false.
  const std::string text = HandleLine(
      R"({"id":2,"op":"gaussian_kl","mean_a":[1],"std_a":[1],"mean_b":[0],"std_b":[1e-300]})");
  const Json parsed = Json::parse(text);
  EXPECT_FALSE(parsed["ok"].get<bool>()) << text;
  EXPECT_EQ(parsed["id"], 2);
}

TEST(OracleErrors, RaggedMatrixRejected) {
  ExpectError(CallLine(R"({"op":"similarity","query":[1,0],"keys":[[1,0],[0]]})"),
              "keys: row [1] has 1 entries, expected 2");
  ExpectError(CallLine(R"({"op":"sinkhorn","a":[0.5,0.5],"b":[0.5,0.5],"cost":[[0,1],[1,0,2]]})"),
              "cost: row [1] has 3 entries, expected 2");
}

TEST(OracleErrors, ExtraFieldsAreIgnoredAndNullMeansDefault) {
  const Json plain = CallLine(R"({"op":"similarity","query":[1,0],"keys":[[0.5,0.5]]})");
  const Json extra = CallLine(
      R"({"op":"similarity","query":[1,0],"keys":[[0.5,0.5]],"comment":"hi","alpha":null})");
  ExpectOk(plain);
  ExpectOk(extra);
  EXPECT_EQ(plain["scores"], extra["scores"]);
}

TEST(OracleErrors, IntegralFloatsAreAcceptedAsIntegers) {
  const Json response = CallLine(
      R"({"op":"retrieve","k":2.0,"query":[1],"keys":[[1],[2],[3]],"values":[[1],[2],[3]]})");
  ExpectOk(response);
  EXPECT_EQ(response["indices"].size(), 2u);
}

// ---------------------------------------------------------------------------------------------
// Number formatting.

TEST(OracleNumbers, NumbersPrintedWith17Digits) {
  EXPECT_EQ(Serialize(Json(0.1)), "0.10000000000000001");
  EXPECT_EQ(Serialize(Json(1.0 / 3.0)), "0.33333333333333331");
  EXPECT_EQ(Serialize(Json(3)), "3");  // integers stay integers
  EXPECT_EQ(Serialize(Json(std::uint64_t{18446744073709551615u})), "18446744073709551615");
  EXPECT_EQ(Serialize(Json(-0.0)), "-0.0");

  // Every number token of a real answer is "{:.17g}" of the reference's double.
  const DiagGaussian a{.mean = Vec({0.0}), .std = Vec({1.0})};
  const DiagGaussian b{.mean = Vec({0.1}), .std = Vec({0.7})};
  const std::string text = HandleLine(Line({{"op", "gaussian_w2"},
                                            {"mean_a", ToJson(a.mean)},
                                            {"std_a", ToJson(a.std)},
                                            {"mean_b", ToJson(b.mean)},
                                            {"std_b", ToJson(b.std)}}));
  EXPECT_NE(text.find(fmt::format("\"w2_squared\":{:.17g}", GaussianW2Squared(a, b))),
            std::string::npos)
      << text;
  EXPECT_EQ(Bits(Json::parse(text)["w2_squared"].get<double>()), Bits(GaussianW2Squared(a, b)));
}

TEST(OracleNumbers, RoundTripExactly) {
  const double hard[] = {0.1,
                         1.0 / 3.0,
                         -2.0 / 7.0,
                         5e-324,  // the least subnormal
                         2.2250738585072014e-308,
                         std::numeric_limits<double>::max(),
                         -std::numeric_limits<double>::max(),
                         1e22,
                         123456789012345678.0,
                         -0.0,
                         0.0,
                         std::nextafter(1.0, 2.0)};
  for (const double x : hard) {
    const double back = Json::parse(Serialize(Json(x))).get<double>();
    EXPECT_EQ(Bits(back), Bits(x)) << FormatDouble(x);
  }
  // Random doubles through a real op: the parsed answer is the reference's double, bit for bit.
  Rng rng(21);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd query = RandomVector(rng, 4, -1e3, 1e3);
    const Eigen::MatrixXd keys = RandomMatrix(rng, 8, 4, -1e-3, 1e-3);
    const Json response = Call({{"op", "similarity"},
                                {"kernel", "euclidean"},
                                {"query", ToJson(query)},
                                {"keys", ToJson(keys)}});
    ExpectOk(response);
    SimilarityOptions options;
    options.kernel = SimilarityKernel::kEuclidean;
    ExpectSameVector(response["scores"], SimilarityScores(query, keys, options), "scores");
  }
}

TEST(OracleNumbers, StringsAreEscaped) {
  const std::string s = "q\"b\\n\nt\tc\x01 \xc3\xa9 \xff";
  const std::string quoted = QuoteString(s);
  const Json back = Json::parse(quoted);
  EXPECT_EQ(back.get<std::string>(), "q\"b\\n\nt\tc\x01 \xc3\xa9 \xef\xbf\xbd");
  // An op name with quotes and a newline is echoed safely in the error.
  const Json response = CallLine(R"({"op":"a\"b\nc"})");
  ExpectError(response, "unknown op \"a\\\"b\\nc\"");
}

// ---------------------------------------------------------------------------------------------
// The built binary on the example requests.

#ifdef MNEMO_BINARY_DIR
std::string MnemoBinary() {
  return std::string(MNEMO_BINARY_DIR) + "/cli/mnemo";
}

TEST(OracleBinary, AnswersEveryExampleRequestInOrder) {
  if (!std::filesystem::exists(MnemoBinary()))
    MNEMO_SKIP_OR_FAIL("the mnemo binary is missing: build the mnemo target first");
  const std::string examples = std::string(MNEMO_SOURCE_DIR) + "/examples/oracle_requests.jsonl";
  std::ifstream requests_file(examples);
  ASSERT_TRUE(requests_file.is_open()) << examples;
  std::vector<std::string> requests;
  for (std::string line; std::getline(requests_file, line);)
    if (line.find_first_not_of(" \t\r") != std::string::npos) requests.push_back(line);

  const std::string command = fmt::format("'{}' oracle --input '{}'", MnemoBinary(), examples);
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;)
    output.append(buffer, n);
  const int status = pclose(pipe);
  EXPECT_EQ(status, 0) << "exit 0 even though some lines fail";

  std::istringstream lines(output);
  std::vector<Json> answers;
  for (std::string line; std::getline(lines, line);) answers.push_back(Json::parse(line));
  ASSERT_EQ(answers.size(), requests.size());
  int failures = 0;
  for (std::size_t i = 0; i < requests.size(); ++i) {
    // The answer is the library's answer to the same line.
    EXPECT_EQ(answers[i], Json::parse(HandleLine(requests[i]))) << requests[i];
    const bool ok = answers[i]["ok"].get<bool>();
    // Good examples have numeric ids; the bad ones ("bad-*") and the malformed last line do not.
    if (answers[i]["id"].is_number()) {
      EXPECT_TRUE(ok) << answers[i].dump();
    }
    if (!ok) ++failures;
  }
  EXPECT_GE(failures, 2) << "the examples show ok:false answers too";
  // One valid request per op.
  for (const Op& op : Ops()) {
    bool seen = false;
    for (std::size_t i = 0; i < requests.size(); ++i)
      seen |= answers[i]["ok"].get<bool>() &&
              Json::parse(requests[i]).value("op", std::string()) == op.name;
    EXPECT_TRUE(seen) << "no valid example for " << op.name;
  }
}

TEST(OracleBinary, ExitsNonZeroWhenInputCannotBeOpened) {
  if (!std::filesystem::exists(MnemoBinary()))
    MNEMO_SKIP_OR_FAIL("the mnemo binary is missing: build the mnemo target first");
  const std::string command =
      fmt::format("'{}' oracle --input /nonexistent/requests.jsonl 2>/dev/null", MnemoBinary());
  const int status = std::system(command.c_str());
  EXPECT_NE(status, 0);
}
#endif

}  // namespace
}  // namespace mnemo::oracle
