// print_summary: the terminal table of a study's result.
#include <algorithm>
#include <cmath>
#include <iterator>
#include <ostream>

#include "report/report_detail.hpp"
#include "spinvar/analysis/moments.hpp"
#include "spinvar/io/text_table.hpp"
#include "spinvar/methods/method.hpp"
#include "spinvar/report/report.hpp"

namespace spinvar {

using namespace detail;

namespace {

// A margin at the cap (kValidityCap: no spread, or no design standard deviation changes it) is
// no limit at all: said so rather than printed as a number.
std::string margin_text(double margin) {
  return std::abs(margin) >= kValidityCap ? std::string("none") : table_number(margin);
}

// The rows the one rule (moments.hpp) calls doubtful, by cause, as their status column says; an
// overdamped row counts where critical damping is within the limit.
void print_validity_warning(const StudyResult& r, std::ostream& os) {
  std::size_t rows = 0, doubtful_rows = 0;
  std::vector<std::pair<Status, std::size_t>> causes;
  const MomentRow* worst = nullptr;
  double worst_excess = 0.0;
  for (const MomentRow& row : r.rows) {
    if (std::isnan(row.nonlinearity)) continue;
    ++rows;
    const bool overdamped = row.status == Status::overdamped;
    const double excess = first_order_excess({.frequency = row.bifurcation_margin,
                                              .damping = row.damping_margin,
                                              .nonlinearity = row.nonlinearity,
                                              .overdamped = overdamped});
    if (!doubtful(row.status) && !(overdamped && excess > 1.0)) continue;
    ++doubtful_rows;
    auto it = std::find_if(causes.begin(), causes.end(),
                           [&](const auto& c) { return c.first == row.status; });
    if (it == causes.end())
      causes.push_back({row.status, 1});
    else
      ++it->second;
    if (!worst || excess > worst_excess) worst = &row, worst_excess = excess;
  }
  if (doubtful_rows == 0) return;
  os << "\nwarning: first order is doubtful at " << doubtful_rows << " of " << rows
     << (rows == 1 ? " point" : " points") << " (";
  for (std::size_t i = 0; i < causes.size(); ++i)
    os << (i ? ", " : "") << causes[i].second << " " << to_string(causes[i].first);
  os << "; the status column: nonlinearity above " << table_number(kNonlinearityLimit)
     << ", or zero frequency or critical damping within " << table_number(kMarginLimit)
     << " std); worst: case " << worst->case_name << ", mode " << worst->mode << ", speed "
     << table_number(per_rad_per_s(r.units) * worst->speed) << " " << to_string(r.units)
     << ", nonlinearity " << table_number(worst->nonlinearity) << ", bifurcation margin "
     << margin_text(worst->bifurcation_margin) << ", damping margin "
     << margin_text(worst->damping_margin)
     << " (columns nonlinearity, bifurcation_margin, damping_margin of the CSV)\n";
}

// One timing table: per case and method with the shared steps each needs, CPU time over all
// threads (like with like), where the run kept case timings; else per method over the study,
// wall time. One line says what the ratio is, and the paper's, when the study gives it.
void print_timing(const StudyResult& r, std::ostream& os) {
  if (r.timings.empty() && r.case_timings.empty()) return;
  const std::string base(baseline_method);
  std::vector<std::vector<std::string>> t;
  std::string ratio_is;
  if (!r.case_timings.empty()) {
    t = {{"case", "method", "wall s", "CPU s", "evaluations", "ratio"}};
    for (const CaseTiming& c : r.case_timings) {
      const CaseTiming* b = nullptr;
      for (const CaseTiming& x : r.case_timings)
        if (x.case_name == c.case_name && x.method == base) b = &x;
      std::string ratio = "-";
      if (c.method == base)
        ratio = "1";
      else if (b && b->cpu_seconds > 0)
        ratio = table_number(c.cpu_seconds / b->cpu_seconds);
      t.push_back({c.case_name, c.method, table_number(c.wall_seconds), table_number(c.cpu_seconds),
                   std::to_string(c.evaluations), ratio});
    }
    ratio_is = "CPU time over " + base + "'s for the same case, each with the steps it needs (" +
               std::to_string(r.threads) + (r.threads == 1 ? " thread)" : " threads)");
  } else {
    t = {{"method", "seconds", "evaluations", "ratio"}};
    for (const auto& m : r.timings) {
      const auto ratio = ratio_to_baseline(r, m);
      t.push_back({m.method, table_number(m.seconds), std::to_string(m.evaluations),
                   m.method == base ? "1" : (ratio ? table_number(*ratio) : "-")});
    }
    ratio_is = "wall time over " + base + "'s, over the whole study";
  }
  os << "\ntiming\n";
  std::vector<bool> right(t[0].size(), true);
  right[0] = false;
  if (!r.case_timings.empty()) right[1] = false;
  print_table(os, t, right);
  os << "ratio: " << ratio_is;
  if (const auto& paper = r.paper)
    os << "; the paper's " << paper->table << ": monte_carlo " << table_number(paper->ratio)
       << " times " << base << " (" << table_number(paper->first_order_seconds) << " s vs "
       << table_number(paper->monte_carlo_seconds) << " s, CPU time per example)";
  os << "\n";
}

// The Campbell diagram's critical speeds: one line per mode and order, the speed with its
// first-order std in each case.
void print_critical_speeds(const StudyResult& r, std::ostream& os) {
  if (r.engine_orders.empty()) return;
  const double f = per_rad_per_s(r.units);
  const std::string unit(to_string(r.units));
  const std::string first = r.cases.empty() ? "" : r.cases.front();
  std::size_t n = 0;
  for (const CriticalSpeedRow& c : r.critical_speeds) n += c.case_name == first;
  os << "\ncritical speeds (a mode's nominal damped frequency = order x speed; " << unit
     << ", +- 1 first-order std per case): " << (n == 0 ? "none in the speed range" : "") << "\n";
  for (std::size_t i = 0; i < n; ++i) {
    const CriticalSpeedRow& c = r.critical_speeds[i];
    std::ostringstream line;
    line << "  mode " << c.mode << ", order " << c.order << ": " << table_number(f * c.speed);
    for (std::size_t j = i; j < r.critical_speeds.size(); j += n) {
      const CriticalSpeedRow& x = r.critical_speeds[j];
      line << (j == i ? " (" : ", ") << x.case_name << " +- "
           << (x.status == Status::ok ? table_number(f * x.std) : std::string(to_string(x.status)));
    }
    os << line.str() << ")\n";
  }
}

// Where sampled designs were overdamped (they count with damped frequency 0, which a mean or a
// std alone does not show): one line per case and mode, over its methods.
void print_overdamped(const StudyResult& r, const Layout& l, std::ostream& os) {
  bool first = true;
  for (const std::string& c : l.cases)
    for (int mode : l.modes) {
      const MomentRow* largest = nullptr;
      std::vector<double> speeds;
      for (const MomentRow& row : r.rows) {
        if (row.case_name != c || row.mode != mode || !(row.overdamped_fraction > 0)) continue;
        if (std::find(speeds.begin(), speeds.end(), row.speed) == speeds.end())
          speeds.push_back(row.speed);
        if (!largest || row.overdamped_fraction > largest->overdamped_fraction) largest = &row;
      }
      if (!largest) continue;
      const auto [lo, hi] = std::minmax_element(speeds.begin(), speeds.end());
      const double f = per_rad_per_s(r.units);  // speeds in the study's unit
      const std::string unit(to_string(r.units));
      os << (first ? "\n" : "") << "overdamped: case " << c << ", mode " << mode
         << ": samples overdamped at "
         << (speeds.size() == 1
                 ? "speed " + table_number(f * *lo)
                 : "speeds " + table_number(f * *lo) + " to " + table_number(f * *hi))
         << " " << unit << " (" << counted(speeds.size(), "speed") << "), largest share "
         << table_number(largest->overdamped_fraction) << " (" << method_label(largest->method)
         << " at " << table_number(f * largest->speed) << " " << unit
         << "; they count with damped frequency 0, column overdamped_fraction)\n";
      first = false;
    }
}

}  // namespace

void print_summary(const StudyResult& r, std::ostream& os) {
  const Layout l = layout_of(r);
  os << "study " << r.study << " (plugin " << r.plugin << ", " << r.threads
     << (r.threads == 1 ? " thread, " : " threads, ") << table_number(r.seconds) << " s)\n";
  const auto all_stats = summarise(r, l);
  // One table per quantity: their values are not comparable.
  for (Quantity q : l.quantities) {
    std::vector<Stats> stats;
    std::copy_if(all_stats.begin(), all_stats.end(), std::back_inserter(stats),
                 [&](const Stats& s) { return s.quantity == q; });
    if (stats.empty()) continue;
    std::vector<std::vector<std::string>> t = {{"case", "method", "mode", "max std", "at speed",
                                                "mean std", "points", "evaluations", "seconds"}};
    // In the study's unit (the files hold rad/s); the damping ratio has none.
    const bool has_unit = !quantity_unit(q).empty();
    const double f = per_rad_per_s(r.units), fv = has_unit ? f : 1.0;
    const std::string unit(to_string(r.units));
    for (const auto& s : stats)
      t.push_back({s.case_name, s.method, std::to_string(s.mode),
                   table_number(fv * s.max_std) + (s.max_flagged ? " *" : ""),
                   table_number(f * s.speed_at_max), table_number(fv * s.mean_std),
                   std::to_string(s.used) + "/" + std::to_string(s.points),
                   std::to_string(s.evaluations), table_number(s.seconds)});
    const bool starred =
        std::any_of(stats.begin(), stats.end(), [](const auto& s) { return s.max_flagged; });
    os << "\nstandard deviation of the " << names_of(q).plural << " ("
       << (has_unit ? unit : "no unit") << "; speed in " << unit << "; points used/total"
       << (starred ? "; * the largest is at a point where first order is doubtful" : "") << ")\n";
    print_table(os, t, {false, false, true, true, true, true, true, true, true});
  }
  print_critical_speeds(r, os);
  print_overdamped(r, l, os);
  print_validity_warning(r, os);
  print_timing(r, os);
}

}  // namespace spinvar
