#include "spinvar/report.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>

extern char** environ;

namespace spinvar {
namespace {

namespace fs = std::filesystem;
namespace json = boost::json;

constexpr double nan_v = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------- numbers and text

// Shortest text that reads back to the same double (exact round trip, unlike %.15g, and
// shorter than %.17g for values such as 0.1).
std::string number(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  std::array<char, 64> buf{};
  auto res = std::to_chars(buf.data(), buf.data() + buf.size(), x);
  return std::string(buf.data(), res.ptr);
}

std::string csv_field(std::string_view s) {
  if (s.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(s);
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + '"';
}

std::string errno_text(int err) { return std::error_code(err, std::generic_category()).message(); }

// Points whose status is ok carry a value; partial Monte Carlo rows too (the value comes from
// the samples that succeeded). Everything else is a gap, never a zero.
bool usable(Status s) { return s == Status::ok || s == Status::partial; }

std::string method_label(std::string_view m) {
  if (m == "first_order") return "first order";
  if (m == "monte_carlo") return "Monte Carlo";
  return std::string(m);
}

// ---------------------------------------------------------------- files

mode_t creation_mode() {
  // mkstemp creates 0600; give the final files what open(0666) would under the umask. The
  // umask is read from /proc because umask() can only be read by setting it, which races with
  // other threads creating files.
  mode_t mask = 022;
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("Umask:", 0) == 0) {
      mask = static_cast<mode_t>(std::strtoul(line.c_str() + 6, nullptr, 8));
      break;
    }
  return static_cast<mode_t>(0666 & ~mask);
}

void write_all(int fd, std::string_view data) {
  while (!data.empty()) {
    ssize_t n = ::write(fd, data.data(), data.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::system_error(errno, std::generic_category());
    }
    data.remove_prefix(static_cast<std::size_t>(n));
  }
}

void fsync_directory(const fs::path& dir) {
  // Best effort: makes the renames durable; there is nothing to undo if it fails.
  int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

// Temporaries for a set of files, renamed into place together by commit(); whatever has not
// been committed is removed on destruction.
class Staging {
 public:
  Staging() = default;
  Staging(const Staging&) = delete;
  Staging& operator=(const Staging&) = delete;
  ~Staging() { discard(); }

  // Creates an empty temporary beside `final` and returns its path.
  fs::path reserve(const fs::path& final) {
    int fd = create(final);
    ::close(fd);
    return entries_.back().tmp;
  }

  void stage_text(const fs::path& final, std::string_view contents) {
    int fd = create(final);
    try {
      write_all(fd, contents);
      if (::fsync(fd) != 0) throw std::system_error(errno, std::generic_category());
    } catch (const std::system_error& e) {
      ::close(fd);
      throw std::runtime_error("cannot write " + final.string() + ": " + e.code().message());
    }
    if (::close(fd) != 0)
      throw std::runtime_error("cannot write " + final.string() + ": " + errno_text(errno));
  }

  // Flushes a temporary that another program wrote, checking it starts with `signature`.
  void seal(const fs::path& tmp, std::string_view signature, const std::string& writer) {
    const Entry& e = entry(tmp);
    int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0)
      throw std::runtime_error("cannot read " + e.final.string() + ": " + errno_text(errno));
    std::string head(signature.size(), '\0');
    ssize_t n = ::read(fd, head.data(), head.size());
    bool ok = n == static_cast<ssize_t>(head.size()) && head == signature;
    int sync_err = ::fsync(fd) == 0 ? 0 : errno;
    ::close(fd);
    if (!ok) throw std::runtime_error(writer + " did not write " + e.final.string());
    if (sync_err != 0)
      throw std::runtime_error("cannot write " + e.final.string() + ": " + errno_text(sync_err));
  }

  std::vector<fs::path> commit() {
    std::vector<fs::path> done;
    for (std::size_t i = 0; i < entries_.size(); ++i) {
      std::error_code ec;
      fs::rename(entries_[i].tmp, entries_[i].final, ec);
      if (ec) {
        // Roll back so that the set stays all-or-nothing: the files already renamed are new,
        // so removing them leaves no mix of this run and an older one.
        for (std::size_t j = 0; j < i; ++j) fs::remove(entries_[j].final, ec);
        const std::string name = entries_[i].final.string();
        entries_.erase(entries_.begin(), entries_.begin() + static_cast<std::ptrdiff_t>(i));
        throw std::runtime_error("cannot write " + name + ": " + ec.message());
      }
      done.push_back(entries_[i].final);
    }
    std::vector<fs::path> dirs;
    for (const auto& e : entries_)
      if (std::find(dirs.begin(), dirs.end(), e.final.parent_path()) == dirs.end())
        dirs.push_back(e.final.parent_path());
    for (const auto& d : dirs) fsync_directory(d);
    entries_.clear();
    return done;
  }

 private:
  struct Entry {
    fs::path tmp, final;
  };

  int create(const fs::path& final) {
    // Hidden and beside the target, so that the rename stays on one file system.
    fs::path tmpl = final.parent_path() / ("." + final.filename().string() + ".tmp-XXXXXX");
    std::string buf = tmpl.string();
    int fd = ::mkostemp(buf.data(), O_CLOEXEC);
    if (fd < 0)
      throw std::runtime_error("cannot write " + final.string() + ": " + errno_text(errno));
    entries_.push_back({fs::path(buf), final});
    if (::fchmod(fd, mode_) != 0) {
      int err = errno;
      ::close(fd);
      throw std::runtime_error("cannot write " + final.string() + ": " + errno_text(err));
    }
    return fd;
  }

  const Entry& entry(const fs::path& tmp) const {
    for (const auto& e : entries_)
      if (e.tmp == tmp) return e;
    throw std::logic_error("not a staged file: " + tmp.string());
  }

  void discard() noexcept {
    for (const auto& e : entries_) ::unlink(e.tmp.c_str());
    entries_.clear();
  }

  std::vector<Entry> entries_;
  mode_t mode_ = creation_mode();
};

// ---------------------------------------------------------------- what the result holds

// Cases, methods and modes in study order, plus any the rows mention that the lists miss.
struct Layout {
  std::vector<std::string> cases, methods;
  std::vector<int> modes;
};

template <class T>
void add_unique(std::vector<T>& v, const T& x) {
  if (std::find(v.begin(), v.end(), x) == v.end()) v.push_back(x);
}

Layout layout_of(const StudyResult& r) {
  Layout l;
  for (const auto& c : r.cases) add_unique(l.cases, c);
  for (const auto& m : r.methods) add_unique(l.methods, m);
  for (int m : r.modes) add_unique(l.modes, m);
  for (const auto& row : r.rows) {
    add_unique(l.cases, row.case_name);
    add_unique(l.methods, row.method);
    add_unique(l.modes, row.mode);
  }
  return l;
}

bool has_method(const Layout& l, std::string_view m) {
  return std::find(l.methods.begin(), l.methods.end(), m) != l.methods.end();
}

// The rows of one case, method and mode, by speed.
std::vector<const MomentRow*> select(const StudyResult& r, const std::string& c,
                                     const std::string& method, int mode) {
  std::vector<const MomentRow*> out;
  for (const auto& row : r.rows)
    if (row.case_name == c && row.method == method && row.mode == mode) out.push_back(&row);
  std::stable_sort(out.begin(), out.end(),
                   [](const MomentRow* a, const MomentRow* b) { return a->speed < b->speed; });
  return out;
}

struct Stats {
  std::string case_name, method;
  int mode = 0;
  std::size_t points = 0, used = 0;  // rows, and rows with a usable finite std
  double max_std = nan_v, speed_at_max = nan_v, mean_std = nan_v;
  long evaluations = 0;
  double seconds = 0.0;
};

// Only usable rows count, so that a first-order blow-up flagged near_bifurcation does not
// become the headline number.
std::vector<Stats> summarize(const StudyResult& r, const Layout& l) {
  std::vector<Stats> out;
  for (const auto& c : l.cases)
    for (const auto& method : l.methods)
      for (int mode : l.modes) {
        auto rows = select(r, c, method, mode);
        if (rows.empty()) continue;
        Stats s{c, method, mode};
        double sum = 0.0;
        for (const MomentRow* row : rows) {
          ++s.points;
          s.evaluations += row->evaluations;
          s.seconds += row->seconds;
          if (!usable(row->status) || !std::isfinite(row->std)) continue;
          ++s.used;
          sum += row->std;
          if (std::isnan(s.max_std) || row->std > s.max_std) {
            s.max_std = row->std;
            s.speed_at_max = row->speed;
          }
        }
        if (s.used > 0) s.mean_std = sum / static_cast<double>(s.used);
        out.push_back(s);
      }
  return out;
}

const MethodTiming* find_timing(const StudyResult& r, std::string_view method) {
  for (const auto& t : r.timings)
    if (t.method == method) return &t;
  return nullptr;
}

// Time of `t` over first order's, when both are known and first order's is positive.
std::optional<double> ratio_to_first_order(const StudyResult& r, const MethodTiming& t) {
  const MethodTiming* fo = find_timing(r, "first_order");
  if (fo == nullptr || &t == fo) return std::nullopt;
  if (!(fo->seconds > 0.0) || !std::isfinite(fo->seconds) || !std::isfinite(t.seconds))
    return std::nullopt;
  return t.seconds / fo->seconds;
}

// ---------------------------------------------------------------- CSV

std::string moments_csv(const StudyResult& r) {
  std::string out =
      "case,speed,mode,method,mean,std,mean_se,std_se,damping_ratio,evaluations,seconds,status\n";
  for (const auto& row : r.rows) {
    out += csv_field(row.case_name) + ',' + number(row.speed) + ',' + std::to_string(row.mode) +
           ',' + csv_field(row.method) + ',' + number(row.mean) + ',' + number(row.std) + ',' +
           number(row.mean_se) + ',' + number(row.std_se) + ',' + number(row.damping_ratio) + ',' +
           std::to_string(row.evaluations) + ',' + number(row.seconds) + ',' +
           std::string(to_string(row.status)) + '\n';
  }
  return out;
}

std::string nominal_csv(const StudyResult& r) {
  std::string out = "speed,status,stable";
  for (const auto& name : r.output_names) out += ',' + csv_field(name);
  for (const char* prefix : {"frequency_", "damping_ratio_", "mode_status_"})
    for (int m : r.modes) out += ',' + csv_field(prefix + std::to_string(m));
  out += '\n';
  // A row shorter than the header (e.g. no equilibrium, so no outputs) gets empty fields.
  auto values = [&](const std::vector<double>& v, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) out += ',' + (i < v.size() ? number(v[i]) : "");
  };
  for (const auto& row : r.nominal) {
    out += number(row.speed) + ',' + std::string(to_string(row.status)) + ',' +
           (row.stable ? "true" : "false");
    values(row.outputs, r.output_names.size());
    values(row.frequencies, r.modes.size());
    values(row.damping_ratios, r.modes.size());
    for (std::size_t i = 0; i < r.modes.size(); ++i)
      out += ',' + (i < row.mode_status.size() ? std::string(to_string(row.mode_status[i])) : "");
    out += '\n';
  }
  return out;
}

// ---------------------------------------------------------------- JSON

json::value num(double x) {
  if (!std::isfinite(x)) return nullptr;
  return x;
}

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
      std::string s = number(d);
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

void write_json(std::string& out, const json::value& v, int indent);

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

std::string report_json(const StudyResult& r, const Layout& l, const std::vector<Stats>& stats) {
  json::object o;
  o["study"] = r.study;
  o["plugin"] = r.plugin;
  o["threads"] = r.threads;
  o["seconds"] = num(r.seconds);
  o["settings"] = r.settings;

  json::array timings;
  json::object ratios;
  for (const auto& t : r.timings) {
    timings.push_back(json::object{
        {"method", t.method}, {"seconds", num(t.seconds)}, {"evaluations", t.evaluations}});
    if (t.method == "first_order" || !find_timing(r, "first_order")) continue;
    auto ratio = ratio_to_first_order(r, t);
    ratios[t.method + "/first_order"] = ratio ? num(*ratio) : json::value(nullptr);
  }
  o["timings"] = std::move(timings);
  o["ratios"] = std::move(ratios);
  if (const auto& p = r.paper)
    o["paper_ratio"] = json::object{{"monte_carlo/first_order", p->ratio},
                                    {"first_order_seconds", p->first_order_seconds},
                                    {"monte_carlo_seconds", p->monte_carlo_seconds},
                                    {"table", p->table}};

  json::array cases, methods, modes, outputs;
  for (const auto& c : l.cases) cases.push_back(json::string(c));
  for (const auto& m : l.methods) methods.push_back(json::string(m));
  for (int m : l.modes) modes.push_back(m);
  for (const auto& n : r.output_names) outputs.push_back(json::string(n));
  o["cases"] = std::move(cases);
  o["methods"] = std::move(methods);
  o["modes"] = std::move(modes);
  o["output_names"] = std::move(outputs);

  json::array summary;
  for (const auto& s : stats)
    summary.push_back(json::object{{"case", s.case_name},
                                   {"method", s.method},
                                   {"mode", s.mode},
                                   {"max_std", num(s.max_std)},
                                   {"speed_at_max_std", num(s.speed_at_max)},
                                   {"mean_std", num(s.mean_std)},
                                   {"points", s.points},
                                   {"used_points", s.used},
                                   {"evaluations", s.evaluations},
                                   {"seconds", num(s.seconds)}});
  o["summary"] = std::move(summary);

  std::string out;
  write_json(out, o, 0);
  return out + '\n';
}

// ---------------------------------------------------------------- plots

// Double-quoted gnuplot string; the terminal is noenhanced, so only \ and " need escaping.
std::string gp_string(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '\\' || c == '"') out += '\\';
    out += (c == '\n' || c == '\r' || c == '\t') ? ' ' : c;
  }
  return out + '"';
}

// Single-quoted gnuplot string: no escapes at all, a quote is doubled. Used for file names.
std::string gp_path(const fs::path& p) {
  std::string out = "'";
  for (char c : p.string()) {
    if (c == '\'') out += '\'';
    out += c;
  }
  return out + '\'';
}

const std::array<const char*, 10> palette = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e",
                                             "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22"};

const char* colour(std::size_t i) { return palette[i % palette.size()]; }

// first_order lines, analytic dashed lines, Monte Carlo points (the paper's convention).
std::string method_style(std::string_view method) {
  if (method == "first_order") return "with lines lw 2 dt 1";
  if (method == "analytic") return "with lines lw 2 dt 2";
  if (method == "monte_carlo") return "with points pt 7 ps 0.9";
  return "with linespoints lw 1 dt 3 pt 6 ps 0.8";
}

struct Series {
  std::string title;  // empty: left out of the key
  std::string style;
  std::string colour;
  std::vector<std::pair<double, double>> points;  // NaN y: a gap
  bool has_data() const {
    return std::any_of(points.begin(), points.end(),
                       [](const auto& p) { return std::isfinite(p.second); });
  }
};

struct Plot {
  Plot(fs::path f, std::string t, std::string y)
      : file(std::move(f)), title(std::move(t)), ylabel(std::move(y)) {}
  fs::path file;  // final name
  std::string title, ylabel;
  std::vector<Series> series;
  bool y_from_zero = false;
  std::optional<double> y_max;
  std::string note;
  bool has_data() const {
    return std::any_of(series.begin(), series.end(), [](const Series& s) { return s.has_data(); });
  }
};

std::string plot_script(const Plot& p, const fs::path& output, std::size_t& block) {
  std::ostringstream s;
  s << "reset\n"
    << "set output " << gp_path(output) << '\n'
    << "set title " << gp_string(p.title) << '\n'
    << "set xlabel \"speed (rad/s)\"\n"
    << "set ylabel " << gp_string(p.ylabel) << '\n'
    << "set grid\n"
    << "set key below center horizontal\n";
  if (p.y_max)
    s << "set yrange [" << (p.y_from_zero ? "0" : "*") << ':' << number(*p.y_max) << "]\n";
  else if (p.y_from_zero)
    s << "set yrange [0:*]\n";
  if (!p.note.empty())
    s << "set label 1 " << gp_string(p.note) << " at graph 0.01, graph 0.97 left front\n";

  std::vector<std::string> clauses;
  for (const auto& ser : p.series) {
    if (!ser.has_data()) continue;
    const std::string name = "$d" + std::to_string(block++);
    s << name << " << EOD\n";
    // A blank line breaks a gnuplot line, so unusable points become gaps rather than zeros
    // or bridges across a failed region.
    bool gap = true;
    for (const auto& [x, y] : ser.points) {
      if (std::isfinite(x) && std::isfinite(y)) {
        s << number(x) << ' ' << number(y) << '\n';
        gap = false;
      } else if (!gap) {
        s << '\n';
        gap = true;
      }
    }
    s << "EOD\n";
    clauses.push_back(name + " using 1:2 " + ser.style + " lc rgb \"" + ser.colour + "\" " +
                      (ser.title.empty() ? "notitle" : "title " + gp_string(ser.title)));
  }
  s << "plot ";
  for (std::size_t i = 0; i < clauses.size(); ++i) s << (i ? ", \\\n     " : "") << clauses[i];
  s << "\nunset output\n";
  return s.str();
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  std::size_t k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, k == 0 ? 0 : k - 1)];
}

// A first-order std that blows up near a bifurcation would squash everything else to the axis.
// The cap is 1.5x the larger of (a) the largest std of the other methods, which are trusted
// there, and (b) the 90th percentile of every plotted std, so a few spiking speeds (<10%) are
// cut off while a curve that is honestly larger everywhere is still shown whole. It applies
// only when something exceeds it, and the plot says so.
void clip_std(Plot& p, const std::vector<bool>& is_first_order) {
  std::vector<double> all;
  double others = 0.0, fo_max = 0.0;
  for (std::size_t i = 0; i < p.series.size(); ++i)
    for (const auto& pt : p.series[i].points) {
      if (!std::isfinite(pt.second)) continue;
      all.push_back(pt.second);
      double& m = is_first_order[i] ? fo_max : others;
      m = std::max(m, pt.second);
    }
  if (all.empty()) return;
  const double cap = 1.5 * std::max(others, percentile(all, 0.9));
  const double top = *std::max_element(all.begin(), all.end());
  if (!(cap > 0.0) || top <= cap) return;
  p.y_max = cap;
  std::ostringstream note;
  note << std::setprecision(3) << "y range clipped at " << cap << " rad/s; "
       << (fo_max >= top ? "first order" : "the largest std") << " reaches " << top << " rad/s";
  p.note = note.str();
}

std::vector<Plot> build_plots(const StudyResult& r, const Layout& l, const fs::path& dir) {
  std::vector<Plot> plots;
  auto path = [&](const std::string& suffix) { return dir / (r.study + suffix + ".png"); };
  std::vector<const NominalRow*> nominal;
  for (const auto& n : r.nominal) nominal.push_back(&n);
  std::stable_sort(nominal.begin(), nominal.end(),
                   [](const NominalRow* a, const NominalRow* b) { return a->speed < b->speed; });

  // 1. Equilibrium (paper Fig. 2). An unstable equilibrium still exists, so it is drawn.
  {
    Plot p{path("_equilibrium"), r.study + ": equilibrium vs speed",
           "equilibrium coordinate (rad for angles)"};
    for (std::size_t k = 0; k < r.output_names.size(); ++k) {
      Series s{r.output_names[k], "with lines lw 2", colour(k), {}};
      for (const NominalRow* n : nominal) {
        bool ok =
            (n->status == Status::ok || n->status == Status::unstable) && k < n->outputs.size();
        s.points.emplace_back(n->speed, ok ? n->outputs[k] : nan_v);
      }
      p.series.push_back(std::move(s));
    }
    plots.push_back(std::move(p));
  }

  // 2. Nominal natural frequencies (Fig. 3).
  {
    Plot p{path("_frequencies"), r.study + ": nominal natural frequencies vs speed",
           "natural frequency (rad/s)"};
    p.y_from_zero = true;
    for (std::size_t k = 0; k < r.modes.size(); ++k) {
      Series s{"mode " + std::to_string(r.modes[k]), "with lines lw 2", colour(k), {}};
      for (const NominalRow* n : nominal) {
        bool ok = k < n->frequencies.size() && k < n->mode_status.size() &&
                  n->mode_status[k] == Status::ok;
        s.points.emplace_back(n->speed, ok ? n->frequencies[k] : nan_v);
      }
      p.series.push_back(std::move(s));
    }
    plots.push_back(std::move(p));
  }

  // 3. Means (Fig. 4): colour per case, style per method; one key entry per case and method.
  {
    Plot p{path("_mean"), r.study + ": mean natural frequency vs speed",
           "mean natural frequency (rad/s)"};
    p.y_from_zero = true;
    for (std::size_t c = 0; c < l.cases.size(); ++c)
      for (const auto& method : l.methods) {
        bool titled = false;
        for (int mode : l.modes) {
          Series s{"", method_style(method), colour(c), {}};
          for (const MomentRow* row : select(r, l.cases[c], method, mode))
            s.points.emplace_back(row->speed, usable(row->status) ? row->mean : nan_v);
          if (!s.has_data()) continue;
          if (!titled) s.title = l.cases[c] + ", " + method_label(method);
          titled = true;
          p.series.push_back(std::move(s));
        }
      }
    plots.push_back(std::move(p));
  }

  // 4. Standard deviations (Figs. 5-8): first order against each other method, per mode.
  std::vector<std::string> others;
  for (const auto& m : l.methods)
    if (m != "first_order") others.push_back(m);
  const bool fo = has_method(l, "first_order");
  auto std_series = [&](const std::string& c, std::size_t ci, const std::string& method, int mode) {
    Series s{c + ", " + method_label(method), method_style(method), colour(ci), {}};
    for (const MomentRow* row : select(r, c, method, mode))
      s.points.emplace_back(row->speed, usable(row->status) ? row->std : nan_v);
    return s;
  };
  for (int mode : l.modes) {
    const std::string m = std::to_string(mode);
    auto make = [&](const std::string& suffix, const std::string& title,
                    const std::optional<std::string>& other) {
      Plot p{path(suffix), title, "std of natural frequency (rad/s)"};
      p.y_from_zero = true;
      std::vector<bool> is_fo;
      for (std::size_t c = 0; c < l.cases.size(); ++c) {
        if (fo) {
          p.series.push_back(std_series(l.cases[c], c, "first_order", mode));
          is_fo.push_back(true);
        }
        if (other) {
          p.series.push_back(std_series(l.cases[c], c, *other, mode));
          is_fo.push_back(false);
        }
      }
      clip_std(p, is_fo);
      plots.push_back(std::move(p));
    };
    if (others.empty()) {
      make("_std_mode" + m, r.study + ": std of mode " + m + " natural frequency, first order", {});
    } else {
      for (const auto& o : others)
        make("_std_mode" + m + "_" + o,
             r.study + ": std of mode " + m + " natural frequency, " +
                 (fo ? "first order vs " + method_label(o) : method_label(o)),
             o);
    }
  }

  // 5. Damping ratios, only when the model has damping.
  bool damped = std::any_of(r.rows.begin(), r.rows.end(), [](const MomentRow& row) {
    return std::isfinite(row.damping_ratio) && row.damping_ratio != 0.0;
  });
  bool nominal_damped = false;
  for (const NominalRow* n : nominal)
    for (double z : n->damping_ratios)
      nominal_damped = nominal_damped || (std::isfinite(z) && z != 0.0);
  if (damped || nominal_damped) {
    Plot p{path("_damping"), r.study + ": damping ratio vs speed", "damping ratio (-)"};
    if (nominal_damped) {
      for (std::size_t k = 0; k < r.modes.size(); ++k) {
        Series s{"nominal, mode " + std::to_string(r.modes[k]), "with lines lw 2", colour(k), {}};
        for (const NominalRow* n : nominal) {
          bool ok = k < n->damping_ratios.size() && k < n->mode_status.size() &&
                    n->mode_status[k] == Status::ok;
          s.points.emplace_back(n->speed, ok ? n->damping_ratios[k] : nan_v);
        }
        p.series.push_back(std::move(s));
      }
    } else {
      // No nominal data: the mean damping ratio of the first method, per case and mode.
      for (std::size_t c = 0; c < l.cases.size(); ++c)
        for (std::size_t k = 0; k < l.modes.size(); ++k) {
          Series s{l.cases[c] + ", mode " + std::to_string(l.modes[k]),
                   k == 0 ? "with lines lw 2 dt 1" : "with lines lw 2 dt 2",
                   colour(c),
                   {}};
          for (const MomentRow* row : select(r, l.cases[c], l.methods.front(), l.modes[k]))
            s.points.emplace_back(row->speed, usable(row->status) ? row->damping_ratio : nan_v);
          p.series.push_back(std::move(s));
        }
    }
    plots.push_back(std::move(p));
  }

  std::erase_if(plots, [](const Plot& p) { return !p.has_data(); });
  return plots;
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

// Runs gnuplot on `script`. The script goes through an unlinked temporary file on stdin rather
// than a pipe: no deadlock on a chatty stderr, no SIGPIPE if gnuplot dies, nothing left behind.
void run_gnuplot(const std::string& program, const std::string& script) {
  const std::string who = "gnuplot ('" + program + "')";
  if (program.empty()) throw std::runtime_error("no gnuplot program given");
  File in(std::tmpfile()), err(std::tmpfile());
  if (!in || !err)
    throw std::runtime_error("cannot run " + who + ": no temporary file: " + errno_text(errno));
  if (std::fwrite(script.data(), 1, script.size(), in.get()) != script.size() ||
      std::fflush(in.get()) != 0 || std::fseek(in.get(), 0, SEEK_SET) != 0)
    throw std::runtime_error("cannot run " + who +
                             ": cannot write its script: " + errno_text(errno));

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fileno(in.get()), 0);
  posix_spawn_file_actions_adddup2(&actions, fileno(err.get()), 1);
  posix_spawn_file_actions_adddup2(&actions, fileno(err.get()), 2);
  // -d: no ~/.gnuplot or system init file, so the plots do not depend on who runs the study.
  std::string arg0 = program, arg1 = "-d";
  char* argv[] = {arg0.data(), arg1.data(), nullptr};
  pid_t pid = 0;
  int rc = ::posix_spawnp(&pid, program.c_str(), &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error("cannot run " + who + ": " + errno_text(rc));

  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR)
      throw std::runtime_error("cannot wait for " + who + ": " + errno_text(errno));
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;

  std::string text;
  std::rewind(err.get());
  std::array<char, 4096> buf{};
  for (std::size_t n;
       (n = std::fread(buf.data(), 1, buf.size(), err.get())) > 0 && text.size() < 2000;)
    text.append(buf.data(), n);
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
  if (text.size() > 1000) text = text.substr(0, 1000) + "...";
  std::string what = WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                                       : "signal " + std::to_string(WTERMSIG(status));
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127) what += ", not found?";
  throw std::runtime_error(who + " failed (" + what + ")" + (text.empty() ? "" : ": " + text));
}

void check_study_name(const std::string& name) {
  if (name.empty() || name == "." || name == ".." ||
      name.find_first_of(std::string_view("/\0", 2)) != std::string::npos)
    throw std::runtime_error("study name '" + name + "' cannot be used as a file name");
}

// Four significant digits, but no exponent for large times such as 3286 s or 12345 s.
std::string fixed(double x) {
  if (!std::isfinite(x)) return "-";
  std::ostringstream s;
  if (std::fabs(x) >= 1e4 && std::fabs(x) < 1e12)
    s << std::fixed << std::setprecision(0) << x;
  else
    s << std::setprecision(4) << x;
  return s.str();
}

// Left-aligned text columns, right-aligned numeric ones.
void print_table(std::ostream& os, const std::vector<std::vector<std::string>>& rows,
                 const std::vector<bool>& right) {
  std::vector<std::size_t> width(rows.front().size(), 0);
  for (const auto& row : rows)
    for (std::size_t i = 0; i < row.size(); ++i) width[i] = std::max(width[i], row[i].size());
  for (const auto& row : rows) {
    std::string line;
    for (std::size_t i = 0; i < row.size(); ++i) {
      std::string pad(width[i] - row[i].size(), ' ');
      line += (i ? "  " : "") + (right[i] ? pad + row[i] : row[i] + pad);
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    os << line << '\n';
  }
}

}  // namespace

void write_file_atomically(const fs::path& path, std::string_view contents) {
  Staging staging;
  staging.stage_text(path, contents);
  staging.commit();
}

std::vector<fs::path> write_report(const StudyResult& r, const fs::path& dir,
                                   const ReportOptions& options) {
  check_study_name(r.study);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create directory " + dir.string() + ": " + ec.message());
  if (!fs::is_directory(dir, ec))
    throw std::runtime_error("cannot create directory " + dir.string() + ": not a directory");

  const Layout l = layout_of(r);
  const auto stats = summarize(r, l);
  Staging staging;
  staging.stage_text(dir / (r.study + ".csv"), moments_csv(r));
  staging.stage_text(dir / (r.study + "_nominal.csv"), nominal_csv(r));
  staging.stage_text(dir / (r.study + ".json"), report_json(r, l, stats));

  if (options.plots) {
    const auto plots = build_plots(r, l, dir);
    if (!plots.empty()) {
      // pngcairo draws far better; plain png (libgd) is the fallback on builds without cairo.
      std::string script =
          "if (strstrt(GPVAL_TERMINALS, \" pngcairo \") > 0) {\n"
          "  set terminal pngcairo size 1000,700 noenhanced font \"sans,11\"\n"
          "} else {\n"
          "  set terminal png size 1000,700 noenhanced\n"
          "}\n";
      std::vector<fs::path> tmps;
      std::size_t block = 0;
      for (const auto& p : plots) {
        tmps.push_back(staging.reserve(p.file));
        script += plot_script(p, tmps.back(), block);
      }
      run_gnuplot(options.gnuplot, script);
      for (const auto& t : tmps)
        staging.seal(t, "\x89PNG\r\n\x1a\n", "gnuplot ('" + options.gnuplot + "')");
    }
  }
  return staging.commit();
}

void print_summary(const StudyResult& r, std::ostream& os) {
  const Layout l = layout_of(r);
  os << "study " << r.study << " (plugin " << r.plugin << ", " << r.threads
     << (r.threads == 1 ? " thread, " : " threads, ") << fixed(r.seconds) << " s)\n";
  const auto stats = summarize(r, l);
  if (!stats.empty()) {
    std::vector<std::vector<std::string>> t = {{"case", "method", "mode", "max std", "at speed",
                                                "mean std", "points", "evaluations", "seconds"}};
    for (const auto& s : stats)
      t.push_back({s.case_name, s.method, std::to_string(s.mode), fixed(s.max_std),
                   fixed(s.speed_at_max), fixed(s.mean_std),
                   std::to_string(s.used) + "/" + std::to_string(s.points),
                   std::to_string(s.evaluations), fixed(s.seconds)});
    os << "\nstandard deviation of the natural frequencies (rad/s; speed in rad/s; points "
          "used/total)\n";
    print_table(os, t, {false, false, true, true, true, true, true, true, true});
  }
  if (!r.timings.empty()) {
    const auto& paper = r.paper;
    std::vector<std::vector<std::string>> t = {
        {"method", "seconds", "evaluations", "ratio to first_order",
         paper ? "paper ratio (" + paper->table + ")" : "paper ratio"}};
    for (const auto& m : r.timings) {
      auto ratio = ratio_to_first_order(r, m);
      std::string paper_text = "-";
      if (paper && m.method == "monte_carlo")
        paper_text = fixed(paper->ratio) + " (" + fixed(paper->first_order_seconds) + " s vs " +
                     fixed(paper->monte_carlo_seconds) + " s)";
      t.push_back({m.method, fixed(m.seconds), std::to_string(m.evaluations),
                   m.method == "first_order" ? "1" : (ratio ? fixed(*ratio) : "-"), paper_text});
    }
    os << "\ntiming\n";
    print_table(os, t, {false, true, true, true, true});
  }
}

}  // namespace spinvar
