// What each ledger id of `mnemo audit` refers to in the paper, and the spellings `--claim` accepts.
#pragma once

#include <string>
#include <vector>

namespace mnemo::audit {

// One line: the kind of statement (lemma, theorem, assumption, ...) and where it is, e.g.
// "Lemma B.1 (App. B): exact variance factor under correlation". Empty for an id not in the table.
std::string ClaimDescription(const std::string& id);

// The ledger id that `word` names: matched ignoring case, dots and parentheses, so "B5", "B.5",
// "(B5)" and "b5" all name B5, and "B1", "b.1" name B.1. Throws mnemo::InvalidArgument
// "--claim: unknown claim id 'nope' (valid: B.1, ..., B5)" otherwise.
std::string CanonicalClaimId(const std::string& word, const std::vector<std::string>& ledger);

}  // namespace mnemo::audit
