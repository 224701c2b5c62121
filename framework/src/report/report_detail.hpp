#pragma once
// The study report's parts (internal to the library): what the result holds, laid out for the
// CSV, JSON, plot and terminal writers, each in its own file (report_*.cpp).
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spinvar/io/gnuplot.hpp"
#include "spinvar/methods/results.hpp"

namespace spinvar::detail {

inline constexpr double nan_v = std::numeric_limits<double>::quiet_NaN();

// Points whose status is ok carry a value; partial Monte Carlo rows too (the value comes from
// the samples that succeeded). Everything else is a gap, never a zero.
inline bool usable(Status s) { return s == Status::ok || s == Status::partial; }

// Cases, methods, modes and quantities in study order, plus any the rows mention that the lists
// miss.
struct Layout {
  std::vector<std::string> cases, methods;
  std::vector<int> modes;
  std::vector<Quantity> quantities;
};
Layout layout_of(const StudyResult& r);
bool has_method(const Layout& l, std::string_view m);

// The rows of one case, method, mode and quantity, by speed.
std::vector<const MomentRow*> select(const StudyResult& r, const std::string& c,
                                     const std::string& method, int mode,
                                     Quantity quantity = Quantity::frequency);

// Per quantity, case, method and mode: the largest and mean standard deviation over the rows with a
// finite std that are usable, overdamped or doubtful (report_layout.cpp).
struct Stats {
  std::string case_name, method;
  int mode = 0;
  Quantity quantity = Quantity::frequency;
  std::size_t points = 0, used = 0;  // rows, and rows with a finite std that count
  std::size_t flagged = 0;           // of those, doubtful rows (status.hpp)
  bool max_flagged = false;          // the largest std is a doubtful row's
  double max_std = nan_v, speed_at_max = nan_v, mean_std = nan_v;
  long evaluations = 0;
  double seconds = 0.0;
};
std::vector<Stats> summarise(const StudyResult& r, const Layout& l);

const MethodTiming* find_timing(const StudyResult& r, std::string_view method);

// Time of `t` over the baseline method's (first order), when both are known and the
// baseline's is positive.
std::optional<double> ratio_to_baseline(const StudyResult& r, const MethodTiming& t);

// DIR/<study>.csv, DIR/<study>_nominal.csv and DIR/<study>_critical_speeds.csv
// (report_csv.cpp).
std::string moments_csv(const StudyResult& r);
std::string nominal_csv(const StudyResult& r);
std::string critical_speeds_csv(const StudyResult& r);

// DIR/<study>.json (report_json.cpp).
std::string report_json(const StudyResult& r, const Layout& l, const std::vector<Stats>& stats);

// The PNG plots into `dir`, those without data left out (report_plots.cpp).
std::vector<gnuplot::Plot> build_plots(const StudyResult& r, const Layout& l,
                                       const std::filesystem::path& dir);

}  // namespace spinvar::detail
