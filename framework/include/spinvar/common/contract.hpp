#pragma once
// What must hold where one stage hands its values to the next, in two channels kept apart (as
// Drake's DRAKE_DEMAND and DRAKE_THROW_UNLESS):
//   SPINVAR_DEMAND(condition): an invariant of the library itself (sizes that agree, values a
//     stage promised), checked in debug builds (no NDEBUG), where a failure aborts naming the
//     condition, the file and the line; free in release builds.
//   SPINVAR_THROW_UNLESS(condition, what): what a caller hands in (a plugin, a binding, a user
//     of the library), always checked; a failure throws std::invalid_argument naming the
//     function, `what` was expected, and the condition.
// Numerical outcomes are neither: they are statuses on the results (status.hpp).
#include <string>
#include <string_view>

namespace spinvar::detail {

[[noreturn]] void demand_failed(const char* condition, const char* file, int line);
[[noreturn]] void throw_unless_failed(const char* condition, const char* function,
                                      std::string_view what);

// An options struct's field against its rule: throws std::invalid_argument
// "<options>.<field> = <value>: <rule>" unless `holds`.
void check_option(bool holds, std::string_view options, std::string_view field, double value,
                  std::string_view rule);
void check_option(bool holds, std::string_view options, std::string_view field,
                  std::string_view value, std::string_view rule);

}  // namespace spinvar::detail

#ifdef NDEBUG
#define SPINVAR_DEMAND(condition) static_cast<void>(sizeof(static_cast<bool>(condition)))
#else
#define SPINVAR_DEMAND(condition) \
  (static_cast<bool>(condition)   \
       ? static_cast<void>(0)     \
       : ::spinvar::detail::demand_failed(#condition, __FILE__, __LINE__))
#endif

#define SPINVAR_THROW_UNLESS(condition, what) \
  (static_cast<bool>(condition)               \
       ? static_cast<void>(0)                 \
       : ::spinvar::detail::throw_unless_failed(#condition, __func__, (what)))
