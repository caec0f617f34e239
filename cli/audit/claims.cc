#include "cli/audit/claims.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <map>

#include "core/errors.h"

namespace mnemo::audit {
namespace {

// The titles of the checkers in theory/claim_*.cc, with the kind of statement made explicit.
const std::map<std::string, std::string>& Descriptions() {
  static const std::map<std::string, std::string> table = {
      {"B.1", "Lemma B.1 (App. B): exact variance factor under correlation"},
      {"B.2", "Lemma B.2 (App. B): second moment of the fused direction"},
      {"B.3", "Theorem B.3 (App. B): convergence to a noise/bias neighborhood"},
      {"B.4", "Lemma B.4 (App. B): one-step policy improvement lower bound (deterministic policy)"},
      {"C.1",
       "Lemma C.1 (App. C): M_pi contracts with gamma_M = 1/(1+lambda) up to the "
       "retrieval error"},
      {"C.2", "Lemma C.2 (App. C): Phi_eta = (1-eta)T + eta M_pi is a pseudo-contraction"},
      {"C.3",
       "Theorem C.3 (App. C): pi_{t+1} = Phi_{eta_t} pi_t converges to the fixed point "
       "pi* of T"},
      {"fixed-point",
       "Abstract: the Wasserstein-KL operator is a pseudo-contraction preserving "
       "pi*"},
      {"E", "App. E: Mnemo-G is not reproducible by any (linear) Adam-style momentum"},
      {"eq15-closed-form",
       "Eq. 15 (Sec. 4.2, App. C): closed-form alignment updates for diagonal "
       "Gaussians"},
      {"eq17", "Eq. 17 (Sec. 4.2): the clipped PPO surrogate with the memory anchor"},
      {"alg3-fusion", "Alg. 3 lines 16-32: the Sinkhorn fusion computes the alignment of eq. 15"},
      {"fusion-forms", "Eq. 9-10, App. B's d_t and App. E's eq. 45: one fusion rule or three?"},
      {"B5",
       "Assumption (B5), not a lemma: transport-entropy control W2^2 <= c_TE KL for "
       "diagonal Gaussians (also accepted: B.5)"},
  };
  return table;
}

std::string Key(const std::string& word) {
  std::string key;
  for (char c : word)
    if (c != '.' && c != '(' && c != ')')
      key += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return key;
}

}  // namespace

std::string ClaimDescription(const std::string& id) {
  const auto it = Descriptions().find(id);
  return it == Descriptions().end() ? "" : it->second;
}

std::string CanonicalClaimId(const std::string& word, const std::vector<std::string>& ledger) {
  std::vector<std::string> matches;
  for (const std::string& id : ledger)
    if (id == word || (!Key(word).empty() && Key(id) == Key(word))) matches.push_back(id);
  if (matches.size() == 1) return matches.front();
  if (std::find(matches.begin(), matches.end(), word) != matches.end()) return word;
  ThrowInvalid("--claim", fmt::format("{} claim id '{}' (valid: {}; case, dots and parentheses are "
                                      "ignored: B5 = B.5, b1 = B.1)",
                                      matches.empty() ? "unknown" : "ambiguous", word,
                                      fmt::join(ledger, ", ")));
}

}  // namespace mnemo::audit
