// The oracle's operations: a table from op name to handler (docs/oracle.md lists each op's fields).
//
// A handler reads its fields from the request (json_io.h readers), calls the reference operator
// and returns the response fields as a JSON object, in the documented order. It throws
// mnemo::InvalidArgument on bad input; HandleLine (oracle.h) turns that into ok:false.
#pragma once

#include <span>
#include <string>
#include <string_view>

#include "cli/oracle/json_io.h"

namespace mnemo::oracle {

using Handler = Json (*)(const Json& request);

struct Op {
  std::string_view name;     ///< the request's "op"
  std::string_view fields;   ///< one-line summary of the request fields, for --help
  std::string_view returns;  ///< one-line summary of the response fields, for --help
  Handler handler;
};

// Which implementation answers the requests: the reference operators of reference/ (double, the
// contract's numbers; the default), or the project's batched float32 kernels of agents/mnemo
// (`mnemo oracle --backend fast`, cli/oracle/fast_ops.h), which implement a subset of the ops at
// float tolerances and say which in their `ops` answer.
enum class Backend { kReference, kFast };

// Every op of the reference backend, in the order of docs/oracle.md.
std::span<const Op> Ops();
// The table of `backend` (the fast one: FastOps()). Defined in fast_ops.cc, so that a program that
// uses the reference table only (the Python module) does not link the agents' kernels.
std::span<const Op> Ops(Backend backend);

// The op named `name` (of the reference backend, or of `backend`), or nullptr.
const Op* FindOp(std::string_view name);
const Op* FindOp(std::string_view name, Backend backend);

// "similarity, retrieve, ..." (for the unknown-op error), of the reference backend or `backend`.
std::string OpNames();
std::string OpNames(Backend backend);

}  // namespace mnemo::oracle
