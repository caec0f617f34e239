#include "experiments/runner.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <deque>
#include <fstream>
#include <map>
#include <ostream>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "core/errors.h"

namespace mnemo::experiments {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr const char* kSuiteFile = "suite.yaml";
constexpr const char* kManifestFile = "manifest.json";
constexpr const char* kCellFile = "cell.json";
constexpr const char* kLogFile = "train.log";

// The whole file; "" if it cannot be read (a missing manifest reads as "different").
std::string ReadTextOrEmpty(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

std::string Duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const auto s = static_cast<long long>(seconds + 0.5);
  if (s >= 3600) return fmt::format("{}h{:02}m", s / 3600, (s / 60) % 60);
  if (s >= 60) return fmt::format("{}m{:02}s", s / 60, s % 60);
  return fmt::format("{}s", s);
}

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buffer;
}

// The last non-empty line of a log (the failed run's message), at most 300 characters.
std::string LastLine(const fs::path& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line))
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  if (last.size() > 300) last = last.substr(0, 300) + "...";
  return last;
}

// Refuses an output directory that holds another suite, or that is not empty and holds no
// suite; returns whether the suite is frozen there already. Writes nothing.
bool CheckOutput(const Suite& suite, const std::string& suite_origin, const fs::path& out) {
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec))
    throw InvalidArgument(fmt::format("--out: {} exists and is not a directory", out.string()));
  const fs::path frozen_path = out / kSuiteFile;
  if (fs::exists(frozen_path, ec)) {
    const Suite frozen = ParseSuite(ReadTextOrEmpty(frozen_path), frozen_path.string());
    const std::string diff = DescribeDifference(frozen, frozen_path.string(), suite, suite_origin);
    if (!diff.empty())
      throw InvalidArgument(fmt::format(
          "--out: {} holds another suite ({}). A suite's output directory keeps the suite it was "
          "first run with: use a new --out for a changed suite, or continue the frozen one with "
          "`mnemo experiment run {} --out {}`",
          out.string(), diff, frozen_path.string(), out.string()));
    return true;
  }
  // Empty but for another runner's suite.yaml being written (the array tasks of a plan start
  // at once into one directory).
  if (fs::exists(out, ec))
    for (const fs::directory_entry& e : fs::directory_iterator(out, ec))
      if (e.path().filename().string().rfind(std::string(kSuiteFile) + ".tmp-", 0) != 0)
        throw InvalidArgument(
            fmt::format("--out: {} is not empty and holds no {} (not a suite's output directory)",
                        out.string(), kSuiteFile));
  return false;
}

// Freezes the suite (when new) and writes the manifest (when changed).
void WriteOutput(const Suite& suite,
                 const std::string& suite_text,
                 const fs::path& out,
                 bool frozen) {
  std::error_code ec;
  fs::create_directories(out / "cells", ec);
  if (ec)
    throw InvalidArgument(
        fmt::format("--out: cannot create {} ({})", (out / "cells").string(), ec.message()));
  if (!frozen) WriteFileAtomically(out / kSuiteFile, suite_text);
  const std::string manifest = ManifestJson(suite);
  if (ReadTextOrEmpty(out / kManifestFile) != manifest)
    WriteFileAtomically(out / kManifestFile, manifest);
}

struct Running {
  std::size_t cell = 0;  // index into the selected cells
  pid_t pid = -1;
  Clock::time_point start;
  CellRecord record;  // as written when it started
  bool resumed = false;
};

// Starts `mnemo train` for one cell, its output appended to train.log; returns the pid.
pid_t StartCell(const fs::path& binary, const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> argv_strings = {binary.string()};
  argv_strings.insert(argv_strings.end(), args.begin(), args.end());
  {
    std::ofstream header(log, std::ios::app);
    std::string command = "mnemo";
    for (const std::string& a : args) command += " " + a;
    header << fmt::format("# mnemo experiment run, {}: {}\n", UtcNow(), command);
  }
  std::vector<char*> argv;
  for (std::string& a : argv_strings) argv.push_back(a.data());
  argv.push_back(nullptr);
  const int log_fd = open(log.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  const int null_fd = open("/dev/null", O_RDONLY | O_CLOEXEC);
  if (log_fd < 0 || null_fd < 0) {
    if (log_fd >= 0) close(log_fd);
    if (null_fd >= 0) close(null_fd);
    throw std::runtime_error(
        fmt::format("cannot open {} ({})", log.string(), std::strerror(errno)));
  }
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid == 0) {
    // Only async-signal-safe calls from here on.
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(125);  // the runner died before prctl took effect
    dup2(null_fd, STDIN_FILENO);
    dup2(log_fd, STDOUT_FILENO);
    dup2(log_fd, STDERR_FILENO);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(log_fd);
  close(null_fd);
  if (pid < 0) throw std::runtime_error(fmt::format("fork failed ({})", std::strerror(errno)));
  return pid;
}

// The progress display: counts, ETA, and one line per event.
class Display {
 public:
  Display(const RunnerOptions& options, std::string suite) : options_(options), suite_(suite) {}

  void Event(const std::string& line) {
    if (!options_.progress) return;
    if (options_.tty) *options_.progress << "\r\x1b[K";
    *options_.progress << line << "\n";
    shown_.clear();
  }
  void Status(const std::string& line, bool force) {
    if (!options_.progress) return;
    const auto now = Clock::now();
    if (options_.tty) {
      if (!force && line == shown_ &&
          std::chrono::duration<double>(now - last_).count() < options_.display_every_seconds)
        return;
      *options_.progress << "\r\x1b[K" << line << std::flush;
    } else {
      // Plain lines: the counts after each event only (not every tick of the clock).
      if (!force || line == shown_) return;
      *options_.progress << line << "\n" << std::flush;
    }
    shown_ = line;
    last_ = now;
  }
  void End() {
    if (options_.progress && options_.tty && !shown_.empty()) *options_.progress << "\n";
    shown_.clear();
  }

 private:
  const RunnerOptions& options_;
  std::string suite_;
  std::string shown_;
  Clock::time_point last_ = Clock::now();
};

}  // namespace

void RunnerOptions::Validate() const {
  if (out_dir.empty()) ThrowInvalid("--out", "required (the suite's output directory)");
  if (jobs < 1) ThrowInvalid("--jobs", fmt::format("must be >= 1 (got {})", jobs));
  if (mnemo_binary.empty()) ThrowInvalid("--mnemo-binary", "required");
  std::error_code ec;
  if (!fs::is_regular_file(mnemo_binary, ec) || access(mnemo_binary.c_str(), X_OK) != 0)
    ThrowInvalid("--mnemo-binary",
                 fmt::format("not an executable file (got {})", mnemo_binary.string()));
  if (!(stop_grace_seconds >= 0) || !std::isfinite(stop_grace_seconds))
    ThrowInvalid("stop_grace_seconds",
                 fmt::format("must be finite and >= 0 (got {})", stop_grace_seconds));
  if (!(display_every_seconds > 0))
    ThrowInvalid("display_every_seconds",
                 fmt::format("must be > 0 (got {})", display_every_seconds));
}

std::vector<Cell> SelectCells(const std::vector<Cell>& cells, const std::string& only) {
  if (only.empty()) return cells;
  std::regex re;
  try {
    re = std::regex(only, std::regex::ECMAScript);
  } catch (const std::regex_error& e) {
    throw InvalidArgument(
        fmt::format("--only: not a regular expression (got {}: {})", only, e.what()));
  }
  std::vector<Cell> selected;
  for (const Cell& c : cells)
    if (std::regex_search(c.id, re)) selected.push_back(c);
  if (selected.empty())
    throw InvalidArgument(fmt::format(
        "--only: selects no cell (got {}); cell ids look like {}", only,
        cells.empty() ? std::string("td3+mnemo__Pendulum-v1__s123") : cells.front().id));
  return selected;
}

std::set<std::string> ListEnvIds(const fs::path& mnemo_binary) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  std::string exe = mnemo_binary.string(), env = "env", list = "list";
  char* argv[] = {exe.data(), env.data(), list.data(), nullptr};
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(fds[1], STDOUT_FILENO);
    const int null_fd = open("/dev/null", O_WRONLY);
    if (null_fd >= 0) dup2(null_fd, STDERR_FILENO);
    execv(argv[0], argv);
    _exit(127);
  }
  close(fds[1]);
  std::string text;
  char buffer[8192];
  for (ssize_t n; (n = read(fds[0], buffer, sizeof buffer)) != 0;) {
    if (n < 0) {
      if (errno == EINTR) continue;
      break;
    }
    text.append(buffer, static_cast<std::size_t>(n));
  }
  close(fds[0]);
  int status = 0;
  if (pid < 0) throw std::runtime_error("fork failed");
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error(
        fmt::format("`{} env list` failed: cannot check the suite's env ids", exe));
  std::set<std::string> ids;
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string id;
    if (words >> id) ids.insert(id);
  }
  return ids;
}

std::optional<CellRecord> ReadCellRecord(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return std::nullopt;
  // JSON is YAML's flow style: yaml-cpp reads it.
  try {
    const YAML::Node n = YAML::Load(ReadTextOrEmpty(path));
    CellRecord r;
    r.status = n["status"].as<std::string>();
    r.wall_seconds = n["wall_seconds"].as<double>();
    r.attempts = n["attempts"].as<int>();
    if (n["exit_code"] && !n["exit_code"].IsNull()) r.exit_code = n["exit_code"].as<int>();
    if (r.status != "done" && r.status != "running" && r.status != "failed")
      throw std::runtime_error("status " + r.status);
    return r;
  } catch (const std::exception& e) {
    // Written atomically by the runner: an unreadable one was edited by hand. The cell runs
    // again (resuming from its checkpoints), which is always safe.
    return CellRecord{"running", 0.0, 0, std::nullopt};
  }
}

std::string CellRecordJson(const CellRecord& r) {
  return fmt::format(
      "{{\"status\": {}, \"wall_seconds\": {}, \"attempts\": {}, \"exit_code\": {}}}\n",
      JsonString(r.status), r.wall_seconds, r.attempts,
      r.exit_code ? std::to_string(*r.exit_code) : std::string("null"));
}

void WriteFileAtomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + fmt::format(".tmp-{}", getpid());
  const int fd = open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  bool ok = fd >= 0;
  for (std::size_t done = 0; ok && done < text.size();) {
    const ssize_t w = write(fd, text.data() + done, text.size() - done);
    if (w < 0 && errno == EINTR) continue;
    ok = w > 0;
    if (ok) done += static_cast<std::size_t>(w);
  }
  if (fd >= 0) ok = (fsync(fd) == 0) && ok, ok = (close(fd) == 0) && ok;
  if (ok) ok = std::rename(tmp.c_str(), path.c_str()) == 0;
  if (!ok) {
    const std::string why = std::strerror(errno);
    std::error_code ec;
    fs::remove(tmp, ec);
    throw std::runtime_error(fmt::format("cannot write {} ({})", path.string(), why));
  }
}

RunnerSummary RunSuite(const Suite& suite,
                       const std::string& suite_text,
                       const std::string& suite_origin,
                       const RunnerOptions& options) {
  options.Validate();
  const std::vector<Cell> cells = SelectCells(SuiteCells(suite), options.only);
  const fs::path out = options.out_dir;
  const bool frozen = CheckOutput(suite, suite_origin, out);

  RunnerSummary summary;
  summary.selected = static_cast<int>(cells.size());
  std::vector<CellRecord> records(cells.size());
  std::deque<std::size_t> queue;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const auto r = ReadCellRecord(out / cells[i].dir / kCellFile);
    if (r) records[i] = *r;
    if (r && r->status == "done")
      ++summary.already_done;
    else
      queue.push_back(i);
  }
  Display display(options, suite.name);
  const std::string scope = options.only.empty()
                                ? fmt::format("{} cells", cells.size())
                                : fmt::format("{} cells selected by --only", cells.size());
  if (queue.empty()) {
    display.Event(fmt::format("suite {}: all {} are done; nothing to do ({})", suite.name, scope,
                              out.string()));
    return summary;
  }
  CheckEnvIds(suite, ListEnvIds(options.mnemo_binary), suite_origin,
              fmt::format("`{} env list`", options.mnemo_binary.string()));
  WriteOutput(suite, suite_text, out, frozen);
  display.Event(fmt::format("suite {}: {}, {} done, {} to run, {} at a time -> {}", suite.name,
                            scope, summary.already_done, queue.size(), options.jobs, out.string()));

  // Seconds per env step, per algorithm and overall, from the finished cells (all attempts).
  auto rates = [&]() {
    std::map<std::string, std::pair<double, double>> by_algo;  // seconds, steps
    std::pair<double, double> all{0, 0};
    for (std::size_t i = 0; i < cells.size(); ++i)
      if (records[i].status == "done" && records[i].wall_seconds > 0) {
        by_algo[cells[i].algo].first += records[i].wall_seconds;
        by_algo[cells[i].algo].second += static_cast<double>(cells[i].steps);
        all.first += records[i].wall_seconds;
        all.second += static_cast<double>(cells[i].steps);
      }
    return std::make_pair(by_algo, all);
  };

  std::vector<Running> running;
  const auto suite_start = Clock::now();
  auto status_line = [&]() {
    const auto [by_algo, all] = rates();
    std::string eta = "?";
    if (all.second > 0) {
      double remaining = 0.0;
      auto rate = [&](const std::string& algo) {
        const auto it = by_algo.find(algo);
        return it != by_algo.end() ? it->second.first / it->second.second : all.first / all.second;
      };
      for (const std::size_t i : queue)
        remaining += rate(cells[i].algo) * static_cast<double>(cells[i].steps);
      for (const Running& r : running) {
        const double elapsed = std::chrono::duration<double>(Clock::now() - r.start).count();
        remaining += std::max(
            0.0, rate(cells[r.cell].algo) * static_cast<double>(cells[r.cell].steps) - elapsed);
      }
      const std::size_t workers = std::min<std::size_t>(static_cast<std::size_t>(options.jobs),
                                                        queue.size() + running.size());
      eta = Duration(remaining / static_cast<double>(std::max<std::size_t>(workers, 1)));
    }
    const int done = summary.already_done + summary.done;
    return fmt::format("[{}] {}/{} done, {} running, {} queued, {} failed, elapsed {}, ETA {}",
                       suite.name, done, cells.size(), running.size(), queue.size(), summary.failed,
                       Duration(std::chrono::duration<double>(Clock::now() - suite_start).count()),
                       eta);
  };

  auto stop_requested = [&]() { return options.stop != nullptr && *options.stop != 0; };

  // Records the end of a child.
  auto finish = [&](Running& r, int status) {
    const Cell& c = cells[r.cell];
    const double wall = std::chrono::duration<double>(Clock::now() - r.start).count();
    CellRecord rec = r.record;
    rec.wall_seconds += wall;
    const fs::path dir = out / c.dir;
    if (WIFEXITED(status)) {
      rec.exit_code = WEXITSTATUS(status);
    } else if (WIFSIGNALED(status)) {
      rec.exit_code = 128 + WTERMSIG(status);
    }
    const bool by_signal = WIFSIGNALED(status);
    const int sig = by_signal ? WTERMSIG(status) : 0;
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
      rec.status = "done";
      ++summary.done;
      display.Event(fmt::format("done     {} ({} in {})", c.id,
                                rec.attempts > 1 ? "resumed" : "run", Duration(rec.wall_seconds)));
    } else if (by_signal && (sig == SIGTERM || sig == SIGINT || sig == SIGHUP)) {
      rec.status = "running";  // interrupted: the next run resumes it
      ++summary.interrupted;
      display.Event(fmt::format("stopped  {} (signal {}); the next run resumes it", c.id, sig));
    } else {
      rec.status = "failed";
      ++summary.failed;
      summary.failed_ids.push_back(c.id);
      display.Event(fmt::format(
          "FAILED   {} ({}): {}\n         log: {}", c.id,
          by_signal ? fmt::format("signal {}", sig) : fmt::format("exit {}", WEXITSTATUS(status)),
          LastLine(dir / kLogFile), (dir / kLogFile).string()));
    }
    records[r.cell] = rec;
    WriteFileAtomically(dir / kCellFile, CellRecordJson(rec));
  };

  while (!queue.empty() || !running.empty()) {
    if (stop_requested()) break;
    while (!queue.empty() && static_cast<int>(running.size()) < options.jobs) {
      const std::size_t i = queue.front();
      queue.pop_front();
      const Cell& c = cells[i];
      const fs::path dir = out / c.dir;
      std::error_code ec;
      fs::create_directories(dir, ec);
      if (ec)
        throw std::runtime_error(fmt::format("cannot create {} ({})", dir.string(), ec.message()));
      Running r;
      r.cell = i;
      r.resumed = fs::exists(dir / "config.yaml", ec);
      const std::vector<std::string> args =
          r.resumed ? std::vector<std::string>{"train", "--resume", dir.string()}
                    : TrainArguments(c, dir.string());
      r.record = records[i];
      r.record.status = "running";
      r.record.attempts += 1;
      WriteFileAtomically(dir / kCellFile, CellRecordJson(r.record));
      records[i] = r.record;
      r.start = Clock::now();
      r.pid = StartCell(options.mnemo_binary, args, dir / kLogFile);
      display.Event(fmt::format("{} {} (attempt {})", r.resumed ? "resume  " : "start   ", c.id,
                                r.record.attempts));
      running.push_back(r);
    }
    display.Status(status_line(), false);
    // Reap whatever ended; otherwise wait a little (a signal cuts the sleep short).
    bool reaped = false;
    for (std::size_t k = 0; k < running.size();) {
      int status = 0;
      const pid_t p = waitpid(running[k].pid, &status, WNOHANG);
      if (p == running[k].pid) {
        finish(running[k], status);
        running.erase(running.begin() + static_cast<std::ptrdiff_t>(k));
        reaped = true;
      } else {
        ++k;
      }
    }
    if (reaped)
      display.Status(status_line(), true);
    else
      usleep(50'000);
  }

  if (stop_requested()) {
    summary.stopped = true;
    for (const Running& r : running) kill(r.pid, SIGTERM);
    const auto deadline =
        Clock::now() + std::chrono::duration_cast<Clock::duration>(
                           std::chrono::duration<double>(options.stop_grace_seconds));
    while (!running.empty()) {
      for (std::size_t k = 0; k < running.size();) {
        int status = 0;
        const pid_t p = waitpid(running[k].pid, &status, WNOHANG);
        if (p == running[k].pid) {
          finish(running[k], status);
          running.erase(running.begin() + static_cast<std::ptrdiff_t>(k));
        } else {
          ++k;
        }
      }
      if (running.empty()) break;
      if (Clock::now() >= deadline)
        for (const Running& r : running) kill(r.pid, SIGKILL);
      usleep(20'000);
    }
    display.End();
    display.Event(fmt::format(
        "suite {}: stopped; {} cells interrupted, {} done, {} not started. Run the same command "
        "again to resume",
        suite.name, summary.interrupted, summary.already_done + summary.done, queue.size()));
    return summary;
  }
  display.End();
  const double total = std::chrono::duration<double>(Clock::now() - suite_start).count();
  if (summary.failed > 0) {
    std::string ids;
    for (const std::string& id : summary.failed_ids) ids += " " + id;
    display.Event(fmt::format(
        "suite {}: {} failed:{} (see their train.log; the next run retries them); {} of {} done "
        "in {}",
        suite.name, summary.failed, ids, summary.already_done + summary.done, cells.size(),
        Duration(total)));
  } else {
    display.Event(fmt::format("suite {}: all {} done ({} now) in {} -> {}", suite.name, scope,
                              summary.done, Duration(total), out.string()));
  }
  return summary;
}

}  // namespace mnemo::experiments
