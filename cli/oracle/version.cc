// MnemoVersion (oracle.h) in a file of its own: ops.cc's `ops` answer needs it, and a program that
// links only the reference table (the Python module) must not pull in oracle.cc, whose HandleLine
// reaches the fast backend's table and through it the agents' kernels.
#include "cli/oracle/oracle.h"

#ifndef MNEMO_VERSION
#define MNEMO_VERSION "unknown"
#endif

namespace mnemo::oracle {

std::string_view MnemoVersion() {
  return MNEMO_VERSION;
}

}  // namespace mnemo::oracle
