#include "spinvar/io/json_writer.hpp"

#include <algorithm>
#include <cmath>

#include "spinvar/io/number_text.hpp"

namespace spinvar {
namespace {

namespace json = boost::json;

void write_json_scalar(std::string& out, const json::value& v) {
  switch (v.kind()) {
    case json::kind::null:
      out += "null";
      return;
    case json::kind::bool_:
      out += v.get_bool() ? "true" : "false";
      return;
    case json::kind::int64:
      out += std::to_string(v.get_int64());
      return;
    case json::kind::uint64:
      out += std::to_string(v.get_uint64());
      return;
    case json::kind::double_: {
      // JSON has no NaN or infinity.
      double d = v.get_double();
      if (!std::isfinite(d)) {
        out += "null";
        return;
      }
      std::string s = number_text(d);
      // Keeps the value a double when read back (Boost.JSON reads "2" as an integer).
      if (s.find_first_of(".e") == std::string::npos) s += ".0";
      out += s;
      return;
    }
    case json::kind::string:
      out += json::serialize(v.get_string());
      return;
    default:
      return;
  }
}

bool scalar(const json::value& v) { return !v.is_object() && !v.is_array(); }

bool flat(const json::value& v) {
  if (v.is_array()) return std::all_of(v.get_array().begin(), v.get_array().end(), scalar);
  if (v.is_object())
    return std::all_of(v.get_object().begin(), v.get_object().end(),
                       [](const json::key_value_pair& kv) { return scalar(kv.value()); });
  return true;
}

void write_json_flat(std::string& out, const json::value& v) {
  if (v.is_array()) {
    out += '[';
    bool first = true;
    for (const auto& e : v.get_array()) {
      out += first ? "" : ", ";
      first = false;
      write_json_scalar(out, e);
    }
    out += ']';
  } else if (v.is_object()) {
    out += '{';
    bool first = true;
    for (const auto& kv : v.get_object()) {
      out += first ? "" : ", ";
      first = false;
      out += json::serialize(json::string(kv.key())) + ": ";
      write_json_scalar(out, kv.value());
    }
    out += '}';
  } else {
    write_json_scalar(out, v);
  }
}

}  // namespace

json::value json_number(double x) {
  if (!std::isfinite(x)) return nullptr;
  return x;
}

// Indented, with containers of scalars kept on one line when short: readable and diffable.
void write_json(std::string& out, const json::value& v, int indent) {
  if (scalar(v)) return write_json_scalar(out, v);
  if (flat(v)) {
    std::string line;
    write_json_flat(line, v);
    if (line.size() + static_cast<std::size_t>(indent) <= 100) {
      out += line;
      return;
    }
  }
  const std::string pad(static_cast<std::size_t>(indent) + 2, ' ');
  if (v.is_array()) {
    const auto& a = v.get_array();
    if (a.empty()) {
      out += "[]";
      return;
    }
    out += "[\n";
    for (std::size_t i = 0; i < a.size(); ++i) {
      out += pad;
      write_json(out, a[i], indent + 2);
      out += i + 1 < a.size() ? ",\n" : "\n";
    }
    out += std::string(static_cast<std::size_t>(indent), ' ') + ']';
  } else {
    const auto& o = v.get_object();
    if (o.empty()) {
      out += "{}";
      return;
    }
    out += "{\n";
    std::size_t i = 0;
    for (const auto& kv : o) {
      out += pad + json::serialize(json::string(kv.key())) + ": ";
      write_json(out, kv.value(), indent + 2);
      out += ++i < o.size() ? ",\n" : "\n";
    }
    out += std::string(static_cast<std::size_t>(indent), ' ') + '}';
  }
}

std::string json_text(const json::value& v) {
  std::string out;
  write_json(out, v, 0);
  return out + '\n';
}

}  // namespace spinvar
