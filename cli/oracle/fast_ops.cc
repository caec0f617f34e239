#include "cli/oracle/fast_ops.h"

#include <array>
#include <string>

#include "cli/oracle/oracle.h"

namespace mnemo::oracle {
namespace {

Json ListFastOps(const Json& /*request*/);

constexpr std::array kFastOps = {
    Op{"ops", "(none)", "ops version mnemo_version backend", ListFastOps},
};

Json ListFastOps(const Json& /*request*/) {
  Json names = Json::array();
  for (const Op& op : kFastOps) names.push_back(std::string(op.name));
  Json response = Json::object();
  response["ops"] = std::move(names);
  response["version"] = std::string(kProtocolVersion);
  response["mnemo_version"] = std::string(MnemoVersion());
  response["backend"] = "fast";
  return response;
}

}  // namespace

std::span<const Op> FastOps() {
  return kFastOps;
}

std::span<const Op> Ops(Backend backend) {
  return backend == Backend::kFast ? FastOps() : Ops();
}

const Op* FindOp(std::string_view name, Backend backend) {
  for (const Op& op : Ops(backend))
    if (op.name == name) return &op;
  return nullptr;
}

std::string OpNames(Backend backend) {
  std::string names;
  for (const Op& op : Ops(backend)) {
    if (!names.empty()) names += ", ";
    names += op.name;
  }
  return names;
}

}  // namespace mnemo::oracle
