// The quantity is the user's choice: a sweep propagates the natural frequency and the damping
// ratio as it does the damped frequency. Each method's rows against the governor's closed form
// (plugins/governor/closed_form.hpp): first order against its exact derivatives, Monte Carlo
// against an exact Gauss-Hermite quadrature over k and c, second order against the closed form's
// own quadratic model; the study field's validation, the CSV's quantity column, and the
// summary's line on overdamped samples read back against the CSV.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "spinvar/common/errors.hpp"
#include "spinvar/report/report.hpp"
#include "spinvar/run/sweep.hpp"
#include "spinvar/study/study.hpp"
#include "spinvar/uncertainty/collocation.hpp"
#include "support/governor_rule.hpp"
#include "support/scratch.hpp"
#include "support/support.hpp"

namespace spinvar::test {
namespace {

namespace gv = spinvar::governor;
namespace json = boost::json;

int cf_index(std::string_view name) {
  const auto it = std::find(gv::kParamNames.begin(), gv::kParamNames.end(), name);
  REQUIRE(it != gv::kParamNames.end());
  return static_cast<int>(it - gv::kParamNames.begin());
}

// The governor with k and c toleranced (normal, 3 sigma) at `speeds`, every quantity asked for.
Study governor_quantities(std::vector<double> speeds, std::vector<MethodSpec> methods,
                          double tk = 0.05, double tc = 0.05) {
  const Model& model = governor_model();
  Study s = inline_study("governor", model);
  s.speeds = std::move(speeds);
  s.modes = {0};
  s.quantities = {Quantity::frequency, Quantity::natural_frequency, Quantity::damping_ratio};
  ToleranceCase c;
  c.name = "kc";
  c.tolerances = {relative_tolerance(model, "k", tk), relative_tolerance(model, "c", tc)};
  s.cases = {c};
  s.methods = std::move(methods);
  return s;
}

const MomentRow& row_of(const StudyResult& r, std::string_view method, double speed, Quantity q) {
  for (const MomentRow& x : r.rows)
    if (x.method == method && x.speed == speed && x.quantity == q) return x;
  FAIL("no row " << method << " " << speed << " " << to_string(q));
  return r.rows.front();
}

// The closed form's natural frequency sqrt(K / M) and damping ratio, and their exact gradients
// over the parameters (d omega_n = omega_n (dK / K - dM / M) / 2).
struct ClosedQuantity {
  double value = 0;
  gv::ParamArray gradient{};
};

ClosedQuantity closed(const gv::Params& p, double speed, Quantity q) {
  const gv::Point pt = gv::solve(p, speed);
  REQUIRE(pt.stable);
  ClosedQuantity out;
  const double wn = std::sqrt(pt.K / pt.M);
  out.value = q == Quantity::natural_frequency ? wn : pt.damping_ratio;
  for (int b = 0; b < gv::kParams; ++b)
    out.gradient[b] = q == Quantity::natural_frequency
                          ? 0.5 * wn * (pt.dK[b] / pt.K - pt.dM[b] / pt.M)
                          : pt.ddamping[b];
  return out;
}

double relative_error(double got, double want) {
  return std::abs(got - want) / std::max(std::abs(want), 1e-300);
}

}  // namespace

TEST_CASE("quantities: first order's natural frequency and damping ratio are the closed form's",
          "[quantities]") {
  const Study s = governor_quantities({6.0, 10.0, 13.0, 16.0}, {method_spec("first_order")});
  const StudyResult r = run_study(governor_model(), s);
  REQUIRE(r.rows.size() == s.speeds.size() * 3);
  const gv::Params cp = gv::Params::nominal();
  std::vector<std::pair<int, double>> sigmas;
  for (const Tolerance& t : s.cases[0].tolerances)
    sigmas.push_back({cf_index(governor_model().parameters()[t.parameter].name), t.half_width / 3});
  for (const double w : s.speeds) {
    INFO("speed " << w);
    const GovernorSpread g = governor_spread(gv::solve(cp, w), sigmas);
    const MomentRow& n = row_of(r, "first_order", w, Quantity::natural_frequency);
    const MomentRow& z = row_of(r, "first_order", w, Quantity::damping_ratio);
    CHECK(relative_error(n.mean, g.natural) < 1e-8);
    CHECK(relative_error(n.std, g.natural_std) < 1e-8);
    CHECK(relative_error(z.mean, g.damping) < 1e-8);
    CHECK(relative_error(z.std, g.damping_std) < 1e-8);
    // Only zero natural frequency makes these rows doubtful (both are smooth through critical
    // damping): far from it here, so ok even where the damped frequency's row is not.
    CHECK(n.status == Status::ok);
    CHECK(z.status == Status::ok);
    CHECK(std::isnan(n.nonlinearity));
    CHECK(relative_error(n.bifurcation_margin, g.natural / g.natural_std) < 1e-8);
    CHECK(relative_error(z.damping_margin, (1 - g.damping) / g.damping_std) < 1e-6);
    // The damped frequency's row is as it is without the other quantities.
    const MomentRow& f = row_of(r, "first_order", w, Quantity::frequency);
    CHECK(relative_error(f.std, g.frequency_std) < 1e-8);
  }
}

TEST_CASE("quantities: Monte Carlo's natural frequency and damping ratio against exact quadrature",
          "[quantities][monte_carlo]") {
  // k and c normal: the closed form over a 24 x 24 Gauss-Hermite grid is exact to far below the
  // sampling error; the damping ratio reaches 1 in the tails at 13 rad/s (overdamped samples
  // count with their damping ratio, the natural frequency is smooth there).
  const std::vector<double> speeds{9.0, 13.0};
  const Study s =
      governor_quantities(speeds, {method_spec("monte_carlo", SamplingOptions{4000, 3}),
                                   method_spec("latin_hypercube", SamplingOptions{2000, 5})});
  const StudyResult r = run_study(governor_model(), s);
  const auto [x, w] = gauss_hermite(24);
  const gv::Params cp = gv::Params::nominal();
  const int ik = cf_index("k"), ic = cf_index("c");
  const double sk = s.cases[0].tolerances[0].half_width / 3,
               sc = s.cases[0].tolerances[1].half_width / 3;
  for (const double speed : speeds)
    for (const Quantity q : {Quantity::natural_frequency, Quantity::damping_ratio}) {
      INFO("speed " << speed << ", " << to_string(q));
      double m1 = 0, m2 = 0;
      for (Eigen::Index a = 0; a < x.size(); ++a)
        for (Eigen::Index b = 0; b < x.size(); ++b) {
          gv::Params p = cp;
          p[ik] += sk * x(a);
          p[ic] += sc * x(b);
          const double v = closed(p, speed, q).value;
          m1 += w(a) * w(b) * v;
          m2 += w(a) * w(b) * v * v;
        }
      const double mean = m1, sd = std::sqrt(m2 - m1 * m1);
      for (const char* method : {"monte_carlo", "latin_hypercube"}) {
        INFO(method);
        const MomentRow& mc = row_of(r, method, speed, q);
        REQUIRE(mc.status == Status::ok);
        CHECK(std::abs(mc.mean - mean) <= 4 * mc.mean_se);
        CHECK(std::abs(mc.std - sd) <= 4 * mc.std_se);
        // Every row of a sample's mode shares its overdamped share.
        CHECK(mc.overdamped_fraction ==
              row_of(r, method, speed, Quantity::frequency).overdamped_fraction);
      }
    }
}

TEST_CASE("quantities: second order is the closed form's quadratic model", "[quantities]") {
  // Gradient g from the closed form's exact derivatives, Hessian H by five-point differences of
  // them; for normal variables mean = f0 + tr(H S) / 2, variance = g^T S g + tr(H S H S) / 2.
  const std::vector<double> speeds{6.0, 10.0, 16.0};
  const Study s = governor_quantities(speeds, {method_spec("second_order")}, 0.06, 0.1);
  const StudyResult r = run_study(governor_model(), s);
  const gv::Params cp = gv::Params::nominal();
  const int vars[2] = {cf_index("k"), cf_index("c")};
  const double sigma[2] = {s.cases[0].tolerances[0].half_width / 3,
                           s.cases[0].tolerances[1].half_width / 3};
  for (const double speed : speeds)
    for (const Quantity q : {Quantity::natural_frequency, Quantity::damping_ratio}) {
      INFO("speed " << speed << ", " << to_string(q));
      const ClosedQuantity f0 = closed(cp, speed, q);
      Eigen::Vector2d g;
      Eigen::Matrix2d H;
      for (int a = 0; a < 2; ++a) {
        g(a) = f0.gradient[vars[a]];
        for (int b = 0; b < 2; ++b) {
          const double h = 1e-4 * std::abs(cp[vars[b]]);
          H(a, b) = five_point(
              [&](double v) {
                gv::Params p = cp;
                p[vars[b]] = v;
                return closed(p, speed, q).gradient[vars[a]];
              },
              cp[vars[b]], h);
        }
      }
      const Eigen::Matrix2d S =
          Eigen::Vector2d(sigma[0] * sigma[0], sigma[1] * sigma[1]).asDiagonal();
      const double mean = f0.value + 0.5 * (H * S).trace();
      const double var = g.dot(S * g) + 0.5 * (H * S * H * S).trace();
      const MomentRow& so = row_of(r, "second_order", speed, q);
      REQUIRE(so.status == Status::ok);
      CHECK(relative_error(so.mean, mean) < 1e-9);
      CHECK(relative_error(so.std, std::sqrt(var)) < 1e-6);
      // The second-order term is seen: the mean moved from the nominal value.
      CHECK(std::abs(so.mean - f0.value) > 1e-6 * std::abs(f0.value));
    }
}

TEST_CASE("quantities: the study field is validated", "[quantities][study]") {
  Scratch dir;
  const ParametersOf parameters_of = [](const std::string&, const OptionValues&) {
    return governor_model().parameters();
  };
  auto load = [&](const json::value& quantities, const char* method = "first_order") {
    json::object o = json::parse(R"({"study": "q", "plugin": "governor",
      "speeds": {"values": [10]}, "modes": [1],
      "cases": [{"name": "T", "tolerances": {"k": {"relative": 0.05}}}]})")
                         .as_object();
    o["methods"] = json::array{json::string(method)};
    if (!quantities.is_null()) o["quantities"] = quantities;
    return load_study(dir.write_json("q.json", o), parameters_of);
  };
  auto message = [&](const json::value& quantities, const char* method = "first_order") {
    try {
      load(quantities, method);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(load(nullptr).quantities == std::vector<Quantity>{Quantity::frequency});
  CHECK(load(json::array{"damping_ratio", "frequency"}).quantities ==
        std::vector<Quantity>{Quantity::damping_ratio, Quantity::frequency});
  const std::string misspelt = message(json::array{"frequency", "natural_frequncy"});
  CHECK_THAT(misspelt, Catch::Contains("q.json") && Catch::Contains("quantities[1]") &&
                           Catch::Contains("unknown quantity 'natural_frequncy'") &&
                           Catch::Contains("frequency, natural_frequency, damping_ratio") &&
                           Catch::Contains("did you mean 'natural_frequency'"));
  CHECK_THAT(message(json::array{"damping_ratio", "damping_ratio"}),
             Catch::Contains("quantities[1]") && Catch::Contains("listed twice") &&
                 Catch::Contains("quantities[0]"));
  CHECK_THAT(message(json::array{}), Catch::Contains("quantities"));
  CHECK_THAT(message("frequency"), Catch::Contains("quantities") && Catch::Contains("array"));
  CHECK_THAT(message(json::array{3}), Catch::Contains("quantities[0]"));
  // The closed form has the damped frequency alone.
  CHECK_THAT(message(json::array{"natural_frequency"}, "analytic"),
             Catch::Contains("methods[0]") && Catch::Contains("only the damped frequency"));
  CHECK(load(json::array{"natural_frequency", "frequency"}, "analytic").quantities.size() == 2);
}

TEST_CASE("quantities: the CSV's quantity column, and the damped frequency's rows unchanged",
          "[quantities][report]") {
  const std::vector<double> speeds{8.0, 12.0};
  const std::vector<MethodSpec> methods{method_spec("first_order"), method_spec("analytic"),
                                        method_spec("monte_carlo", SamplingOptions{300, 2}),
                                        method_spec("collocation", CollocationOptions{3})};
  Study s = governor_quantities(speeds, methods);
  s.quantities = {Quantity::damping_ratio, Quantity::frequency, Quantity::natural_frequency};
  const StudyResult all = run_study(governor_model(), s);
  s.quantities = {Quantity::frequency};
  const StudyResult alone = run_study(governor_model(), s);
  Scratch dir;
  write_report(all, dir.dir(), {.plots = false});
  std::ifstream in(dir.dir() / "inline.csv");
  std::string line;
  REQUIRE(std::getline(in, line));
  CHECK(line.rfind("case,speed,mode,quantity,method,mean,std,", 0) == 0);
  std::vector<std::vector<std::string>> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    rows.push_back(cells);
  }
  // Three quantities for each method but the closed form, which has the damped frequency alone;
  // the quantities in the study's order after each speed and mode.
  REQUIRE(rows.size() == speeds.size() * (3 * 3 + 1));
  REQUIRE(rows.size() == all.rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    INFO("row " << i);
    CHECK(rows[i][3] == to_string(all.rows[i].quantity));
    CHECK(rows[i][4] == all.rows[i].method);
    if (all.rows[i].method == "analytic") CHECK(rows[i][3] == "frequency");
  }
  CHECK(rows[0][3] == "damping_ratio");
  CHECK(rows[1][3] == "frequency");
  CHECK(rows[2][3] == "natural_frequency");
  // Asking for more quantities leaves every damped-frequency number as it was, bit for bit.
  std::vector<const MomentRow*> frequency_rows;
  for (const MomentRow& x : all.rows)
    if (x.quantity == Quantity::frequency) frequency_rows.push_back(&x);
  REQUIRE(frequency_rows.size() == alone.rows.size());
  for (std::size_t i = 0; i < alone.rows.size(); ++i) {
    const MomentRow& a = *frequency_rows[i];
    const MomentRow& b = alone.rows[i];
    INFO(b.method << " at " << b.speed);
    CHECK(a.method == b.method);
    CHECK(std::bit_cast<std::uint64_t>(a.mean) == std::bit_cast<std::uint64_t>(b.mean));
    CHECK(std::bit_cast<std::uint64_t>(a.std) == std::bit_cast<std::uint64_t>(b.std));
    CHECK(std::bit_cast<std::uint64_t>(a.std_se) == std::bit_cast<std::uint64_t>(b.std_se));
    CHECK(a.status == b.status);
  }
}

TEST_CASE("quantities: the summary names where samples were overdamped", "[quantities][report]") {
  // The governor's heavy damping (zeta up to 0.98 nominally) with k and c at 5 % and the arms at
  // 3 %: samples past critical damping around 12 rad/s, none at 8 rad/s.
  const Model& model = governor_model();
  Study s = governor_quantities(
      {8.0, 11.0, 12.0, 12.5, 13.0, 14.0},
      {method_spec("first_order"), method_spec("monte_carlo", SamplingOptions{600, 1})});
  s.cases[0].tolerances.push_back(relative_tolerance(model, "arm_length_1", 0.03));
  s.cases[0].tolerances.push_back(relative_tolerance(model, "arm_length_2", 0.03));
  const StudyResult r = run_study(model, s);
  Scratch dir;
  write_report(r, dir.dir(), {.plots = false});
  // From the CSV: the speeds with overdamped samples and the largest share.
  std::ifstream in(dir.dir() / "inline.csv");
  std::string line;
  REQUIRE(std::getline(in, line));
  std::vector<std::string> header;
  {
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) header.push_back(c);
  }
  const auto col = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  std::vector<double> speeds;
  double largest = 0, at = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    if (cells[col("method")] != "monte_carlo" || cells[col("quantity")] != "frequency") continue;
    const double f = std::stod(cells[col("overdamped_fraction")]),
                 w = std::stod(cells[col("speed")]);
    if (f > 0) speeds.push_back(w);
    if (f > largest) largest = f, at = w;
  }
  REQUIRE(speeds.size() >= 2);
  REQUIRE(speeds.front() > 8.0);  // none at 8 rad/s: the line's range is not every speed
  std::ostringstream os;
  print_summary(r, os);
  const std::string text = os.str();
  INFO(text);
  const std::regex re(
      R"(overdamped: case kc, mode 1: samples overdamped at speeds (\S+) to (\S+) rad/s \((\d+) speeds\), largest share (\S+) \(Monte Carlo at (\S+) rad/s)");
  std::smatch m;
  REQUIRE(std::regex_search(text, m, re));
  CHECK(std::stod(m[1]) == speeds.front());
  CHECK(std::stod(m[2]) == speeds.back());
  CHECK(std::stoul(m[3]) == speeds.size());
  CHECK(std::abs(std::stod(m[4]) - largest) <= 5e-4 * largest);  // to the digits printed
  CHECK(std::stod(m[5]) == at);
  // One line for the case and mode, and a table per quantity.
  CHECK(std::count(text.begin(), text.end(), '\n') > 0);
  CHECK(text.find("overdamped: case kc") == text.rfind("overdamped: case kc"));
  CHECK_THAT(text, Catch::Contains("standard deviation of the damped frequencies (rad/s;") &&
                       Catch::Contains("standard deviation of the natural frequencies (rad/s;") &&
                       Catch::Contains("standard deviation of the damping ratios (no unit;"));
}

}  // namespace spinvar::test
