// The audit's plumbing: every ledger id has exactly one checker, bad ids and depths are refused
// with a clear error.
#include "theory/audit.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "core/errors.h"

namespace mnemo::theory {
namespace {

TEST(Audit, EveryLedgerIdHasExactlyOneChecker) {
  const std::vector<std::string> registered = RegisteredClaims();
  for (const std::string& id : LedgerOrder())
    EXPECT_TRUE(std::find(registered.begin(), registered.end(), id) != registered.end())
        << "no checker registered for " << id;
  for (const std::string& id : registered)
    EXPECT_TRUE(std::find(LedgerOrder().begin(), LedgerOrder().end(), id) != LedgerOrder().end())
        << "checker registered under an id that is not in the ledger: " << id;
}

TEST(Audit, UnknownClaimIdIsRefusedListingTheValidOnes) {
  try {
    RunAudit(AuditContext{}, {"B.9"});
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("claim: unknown claim id 'B.9'"), std::string::npos) << what;
    EXPECT_NE(what.find("fusion-forms"), std::string::npos) << what;
  }
}

TEST(Audit, UnknownDepthIsRefused) {
  EXPECT_EQ(ParseDepth("default"), Depth::kDefault);
  EXPECT_EQ(ParseDepth("deep"), Depth::kDeep);
  EXPECT_THROW(ParseDepth("shallow"), InvalidArgument);
}

}  // namespace
}  // namespace mnemo::theory
