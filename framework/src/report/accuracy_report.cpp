#include "spinvar/report/accuracy_report.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <sstream>

#include "spinvar/io/csv.hpp"
#include "spinvar/io/gnuplot.hpp"
#include "spinvar/io/json_writer.hpp"
#include "spinvar/io/number_text.hpp"
#include "spinvar/io/staging.hpp"
#include "spinvar/io/text_table.hpp"
#include "spinvar/methods/method.hpp"

namespace spinvar {
namespace {

namespace json = boost::json;
namespace fs = std::filesystem;

std::string text(double x, int digits = 3) {
  if (!std::isfinite(x)) return "-";
  std::ostringstream os;
  os << std::setprecision(digits) << x;
  return os.str();
}

std::string percent(double share) { return text(100 * share, 2) + " %"; }

// What a plot, a recommendation or a summary is of: a point, a mode and a quantity.
struct Subject {
  std::size_t point = 0;
  int mode = 1;
  Quantity quantity = Quantity::frequency;
  bool of(const AccuracyRow& row) const {
    return row.point == point && row.mode == mode && row.quantity == quantity;
  }
};

// Every subject, point-major, then mode, then quantity (the references' order).
std::vector<Subject> subjects(const AccuracyResult& r) {
  std::vector<Subject> out;
  for (const AccuracyReference& ref : r.references)
    out.push_back({ref.point, ref.mode, ref.quantity});
  return out;
}

const AccuracyReference& reference_of(const AccuracyResult& r, const Subject& s) {
  for (const AccuracyReference& ref : r.references)
    if (ref.point == s.point && ref.mode == s.mode && ref.quantity == s.quantity) return ref;
  return r.references.front();
}

// " rad/s" after a value of the quantity, "" for the damping ratio.
std::string unit_after(Quantity q) {
  const std::string_view u = quantity_unit(q);
  return u.empty() ? "" : " " + std::string(u);
}

// A method's curve in the plots: its name, and the grid for collocation.
std::string series_of(const AccuracyRow& row) {
  std::string s = method_label(row.method);
  if (row.setting.find("grid=smolyak") != std::string::npos) s += " (Smolyak)";
  if (row.setting.find("grid=tensor") != std::string::npos) s += " (tensor)";
  return s;
}

// A point's label in the plots: its setting without what the curve's name or nothing says
// (the grid, the seed); "" without options.
std::string short_setting(const std::string& setting, bool keep_seed = false) {
  std::istringstream in(setting);
  std::string out;
  for (std::string word; in >> word;)
    if (word != "-" && word.rfind("grid=", 0) != 0 && (keep_seed || word.rfind("seed=", 0) != 0))
      out += (out.empty() ? "" : " ") + word;
  return out;
}

// What errors are measured against: the reference std, but not below 1e-9 of the mean (or of
// 1), where a quantity the toleranced variables hardly move (a natural frequency without the
// damper in it) has a std of rounding noise that every method's noise would be a share of.
constexpr double kStdFloor = 1e-9;
double error_scale(const AccuracyReference& ref) {
  return std::max(ref.std, kStdFloor * std::max(1.0, std::abs(ref.mean)));
}
bool at_floor(const AccuracyReference& ref) { return !(ref.std >= error_scale(ref)); }
// What the shares are of, in words.
std::string scale_words(const AccuracyReference& ref) {
  return at_floor(ref) ? "1e-9 of the mean" : "the reference std";
}

// The larger of a row's errors (mean and std) as a share of the error scale; NaN where the
// method gave none.
double error_share(const AccuracyRow& row, const AccuracyReference& ref) {
  const double scale = error_scale(ref);
  if (!std::isfinite(row.mean_error) || !std::isfinite(row.std_error))
    return std::numeric_limits<double>::quiet_NaN();
  return std::max(row.mean_error, row.std_error) / scale;
}

// One method (collocation per grid) at a point and mode: its cheapest setting within the target
// (the fewest evaluations), and its most accurate one. Between methods, wall time decides.
struct MethodVerdict {
  std::string method;
  const AccuracyRow* cheapest = nullptr;  // within the target; null when none is
  const AccuracyRow* closest = nullptr;   // the smallest error; null when none has one
  std::size_t settings = 0;
};
struct Recommendation {
  std::vector<MethodVerdict> methods;  // in the order of the rows
  std::size_t chosen = 0;              // the fastest cheapest; == methods.size() when none
  bool found() const { return chosen < methods.size(); }
  const MethodVerdict& best() const { return methods[chosen]; }
};

Recommendation recommend(const AccuracyResult& r, const Subject& subject) {
  const AccuracyReference& ref = reference_of(r, subject);
  Recommendation rec;
  for (const AccuracyRow& row : r.rows) {
    if (!subject.of(row)) continue;
    const std::string key = series_of(row);
    auto it = std::find_if(rec.methods.begin(), rec.methods.end(),
                           [&](const MethodVerdict& v) { return v.method == key; });
    if (it == rec.methods.end()) {
      rec.methods.push_back(MethodVerdict{key});
      it = std::prev(rec.methods.end());
    }
    ++it->settings;
    const double e = error_share(row, ref);
    if (std::isfinite(e) && (!it->closest || e < error_share(*it->closest, ref)))
      it->closest = &row;
    // Within a method the fewest model evaluations (more samples or a higher level cost more,
    // whatever the clock says at a fraction of a millisecond), equal ones by time.
    if (e <= r.target_error &&
        (!it->cheapest || row.evaluations < it->cheapest->evaluations ||
         (row.evaluations == it->cheapest->evaluations && row.seconds < it->cheapest->seconds)))
      it->cheapest = &row;
  }
  rec.chosen = rec.methods.size();
  for (std::size_t i = 0; i < rec.methods.size(); ++i)
    if (rec.methods[i].cheapest &&
        (!rec.found() || rec.methods[i].cheapest->seconds < rec.best().cheapest->seconds))
      rec.chosen = i;
  return rec;
}

// "collocation (tensor) level=2", "first order": a method and its setting (the grid is in the
// name already).
std::string named(const MethodVerdict& v, const AccuracyRow& row) {
  const std::string setting = short_setting(row.setting, true);
  return v.method + (setting.empty() ? "" : " " + setting);
}

// Why a method is not the recommendation.
std::string reason(const Recommendation& rec, const MethodVerdict& v, const AccuracyReference& ref,
                   double target) {
  if (v.cheapest) {
    const double ratio = v.cheapest->seconds / rec.best().cheapest->seconds;
    const std::string at = v.cheapest->setting == "-" ? "" : " at " + v.cheapest->setting;
    std::ostringstream times;
    times << std::fixed << std::setprecision(ratio < 10 ? 1 : 0) << ratio;
    return "within the target" + at + ", but " + text(v.cheapest->seconds, 3) + " s (" +
           times.str() + " times as long)";
  }
  const std::string closest =
      v.closest ? percent(error_share(*v.closest, ref)) : std::string("no result");
  if (v.settings == 1) return "over the target (" + closest + " against " + percent(target) + ")";
  return "none of its " + std::to_string(v.settings) + " settings reaches it (the closest: " +
         (v.closest ? v.closest->setting + ", " : std::string()) + closest + ")";
}

// The ranges of an accuracy plot: whole decades around every point and the target, so that
// the powers-of-ten ticks end the axes and nothing sits on the frame.
std::pair<double, double> decades(const std::vector<double>& values) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : values)
    if (std::isfinite(v) && v > 0) lo = std::min(lo, v), hi = std::max(hi, v);
  if (!(lo <= hi)) return {0.1, 10.0};
  return {std::pow(10.0, std::floor(std::log10(lo) - 0.1)),
          std::pow(10.0, std::ceil(std::log10(hi) + 0.1))};
}

gnuplot::Plot point_plot(const AccuracyResult& r, const Subject& subject, const fs::path& file) {
  const AccuracyPoint& pt = r.points[subject.point];
  const AccuracyReference& ref = reference_of(r, subject);
  std::string title = r.study + ": mode " + std::to_string(subject.mode) + " " +
                      std::string(quantity_words(subject.quantity)) + " at " + text(pt.speed, 6) +
                      " rad/s";
  if (!pt.label.empty()) title += " (" + pt.label + ")";
  gnuplot::Plot p(file, title,
                  at_floor(ref) ? "error / (1e-9 |mean|) (-)" : "error / reference std (-)");
  p.xlabel = "wall time (s)";
  p.log_x = p.log_y = true;
  p.note =
      "solid: error of the std, labelled with the setting; dashed: error of the mean; "
      "reference std " +
      text(ref.std, 4) + unit_after(subject.quantity) + " +- " + text(ref.std_error, 2) +
      (at_floor(ref) ? " (rounding: errors against 1e-9 of the mean)" : "");
  std::vector<std::string> order;
  std::map<std::string, std::vector<const AccuracyRow*>> rows;
  for (const AccuracyRow& row : r.rows) {
    if (!subject.of(row)) continue;
    const std::string key = series_of(row);
    if (!rows.count(key)) order.push_back(key);
    rows[key].push_back(&row);
  }
  const double scale = error_scale(ref);
  std::vector<double> xs, ys{r.target_error};
  for (std::size_t i = 0; i < order.size(); ++i) {
    std::vector<const AccuracyRow*> v = rows[order[i]];
    std::sort(v.begin(), v.end(),
              [](const AccuracyRow* a, const AccuracyRow* b) { return a->seconds < b->seconds; });
    std::vector<std::pair<double, double>> s, m;
    std::vector<std::string> labels;
    for (const AccuracyRow* row : v) {
      s.push_back({row->seconds, row->std_error / scale});
      m.push_back({row->seconds, row->mean_error / scale});
      labels.push_back(short_setting(row->setting));
      xs.push_back(row->seconds);
      ys.push_back(row->std_error / scale);
      ys.push_back(row->mean_error / scale);
    }
    const std::string c = gnuplot::colour(i);
    p.series.push_back({order[i], "with linespoints pt 7 ps 1.1 lw 2", c, s});
    p.series.push_back({"", "with linespoints pt 6 ps 0.9 lw 1 dt 2", c, m});
    gnuplot::Series names{"", "with labels left offset char 0.6, char 0.5 font \",9\"", c, s};
    names.labels = labels;
    if (std::any_of(labels.begin(), labels.end(), [](const auto& l) { return !l.empty(); }))
      p.series.push_back(std::move(names));
  }
  p.levels.push_back({r.target_error,
                      "target: " + percent(r.target_error) + " of the reference std", "dt 3 lw 2",
                      "#000000"});
  p.x_range = decades(xs);
  // A label reaches about a decade to the right of its point.
  p.x_range->second *= 10;
  p.y_range = decades(ys);
  // An error of exactly 0 (a method exact for this quantity) has no place on a log axis: it is
  // drawn on the bottom edge, and the note says so.
  bool zero = false;
  for (gnuplot::Series& ser : p.series)
    for (auto& [x, y] : ser.points)
      if (y == 0.0) y = p.y_range->first, zero = true;
  if (zero) p.note += "; an error of 0 is drawn on the bottom edge";
  return p;
}

}  // namespace

std::string accuracy_csv(const AccuracyResult& r) {
  std::string out = csv_row({"point", "speed", "mode", "quantity", "method", "setting",
                             "mean_error", "std_error", "seconds", "evaluations"});
  for (const AccuracyRow& row : r.rows)
    out += csv_row({std::to_string(row.point + 1), number_text(row.speed), std::to_string(row.mode),
                    std::string(to_string(row.quantity)), row.method, row.setting,
                    number_text(row.mean_error), number_text(row.std_error),
                    number_text(row.seconds), std::to_string(row.evaluations)});
  return out;
}

json::object accuracy_summary_json(const AccuracyResult& r) {
  json::object o;
  o["study"] = r.study;
  o["kind"] = "accuracy";
  o["plugin"] = r.plugin;
  o["description"] = r.description;
  o["case"] = r.case_name;
  o["variables"] = r.variables;
  o["latent_variables"] = r.latent;
  o["threads"] = r.threads;
  o["seconds"] = json_number(r.seconds);
  o["target_error"] = r.target_error;
  json::array quantities;
  for (Quantity q : r.quantities) quantities.push_back(json::string(to_string(q)));
  o["quantities"] = quantities;
  json::array points;
  for (std::size_t k = 0; k < r.points.size(); ++k) {
    json::object po;
    po["point"] = k + 1;
    po["speed"] = json_number(r.points[k].speed);
    po["label"] = r.points[k].label;
    json::array modes;
    for (const Subject& subject : subjects(r)) {
      if (subject.point != k) continue;
      const AccuracyReference& ref = reference_of(r, subject);
      json::object mo, ro;
      mo["mode"] = subject.mode;
      mo["quantity"] = to_string(subject.quantity);
      ro["mean"] = json_number(ref.mean);
      ro["std"] = json_number(ref.std);
      ro["mean_error_estimate"] = json_number(ref.mean_error);
      ro["std_error_estimate"] = json_number(ref.std_error);
      ro["valid_fraction"] = json_number(ref.valid_fraction);
      ro["status"] = std::string(to_string(ref.status));
      ro["converged"] = ref.converged;
      ro["how"] = ref.how;
      ro["evaluations"] = ref.evaluations;
      ro["seconds"] = json_number(ref.seconds);
      ro["error_scale"] = json_number(error_scale(ref));
      mo["reference"] = ro;
      const Recommendation rec = recommend(r, subject);
      auto setting = [&](const AccuracyRow* row) {
        json::object b;
        b["method"] = row->method;
        b["setting"] = row->setting;
        b["seconds"] = json_number(row->seconds);
        b["mean_error"] = json_number(row->mean_error);
        b["std_error"] = json_number(row->std_error);
        b["error_share"] = json_number(error_share(*row, ref));
        return b;
      };
      if (rec.found()) {
        json::object b = setting(rec.best().cheapest);
        b["label"] = rec.best().method;
        mo["recommended"] = b;
      } else {
        mo["recommended"] = nullptr;
      }
      json::array methods;
      for (const MethodVerdict& v : rec.methods) {
        json::object b;
        b["label"] = v.method;
        b["cheapest_within_target"] = v.cheapest ? json::value(setting(v.cheapest)) : nullptr;
        b["closest"] = v.closest ? json::value(setting(v.closest)) : nullptr;
        b["reason"] =
            rec.found() && &v == &rec.best() ? "recommended" : reason(rec, v, ref, r.target_error);
        methods.push_back(b);
      }
      mo["methods"] = methods;
      modes.push_back(mo);
    }
    po["modes"] = modes;
    points.push_back(po);
  }
  o["points"] = points;
  o["settings"] = r.settings;
  return o;
}

std::vector<fs::path> write_accuracy_report(const AccuracyResult& r, const fs::path& dir,
                                            const ReportOptions& options) {
  options.validate();
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
  const DirectoryLock lock(dir);
  Staging staging;
  staging.stage_text(dir / (r.study + ".csv"), accuracy_csv(r));
  staging.stage_text(dir / (r.study + ".json"), json_text(accuracy_summary_json(r)));
  std::vector<fs::path> written = staging.commit();
  if (!options.plots) return written;
  std::vector<gnuplot::Plot> plots;
  std::vector<fs::path> finals;
  // The damped frequency's plots keep their names; another quantity's end in its name.
  for (const Subject& s : subjects(r)) {
    const std::string tail = s.quantity == Quantity::frequency
                                 ? std::string()
                                 : "_" + std::string(to_string(s.quantity));
    finals.push_back(dir / (r.study + "_point" + std::to_string(s.point + 1) + "_mode" +
                            std::to_string(s.mode) + tail + ".png"));
    plots.push_back(point_plot(r, s, finals.back()));
  }
  commit_plots([&](Staging& s) { gnuplot::stage_plots(s, plots, options.gnuplot); }, finals,
               options, written);
  return written;
}

void print_accuracy_summary(const AccuracyResult& r, std::ostream& os) {
  os << r.study << " (accuracy, " << r.plugin << ", case " << r.case_name << ", " << r.variables
     << (r.variables == 1 ? " variable): " : " variables): ") << counted(r.rows.size(), "run")
     << " in " << text(r.seconds, 3) << " s on " << counted(r.threads, "thread") << "\n";
  for (const Subject& s : subjects(r)) {
    const std::size_t k = s.point;
    const AccuracyReference& ref = reference_of(r, s);
    os << "\npoint " << k + 1 << ", speed " << text(r.points[k].speed, 6) << " rad/s"
       << (r.points[k].label.empty() ? "" : " (" + r.points[k].label + ")") << ", mode " << s.mode
       << " " << quantity_words(s.quantity) << ": reference mean " << text(ref.mean, 8) << " +- "
       << text(ref.mean_error, 2) << ", std " << text(ref.std, 6) << " +- "
       << text(ref.std_error, 2) << unit_after(s.quantity) << " (" << to_string(ref.status) << ", "
       << counted(ref.evaluations, "evaluation") << ")\n";
    if (at_floor(ref))
      os << "  its std is rounding noise (below 1e-9 of the mean): the variables do not move it; "
            "errors are measured against 1e-9 of the mean\n";
    const Recommendation rec = recommend(r, s);
    if (rec.found()) {
      const AccuracyRow& row = *rec.best().cheapest;
      os << "  use " << named(rec.best(), row) << ": " << text(row.seconds, 3) << " s, error "
         << percent(error_share(row, ref)) << " of " << scale_words(ref) << " (target "
         << percent(r.target_error) << ")\n";
    } else {
      os << "  no method reaches the target (" << percent(r.target_error) << " of "
         << scale_words(ref) << ")\n";
    }
    for (const MethodVerdict& v : rec.methods)
      if (!rec.found() || &v != &rec.best())
        os << "    " << std::left << std::setw(28) << v.method
           << reason(rec, v, ref, r.target_error) << "\n";
  }
  os << std::left;
}

}  // namespace spinvar
