// The candidate of `mnemo oracle conform` as a child process: `/bin/sh -c COMMAND` in its own
// process group, its stdin and stdout on non-blocking pipes (stderr is inherited: the candidate's
// diagnostics show beside the harness's report), one request line out and one answer line back
// per Ask(), every wait bounded by poll() and a deadline.
//
// The harness must never hang: Ask() returns kTimeout when no full answer line came before the
// deadline, kExited when the candidate closed its stdout or died (ExitDescription() then says how),
// kFlood when an answer line or the whole output exceeds its byte cap. The destructor (and Kill())
// sends SIGKILL to the candidate's process group and reaps it, on every path. SIGPIPE must be
// ignored by the caller while a candidate runs (IgnoreSigpipe): a candidate that dies makes a
// write fail with EPIPE instead of killing the harness.
#pragma once

#include <signal.h>
#include <sys/types.h>

#include <cstddef>
#include <string>
#include <string_view>

namespace mnemo::oracle {

// Ignores SIGPIPE for its lifetime (restores the previous disposition after).
class IgnoreSigpipe {
 public:
  IgnoreSigpipe();
  ~IgnoreSigpipe();
  IgnoreSigpipe(const IgnoreSigpipe&) = delete;
  IgnoreSigpipe& operator=(const IgnoreSigpipe&) = delete;

 private:
  struct sigaction previous_ {};
};

struct CandidateLimits {
  std::size_t max_line_bytes = std::size_t{1} << 20;   ///< one answer line, newline excluded
  std::size_t max_total_bytes = std::size_t{1} << 28;  ///< everything the candidate writes
};

struct CandidateReply {
  enum class Kind {
    kLine,     ///< `line` holds one answer (without its newline; a trailing '\r' dropped)
    kTimeout,  ///< no complete line before the deadline
    kExited,   ///< stdout closed or the process ended (see ExitDescription)
    kFlood,    ///< a line or the total output is over its cap (`line` says which)
  };
  Kind kind = Kind::kLine;
  std::string line;
};

class CandidateProcess {
 public:
  // Starts `/bin/sh -c command`. Throws mnemo::SimulationError when pipes or fork fail.
  CandidateProcess(const std::string& command, CandidateLimits limits);
  ~CandidateProcess();
  CandidateProcess(const CandidateProcess&) = delete;
  CandidateProcess& operator=(const CandidateProcess&) = delete;

  // Writes `request` and a newline, then waits for one answer line, all within timeout_seconds.
  CandidateReply Ask(std::string_view request, double timeout_seconds);

  // After kExited: "exited with status 3", "killed by signal 11 (Segmentation fault)", or "closed
  // its standard output (still running; killed)". Waits at most `grace_seconds` for the exit.
  std::string ExitDescription(double grace_seconds = 2.0);

  // Closes the candidate's stdin (end of requests), waits up to `grace_seconds` for it to exit,
  // then kills it. Idempotent.
  void Finish(double grace_seconds = 1.0);

  // SIGKILL to the process group, then reaps. Idempotent.
  void Kill();

  std::size_t total_bytes() const { return total_bytes_; }

 private:
  bool Reap(double wait_seconds);  // true once the child is reaped (status_ set)
  void CloseFds();

  CandidateLimits limits_;
  pid_t pid_ = -1;
  int stdin_fd_ = -1;
  int stdout_fd_ = -1;
  bool reaped_ = false;
  int status_ = 0;
  std::string buffer_;  // output read past the last answer
  std::size_t total_bytes_ = 0;
};

}  // namespace mnemo::oracle
