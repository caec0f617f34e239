#include "envs/mpe/multi_agent_registry.h"

#include "core/errors.h"
#include "envs/mpe/simple_spread.h"

namespace mnemo::envs {

std::vector<std::string> MultiAgentIds() {
  return {"mpe/simple_spread", "mpe/simple_spread_v3"};
}

bool IsMultiAgentId(const std::string& id) {
  for (const std::string& known : MultiAgentIds())
    if (known == id) return true;
  return false;
}

std::unique_ptr<MultiAgentEnv> MakeMultiAgent(const std::string& id, const Options& options) {
  if (id == "mpe/simple_spread" || id == "mpe/simple_spread_v3") {
    SimpleSpreadOptions spread = id == "mpe/simple_spread"
                                     ? SimpleSpreadOptions::MappoDefaults()
                                     : SimpleSpreadOptions::PettingZooV3Defaults();
    OptionReader reader(options, id);
    spread.Read(reader);
    reader.Finish();
    return std::make_unique<SimpleSpread>(spread);
  }
  std::string known;
  for (const std::string& k : MultiAgentIds()) known += (known.empty() ? "" : ", ") + k;
  ThrowInvalid("multi-agent env id", "unknown '" + id + "' (known: " + known + ")");
}

}  // namespace mnemo::envs
