#pragma once
// PNG plots drawn by gnuplot into a Staging area (staging.hpp), so that they appear together
// with the report's other files on commit, or not at all.
//
//   Staging staging;
//   staging.stage_text(dir / "x.json", json_text(doc));
//   gnuplot::Plot p(dir / "x_objective.png", "objective per iteration", "objective (-)");
//   p.xlabel = "iteration";
//   p.series.push_back({"run 1", "with linespoints lw 2", gnuplot::colour(0), {{1, 3.2}, ...}});
//   gnuplot::stage_plots(staging, {p});    // or stage_pngs with a script of your own
//   staging.commit();
//
// gnuplot runs once per call with -d (no init files), its script on stdin; every error is a
// std::runtime_error that mentions gnuplot and the program name.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "spinvar/io/staging.hpp"

namespace spinvar::gnuplot {

// A double-quoted gnuplot string for titles and labels. Every text is drawn noenhanced (also
// where a log axis turns the terminal's enhanced mode on for its ticks), so only \ and " are
// escaped; line breaks and tabs become spaces.
std::string quote_text(std::string_view s);

// A single-quoted gnuplot string for a file name: no escapes, a quote is doubled.
std::string quote_path(const std::filesystem::path& p);

// The i-th of ten distinct colours, "#rrggbb", wrapping around.
const char* colour(std::size_t i);

struct Series {
  std::string title;   // in the key; empty: left out of the key
  std::string style;   // a "with ..." clause: "with lines lw 2 dt 1", "with points pt 7 ps 0.9"
  std::string colour;  // "#rrggbb"
  std::vector<std::pair<double, double>> points;  // (x, y); a non-finite y or x is a gap
  // Per point, a text drawn beside it (the style then "with labels ..."); empty: none.
  std::vector<std::string> labels = {};
  // Per point, the half height of an error bar (the style then "with yerrorbars ..."; not with
  // labels); empty: none. A non-finite one draws the point without a bar.
  std::vector<double> errors = {};
  // Per point, the upper edge of a band whose lower edge is the point's y (the style then
  // "with filledcurves ..."; not with labels or errors); empty: none.
  std::vector<double> upper = {};
  // Kept in the key without data (gnuplot's keyentry), so that the key can say what has none.
  bool key_without_data = false;
  // Drawn against the right axis (the plot's y2label), for values in another unit.
  bool right_axis = false;
  bool has_data() const;  // some point is finite
};

// Whether point i of n belongs to the dotted part of a curve drawn solid where trusted: it is
// flagged, or trusted next to a flagged point, so that the two parts join without a gap.
template <class Flagged, class Trusted>
bool on_flagged_stretch(std::size_t i, std::size_t n, Flagged flagged, Trusted trusted) {
  return flagged(i) || (trusted(i) && ((i > 0 && flagged(i - 1)) || (i + 1 < n && flagged(i + 1))));
}

// A horizontal line across the plot, e.g. a target or a bound.
struct Level {
  double y = 0.0;
  std::string title;   // in the key
  std::string style;   // "dt 2 lw 1.5"
  std::string colour;  // "#rrggbb"
};

struct Plot {
  Plot(std::filesystem::path f, std::string t, std::string y)
      : file(std::move(f)), title(std::move(t)), ylabel(std::move(y)) {}
  std::filesystem::path file;  // the final PNG name
  std::string title, ylabel;
  std::string xlabel = "speed (rad/s)";
  std::string y2label;         // the right axis's, where some series is drawn against it
  std::vector<Series> series;  // drawn in order; those without data are left out
  std::vector<Level> levels;   // drawn after the series
  bool y_from_zero = false;    // y axis from 0 (to y_max or automatic)
  std::optional<double> y_max;
  // Logarithmic axes (non-positive values are then gaps), ticked at powers of ten written
  // 10^k: with these, the plot's fixed range (x_range, y_range) best spans whole decades.
  bool log_x = false, log_y = false;
  std::optional<std::pair<double, double>> x_range, y_range;  // fixed ranges; else automatic
  std::string note;       // a label at the top left, e.g. why the range is clipped
  bool has_data() const;  // some series has data
};

// The terminal commands every script starts with: 1000 x 700 PNGs, pngcairo where gnuplot has
// it and the plain png terminal otherwise.
std::string png_terminal();

// The commands that draw `p` into the file `output` (a staged temporary, usually), from "reset"
// to "unset output". Its data go into inline blocks $d<block>, $d<block + 1>, ...; `block` is
// advanced past them, so several plots share one script.
std::string plot_script(const Plot& p, const std::filesystem::path& output, std::size_t& block);

// Runs `program` (a name searched on PATH, or a path; no arguments) with -d on `script` given on
// stdin. Throws std::runtime_error when it cannot be started, or with its exit status and the
// start of its output when it fails.
void run(const std::string& program, const std::string& script);

// Reserves a staged temporary for each of `files` (final names), asks `script` for the commands
// that write them (given the temporaries, in the same order; each plot must "set output" to its
// temporary and "unset output" after), runs gnuplot on png_terminal() + that script, and checks
// that every temporary now holds a PNG. The PNGs then belong to `staging` and appear when it
// commits; on any error (gnuplot missing or failing, a file not written) it throws, and the
// staging's destructor removes the temporaries unless something else commits them.
void stage_pngs(Staging& staging, const std::vector<std::filesystem::path>& files,
                const std::function<std::string(const std::vector<std::filesystem::path>&)>& script,
                const std::string& program = "gnuplot");

// stage_pngs for plots drawn by plot_script, one PNG per plot at its `file`; nothing when
// `plots` is empty (gnuplot is then not run at all).
void stage_plots(Staging& staging, const std::vector<Plot>& plots,
                 const std::string& program = "gnuplot");

}  // namespace spinvar::gnuplot
