// Counting heap allocations in the agents tests, to check "no allocation inside an update step".
//
// The count comes from replacing malloc/calloc/realloc/free (and the aligned variants) in the test
// executable by forwarders to glibc's own __libc_* functions that count while a flag is set:
// Eigen allocates with malloc, not operator new, so counting operator new would miss it;
// operator new calls malloc, so it is counted too. Not under AddressSanitizer, which owns malloc.
//
// The replacements must be defined once per executable: exactly one test file (nn_alloc_test.cc)
// defines MNEMO_DEFINE_ALLOCATION_HOOKS before including this header; every other file just
// includes it and calls CountAllocations (tests_agents is one executable, so they all see them).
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

#if MNEMO_ALLOC_COUNTING && defined(MNEMO_DEFINE_ALLOCATION_HOOKS)
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  mnemo::testing::CountAllocation();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  mnemo::testing::CountAllocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  mnemo::testing::CountAllocation();
  return __libc_realloc(p, n);
}
void free(void* p) {
  __libc_free(p);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) {
  mnemo::testing::CountAllocation();
  return __libc_memalign(alignment, n);
}
void* memalign(std::size_t alignment, std::size_t n) {
  mnemo::testing::CountAllocation();
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  mnemo::testing::CountAllocation();
  void* p = __libc_memalign(alignment, n);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}
#endif
