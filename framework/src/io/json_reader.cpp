#include "io/json_reader.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <boost/json/basic_parser_impl.hpp>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <set>
#include <sstream>
#include <system_error>
#include <utility>

namespace spinvar::detail {

namespace json = boost::json;
namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// Text helpers for messages

std::string format_number(double d) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, d);  // shortest round trip: -0.03, not -3E-2
  return std::string(buf, r.ptr);
}

// Long user values are cut so that a message stays one readable line; paths are not.
std::string in_quotes(std::string_view s, std::size_t limit) {
  std::string out = "'";
  out.append(s.substr(0, limit));
  if (s.size() > limit) out += "...";
  return out + "'";
}

std::string value_text(const json::value& v) {
  switch (v.kind()) {
    case json::kind::int64:
      return std::to_string(v.get_int64());
    case json::kind::uint64:
      return std::to_string(v.get_uint64());
    case json::kind::double_:
      return format_number(v.get_double());
    case json::kind::string:
      return in_quotes(v.get_string());
    case json::kind::bool_:
      return v.get_bool() ? "true" : "false";
    case json::kind::null:
      return "null";
    case json::kind::array:
      return "an array";
    case json::kind::object:
      return "an object";
  }
  return "?";
}

// "number -3", "string 'abc'", "object": the type first, since a type error is the point.
std::string typed_text(const json::value& v) {
  switch (v.kind()) {
    case json::kind::int64:
    case json::kind::uint64:
    case json::kind::double_:
      return "number " + value_text(v);
    case json::kind::string:
      return "string " + value_text(v);
    case json::kind::bool_:
      return "boolean " + value_text(v);
    case json::kind::null:
      return "null";
    case json::kind::array:
      return "array";
    case json::kind::object:
      return "object";
  }
  return "?";
}

std::string join_list(const std::vector<std::string>& items) {
  std::string s;
  for (const auto& i : items) s += (s.empty() ? "" : ", ") + i;
  return s;
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (same ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// " (did you mean 'x'?)" when candidates are close, so typos are quick to fix.
std::string suggestion(std::string_view got, const std::vector<std::string>& candidates) {
  std::vector<std::string> best;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(got, c);
    const std::size_t allowed = std::max<std::size_t>(1, std::min(got.size(), c.size()) / 3);
    if (d > allowed || d > best_d) continue;
    if (d < best_d) best.clear(), best_d = d;
    best.push_back("'" + c + "'");
  }
  if (best.empty()) return "";
  std::string s = " (did you mean " + best[0];
  for (std::size_t i = 1; i < best.size(); ++i)
    s += (i + 1 == best.size() ? " or " : ", ") + best[i];
  return s + "?)";
}

std::string join_path(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

std::string index_path(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

// ---------------------------------------------------------------------------------------------
// Parsing

// A first pass with Boost.JSON's event parser, because the DOM parser keeps only the last of
// duplicate keys (a silent override), turns 1e400 into infinity, and reports no error position.
class ScanHandler {
 public:
  static constexpr std::size_t max_array_size = std::size_t(-1);
  static constexpr std::size_t max_object_size = std::size_t(-1);
  static constexpr std::size_t max_string_size = std::size_t(-1);
  static constexpr std::size_t max_key_size = std::size_t(-1);

  // Set when the handler stopped the parse; the parser's error code is then meaningless.
  std::string problem_path, problem;

  bool on_document_begin(json::error_code&) { return true; }
  bool on_document_end(json::error_code&) { return true; }
  bool on_array_begin(json::error_code&) {
    frames_.push_back({false, {}, {}, 0});
    return true;
  }
  bool on_array_end(std::size_t, json::error_code&) {
    frames_.pop_back();
    return value_done();
  }
  bool on_object_begin(json::error_code&) {
    frames_.push_back({true, {}, {}, 0});
    return true;
  }
  bool on_object_end(std::size_t, json::error_code&) {
    frames_.pop_back();
    return value_done();
  }
  bool on_string_part(json::string_view, std::size_t, json::error_code&) { return true; }
  bool on_string(json::string_view, std::size_t, json::error_code&) { return value_done(); }
  bool on_key_part(json::string_view s, std::size_t, json::error_code&) {
    key_.append(s.data(), s.size());
    return true;
  }
  bool on_key(json::string_view s, std::size_t, json::error_code& ec) {
    key_.append(s.data(), s.size());
    Frame& f = frames_.back();
    if (!f.keys.insert(key_).second) {
      problem_path = join_path(path(frames_.size() - 1), key_);
      problem = "duplicate key " + in_quotes(key_) + " (each key may appear once)";
      ec = json::error::exception;
      return false;
    }
    f.key = std::move(key_);
    key_.clear();
    return true;
  }
  bool on_number_part(json::string_view s, json::error_code&) {
    number_.append(s.data(), s.size());
    return true;
  }
  bool on_int64(std::int64_t, json::string_view, json::error_code&) { return number_done(); }
  bool on_uint64(std::uint64_t, json::string_view, json::error_code&) { return number_done(); }
  bool on_double(double d, json::string_view s, json::error_code& ec) {
    if (!std::isfinite(d)) {
      number_.append(s.data(), s.size());
      problem_path = path(frames_.size());
      problem = "number " + number_ + " is out of range (expected a finite number)";
      ec = json::error::exception;
      return false;
    }
    return number_done();
  }
  bool on_bool(bool, json::error_code&) { return value_done(); }
  bool on_null(json::error_code&) { return value_done(); }
  bool on_comment_part(json::string_view, json::error_code&) { return true; }
  bool on_comment(json::string_view, json::error_code&) { return true; }

 private:
  struct Frame {
    bool object;
    std::set<std::string> keys;
    std::string key;    // current member of an object
    std::size_t count;  // completed elements of an array
  };

  // Path of the value currently being parsed inside the first `depth` frames.
  std::string path(std::size_t depth) const {
    std::string p;
    for (std::size_t i = 0; i < depth; ++i)
      p = frames_[i].object ? join_path(p, frames_[i].key) : index_path(p, frames_[i].count);
    return p;
  }
  bool value_done() {
    if (!frames_.empty() && !frames_.back().object) ++frames_.back().count;
    return true;
  }
  bool number_done() {
    number_.clear();
    return value_done();
  }

  std::vector<Frame> frames_;
  std::string key_, number_;
};

std::string line_and_column(const std::string& text, std::size_t offset) {
  offset = std::min(offset, text.size());
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

std::string read_text(const fs::path& file) {
  const std::string name = file.string();
  std::error_code ec;
  const fs::file_status st = fs::status(file, ec);
  if (!fs::exists(st)) throw InputError(name, "", "file not found");
  if (fs::is_directory(st)) throw InputError(name, "", "is a directory, expected a JSON file");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(name, "", std::string("cannot open file: ") + std::strerror(errno));
  std::ostringstream buf;
  buf << in.rdbuf();
  if (in.bad()) throw InputError(name, "", "cannot read file");
  return buf.str();
}

json::object parse_object_file(const fs::path& file) {
  const std::string name = file.string();
  std::string text = read_text(file);
  // Editors on Windows like to start UTF-8 files with a byte order mark; JSON forbids it.
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) text.erase(0, 3);
  if (text.find_first_not_of(" \t\r\n") == std::string::npos)
    throw InputError(name, "", "not valid JSON: the file is empty");

  json::basic_parser<ScanHandler> scan{json::parse_options{}};
  json::error_code ec;
  const std::size_t used = scan.write_some(false, text.data(), text.size(), ec);
  if (!scan.handler().problem.empty())
    throw InputError(name, scan.handler().problem_path,
                     scan.handler().problem + " at " + line_and_column(text, used));
  if (ec)
    throw InputError(name, "",
                     "not valid JSON: " + ec.message() + " at " + line_and_column(text, used));
  if (used != text.size())
    throw InputError(
        name, "",
        "not valid JSON: extra text after the document at " + line_and_column(text, used));

  json::value doc = json::parse(text, ec);
  if (ec) throw InputError(name, "", "not valid JSON: " + ec.message());
  if (!doc.is_object())
    throw InputError(name, "", "expected a JSON object at the top level, got " + typed_text(doc));
  return std::move(doc.get_object());
}

}  // namespace spinvar::detail
