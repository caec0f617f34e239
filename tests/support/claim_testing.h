// Helpers shared by the claim tests (tests/theory/claim_*_test.cc): run one claim of the audit
// ledger and check that the test files a report cites exist.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <string>

#include "theory/audit.h"

namespace mnemo::testing {

// The repository root (the files a ClaimReport lists under `tests` are relative to it).
inline const std::filesystem::path& RepoRoot() {
  static const std::filesystem::path root =
      std::filesystem::path(__FILE__).parent_path().parent_path().parent_path();
  return root;
}

// The report of claim `id` alone, audited with `seed`; expects the run to have no failures.
inline theory::ClaimReport RunSingleClaim(const std::string& id,
                                          std::uint64_t seed = theory::AuditContext{}.seed) {
  theory::AuditContext context;
  context.seed = seed;
  const theory::AuditRun run = theory::RunAudit(context, {id});
  EXPECT_TRUE(run.failures.empty());
  EXPECT_EQ(run.reports.size(), 1u);
  return run.reports.at(0);
}

}  // namespace mnemo::testing
