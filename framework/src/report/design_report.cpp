#include "spinvar/report/design_report.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <span>
#include <sstream>
#include <tuple>

#include "spinvar/io/csv.hpp"
#include "spinvar/io/gnuplot.hpp"
#include "spinvar/io/json_writer.hpp"
#include "spinvar/io/number_text.hpp"
#include "spinvar/io/staging.hpp"
#include "spinvar/io/text_table.hpp"
#include "spinvar/report/report_contributions.hpp"

namespace spinvar {
namespace {

namespace json = boost::json;

json::value num(double x) { return std::isfinite(x) ? json::value(x) : json::value(nullptr); }

std::string text(double x, int digits = 6) {
  if (!std::isfinite(x)) return "-";
  std::ostringstream os;
  os << std::setprecision(digits) << x;
  return os.str();
}

// The optimum's design vector: its start's final point.
std::vector<double> optimum_design(const DesignStudyResult& r) {
  const auto& starts = r.result.starts;
  const auto best = static_cast<std::size_t>(r.result.best_start);
  return best < starts.size() ? starts[best].final : start_design(r.result.problem);
}

// The bound each variable sits at: "lower", "upper" or null (kBoundTolerance of the box width).
json::object bounds_json(const DesignStudyResult& r, std::span<const double> design) {
  json::object o;
  const std::vector<BoundSide> at = bounds_reached(r.result.problem, design);
  for (std::size_t i = 0; i < at.size(); ++i)
    o[r.variable_names[i]] =
        at[i] == BoundSide::none ? json::value(nullptr) : json::value(to_string(at[i]));
  return o;
}

json::object design_json(const DesignStudyResult& r, const DesignEvaluation& e,
                         std::span<const double> x) {
  json::object o;
  json::object design, tolerances, half_widths;
  const DesignProblem& pr = r.result.problem;
  for (const DesignVariable& v : pr.variables) {
    const std::string& name = r.parameter_names[v.parameter];
    design[name] = num(e.parameters[v.parameter]);
  }
  for (std::size_t i = 0; i < e.tolerances.tolerances.size(); ++i) {
    const Tolerance& t = e.tolerances.tolerances[i];
    // Relative tolerances (what allocate chooses); null for an absolute one.
    tolerances[r.tolerance_names[i]] = t.relative > 0 ? num(t.relative) : json::value(nullptr);
    half_widths[r.tolerance_names[i]] = num(t.half_width);
  }
  o["design"] = design;
  o["at_bound"] = bounds_json(r, x);
  o["tolerances"] = tolerances;
  o["half_widths"] = half_widths;
  o["objective"] = num(e.objective);
  o["feasible"] = e.feasible;
  o["status"] = std::string(to_string(e.status));
  if (!e.reason.empty()) o["reason"] = e.reason;
  o["max_violation"] = num(e.max_violation);
  json::array cs;
  for (const ConstraintValue& c : e.constraints) {
    json::object co;
    co["quantity"] = std::string(to_string(c.quantity));
    co["mode"] = c.mode + 1;
    co["speed"] = num(c.speed);
    co["value"] = num(c.value);
    co["min"] = c.min ? num(*c.min) : json::value(nullptr);
    co["max"] = c.max ? num(*c.max) : json::value(nullptr);
    if (c.quantity == QuantityKind::peak_std_speed) co["outside"] = true;
    co["satisfied"] = c.satisfied;
    cs.push_back(co);
  }
  o["constraints"] = cs;
  return o;
}

}  // namespace

boost::json::object design_summary_json(const DesignStudyResult& r) {
  json::object o;
  o["study"] = r.study;
  o["plugin"] = r.plugin;
  o["kind"] = std::string(to_string(r.kind));
  o["algorithm"] = r.algorithm;
  o["gradients"] = r.result.gradients;
  if (!r.result.gradient_note.empty()) o["gradient_note"] = r.result.gradient_note;
  o["objective_kind"] = std::string(to_string(r.result.problem.objective.kind));
  json::array vars;
  for (const auto& v : r.variable_names) vars.push_back(json::value(v));
  o["variables"] = vars;
  o["start"] = design_json(r, r.result.start, start_design(r.result.problem));
  o["optimum"] = design_json(r, r.result.optimum, optimum_design(r));
  o["starts"] = static_cast<std::int64_t>(r.result.starts.size());
  o["best_start"] = r.result.best_start;
  json::array runs;
  for (const StartResult& s : r.result.starts) {
    json::object so;
    json::array a, b;
    for (double x : s.initial) a.push_back(num(x));
    for (double x : s.final) b.push_back(num(x));
    so["initial"] = a;
    so["final"] = b;
    so["objective"] = num(s.evaluation.objective);
    so["feasible"] = s.evaluation.feasible;
    so["evaluations"] = s.evaluations;
    so["analyses"] = s.analyses;
    so["result"] = s.result;
    so["at_bound"] = bounds_json(r, s.final);
    runs.push_back(so);
  }
  o["runs"] = runs;
  o["evaluations"] = r.result.evaluations;
  o["analyses"] = r.result.analyses;
  o["threads"] = r.result.threads;
  o["seconds"] = num(r.seconds);
  o["optimiser_seconds"] = num(r.result.seconds);
  if (r.check.run) {
    json::object mc;
    mc["samples"] = static_cast<std::int64_t>(r.check.samples);
    mc["seed"] = r.check.seed;
    mc["agrees"] = r.check.agrees;
    mc["sigmas"] = kCheckSigmas;
    mc["seconds"] = num(r.check.seconds);
    json::array pts;
    for (const CheckPoint& p : r.check.points) {
      json::object po;
      po["speed"] = num(p.speed);
      po["mode"] = p.mode + 1;
      po["status"] = std::string(to_string(p.status));
      po["first_order_mean"] = num(p.first_order_mean);
      po["first_order_std"] = num(p.first_order_std);
      po["mean"] = num(p.mean);
      po["std"] = num(p.std);
      po["mean_se"] = num(p.mean_se);
      po["std_se"] = num(p.std_se);
      po["std_z"] = num(p.std_z);
      po["mean_z"] = num(p.mean_z);
      po["agrees"] = p.agrees;
      pts.push_back(po);
    }
    mc["points"] = pts;
    o["monte_carlo_check"] = mc;
  } else {
    o["monte_carlo_check"] = nullptr;
  }
  o["confirmed"] = r.result.optimum.feasible && r.check.run && r.check.agrees;
  o["settings"] = r.settings;
  return o;
}

namespace {

// The unit of a variable's row: its parameter's for a nominal value, none for a relative
// tolerance.
std::string variable_unit(const DesignStudyResult& r, const DesignVariable& v) {
  if (r.kind == DesignKind::allocate) return "-";
  const std::string& u = r.parameter_units[v.parameter];
  return u.empty() ? "-" : u;
}

std::string_view objective_unit(ObjectiveKind k) {
  return objective_needs_analysis(k) ? "rad/s" : "-";  // change, cost: dimensionless
}

std::string_view quantity_unit(QuantityKind q) {
  return q == QuantityKind::damping_ratio ? "-" : "rad/s";
}

std::string with_bound(const std::string& value, BoundSide b) {
  return b == BoundSide::none ? value : value + " (at " + std::string(to_string(b)) + " bound)";
}

// Why a start ended as it did, when that is worth a word.
std::string start_note(const StartResult& s) {
  if (s.evaluations <= 1 && s.result != "XTOL_REACHED" && s.result != "FTOL_REACHED")
    return "after " + counted(static_cast<std::size_t>(s.evaluations), "evaluation");
  if (s.result == "MAXEVAL_REACHED") return "ran out of evaluations";
  if (s.result == "MAXTIME_REACHED") return "ran out of time";
  return "";
}

void print_starts(const DesignStudyResult& r, std::ostream& os) {
  std::vector<std::vector<std::string>> rows{
      {"  start", "result", "evaluations", "feasible", "objective", ""}};
  for (std::size_t k = 0; k < r.result.starts.size(); ++k) {
    const StartResult& s = r.result.starts[k];
    std::string note = start_note(s);
    if (!note.empty() && note.rfind("after", 0) == 0) note = "ended " + note;
    if (static_cast<int>(k) == r.result.best_start) note = note.empty() ? "best" : "best; " + note;
    rows.push_back({"  " + std::to_string(k + 1), s.result, std::to_string(s.evaluations),
                    s.evaluation.feasible ? "yes" : "no",
                    s.evaluation.feasible ? text(s.evaluation.objective) : "-", note});
  }
  os << "\nstarts:\n";
  print_table(os, rows, {true, false, true, false, true, false});
}

// The lines of the Monte Carlo check: every speed when there are few, else the worst by their
// distance in standard errors and how far the others are at most.
constexpr std::size_t kCheckLines = 12, kCheckWorst = 5;

void print_check(const DesignStudyResult& r, std::ostream& os) {
  const std::vector<CheckPoint>& pts = r.check.points;
  os << "\nMonte Carlo check at the optimum (" << counted(r.check.samples, "sample") << ", mode "
     << r.profile_mode + 1 << ", " << counted(pts.size(), "speed") << "):\n";
  std::vector<std::size_t> shown(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) shown[i] = i;
  if (pts.size() > kCheckLines) {
    // The worst: those that disagree first, then by their distance.
    std::stable_sort(shown.begin(), shown.end(), [&](std::size_t a, std::size_t b) {
      if (pts[a].agrees != pts[b].agrees) return !pts[a].agrees;
      return pts[a].std_z > pts[b].std_z;
    });
    shown.resize(kCheckWorst);
    std::sort(shown.begin(), shown.end());
    os << "  the " << kCheckWorst << " farthest:\n";
  }
  for (std::size_t i : shown) {
    const CheckPoint& p = pts[i];
    os << "  " << std::right << std::setw(8) << text(p.speed, 5) << std::left
       << " rad/s: first-order std " << text(p.first_order_std, 5) << ", Monte Carlo "
       << text(p.std, 5) << " +- " << text(p.std_se, 2) << " (" << text(p.std_z, 2) << " se)"
       << (p.agrees ? "" : "  DISAGREES") << "\n";
  }
  if (shown.size() < pts.size()) {
    double most = 0.0;
    std::size_t disagree = 0;
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (!std::binary_search(shown.begin(), shown.end(), i)) {
        most = std::max(most, pts[i].std_z);
        disagree += pts[i].agrees ? 0 : 1;
      }
    const std::size_t rest = pts.size() - shown.size();
    os << "  the other " << counted(rest, "speed") << ": within " << text(most, 2) << " se"
       << (disagree ? ", " + std::to_string(disagree) + " DISAGREE" : "") << "\n";
  }
  os << "  " << (r.check.agrees ? "agrees" : "does NOT agree") << " within " << kCheckSigmas
     << " standard errors at " << (pts.size() == 1 ? "its " : "all ")
     << counted(pts.size(), "speed") << "\n";
}

}  // namespace

void print_design_summary(const DesignStudyResult& r, std::ostream& os) {
  const DesignEvaluation& s = r.result.start;
  const DesignEvaluation& o = r.result.optimum;
  os << r.study << " (" << to_string(r.kind) << ", " << r.plugin << "): " << r.algorithm << ", "
     << counted(r.result.starts.size(), "start") << ", "
     << counted(r.result.evaluations, "evaluation") << " ("
     << counted(r.result.analyses, "analysis", "analyses") << ") in " << text(r.result.seconds, 3)
     << " s on " << counted(static_cast<std::size_t>(r.result.threads), "thread");
  if (r.result.gradients != "none") os << "; " << r.result.gradients << " gradients";
  if (!r.result.gradient_note.empty()) os << " (" << r.result.gradient_note << ")";
  os << "\n\n";
  std::vector<std::vector<std::string>> rows{{"", "unit", "start", "optimum"}};
  const DesignProblem& pr = r.result.problem;
  const std::vector<BoundSide> at_start = bounds_reached(pr, start_design(pr));
  const std::vector<BoundSide> at_optimum = bounds_reached(pr, optimum_design(r));
  for (std::size_t i = 0; i < pr.variables.size(); ++i) {
    const DesignVariable& v = pr.variables[i];
    const std::string& name = r.parameter_names[v.parameter];
    const bool opt = r.kind == DesignKind::optimise;
    const double a =
        opt ? s.parameters[v.parameter] : s.tolerances.tolerances[v.tolerance].relative;
    const double b =
        opt ? o.parameters[v.parameter] : o.tolerances.tolerances[v.tolerance].relative;
    rows.push_back({opt ? name : "T(" + name + ") relative", variable_unit(r, v),
                    with_bound(text(a), at_start[i]), with_bound(text(b), at_optimum[i])});
  }
  rows.push_back({"objective: " + std::string(to_string(pr.objective.kind)),
                  std::string(objective_unit(pr.objective.kind)), text(s.objective),
                  text(o.objective)});
  for (std::size_t i = 0; i < o.constraints.size(); ++i) {
    const ConstraintValue& c = o.constraints[i];
    std::string label = std::string(to_string(c.quantity)) + " mode " + std::to_string(c.mode + 1);
    if (c.quantity != QuantityKind::peak_std_speed) label += " at " + text(c.speed, 4) + " rad/s";
    std::string bound;
    if (c.quantity == QuantityKind::peak_std_speed)
      bound = " outside (" + text(*c.min, 4) + ", " + text(*c.max, 4) + ")";
    else if (c.min && c.max)
      bound = " in [" + text(*c.min, 4) + ", " + text(*c.max, 4) + "]";
    else if (c.min)
      bound = " >= " + text(*c.min, 4);
    else if (c.max)
      bound = " <= " + text(*c.max, 4);
    const ConstraintValue* sc = i < s.constraints.size() ? &s.constraints[i] : nullptr;
    auto cell = [](const ConstraintValue* v) {
      if (!v) return std::string("-");
      return text(v->value) + (v->satisfied ? "" : " (violated)");
    };
    rows.push_back({label + bound, std::string(quantity_unit(c.quantity)), cell(sc), cell(&c)});
  }
  auto verdict = [](const DesignEvaluation& e) {
    if (e.feasible) return std::string("yes");
    return e.status == Status::ok ? std::string("no")
                                  : "no (" + std::string(to_string(e.status)) + ")";
  };
  rows.push_back({"feasible", "", verdict(s), verdict(o)});
  for (auto& row : rows) row[0] = "  " + row[0];
  print_table(os, rows, {false, false, true, true});
  std::string bounded;
  for (std::size_t i = 0; i < pr.variables.size(); ++i) {
    if (at_optimum[i] == BoundSide::none) continue;
    const std::string& unit = rows[i + 1][1];
    const double x = optimum_design(r)[i];
    bounded += std::string(bounded.empty() ? "" : ", ") + rows[i + 1][0].substr(2) + " = " +
               text(x) + (unit == "-" ? "" : " " + unit) + " (" +
               std::string(to_string(at_optimum[i])) + ")";
  }
  if (!bounded.empty())
    os << "\n  at a bound of its box: " << bounded
       << "; there the box, not the objective, stopped the optimiser (within "
       << text(kBoundTolerance, 1) << " of the box's width)\n";
  if (!s.reason.empty()) os << "\n  start: " << s.reason << "\n";
  if (!o.reason.empty()) os << "\n  optimum: " << o.reason << "\n";
  print_starts(r, os);
  if (r.check.run) print_check(r, os);
  const bool confirmed = o.feasible && r.check.run && r.check.agrees;
  os << "\noptimum " << (o.feasible ? "feasible" : "NOT feasible") << "; "
     << (confirmed ? "confirmed by Monte Carlo"
                   : (r.check.run ? "NOT confirmed by Monte Carlo" : "no Monte Carlo check"))
     << "\n";
}

}  // namespace spinvar

namespace spinvar {
namespace {

std::string history_csv(const DesignStudyResult& r) {
  std::vector<std::string> head{"start",         "evaluation", "objective",
                                "max_violation", "feasible",   "best_feasible"};
  for (const auto& v : r.variable_names)
    head.push_back(r.kind == DesignKind::allocate ? "T_" + v : v);
  std::string out = csv_row(head);
  for (const HistoryRow& h : r.result.history) {
    std::vector<std::string> row{std::to_string(h.start + 1), std::to_string(h.evaluation),
                                 number_text(h.objective),    number_text(h.max_violation),
                                 h.feasible ? "1" : "0",      number_text(h.best)};
    for (double x : h.design) row.push_back(number_text(x));
    out += csv_row(row);
  }
  return out;
}

std::string profile_csv(const DesignStudyResult& r) {
  std::string out =
      csv_row({"design", "speed", "mode", "status", "frequency", "damping_ratio", "std"});
  for (const auto& [name, prof] :
       {std::pair{"start", &r.profile_start}, std::pair{"optimum", &r.profile_optimum}})
    for (const ProfilePoint& p : *prof)
      out += csv_row({name, number_text(p.speed), std::to_string(r.profile_mode + 1),
                      std::string(to_string(p.status)), number_text(p.frequency),
                      number_text(p.damping_ratio), number_text(p.std)});
  return out;
}

// Speed intervals to shade: the operating band of a peak constraint, else the speeds the
// objective and the constraints name.
std::vector<std::pair<double, double>> bands(const DesignProblem& pr) {
  std::vector<std::pair<double, double>> out;
  for (const ConstraintSpec& c : pr.constraints)
    if (c.quantity == QuantityKind::peak_std_speed) out.push_back({c.band_lo, c.band_hi});
  if (!out.empty()) return out;
  const std::vector<double> v = named_speeds(pr, false);
  if (v.size() >= 2) out.push_back({v.front(), v.back()});
  return out;
}

std::string data_block(const std::string& name, const std::vector<std::vector<double>>& rows) {
  std::string s = "$" + name + " << EOD\n";
  for (const auto& row : rows) {
    bool ok = true;
    for (double x : row) ok = ok && std::isfinite(x);
    if (!ok) {
      s += "\n";  // a gap
      continue;
    }
    for (std::size_t i = 0; i < row.size(); ++i) s += (i ? " " : "") + number_text(row[i]);
    s += "\n";
  }
  return s + "EOD\n";
}

// A profile as two curves: where first order holds (solid), and where it is flagged but has a
// std (doubtful, drawn dashed through the stretch and joined to its ends); NaN: a gap.
struct ProfileCurves {
  std::vector<std::vector<double>> sound, doubtful;
  std::string statuses;  // of the doubtful stretch: "near_bifurcation"
  bool any_doubtful = false;
};

ProfileCurves curves_of(const std::vector<ProfilePoint>& prof) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  ProfileCurves c;
  auto flagged = [&](std::size_t i) {
    return prof[i].status != Status::ok && std::isfinite(prof[i].std);
  };
  for (std::size_t i = 0; i < prof.size(); ++i) {
    const ProfilePoint& p = prof[i];
    const bool ok = p.status == Status::ok;
    const bool dotted = gnuplot::on_flagged_stretch(
        i, prof.size(), flagged, [&](std::size_t k) { return prof[k].status == Status::ok; });
    c.sound.push_back({p.speed, ok ? p.std : nan});
    c.doubtful.push_back({p.speed, dotted ? p.std : nan});
    if (flagged(i)) {
      c.any_doubtful = true;
      const std::string st(to_string(p.status));
      if (c.statuses.find(st) == std::string::npos)
        c.statuses += (c.statuses.empty() ? "" : ", ") + st;
    }
  }
  return c;
}

// std of the profile mode against speed before and after, the band shaded, std bounds drawn.
std::string std_script(const DesignStudyResult& r, const std::filesystem::path& out) {
  std::string s = gnuplot::png_terminal();
  const ProfileCurves start = curves_of(r.profile_start), optimum = curves_of(r.profile_optimum);
  s += data_block("start", start.sound) + data_block("optimum", optimum.sound) +
       data_block("start_doubtful", start.doubtful) +
       data_block("optimum_doubtful", optimum.doubtful);
  s += "reset\nset output " + gnuplot::quote_path(out) + "\n";
  s += "set title " +
       gnuplot::quote_text(r.study + ": first-order std of the damped frequency, mode " +
                           std::to_string(r.profile_mode + 1) +
                           " (dashed: doubtful, first order flagged; gaps: no std)") +
       "\n";
  s += "set xlabel 'speed (rad/s)'\nset ylabel 'std (rad/s)'\nset grid\nset key top left\n"
       "set yrange [0:*]\n";
  int obj = 1;
  for (const auto& [a, b] : bands(r.result.problem))
    s += "set object " + std::to_string(obj++) + " rect from " + number_text(a) + ", graph 0 to " +
         number_text(b) + ", graph 1 behind fc rgb '#dde8f5' fs solid 1.0 noborder\n";
  std::string extra;
  for (const auto& [name, title, c, colour] :
       {std::tuple{"start_doubtful", "start design", &start, gnuplot::colour(0)},
        std::tuple{"optimum_doubtful", "optimum", &optimum, gnuplot::colour(1)}})
    if (c->any_doubtful)
      extra += ", $" + std::string(name) + " using 1:2 with lines lw 2 dt 2 lc rgb '" + colour +
               "' title " +
               gnuplot::quote_text(std::string(title) + ": doubtful (" + c->statuses + ")");
  for (const ConstraintSpec& c : r.result.problem.constraints)
    if (c.quantity == QuantityKind::std && c.max)
      extra += ", " + number_text(*c.max) + " with lines dt 2 lc rgb '#aa0000' title " +
               gnuplot::quote_text("std bound " + number_text(*c.max));
  s += "plot $start using 1:2 with lines lw 2 lc rgb '" + std::string(gnuplot::colour(0)) +
       "' title 'start design', $optimum using 1:2 with lines lw 2 lc rgb '" +
       std::string(gnuplot::colour(1)) + "' title 'optimum'" + extra + "\nunset output\n";
  return s;
}

gnuplot::Plot history_plot(const DesignStudyResult& r, const std::filesystem::path& file) {
  gnuplot::Plot p(file, r.study + ": objective per evaluation (" + r.algorithm + ")",
                  std::string(to_string(r.result.problem.objective.kind)));
  p.xlabel = "evaluation";
  std::map<int, std::vector<std::pair<double, double>>> best, seen;
  for (const HistoryRow& h : r.result.history) {
    best[h.start].push_back({static_cast<double>(h.evaluation), h.best});
    seen[h.start].push_back({static_cast<double>(h.evaluation),
                             h.feasible ? h.objective : std::numeric_limits<double>::quiet_NaN()});
  }
  for (const auto& [k, pts] : best) {
    const std::string c = gnuplot::colour(static_cast<std::size_t>(k));
    const StartResult& sr = r.result.starts[static_cast<std::size_t>(k)];
    // A start that never found a feasible point has no line: the key still says how it ended.
    std::string title = "start " + std::to_string(k + 1);
    const std::string note = start_note(sr);
    if (!sr.evaluation.feasible)
      title += ": " + sr.result + (note.empty() ? "" : " " + note) + ", infeasible";
    else
      title += ", best feasible" + (note.empty() ? "" : " (" + note + ")");
    gnuplot::Series line{title, "with lines lw 2", c, pts};
    line.key_without_data = true;
    p.series.push_back(std::move(line));
    p.series.push_back({"", "with points pt 7 ps 0.4", c, seen[k]});
  }
  p.log_y = r.result.problem.objective.kind == ObjectiveKind::change;
  p.note = "points: feasible evaluations";
  return p;
}

}  // namespace

std::vector<std::filesystem::path> write_design_report(const DesignStudyResult& r,
                                                       const std::filesystem::path& dir,
                                                       const ReportOptions& options) {
  options.validate();
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
  const DirectoryLock lock(dir);
  Staging staging;
  staging.stage_text(dir / (r.study + ".json"), json_text(design_summary_json(r)));
  staging.stage_text(dir / (r.study + "_history.csv"), history_csv(r));
  staging.stage_text(dir / (r.study + "_contributions.csv"), contributions_csv(r.contributions));
  staging.stage_text(dir / (r.study + "_profile.csv"), profile_csv(r));
  std::vector<std::filesystem::path> written = staging.commit();
  if (!options.plots) return written;
  const std::filesystem::path std_png = dir / (r.study + "_std.png");
  const std::filesystem::path shares_png = dir / (r.study + "_contributions.png");
  const std::filesystem::path history_png = dir / (r.study + "_history.png");
  commit_plots(
      [&](Staging& s) {
        gnuplot::stage_pngs(
            s, {std_png, shares_png},
            [&](const std::vector<std::filesystem::path>& tmp) {
              return std_script(r, tmp[0]) + shares_script(r.contributions, {"start", "optimum"},
                                                           r.profile_mode + 1, r.study, tmp[1]);
            },
            options.gnuplot);
        gnuplot::stage_plots(s, {history_plot(r, history_png)}, options.gnuplot);
      },
      {std_png, shares_png, history_png}, options, written);
  return written;
}

}  // namespace spinvar
