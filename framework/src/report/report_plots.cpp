// The study's PNG plots (the paper's Figs. 2-8 and the damping ratio), built for gnuplot.hpp.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "report/report_detail.hpp"
#include "spinvar/methods/method.hpp"

namespace spinvar::detail {
namespace {

namespace fs = std::filesystem;
using gnuplot::colour;
using gnuplot::Plot;
using gnuplot::Series;

// Each method's curves as its table entry says (first order lines, analytic dashed, Monte
// Carlo points: the paper's convention); a name outside the table gets dotted linespoints.
std::string method_style(std::string_view method) {
  if (const Method* m = find_method(method)) return std::string(m->plot_style);
  return "with linespoints lw 1 dt 3 pt 6 ps 0.8";
}

// A sampling method's points with their +-2 standard error bars (from the rows' `se`), where
// its style draws points and some row has an error; `unit` per rad/s, as the points.
void add_error_bars(Series& s, const std::vector<const MomentRow*>& rows, double MomentRow::*se,
                    double unit) {
  const std::string points = "with points";
  if (s.style.rfind(points, 0) != 0) return;
  if (std::none_of(rows.begin(), rows.end(), [&](const MomentRow* r) { return r->*se > 0; }))
    return;
  s.style = "with yerrorbars" + s.style.substr(points.size());
  for (const MomentRow* r : rows) s.errors.push_back(2.0 * unit * (r->*se));
  if (!s.title.empty()) s.title += " (+-2 s.e.)";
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
void clip_std(Plot& p, const std::vector<bool>& is_first_order, const std::string& unit) {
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
  note << std::setprecision(3) << "y range clipped at " << cap << " " << unit << "; "
       << (fo_max >= top ? "first order" : "the largest std") << " reaches " << top << " " << unit;
  p.note = note.str();
}

}  // namespace

std::vector<Plot> build_plots(const StudyResult& r, const Layout& l, const fs::path& dir) {
  std::vector<Plot> plots;
  // Shown in the study's unit (the files hold rad/s).
  const double f = per_rad_per_s(r.units);
  const std::string unit(to_string(r.units));
  auto path = [&](const std::string& suffix) { return dir / (r.study + suffix + ".png"); };
  std::vector<const NominalRow*> nominal;
  for (const auto& n : r.nominal) nominal.push_back(&n);
  std::stable_sort(nominal.begin(), nominal.end(),
                   [](const NominalRow* a, const NominalRow* b) { return a->speed < b->speed; });

  // 1. Equilibrium (paper Fig. 2). An unstable equilibrium still exists, so it is drawn.
  // The first output's unit takes the left axis, any other the right one; a curve that lies on
  // an earlier one is dashed over it and says so, so that neither hides the other.
  {
    const auto unit_of = [&](std::size_t k) {
      return k < r.output_units.size() ? r.output_units[k] : std::string();
    };
    const auto axis_label = [](const std::vector<std::string>& units) {
      if (units.size() == 1 && units[0] == "rad") return std::string("angle (rad)");
      if (units.size() == 1 && units[0] == "m") return std::string("length (m)");
      std::string s;
      for (const std::string& u : units) s += (s.empty() ? "" : ", ") + (u.empty() ? "-" : u);
      return "equilibrium output (" + s + ")";
    };
    std::vector<std::string> left, right;
    for (std::size_t k = 0; k < r.output_names.size(); ++k) {
      std::vector<std::string>& side = left.empty() || unit_of(k) == left[0] ? left : right;
      if (std::find(side.begin(), side.end(), unit_of(k)) == side.end()) side.push_back(unit_of(k));
    }
    Plot p{path("_equilibrium"), r.study + ": equilibrium vs speed",
           left.empty() ? "equilibrium output" : axis_label(left)};
    if (!right.empty()) p.y2label = axis_label(right);
    for (std::size_t k = 0; k < r.output_names.size(); ++k) {
      Series s{r.output_names[k], "with lines lw 2", colour(k), {}};
      s.right_axis = !left.empty() && unit_of(k) != left[0];
      if (s.right_axis) s.title += " (right axis)";
      double size = 0.0;
      for (const NominalRow* n : nominal) {
        bool ok =
            (n->status == Status::ok || n->status == Status::unstable) && k < n->outputs.size();
        s.points.emplace_back(f * n->speed, ok ? n->outputs[k] : nan_v);
        if (ok && std::isfinite(n->outputs[k])) size = std::max(size, std::abs(n->outputs[k]));
      }
      for (std::size_t j = 0; j < k; ++j) {
        const Series& e = p.series[j];
        if (e.right_axis != s.right_axis || !s.has_data()) continue;
        bool same = true;
        for (std::size_t i = 0; same && i < s.points.size(); ++i) {
          const double a = s.points[i].second, b = e.points[i].second;
          same = std::isfinite(a) == std::isfinite(b) &&
                 (!std::isfinite(a) || std::abs(a - b) <= 1e-3 * std::max(size, 1e-12));
        }
        if (!same) continue;
        s.style = "with lines lw 2 dt (8,8)";
        s.title += " (on " + e.title + ")";
        break;
      }
      p.series.push_back(std::move(s));
    }
    plots.push_back(std::move(p));
  }

  // 2. Nominal damped frequencies (Fig. 3; Im lambda, 0 for an overdamped mode).
  {
    Plot p{path("_frequencies"), r.study + ": nominal damped frequencies vs speed",
           "damped frequency (" + unit + ")"};
    p.y_from_zero = true;
    for (std::size_t k = 0; k < r.modes.size(); ++k) {
      Series s{"mode " + std::to_string(r.modes[k]), "with lines lw 2", colour(k), {}};
      for (const NominalRow* n : nominal) {
        bool ok = k < n->frequencies.size() && k < n->mode_status.size() &&
                  (n->mode_status[k] == Status::ok || n->mode_status[k] == Status::overdamped);
        s.points.emplace_back(f * n->speed, ok ? f * n->frequencies[k] : nan_v);
      }
      p.series.push_back(std::move(s));
    }
    plots.push_back(std::move(p));
  }

  // 2b. The Campbell diagram, the headline figure: each mode's nominal damped frequency (left
  // blank where it is not ok: unstable, overdamped, ...), its +-3 std band per case (first
  // order, shaded; Monte Carlo's mean +- 3 std dashed where it ran), the engine order lines
  // and their crossings with the modes, the critical speeds.
  if (!r.modes.empty()) {
    Plot p{path("_campbell"), r.study + ": Campbell diagram", "damped frequency (" + unit + ")"};
    p.y_from_zero = true;
    double top = 0.0, right = 0.0;
    const auto reach = [&](double y) {
      if (std::isfinite(y)) top = std::max(top, y);
    };
    for (const NominalRow* n : nominal) right = std::max(right, f * n->speed);
    for (std::size_t c = 0; c < l.cases.size(); ++c) {
      bool titled = false, mc_titled = false;
      for (int mode : l.modes) {
        Series band{"", "with filledcurves fs transparent solid 0.2 noborder", colour(c), {}};
        for (const MomentRow* row :
             select(r, l.cases[c], "first_order", mode, Quantity::frequency)) {
          const bool ok = usable(row->status) && std::isfinite(row->std);
          band.points.emplace_back(f * row->speed, ok ? f * (row->mean - 3 * row->std) : nan_v);
          band.upper.push_back(ok ? f * (row->mean + 3 * row->std) : nan_v);
          reach(band.upper.back());
        }
        if (band.has_data() && !titled) band.title = l.cases[c] + ": +-3 std, first order";
        titled |= band.has_data();
        p.series.push_back(std::move(band));
        Series lo{"", "with lines lw 1 dt 2", colour(c), {}}, hi = lo;
        for (const MomentRow* row :
             select(r, l.cases[c], "monte_carlo", mode, Quantity::frequency)) {
          const bool ok = usable(row->status) && std::isfinite(row->std);
          lo.points.emplace_back(f * row->speed, ok ? f * (row->mean - 3 * row->std) : nan_v);
          hi.points.emplace_back(f * row->speed, ok ? f * (row->mean + 3 * row->std) : nan_v);
          if (ok) reach(hi.points.back().second);
        }
        if (lo.has_data() && !mc_titled) lo.title = l.cases[c] + ": mean +-3 std, Monte Carlo";
        mc_titled |= lo.has_data();
        p.series.push_back(std::move(lo));
        p.series.push_back(std::move(hi));
      }
    }
    for (std::size_t k = 0; k < r.modes.size(); ++k) {
      Series s{k == 0 ? "nominal modes" : "", "with lines lw 2", "#000000", {}};
      std::pair<double, double> end{nan_v, nan_v};
      for (const NominalRow* n : nominal) {
        const bool ok = k < n->frequencies.size() && k < n->mode_status.size() &&
                        n->mode_status[k] == Status::ok;
        s.points.emplace_back(f * n->speed, ok ? f * n->frequencies[k] : nan_v);
        if (ok) end = s.points.back(), reach(end.second);
      }
      p.series.push_back(std::move(s));
      if (std::isfinite(end.second)) {
        Series name{
            "", "with labels right offset char -0.5, char 0.8 font \",9\"", "#000000", {end}};
        name.labels = {"mode " + std::to_string(r.modes[k])};
        p.series.push_back(std::move(name));
      }
    }
    const double y_top = 1.1 * top;
    for (std::size_t i = 0; i < r.engine_orders.size(); ++i) {
      const double k = r.engine_orders[i];
      // The line to where it leaves the frame (speed and frequency share the unit).
      const double x_end = y_top > 0 ? std::min(right, y_top / k) : right;
      std::ostringstream t;
      t << "order " << k;
      p.series.push_back({t.str() + " (frequency = " + t.str().substr(6) + " x speed)",
                          "with lines lw 1.5 dt 4",
                          colour(7 + i),
                          {{0.0, 0.0}, {x_end, k * x_end}}});
    }
    Series marks{"critical speeds", "with points pt 7 ps 1.4", "#000000", {}};
    Series notes{"", "with labels left offset char 0.6, char -0.8 font \",9\"", "#000000", {}};
    std::vector<std::string> seen;
    for (const CriticalSpeedRow& c : r.critical_speeds) {
      if (c.case_name != r.critical_speeds.front().case_name) break;  // the same for every case
      if (!std::isfinite(c.speed)) continue;
      marks.points.emplace_back(f * c.speed, f * c.order * c.speed);
      std::ostringstream t;
      t << std::setprecision(4) << f * c.speed;
      notes.points.emplace_back(f * c.speed, f * c.order * c.speed);
      notes.labels.push_back(t.str());
    }
    if (marks.has_data()) {
      p.series.push_back(std::move(marks));
      p.series.push_back(std::move(notes));
    }
    if (y_top > 0) p.y_max = y_top;
    p.x_range = std::pair{0.0, right > 0 ? right : 1.0};
    p.note = "bands left out where first order is doubtful or the mode not ok";
    plots.push_back(std::move(p));
  }

  // 3. Means (Fig. 4): colour per case, style per method; one key entry per case and method.
  // Per quantity: the damped frequency's files are named as they were before there were others;
  // the damping ratio has no unit.
  for (const Quantity q : l.quantities) {
    const std::string infix = q == Quantity::frequency ? "" : "_" + std::string(to_string(q));
    const std::string words(quantity_words(q));
    const bool has_unit = !quantity_unit(q).empty();
    const double fv = has_unit ? f : 1.0;
    const std::string vunit = has_unit ? unit : "";
    const std::string in_unit = has_unit ? " (" + unit + ")" : "";
    {
      Plot p{path(infix + "_mean"), r.study + ": mean " + words + " vs speed",
             "mean " + words + in_unit};
      p.y_from_zero = true;
      for (std::size_t c = 0; c < l.cases.size(); ++c)
        for (const auto& method : l.methods) {
          bool titled = false;
          for (int mode : l.modes) {
            Series s{"", method_style(method), colour(c), {}};
            const std::vector<const MomentRow*> rows = select(r, l.cases[c], method, mode, q);
            for (const MomentRow* row : rows)
              s.points.emplace_back(f * row->speed, usable(row->status) ? fv * row->mean : nan_v);
            if (!s.has_data()) continue;
            if (!titled) s.title = l.cases[c] + ", " + method_label(method);
            titled = true;
            add_error_bars(s, rows, &MomentRow::mean_se, fv);
            p.series.push_back(std::move(s));
          }
        }
      plots.push_back(std::move(p));
    }

    // 4. Standard deviations (Figs. 5-8): first order against each other method, per mode.
    std::vector<std::string> others;
    for (const auto& m : l.methods)
      if (m != baseline_method) others.push_back(m);
    const std::string base(baseline_method);
    const bool fo = has_method(l, base);
    // A method's std, and where first order is doubtful (the status rule, moments.hpp) the same
    // curve dotted, joined to its trusted neighbours: no gap where a peak is.
    auto std_series = [&](const std::string& c, std::size_t ci, const std::string& method,
                          int mode) {
      Series s{c + ", " + method_label(method), method_style(method), colour(ci), {}};
      Series d{
          c + ", " + method_label(method) + ", doubtful", "with lines lw 1 dt 3", colour(ci), {}};
      const std::vector<const MomentRow*> rows = select(r, c, method, mode, q);
      auto flagged = [&](std::size_t i) { return i < rows.size() && doubtful(rows[i]->status); };
      for (std::size_t i = 0; i < rows.size(); ++i) {
        const MomentRow& row = *rows[i];
        s.points.emplace_back(f * row.speed, usable(row.status) ? fv * row.std : nan_v);
        const bool joins = gnuplot::on_flagged_stretch(
            i, rows.size(), flagged, [&](std::size_t k) { return usable(rows[k]->status); });
        d.points.emplace_back(f * row.speed, joins ? fv * row.std : nan_v);
      }
      add_error_bars(s, rows, &MomentRow::std_se, fv);
      std::vector<Series> out{std::move(s)};
      if (std::any_of(rows.begin(), rows.end(),
                      [](const MomentRow* x) { return doubtful(x->status); }))
        out.push_back(std::move(d));
      return out;
    };
    for (int mode : l.modes) {
      const std::string m = std::to_string(mode);
      auto make = [&](const std::string& suffix, const std::string& title,
                      const std::optional<std::string>& other) {
        Plot p{path(infix + suffix), title, "std of " + words + in_unit};
        p.y_from_zero = true;
        std::vector<bool> is_fo;
        for (std::size_t c = 0; c < l.cases.size(); ++c) {
          auto add = [&](const std::string& method, bool first_order) {
            for (Series& s : std_series(l.cases[c], c, method, mode)) {
              p.series.push_back(std::move(s));
              is_fo.push_back(first_order);
            }
          };
          if (fo) add(base, true);
          if (other) add(*other, false);
        }
        clip_std(p, is_fo, vunit);
        plots.push_back(std::move(p));
      };
      // A method without rows of this quantity (the closed form has the damped frequency alone)
      // gets no plot of it.
      std::vector<std::string> with_rows;
      for (const auto& o : others)
        if (std::any_of(r.rows.begin(), r.rows.end(),
                        [&](const MomentRow& row) { return row.method == o && row.quantity == q; }))
          with_rows.push_back(o);
      if (with_rows.empty()) {
        make("_std_mode" + m, r.study + ": std of mode " + m + " " + words + ", first order", {});
      } else {
        for (const auto& o : with_rows)
          make("_std_mode" + m + "_" + o,
               r.study + ": std of mode " + m + " " + words + ", " +
                   (fo ? "first order vs " + method_label(o) : method_label(o)),
               o);
      }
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
    // Past critical damping with room to spare, so that zeta = 1 is not the frame.
    p.levels.push_back({1.0, "critical damping", "dt 2 lw 1.5", "#555555"});
    double top = 1.0, bottom = 0.0;
    auto see = [&](double z) {
      if (std::isfinite(z)) top = std::max(top, z), bottom = std::min(bottom, z);
    };
    for (const NominalRow* n : nominal)
      for (double z : n->damping_ratios) see(z);
    for (const MomentRow& row : r.rows) see(row.damping_ratio);
    p.y_range = std::pair{bottom < 0 ? 1.1 * bottom : 0.0, 1.1 * top};
    if (nominal_damped) {
      for (std::size_t k = 0; k < r.modes.size(); ++k) {
        Series s{"nominal, mode " + std::to_string(r.modes[k]), "with lines lw 2", colour(k), {}};
        for (const NominalRow* n : nominal) {
          bool ok = k < n->damping_ratios.size() && k < n->mode_status.size() &&
                    (n->mode_status[k] == Status::ok || n->mode_status[k] == Status::overdamped);
          s.points.emplace_back(f * n->speed, ok ? n->damping_ratios[k] : nan_v);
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
          for (const MomentRow* row :
               select(r, l.cases[c], l.methods.front(), l.modes[k], l.quantities.front()))
            s.points.emplace_back(f * row->speed, usable(row->status) ? row->damping_ratio : nan_v);
          p.series.push_back(std::move(s));
        }
    }
    plots.push_back(std::move(p));
  }

  for (Plot& p : plots) p.xlabel = "speed (" + unit + ")";
  std::erase_if(plots, [](const Plot& p) { return !p.has_data(); });
  return plots;
}

}  // namespace spinvar::detail
