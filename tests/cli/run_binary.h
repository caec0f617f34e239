// Running the real `mnemo` binary from a test: argv without a shell, optional stdin, stdout
// redirection, working directory and environment, a timeout after which the process group is
// killed, and the exit status, signal, stdout and stderr kept apart.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "tests/support/testing.h"

extern char** environ;

namespace mnemo::clitest {

inline std::string MnemoBinary() {
  std::string path = MNEMO_BINARY_DIR;
  path += "/cli/mnemo";
  return path;
}

struct RunOptions {
  std::string stdin_data;   // written to the child's stdin (a pipe), then closed
  std::string stdin_path;   // instead: this file is the child's stdin
  std::string stdout_path;  // the child's stdout goes to this file (opened O_WRONLY) instead
  std::string cwd;          // working directory ("" = ours)
  std::map<std::string, std::string> set_env;
  std::vector<std::string> unset_env;
  double timeout_seconds = 10.0;
  int timeout_signal = SIGKILL;  // sent to the process group on timeout (SIGKILL 2 s later)
  // Polled every 20 ms while the child runs: the first time it returns true, interrupt_signal goes
  // to the process group (an interruption at a moment the test observed, not after a guessed
  // delay).
  std::function<bool()> interrupt_when;
  int interrupt_signal = SIGTERM;

  // Chainable setters: RunOptions().Timeout(5).Cwd(dir).
  RunOptions& Timeout(double seconds) {
    timeout_seconds = seconds;
    return *this;
  }
  RunOptions& Cwd(const std::string& dir) {
    cwd = dir;
    return *this;
  }
  RunOptions& Env(const std::string& name, const std::string& value) {
    set_env[name] = value;
    return *this;
  }
  RunOptions& Unset(const std::string& name) {
    unset_env.push_back(name);
    return *this;
  }
  RunOptions& StdinFile(const std::string& path) {
    stdin_path = path;
    return *this;
  }
};

struct RunResult {
  int exit_code = -1;  // when the process exited
  int signal = 0;      // when a signal ended it
  bool timed_out = false;
  bool interrupted = false;  // interrupt_when fired and interrupt_signal was sent
  bool started = false;
  std::string out, err;
  double seconds = 0.0;

  bool Exited() const { return started && !timed_out && signal == 0; }
  // For failure messages.
  std::string Describe() const {
    std::string s = timed_out     ? "timed out"
                    : signal != 0 ? "signal " + std::to_string(signal)
                                  : "exit " + std::to_string(exit_code);
    return s + "\n--- stdout ---\n" + out.substr(0, 4000) + "\n--- stderr ---\n" +
           err.substr(0, 4000);
  }
};

inline RunResult RunBinary(const std::string& exe,
                           const std::vector<std::string>& args,
                           const RunOptions& options = {}) {
  RunResult result;
  // Everything the child needs is built before fork (only async-signal-safe calls after it).
  std::vector<std::string> argv_strings = {exe};
  argv_strings.insert(argv_strings.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_strings) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_strings;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry = *e;
    const std::string name = entry.substr(0, entry.find('='));
    bool drop = options.set_env.count(name) > 0;
    for (const std::string& u : options.unset_env) drop |= (u == name);
    if (!drop) env_strings.push_back(entry);
  }
  for (const auto& [name, value] : options.set_env) env_strings.push_back(name + "=" + value);
  std::vector<char*> envp;
  for (std::string& e : env_strings) envp.push_back(e.data());
  envp.push_back(nullptr);

  int in_pipe[2], out_pipe[2], err_pipe[2];
  if (pipe2(in_pipe, O_CLOEXEC) != 0 || pipe2(out_pipe, O_CLOEXEC) != 0 ||
      pipe2(err_pipe, O_CLOEXEC) != 0)
    return result;
  int stdin_fd = -1, stdout_fd = -1;
  if (!options.stdin_path.empty())
    stdin_fd = open(options.stdin_path.c_str(), O_RDONLY | O_CLOEXEC);
  if (!options.stdout_path.empty())
    stdout_fd = open(options.stdout_path.c_str(), O_WRONLY | O_CLOEXEC);

  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    dup2(stdin_fd >= 0 ? stdin_fd : in_pipe[0], STDIN_FILENO);
    dup2(stdout_fd >= 0 ? stdout_fd : out_pipe[1], STDOUT_FILENO);
    dup2(err_pipe[1], STDERR_FILENO);
    if (!options.cwd.empty() && chdir(options.cwd.c_str()) != 0) _exit(126);
    execve(argv[0], argv.data(), envp.data());
    _exit(127);
  }
  close(in_pipe[0]);
  close(out_pipe[1]);
  close(err_pipe[1]);
  if (stdin_fd >= 0) close(stdin_fd);
  if (stdout_fd >= 0) close(stdout_fd);
  if (pid < 0) {
    close(in_pipe[1]);
    close(out_pipe[0]);
    close(err_pipe[0]);
    return result;
  }
  result.started = true;
  setpgid(pid, pid);

  int in_fd = in_pipe[1];
  std::size_t written = 0;
  if (options.stdin_data.empty()) {
    close(in_fd);
    in_fd = -1;
  } else {
    fcntl(in_fd, F_SETFL, O_NONBLOCK);
  }
  int open_outputs = 2;
  const auto deadline = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                    std::chrono::duration<double>(options.timeout_seconds));
  std::string* sinks[2] = {&result.out, &result.err};
  int fds[2] = {out_pipe[0], err_pipe[0]};
  while (open_outputs > 0 || in_fd >= 0) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) {
      result.timed_out = true;
      break;
    }
    pollfd pfds[3];
    int n = 0;
    int index_of[3];
    for (int i = 0; i < 2; ++i)
      if (fds[i] >= 0) {
        pfds[n] = {fds[i], POLLIN, 0};
        index_of[n++] = i;
      }
    if (in_fd >= 0) {
      pfds[n] = {in_fd, POLLOUT, 0};
      index_of[n++] = 2;
    }
    if (options.interrupt_when && !result.interrupted && options.interrupt_when()) {
      kill(-pid, options.interrupt_signal);
      result.interrupted = true;
    }
    int ms = static_cast<int>(
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now).count() + 1);
    if (options.interrupt_when && !result.interrupted) ms = std::min(ms, 20);
    if (poll(pfds, n, ms) < 0 && errno != EINTR) break;
    for (int k = 0; k < n; ++k) {
      if (pfds[k].revents == 0) continue;
      const int i = index_of[k];
      if (i == 2) {
        const ssize_t w =
            write(in_fd, options.stdin_data.data() + written, options.stdin_data.size() - written);
        if (w > 0) written += static_cast<std::size_t>(w);
        if (w < 0 && errno != EAGAIN && errno != EINTR) written = options.stdin_data.size();
        if (written >= options.stdin_data.size()) {
          close(in_fd);
          in_fd = -1;
        }
        continue;
      }
      char buffer[8192];
      const ssize_t r = read(fds[i], buffer, sizeof buffer);
      if (r > 0) {
        sinks[i]->append(buffer, static_cast<std::size_t>(r));
      } else if (r == 0 || (errno != EINTR && errno != EAGAIN)) {
        close(fds[i]);
        fds[i] = -1;
        --open_outputs;
      }
    }
  }
  if (result.timed_out) {
    kill(-pid, options.timeout_signal);
    if (options.timeout_signal != SIGKILL) {
      for (int i = 0; i < 200; ++i) {
        int status = 0;
        if (waitpid(pid, &status, WNOHANG) == pid) {
          // Reaped here: report it below as if waited for.
          if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
          if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
          result.seconds =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          if (in_fd >= 0) close(in_fd);
          for (int fd : fds)
            if (fd >= 0) close(fd);
          return result;
        }
        usleep(10000);
      }
      kill(-pid, SIGKILL);
    }
  }
  if (in_fd >= 0) close(in_fd);
  for (int fd : fds)
    if (fd >= 0) close(fd);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (result.timed_out) kill(-pid, SIGKILL);  // any grandchild left in the group
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (WIFEXITED(status)) result.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) result.signal = WTERMSIG(status);
  return result;
}

inline RunResult RunMnemo(const std::vector<std::string>& args, const RunOptions& options = {}) {
  return RunBinary(MnemoBinary(), args, options);
}

// A sanitizer's report in stderr (ASan, UBSan, LSan, TSan).
inline bool HasSanitizerReport(const std::string& err) {
  for (const char* marker : {"AddressSanitizer", "UndefinedBehaviorSanitizer", "LeakSanitizer",
                             "ThreadSanitizer", "runtime error:"})
    if (err.find(marker) != std::string::npos) return true;
  return false;
}

// A fresh directory under the test temp dir, removed with its contents on destruction.
class TempDir {
 public:
  explicit TempDir(const std::string& name) {
    std::string pattern =
        std::filesystem::temp_directory_path().string() + "/mnemo-" + name + "-XXXXXX";
    if (mkdtemp(pattern.data()) != nullptr) path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// Every entry under `dir` (recursively) with its type, size, mode and modification time, to tell
// whether a command changed anything it was not asked to write.
inline std::map<std::string, std::string> Snapshot(const std::string& dir) {
  std::map<std::string, std::string> entries;
  std::error_code ec;
  for (auto it = std::filesystem::recursive_directory_iterator(
           dir, std::filesystem::directory_options::none, ec);
       !ec && it != std::filesystem::recursive_directory_iterator(); it.increment(ec)) {
    struct stat st {};
    if (lstat(it->path().c_str(), &st) != 0) continue;
    entries[it->path().string()] = std::to_string(st.st_mode) + " " + std::to_string(st.st_size) +
                                   " " + std::to_string(st.st_mtim.tv_sec) + "." +
                                   std::to_string(st.st_mtim.tv_nsec) + " " +
                                   std::to_string(st.st_ino);
  }
  return entries;
}

// The entries that differ between two snapshots (added, removed or changed).
inline std::vector<std::string> Changed(const std::map<std::string, std::string>& before,
                                        const std::map<std::string, std::string>& after) {
  std::vector<std::string> changed;
  for (const auto& [path, state] : after) {
    const auto it = before.find(path);
    if (it == before.end() || it->second != state) changed.push_back(path);
  }
  for (const auto& [path, state] : before)
    if (!after.count(path)) changed.push_back(path + " (removed)");
  return changed;
}

inline std::string ReadFile(const std::string& path) {
  std::string text;
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return text;
  char buffer[8192];
  for (ssize_t n; (n = read(fd, buffer, sizeof buffer)) > 0;)
    text.append(buffer, static_cast<std::size_t>(n));
  close(fd);
  return text;
}

inline void WriteFile(const std::string& path, const std::string& text) {
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return;
  if (write(fd, text.data(), text.size()) < 0) {
  }
  close(fd);
}

// mknod of a character device (needs CAP_MKNOD; false otherwise). 1,3 is null and 1,7 is full
// on Linux (Documentation/admin-guide/devices.txt).
inline bool MakeCharDevice(const std::string& path, unsigned major, unsigned minor) {
  return mknod(path.c_str(), S_IFCHR | 0666, makedev(major, minor)) == 0;
}

// True when `part` occurs in `text`.
inline bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

}  // namespace mnemo::clitest

// Skips (locally) or fails (CI, MNEMO_NO_SKIP=1) a test when the mnemo binary has not been built.
#define MNEMO_REQUIRE_MNEMO_BINARY()                                                   \
  do {                                                                                 \
    if (!std::filesystem::exists(::mnemo::clitest::MnemoBinary()))                     \
      MNEMO_SKIP_OR_FAIL("the mnemo binary is missing: build the mnemo target first"); \
  } while (false)
