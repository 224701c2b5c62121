#pragma once
// Typed reading of JSON input files: every failure names the file, the JSON path, what was
// expected and what came (internal to the library; the study and method readers share it).
#include <algorithm>
#include <boost/json.hpp>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include "spinvar/common/errors.hpp"

namespace spinvar::detail {

namespace json = boost::json;

// Largest count of a speed range: guards against a typo allocating gigabytes.
constexpr std::int64_t max_speed_count = 1'000'000;
// Doubles are exact integers up to here, so an integral double above it is not trusted.
constexpr double max_exact_integer = 9007199254740992.0;  // 2^53

std::string format_number(double d);
std::string in_quotes(std::string_view s, std::size_t limit = 60);
std::string value_text(const json::value& v);
std::string typed_text(const json::value& v);
std::string join_list(const std::vector<std::string>& items);
std::string suggestion(std::string_view got, const std::vector<std::string>& candidates);
std::string join_path(const std::string& path, std::string_view key);
std::string index_path(const std::string& path, std::size_t i);

// Reads a JSON object file, refusing duplicate keys, out-of-range numbers and trailing text.
json::object parse_object_file(const std::filesystem::path& file);

// ---------------------------------------------------------------------------------------------
// Typed access to a JSON document, each failure naming file, path, expectation and value.

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  const std::string& file() const { return file_; }

  [[noreturn]] void fail(const std::string& path, const std::string& message) const {
    throw InputError(file_, path, message);
  }
  [[noreturn]] void expected(const std::string& path, std::string_view what, const json::value& got,
                             bool show_type = false) const {
    fail(path, "expected " + std::string(what) + ", got " +
                   (show_type ? typed_text(got) : value_text(got)));
  }

  void check_keys(const json::object& o, const std::string& path,
                  std::initializer_list<std::string_view> allowed) const {
    for (const auto& kv : o) {
      const std::string_view key(kv.key().data(), kv.key().size());
      if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
      std::vector<std::string> names(allowed.begin(), allowed.end());
      fail(join_path(path, key), "unknown key " + in_quotes(key) + " (expected one of: " +
                                     join_list(names) + ")" + suggestion(key, names));
    }
  }

  // `what`, if given, says what the field holds: "a list of methods, each one of: ...".
  const json::value& required(const json::object& o, const std::string& path, std::string_view key,
                              std::string_view what = {}) const {
    const json::value* v = o.if_contains(key);
    if (!v)
      fail(path, "missing field '" + std::string(key) + "'" +
                     (what.empty() ? "" : " (" + std::string(what) + ")"));
    return *v;
  }

  const json::object& object(const json::value& v, const std::string& path) const {
    if (!v.is_object()) expected(path, "an object", v, true);
    return v.get_object();
  }

  const json::array& array(const json::value& v, const std::string& path) const {
    if (!v.is_array()) expected(path, "an array", v, true);
    return v.get_array();
  }

  const json::array& nonempty_array(const json::value& v, const std::string& path) const {
    const json::array& a = array(v, path);
    if (a.empty()) fail(path, "expected a non-empty array, got []");
    return a;
  }

  std::string string(const json::value& v, const std::string& path) const {
    if (!v.is_string()) expected(path, "a string", v, true);
    return std::string(v.get_string());
  }

  std::string nonempty_string(const json::value& v, const std::string& path) const {
    std::string s = string(v, path);
    if (s.empty()) fail(path, "expected a non-empty string, got ''");
    return s;
  }

  double number(const json::value& v, const std::string& path) const {
    if (!v.is_number()) expected(path, "a number", v, true);
    const double d = v.to_number<double>();
    if (!std::isfinite(d)) expected(path, "a finite number", v);
    return d;
  }

  double nonnegative(const json::value& v, const std::string& path) const {
    const double d = number(v, path);
    if (d < 0) expected(path, "a non-negative number", v);
    return d;
  }

  // Integral doubles (2.0, 3e3) are accepted since JSON does not tell them apart from integers.
  std::int64_t integer(const json::value& v, const std::string& path, std::int64_t lo,
                       std::int64_t hi, std::string_view what) const {
    if (!v.is_number()) expected(path, what, v, true);
    std::int64_t i = 0;
    if (v.is_int64()) {
      i = v.get_int64();
    } else if (v.is_uint64()) {
      if (v.get_uint64() > static_cast<std::uint64_t>(hi)) expected(path, what, v);
      i = static_cast<std::int64_t>(v.get_uint64());
    } else {
      const double d = v.get_double();
      if (!std::isfinite(d) || std::floor(d) != d || std::fabs(d) > max_exact_integer)
        expected(path, what, v);
      i = static_cast<std::int64_t>(d);
    }
    if (i < lo || i > hi) expected(path, what, v);
    return i;
  }

  std::uint64_t seed(const json::value& v, const std::string& path) const {
    constexpr std::string_view what = "a non-negative integer (64-bit)";
    if (v.is_uint64()) return v.get_uint64();
    if (v.is_int64() && v.get_int64() >= 0) return static_cast<std::uint64_t>(v.get_int64());
    if (v.is_double()) {
      const double d = v.get_double();
      if (d >= 0 && std::floor(d) == d && d <= max_exact_integer)
        return static_cast<std::uint64_t>(d);
    }
    expected(path, what, v, !v.is_number());
  }

 private:
  std::string file_;
};

}  // namespace spinvar::detail
