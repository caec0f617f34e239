// `mnemo experiment plan`: the same cells as `mnemo experiment run`, for a scheduler, each as
// `mnemo experiment run SUITE --out OUT --only '^<id>$' --jobs 1` (which skips a finished cell
// and resumes an interrupted one by itself, so a resubmitted task continues where it stopped).
//
//   slurm:    a job-array script, one array task per cell (CELLS[i] = the cell of task i, each
//             with its own resources in a comment). Slurm takes one resource request per array
//             job: the #SBATCH header asks for the largest cell's cpus, mem and time, and, when the
//             cells differ, the script lists one `sbatch --array=<indices> <resources>` line per
//             group of equal requests (command-line options override #SBATCH). --requeue, and
//             --signal=B:USR1@<s>: before the time limit the task stops its cell (the cell keeps
//             its checkpoints) and requeues itself, so the cell resumes in the next allocation.
//   parallel: a GNU parallel job list, one command line per cell (`parallel -j N < jobs.txt`).
#pragma once

#include <string>
#include <vector>

#include "experiments/suite.h"

namespace mnemo::experiments {

struct PlanOptions {
  std::string suite_path;    // as the tasks will see it (absolute: they run elsewhere)
  std::string out_dir;       // likewise
  std::string mnemo_binary;  // likewise
  // Seconds before the time limit at which a Slurm task stops its cell and requeues (>= 1).
  int requeue_margin_seconds = 300;

  void Validate() const;  // InvalidArgument naming the field and the value
};

// '...' with every ' written as '\'' (POSIX sh).
std::string ShellQuote(const std::string& text);
// "^<id with regex metacharacters escaped>$": selects exactly that cell (ids contain '+' and '.').
std::string ExactIdRegex(const std::string& id);
// The command that runs one cell (quoted for sh).
std::string CellCommand(const PlanOptions& options, const Cell& cell);

// Slurm's --time in seconds ([D-]HH:MM:SS, MM:SS, minutes, D-HH, D-HH:MM) and --mem in MiB
// (no suffix = MiB, K, M, G, T); InvalidArgument for text that is neither.
long long SlurmTimeSeconds(const std::string& time);
long long SlurmMemMiB(const std::string& mem);

std::string PlanSlurm(const Suite& suite,
                      const std::vector<Cell>& cells,
                      const PlanOptions& options);
std::string PlanParallel(const std::vector<Cell>& cells, const PlanOptions& options);

}  // namespace mnemo::experiments
