// The runner behind `mnemo experiment run`: every cell of a suite as its own `mnemo train`
// process, N at a time, into OUT/cells/<id>/ (the contract with `mnemo experiment report`):
//
//   OUT/suite.yaml             the suite file as first run (frozen: a later run of a suite whose
//                              cells differ is refused, naming the first difference)
//   OUT/manifest.json          ManifestJson(suite)
//   OUT/cells/<id>/            the `mnemo train` run directory, plus
//   OUT/cells/<id>/train.log   the stdout and stderr of every attempt, each after a header line
//   OUT/cells/<id>/cell.json   {"status": "done"|"running"|"failed", "wall_seconds": total over
//                              every attempt, "attempts": n, "exit_code": last} (atomic)
//
// A cell is finished when its cell.json says "done" (written only after `mnemo train` exited 0:
// the trainer's own files cannot tell, since PPO's last step is a multiple of its batch, not
// train.total_steps). Every other cell runs: a directory holding config.yaml continues with
// `mnemo train --resume` (from the newest valid checkpoint, exactly), any other starts afresh.
// A failed cell is retried by the next run (its failure is reported; the others go on).
//
// Stopping: when *options.stop becomes non-zero (the CLI's SIGINT/SIGTERM handler), every child
// gets SIGTERM (SIGKILL after stop_grace_seconds); their cells stay "running" and the next run
// resumes them from their checkpoints. A child that dies of SIGTERM/SIGINT/SIGHUP sent by anyone
// counts as interrupted too, not failed. Children get SIGTERM if the runner dies
// (PR_SET_PDEATHSIG), so no orphan keeps writing into a cell.
#pragma once

#include <csignal>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "experiments/suite.h"

namespace mnemo::experiments {

struct RunnerOptions {
  std::filesystem::path out_dir;  // required
  int jobs = 1;                   // cells at a time, >= 1
  // ECMAScript regular expression searched in each cell id ("" = every cell); it must select at
  // least one cell.
  std::string only;
  std::filesystem::path mnemo_binary;  // required: the `mnemo` executable the cells run
  std::ostream* progress = nullptr;    // the suite's progress display; nullptr = none
  bool tty = false;                    // rewrite one status line (\r) instead of printing lines
  double display_every_seconds = 1.0;  // status line refresh on a TTY
  const volatile std::sig_atomic_t* stop = nullptr;  // non-zero: stop the children and return
  double stop_grace_seconds = 10.0;  // SIGTERM → SIGKILL delay for the children, >= 0

  void Validate() const;  // InvalidArgument naming the field and the value
};

struct RunnerSummary {
  int selected = 0;      // cells --only kept
  int already_done = 0;  // finished before this run
  int done = 0;          // finished by this run
  int failed = 0;
  int interrupted = 0;   // stopped by options.stop (or a signal to the child)
  bool stopped = false;  // options.stop was seen
  std::vector<std::string> failed_ids;
};

// The cells whose id `only` matches (all when empty); InvalidArgument "--only: ..." for a bad
// expression or one that selects nothing.
std::vector<Cell> SelectCells(const std::vector<Cell>& cells, const std::string& only);

// The first column of `mnemo env list` (without the header); std::runtime_error when the binary
// cannot be run or fails.
std::set<std::string> ListEnvIds(const std::filesystem::path& mnemo_binary);

// cell.json.
struct CellRecord {
  std::string status;  // done | running | failed
  double wall_seconds = 0.0;
  int attempts = 0;
  std::optional<int> exit_code;  // 128 + signal for a child ended by a signal
};
std::optional<CellRecord> ReadCellRecord(const std::filesystem::path& path);
std::string CellRecordJson(const CellRecord& record);

// Writes `text` to `path` through a temporary in the same directory and a rename.
void WriteFileAtomically(const std::filesystem::path& path, const std::string& text);

// Runs the selected, unfinished cells of `suite` (suite_text: the file's text, frozen as
// OUT/suite.yaml; suite_origin names the file in messages). InvalidArgument for a refused
// output directory (another suite frozen in it, a non-empty directory that is no suite's) or an
// env id that `mnemo env list` does not know.
RunnerSummary RunSuite(const Suite& suite,
                       const std::string& suite_text,
                       const std::string& suite_origin,
                       const RunnerOptions& options);

}  // namespace mnemo::experiments
