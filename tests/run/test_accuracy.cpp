// The accuracy study: its reference quadrature against independent integrals of closed forms
// (smooth, and across the double pendulum's bifurcation, where the frequency has a square-root
// kink), the study file's validation, and the whole study through the spinvar program.
#include <sys/wait.h>

#include <boost/json.hpp>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <numbers>
#include <sstream>
#include <utility>

#include "plugins/double_pendulum/closed_form.hpp"
#include "spinvar/common/errors.hpp"
#include "spinvar/report/accuracy_report.hpp"
#include "spinvar/run/accuracy_run.hpp"
#include "spinvar/study/accuracy_study.hpp"
#include "support/scratch.hpp"
#include "support/support.hpp"

using namespace spinvar;
using namespace spinvar::test;
namespace fs = std::filesystem;
namespace json = boost::json;

namespace {

// Mean and std of g(xi), xi standard normal, by the trapezoid rule on +-9 with n intervals
// (independent of the code under test; its error with a square-root kink is about n^-1.5).
template <class G>
std::pair<double, double> normal_moments(G g, int n) {
  double s0 = 0, s1 = 0, s2 = 0;
  for (int i = 0; i <= n; ++i) {
    const double x = -9.0 + 18.0 * i / n;
    const double w = (i == 0 || i == n ? 0.5 : 1.0) * std::exp(-0.5 * x * x);
    const double f = g(x);
    s0 += w, s1 += w * f, s2 += w * f * f;
  }
  const double m = s1 / s0;
  return {m, std::sqrt(s2 / s0 - m * m)};
}

ToleranceCase one_normal(std::size_t parameter, double half_width) {
  ToleranceCase c;
  c.name = "c";
  c.tolerances = {{parameter, half_width, Distribution::normal}};
  return c;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

json::object small_study() {
  return json::parse(R"({
    "study": "dp_acc", "kind": "accuracy", "plugin": "double_pendulum",
    "case": {"name": "T3", "tolerances": {"L1": {"relative": 0.03}, "L2": {"relative": 0.03}}},
    "points": [1.0, {"speed": 2.6, "label": "near the critical speed"}],
    "modes": [1],
    "methods": [{"monte_carlo": {"samples": [100, 400], "seed": 3}},
                {"collocation": {"level": [1, 2, 3]}}, "first_order"],
    "reference": {"tolerance": 1e-6}
  })")
      .as_object();
}

const ParametersOf kPendulum = [](const std::string&) { return pendulum_model().parameters(); };

}  // namespace

TEST_CASE("accuracy reference on the slider equals the closed form's moments", "[accuracy]") {
  const Model& model = slider_model();
  const std::vector<double> p = model.parameters().nominal();  // m 2, k 800, c 10, r0 0.3
  const double speed = 5.0;
  const ToleranceCase c = one_normal(1, 240.0);  // k, sigma 80 N/m
  const std::vector<int> modes = {0};
  const auto refs = accuracy_reference(model, p, c, speed, modes, ReferenceOptions{});
  REQUIRE(refs.size() == 1);
  const auto [mean, std] = normal_moments(
      [&](double x) { return slider_lambda(2.0, 800.0 + 80.0 * x, 10.0, speed).imag(); }, 20000);
  INFO(refs[0].how);
  CHECK(refs[0].status == Status::ok);
  CHECK(refs[0].converged);
  CHECK(std::abs(refs[0].mean - mean) < 1e-9 * mean);
  CHECK(std::abs(refs[0].std - std) < 1e-8 * std);
  // The estimate bounds the actual error (with the trapezoid's own error allowed for).
  CHECK(std::abs(refs[0].std - std) <= refs[0].std_error + 1e-10 * std);
  CHECK(refs[0].std_error < 1e-5 * std);
  CHECK(refs[0].how.find("adaptive Gauss-Kronrod") != std::string::npos);
}

TEST_CASE("accuracy reference and runs of the natural frequency and the damping ratio",
          "[accuracy]") {
  const Model& model = slider_model();
  const std::vector<double> p = model.parameters().nominal();  // m 2, k 800, c 10, r0 0.3
  const double speed = 5.0, m = 2.0, c = 10.0;
  const ToleranceCase tc = one_normal(1, 240.0);  // k, sigma 80 N/m
  // The closed forms of the collar's mode: K = k - m w^2, w_n = sqrt(K/m), zeta = c/(2 sqrt(K m)).
  const auto natural = [&](double k) { return std::sqrt((k - m * speed * speed) / m); };
  const auto zeta = [&](double k) { return c / (2 * std::sqrt((k - m * speed * speed) * m)); };
  const std::vector<int> modes = {0};
  const std::vector<Quantity> qs = {Quantity::natural_frequency, Quantity::damping_ratio};
  const auto refs = accuracy_reference(model, p, tc, speed, modes, ReferenceOptions{}, {}, qs);
  REQUIRE(refs.size() == 2);
  const std::function<double(double)> g[2] = {natural, zeta};
  for (std::size_t q = 0; q < 2; ++q) {
    INFO(to_string(qs[q]));
    CHECK(refs[q].quantity == qs[q]);
    const auto [mean, std] =
        normal_moments([&](double x) { return g[q](800.0 + 80.0 * x); }, 20000);
    CHECK(std::abs(refs[q].mean - mean) < 1e-9 * mean);
    CHECK(std::abs(refs[q].std - std) < 1e-8 * std);
  }
  // The whole study: a row per setting and quantity; first order's std error against the
  // closed form's derivative (a central difference) and the reference.
  AccuracyStudy st;
  st.name = "slider_q";
  st.plugin = "slider";
  st.parameters = p;
  st.tolerances = tc;
  st.points = {{speed, ""}};
  st.modes = modes;
  st.quantities = qs;
  st.settings = {{method_spec_from_json("first_order", {}), "-"},
                 {method_spec_from_json("monte_carlo", {{"samples", 4000}, {"seed", 2}}),
                  "samples=4000 seed=2"}};
  AccuracyRunOptions ro;
  ro.threads = 2;
  const AccuracyResult r = run_accuracy_study(model, st, ro);
  REQUIRE(r.rows.size() == 4);
  for (const AccuracyRow& row : r.rows) {
    const std::size_t q = row.quantity == Quantity::natural_frequency ? 0 : 1;
    INFO(row.method << " " << to_string(row.quantity));
    CHECK(row.quantity == qs[q]);
    if (row.method == "first_order") {
      const double d = (g[q](800.0 + 1e-3) - g[q](800.0 - 1e-3)) / 2e-3;
      CHECK(std::abs(row.mean - g[q](800.0)) < 1e-10 * g[q](800.0));
      CHECK(std::abs(row.std - 80.0 * std::abs(d)) < 1e-6 * row.std);
      CHECK(std::abs(row.std_error - std::abs(row.std - refs[q].std)) < 1e-12 * row.std);
    } else {
      // Monte Carlo within 4 of its standard errors (sd / sqrt(2 n) for the std).
      CHECK(row.std_error < 4 * refs[q].std / std::sqrt(2 * 4000.0));
      CHECK(row.mean_error < 4 * refs[q].std / std::sqrt(4000.0));
    }
  }
}

TEST_CASE("accuracy: a quantity the variables do not move is measured against 1e-9 of its mean",
          "[accuracy]") {
  // The collar's natural frequency sqrt((k - m w^2) / m) has no c in it: with c alone
  // toleranced its std is rounding noise, and no method's noise may count as an error of 100 %.
  const Model& model = slider_model();
  AccuracyStudy st;
  st.name = "slider_c";
  st.plugin = "slider";
  st.parameters = model.parameters().nominal();
  st.tolerances = one_normal(2, 3.0);  // c, sigma 1 N s/m
  st.points = {{5.0, ""}};
  st.modes = {0};
  st.quantities = {Quantity::natural_frequency};
  st.settings = {{method_spec_from_json("first_order", {}), "-"},
                 {method_spec_from_json("collocation", {{"level", 3}}), "level=3"}};
  AccuracyRunOptions ro;
  ro.threads = 1;
  const AccuracyResult r = run_accuracy_study(model, st, ro);
  REQUIRE(r.references.size() == 1);
  const double wn = std::sqrt((800.0 - 2.0 * 25.0) / 2.0);
  CHECK(std::abs(r.references[0].mean - wn) < 1e-12 * wn);
  CHECK(r.references[0].std < 1e-12 * wn);
  std::ostringstream os;
  print_accuracy_summary(r, os);
  INFO(os.str());
  CHECK_THAT(os.str(), Catch::Contains("its std is rounding noise (below 1e-9 of the mean)"));
  CHECK_THAT(os.str(), Catch::Contains("  use "));
  CHECK_THAT(os.str(), Catch::Contains(" of 1e-9 of the mean (target 1 %)"));
}

TEST_CASE("accuracy reference across the double pendulum's bifurcation (a square-root kink)",
          "[accuracy]") {
  const Model& model = pendulum_model();
  const std::vector<double> p = model.parameters().nominal();
  // At 2.65 rad/s, L1 with 6 % (2 sigma = 4 %): the critical speed 2.679 rad/s of the nominal
  // moves by about 2 % per sigma, so the bifurcation lies inside the distribution.
  const double speed = 2.65, sigma = 0.02;
  const ToleranceCase c = one_normal(2, 3 * sigma);
  const std::vector<int> modes = {0, 1};
  const auto refs = accuracy_reference(model, p, c, speed, modes, ReferenceOptions{1e-8});
  REQUIRE(refs.size() == 2);
  for (int m = 0; m < 2; ++m) {
    const auto [mean, std] = normal_moments(
        [&](double x) {
          double_pendulum::Params q = dp_params(p);
          q.L1 += sigma * x;
          return double_pendulum::solve(q, speed).omega(m);
        },
        400000);
    INFO("mode " << m + 1 << ": reference " << refs[m].mean << " +- " << refs[m].mean_error
                 << ", std " << refs[m].std << " +- " << refs[m].std_error << "; closed form "
                 << mean << ", " << std << "; " << refs[m].how);
    CHECK(refs[m].valid_fraction > 0.999);
    CHECK(std::abs(refs[m].mean - mean) < 2e-5 * mean);
    CHECK(std::abs(refs[m].std - std) < 1e-4 * std);
  }
  // The first mode's spread is wide there: the kink matters.
  CHECK(refs[0].std > 0.1 * refs[0].mean);
}

TEST_CASE("accuracy study files: read in full, bad ones refused naming file and field",
          "[accuracy]") {
  Scratch s;
  {
    const fs::path f = s.write_json("ok.json", small_study());
    const AccuracyStudy a = load_accuracy_study(f, kPendulum);
    CHECK(a.name == "dp_acc");
    REQUIRE(a.points.size() == 2);
    CHECK(a.points[1].label == "near the critical speed");
    REQUIRE(a.settings.size() == 6);
    CHECK(a.settings[0].setting == "samples=100 seed=3");
    CHECK(a.settings[4].setting == "level=3");
    CHECK(a.settings[5].setting == "-");
    CHECK(a.settings[5].spec.name() == "first_order");
    json::object d = small_study();
    d.erase("methods");
    const AccuracyStudy b = load_accuracy_study(s.write_json("d.json", d), kPendulum);
    CHECK(b.settings.size() >= 15);  // the default sweep of settings
    CHECK(b.target_error == 0.01);   // 1 % when the study does not say
    d["target_error"] = 0.05;
    CHECK(load_accuracy_study(s.write_json("t.json", d), kPendulum).target_error == 0.05);
  }
  struct Bad {
    const char* key;
    const char* value;  // JSON; "" removes the key
    const char* path;
    const char* word;
  };
  const Bad bad[] = {
      {"points", "", "", "missing field 'points'"},
      {"points", "[]", "points", "non-empty"},
      {"points", "[1.0, -2]", "points[1]", "non-negative"},
      {"points", "[1.0, 1.0]", "points[1]", "listed twice"},
      {"points", R"([{"speed": 1, "lable": "x"}])", "points[0].lable", "unknown key"},
      {"methods", R"([{"monte_carlo": {"samples": [100, 1]}}])",
       "methods[0].monte_carlo.samples[1]", "expected an integer from 2"},
      {"methods", R"([{"monte_carlo": {"samples": [100], "seed": [1, 2]}}])",
       "methods[0].monte_carlo.seed", "only one option"},
      {"methods", R"([{"collocation": {"level": 0}}])", "methods[0].collocation.level",
       "expected an integer from 1 to 20"},
      {"methods", R"([{"collocation": {"grid": "sparse"}}])", "methods[0].collocation.grid",
       "expected 'tensor' or 'smolyak'"},
      {"methods", R"(["colocation"])", "methods[0]", "did you mean 'collocation'"},
      {"methods", R"([{"first_order": {"level": 2}}])", "methods[0].first_order.level",
       "takes no options"},
      {"reference", R"({"tol": 1e-6})", "reference.tol", "unknown key"},
      {"reference", R"({"tolerance": 0.5})", "reference.tolerance", "from 1e-13 to 0.01"},
      {"target_error", "0", "target_error", "above 0 and below 1 (0.01: 1 %), got 0"},
      {"target_error", "1", "target_error", "above 0 and below 1"},
      {"target_error", "-0.01", "target_error", "above 0 and below 1"},
      {"target_error", R"("1 %")", "target_error", "expected a number"},
      {"target_eror", "0.01", "target_eror", "did you mean 'target_error'"},
      {"modes", "[0]", "modes[0]", "positive integer"},
      {"quantities", R"(["natural_frequncy"])", "quantities[0]",
       "did you mean 'natural_frequency'"},
      {"quantities", "[]", "quantities", "non-empty"},
      {"speeds", "[1]", "speeds", "unknown key"},
      {"case", R"({"name": "x", "tolerances": {"L3": {"relative": 0.1}}})", "case.tolerances.L3",
       "unknown"},
  };
  for (const Bad& b : bad) {
    json::object d = small_study();
    if (*b.value)
      d[b.key] = json::parse(b.value);
    else
      d.erase(b.key);
    const fs::path f = s.write_json("bad.json", d);
    INFO("key " << b.key << " = " << b.value);
    try {
      load_accuracy_study(f, kPendulum);
      FAIL("accepted");
    } catch (const InputError& e) {
      INFO(e.what());
      CHECK(e.file() == f.string());
      CHECK(e.json_path() == b.path);
      CHECK(std::string(e.what()).find(b.word) != std::string::npos);
    }
  }
  // The closed form has only the damped frequency: asked for without it, it is refused.
  {
    json::object d = small_study();
    d["quantities"] = json::parse(R"(["damping_ratio"])");
    d["methods"] = json::parse(R"(["first_order", "analytic"])");
    CHECK_THROWS_WITH(
        load_accuracy_study(s.write_json("q.json", d), kPendulum),
        Catch::Contains("methods: method 'analytic' gives only the damped frequency"));
    d["quantities"] = json::parse(R"(["damping_ratio", "frequency"])");
    CHECK(load_accuracy_study(s.write_json("q.json", d), kPendulum).quantities.size() == 2);
  }
  // What needs the model: a mode it does not have.
  json::object d = small_study();
  d["modes"] = json::parse("[3]");
  const AccuracyStudy a = load_accuracy_study(s.write_json("m.json", d), kPendulum);
  CHECK_THROWS_WITH(check_accuracy_study(a, pendulum_model()),
                    Catch::Contains("m.json: modes[0]: mode 3 does not exist"));
}

TEST_CASE("accuracy study through the spinvar program: CSV columns, JSON, plots", "[accuracy]") {
  Scratch s;
  const fs::path study = s.write_json("dp_acc.json", small_study());
  const fs::path out = s.dir() / "out";
  const std::string cmd = "SPINVAR_PLUGIN_PATH= '" +
                          (fs::path(SPINVAR_BINARY_DIR) / "spinvar").string() + "' run '" +
                          study.string() + "' --out '" + out.string() + "' --threads 2 -q > '" +
                          (s.dir() / "stdout").string() + "' 2>&1";
  const int raw = std::system(cmd.c_str());
  INFO(read_text(s.dir() / "stdout"));
  REQUIRE(WIFEXITED(raw));
  REQUIRE(WEXITSTATUS(raw) == 0);
  const std::string csv = read_text(out / "dp_acc.csv");
  std::istringstream lines(csv);
  std::string line;
  std::getline(lines, line);
  CHECK(line ==
        "point,speed,mode,quantity,method,setting,mean_error,std_error,seconds,evaluations");
  int rows = 0;
  double col3 = -1, mc100 = -1;
  while (std::getline(lines, line)) {
    ++rows;
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) f.push_back(cell);
    REQUIRE(f.size() == 10);
    CHECK(f[3] == "frequency");  // the damped frequency when the study does not say
    CHECK(std::stod(f[8]) > 0);  // seconds
    CHECK(std::stol(f[9]) > 0);  // evaluations
    if (f[0] == "1" && f[4] == "collocation" && f[5] == "level=3") col3 = std::stod(f[7]);
    if (f[0] == "1" && f[4] == "monte_carlo" && f[5] == "samples=100 seed=3") {
      mc100 = std::stod(f[7]);
      CHECK(std::stol(f[9]) == 100);
    }
  }
  CHECK(rows == 2 * 6);
  // At the smooth point three Gauss points per variable beat 100 random samples by far.
  CHECK(col3 >= 0);
  CHECK(col3 < 1e-3 * mc100);
  // The smooth point (1 rad/s) on the closed form: the reference's moments by a 40 x 40
  // Gauss-Hermite product rule in L1, L2 (sigma = 1 % each), and first order's errors from the
  // closed form's frequency and derivatives.
  const double_pendulum::Params cp{3.0, 3.0, 1.0, 1.0, 9.80665};
  const auto [x, wt] = gauss_hermite(40);
  double m1 = 0, m2 = 0;
  for (int a = 0; a < 40; ++a)
    for (int b = 0; b < 40; ++b) {
      double_pendulum::Params q = cp;
      q.L1 *= 1.0 + 0.01 * x(a);
      q.L2 *= 1.0 + 0.01 * x(b);
      const double f = double_pendulum::solve(q, 1.0).omega(0);
      m1 += wt(a) * wt(b) * f;
      m2 += wt(a) * wt(b) * f * f;
    }
  const double gh_std = std::sqrt(m2 - m1 * m1);
  const double_pendulum::Point nominal = double_pendulum::solve(cp, 1.0);
  const double fo_std = 0.01 * std::hypot(nominal.domega(0, double_pendulum::kL1),
                                          nominal.domega(0, double_pendulum::kL2));
  const json::value j = json::parse(read_text(out / "dp_acc.json"));
  {
    const json::object& r1 =
        j.at("points").as_array()[0].at("modes").as_array()[0].at("reference").as_object();
    CHECK(std::abs(r1.at("mean").to_number<double>() - m1) <= 1e-9 * m1);
    CHECK(std::abs(r1.at("std").to_number<double>() - gh_std) <= 1e-6 * gh_std);
    std::istringstream again(csv);
    std::getline(again, line);
    int found = 0;
    while (std::getline(again, line)) {
      if (line.rfind("1,1,1,frequency,first_order,", 0) != 0) continue;
      std::vector<std::string> f;
      std::stringstream ss(line);
      for (std::string cell; std::getline(ss, cell, ',');) f.push_back(cell);
      ++found;
      CHECK(std::abs(std::stod(f[6]) - std::abs(nominal.omega(0) - m1)) <= 1e-6 * gh_std);
      CHECK(std::abs(std::stod(f[7]) - std::abs(fo_std - gh_std)) <= 1e-6 * gh_std);
    }
    CHECK(found == 1);
  }
  const json::array& pts = j.at("points").as_array();
  REQUIRE(pts.size() == 2);
  const json::object& ref = pts[1].at("modes").as_array()[0].at("reference").as_object();
  CHECK(ref.at("how").as_string().find("nested over 2 variables") != std::string::npos);
  CHECK(ref.at("std_error_estimate").to_number<double>() <
        1e-3 * ref.at("std").to_number<double>());
  CHECK(fs::exists(out / "dp_acc_point1_mode1.png"));
  CHECK(fs::exists(out / "dp_acc_point2_mode1.png"));

  // A bad file: exit status 2 (bad input), a message naming file and field, no output.
  json::object bad = small_study();
  bad["study"] = "bad_acc";
  bad["methods"] = json::parse(R"([{"collocation": {"grid": "sparse"}}])");
  const fs::path bf = s.write_json("bad_acc.json", bad);
  const std::string bcmd =
      "SPINVAR_PLUGIN_PATH= '" + (fs::path(SPINVAR_BINARY_DIR) / "spinvar").string() + "' run '" +
      bf.string() + "' --out '" + out.string() + "' -q > '" + (s.dir() / "bad").string() + "' 2>&1";
  const int braw = std::system(bcmd.c_str());
  REQUIRE(WIFEXITED(braw));
  CHECK(WEXITSTATUS(braw) == 2);
  const std::string msg = read_text(s.dir() / "bad");
  CHECK(msg.find(bf.string() + ": methods[0].collocation.grid: expected 'tensor' or 'smolyak'") !=
        std::string::npos);
  CHECK(!fs::exists(out / "bad_acc.csv"));
}

TEST_CASE("the shipped accuracy studies read and fit their models", "[accuracy]") {
  const PluginRegistry reg({std::string(SPINVAR_BINARY_DIR) + "/plugins"});
  for (const char* name : {"double_pendulum_accuracy", "governor_accuracy"}) {
    std::shared_ptr<const Model> model;
    const ParametersOf of = [&](const std::string& plugin, const OptionValues& options) {
      model = std::make_shared<const Model>(reg.load(plugin), options);
      return model->parameters();
    };
    const fs::path file = fs::path(SPINVAR_SOURCE_DIR) / "studies" / (std::string(name) + ".json");
    const AccuracyStudy s = load_accuracy_study(file, of);
    CHECK(s.name == name);
    CHECK(s.points.size() >= 2);
    CHECK(s.settings.size() >= 15);  // the default settings: 100 to 100000 samples, levels 1-6
    REQUIRE(model);
    CHECK_NOTHROW(check_accuracy_study(s, *model));
  }
}
