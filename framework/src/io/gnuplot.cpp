#include "spinvar/io/gnuplot.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "spinvar/io/number_text.hpp"

extern char** environ;

namespace spinvar::gnuplot {

namespace fs = std::filesystem;

// Double-quoted gnuplot string; every text is drawn noenhanced, so only \ and " need escaping.
std::string quote_text(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '\\' || c == '"') out += '\\';
    out += (c == '\n' || c == '\r' || c == '\t') ? ' ' : c;
  }
  return out + '"';
}

// Single-quoted gnuplot string: no escapes at all, a quote is doubled. Used for file names.
std::string quote_path(const fs::path& p) {
  std::string out = "'";
  for (char c : p.string()) {
    if (c == '\'') out += '\'';
    out += c;
  }
  return out + '\'';
}

namespace {
const std::array<const char*, 10> palette = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e",
                                             "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22"};

}  // namespace

const char* colour(std::size_t i) { return palette[i % palette.size()]; }

bool Series::has_data() const {
  return std::any_of(points.begin(), points.end(),
                     [](const auto& p) { return std::isfinite(p.second); });
}

bool Plot::has_data() const {
  return std::any_of(series.begin(), series.end(), [](const Series& s) { return s.has_data(); });
}

std::string png_terminal() {
  // pngcairo draws far better; plain png (libgd) is the fallback on builds without cairo.
  return "if (strstrt(GPVAL_TERMINALS, \" pngcairo \") > 0) {\n"
         "  set terminal pngcairo size 1000,700 noenhanced font \"sans,11\"\n"
         "} else {\n"
         "  set terminal png size 1000,700 noenhanced\n"
         "}\n";
}

std::string plot_script(const Plot& p, const fs::path& output, std::size_t& block) {
  std::ostringstream s;
  // Texts are noenhanced one by one, so that a log axis can use the enhanced mode for its
  // superscripts while names such as "governor_min_variance" keep their underscores.
  s << "reset\n"
    << "set output " << quote_path(output) << '\n'
    << "set title " << quote_text(p.title) << " noenhanced\n"
    << "set xlabel " << quote_text(p.xlabel) << " noenhanced\n"
    << "set ylabel " << quote_text(p.ylabel) << " noenhanced\n"
    << "set grid\n"
    << "set key below center horizontal\n"
    // Room for the last tick label on the right, which would otherwise be clipped.
    << "set rmargin 6\n";
  // `reset` keeps the terminal: a script's earlier plot may have turned enhanced on.
  s << "set termoption " << (p.log_x || p.log_y ? "enhanced" : "noenhanced") << '\n';
  for (const auto& [on, axis] : {std::pair{p.log_x, 'x'}, std::pair{p.log_y, 'y'}})
    if (on)
      s << "set logscale " << axis << "\nset format " << axis << " \"10^{%L}\"\nset " << axis
        << "tics 10\nset m" << axis << "tics 10\n";
  if (p.x_range)
    s << "set xrange [" << number_text(p.x_range->first) << ':' << number_text(p.x_range->second)
      << "]\n";
  if (p.y_range)
    s << "set yrange [" << number_text(p.y_range->first) << ':' << number_text(p.y_range->second)
      << "]\n";
  else if (p.y_max)
    s << "set yrange [" << (p.y_from_zero ? "0" : "*") << ':' << number_text(*p.y_max) << "]\n";
  else if (p.y_from_zero)
    s << "set yrange [0:*]\n";
  // A right axis only where something is drawn against it; the left one then has no mirror.
  if (std::any_of(p.series.begin(), p.series.end(),
                  [](const Series& ser) { return ser.right_axis && ser.has_data(); }))
    s << "set ytics nomirror\nset y2tics\nset y2label " << quote_text(p.y2label)
      << " noenhanced\nset rmargin 10\n";
  if (!p.note.empty())
    s << "set label 1 " << quote_text(p.note)
      << " at graph 0.01, graph 0.97 left front noenhanced\n";

  auto key = [](const std::string& title) {
    return title.empty() ? std::string("notitle") : "title " + quote_text(title) + " noenhanced";
  };
  std::vector<std::string> clauses;
  for (const auto& ser : p.series) {
    if (!ser.has_data()) {
      if (ser.key_without_data && !ser.title.empty())
        clauses.push_back("keyentry " + ser.style + " lc rgb \"" + ser.colour + "\" " +
                          key(ser.title));
      continue;
    }
    const bool labelled = !ser.labels.empty();
    const bool bars = !labelled && !ser.errors.empty();
    const bool band = !labelled && !bars && !ser.upper.empty();
    const std::string name = "$d" + std::to_string(block++);
    s << name << " << EOD\n";
    // A blank line breaks a gnuplot line, so unusable points become gaps rather than zeros
    // or bridges across a failed region.
    bool gap = true;
    for (std::size_t i = 0; i < ser.points.size(); ++i) {
      const auto& [x, y] = ser.points[i];
      const bool has_upper = !band || (i < ser.upper.size() && std::isfinite(ser.upper[i]));
      if (std::isfinite(x) && std::isfinite(y) && has_upper) {
        s << number_text(x) << ' ' << number_text(y);
        if (labelled) s << ' ' << quote_text(i < ser.labels.size() ? ser.labels[i] : "");
        if (bars) {
          const double e = i < ser.errors.size() ? ser.errors[i] : 0.0;
          s << ' ' << number_text(std::isfinite(e) ? e : 0.0);
        }
        if (band) s << ' ' << number_text(ser.upper[i]);
        s << '\n';
        gap = false;
      } else if (!gap) {
        s << '\n';
        gap = true;
      }
    }
    s << "EOD\n";
    // Labels take a text colour; lines and points a line colour.
    clauses.push_back(name + (labelled || bars || band ? " using 1:2:3 " : " using 1:2 ") +
                      (ser.right_axis ? "axes x1y2 " : "") + ser.style +
                      (labelled ? " noenhanced tc rgb \"" : " lc rgb \"") + ser.colour + "\" " +
                      key(ser.title));
  }
  for (const Level& l : p.levels)
    clauses.push_back(number_text(l.y) + " with lines " + l.style + " lc rgb \"" + l.colour +
                      "\" " + key(l.title));
  s << "plot ";
  for (std::size_t i = 0; i < clauses.size(); ++i) s << (i ? ", \\\n     " : "") << clauses[i];
  s << "\nunset output\n";
  return s.str();
}

namespace {

std::string errno_text(int err) { return std::error_code(err, std::generic_category()).message(); }

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

// Runs gnuplot on `script`. The script goes through an unlinked temporary file on stdin rather
// than a pipe: no deadlock on a chatty stderr, no SIGPIPE if gnuplot dies, nothing left behind.
}  // namespace

void run(const std::string& program, const std::string& script) {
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

void stage_pngs(Staging& staging, const std::vector<fs::path>& files,
                const std::function<std::string(const std::vector<fs::path>&)>& script,
                const std::string& program) {
  std::vector<fs::path> tmps;
  for (const auto& f : files) tmps.push_back(staging.reserve(f));
  run(program, png_terminal() + script(tmps));
  for (const auto& t : tmps) staging.seal(t, "\x89PNG\r\n\x1a\n", "gnuplot ('" + program + "')");
}

void stage_plots(Staging& staging, const std::vector<Plot>& plots, const std::string& program) {
  if (plots.empty()) return;
  std::vector<fs::path> files;
  for (const auto& p : plots) files.push_back(p.file);
  stage_pngs(
      staging, files,
      [&](const std::vector<fs::path>& tmps) {
        std::string s;
        std::size_t block = 0;
        for (std::size_t i = 0; i < plots.size(); ++i) s += plot_script(plots[i], tmps[i], block);
        return s;
      },
      program);
}

}  // namespace spinvar::gnuplot
