// print_summary: the terminal table of a study's result.
#include <algorithm>
#include <cmath>
#include <ostream>

#include "report/report_detail.hpp"
#include "spinvar/io/text_table.hpp"
#include "spinvar/methods/method.hpp"
#include "spinvar/report/report.hpp"

namespace spinvar {

using namespace detail;

namespace {

// First order is doubtful where its second-order term is a tenth of it or more, or where zero
// frequency or critical damping is within three of its standard deviations.
constexpr double kNonlinearityLimit = 0.1, kMarginLimit = 3.0;

// A margin at the cap (kValidityCap: no spread, or no design standard deviation changes it) is
// no limit at all: said so rather than printed as a number.
std::string margin_text(double margin) {
  return std::abs(margin) >= kValidityCap ? std::string("none") : table_number(margin);
}

void print_validity_warning(const StudyResult& r, std::ostream& os) {
  std::size_t rows = 0, doubtful = 0;
  const MomentRow* worst = nullptr;
  double worst_badness = 0.0;
  for (const MomentRow& row : r.rows) {
    if (std::isnan(row.nonlinearity)) continue;
    ++rows;
    // How far past each limit (above 1: past it). An overdamped row's damped frequency is 0
    // by definition, not by a bifurcation: only its distance to critical damping counts.
    auto over = [](double margin) { return kMarginLimit / std::max(std::abs(margin), 1e-300); };
    double badness = row.nonlinearity / kNonlinearityLimit;
    if (row.status != Status::overdamped) badness = std::max(badness, over(row.bifurcation_margin));
    badness = std::max(badness, over(row.damping_margin));
    if (!(badness > 1.0)) continue;
    ++doubtful;
    if (!worst || badness > worst_badness) worst = &row, worst_badness = badness;
  }
  if (doubtful == 0) return;
  os << "\nwarning: first order is doubtful at " << doubtful << " of " << rows
     << " points (nonlinearity above " << table_number(kNonlinearityLimit)
     << ", or zero frequency or critical damping within " << table_number(kMarginLimit)
     << " std); worst: case " << worst->case_name << ", mode " << worst->mode << ", speed "
     << table_number(worst->speed) << " rad/s, nonlinearity " << table_number(worst->nonlinearity)
     << ", bifurcation margin " << margin_text(worst->bifurcation_margin) << ", damping margin "
     << margin_text(worst->damping_margin)
     << " (columns nonlinearity, bifurcation_margin, damping_margin of the CSV)\n";
}

}  // namespace

void print_summary(const StudyResult& r, std::ostream& os) {
  const Layout l = layout_of(r);
  os << "study " << r.study << " (plugin " << r.plugin << ", " << r.threads
     << (r.threads == 1 ? " thread, " : " threads, ") << table_number(r.seconds) << " s)\n";
  const auto stats = summarise(r, l);
  if (!stats.empty()) {
    std::vector<std::vector<std::string>> t = {{"case", "method", "mode", "max std", "at speed",
                                                "mean std", "points", "evaluations", "seconds"}};
    for (const auto& s : stats)
      t.push_back({s.case_name, s.method, std::to_string(s.mode),
                   table_number(s.max_std) + (s.max_flagged ? " *" : ""),
                   table_number(s.speed_at_max), table_number(s.mean_std),
                   std::to_string(s.used) + "/" + std::to_string(s.points),
                   std::to_string(s.evaluations), table_number(s.seconds)});
    os << "\nstandard deviation of the damped frequencies (rad/s; speed in rad/s; points "
          "used/total; * the largest is a near_bifurcation point, where first order blows up)\n";
    print_table(os, t, {false, false, true, true, true, true, true, true, true});
  }
  print_validity_warning(r, os);
  if (!r.timings.empty()) {
    const auto& paper = r.paper;
    const std::string base(baseline_method);
    std::vector<std::vector<std::string>> t = {
        {"method", "seconds", "evaluations", "ratio to " + base,
         paper ? "paper ratio (" + paper->table + ")" : "paper ratio"}};
    for (const auto& m : r.timings) {
      auto ratio = ratio_to_baseline(r, m);
      std::string paper_text = "-";
      if (paper && m.method == "monte_carlo")
        paper_text = table_number(paper->ratio) + " (" + table_number(paper->first_order_seconds) +
                     " s vs " + table_number(paper->monte_carlo_seconds) + " s)";
      t.push_back({m.method, table_number(m.seconds), std::to_string(m.evaluations),
                   m.method == base ? "1" : (ratio ? table_number(*ratio) : "-"), paper_text});
    }
    os << "\ntiming (wall time over the study)\n";
    print_table(os, t, {false, true, true, true, true});
  }
  if (!r.case_timings.empty()) {
    // Like with like: per case, each method with the shared steps it needs, CPU time over all
    // threads; the paper's ratio is CPU time per example.
    const auto& paper = r.paper;
    const std::string base(baseline_method);
    std::vector<std::vector<std::string>> t = {{"case", "method", "wall s", "CPU s", "evaluations",
                                                "CPU ratio to " + base, "paper (CPU)"}};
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
                   std::to_string(c.evaluations), ratio,
                   paper && c.method == "monte_carlo" ? table_number(paper->ratio) : "-"});
    }
    os << "\ntiming per case (" << r.threads << (r.threads == 1 ? " thread" : " threads") << ")\n";
    print_table(os, t, {false, false, true, true, true, true, true});
  }
}

}  // namespace spinvar
