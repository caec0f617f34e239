// The backend tables of cli/oracle/fast_ops.cc for the libFuzzer build only: every backend is the
// reference one. The fuzzer's clang build then needs core/, reference/ and the oracle's request
// path, not agents/ (and the environments it pulls in): minutes instead of an hour on two cores.
// The fast backend is still run on the corpus by oracle_corpus_replay, which links the real table.
#include <span>
#include <string>
#include <string_view>

#include "cli/oracle/ops.h"

namespace mnemo::oracle {

std::span<const Op> Ops(Backend /*backend*/) {
  return Ops();
}

const Op* FindOp(std::string_view name, Backend /*backend*/) {
  return FindOp(name);
}

std::string OpNames(Backend /*backend*/) {
  return OpNames();
}

}  // namespace mnemo::oracle
