// `mnemo audit --emit-witnesses DIR` (docs/audit-witnesses.md): for every refuted or corrected
// claim of the ledger, a short self-contained Python script (numpy and the standard library's
// `fractions` only) that rebuilds the counterexample from the ledger's numbers, recomputes both
// sides of the violated inequality (and of the corrected statement at the same witness), prints the
// comparison and exits non-zero if the violation does not reproduce.
//
// The scripts are generated from the ledger JSON: each embeds the counterexample's `values`, `lhs`,
// `rhs` and `relation` verbatim; the generator holds one Python function per witness KIND (closed-
// form Gaussian W2 vs KL, exact rational variance ratio, ...) and never a witness number. A reading
// whose kind has no template is listed as "no portable witness: <reason>", never skipped silently.
// The kinds live in witnesses.cc and witnesses_{appendix_b,appendix_c,fusion}.cc
// (witnesses_kinds.h).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace mnemo::audit {

struct WitnessScript {
  std::string claim;  // ledger id, e.g. "B.1"
  std::string file;   // e.g. "B_1.py"
  std::string text;   // the script
  int checks = 0;     // inequalities it checks (violations and corrected statements)
};

struct WitnessSet {
  std::vector<WitnessScript> scripts;
  // One line per refuted/corrected claim, and per reading of a covered claim that has no
  // template: "B.1: B_1.py (3 checks)" or "C.1: no portable witness: <reason>".
  std::vector<std::string> index;
};

// The scripts for the ledger `ledger` (theory::LedgerJson's format). Deterministic: the same ledger
// gives the same bytes.
WitnessSet GenerateWitnesses(const nlohmann::json& ledger);

// Throws mnemo::InvalidArgument naming "--emit-witnesses" unless `dir` is a directory or a new
// path in an existing directory (checked before the audit runs).
void CheckWitnessDir(const std::string& dir);

// Writes every script and DIR/index.txt (the index lines) into `dir`, created if missing (its
// parent must exist), each file atomically. Throws mnemo::InvalidArgument naming
// "--emit-witnesses" for a path that is not a directory, cli::FileError for a failed write.
void WriteWitnesses(const std::string& dir, const WitnessSet& set);

}  // namespace mnemo::audit
