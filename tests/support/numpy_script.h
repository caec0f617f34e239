// Cross-checks against numpy: runs a short Python script with $MNEMO_POT_PYTHON (ctest sets it to
// Debian's /usr/bin/python3; tests/CMakeLists.txt) and returns the lines it wrote to the file named
// by its argv[1]. Use:
//   const NumpyScriptRun run = RunNumpyScript(kScript, "mpe_reset");
//   if (!run.skip.empty()) MNEMO_SKIP_OR_FAIL(run.skip);   // no interpreter, or no numpy
//   ASSERT_TRUE(run.error.empty()) << run.error;            // the script itself failed
//   ... run.lines ...
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace mnemo::testing {

struct NumpyScriptRun {
  std::string skip;   // why the check cannot run here (empty when it ran)
  std::string error;  // the command that failed (empty on success)
  std::vector<std::string> lines;
};

// `tag` names the scratch directory (unique per test and process).
inline NumpyScriptRun RunNumpyScript(const std::string& script_text, const std::string& tag) {
  NumpyScriptRun run;
  const char* python = std::getenv("MNEMO_POT_PYTHON");
  if (python == nullptr || std::string(python).empty()) {
    run.skip = "MNEMO_POT_PYTHON is not set (ctest sets it to /usr/bin/python3 when found)";
    return run;
  }
  const std::string probe = "'" + std::string(python) + "' -c 'import numpy' >/dev/null 2>&1";
  if (std::system(probe.c_str()) != 0) {
    run.skip =
        "`import numpy` fails under " + std::string(python) + " (install Debian's python3-numpy)";
    return run;
  }
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("mnemo_" + tag + "_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path script = dir / "script.py", out = dir / "out.txt";
  std::ofstream(script) << script_text;
  const std::string command =
      "'" + std::string(python) + "' '" + script.string() + "' '" + out.string() + "'";
  if (std::system(command.c_str()) != 0) {
    run.error = "failed: " + command;
  } else {
    std::ifstream in(out);
    for (std::string line; std::getline(in, line);) run.lines.push_back(line);
  }
  fs::remove_all(dir);
  return run;
}

}  // namespace mnemo::testing
