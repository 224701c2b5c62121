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
  // Every floating-point number in document order, read from its text by std::from_chars
  // (correctly rounded), where Boost.JSON 1.81's own reading is an ulp off for some of them.
  std::vector<double> doubles;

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
    number_.append(s.data(), s.size());
    double exact = d;
    const auto [end, err] = std::from_chars(number_.data(), number_.data() + number_.size(), exact);
    doubles.push_back(err == std::errc() && end == number_.data() + number_.size() ? exact : d);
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

// Lines and columns as an editor counts them: a column is a character, not a byte of UTF-8.
struct Place {
  std::size_t line = 1, column = 1, line_start = 0;
};

Place place_of(const std::string& text, std::size_t offset) {
  offset = std::min(offset, text.size());
  Place p;
  for (std::size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++p.line;
      p.column = 1;
      p.line_start = i + 1;
    } else if ((static_cast<unsigned char>(text[i]) & 0xC0) != 0x80) {
      ++p.column;
    }
  }
  return p;
}

std::string line_and_column(const std::string& text, std::size_t offset) {
  const Place p = place_of(text, offset);
  return "line " + std::to_string(p.line) + ", column " + std::to_string(p.column);
}

// The line of `offset` and a caret under its column, each indented by two spaces; a long line is
// cut to the stretch around the column.
std::string caret_under(const std::string& text, std::size_t offset) {
  offset = std::min(offset, text.size());
  const Place p = place_of(text, offset);
  std::size_t end = text.find('\n', p.line_start);
  if (end == std::string::npos) end = text.size();
  if (end > p.line_start && text[end - 1] == '\r') --end;
  constexpr std::size_t before = 60, after = 40;
  std::size_t from = p.line_start;
  std::string shown, under;
  if (offset - from > before) {
    from = offset - before;
    while (from < offset && (static_cast<unsigned char>(text[from]) & 0xC0) == 0x80) ++from;
    shown = under = "...";
  }
  const std::size_t to = std::min(end, std::max(offset, from) + after);
  for (std::size_t i = from; i < to; ++i) {
    shown += text[i];
    // Tabs kept, so that the caret lines up however wide the terminal draws them.
    if (i < offset && (static_cast<unsigned char>(text[i]) & 0xC0) != 0x80)
      under += text[i] == '\t' ? '\t' : ' ';
  }
  if (to < end) shown += "...";
  return "\n  " + shown + "\n  " + under + "^";
}

// What stands at `offset`: "'}'", "'NaN'", "the end of the file".
std::string found_at(const std::string& text, std::size_t offset) {
  if (offset >= text.size()) return "the end of the file";
  if (text[offset] == '"') {
    const std::size_t end = text.find_first_of("\"\n", offset + 1);
    if (end != std::string::npos && text[end] == '"' && end - offset <= 40)
      return "the string " + text.substr(offset, end + 1 - offset);
  }
  const auto word = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '+' ||
           c == '.';
  };
  std::size_t end = offset;
  while (end < text.size() && word(text[end])) ++end;
  if (end == offset) end = offset + 1;
  return in_quotes(std::string_view(text).substr(offset, end - offset), 20);
}

// Why Boost.JSON stopped at `stop`, read again from the start: the prefix before it is valid
// JSON, so a small scanner knows what was expected there (a key, ':', a value, ',' or the end of
// an object or array) and can name the usual mistakes.
std::string syntax_problem(const std::string& text, std::size_t stop) {
  enum Expect { key_or_end, colon, value, comma_or_end, value_after_comma, key_after_comma };
  struct Open {
    char bracket;
    std::size_t at;
    Expect expect;
  };
  std::vector<Open> open;
  std::size_t last_comma = 0;
  std::string key;
  Expect top = value;  // the document's own value
  auto value_done = [&] {
    if (open.empty())
      top = comma_or_end;
    else
      open.back().expect = comma_or_end;
  };
  std::size_t i = 0;
  while (i < stop && i < text.size()) {
    const char c = text[i];
    if (c == ' ' || c == '\t' || c == '\r' || c == '\n') {
      ++i;
      continue;
    }
    const Expect e = open.empty() ? top : open.back().expect;
    if (c == '"') {
      const std::size_t start = i++;
      while (i < stop && text[i] != '"') i += text[i] == '\\' ? 2 : 1;
      if (i >= stop) {
        // Stopped inside the string: at its line's end (or the file's), at a raw control
        // character, or at a bad escape.
        const unsigned char at = stop < text.size() ? static_cast<unsigned char>(text[stop]) : 0;
        if (stop >= text.size() || at == '\n' || at == '\r')
          return "a string is not closed: the one that starts at " + line_and_column(text, start) +
                 " has no closing '\"' on its line (a JSON string ends on the line it starts)" +
                 caret_under(text, start);
        if (at < 0x20)
          return "a control character (byte " + std::to_string(at) + ") inside a string at " +
                 line_and_column(text, stop) + " (write a tab as \\t)" + caret_under(text, stop);
        return "an invalid escape in a string at " + line_and_column(text, stop) + ", found " +
               found_at(text, stop) + " after '\\'" + caret_under(text, stop);
      }
      ++i;
      if (e == key_or_end || e == key_after_comma) {
        key = text.substr(start + 1, i - start - 2);
        open.back().expect = colon;
      } else {
        value_done();
      }
    } else if (c == '{' || c == '[') {
      open.push_back({c, i, c == '{' ? key_or_end : value});
      ++i;
    } else if ((c == '}' || c == ']' || c == ',' || c == ':') && open.empty()) {
      break;  // not reached: Boost.JSON stops at the end of the document
    } else if (c == '}' || c == ']') {
      open.pop_back();
      value_done();
      ++i;
    } else if (c == ',') {
      last_comma = i;
      open.back().expect = open.back().bracket == '{' ? key_after_comma : value_after_comma;
      ++i;
    } else if (c == ':') {
      open.back().expect = value;
      ++i;
    } else {
      // A number, true, false or null; one cut short by the stop is what is wrong.
      const std::size_t start = i;
      while (i < stop && std::string_view(" \t\r\n,:]}").find(text[i]) == std::string_view::npos)
        ++i;
      if (i == stop && stop < text.size() &&
          std::string_view(" \t\r\n,:]}").find(text[stop]) == std::string_view::npos)
        return "not a number, true, false or null at " + line_and_column(text, start) + ": found " +
               found_at(text, start) + caret_under(text, start);
      value_done();
    }
  }
  const Expect e = open.empty() ? top : open.back().expect;
  const std::string found = found_at(text, stop);
  const char c = stop < text.size() ? text[stop] : '\0';
  const auto here = [&](const std::string& what) {
    return what + " at " + line_and_column(text, stop) + caret_under(text, stop);
  };
  if (stop >= text.size() && !open.empty()) {
    const Open& o = open.back();
    const std::string kind = o.bracket == '{' ? "object" : "array";
    return "the file ends inside the " + kind + " that starts at " + line_and_column(text, o.at) +
           " (missing '" + (o.bracket == '{' ? "}" : "]") + "')" + caret_under(text, o.at);
  }
  if ((c == '}' || c == ']') && (e == key_after_comma || e == value_after_comma))
    return "a trailing comma before " + found + " at " + line_and_column(text, last_comma) +
           " (JSON allows no ',' after the last " + (e == key_after_comma ? "member" : "element") +
           ")" + caret_under(text, last_comma);
  if (e == colon) return here("missing ':' after the key " + in_quotes(key) + ", found " + found);
  if (e == comma_or_end && !open.empty())
    return here(std::string("missing ',' (or '") + (open.back().bracket == '{' ? "}" : "]") +
                "') before " + found);
  if ((e == key_or_end || e == key_after_comma) && c != '"')
    return here("expected a key in double quotes, found " + found);
  if (e == value || e == value_after_comma)
    return here(
        "expected a value (an object, array, string, number, true, false or null), "
        "found " +
        found);
  return here("found " + found);
}

// Puts the correctly rounded doubles back into the document, in document order (the DOM keeps
// the order of members and elements, and the scan refused duplicate keys).
void exact_doubles(json::value& v, const std::vector<double>& doubles, std::size_t& next) {
  if (v.is_double()) {
    if (next < doubles.size()) v = doubles[next];
    ++next;
  } else if (v.is_array()) {
    for (json::value& e : v.get_array()) exact_doubles(e, doubles, next);
  } else if (v.is_object()) {
    for (auto& kv : v.get_object()) exact_doubles(kv.value(), doubles, next);
  }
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
  if (ec) throw InputError(name, "", "not valid JSON: " + syntax_problem(text, used));
  if (used != text.size())
    throw InputError(
        name, "",
        "not valid JSON: extra text after the document at " + line_and_column(text, used));

  json::value doc = json::parse(text, ec);
  if (ec) throw InputError(name, "", "not valid JSON: " + ec.message());
  std::size_t next = 0;
  exact_doubles(doc, scan.handler().doubles, next);
  if (!doc.is_object())
    throw InputError(name, "", "expected a JSON object at the top level, got " + typed_text(doc));
  return std::move(doc.get_object());
}

}  // namespace spinvar::detail
