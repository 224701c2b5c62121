#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <boost/json.hpp>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "spinvar/io/staging.hpp"
#include "spinvar/report/report.hpp"

namespace fs = std::filesystem;
namespace json = boost::json;
using namespace spinvar;

namespace {

// A fresh directory, removed afterwards unless SPINVAR_KEEP_TEST_OUTPUT is set (to look at the
// plots).
struct TempDir {
  fs::path path;
  TempDir() {
    static std::atomic<int> counter{0};
    path = fs::temp_directory_path() /
           ("spinvar_test_report_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    if (std::getenv("SPINVAR_KEEP_TEST_OUTPUT"))
      std::cerr << "kept " << path << '\n';
    else
      fs::remove_all(path);
  }
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::set<std::string> listing(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

std::set<std::string> names_of(const std::vector<fs::path>& files) {
  std::set<std::string> names;
  for (const auto& f : files) names.insert(f.filename().string());
  return names;
}

// RFC 4180 records (LF line ends, quoted fields may hold commas and doubled quotes).
std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1);
  std::string field;
  bool quoted = false, in_row = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
      in_row = true;
    } else if (c == ',') {
      rows.back().push_back(field);
      field.clear();
      in_row = true;
    } else if (c == '\n') {
      rows.back().push_back(field);
      field.clear();
      rows.emplace_back();
      in_row = false;
    } else {
      field += c;
      in_row = true;
    }
  }
  if (in_row) rows.back().push_back(field);
  if (rows.back().empty()) rows.pop_back();
  return rows;
}

double to_double(const std::string& s) {
  char* end = nullptr;
  double x = std::strtod(s.c_str(), &end);
  REQUIRE(end == s.c_str() + s.size());
  return x;
}

bool same(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

// A double pendulum on a spinning shaft, roughly: mode 1 falls to zero at the critical speed
// (15 rad/s) where the hanging equilibrium bifurcates, and first order blows up there.
StudyResult synthetic(std::vector<std::string> methods = {"first_order", "analytic",
                                                          "monte_carlo"}) {
  StudyResult r;
  r.study = "dp_test";
  r.plugin = "double_pendulum";
  r.output_names = {"theta1", "theta2"};
  r.modes = {1, 2};
  r.cases = {"tight", "medium \"5%\"", "loose, 10%"};
  r.methods = methods;
  r.threads = 4;
  r.seconds = 3.75;
  r.settings = json::object{{"speeds", json::object{{"from", 0}, {"to", 40}, {"step", 0.4}}},
                            {"weird", std::nan("")}};
  r.paper = PaperTiming{"Table 1", 3.297, 3286.0, 997.0};
  const double crit = 15.0;
  const double sigmas[] = {0.01, 0.03, 0.05};
  std::vector<double> speeds;
  for (int i = 0; i <= 100; ++i) speeds.push_back(0.4 * i);

  auto omega = [&](int mode, double w) {
    return mode == 1 ? 0.9 * std::sqrt(std::fabs(crit * crit - w * w))
                     : std::sqrt(900 + 0.8 * w * w);
  };
  for (std::size_t i = 0; i < speeds.size(); ++i) {
    const double w = speeds[i];
    NominalRow n;
    n.speed = w;
    if (i == 70) {  // a speed where Newton failed: no outputs, no frequencies
      n.status = Status::no_equilibrium;
      n.stable = false;
      n.mode_status = {Status::failed, Status::failed};
      n.frequencies = {0.0, 0.0};
      n.damping_ratios = {0.0, 0.0};
    } else {
      const double t1 = w < crit ? 0.0 : std::acos(crit * crit / (w * w));
      n.outputs = {t1, 1.2 * t1};
      n.frequencies = {omega(1, w), omega(2, w)};
      n.damping_ratios = {0.0, 0.01 + 0.0002 * w};
      n.mode_status = {Status::ok, Status::ok};
    }
    r.nominal.push_back(n);
  }
  for (std::size_t c = 0; c < r.cases.size(); ++c)
    for (const auto& method : r.methods)
      for (std::size_t i = 0; i < speeds.size(); ++i)
        for (int mode : r.modes) {
          const double w = speeds[i], f = omega(mode, w), s = sigmas[c];
          MomentRow row;
          row.case_name = r.cases[c];
          row.speed = w;
          row.mode = mode;
          row.method = method;
          row.mean = f;
          const double fo = mode == 1 ? s * 40.0 / std::max(f, 1e-3) : s * 0.5 * f;
          const double mc = mode == 1 ? s * 40.0 / std::sqrt(f * f + 40.0 * s) : s * 0.5 * f;
          if (method == "first_order") {
            row.std = fo;
            row.evaluations = 7;
            if (3.0 * fo >= f) row.status = Status::near_bifurcation;
            row.nonlinearity = 3.0 * fo / f;
            row.bifurcation_margin = f / fo;
            row.damping_margin = kValidityCap;
            row.residual = 1e-15;
            row.stiffness_condition = 12.5;
          } else if (method == "analytic") {
            row.std = 0.5 * (fo + mc);
            row.evaluations = 20;
            if (c == 2 && mode == 2) {  // the analytic method failed throughout
              row.std = std::nan("");
              row.mean = std::nan("");
              row.status = Status::failed;
            }
          } else {
            row.std = mc * (1.0 + 0.02 * std::sin(7.0 * w));
            row.mean = f - 0.5 * s;
            row.mean_se = row.std / std::sqrt(3000.0);
            row.std_se = row.std / std::sqrt(6000.0);
            row.evaluations = 3000;
            if (i == 37) row.status = Status::partial;
            row.overdamped_fraction = i == 40 ? 0.25 : 0.0;
            row.failed_fraction = i == 37 ? 0.01 : 0.0;
            row.tracking_failed_fraction = i == 37 ? 0.004 : 0.0;
          }
          row.damping_ratio = mode == 2 ? 0.01 : 0.0;
          row.seconds = 1e-4 * static_cast<double>(row.evaluations) + 0.1;
          r.rows.push_back(row);
        }
  for (const auto& m : r.methods)
    r.timings.push_back({m,
                         m == "first_order" ? 0.5
                         : m == "analytic"  ? 1.25
                                            : 2.0,
                         m == "monte_carlo" ? 3000L * 303 : 7L * 303});
  return r;
}

TEST_CASE("report: two writers of one folder never mix their files", "[report][parallel]") {
  TempDir dir;
  StudyResult a = synthetic(), b = synthetic();
  for (auto& row : a.rows) row.mean = 1.25;
  for (auto& row : b.rows) row.mean = 2.5;
  a.seconds = 1.0;
  b.seconds = 2.0;
  std::atomic<bool> mixed{false};
  auto writer = [&](const StudyResult& r) {
    for (int i = 0; i < 40; ++i) write_report(r, dir.path, {.plots = false});
  };
  std::thread t1(writer, std::cref(a)), t2(writer, std::cref(b));
  // Read the set while they write: under the folder's lock, CSV and JSON come from one run.
  for (int i = 0; i < 200 && !mixed; ++i) {
    const DirectoryLock lock(dir.path);
    if (!fs::exists(dir.path / "dp_test.csv") || !fs::exists(dir.path / "dp_test.json")) continue;
    const bool csv_a = slurp(dir.path / "dp_test.csv").find(",1.25,") != std::string::npos;
    const double secs =
        json::parse(slurp(dir.path / "dp_test.json")).at("seconds").to_number<double>();
    if (csv_a != (secs == 1.0)) mixed = true;
  }
  t1.join();
  t2.join();
  CHECK_FALSE(mixed);
  for (const auto& f : listing(dir.path)) CHECK(f.find(".tmp-") == std::string::npos);
}

}  // namespace

TEST_CASE("report: moments CSV round-trips every double exactly", "[report]") {
  TempDir dir;
  StudyResult r = synthetic();
  // Values that %.15g would not round-trip, and the extremes.
  r.rows[0].mean = 0.1 + 0.2;
  r.rows[0].std = 1.0 / 3.0;
  r.rows[1].mean_se = 5e-324;
  r.rows[1].std_se = 1.7976931348623157e308;
  r.rows[2].seconds = -0.0;
  r.rows[3].damping_ratio = std::nan("");
  r.rows[4].std = INFINITY;
  r.rows[1].quantity = Quantity::natural_frequency;
  r.rows[2].quantity = Quantity::damping_ratio;

  auto files = write_report(r, dir.path, {.plots = false});
  CHECK(names_of(files) ==
        std::set<std::string>{"dp_test.csv", "dp_test_nominal.csv", "dp_test.json"});
  CHECK(listing(dir.path) == names_of(files));

  const std::string text = slurp(dir.path / "dp_test.csv");
  CHECK(text.substr(0, text.find('\n')) ==
        "case,speed,mode,quantity,method,mean,std,mean_se,std_se,damping_ratio,evaluations,seconds,"
        "status,"
        "overdamped_fraction,failed_fraction,tracking_failed_fraction,nonlinearity,"
        "bifurcation_margin,damping_margin,residual,stiffness_condition,relative_std");
  auto rows = parse_csv(text);
  REQUIRE(rows.size() == r.rows.size() + 1);
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const auto& f = rows[i + 1];
    const MomentRow& m = r.rows[i];
    REQUIRE(f.size() == 22);
    CHECK(f[0] == m.case_name);
    CHECK(same(to_double(f[1]), m.speed));
    CHECK(std::stoi(f[2]) == m.mode);
    CHECK(f[3] == to_string(m.quantity));
    CHECK(f[4] == m.method);
    CHECK(same(to_double(f[5]), m.mean));
    CHECK(same(to_double(f[6]), m.std));
    CHECK(same(to_double(f[7]), m.mean_se));
    CHECK(same(to_double(f[8]), m.std_se));
    CHECK(same(to_double(f[9]), m.damping_ratio));
    CHECK(std::stol(f[10]) == m.evaluations);
    CHECK(same(to_double(f[11]), m.seconds));
    CHECK(f[12] == to_string(m.status));
    // Not applicable (NaN): an empty field; otherwise the number.
    const double optional[] = {m.overdamped_fraction,
                               m.failed_fraction,
                               m.tracking_failed_fraction,
                               m.nonlinearity,
                               m.bifurcation_margin,
                               m.damping_margin,
                               m.residual,
                               m.stiffness_condition};
    for (std::size_t k = 0; k < 8; ++k) {
      if (std::isnan(optional[k]))
        CHECK(f[13 + k].empty());
      else
        CHECK(same(to_double(f[13 + k]), optional[k]));
    }
    // The spread as a share of the value, where the mean is a nonzero number.
    if (std::isfinite(m.mean) && m.mean != 0 && std::isfinite(m.std))
      CHECK(same(to_double(f[21]), m.std / std::abs(m.mean)));
    else
      CHECK(f[21].empty());
  }
  CHECK(std::signbit(to_double(rows[3][11])));
  // The case names with a comma and with quotes are quoted as RFC 4180 says.
  CHECK(text.find("\n\"loose, 10%\",") != std::string::npos);
  CHECK(text.find("\n\"medium \"\"5%\"\"\",") != std::string::npos);
}

TEST_CASE("report: nominal CSV has one column per output and per mode", "[report]") {
  TempDir dir;
  StudyResult r = synthetic();
  write_report(r, dir.path, {.plots = false});
  auto rows = parse_csv(slurp(dir.path / "dp_test_nominal.csv"));
  REQUIRE(rows.size() == r.nominal.size() + 1);
  CHECK(rows[0] == std::vector<std::string>{"speed", "status", "stable", "theta1", "theta2",
                                            "frequency_1", "frequency_2", "damping_ratio_1",
                                            "damping_ratio_2", "mode_status_1", "mode_status_2"});
  for (std::size_t i = 0; i < r.nominal.size(); ++i) {
    const auto& f = rows[i + 1];
    const NominalRow& n = r.nominal[i];
    REQUIRE(f.size() == 11);
    CHECK(same(to_double(f[0]), n.speed));
    CHECK(f[1] == to_string(n.status));
    CHECK(f[2] == (n.stable ? "true" : "false"));
    for (std::size_t k = 0; k < 2; ++k) {
      if (n.outputs.empty())
        CHECK(f[3 + k].empty());
      else
        CHECK(same(to_double(f[3 + k]), n.outputs[k]));
      CHECK(same(to_double(f[5 + k]), n.frequencies[k]));
      CHECK(same(to_double(f[7 + k]), n.damping_ratios[k]));
      CHECK(f[9 + k] == to_string(n.mode_status[k]));
    }
  }
  CHECK(rows[71][1] == "no_equilibrium");
}

TEST_CASE("report: JSON holds timings ratios and summary and no NaN", "[report]") {
  TempDir dir;
  StudyResult r = synthetic();
  r.timings.push_back({"setup", std::nan(""), 0});
  r.settings["sum"] = 0.1 + 0.2;
  r.settings["big"] = 1e300;
  write_report(r, dir.path, {.plots = false});
  const std::string text = slurp(dir.path / "dp_test.json");
  // Shortest text that reads back exactly (as strtod, Python or jq read it).
  CHECK(text.find("\"sum\": 0.30000000000000004") != std::string::npos);
  CHECK(text.find("\"big\": 1e+300") != std::string::npos);
  CHECK(text.find("\"seconds\": 3.75,") != std::string::npos);
  CHECK(text.find("NaN") == std::string::npos);
  CHECK(text.find("nan") == std::string::npos);
  CHECK(text.find("inf") == std::string::npos);
  const json::object o = json::parse(text).as_object();

  CHECK(o.at("study").as_string() == "dp_test");
  CHECK(o.at("plugin").as_string() == "double_pendulum");
  CHECK(o.at("threads").to_number<int>() == 4);
  CHECK(o.at("seconds").to_number<double>() == 3.75);
  CHECK(o.at("settings").at("speeds").at("step").to_number<double>() == 0.4);
  CHECK(o.at("settings").at("weird").is_null());

  const auto& timings = o.at("timings").as_array();
  REQUIRE(timings.size() == 4);
  CHECK(timings[0].at("method").as_string() == "first_order");
  CHECK(timings[0].at("seconds").to_number<double>() == 0.5);
  CHECK(timings[2].at("method").as_string() == "monte_carlo");
  CHECK(timings[2].at("seconds").to_number<double>() == 2.0);
  CHECK(timings[2].at("evaluations").to_number<long>() == 3000L * 303);
  CHECK(timings[3].at("seconds").is_null());

  const auto& ratios = o.at("ratios").as_object();
  CHECK(ratios.at("monte_carlo/first_order").to_number<double>() == 4.0);
  CHECK(ratios.at("analytic/first_order").to_number<double>() == 2.5);
  CHECK(ratios.at("setup/first_order").is_null());
  CHECK(!ratios.contains("first_order/first_order"));
  const auto& paper = o.at("paper_ratio").as_object();
  CHECK(paper.at("monte_carlo/first_order").to_number<double>() == 997.0);
  CHECK(paper.at("first_order_seconds").to_number<double>() == 3.297);
  CHECK(paper.at("monte_carlo_seconds").to_number<double>() == 3286.0);
  CHECK(paper.at("table").as_string() == "Table 1");

  CHECK(o.at("cases").as_array() == json::array{"tight", "medium \"5%\"", "loose, 10%"});
  CHECK(o.at("methods").as_array() == json::array{"first_order", "analytic", "monte_carlo"});
  CHECK(o.at("modes").as_array() == json::array{1, 2});

  // Summary: max std over usable rows and where it occurs, checked against the rows directly.
  const auto& summary = o.at("summary").as_array();
  CHECK(summary.size() == 3 * 3 * 2);
  bool saw_null = false;
  for (const auto& e : summary) {
    const std::string c(e.at("case").as_string()), m(e.at("method").as_string());
    const int mode = e.at("mode").to_number<int>();
    double best = std::nan(""), at = std::nan("");
    for (const auto& row : r.rows)
      if (row.case_name == c && row.method == m && row.mode == mode &&
          (row.status == Status::ok || row.status == Status::partial ||
           row.status == Status::near_bifurcation || row.status == Status::overdamped) &&
          std::isfinite(row.std) && !(row.std <= best))
        best = row.std, at = row.speed;
    if (std::isnan(best)) {
      CHECK(e.at("max_std").is_null());
      CHECK(e.at("speed_at_max_std").is_null());
      CHECK(e.at("mean_std").is_null());
      saw_null = true;
    } else {
      // Boost.JSON 1.81 parses doubles only to within an ulp or so (the text is exact, see below).
      CHECK(e.at("max_std").to_number<double>() == Approx(best).epsilon(1e-15).margin(0));
      CHECK(e.at("speed_at_max_std").to_number<double>() == Approx(at).epsilon(1e-15).margin(0));
    }
  }
  CHECK(saw_null);  // loose/analytic/mode 2 failed everywhere
}

TEST_CASE("report: paper ratio only when the study gives the paper's timings", "[report]") {
  TempDir dir;
  StudyResult r = synthetic({"first_order", "monte_carlo"});
  r.paper.reset();  // whatever the plugin: the figures come from the study now
  write_report(r, dir.path, {.plots = false});
  CHECK(!json::parse(slurp(dir.path / "dp_test.json")).as_object().contains("paper_ratio"));
  std::ostringstream none;
  print_summary(r, none);
  CHECK(none.str().find("ratio: wall time over first_order's, over the whole study\n") !=
        std::string::npos);
  CHECK(none.str().find("paper") == std::string::npos);
  r.plugin = "something_else";
  r.paper = PaperTiming{"Table 4", 2.188, 2525.0, 1154.0};
  write_report(r, dir.path, {.plots = false});
  auto o = json::parse(slurp(dir.path / "dp_test.json")).as_object();
  CHECK(o.at("paper_ratio").at("monte_carlo/first_order").to_number<double>() == 1154.0);
  CHECK(o.at("paper_ratio").at("table").as_string() == "Table 4");
  CHECK(listing(dir.path).size() == 3);
  std::ostringstream table;
  print_summary(r, table);
  CHECK(table.str().find("; the paper's Table 4: monte_carlo 1154 times first_order (2.188 s vs "
                         "2525 s, CPU time per example)\n") != std::string::npos);
  // One timing table, its ratio said in one line.
  const std::string text = table.str();
  CHECK(text.find("\ntiming\n") != std::string::npos);
  CHECK(text.find("timing", text.find("\ntiming\n") + 8) == std::string::npos);
}

TEST_CASE("report: PNG plots are written and nothing else remains", "[report]") {
  TempDir dir;
  const StudyResult r = synthetic();
  auto files = write_report(r, dir.path);
  const std::set<std::string> expected = {"dp_test.csv",
                                          "dp_test_nominal.csv",
                                          "dp_test.json",
                                          "dp_test_equilibrium.png",
                                          "dp_test_frequencies.png",
                                          "dp_test_campbell.png",
                                          "dp_test_mean.png",
                                          "dp_test_std_mode1_analytic.png",
                                          "dp_test_std_mode1_monte_carlo.png",
                                          "dp_test_std_mode2_analytic.png",
                                          "dp_test_std_mode2_monte_carlo.png",
                                          "dp_test_damping.png"};
  CHECK(names_of(files) == expected);
  CHECK(listing(dir.path) == expected);
  for (const auto& f : files) {
    CHECK(f.parent_path() == dir.path);
    if (f.extension() != ".png") continue;
    const std::string png = slurp(f);
    CHECK(png.size() > 1000);
    CHECK(png.substr(0, 8) == std::string("\x89PNG\r\n\x1a\n", 8));
  }
}

TEST_CASE("report: first order alone gives one std plot per mode; no damping means no damping plot",
          "[report]") {
  TempDir dir;
  StudyResult r = synthetic({"first_order"});
  for (auto& n : r.nominal) n.damping_ratios = {0.0, 0.0};
  for (auto& row : r.rows) row.damping_ratio = 0.0;
  auto files = write_report(r, dir.path / "nested" / "out");  // created as needed
  CHECK(names_of(files) == std::set<std::string>{"dp_test.csv", "dp_test_nominal.csv",
                                                 "dp_test.json", "dp_test_equilibrium.png",
                                                 "dp_test_frequencies.png", "dp_test_campbell.png",
                                                 "dp_test_mean.png", "dp_test_std_mode1.png",
                                                 "dp_test_std_mode2.png"});
  CHECK(listing(dir.path / "nested" / "out") == names_of(files));
}

TEST_CASE("report: an empty result still gives the CSVs and JSON but no plots", "[report]") {
  TempDir dir;
  StudyResult r;
  r.study = "empty";
  auto files = write_report(r, dir.path, {.gnuplot = "/nonexistent/gnuplot"});
  CHECK(names_of(files) == std::set<std::string>{"empty.csv", "empty_nominal.csv", "empty.json"});
  CHECK(slurp(dir.path / "empty_nominal.csv") == "speed,status,stable\n");
  auto o = json::parse(slurp(dir.path / "empty.json")).as_object();
  CHECK(o.at("ratios").as_object().empty());
  CHECK(o.at("summary").as_array().empty());
}

TEST_CASE("report: failures throw and leave nothing partial behind", "[report]") {
  TempDir dir;
  const StudyResult r = synthetic();

  SECTION("directory under a regular file") {
    const fs::path file = dir.path / "plain";
    std::ofstream(file) << "x";
    try {
      write_report(r, file / "out");
      FAIL("no exception");
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()).find((file / "out").string()) != std::string::npos);
    }
    CHECK(listing(dir.path) == std::set<std::string>{"plain"});
  }

  const std::set<std::string> results{"dp_test.csv", "dp_test_nominal.csv", "dp_test.json"};
  SECTION("gnuplot missing: the results are written first and stay") {
    try {
      write_report(r, dir.path, {.gnuplot = "spinvar-no-such-gnuplot"});
      FAIL("no exception");
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()).find("gnuplot") != std::string::npos);
    }
    CHECK(listing(dir.path) == results);
  }

  SECTION("gnuplot fails: new results, the older run's plots removed, a warning") {
    StudyResult old = synthetic();
    old.study = "dp_test";
    write_report(old, dir.path);
    REQUIRE(listing(dir.path).size() > results.size());
    StudyResult changed = r;
    changed.rows[0].mean = 12345.0;
    std::vector<std::string> warnings;
    const auto files =
        write_report(changed, dir.path, {.gnuplot = "false", .plot_warnings = &warnings});
    REQUIRE(warnings.size() == 1);
    CHECK_THAT(warnings[0], Catch::Contains("gnuplot"));
    CHECK(names_of(files) == results);
    CHECK(listing(dir.path) == results);
    CHECK(slurp(dir.path / "dp_test.csv").find("12345") != std::string::npos);
  }

  SECTION("gnuplot succeeds but writes no PNG") {
    CHECK_THROWS_WITH(write_report(r, dir.path, {.gnuplot = "true"}),
                      Catch::Contains("gnuplot") && Catch::Contains("did not write"));
    CHECK(listing(dir.path) == results);
  }

  SECTION("an output name taken by a directory") {
    fs::create_directory(dir.path / "dp_test.json");
    CHECK_THROWS_WITH(write_report(r, dir.path, {.plots = false}), Catch::Contains("dp_test.json"));
    CHECK(listing(dir.path) == std::set<std::string>{"dp_test.json"});
    CHECK(fs::is_empty(dir.path / "dp_test.json"));
  }

  SECTION("a study name that is not a file name") {
    StudyResult bad = r;
    bad.study = "../escape";
    CHECK_THROWS_AS(write_report(bad, dir.path), std::runtime_error);
    CHECK(listing(dir.path).empty());
  }
}

TEST_CASE("report: write_file_atomically replaces the file whole", "[report]") {
  TempDir dir;
  const fs::path p = dir.path / "a.txt";
  write_file_atomically(p, "first");
  CHECK(slurp(p) == "first");
  write_file_atomically(p, std::string(100000, 'z'));
  CHECK(slurp(p) == std::string(100000, 'z'));
  CHECK(listing(dir.path) == std::set<std::string>{"a.txt"});
  // Readable by others as a plain open() would make it (under the usual umask).
  CHECK((fs::status(p).permissions() & fs::perms::owner_read) != fs::perms::none);

  const fs::path missing = dir.path / "no" / "b.txt";
  CHECK_THROWS_WITH(write_file_atomically(missing, "x"), Catch::Contains(missing.string()));
  CHECK(listing(dir.path) == std::set<std::string>{"a.txt"});
}

TEST_CASE("report: summary table lists every case method and mode and the timing ratios",
          "[report]") {
  const StudyResult r = synthetic();
  std::ostringstream os;
  print_summary(r, os);
  const std::string s = os.str();
  INFO(s);
  for (const auto& c : r.cases) CHECK(s.find(c) != std::string::npos);
  CHECK(s.find("monte_carlo") != std::string::npos);
  CHECK(s.find("ratio: wall time over first_order's") != std::string::npos);
  CHECK(s.find("monte_carlo 997 times first_order (3.297 s vs 3286 s") != std::string::npos);
  // The timing line for Monte Carlo: 2.0 s, 4x first order.
  std::istringstream lines(s);
  bool found = false;
  for (std::string line; std::getline(lines, line);)
    if (line.rfind("monte_carlo ", 0) == 0 && line.size() > 2 &&
        line.compare(line.size() - 2, 2, " 4") == 0 && line.find(" 2 ") != std::string::npos)
      found = true;
  CHECK(found);
}
