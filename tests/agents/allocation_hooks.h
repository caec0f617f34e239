// The malloc-family replacements that count for allocation_counting.h. Included by exactly ONE
// file of the test executable (nn_alloc_test.cc): they are definitions of malloc, free, … .
#pragma once

#include <cstddef>

#include "tests/agents/allocation_counting.h"

#if MNEMO_ALLOC_COUNTING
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
