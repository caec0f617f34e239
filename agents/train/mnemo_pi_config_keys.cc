// The mnemo_pi.* keys (mnemo_pi_config_keys.h). ρ = +∞ (`.inf`) switches the memory off. The
// attention kernel's projection matrices have no key: choosing `attention` is refused by
// validation for want of them.
#include "agents/train/mnemo_pi_config_keys.h"

#include <string>
#include <vector>

#include "agents/mnemo/mnemo_pi.h"
#include "agents/train/config_values.h"
#include "core/errors.h"
#include "reference/evolution_trace.h"
#include "reference/gaussian_barycenter.h"
#include "reference/gaussian_prox.h"
#include "reference/gaussian_sample_fusion.h"
#include "reference/retrieval.h"
#include "reference/sinkhorn.h"
#include "reference/state_similarity.h"

namespace mnemo::agents {
namespace {

namespace V = config_values;
using Node = YAML::Node;
using Key = const std::string&;

const char* TransportName(SampleTransport t) {
  return t == SampleTransport::kAsWritten ? "as_written" : "barycentric_projection";
}
SampleTransport ParseTransport(const std::string& name, const std::string& key) {
  if (name == "as_written") return SampleTransport::kAsWritten;
  if (name == "barycentric_projection") return SampleTransport::kBarycentricProjection;
  ThrowInvalid(
      key, "unknown transport, expected as_written or barycentric_projection (got " + name + ")");
}

}  // namespace

#define PI_KEY(NAME, TYPE, FIELD, READ, FORMAT)                                              \
  ConfigKey {                                                                                \
    NAME, TYPE, [](TrainConfig& c, const Node& v, Key k) { c.mnemo_pi.FIELD = READ(v, k); }, \
        [](const TrainConfig& c) { return FORMAT(c.mnemo_pi.FIELD); }                        \
  }
#define PI_NUMBER_KEY(NAME, FIELD) PI_KEY(NAME, "number", FIELD, V::Number, V::FormatNumber)
#define PI_SIZE_KEY(NAME, FIELD) PI_KEY(NAME, "integer >= 0", FIELD, V::Size, V::FormatUint)
#define PI_INT_KEY(NAME, FIELD) PI_KEY(NAME, "integer", FIELD, V::Int, V::FormatInt)
// An enum with ToString(e) and Parse(name, field).
#define PI_ENUM_KEY(NAME, TYPE, FIELD, PARSE)                                            \
  ConfigKey {                                                                            \
    NAME, TYPE,                                                                          \
        [](TrainConfig& c, const Node& v, Key k) {                                       \
          c.mnemo_pi.FIELD = PARSE(V::Scalar(v, k, "a name"), k);                        \
        },                                                                               \
        [](const TrainConfig& c) { return V::FormatString(ToString(c.mnemo_pi.FIELD)); } \
  }
#define PI_SINKHORN_KEYS(PREFIX, FIELD)                                                            \
  PI_NUMBER_KEY(PREFIX ".epsilon", FIELD.epsilon), PI_INT_KEY(PREFIX ".max_iter", FIELD.max_iter), \
      PI_NUMBER_KEY(PREFIX ".tol", FIELD.tol),                                                     \
      PI_ENUM_KEY(PREFIX ".domain", "log | plain", FIELD.domain, ParseSinkhornDomain)

std::vector<ConfigKey> MnemoPiConfigKeys() {
  return {
      ConfigKey{"mnemo_pi.preset", "default | literal_eq17 | literal_alg3",
                [](TrainConfig& c, const Node& v, Key k) {
                  const std::string name = V::Scalar(v, k, "a preset name");
                  if (name == "default") {
                    c.mnemo_pi = MnemoPiOptions::Default();
                  } else if (name == "literal_eq17") {
                    c.mnemo_pi = MnemoPiOptions::LiteralEq17();
                  } else if (name == "literal_alg3") {
                    c.mnemo_pi = MnemoPiOptions::LiteralAlg3();
                  } else {
                    ThrowInvalid(k,
                                 "unknown preset, expected default, literal_eq17 or "
                                 "literal_alg3 (got " +
                                     name + ")");
                  }
                  c.mnemo_pi_preset = name;
                },
                [](const TrainConfig& c) { return V::FormatString(c.mnemo_pi_preset); }},
      PI_ENUM_KEY("mnemo_pi.form", "align_ratio | align_kl_penalty | literal_eq17 | literal_alg3",
                  form, ParseMnemoPiForm),
      // H (reference/evolution_trace.h)
      PI_SIZE_KEY("mnemo_pi.memory.capacity", memory.capacity),
      ConfigKey{"mnemo_pi.memory.eviction", "fifo | reservoir",
                [](TrainConfig& c, const Node& v, Key k) {
                  c.mnemo_pi.memory.eviction = V::ParseEviction(V::Scalar(v, k, "a name"), k);
                },
                [](const TrainConfig& c) {
                  return V::FormatString(V::EvictionName(c.mnemo_pi.memory.eviction));
                }},
      PI_KEY("mnemo_pi.memory.seed", "integer >= 0", memory.seed, V::Uint64, V::FormatUint),
      // retrieval (reference/retrieval.h, state_similarity.h)
      PI_ENUM_KEY("mnemo_pi.retrieval.similarity.kernel",
                  "mixed | cosine | euclidean | inverse_distance | attention",
                  retrieval.similarity.kernel, ParseSimilarityKernel),
      PI_NUMBER_KEY("mnemo_pi.retrieval.similarity.alpha", retrieval.similarity.alpha),
      PI_NUMBER_KEY("mnemo_pi.retrieval.similarity.eps", retrieval.similarity.eps),
      PI_ENUM_KEY("mnemo_pi.retrieval.weighting",
                  "softmax | median_softmax | exp_distance | inverse_distance", retrieval.weighting,
                  ParseWeighting),
      PI_NUMBER_KEY("mnemo_pi.retrieval.temperature", retrieval.temperature),
      PI_SIZE_KEY("mnemo_pi.retrieval.k", retrieval.k),
      PI_SIZE_KEY("mnemo_pi.retrieval.k_min", retrieval.k_min),
      PI_SIZE_KEY("mnemo_pi.retrieval.k_max", retrieval.k_max),
      // π_hist and the alignment (batched_alignment.h)
      PI_ENUM_KEY("mnemo_pi.history", "barycenter | mixture", history, ParseHistoryForm),
      PI_NUMBER_KEY("mnemo_pi.alignment.rho", alignment.rho),
      PI_ENUM_KEY("mnemo_pi.alignment.kl", "forward | reverse", alignment.kl, ParseProxKL),
      // the coupling's schedule and the store
      PI_INT_KEY("mnemo_pi.period", period),
      PI_SIZE_KEY("mnemo_pi.store_per_iteration", store_per_iteration),
      PI_KEY("mnemo_pi.store_before_retrieval", "true | false", store_before_retrieval, V::Bool,
             V::FormatBool),
      PI_NUMBER_KEY("mnemo_pi.penalty_coef", penalty_coef),
      // the literal Alg. 3 fusions
      PI_SINKHORN_KEYS("mnemo_pi.sinkhorn", sinkhorn),
      PI_INT_KEY("mnemo_pi.sample_fusion.samples", sample_fusion.samples),
      PI_SINKHORN_KEYS("mnemo_pi.sample_fusion.sinkhorn", sample_fusion.fusion.sinkhorn),
      ConfigKey{"mnemo_pi.sample_fusion.transport", "as_written | barycentric_projection",
                [](TrainConfig& c, const Node& v, Key k) {
                  c.mnemo_pi.sample_fusion.fusion.transport =
                      ParseTransport(V::Scalar(v, k, "a name"), k);
                },
                [](const TrainConfig& c) {
                  return V::FormatString(TransportName(c.mnemo_pi.sample_fusion.fusion.transport));
                }},
      PI_INT_KEY("mnemo_pi.sample_fusion.ddof", sample_fusion.fusion.ddof),
      PI_NUMBER_KEY("mnemo_pi.sample_fusion.std_floor", sample_fusion.fusion.std_floor),
      PI_KEY("mnemo_pi.fusion_seed", "integer >= 0", fusion_seed, V::Uint64, V::FormatUint),
  };
}

#undef PI_SINKHORN_KEYS
#undef PI_ENUM_KEY
#undef PI_INT_KEY
#undef PI_SIZE_KEY
#undef PI_NUMBER_KEY
#undef PI_KEY

}  // namespace mnemo::agents
