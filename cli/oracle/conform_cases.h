// The requests of `mnemo oracle conform`, per op (docs/oracle-conformance.md, "What is sent"):
// the op's fixed edge cases, then random cases drawn from an explicit Rng (random sizes and values,
// a share of them mutated into likely-invalid requests), and the shape groups the shrinker removes
// entries from consistently.
//
// Every generated number is exactly representable as a float32 (small dyadic fractions and
// float-rounded normals), so a float32 candidate's rounding of its inputs is exact and the
// comparison measures its arithmetic only.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "cli/oracle/json_io.h"
#include "core/rng.h"

namespace mnemo::oracle {

// The ops the harness can generate requests for (every reference op except `ops`).
std::vector<std::string> ConformOps();

// The fixed edge cases of `op` (zero vectors, duplicate keys, ties, ρ → 0 / ∞, tiny ε, empty
// memory, one item, k > m, both KL directions, the reverse prox's two-minimum cases, error cases).
// Requests without "id"; "op" is set.
std::vector<Json> EdgeCases(std::string_view op);

// One random request for `op` (no "id"). With probability `invalid_share` it is mutated (a field
// removed, retyped, negated or resized): the reference decides whether it is still valid.
Json RandomCase(std::string_view op, Rng& rng, double invalid_share = 0.15);

// A request field and the axis along which a shape group cuts it: 0 = the array's entries
// (vector entries or matrix rows), 1 = the entries of every row (matrix columns).
struct FieldAxis {
  std::string_view field;
  int axis;
};
// The groups of `op`: all (field, axis) pairs of a group share one size (e.g. gaussian_kl's d:
// mean_a, std_a, mean_b, std_b), so the shrinker removes entry j from all of them at once.
std::vector<std::vector<FieldAxis>> ShapeGroups(std::string_view op);

// The size of the group in `request` (the first present field's), or -1.
long GroupSize(const Json& request, const std::vector<FieldAxis>& group);
// `request` with entry j of the group removed from every present field.
Json RemoveGroupEntry(const Json& request, const std::vector<FieldAxis>& group, long j);

// Fields compared exactly as integers, and fields reported but not compared (docs).
bool IsIntegerField(std::string_view op, std::string_view field);
bool IsUncomparedField(std::string_view op, std::string_view field);

}  // namespace mnemo::oracle
