#include "theory/claim.h"

#include <cmath>
#include <map>

#include "core/errors.h"
#include "theory/claim_registry.h"

namespace mnemo::theory {

const char* ToString(Verdict verdict) {
  switch (verdict) {
    case Verdict::kHolds:
      return "holds";
    case Verdict::kHoldsWithCorrection:
      return "holds-with-correction";
    case Verdict::kRefuted:
      return "refuted";
    case Verdict::kIllPosed:
      return "ill-posed";
  }
  return "unknown";
}

const char* ToString(Depth depth) {
  return depth == Depth::kDeep ? "deep" : "default";
}

Depth ParseDepth(std::string_view name, std::string_view field) {
  if (name == "default") return Depth::kDefault;
  if (name == "deep") return Depth::kDeep;
  ThrowInvalid(field, "unknown depth '" + std::string(name) + "' (valid: default, deep)");
}

namespace {
// JSON has no NaN or infinity; a witness side that is not finite is written as a string so that
// the ledger stays valid JSON and the fact is not hidden.
nlohmann::json Number(double x) {
  if (std::isfinite(x)) return x;
  return std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf");
}
}  // namespace

nlohmann::json Witness::ToJson() const {
  return {{"values", values},
          {"lhs", Number(lhs)},
          {"rhs", Number(rhs)},
          {"relation", relation},
          {"note", note}};
}

nlohmann::json ReadingReport::ToJson() const {
  return {{"name", name},
          {"verdict", ToString(verdict)},
          {"evidence", evidence},
          {"counterexample", counterexample ? counterexample->ToJson() : nlohmann::json(nullptr)}};
}

nlohmann::json ClaimReport::ToJson() const {
  nlohmann::json readings_json = nlohmann::json::array();
  for (const ReadingReport& r : readings) readings_json.push_back(r.ToJson());
  return {
      {"id", id},
      {"title", title},
      {"statement", statement},
      {"verdict", ToString(verdict)},
      {"evidence", evidence},
      {"counterexample", counterexample ? counterexample->ToJson() : nlohmann::json(nullptr)},
      {"corrected_statement",
       corrected_statement.empty() ? nlohmann::json(nullptr) : nlohmann::json(corrected_statement)},
      {"tests", tests},
      {"readings", readings_json}};
}

ClaimRegistration::ClaimRegistration(std::string id, ClaimChecker checker) {
  ClaimRegistry().emplace(std::move(id), std::move(checker));
}

}  // namespace mnemo::theory
