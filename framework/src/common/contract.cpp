#include "spinvar/common/contract.hpp"

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace spinvar::detail {

void demand_failed(const char* condition, const char* file, int line) {
  std::fprintf(stderr, "spinvar: internal invariant failed: %s at %s:%d\n", condition, file, line);
  std::abort();
}

void throw_unless_failed(const char* condition, const char* function, std::string_view what) {
  throw std::invalid_argument(std::string(function) + ": expected " + std::string(what) +
                              " (failed: " + condition + ")");
}

void check_option(bool holds, std::string_view options, std::string_view field, double value,
                  std::string_view rule) {
  if (holds) return;
  std::ostringstream v;
  v.precision(17);
  v << value;
  check_option(false, options, field, v.str(), rule);
}

void check_option(bool holds, std::string_view options, std::string_view field,
                  std::string_view value, std::string_view rule) {
  if (holds) return;
  throw std::invalid_argument(std::string(options) + "." + std::string(field) + " = " +
                              std::string(value) + ": " + std::string(rule));
}

}  // namespace spinvar::detail
