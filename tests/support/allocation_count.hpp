#pragma once
// The thread's allocation count that malloc_counter.hpp keeps, for the sources of a program that
// read it; malloc_counter.hpp, which defines malloc, goes in one source of the program only.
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
