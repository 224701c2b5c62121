#pragma once
// Heap allocations counted by malloc itself (Eigen allocates with malloc, not operator new, and
// operator new goes through malloc too), on the thread that sets `counting`, so other threads
// and tests are unaffected. Defines malloc, calloc and realloc over glibc's own entry points:
// include it in one source file of a program. Compiled out under ASan and TSan, which own
// malloc (SPINVAR_COUNT_ALLOCATIONS is 0 there).
#include <cstddef>

#include "support/allocation_count.hpp"

#if SPINVAR_COUNT_ALLOCATIONS
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* malloc(std::size_t n) {
  if (spinvar_test::counting) ++spinvar_test::allocations;
  return __libc_malloc(n);
}
void* calloc(std::size_t k, std::size_t n) {
  if (spinvar_test::counting) ++spinvar_test::allocations;
  return __libc_calloc(k, n);
}
void* realloc(void* p, std::size_t n) {
  if (spinvar_test::counting) ++spinvar_test::allocations;
  return __libc_realloc(p, n);
}
}
#endif
