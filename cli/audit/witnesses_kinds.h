// The Python text of the witness kinds defined outside witnesses.cc (docs/audit-witnesses.md):
// each is one or more functions that recompute a claim's sides from a ledger witness `w` (its
// `values`, `lhs`, `rhs`, `relation`) with the prelude's helpers (check, consistent, same_vector,
// premise). Formulas only: every number comes from the ledger.
#pragma once

#include <string_view>

namespace mnemo::audit::witness_kinds {

// Theorem B.3 by exact moment propagation in Fractions (witnesses_appendix_b.cc).
extern const std::string_view kB3ExactMoments;
// Lemma B.4 on a discounted LQR: Lyapunov (Stein) solves in Kronecker form
// (witnesses_appendix_b.cc).
extern const std::string_view kB4DiscountedLqr;
// App. C's reverse-KL prox (a global 1-D root search) and `prox(kl, ...)`
// (witnesses_appendix_c.cc).
extern const std::string_view kReverseProx;
// M_π on finite actions (both KL directions), soft/exact policy improvement on a tabular MDP and
// Φ_η per state (witnesses_appendix_c.cc; uses categorical_prox of kSinkhornFusion).
extern const std::string_view kCategoricalMemory;
// fusion-forms: Alg. 2's retrieval, gate and the three fusion rules replayed (witnesses_fusion.cc).
extern const std::string_view kFusionReplay;
// alg3-fusion: log-domain Sinkhorn on the stored samples / categorical inputs, the categorical
// prox of eq. 15 (clip formula) and eq. 15's path test (witnesses_fusion.cc).
extern const std::string_view kSinkhornFusion;
// eq15-closed-form reading D: a 1-D mixture's quantile function (witnesses_fusion.cc).
extern const std::string_view kMixtureQuantile;

}  // namespace mnemo::audit::witness_kinds
