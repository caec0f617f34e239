// `mnemo oracle --backend fast`: the oracle's ops answered by the project's batched float32
// kernels of agents/mnemo instead of reference/, so that the conformance harness
// (`mnemo oracle conform`, conform.h) can check them against the reference at float tolerances.
// The table holds only the ops those kernels implement, plus `ops` (which names them); every
// other op is answered as unknown to this backend.
#pragma once

#include <span>

#include "cli/oracle/ops.h"

namespace mnemo::oracle {

std::span<const Op> FastOps();

}  // namespace mnemo::oracle
