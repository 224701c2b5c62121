// The one rule for trusting first order (moments.hpp), wherever a user reads it: the status
// column of a sweep names the cause the closed forms give (critical damping on the governor,
// the bifurcation on the double pendulum), the terminal's warning counts exactly the rows the
// column flags, the std plot draws the flagged stretch rather than leaving a gap, and the
// optimiser's flag names the same cause (test_optimise.cpp, test_peak_speed.cpp).
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "spinvar/report/report.hpp"
#include "spinvar/run/sweep.hpp"
#include "support/drawn_plots.hpp"
#include "support/governor_rule.hpp"
#include "support/scratch.hpp"
#include "support/support.hpp"

namespace spinvar::test {
namespace {

namespace gv = spinvar::governor;
namespace dp = spinvar::double_pendulum;

// The governor with k and c at 5 % and the arms at 3 % (3 sigma, normal) from 8 to 16 rad/s,
// where the damping ratio climbs to 0.98 and falls again.
Study governor_study() {
  const Model& model = governor_model();
  Study s = inline_study("governor", model);
  for (int i = 0; i <= 16; ++i) s.speeds.push_back(8.0 + 0.5 * i);
  s.modes = {0};
  ToleranceCase c;
  c.name = "T";
  c.tolerances = {relative_tolerance(model, "k", 0.05), relative_tolerance(model, "c", 0.05),
                  relative_tolerance(model, "arm_length_1", 0.03),
                  relative_tolerance(model, "arm_length_2", 0.03)};
  s.cases = {c};
  s.methods = {method_spec("first_order")};
  return s;
}

// What the rule says from independently derived margins and the row's nonlinearity; nothing
// where the closed form's excess is within 1e-6 of the limit (either side would be right).
std::optional<Status> expected(double excess, bool damping_nearer, double nonlinearity) {
  if (std::abs(excess - 1.0) < 1e-6 || std::abs(nonlinearity - 0.1) < 1e-6) return std::nullopt;
  if (excess > 1.0)
    return damping_nearer ? Status::near_critical_damping : Status::near_bifurcation;
  return nonlinearity > 0.1 ? Status::nonlinear : Status::ok;
}

}  // namespace

TEST_CASE("status rule: the governor near critical damping is near_critical_damping",
          "[status_rule]") {
  const Model& model = governor_model();
  const Study s = governor_study();
  const StudyResult r = run_study(model, s);
  std::vector<std::pair<int, double>> sigmas;
  const gv::Params cp = gv::Params::nominal();
  for (const Tolerance& t : s.cases[0].tolerances) {
    const int b = static_cast<int>(t.parameter);
    REQUIRE(gv::kParamNames[b] == model.parameters()[t.parameter].name);
    sigmas.push_back({b, t.half_width / 3.0});
  }
  std::map<Status, int> seen;
  for (const MomentRow& row : r.rows) {
    INFO("speed " << row.speed << ", status " << to_string(row.status));
    const gv::Point pt = gv::solve(cp, row.speed);
    REQUIRE(pt.stable);
    REQUIRE_FALSE(pt.overdamped);
    const GovernorSpread g = governor_spread(pt, sigmas);
    // The margin columns against the closed form.
    CHECK(std::abs(row.bifurcation_margin - g.frequency / g.frequency_std) <=
          1e-7 * row.bifurcation_margin);
    CHECK(std::abs(row.damping_margin - (1 - g.damping) / g.damping_std) <=
          1e-7 * row.damping_margin);
    const bool damping_nearer = g.damping_std / (1 - g.damping) > g.natural_std / g.natural;
    const auto want = expected(g.excess, damping_nearer, row.nonlinearity);
    if (!want) continue;
    CHECK(row.status == *want);
    ++seen[row.status];
  }
  // The band around the damping ratio's peak is flagged for critical damping, never for a
  // bifurcation (the natural frequency is far from zero); the ends of the range are trusted.
  CHECK(seen[Status::near_critical_damping] >= 3);
  CHECK(seen[Status::near_bifurcation] == 0);
  CHECK(seen[Status::ok] >= 2);

  // The terminal's warning counts the rows the status column flags, by cause.
  std::ostringstream os;
  print_summary(r, os);
  const std::string text = os.str();
  INFO(text);
  int flagged = 0;
  std::map<std::string, int> by_cause;
  for (const MomentRow& row : r.rows)
    if (doubtful(row.status)) ++flagged, ++by_cause[std::string(to_string(row.status))];
  REQUIRE(flagged > 0);
  std::smatch m;
  REQUIRE(
      std::regex_search(text, m, std::regex("doubtful at (\\d+) of (\\d+) points \\(([^;]*);")));
  CHECK(std::stoi(m[1]) == flagged);
  CHECK(std::stoul(m[2]) == r.rows.size());
  std::string causes;
  for (const auto& [cause, n] : by_cause)
    causes += (causes.empty() ? "" : ", ") + std::to_string(n) + " " + cause;
  // Causes in order of first appearance; with one or two causes, compare as sets.
  const std::string printed = m[3];
  for (const auto& [cause, n] : by_cause)
    CHECK(printed.find(std::to_string(n) + " " + cause) != std::string::npos);
  CHECK(printed.size() == causes.size());
  // The table's largest std is at a flagged point, and its legend says so.
  CHECK(text.find("* the largest is at a point where first order is doubtful") !=
        std::string::npos);
}

TEST_CASE("status rule: the double pendulum below its bifurcation is near_bifurcation",
          "[status_rule]") {
  const Model& model = pendulum_model();
  const dp::Params cp = dp_params(model.parameters().nominal());
  const double wc = dp::critical_speed(cp);
  Study s = inline_study("double_pendulum", model);
  for (double f : {0.5, 0.8, 0.9, 0.95, 0.98, 0.99, 0.995}) s.speeds.push_back(f * wc);
  s.modes = {0};
  ToleranceCase c;
  c.name = "T";
  c.tolerances = {relative_tolerance(model, "L1", 0.06), relative_tolerance(model, "L2", 0.06)};
  s.cases = {c};
  s.methods = {method_spec("first_order")};
  const StudyResult r = run_study(model, s);
  std::map<Status, int> seen;
  for (const MomentRow& row : r.rows) {
    INFO("speed " << row.speed / wc << " wc, status " << to_string(row.status));
    const dp::Point pt = dp::solve(cp, row.speed);
    REQUIRE(pt.stable);
    double var = 0;
    for (const Tolerance& t : c.tolerances)
      var += std::pow(pt.domega(0, static_cast<int>(t.parameter)) * t.half_width / 3.0, 2);
    // Undamped: the natural frequency is the damped one, and critical damping is no limit.
    const double excess = 3 * std::sqrt(var) / pt.omega(0);
    CHECK(row.damping_margin >= kValidityCap);
    const auto want = expected(excess, false, row.nonlinearity);
    if (!want) continue;
    CHECK(row.status == *want);
    ++seen[row.status];
  }
  CHECK(seen[Status::near_bifurcation] >= 2);
  CHECK(seen[Status::near_critical_damping] == 0);
  CHECK(seen[Status::ok] >= 1);
}

TEST_CASE("status rule: the std plot draws the doubtful stretch", "[status_rule]") {
  const Scratch dir;
  const StudyResult r = run_study(governor_model(), governor_study());
  const std::vector<DrawnPlot> plots = drawn_plots(r, dir);
  const DrawnPlot* p = find_plot(plots, "std of mode 1");
  REQUIRE(p);
  const DrawnSeries* d = find_series(*p, "T, first order, doubtful");
  REQUIRE(d);
  // Its points are the flagged rows and their trusted neighbours (rows in speed order), so the
  // curve has no gap where the peak is; the trusted curve has the others.
  std::vector<double> want, trusted;
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    auto flagged = [&](std::size_t k) { return k < r.rows.size() && doubtful(r.rows[k].status); };
    if (flagged(i) || flagged(i + 1) || (i > 0 && flagged(i - 1))) want.push_back(r.rows[i].speed);
    if (!flagged(i)) trusted.push_back(r.rows[i].speed);
  }
  REQUIRE(want.size() >= 3);
  std::vector<double> got;
  for (const auto& row : d->rows) got.push_back(row.at(0));
  CHECK(got == want);
  const DrawnSeries* t = find_series(*p, "T, first order");
  REQUIRE(t);
  got.clear();
  for (const auto& row : t->rows) got.push_back(row.at(0));
  CHECK(got == trusted);
}

}  // namespace spinvar::test
