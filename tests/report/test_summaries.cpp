// The terminal summaries of a design study and of an accuracy study, read back: every number
// they print equals (to the digits printed) the one in the JSON or CSV written from the same
// run, and every line a user needs is there (each variable, the objective, each constraint
// with its bound and verdict, feasibility, the Monte Carlo verdict; each point and mode with
// its reference, the recommended setting and why not the others, recomputed from the CSV).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "spinvar/model/plugin.hpp"
#include "spinvar/report/accuracy_report.hpp"
#include "spinvar/report/design_report.hpp"
#include "spinvar/run/accuracy_run.hpp"
#include "spinvar/run/design_run.hpp"
#include "spinvar/study/accuracy_study.hpp"
#include "spinvar/study/design_study.hpp"
#include "support/cli.hpp"
#include "support/support.hpp"

namespace {

using spinvar::test::pendulum_model;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// A table line's cells: separated by two spaces or more.
std::vector<std::string> cells(const std::string& line) {
  std::vector<std::string> out;
  static const std::regex gap(" {2,}");
  std::sregex_token_iterator it(line.begin(), line.end(), gap, -1), end;
  for (; it != end; ++it)
    if (!it->str().empty()) out.push_back(it->str());
  return out;
}

// A number printed with `digits` significant digits against the value it stands for.
bool printed(const std::string& text, double value, int digits) {
  if (!std::isfinite(value)) return text == "-";
  const double x = std::stod(text);
  return std::abs(x - value) <= 0.51 * std::pow(10.0, 1 - digits) * std::abs(value) + 1e-300;
}
bool printed(const std::string& text, const json::value& v, int digits) {
  return v.is_null() ? text == "-" : printed(text, v.to_number<double>(), digits);
}

const spinvar::ParametersOf kPendulum = [](const std::string&) {
  return pendulum_model().parameters();
};

}  // namespace

TEST_CASE("design summary: every line a user needs, its numbers those of the JSON", "[summaries]") {
  const Scratch s;
  const fs::path file = s.write("dsum.json", R"({
    "study": "dsum", "kind": "optimise", "plugin": "double_pendulum",
    "model": ")" + kModelFile.string() + R"(",
    "case": {"name": "T6", "tolerances": {"L1": {"relative": 0.06}, "L2": {"relative": 0.06}}},
    "design": {"m2": {"min": 0.5, "max": 30}, "L2": {"min": 0.8, "max": 1.2}},
    "objective": {"minimise": "std", "mode": 1, "speed": 1.5},
    "constraints": [
      {"quantity": "natural_frequency", "mode": 1, "speed": 1.5, "within": 0.5},
      {"quantity": "std", "mode": 2, "speed": 1.5, "max": 1.0},
      {"quantity": "frequency", "mode": 2, "speeds": {"values": [1.0, 2.0]}, "min": 0.1},
      {"quantity": "peak_std_speed", "mode": 1, "search": {"from": 0.5, "to": 2.0, "count": 7},
       "outside": [5, 6], "margin": 0.5}],
    "optimiser": {"algorithm": "LN_COBYLA", "starts": 2, "seed": 1, "max_evaluations": 40},
    "check": {"monte_carlo": {"samples": 400, "seed": 1}}})");
  const spinvar::DesignStudy study = spinvar::load_design_study(file, kPendulum);
  const spinvar::DesignStudyResult r = spinvar::run_design_study(pendulum_model(), study, {2, {}});
  spinvar::ReportOptions ro;
  ro.plots = false;
  spinvar::write_design_report(r, s.dir() / "out", ro);
  const json::object j = json::parse(read_file(s.dir() / "out" / "dsum.json")).as_object();
  std::ostringstream os;
  spinvar::print_design_summary(r, os);
  const std::string text = os.str();
  INFO("summary:\n" << text);
  const std::vector<std::string> lines = lines_of(text);
  REQUIRE(lines.size() > 10);

  // The head line: the run's size, as the JSON and the history CSV count it.
  std::smatch m;
  REQUIRE(std::regex_match(lines[0], m,
                           std::regex(R"(dsum \(optimise, double_pendulum\): LN_COBYLA, (\d+) )"
                                      R"(starts, (\d+) evaluations \((\d+) analyses\) in (\S+) s )"
                                      R"(on (\d+) threads)")));
  CHECK(std::stol(m[1]) == j.at("starts").as_int64());
  CHECK(std::stol(m[2]) == j.at("evaluations").as_int64());
  CHECK(std::stol(m[3]) == j.at("analyses").as_int64());
  CHECK(printed(m[4], j.at("optimiser_seconds"), 3));
  CHECK(std::stol(m[5]) == j.at("threads").as_int64());
  CHECK(read_csv(s.dir() / "out" / "dsum_history.csv").size() ==
        1 + static_cast<std::size_t>(j.at("evaluations").as_int64()));

  // The table: header, the two variables, the objective, one row per constraint value, feasible;
  // each with the unit of its values (the model's for a variable).
  std::size_t row = 2;
  REQUIRE(cells(lines[row]) == std::vector<std::string>{"unit", "start", "optimum"});
  const json::object &start = j.at("start").as_object(), &opt = j.at("optimum").as_object();
  const spinvar::ParameterSet& params = pendulum_model().parameters();
  for (const char* name : {"m2", "L2"}) {
    const auto c = cells(lines[++row]);
    INFO(lines[row]);
    REQUIRE(c.size() == 4);
    CHECK(c[0] == name);
    CHECK(c[1] == params[*params.find(name)].unit);
    for (const auto& [cell, side] : {std::pair{c[2], &start}, std::pair{c[3], &opt}}) {
      // A value at a bound of its box says which, as the JSON does.
      const json::value& at = side->at("at_bound").at(name);
      const std::string mark =
          at.is_null() ? "" : " (at " + std::string(at.as_string()) + " bound)";
      REQUIRE(cell.size() > mark.size());
      CHECK(cell.substr(cell.size() - mark.size()) == mark);
      CHECK(printed(cell.substr(0, cell.size() - mark.size()), side->at("design").at(name), 6));
    }
  }
  {
    const auto c = cells(lines[++row]);
    REQUIRE(c.size() == 4);
    CHECK(c[0] == "objective: std");
    CHECK(c[1] == "rad/s");
    CHECK(printed(c[2], start.at("objective"), 6));
    CHECK(printed(c[3], opt.at("objective"), 6));
  }
  const json::array& cons = opt.at("constraints").as_array();
  const json::array& cons0 = start.at("constraints").as_array();
  REQUIRE(cons.size() == 5);  // natural frequency, std, frequency at two speeds, peak
  const std::regex label(
      R"((\w+) mode (\d+)(?: at (\S+) rad/s)?(?: in \[(\S+), (\S+)\]| >= (\S+)| <= (\S+)|)"
      R"( outside \((\S+), (\S+)\)))");
  for (std::size_t i = 0; i < cons.size(); ++i) {
    const auto c = cells(lines[++row]);
    INFO(lines[row]);
    REQUIRE(c.size() == 4);
    const json::object& k = cons[i].as_object();
    REQUIRE(std::regex_match(c[0], m, label));
    CHECK(m[1] == std::string(k.at("quantity").as_string()));
    CHECK(std::stol(m[2]) == k.at("mode").as_int64());
    const bool peak = k.at("quantity").as_string() == "peak_std_speed";
    CHECK(m[3].matched == !peak);
    if (!peak) CHECK(printed(m[3], k.at("speed"), 4));
    if (m[4].matched) CHECK((printed(m[4], k.at("min"), 4) && printed(m[5], k.at("max"), 4)));
    if (m[6].matched) CHECK((printed(m[6], k.at("min"), 4) && k.at("max").is_null()));
    if (m[7].matched) CHECK((printed(m[7], k.at("max"), 4) && k.at("min").is_null()));
    if (m[8].matched)
      CHECK((peak && printed(m[8], k.at("min"), 4) && printed(m[9], k.at("max"), 4)));
    // Frequencies, their std and the peak's speed in rad/s; the damping ratio has none.
    CHECK(c[1] == (k.at("quantity").as_string() == "damping_ratio" ? "-" : "rad/s"));
    for (const auto& [cell, value] : {std::pair{c[2], &cons0[i]}, std::pair{c[3], &cons[i]}}) {
      const bool violated = cell.size() > 11 && cell.substr(cell.size() - 11) == " (violated)";
      CHECK(violated == !value->at("satisfied").as_bool());
      CHECK(printed(violated ? cell.substr(0, cell.size() - 11) : cell, value->at("value"), 6));
    }
  }
  {
    const auto c = cells(lines[++row]);
    REQUIRE(c.size() == 3);
    CHECK(c[0] == "feasible");
    CHECK((c[1] == "yes") == start.at("feasible").as_bool());
    CHECK((c[2] == "yes") == opt.at("feasible").as_bool());
  }

  // Every start: its NLopt result, evaluations, feasibility and objective, the best marked.
  const json::array& runs = j.at("runs").as_array();
  while (row < lines.size() && lines[row] != "starts:") ++row;
  REQUIRE(row + 1 + runs.size() < lines.size());
  CHECK(cells(lines[++row]) ==
        std::vector<std::string>{"start", "result", "evaluations", "feasible", "objective"});
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const json::object& run = runs[k].as_object();
    const auto c = cells(lines[++row]);
    INFO(lines[row]);
    REQUIRE(c.size() >= 5);
    CHECK(c[0] == std::to_string(k + 1));
    CHECK(c[1] == std::string(run.at("result").as_string()));
    CHECK(std::stol(c[2]) == run.at("evaluations").as_int64());
    CHECK((c[3] == "yes") == run.at("feasible").as_bool());
    CHECK(printed(c[4], run.at("feasible").as_bool() ? run.at("objective") : json::value(nullptr),
                  6));
    const bool best = static_cast<std::int64_t>(k) == j.at("best_start").as_int64();
    CHECK((c.size() > 5 && c[5].rfind("best", 0) == 0) == best);
  }

  // The Monte Carlo check: a line per checked speed (at most six here), then the verdicts.
  const json::object& mc = j.at("monte_carlo_check").as_object();
  const json::array& pts = mc.at("points").as_array();
  REQUIRE(pts.size() >= 3);
  REQUIRE(pts.size() <= 6);
  while (row < lines.size() && lines[row].rfind("Monte Carlo check at the optimum", 0) != 0) ++row;
  REQUIRE(row < lines.size());
  CHECK(lines[row] == "Monte Carlo check at the optimum (" +
                          std::to_string(mc.at("samples").as_int64()) + " samples, mode 1, " +
                          std::to_string(pts.size()) + " speeds):");
  const std::regex point(R"( +(\S+) rad/s: first-order std (\S+), Monte Carlo (\S+) \+- (\S+) )"
                         R"(\((\S+) se\)( +DISAGREES)?)");
  for (const json::value& v : pts) {
    const json::object& p = v.as_object();
    INFO(lines[row + 1]);
    REQUIRE(std::regex_match(lines[++row], m, point));
    CHECK(printed(m[1], p.at("speed"), 5));
    CHECK(printed(m[2], p.at("first_order_std"), 5));
    CHECK(printed(m[3], p.at("std"), 5));
    CHECK(printed(m[4], p.at("std_se"), 2));
    CHECK(printed(m[5], p.at("std_z"), 2));
    CHECK(m[6].matched == !p.at("agrees").as_bool());
  }
  CHECK(lines[++row] ==
        std::string("  ") + (mc.at("agrees").as_bool() ? "agrees" : "does NOT agree") +
            " within 3 standard errors at all " + std::to_string(pts.size()) + " speeds");
  CHECK(lines.back() == std::string("optimum ") +
                            (opt.at("feasible").as_bool() ? "feasible" : "NOT feasible") + "; " +
                            (j.at("confirmed").as_bool() ? "confirmed by Monte Carlo"
                                                         : "NOT confirmed by Monte Carlo"));
}

TEST_CASE("design summary: an optimum at a bound of its box is marked in the table and the JSON",
          "[summaries]") {
  // One variable, m2 in [1, 20], the std of mode 1 at 1.5 rad/s with L1 and L2 at 6 % (3 sigma,
  // so sigma 2 % of each). By the closed form that std is monotone in m2 over the box, so the
  // least lies at the end where it is smaller, and nowhere inside.
  namespace dp = spinvar::double_pendulum;
  const double lo = 1.0, hi = 20.0;
  auto fo_std = [](double m2) {
    const dp::Point pt = dp::solve({3.0, m2, 1.0, 1.0, 9.80665}, 1.5);
    return 0.02 * std::hypot(pt.domega(0, dp::kL1), pt.domega(0, dp::kL2));
  };
  int sign = 0;
  for (int i = 0; i < 200; ++i) {
    const double a = lo + (hi - lo) * i / 200, b = lo + (hi - lo) * (i + 1) / 200;
    const int d = fo_std(b) > fo_std(a) ? 1 : -1;
    REQUIRE((sign == 0 || d == sign));
    sign = d;
  }
  const std::string side = sign > 0 ? "lower" : "upper";
  const Scratch s;
  const fs::path file = s.write("bound.json", R"({
    "study": "bound", "kind": "optimise", "plugin": "double_pendulum",
    "model": ")" + kModelFile.string() + R"(",
    "case": {"name": "T6", "tolerances": {"L1": {"relative": 0.06}, "L2": {"relative": 0.06}}},
    "design": {"m2": {"min": 1, "max": 20}},
    "objective": {"minimise": "std", "mode": 1, "speed": 1.5},
    "optimiser": {"algorithm": "LN_BOBYQA", "starts": 2, "seed": 1, "max_evaluations": 200}})");
  const spinvar::DesignStudy study = spinvar::load_design_study(file, kPendulum);
  const spinvar::DesignStudyResult r = spinvar::run_design_study(pendulum_model(), study, {2, {}});
  spinvar::ReportOptions ro;
  ro.plots = false;
  spinvar::write_design_report(r, s.dir() / "out", ro);
  const json::object j = json::parse(read_file(s.dir() / "out" / "bound.json")).as_object();
  const double m2 = j.at("optimum").at("design").at("m2").to_number<double>();
  CHECK(std::abs(m2 - (sign > 0 ? lo : hi)) <= 1e-6 * (hi - lo));
  CHECK(j.at("optimum").at("at_bound").at("m2") == json::value(side));
  CHECK(j.at("start").at("at_bound").at("m2").is_null());  // the model's 3 kg, inside
  const json::array& runs = j.at("runs").as_array();
  REQUIRE(runs.size() == 2);
  for (const json::value& run : runs) CHECK(run.at("at_bound").at("m2") == json::value(side));
  std::ostringstream os;
  spinvar::print_design_summary(r, os);
  const std::string text = os.str();
  INFO(text);
  const std::vector<std::string> lines = lines_of(text);
  REQUIRE(lines.size() > 3);
  CHECK(cells(lines[3]) == std::vector<std::string>{"m2", "kg", "3", cells(lines[3]).back()});
  CHECK(cells(lines[3]).back().find(" (at " + side + " bound)") != std::string::npos);
  CHECK_THAT(text, Catch::Contains("at a bound of its box: m2 = "));
}

namespace {

// A CSV row's method as the report groups them: collocation per grid.
std::string group_of(const std::vector<std::string>& row) {
  const std::size_t g = row[5].find("grid=");
  return g == std::string::npos ? row[4] : row[4] + " " + row[5].substr(g);
}

// The accuracy summary, JSON and CSV written from one run, read back: each point's reference,
// the recommendation recomputed from the CSV (per method the setting with the fewest
// evaluations among those whose mean and std errors are both within the target share of the
// reference std, and of these the least wall time) and, per other method, whether any of its
// settings is within the target.
void check_accuracy_outputs(const spinvar::AccuracyResult& r, const fs::path& dir) {
  spinvar::ReportOptions ro;
  ro.plots = false;
  spinvar::write_accuracy_report(r, dir, ro);
  const json::object j = json::parse(read_file(dir / (r.study + ".json"))).as_object();
  const auto csv = read_csv(dir / (r.study + ".csv"));
  REQUIRE(csv.size() > 1);
  REQUIRE(csv[0][0] == "point");
  const double target = j.at("target_error").to_number<double>();
  std::ostringstream os;
  spinvar::print_accuracy_summary(r, os);
  const std::string text = os.str();
  INFO("summary:\n" << text);
  const std::vector<std::string> lines = lines_of(text);

  std::smatch m;
  REQUIRE(std::regex_match(lines[0], m,
                           std::regex(r.study + R"( \(accuracy, (\w+), case (\S+), (\d+) )"
                                                R"(variables?\): (\d+) runs in (\S+) s on (\d+) )"
                                                R"(threads)")));
  CHECK(std::stoul(m[4]) == csv.size() - 1);
  CHECK(printed(m[5], j.at("seconds"), 3));
  CHECK(std::stol(m[6]) == j.at("threads").as_int64());

  const std::regex head(
      R"(point (\d+), speed (\S+) rad/s(?: \((.*?)\))?, mode (\d+) ([a-z ]+): reference )"
      R"(mean (\S+) \+- (\S+), std (\S+) \+- (\S+)( rad/s)? \((\w+), (\d+) )"
      R"(evaluations\))");
  const std::regex use(R"(  use (.+): (\S+) s, error (\S+) % of (the reference std|1e-9 of the )"
                       R"(mean) \(target (\S+) %\))");
  std::size_t row = 1;
  const json::array& points = j.at("points").as_array();
  for (std::size_t k = 0; k < points.size(); ++k)
    for (const json::value& mv : points[k].at("modes").as_array()) {
      const json::object& mo = mv.as_object();
      const json::object& ref = mo.at("reference").as_object();
      const int mode = static_cast<int>(mo.at("mode").as_int64());
      const std::string quantity(mo.at("quantity").as_string());
      REQUIRE(row + 1 < lines.size());
      CHECK(lines[row++].empty());
      INFO(lines[row]);
      REQUIRE(std::regex_match(lines[row++], m, head));
      CHECK(std::stoul(m[1]) == k + 1);
      CHECK(printed(m[2], points[k].at("speed"), 6));
      CHECK(m[3].str() == std::string(points[k].at("label").as_string()));
      CHECK(std::stoi(m[4]) == mode);
      // The quantity in words, and a unit only for the frequencies.
      const std::map<std::string, std::string> words = {{"frequency", "damped frequency"},
                                                        {"natural_frequency", "natural frequency"},
                                                        {"damping_ratio", "damping ratio"}};
      CHECK(m[5] == words.at(quantity));
      CHECK(printed(m[6], ref.at("mean"), 8));
      CHECK(printed(m[7], ref.at("mean_error_estimate"), 2));
      CHECK(printed(m[8], ref.at("std"), 6));
      CHECK(printed(m[9], ref.at("std_error_estimate"), 2));
      CHECK(m[10].matched == (quantity != "damping_ratio"));
      CHECK(m[11] == std::string(ref.at("status").as_string()));
      CHECK(std::stol(m[12]) == ref.at("evaluations").as_int64());

      // From the CSV: per method, in the order of its rows, whether a setting is within the
      // target and the quickest that is; over all of them the quickest.
      // Errors count against the reference std, or 1e-9 of the mean where the std is below
      // that (rounding noise).
      const double mean = ref.at("mean").to_number<double>();
      const double scale =
          std::max(ref.at("std").to_number<double>(), 1e-9 * std::max(1.0, std::abs(mean)));
      // Boost.JSON 1.81 reads a double to within an ulp, not always to the bit.
      CHECK_THAT(ref.at("error_scale").to_number<double>(), Catch::WithinRel(scale, 1e-15));
      const double allowed = target * scale;
      if (scale > ref.at("std").to_number<double>()) {
        REQUIRE(row < lines.size());
        CHECK(lines[row++].rfind("  its std is rounding noise (below 1e-9 of the mean)", 0) == 0);
      }
      std::vector<std::string> groups;
      std::map<std::string, const std::vector<std::string>*> cheapest;
      std::map<std::string, int> settings;
      const std::vector<std::string>* best = nullptr;
      for (std::size_t i = 1; i < csv.size(); ++i) {
        const auto& c = csv[i];
        if (c[0] != std::to_string(k + 1) || c[2] != std::to_string(mode) || c[3] != quantity)
          continue;
        const std::string g = group_of(c);
        if (std::find(groups.begin(), groups.end(), g) == groups.end()) groups.push_back(g);
        ++settings[g];
        if (!(std::max(std::stod(c[6]), std::stod(c[7])) <= allowed)) continue;
        // Within a method the fewest evaluations (then the least time); between them the time.
        const auto fewer = [](const std::vector<std::string>& x,
                              const std::vector<std::string>& y) {
          const long ex = std::stol(x[9]), ey = std::stol(y[9]);
          return ex < ey || (ex == ey && std::stod(x[8]) < std::stod(y[8]));
        };
        if (!cheapest.count(g) || fewer(c, *cheapest[g])) cheapest[g] = &c;
      }
      for (const std::string& g : groups)
        if (cheapest.count(g) && (!best || std::stod((*cheapest[g])[8]) < std::stod((*best)[8])))
          best = cheapest[g];
      const json::value& rec = mo.at("recommended");
      REQUIRE(rec.is_null() == !best);
      std::string chosen;
      if (best) {
        chosen = group_of(*best);
        CHECK(rec.at("method").as_string() == (*best)[4]);
        CHECK(rec.at("setting").as_string() == (*best)[5]);
        CHECK_THAT(rec.at("seconds").to_number<double>(),
                   Catch::WithinRel(std::stod((*best)[8]), 1e-15));
        INFO(lines[row]);
        REQUIRE(std::regex_match(lines[row++], m, use));
        const std::string label = std::string(rec.at("label").as_string());
        std::string setting;  // without the grid, which the label names
        std::istringstream words((*best)[5]);
        for (std::string w; words >> w;)
          if (w != "-" && w.rfind("grid=", 0) != 0) setting += " " + w;
        CHECK(m[1] == label + setting);
        CHECK(printed(m[2], std::stod((*best)[8]), 3));
        const double share = std::max(std::stod((*best)[6]), std::stod((*best)[7])) / scale;
        CHECK(printed(m[3], 100 * share, 2));
        CHECK(m[4] == (scale > ref.at("std").to_number<double>() ? "1e-9 of the mean"
                                                                 : "the reference std"));
        CHECK(printed(m[5], 100 * target, 2));
      } else {
        CHECK(lines[row++].rfind("  no method reaches the target", 0) == 0);
      }
      const json::array& methods = mo.at("methods").as_array();
      REQUIRE(methods.size() == groups.size());
      for (std::size_t i = 0; i < groups.size(); ++i) {
        const json::object& v = methods[i].as_object();
        const std::string reason(v.at("reason").as_string());
        const auto it = cheapest.find(groups[i]);
        INFO(groups[i] << ": " << reason);
        CHECK(v.at("cheapest_within_target").is_null() == (it == cheapest.end()));
        if (it != cheapest.end())
          CHECK(v.at("cheapest_within_target").at("setting").as_string() == (*it->second)[5]);
        if (groups[i] == chosen) {
          CHECK(reason == "recommended");
          continue;
        }
        if (it != cheapest.end())
          CHECK(reason.rfind("within the target", 0) == 0);
        else if (settings[groups[i]] == 1)
          CHECK(reason.rfind("over the target", 0) == 0);
        else
          CHECK(reason.rfind(
                    "none of its " + std::to_string(settings[groups[i]]) + " settings reaches it",
                    0) == 0);
        // The terminal's line: the method's name padded to 28 columns, then the reason.
        REQUIRE(row < lines.size());
        const std::string label(v.at("label").as_string());
        CHECK(lines[row++] == "    " + label +
                                  std::string(28 - std::min<std::size_t>(28, label.size()), ' ') +
                                  reason);
      }
    }
  CHECK(row == lines.size());
}

const spinvar::AccuracyResult run_accuracy(const spinvar::AccuracyStudy& study,
                                           const spinvar::Model& model) {
  spinvar::AccuracyRunOptions ao;
  ao.threads = 2;
  return spinvar::run_accuracy_study(model, study, ao);
}

}  // namespace

TEST_CASE("accuracy summary: references and the recommendation, those of the JSON and the CSV",
          "[summaries]") {
  const Scratch s;
  const fs::path file = s.write("asum.json", R"({
    "study": "asum", "kind": "accuracy", "plugin": "double_pendulum",
    "model": ")" + kModelFile.string() + R"(",
    "case": {"name": "T3", "tolerances": {"L1": {"relative": 0.03}, "L2": {"relative": 0.03}}},
    "points": [1.0, {"speed": 2.6, "label": "near the critical speed"}],
    "modes": [1, 2],
    "quantities": ["frequency", "natural_frequency"],
    "methods": [{"monte_carlo": {"samples": [100, 400], "seed": 3}},
                {"collocation": {"level": [1, 2, 3]}}, "first_order"],
    "reference": {"tolerance": 1e-6}})");
  const spinvar::AccuracyStudy study = spinvar::load_accuracy_study(file, kPendulum);
  check_accuracy_outputs(run_accuracy(study, pendulum_model()), s.dir() / "out");
  // A target so tight that nothing reaches it: the summary says so.
  json::object tight = json::parse(read_file(file)).as_object();
  tight["target_error"] = 1e-12;
  const fs::path tf = s.write("asum_tight.json", json::serialize(tight));
  const spinvar::AccuracyStudy ts = spinvar::load_accuracy_study(tf, kPendulum);
  const spinvar::AccuracyResult tr = run_accuracy(ts, pendulum_model());
  check_accuracy_outputs(tr, s.dir() / "tight");
  std::ostringstream os;
  spinvar::print_accuracy_summary(tr, os);
  CHECK_THAT(os.str(),
             Catch::Contains("no method reaches the target (1e-10 % of the reference std)"));
}

// [slow]: the shipped settings include Monte Carlo at 100000 samples (about 30 s on 2 cores).
TEST_CASE("the shipped accuracy studies recommend the cheapest setting within the target",
          "[summaries][slow]") {
  const spinvar::PluginRegistry reg({std::string(SPINVAR_BINARY_DIR) + "/plugins"});
  for (const char* name : {"double_pendulum_accuracy", "governor_accuracy"}) {
    INFO(name);
    std::shared_ptr<const spinvar::Model> model;
    const spinvar::ParametersOf of = [&](const std::string& plugin,
                                         const spinvar::OptionValues& options) {
      model = std::make_shared<const spinvar::Model>(reg.load(plugin), options);
      return model->parameters();
    };
    const fs::path file = fs::path(SPINVAR_SOURCE_DIR) / "studies" / (std::string(name) + ".json");
    const spinvar::AccuracyStudy study = spinvar::load_accuracy_study(file, of);
    REQUIRE(model);
    CHECK(study.target_error == 0.01);
    const Scratch s;
    check_accuracy_outputs(run_accuracy(study, *model), s.dir());
  }
}
