// CopyPool: the thread pool of the vector envs (VectorEnv, MultiAgentVectorEnv). Run(task) calls
// task(i) once for every copy i = 0, …, n − 1 on a fixed set of threads and returns when all are
// done. The calling thread is one of them: num_threads − 1 std::threads are started once, in the
// constructor, and wait for work.
//
// Who runs copy i: thread t (the caller is t = 0) first takes its own share, copies t, t + T,
// t + 2T, … (T = num_threads), in that order, then the copies of the other shares that nobody has
// started yet, from the back of each share. A copy mostly stays on its thread, so its simulator
// state stays in that core's cache (handing every copy out dynamically moved them between cores
// each step: ~15% of a HalfCheetah step on two threads); taking what is left keeps both threads
// busy when one runs slower (on a VM one of two virtual cores at times runs ~1/3 slower while both
// are busy). Each copy is claimed once per Run, so it runs exactly once; the copies share no
// mutable state, so which thread runs one does not change its result: results are bit-identical
// to running the copies one by one, for any thread count.
//
// Errors: an exception thrown by task(i) is caught on its thread and kept in slot i of Run's result
// (the pool never deadlocks and every Run completes); the caller decides what to rethrow.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "envs/space.h"

namespace mnemo::envs {

// The thread count of a pool of num_copies copies: requested = 0 means
// min(num_copies, hardware_concurrency); any value is capped at num_copies. `field` names the
// option in the error for a negative value.
int ResolveThreadCount(int requested, int num_copies, const std::string& field);

// Rethrows `error` with "<prefix>: " before its message; InvalidArgument and SimulationError keep
// their type, anything else becomes std::runtime_error.
[[noreturn]] void RethrowWithPrefix(const std::string& prefix, const std::exception_ptr& error);

// Same kind, dtype, bounds and size (the copies of a vector env must agree).
bool SameSpace(const Space& a, const Space& b);

class CopyPool {
 public:
  // num_threads in [1, num_copies] (ResolveThreadCount).
  CopyPool(int num_copies, int num_threads);
  ~CopyPool();
  CopyPool(const CopyPool&) = delete;
  CopyPool& operator=(const CopyPool&) = delete;

  int num_copies() const { return num_copies_; }
  int num_threads() const { return num_threads_; }
  // Runs task(i) for every copy; returns the exception of each copy (null where none).
  std::vector<std::exception_ptr> Run(const std::function<void(int)>& task);

 private:
  void WorkerLoop(int thread);
  void Drain(int thread);
  void StopWorkers();

  int num_copies_ = 0;
  int num_threads_ = 1;
  // Workers wait for a new generation (spinning briefly, then on work_ready_), drain (their own
  // share first, then what is left of the others'), and the last one to finish wakes the caller
  // (work_done_).
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable work_ready_, work_done_;
  const std::function<void(int)>* task_ = nullptr;
  std::vector<std::exception_ptr>* errors_ = nullptr;
  std::unique_ptr<std::atomic<bool>[]> claimed_;  // per copy: a thread has taken it this Run
  std::atomic<int> busy_workers_{0};
  std::atomic<std::uint64_t> generation_{0};
  std::atomic<bool> stopping_{false};
};

}  // namespace mnemo::envs
