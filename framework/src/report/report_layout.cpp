// What a study result holds, laid out for the report's writers.
#include <algorithm>
#include <cmath>

#include "report/report_detail.hpp"
#include "spinvar/methods/method.hpp"

namespace spinvar::detail {
namespace {

template <class T>
void add_unique(std::vector<T>& v, const T& x) {
  if (std::find(v.begin(), v.end(), x) == v.end()) v.push_back(x);
}

}  // namespace

Layout layout_of(const StudyResult& r) {
  Layout l;
  for (const auto& c : r.cases) add_unique(l.cases, c);
  for (const auto& m : r.methods) add_unique(l.methods, m);
  for (int m : r.modes) add_unique(l.modes, m);
  for (Quantity q : r.quantities) add_unique(l.quantities, q);
  for (const auto& row : r.rows) {
    add_unique(l.cases, row.case_name);
    add_unique(l.methods, row.method);
    add_unique(l.modes, row.mode);
    add_unique(l.quantities, row.quantity);
  }
  return l;
}

bool has_method(const Layout& l, std::string_view m) {
  return std::find(l.methods.begin(), l.methods.end(), m) != l.methods.end();
}

std::vector<const MomentRow*> select(const StudyResult& r, const std::string& c,
                                     const std::string& method, int mode, Quantity quantity) {
  std::vector<const MomentRow*> out;
  for (const auto& row : r.rows)
    if (row.case_name == c && row.method == method && row.mode == mode && row.quantity == quantity)
      out.push_back(&row);
  std::stable_sort(out.begin(), out.end(),
                   [](const MomentRow* a, const MomentRow* b) { return a->speed < b->speed; });
  return out;
}

// Usable rows count, and so do first order's doubtful rows (the blow-up near the
// critical speed must show in the headline number; Stats::max_flagged says so) and overdamped
// rows (a damped frequency of 0 is a value).
std::vector<Stats> summarise(const StudyResult& r, const Layout& l) {
  std::vector<Stats> out;
  for (Quantity q : l.quantities)
    for (const auto& c : l.cases)
      for (const auto& method : l.methods)
        for (int mode : l.modes) {
          auto rows = select(r, c, method, mode, q);
          if (rows.empty()) continue;
          Stats s{c, method, mode, q};
          double sum = 0.0;
          for (const MomentRow* row : rows) {
            ++s.points;
            s.evaluations += row->evaluations;
            s.seconds += row->seconds;
            const bool flagged = doubtful(row->status);
            if (!(usable(row->status) || flagged || row->status == Status::overdamped) ||
                !std::isfinite(row->std))
              continue;
            ++s.used;
            if (flagged) ++s.flagged;
            sum += row->std;
            if (std::isnan(s.max_std) || row->std > s.max_std) {
              s.max_std = row->std;
              s.speed_at_max = row->speed;
              s.max_flagged = flagged;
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

std::optional<double> ratio_to_baseline(const StudyResult& r, const MethodTiming& t) {
  const MethodTiming* fo = find_timing(r, baseline_method);
  if (fo == nullptr || &t == fo) return std::nullopt;
  if (!(fo->seconds > 0.0) || !std::isfinite(fo->seconds) || !std::isfinite(t.seconds))
    return std::nullopt;
  return t.seconds / fo->seconds;
}

}  // namespace spinvar::detail
