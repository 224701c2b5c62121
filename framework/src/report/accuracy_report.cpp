#include "spinvar/report/accuracy_report.hpp"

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
#include "spinvar/methods/method.hpp"

namespace spinvar {
namespace {

namespace json = boost::json;
namespace fs = std::filesystem;

// Within this share of the reference std a setting counts as accurate (the summary's choice).
constexpr double kGoodEnough = 0.01;

std::string text(double x, int digits = 3) {
  if (!std::isfinite(x)) return "-";
  std::ostringstream os;
  os << std::setprecision(digits) << x;
  return os.str();
}

const AccuracyReference& reference_of(const AccuracyResult& r, std::size_t point, int mode) {
  for (const AccuracyReference& ref : r.references)
    if (ref.point == point && ref.mode == mode) return ref;
  return r.references.front();
}

// A method's curve in the plots: its name, and the grid for collocation.
std::string series_of(const AccuracyRow& row) {
  std::string s = method_label(row.method);
  if (row.setting.find("grid=smolyak") != std::string::npos) s += " (Smolyak)";
  if (row.setting.find("grid=tensor") != std::string::npos) s += " (tensor)";
  return s;
}

// The cheapest setting of each method (by wall time) whose std is within kGoodEnough of the
// reference's, at a point and mode; "" when none is.
struct Choice {
  std::string method, setting;
  double seconds = 0, std_error = 0;
};
std::vector<Choice> choices(const AccuracyResult& r, std::size_t point, int mode) {
  const AccuracyReference& ref = reference_of(r, point, mode);
  std::map<std::string, Choice> best;
  std::vector<std::string> order;
  for (const AccuracyRow& row : r.rows) {
    if (row.point != point || row.mode != mode) continue;
    const std::string key = series_of(row);
    if (std::find(order.begin(), order.end(), key) == order.end()) order.push_back(key);
    if (!(row.std_error <= kGoodEnough * ref.std)) continue;
    auto it = best.find(key);
    if (it == best.end() || row.seconds < it->second.seconds)
      best[key] = {key, row.setting, row.seconds, row.std_error};
  }
  std::vector<Choice> out;
  for (const std::string& k : order) {
    auto it = best.find(k);
    out.push_back(it != best.end() ? it->second : Choice{k, "", std::nan(""), std::nan("")});
  }
  return out;
}

gnuplot::Plot point_plot(const AccuracyResult& r, std::size_t k, const fs::path& file) {
  const AccuracyPoint& pt = r.points[k];
  const int mode = r.modes.front();
  const AccuracyReference& ref = reference_of(r, k, mode);
  std::string title =
      r.study + ": mode " + std::to_string(mode) + " at " + text(pt.speed, 6) + " rad/s";
  if (!pt.label.empty()) title += " (" + pt.label + ")";
  gnuplot::Plot p(file, title, "error / reference std (-)");
  p.xlabel = "wall time (s)";
  p.log_x = p.log_y = true;
  p.note = "solid: error of the std; dashed: error of the mean; reference std " + text(ref.std, 4) +
           " rad/s +- " + text(ref.std_error, 2);
  std::vector<std::string> order;
  std::map<std::string, std::vector<const AccuracyRow*>> rows;
  for (const AccuracyRow& row : r.rows) {
    if (row.point != k || row.mode != mode) continue;
    const std::string key = series_of(row);
    if (!rows.count(key)) order.push_back(key);
    rows[key].push_back(&row);
  }
  const double scale = ref.std > 0 ? ref.std : 1.0;
  for (std::size_t i = 0; i < order.size(); ++i) {
    std::vector<const AccuracyRow*> v = rows[order[i]];
    std::sort(v.begin(), v.end(),
              [](const AccuracyRow* a, const AccuracyRow* b) { return a->seconds < b->seconds; });
    std::vector<std::pair<double, double>> s, m;
    for (const AccuracyRow* row : v) {
      s.push_back({row->seconds, row->std_error / scale});
      m.push_back({row->seconds, row->mean_error / scale});
    }
    const std::string c = gnuplot::colour(i);
    p.series.push_back({order[i], "with linespoints pt 7 ps 1.1 lw 2", c, s});
    p.series.push_back({"", "with linespoints pt 6 ps 0.9 lw 1 dt 2", c, m});
  }
  return p;
}

}  // namespace

std::string accuracy_csv(const AccuracyResult& r) {
  std::string out = csv_row({"point", "speed", "mode", "method", "setting", "mean_error",
                             "std_error", "seconds", "evaluations"});
  for (const AccuracyRow& row : r.rows)
    out +=
        csv_row({std::to_string(row.point + 1), number_text(row.speed), std::to_string(row.mode),
                 row.method, row.setting, number_text(row.mean_error), number_text(row.std_error),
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
  o["good_enough"] = kGoodEnough;
  json::array points;
  for (std::size_t k = 0; k < r.points.size(); ++k) {
    json::object po;
    po["point"] = k + 1;
    po["speed"] = json_number(r.points[k].speed);
    po["label"] = r.points[k].label;
    json::array modes;
    for (int mode : r.modes) {
      const AccuracyReference& ref = reference_of(r, k, mode);
      json::object mo, ro;
      mo["mode"] = mode;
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
      mo["reference"] = ro;
      json::array best;
      for (const Choice& c : choices(r, k, mode)) {
        json::object b;
        b["method"] = c.method;
        b["setting"] = c.setting.empty() ? json::value(nullptr) : json::value(c.setting);
        b["seconds"] = json_number(c.seconds);
        b["std_error"] = json_number(c.std_error);
        best.push_back(b);
      }
      mo["cheapest_within_1_percent"] = best;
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
  staging.stage_text(dir / (r.study + "_accuracy.csv"), accuracy_csv(r));
  staging.stage_text(dir / (r.study + "_accuracy.json"), json_text(accuracy_summary_json(r)));
  std::vector<fs::path> written = staging.commit();
  if (!options.plots) return written;
  std::vector<gnuplot::Plot> plots;
  std::vector<fs::path> finals;
  for (std::size_t k = 0; k < r.points.size(); ++k) {
    finals.push_back(dir / (r.study + "_accuracy_" + std::to_string(k + 1) + ".png"));
    plots.push_back(point_plot(r, k, finals.back()));
  }
  commit_plots([&](Staging& s) { gnuplot::stage_plots(s, plots, options.gnuplot); }, finals,
               options, written);
  return written;
}

void print_accuracy_summary(const AccuracyResult& r, std::ostream& os) {
  os << r.study << " (accuracy, " << r.plugin << ", case " << r.case_name << ", " << r.variables
     << (r.variables == 1 ? " variable): " : " variables): ") << r.rows.size() << " runs in "
     << text(r.seconds, 3) << " s on " << r.threads << " threads\n";
  for (std::size_t k = 0; k < r.points.size(); ++k)
    for (int mode : r.modes) {
      const AccuracyReference& ref = reference_of(r, k, mode);
      os << "\npoint " << k + 1 << ", speed " << text(r.points[k].speed, 6) << " rad/s"
         << (r.points[k].label.empty() ? "" : " (" + r.points[k].label + ")") << ", mode " << mode
         << ": reference mean " << text(ref.mean, 8) << " +- " << text(ref.mean_error, 2)
         << ", std " << text(ref.std, 6) << " +- " << text(ref.std_error, 2) << " rad/s ("
         << to_string(ref.status) << ", " << ref.evaluations << " evaluations)\n";
      os << "  cheapest within 1 % of the reference std:\n";
      for (const Choice& c : choices(r, k, mode))
        os << "    " << std::left << std::setw(28) << c.method
           << (c.setting.empty() ? std::string("none of its settings")
                                 : c.setting + ", " + text(c.seconds, 3) + " s")
           << "\n";
    }
  os << std::left;
}

}  // namespace spinvar
