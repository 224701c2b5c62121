#include "spinvar/report/design_report.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <sstream>

#include "spinvar/io/csv.hpp"
#include "spinvar/io/gnuplot.hpp"
#include "spinvar/io/json_writer.hpp"
#include "spinvar/io/number_text.hpp"
#include "spinvar/io/staging.hpp"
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

json::object design_json(const DesignStudyResult& r, const DesignEvaluation& e) {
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
  o["objective_kind"] = std::string(to_string(r.result.problem.objective.kind));
  json::array vars;
  for (const auto& v : r.variable_names) vars.push_back(json::value(v));
  o["variables"] = vars;
  o["start"] = design_json(r, r.result.start);
  o["optimum"] = design_json(r, r.result.optimum);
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

void print_design_summary(const DesignStudyResult& r, std::ostream& os) {
  const DesignEvaluation& s = r.result.start;
  const DesignEvaluation& o = r.result.optimum;
  os << r.study << " (" << to_string(r.kind) << ", " << r.plugin << "): " << r.algorithm << ", "
     << r.result.starts.size() << " starts, " << r.result.evaluations << " evaluations ("
     << r.result.analyses << " analyses) in " << text(r.result.seconds, 3) << " s on "
     << r.result.threads << " threads\n\n";
  std::vector<std::vector<std::string>> rows{{"", "start", "optimum"}};
  const DesignProblem& pr = r.result.problem;
  for (const DesignVariable& v : pr.variables) {
    const std::string& name = r.parameter_names[v.parameter];
    if (r.kind == DesignKind::optimise) {
      rows.push_back({name, text(s.parameters[v.parameter]), text(o.parameters[v.parameter])});
    } else {
      rows.push_back({"T(" + name + ") relative",
                      text(s.tolerances.tolerances[v.tolerance].relative),
                      text(o.tolerances.tolerances[v.tolerance].relative)});
    }
  }
  rows.push_back({"objective: " + std::string(to_string(pr.objective.kind)), text(s.objective),
                  text(o.objective)});
  for (std::size_t i = 0; i < o.constraints.size(); ++i) {
    const ConstraintValue& c = o.constraints[i];
    std::string label = std::string(to_string(c.quantity)) + " mode " + std::to_string(c.mode + 1);
    if (c.quantity != QuantityKind::peak_std_speed) label += " at " + text(c.speed, 4);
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
    rows.push_back({label + bound, cell(sc), cell(&c)});
  }
  auto verdict = [](const DesignEvaluation& e) {
    if (e.feasible) return std::string("yes");
    return e.status == Status::ok ? std::string("no")
                                  : "no (" + std::string(to_string(e.status)) + ")";
  };
  rows.push_back({"feasible", verdict(s), verdict(o)});
  std::vector<std::size_t> width(3, 0);
  for (const auto& row : rows)
    for (std::size_t j = 0; j < row.size(); ++j) width[j] = std::max(width[j], row[j].size());
  for (const auto& row : rows) {
    os << "  " << std::left << std::setw(static_cast<int>(width[0])) << row[0];
    for (std::size_t j = 1; j < row.size(); ++j)
      os << "  " << std::right << std::setw(static_cast<int>(width[j])) << row[j];
    os << "\n";
  }
  os << std::left;
  if (!s.reason.empty()) os << "\n  start: " << s.reason << "\n";
  if (!o.reason.empty()) os << "\n  optimum: " << o.reason << "\n";
  if (r.check.run) {
    os << "\nMonte Carlo check at the optimum (" << r.check.samples << " samples, mode "
       << r.profile_mode + 1 << "):\n";
    std::size_t worst = 0;
    for (std::size_t i = 1; i < r.check.points.size(); ++i)
      if (r.check.points[i].std_z > r.check.points[worst].std_z) worst = i;
    for (std::size_t i = 0; i < r.check.points.size(); ++i) {
      const CheckPoint& p = r.check.points[i];
      if (r.check.points.size() > 6 && i != 0 && i + 1 != r.check.points.size() && i != worst &&
          p.agrees)
        continue;
      // Right-aligned: the table above leaves the stream left-adjusted.
      os << "  " << std::right << std::setw(8) << text(p.speed, 5) << std::left
         << " rad/s: first-order std " << text(p.first_order_std, 5) << ", Monte Carlo "
         << text(p.std, 5) << " +- " << text(p.std_se, 2) << " (" << text(p.std_z, 2) << " se)"
         << (p.agrees ? "" : "  DISAGREES") << "\n";
    }
    os << "  " << (r.check.agrees ? "agrees" : "does NOT agree") << " within " << kCheckSigmas
       << " standard errors at all " << r.check.points.size() << " speeds\n";
  }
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

// std of the profile mode against speed before and after, the band shaded, std bounds drawn.
std::string std_script(const DesignStudyResult& r, const std::filesystem::path& out) {
  std::string s = gnuplot::png_terminal();
  auto rows = [](const std::vector<ProfilePoint>& prof) {
    std::vector<std::vector<double>> v;
    for (const ProfilePoint& p : prof)
      v.push_back(
          {p.speed, p.status == Status::ok ? p.std : std::numeric_limits<double>::quiet_NaN()});
    return v;
  };
  s += data_block("start", rows(r.profile_start)) + data_block("optimum", rows(r.profile_optimum));
  s += "reset\nset output " + gnuplot::quote_path(out) + "\n";
  s += "set title " +
       gnuplot::quote_text(r.study + ": first-order std of the damped frequency, mode " +
                           std::to_string(r.profile_mode + 1) +
                           " (gaps: flagged or no oscillation)") +
       "\n";
  s += "set xlabel 'speed (rad/s)'\nset ylabel 'std (rad/s)'\nset grid\nset key top left\n"
       "set yrange [0:*]\n";
  int obj = 1;
  for (const auto& [a, b] : bands(r.result.problem))
    s += "set object " + std::to_string(obj++) + " rect from " + number_text(a) + ", graph 0 to " +
         number_text(b) + ", graph 1 behind fc rgb '#dde8f5' fs solid 1.0 noborder\n";
  std::string extra;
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
    p.series.push_back(
        {"start " + std::to_string(k + 1) + ", best feasible", "with lines lw 2", c, pts});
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
