// Counting heap allocations in the agents tests, to check "no allocation inside an update step".
//
// The count comes from replacing malloc/calloc/realloc/free (and the aligned variants) in the test
// executable by forwarders to glibc's own __libc_* functions that count while a flag is set:
// Eigen allocates with malloc, not operator new, so counting operator new would miss it;
// operator new calls malloc, so it is counted too. Not under AddressSanitizer, which owns malloc.
//
// The replacements must be defined once per executable: they live in allocation_hooks.h, which
// exactly one test file (nn_alloc_test.cc) includes; every other file includes this header and
// calls CountAllocations (tests_agents is one executable, so they all see them). Not a macro
// before this header: in a unity batch an earlier file's #include makes #pragma once skip it.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdlib>

#if defined(__SANITIZE_ADDRESS__)
#define MNEMO_ALLOC_COUNTING 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MNEMO_ALLOC_COUNTING 0
#endif
#endif
#if !defined(MNEMO_ALLOC_COUNTING) && defined(__GLIBC__)
#define MNEMO_ALLOC_COUNTING 1
#endif
#if !defined(MNEMO_ALLOC_COUNTING)
#define MNEMO_ALLOC_COUNTING 0
#endif

namespace mnemo::testing {

inline std::atomic<bool> g_counting_allocations{false};
inline std::atomic<long> g_allocations{0};

inline void CountAllocation() {
  if (g_counting_allocations.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
}

// Whether the hooks can count in this build (glibc, no ASan).
inline constexpr bool kAllocationCountingAvailable = MNEMO_ALLOC_COUNTING != 0;

// Runs f() with counting on and returns the number of allocations it made.
template <class F>
long CountAllocations(F&& f) {
  g_allocations = 0;
  g_counting_allocations = true;
  f();
  g_counting_allocations = false;
  return g_allocations.load();
}

}  // namespace mnemo::testing
