// The mnemo.* keys of the config table (config.h): one key per field of MnemoGOptions
// (agents/mnemo/mnemo_g.h), spelled as the struct and the enums' ToString/Parse functions spell
// them. `mnemo.preset` selects the base (MnemoGOptions::Default() or LiteralAlg2()); the other keys
// modify it. The attention kernel's projection matrices have no key (a config file is no place for
// matrices): choosing `attention` is refused by validation for want of them.
#include <string>
#include <vector>

#include "agents/mnemo/mnemo_g.h"
#include "agents/train/config.h"
#include "agents/train/config_values.h"
#include "core/errors.h"
#include "reference/actor_update.h"
#include "reference/evolution_trace.h"
#include "reference/gradient_fusion.h"
#include "reference/retrieval.h"
#include "reference/state_similarity.h"

namespace mnemo::agents {
namespace {

namespace V = config_values;
using Node = YAML::Node;
using Key = const std::string&;

}  // namespace

#define MNEMO_NUMBER_KEY(NAME, FIELD)                                                              \
  ConfigKey {                                                                                      \
    NAME, "number", [](TrainConfig& c, const Node& v, Key k) { c.mnemo.FIELD = V::Number(v, k); }, \
        [](const TrainConfig& c) { return V::FormatNumber(c.mnemo.FIELD); }                        \
  }
#define MNEMO_SIZE_KEY(NAME, FIELD)                                                  \
  ConfigKey {                                                                        \
    NAME, "integer >= 0",                                                            \
        [](TrainConfig& c, const Node& v, Key k) { c.mnemo.FIELD = V::Size(v, k); }, \
        [](const TrainConfig& c) { return V::FormatUint(c.mnemo.FIELD); }            \
  }
// An enum with reference-style ToString(e) and Parse(name, field).
#define MNEMO_ENUM_KEY(NAME, TYPE, FIELD, PARSE)                                      \
  ConfigKey {                                                                         \
    NAME, TYPE,                                                                       \
        [](TrainConfig& c, const Node& v, Key k) {                                    \
          c.mnemo.FIELD = PARSE(V::Scalar(v, k, "a name"), k);                        \
        },                                                                            \
        [](const TrainConfig& c) { return V::FormatString(ToString(c.mnemo.FIELD)); } \
  }

std::vector<ConfigKey> MnemoConfigKeys() {
  return {
      ConfigKey{"mnemo.preset", "default | literal_alg2",
                [](TrainConfig& c, const Node& v, Key k) {
                  const std::string name = V::Scalar(v, k, "a preset name");
                  if (name == "default") {
                    c.mnemo = MnemoGOptions::Default();
                  } else if (name == "literal_alg2") {
                    c.mnemo = MnemoGOptions::LiteralAlg2();
                  } else {
                    ThrowInvalid(
                        k, "unknown preset, expected default or literal_alg2 (got " + name + ")");
                  }
                  c.mnemo_preset = name;
                },
                [](const TrainConfig& c) { return V::FormatString(c.mnemo_preset); }},
      // H (reference/evolution_trace.h)
      MNEMO_SIZE_KEY("mnemo.memory.capacity", memory.capacity),
      ConfigKey{"mnemo.memory.eviction", "fifo | reservoir",
                [](TrainConfig& c, const Node& v, Key k) {
                  c.mnemo.memory.eviction = V::ParseEviction(V::Scalar(v, k, "a name"), k);
                },
                [](const TrainConfig& c) {
                  return V::FormatString(V::EvictionName(c.mnemo.memory.eviction));
                }},
      ConfigKey{"mnemo.memory.seed", "integer >= 0",
                [](TrainConfig& c, const Node& v, Key k) { c.mnemo.memory.seed = V::Uint64(v, k); },
                [](const TrainConfig& c) { return V::FormatUint(c.mnemo.memory.seed); }},
      // retrieval (reference/retrieval.h, state_similarity.h)
      MNEMO_ENUM_KEY("mnemo.retrieval.similarity.kernel",
                     "mixed | cosine | euclidean | inverse_distance | attention",
                     retrieval.similarity.kernel, ParseSimilarityKernel),
      MNEMO_NUMBER_KEY("mnemo.retrieval.similarity.alpha", retrieval.similarity.alpha),
      MNEMO_NUMBER_KEY("mnemo.retrieval.similarity.eps", retrieval.similarity.eps),
      MNEMO_ENUM_KEY("mnemo.retrieval.weighting",
                     "softmax | median_softmax | exp_distance | inverse_distance",
                     retrieval.weighting, ParseWeighting),
      MNEMO_NUMBER_KEY("mnemo.retrieval.temperature", retrieval.temperature),
      MNEMO_SIZE_KEY("mnemo.retrieval.k", retrieval.k),
      MNEMO_SIZE_KEY("mnemo.retrieval.k_min", retrieval.k_min),
      MNEMO_SIZE_KEY("mnemo.retrieval.k_max", retrieval.k_max),
      // fusion (reference/gradient_fusion.h)
      MNEMO_ENUM_KEY("mnemo.fusion.form", "recursive | convex", fusion.form, ParseFusionForm),
      MNEMO_NUMBER_KEY("mnemo.fusion.alpha", fusion.alpha),
      MNEMO_NUMBER_KEY("mnemo.fusion.eps", fusion.eps),
      ConfigKey{"mnemo.fusion.beta", "number in [0, 1], or null for the adaptive gate of eq. 10",
                [](TrainConfig& c, const Node& v, Key k) {
                  c.mnemo.fusion.beta = V::OptionalNumber(v, k);
                },
                [](const TrainConfig& c) { return V::FormatOptionalNumber(c.mnemo.fusion.beta); }},
      // the actor update (reference/actor_update.h)
      MNEMO_ENUM_KEY("mnemo.actor_update", "perturbed_critic | chain_rule | target_regression",
                     actor_update, ParseActorUpdateForm),
      // λ_t (reference/perturbed_action.h)
      MNEMO_NUMBER_KEY("mnemo.perturbation.lambda_min", perturbation.lambda_min),
      MNEMO_NUMBER_KEY("mnemo.perturbation.lambda_max", perturbation.lambda_max),
      MNEMO_NUMBER_KEY("mnemo.perturbation.t_max", perturbation.t_max),
      MNEMO_NUMBER_KEY("mnemo.perturbation.eps", perturbation.eps),
      // which states, how many stored, λ's clock (agents/mnemo/mnemo_g.h)
      MNEMO_ENUM_KEY("mnemo.query_states", "minibatch | environment", query_states,
                     ParseMnemoStates),
      MNEMO_ENUM_KEY("mnemo.store_states", "minibatch | environment", store_states,
                     ParseMnemoStates),
      ConfigKey{
          "mnemo.store_per_update", "integer >= 1",
          [](TrainConfig& c, const Node& v, Key k) { c.mnemo.store_per_update = V::Int(v, k); },
          [](const TrainConfig& c) { return V::FormatInt(c.mnemo.store_per_update); }},
      MNEMO_ENUM_KEY("mnemo.clock", "caller | actor_updates", clock, ParseMnemoClock),
  };
}

#undef MNEMO_NUMBER_KEY
#undef MNEMO_SIZE_KEY
#undef MNEMO_ENUM_KEY

}  // namespace mnemo::agents
