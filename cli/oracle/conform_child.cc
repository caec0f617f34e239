#include "cli/oracle/conform_child.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <vector>

#include "core/errors.h"

namespace mnemo::oracle {
namespace {

using Clock = std::chrono::steady_clock;

Clock::time_point DeadlineAfter(double seconds) {
  return Clock::now() +
         std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

// Milliseconds left until `deadline` for poll() (0 when past it).
int MillisecondsLeft(Clock::time_point deadline) {
  const auto left = deadline - Clock::now();
  if (left <= Clock::duration::zero()) return 0;
  return static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(left).count() + 1);
}

}  // namespace

IgnoreSigpipe::IgnoreSigpipe() {
  struct sigaction ignore {};
  ignore.sa_handler = SIG_IGN;
  sigemptyset(&ignore.sa_mask);
  sigaction(SIGPIPE, &ignore, &previous_);
}

IgnoreSigpipe::~IgnoreSigpipe() {
  sigaction(SIGPIPE, &previous_, nullptr);
}

CandidateProcess::CandidateProcess(const std::string& command, CandidateLimits limits)
    : limits_(limits) {
  int in_pipe[2], out_pipe[2];
  if (pipe2(in_pipe, O_CLOEXEC) != 0)
    throw SimulationError(fmt::format("candidate: pipe failed: {}", std::strerror(errno)));
  if (pipe2(out_pipe, O_CLOEXEC) != 0) {
    const int error = errno;
    close(in_pipe[0]);
    close(in_pipe[1]);
    throw SimulationError(fmt::format("candidate: pipe failed: {}", std::strerror(error)));
  }
  // Built before fork: the child calls only async-signal-safe functions.
  std::string command_copy = command;
  char sh[] = "/bin/sh";
  char dash_c[] = "-c";
  char* argv[] = {sh, dash_c, command_copy.data(), nullptr};
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    // The harness ignores SIGPIPE; an ignored disposition would survive exec.
    signal(SIGPIPE, SIG_DFL);
    dup2(in_pipe[0], STDIN_FILENO);
    dup2(out_pipe[1], STDOUT_FILENO);
    execv(sh, argv);
    _exit(127);
  }
  const int fork_error = errno;
  close(in_pipe[0]);
  close(out_pipe[1]);
  stdin_fd_ = in_pipe[1];
  stdout_fd_ = out_pipe[0];
  if (pid < 0) {
    CloseFds();
    throw SimulationError(fmt::format("candidate: fork failed: {}", std::strerror(fork_error)));
  }
  pid_ = pid;
  setpgid(pid, pid);  // also here: no race with the first kill(-pid)
  fcntl(stdin_fd_, F_SETFL, fcntl(stdin_fd_, F_GETFL) | O_NONBLOCK);
  fcntl(stdout_fd_, F_SETFL, fcntl(stdout_fd_, F_GETFL) | O_NONBLOCK);
}

CandidateProcess::~CandidateProcess() {
  Kill();
}

void CandidateProcess::CloseFds() {
  if (stdin_fd_ >= 0) close(stdin_fd_);
  if (stdout_fd_ >= 0) close(stdout_fd_);
  stdin_fd_ = stdout_fd_ = -1;
}

bool CandidateProcess::Reap(double wait_seconds) {
  if (pid_ < 0 || reaped_) return true;
  const auto deadline = DeadlineAfter(wait_seconds);
  while (true) {
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      reaped_ = true;
      status_ = status;
      return true;
    }
    if (r < 0 && errno != EINTR) {  // ECHILD: nothing left to reap
      reaped_ = true;
      status_ = 0;
      return true;
    }
    if (Clock::now() >= deadline) return false;
    usleep(5000);
  }
}

void CandidateProcess::Kill() {
  if (pid_ < 0) return;
  if (!reaped_) {
    kill(-pid_, SIGKILL);
    kill(pid_, SIGKILL);
    while (!reaped_) {
      int status = 0;
      const pid_t r = waitpid(pid_, &status, 0);
      if (r == pid_ || (r < 0 && errno != EINTR)) {
        reaped_ = true;
        status_ = status;
      }
    }
  }
  kill(-pid_, SIGKILL);  // whatever the shell left behind in the group
  CloseFds();
}

void CandidateProcess::Finish(double grace_seconds) {
  if (stdin_fd_ >= 0) {
    close(stdin_fd_);
    stdin_fd_ = -1;
  }
  if (!Reap(grace_seconds)) {
    Kill();
    return;
  }
  kill(-pid_, SIGKILL);
  CloseFds();
}

std::string CandidateProcess::ExitDescription(double grace_seconds) {
  if (pid_ < 0) return "never started";
  if (!Reap(grace_seconds)) {
    Kill();
    return "closed its standard output but kept running (killed)";
  }
  if (WIFEXITED(status_)) {
    const int code = WEXITSTATUS(status_);
    // /bin/sh reports a command killed by signal n as status 128 + n.
    if (code > 128 && code < 128 + 65)
      return fmt::format(
          "exited with status {} (the shell's code for a command killed by signal "
          "{}, {})",
          code, code - 128, strsignal(code - 128));
    return fmt::format("exited with status {}", code);
  }
  if (WIFSIGNALED(status_))
    return fmt::format("killed by signal {} ({})", WTERMSIG(status_), strsignal(WTERMSIG(status_)));
  return "ended";
}

CandidateReply CandidateProcess::Ask(std::string_view request, double timeout_seconds) {
  const auto deadline = DeadlineAfter(timeout_seconds);
  std::string out(request);
  out += '\n';
  std::size_t written = 0;
  bool stdin_broken = stdin_fd_ < 0;
  while (true) {
    // A complete line already buffered (read while writing, or left from a previous answer).
    if (const std::size_t nl = buffer_.find('\n');
        nl != std::string::npos && written == out.size()) {
      CandidateReply reply;
      reply.line = buffer_.substr(0, nl);
      buffer_.erase(0, nl + 1);
      if (!reply.line.empty() && reply.line.back() == '\r') reply.line.pop_back();
      if (reply.line.size() > limits_.max_line_bytes) {
        reply.kind = CandidateReply::Kind::kFlood;
        reply.line = fmt::format("an answer line of {} bytes (cap {} bytes)", reply.line.size(),
                                 limits_.max_line_bytes);
      }
      return reply;
    }
    if (buffer_.find('\n') == std::string::npos && buffer_.size() > limits_.max_line_bytes)
      return {CandidateReply::Kind::kFlood,
              fmt::format("more than {} bytes without a newline (cap per answer line)",
                          limits_.max_line_bytes)};
    if (total_bytes_ > limits_.max_total_bytes)
      return {CandidateReply::Kind::kFlood,
              fmt::format("{} bytes in all (cap {} bytes)", total_bytes_, limits_.max_total_bytes)};
    if (stdout_fd_ < 0) return {CandidateReply::Kind::kExited, ""};

    pollfd fds[2];
    int n = 0;
    fds[n++] = {stdout_fd_, POLLIN, 0};
    const bool writing = written < out.size() && !stdin_broken;
    if (writing) fds[n++] = {stdin_fd_, POLLOUT, 0};
    const int ms = MillisecondsLeft(deadline);
    if (ms == 0) return {CandidateReply::Kind::kTimeout, ""};
    const int ready = poll(fds, static_cast<nfds_t>(n), ms);
    if (ready < 0) {
      if (errno == EINTR) continue;
      throw SimulationError(fmt::format("candidate: poll failed: {}", std::strerror(errno)));
    }
    if (ready == 0) return {CandidateReply::Kind::kTimeout, ""};
    if (writing && fds[1].revents != 0) {
      const ssize_t w = write(stdin_fd_, out.data() + written, out.size() - written);
      if (w > 0) {
        written += static_cast<std::size_t>(w);
      } else if (w < 0 && errno != EAGAIN && errno != EINTR) {
        // EPIPE (the candidate closed its stdin or died): its stdout tells the rest.
        stdin_broken = true;
        written = out.size();
      }
    }
    if (fds[0].revents != 0) {
      char chunk[65536];
      const ssize_t r = read(stdout_fd_, chunk, sizeof chunk);
      if (r > 0) {
        buffer_.append(chunk, static_cast<std::size_t>(r));
        total_bytes_ += static_cast<std::size_t>(r);
      } else if (r == 0 || (errno != EAGAIN && errno != EINTR)) {
        close(stdout_fd_);
        stdout_fd_ = -1;
        // A last line without its newline still counts as an answer only with one: report exit.
        if (buffer_.find('\n') == std::string::npos) return {CandidateReply::Kind::kExited, ""};
        written = out.size();
      }
    }
  }
}

}  // namespace mnemo::oracle
