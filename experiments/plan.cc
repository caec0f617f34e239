#include "experiments/plan.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <regex>
#include <tuple>

#include "core/errors.h"

namespace mnemo::experiments {
namespace {

std::string DescribeResources(const Resources& r) {
  return fmt::format("cpus={} mem={} time={}", r.cpus, r.mem, r.time);
}

// "0-3,7,9-10": Slurm's --array syntax for ascending indices.
std::string IndexRanges(const std::vector<std::size_t>& indices) {
  std::string out;
  for (std::size_t k = 0; k < indices.size();) {
    std::size_t end = k;
    while (end + 1 < indices.size() && indices[end + 1] == indices[end] + 1) ++end;
    out += (out.empty() ? "" : ",") + std::to_string(indices[k]);
    if (end > k) out += "-" + std::to_string(indices[end]);
    k = end + 1;
  }
  return out;
}

}  // namespace

void PlanOptions::Validate() const {
  for (const auto& [field, value] :
       {std::pair<const char*, const std::string*>{"SUITE", &suite_path},
        {"--out", &out_dir},
        {"--mnemo-binary", &mnemo_binary}}) {
    if (value->empty()) ThrowInvalid(field, "required");
    if ((*value)[0] != '/')
      ThrowInvalid(field, fmt::format("must be an absolute path (got {})", *value));
  }
  if (requeue_margin_seconds < 1)
    ThrowInvalid("--requeue-margin",
                 fmt::format("must be >= 1 second (got {})", requeue_margin_seconds));
}

std::string ShellQuote(const std::string& text) {
  std::string out = "'";
  for (const char c : text) {
    if (c == '\'')
      out += "'\\''";
    else
      out += c;
  }
  return out + "'";
}

std::string ExactIdRegex(const std::string& id) {
  static const std::string meta = R"(\^$.|?*+()[]{})";  // ECMAScript's, outside brackets
  std::string out = "^";
  for (const char c : id) {
    if (meta.find(c) != std::string::npos) out += '\\';
    out += c;
  }
  return out + "$";
}

std::string CellCommand(const PlanOptions& options, const Cell& cell) {
  return fmt::format("{} experiment run {} --out {} --only {} --jobs 1",
                     ShellQuote(options.mnemo_binary), ShellQuote(options.suite_path),
                     ShellQuote(options.out_dir), ShellQuote(ExactIdRegex(cell.id)));
}

long long SlurmTimeSeconds(const std::string& time) {
  static const std::regex re(R"(^(?:([0-9]+)-)?([0-9]+)(?::([0-9]{2}))?(?::([0-9]{2}))?$)");
  std::smatch m;
  if (!std::regex_match(time, m, re))
    ThrowInvalid("resources.time", fmt::format("not a Slurm time (got {})", time));
  const bool has_days = m[1].matched;
  const long long a = std::stoll(m[2].str());
  const long long b = m[3].matched ? std::stoll(m[3].str()) : -1;
  const long long c = m[4].matched ? std::stoll(m[4].str()) : -1;
  if (has_days) {  // D-HH, D-HH:MM, D-HH:MM:SS
    const long long days = std::stoll(m[1].str());
    return days * 86400 + a * 3600 + std::max(b, 0LL) * 60 + std::max(c, 0LL);
  }
  if (b < 0) return a * 60;      // minutes
  if (c < 0) return a * 60 + b;  // MM:SS
  return a * 3600 + b * 60 + c;  // HH:MM:SS
}

long long SlurmMemMiB(const std::string& mem) {
  static const std::regex re(R"(^([0-9]+)([KMGT]?)$)");
  std::smatch m;
  if (!std::regex_match(mem, m, re))
    ThrowInvalid("resources.mem", fmt::format("not a Slurm size (got {})", mem));
  const long long v = std::stoll(m[1].str());
  const std::string unit = m[2].str();
  if (unit == "K") return (v + 1023) / 1024;
  if (unit == "G") return v * 1024;
  if (unit == "T") return v * 1024 * 1024;
  return v;  // M or none
}

std::string PlanSlurm(const Suite& suite,
                      const std::vector<Cell>& cells,
                      const PlanOptions& options) {
  options.Validate();
  MNEMO_CHECK(!cells.empty());
  // The largest request of any cell, for the header.
  int cpus = 0;
  long long mem = 0, time = 0;
  std::string mem_text, time_text;
  // Cells grouped by equal requests (in the order the groups first appear).
  std::vector<std::pair<std::string, std::vector<std::size_t>>> groups;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const Resources& r = cells[i].resources;
    cpus = std::max(cpus, r.cpus);
    if (const long long m = SlurmMemMiB(r.mem); m > mem) mem = m, mem_text = r.mem;
    if (const long long t = SlurmTimeSeconds(r.time); t > time) time = t, time_text = r.time;
    const std::string key =
        fmt::format("--cpus-per-task={} --mem={} --time={}", r.cpus, r.mem, r.time);
    auto it =
        std::find_if(groups.begin(), groups.end(), [&](const auto& g) { return g.first == key; });
    if (it == groups.end()) {
      groups.push_back({key, {}});
      it = groups.end() - 1;
    }
    it->second.push_back(i);
  }
  std::string s;
  s += "#!/bin/bash\n";
  s += fmt::format("# Slurm job array for the Mnemo suite \"{}\": {} cells, one array task each\n",
                   suite.name, cells.size());
  s += "# (written by `mnemo experiment plan --emit slurm`). Submit with `sbatch <this file>`.\n";
  s +=
      "# Each task runs `mnemo experiment run ... --only '^<cell>$'`: a finished cell returns at\n";
  s += "# once, an interrupted one resumes from its checkpoints, so submitting again after a\n";
  s += "# failure, a cancel or a time-out is always safe. Before its time limit a task stops its\n";
  s += "# cell and requeues itself (--signal, --requeue).\n";
  if (groups.size() > 1) {
    s += "# The cells ask for different resources; Slurm takes one request per array job, so the\n";
    s += "# header below asks for the largest. For exact requests submit the groups instead:\n";
    for (const auto& [key, indices] : groups) {
      s += fmt::format("#   sbatch --array={} {} <this file>\n", IndexRanges(indices), key);
    }
  }
  s += fmt::format("#SBATCH --job-name=mnemo-{}\n", suite.name);
  s += fmt::format("#SBATCH --array=0-{}\n", cells.size() - 1);
  s += "#SBATCH --ntasks=1\n";
  s += fmt::format("#SBATCH --cpus-per-task={}\n", cpus);
  s += fmt::format("#SBATCH --mem={}\n", mem_text);
  s += fmt::format("#SBATCH --time={}\n", time_text);
  s += "#SBATCH --requeue\n";
  s += "#SBATCH --open-mode=append\n";
  s += "#SBATCH --output=mnemo-%x-%A_%a.out\n";
  s += fmt::format("#SBATCH --signal=B:USR1@{}\n", options.requeue_margin_seconds);
  s += "set -u\n";
  s += fmt::format("MNEMO={}\n", ShellQuote(options.mnemo_binary));
  s += fmt::format("SUITE={}\n", ShellQuote(options.suite_path));
  s += fmt::format("OUT={}\n", ShellQuote(options.out_dir));
  s += "declare -a CELLS ONLY\n";
  for (std::size_t i = 0; i < cells.size(); ++i) {
    s += fmt::format("CELLS[{}]={} ONLY[{}]={}  # {}\n", i, ShellQuote(cells[i].id), i,
                     ShellQuote(ExactIdRegex(cells[i].id)), DescribeResources(cells[i].resources));
  }
  s += "TASK=${SLURM_ARRAY_TASK_ID:?run this script with sbatch (an array task)}\n";
  s += "CELL=${CELLS[$TASK]:?no cell for array task $TASK}\n";
  s += "echo \"mnemo: array task $TASK: cell $CELL\"\n";
  s += "\"$MNEMO\" experiment run \"$SUITE\" --out \"$OUT\" --only \"${ONLY[$TASK]}\" --jobs 1 &\n";
  s += "RUNNER=$!\n";
  s += "# Near the time limit: stop the cell (it keeps its checkpoints) and requeue this task.\n";
  s += "trap 'kill -TERM \"$RUNNER\"; wait \"$RUNNER\"; "
       "scontrol requeue \"${SLURM_ARRAY_JOB_ID}_${TASK}\"; exit 0' USR1\n";
  s += "wait \"$RUNNER\"\n";
  return s;
}

std::string PlanParallel(const std::vector<Cell>& cells, const PlanOptions& options) {
  options.Validate();
  std::string s;
  for (const Cell& c : cells) s += CellCommand(options, c) + "\n";
  return s;
}

}  // namespace mnemo::experiments
