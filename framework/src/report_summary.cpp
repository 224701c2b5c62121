// print_summary: the terminal table of a study's result.
#include <ostream>

#include "report_detail.hpp"
#include "spinvar/method.hpp"
#include "spinvar/report.hpp"
#include "spinvar/text_table.hpp"

namespace spinvar {

using namespace detail;

void print_summary(const StudyResult& r, std::ostream& os) {
  const Layout l = layout_of(r);
  os << "study " << r.study << " (plugin " << r.plugin << ", " << r.threads
     << (r.threads == 1 ? " thread, " : " threads, ") << table_number(r.seconds) << " s)\n";
  const auto stats = summarise(r, l);
  if (!stats.empty()) {
    std::vector<std::vector<std::string>> t = {{"case", "method", "mode", "max std", "at speed",
                                                "mean std", "points", "evaluations", "seconds"}};
    for (const auto& s : stats)
      t.push_back({s.case_name, s.method, std::to_string(s.mode), table_number(s.max_std),
                   table_number(s.speed_at_max), table_number(s.mean_std),
                   std::to_string(s.used) + "/" + std::to_string(s.points),
                   std::to_string(s.evaluations), table_number(s.seconds)});
    os << "\nstandard deviation of the natural frequencies (rad/s; speed in rad/s; points "
          "used/total)\n";
    print_table(os, t, {false, false, true, true, true, true, true, true, true});
  }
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
