// The contributions' CSV and the stacked-share plot of a sweep on the double pendulum, against
// shares worked out here from the closed form's sensitivities: share_i = (g_i sigma_i)^2 / sum
// for independent tolerances (sigma = T / 3 normal, T / sqrt(3) uniform), and g_i (Cov g)_i /
// g^T Cov g with a correlation.
#include <catch2/catch.hpp>
#include <cmath>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "plugins/double_pendulum/closed_form.hpp"
#include "spinvar/report/report.hpp"
#include "spinvar/report/report_contributions.hpp"
#include "spinvar/run/sweep.hpp"
#include "spinvar/study/study.hpp"
#include "support/cli.hpp"
#include "support/support.hpp"

namespace {

using spinvar::test::pendulum_model;

// The study's two cases, as the hand computation below reads them: parameter index (closed-form
// order m1, m2, L1, L2), T as a fraction of the value or absolute, sigma = T / 3 or T / sqrt(3).
struct Var {
  const char* name;
  int index;
  double T;
  bool relative, uniform;
};
const std::vector<Var> kIndependent = {{"L1", dp::kL1, 0.06, true, false},
                                       {"L2", dp::kL2, 0.02, false, true},
                                       {"m2", dp::kM2, 0.05, true, false}};
const std::vector<Var> kCorrelated = {{"L1", dp::kL1, 0.04, true, false},
                                      {"m1", dp::kM1, 0.3, false, false}};
constexpr double kRho = -0.4;  // between L1 and m1 in the second case
const std::vector<double> kSpeeds = {0.5, 2.0, 4.0, 7.0};

json::object contributions_study() {
  return json::parse(R"({
    "study": "shares", "description": "contributions by hand",
    "plugin": "double_pendulum", "model": ")" +
                     kModelFile.string() + R"(",
    "speeds": {"values": [0.5, 2.0, 4.0, 7.0]}, "modes": [1, 2],
    "cases": [
      {"name": "independent", "tolerances": {"L1": {"relative": 0.06},
        "L2": {"absolute": 0.02, "distribution": "uniform"}, "m2": {"relative": 0.05}}},
      {"name": "correlated", "tolerances": {"L1": {"relative": 0.04}, "m1": {"absolute": 0.3}},
       "correlations": [["L1", "m1", -0.4]]}],
    "methods": ["first_order"]})")
      .as_object();
}

// Sensitivities, std parts and shares of one case at one speed and mode, by hand.
struct Hand {
  std::vector<double> g, part, share;
};
Hand by_hand(const dp::Params& p, const std::vector<Var>& vars, double rho, double speed,
             int mode) {
  const dp::Point cf = dp::solve(p, speed);
  REQUIRE(cf.stable);
  const double values[] = {p.m1, p.m2, p.L1, p.L2, p.g};
  Hand h;
  std::vector<double> sigma;
  for (const Var& v : vars) {
    const double T = v.relative ? v.T * std::fabs(values[v.index]) : v.T;
    sigma.push_back(T / (v.uniform ? std::sqrt(3.0) : 3.0));
    h.g.push_back(cf.domega(mode, v.index));
    h.part.push_back(std::fabs(h.g.back()) * sigma.back());
  }
  double var = 0;
  std::vector<double> cov_g(vars.size(), 0.0);
  for (std::size_t i = 0; i < vars.size(); ++i)
    for (std::size_t j = 0; j < vars.size(); ++j) {
      const double c = (i == j ? 1.0 : rho) * sigma[i] * sigma[j];
      cov_g[i] += c * h.g[j];
    }
  for (std::size_t i = 0; i < vars.size(); ++i) var += h.g[i] * cov_g[i];
  for (std::size_t i = 0; i < vars.size(); ++i) h.share.push_back(h.g[i] * cov_g[i] / var);
  if (rho == 0)  // the independent case in the form the brief states it
    for (std::size_t i = 0; i < vars.size(); ++i)
      CHECK(std::abs(h.share[i] - h.part[i] * h.part[i] / var) <= 1e-15);
  return h;
}

bool near(double a, double b, double rel) { return std::abs(a - b) <= rel * std::abs(b); }

}  // namespace

TEST_CASE("contributions: the CSV and the shares plot carry the shares worked out by hand",
          "[contributions]") {
  const Scratch s;
  const fs::path file = s.write("shares.json", json::serialize(contributions_study()));
  const spinvar::Study study =
      spinvar::load_study(file, [](const std::string&) { return pendulum_model().parameters(); });
  spinvar::RunOptions options;
  options.threads = 1;
  const spinvar::StudyResult r = spinvar::run_study(pendulum_model(), study, options);
  spinvar::ReportOptions ro;
  ro.plots = false;
  spinvar::write_report(r, s.dir() / "out", ro);
  const dp::Params p = spinvar::test::dp_params(study.parameters);
  REQUIRE(dp::critical_speed(p) > 2.0);  // 0.5 and 2 below it, 4 and 7 on the deflected branch
  REQUIRE(dp::critical_speed(p) < 4.0);

  // The CSV: one row per case, speed, mode and variable, in that order.
  const auto csv = read_csv(s.dir() / "out" / "shares_contributions.csv");
  REQUIRE(csv.size() == 1 + 4 * 2 * (3 + 2));
  CHECK(csv[0] == std::vector<std::string>{"case", "speed", "mode", "parameter", "sensitivity",
                                           "std_part", "share"});
  std::size_t line = 1;
  // Per case and mode, the cumulative shares by speed, for the plot below.
  std::map<std::pair<std::string, int>, std::vector<std::vector<double>>> stacked;
  for (const auto& [name, vars, rho] : {std::tuple{std::string("independent"), kIndependent, 0.0},
                                        std::tuple{std::string("correlated"), kCorrelated, kRho}})
    for (double w : kSpeeds)
      for (int mode : {0, 1}) {
        const Hand h = by_hand(p, vars, rho, w, mode);
        std::vector<double> acc{w};
        double sum = 0;
        for (std::size_t i = 0; i < vars.size(); ++i, ++line) {
          REQUIRE(line < csv.size());
          const auto& row = csv[line];
          INFO(name << " at " << w << " rad/s, mode " << mode + 1 << ", " << vars[i].name
                    << ": CSV line " << line);
          REQUIRE(row.size() == 7);
          CHECK(row[0] == name);
          CHECK(std::stod(row[1]) == w);
          CHECK(row[2] == std::to_string(mode + 1));
          CHECK(row[3] == vars[i].name);
          CHECK(near(std::stod(row[4]), h.g[i], 1e-7));
          CHECK(near(std::stod(row[5]), h.part[i], 1e-7));
          CHECK(std::abs(std::stod(row[6]) - h.share[i]) <= 1e-7);
          sum += std::stod(row[6]);
          acc.push_back(sum);
        }
        CHECK(std::abs(sum - 1.0) <= 1e-12);
        stacked[{name, mode + 1}].push_back(acc);
      }
  // The plot of each mode: one data block per case, a line per speed with the shares stacked
  // in the case's order, and one filled curve per variable between consecutive columns.
  for (int mode : {1, 2}) {
    INFO("mode " << mode);
    const std::string script =
        spinvar::shares_script(r.contributions, r.cases, mode, r.study, s.dir() / "p.png");
    std::istringstream in(script);
    std::string text;
    std::size_t block = 0;
    while (std::getline(in, text)) {
      if (text.find(" << EOD") == std::string::npos) continue;
      REQUIRE(block < r.cases.size());
      const std::string& name = r.cases[block];
      INFO("case " << name);
      CHECK(text == "$s" + std::to_string(block) + " << EOD");
      const auto& expect = stacked.at({name, mode});
      std::size_t k = 0;
      for (; std::getline(in, text) && text != "EOD"; ++k) {
        REQUIRE(k < expect.size());
        std::istringstream cells(text);
        std::vector<double> got;
        for (double x; cells >> x;) got.push_back(x);
        REQUIRE(got.size() == expect[k].size());
        CHECK(got[0] == expect[k][0]);
        for (std::size_t i = 1; i < got.size(); ++i) CHECK(std::abs(got[i] - expect[k][i]) <= 1e-7);
      }
      CHECK(k == kSpeeds.size());
      const std::vector<Var>& vars = block == 0 ? kIndependent : kCorrelated;
      REQUIRE(std::getline(in, text));  // the title, after the block
      CHECK_THAT(text, Catch::Contains(name) && Catch::Contains("mode " + std::to_string(mode)));
      while (std::getline(in, text) && text.rfind("plot ", 0) != 0) {
      }
      for (std::size_t i = 0; i < vars.size(); ++i) {
        const std::string lo = i == 0 ? "(0)" : "($" + std::to_string(i + 1) + ")";
        CHECK_THAT(text, Catch::Contains("$s" + std::to_string(block) + " using 1:" + lo + ":" +
                                         std::to_string(i + 2) + " with filledcurves") &&
                             Catch::Contains("title \"" + std::string(vars[i].name) + "\""));
      }
      ++block;
    }
    CHECK(block == 2);
  }
}
