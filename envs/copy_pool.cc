#include "envs/copy_pool.h"

#include <algorithm>
#include <stdexcept>

#include "core/errors.h"

namespace mnemo::envs {
namespace {

// Spins (with the pause hint) while `pending()` holds, at most some tens of microseconds: the next
// step, or the other thread's last copy, is usually that close, and waking a sleeping thread costs
// tens of microseconds on a virtual machine. Then the caller sleeps on its condition variable.
template <class Pending>
void SpinWhile(Pending pending) {
  for (int i = 0; i < 2000 && pending(); ++i) {
#if defined(__x86_64__)
    __builtin_ia32_pause();
#endif
  }
}

}  // namespace

int ResolveThreadCount(int requested, int num_copies, const std::string& field) {
  if (requested < 0) ThrowInvalid(field, "must be >= 0 (got " + std::to_string(requested) + ")");
  const int hardware = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  return std::min(num_copies, requested == 0 ? hardware : requested);
}

void RethrowWithPrefix(const std::string& prefix, const std::exception_ptr& error) {
  const std::string lead = prefix + ": ";
  try {
    std::rethrow_exception(error);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(lead + e.what());
  } catch (const SimulationError& e) {
    throw SimulationError(lead + e.what());
  } catch (const std::exception& e) {
    throw std::runtime_error(lead + e.what());
  } catch (...) {
    throw std::runtime_error(lead + "unknown exception");
  }
}

bool SameSpace(const Space& a, const Space& b) {
  return a.kind() == b.kind() && a.dtype() == b.dtype() && a.n() == b.n() && a.dim() == b.dim() &&
         a.low() == b.low() && a.high() == b.high();
}

CopyPool::CopyPool(int num_copies, int num_threads)
    : num_copies_(num_copies), num_threads_(num_threads) {
  MNEMO_CHECK(num_copies >= 1 && num_threads >= 1 && num_threads <= num_copies);
  claimed_ = std::make_unique<std::atomic<bool>[]>(static_cast<std::size_t>(num_copies));
  workers_.reserve(num_threads_ - 1);
  try {
    for (int t = 1; t < num_threads_; ++t) workers_.emplace_back([this, t] { WorkerLoop(t); });
  } catch (...) {  // std::thread failed to start: stop the ones that did, then report
    StopWorkers();
    throw;
  }
}

CopyPool::~CopyPool() {
  StopWorkers();
}

void CopyPool::StopWorkers() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_.store(true, std::memory_order_release);
  }
  work_ready_.notify_all();
  for (std::thread& worker : workers_) worker.join();
  workers_.clear();
}

// Own share in order, then the others' unstarted copies from the back of each share (see the top).
void CopyPool::Drain(int thread) {
  const int n = num_copies_;
  auto run = [&](int i) {
    if (claimed_[i].exchange(true, std::memory_order_acq_rel)) return;  // taken already
    try {
      (*task_)(i);
    } catch (...) {
      (*errors_)[i] = std::current_exception();
    }
  };
  for (int i = thread; i < n; i += num_threads_) run(i);
  for (int k = 1; k < num_threads_; ++k) {
    const int other = (thread + k) % num_threads_;
    const int last = other + (n - 1 - other) / num_threads_ * num_threads_;  // its share's end
    for (int i = last; i >= 0; i -= num_threads_) run(i);
  }
}

void CopyPool::WorkerLoop(int thread) {
  std::uint64_t seen = 0;
  auto idle = [&] {
    return !stopping_.load(std::memory_order_acquire) &&
           generation_.load(std::memory_order_acquire) == seen;
  };
  for (;;) {
    SpinWhile(idle);
    if (idle()) {
      std::unique_lock<std::mutex> lock(mutex_);
      work_ready_.wait(lock, [&] { return !idle(); });
    }
    if (stopping_.load(std::memory_order_acquire)) return;
    seen = generation_.load(std::memory_order_acquire);  // task_, errors_ were set before it
    Drain(thread);
    if (busy_workers_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      std::lock_guard<std::mutex> lock(mutex_);  // so that the caller cannot miss the notify
      work_done_.notify_one();
    }
  }
}

std::vector<std::exception_ptr> CopyPool::Run(const std::function<void(int)>& task) {
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(num_copies_));
  task_ = &task;
  errors_ = &errors;
  for (int i = 0; i < num_copies_; ++i) claimed_[i].store(false, std::memory_order_relaxed);
  busy_workers_.store(static_cast<int>(workers_.size()), std::memory_order_relaxed);
  {
    std::lock_guard<std::mutex> lock(mutex_);  // a worker about to sleep sees it or is notified
    generation_.fetch_add(1, std::memory_order_release);  // publishes task_, errors_, counters
  }
  work_ready_.notify_all();
  Drain(0);  // the calling thread works too
  // The acquire load of the last decrement makes every worker's writes visible here.
  auto busy = [&] { return busy_workers_.load(std::memory_order_acquire) != 0; };
  SpinWhile(busy);
  if (busy()) {
    std::unique_lock<std::mutex> lock(mutex_);
    work_done_.wait(lock, [&] { return !busy(); });
  }
  task_ = nullptr;
  errors_ = nullptr;
  return errors;
}

}  // namespace mnemo::envs
