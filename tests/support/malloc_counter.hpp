#pragma once
// Heap allocations counted by malloc itself (Eigen allocates with malloc, not operator new, and
// operator new goes through malloc too), on the thread that sets `counting`, so other threads
// and tests are unaffected. Defines malloc, calloc and realloc over glibc's own entry points:
// include it in one source file of a program. Compiled out under ASan and TSan, which own
// malloc (SPINVAR_COUNT_ALLOCATIONS is 0 there).
#include <cstddef>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SPINVAR_COUNT_ALLOCATIONS 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define SPINVAR_COUNT_ALLOCATIONS 0
#endif
#endif
#ifndef SPINVAR_COUNT_ALLOCATIONS
#define SPINVAR_COUNT_ALLOCATIONS 1
#endif

// Declared either way, so that a program compiles under the sanitizers too (counting nothing).
namespace spinvar_test {
inline thread_local bool counting = false;
inline thread_local long allocations = 0;
}  // namespace spinvar_test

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
