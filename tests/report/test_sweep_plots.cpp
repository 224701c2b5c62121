// What the sweep report's figures draw, read from the gnuplot scripts: Monte Carlo points with
// error bars of two of their standard errors, the damping ratio's frame past critical damping
// with zeta = 1 drawn, and the equilibrium's angles and lengths on their own axes.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "plugins/governor/closed_form.hpp"
#include "spinvar/io/number_text.hpp"
#include "spinvar/io/text_table.hpp"
#include "spinvar/run/sweep.hpp"
#include "support/cli.hpp"
#include "support/drawn_plots.hpp"
#include "support/support.hpp"

namespace spinvar::test {
namespace {

// The governor with k at 6 % from 0 to 20 rad/s: first order and 400 Monte Carlo samples.
StudyResult governor_run(FrequencyUnit units = FrequencyUnit::rad_per_s) {
  const Model& model = governor_model();
  Study s = inline_study("governor", model);
  for (int i = 0; i <= 10; ++i) s.speeds.push_back(2.0 * i);
  s.modes = {0};
  ToleranceCase c;
  c.name = "T";
  Tolerance t;
  t.parameter = model.parameters().index("k");
  t.relative = 0.06;
  t.half_width = 0.06 * model.parameters().nominal()[t.parameter];
  c.tolerances = {t};
  s.cases = {c};
  s.methods = {method_spec("first_order"), method_spec("monte_carlo", SamplingOptions{400, 3})};
  s.units = units;
  return run_study(model, s);
}

}  // namespace

TEST_CASE("sweep plots: Monte Carlo with +-2 standard error bars", "[sweep_plots]") {
  const Scratch dir;
  const StudyResult r = governor_run();
  const std::vector<DrawnPlot> plots = drawn_plots(r, dir);
  struct Want {
    const char* plot;
    double MomentRow::*value;
    double MomentRow::*se;
  };
  for (const Want& w : {Want{"std of mode 1", &MomentRow::std, &MomentRow::std_se},
                        Want{"mean damped frequency", &MomentRow::mean, &MomentRow::mean_se}}) {
    INFO(w.plot);
    const DrawnPlot* p = find_plot(plots, w.plot);
    REQUIRE(p);
    const DrawnSeries* s = find_series(*p, "T, Monte Carlo (+-2 s.e.)");
    REQUIRE(s);
    CHECK(s->clause.find("with yerrorbars") != std::string::npos);
    CHECK(s->clause.find("using 1:2:3") != std::string::npos);
    std::vector<const MomentRow*> mc;
    for (const MomentRow& row : r.rows)
      if (row.method == "monte_carlo") mc.push_back(&row);
    REQUIRE(s->rows.size() == mc.size());
    for (std::size_t i = 0; i < mc.size(); ++i) {
      REQUIRE(s->rows[i].size() == 3);
      CHECK(s->rows[i][0] == mc[i]->speed);
      CHECK(s->rows[i][1] == (*mc[i]).*w.value);
      CHECK(s->rows[i][2] == 2.0 * ((*mc[i]).*w.se));
      CHECK((*mc[i]).*w.se > 0);
    }
    // First order has no error bars.
    const DrawnSeries* fo = find_series(*p, "T, first order");
    if (fo) CHECK(fo->clause.find("yerrorbars") == std::string::npos);
  }
}

TEST_CASE("sweep plots: the equilibrium's angles on the left axis, its lengths on the right",
          "[sweep_plots]") {
  const Scratch dir;
  const StudyResult r = governor_run();
  const std::vector<DrawnPlot> plots = drawn_plots(r, dir);
  const DrawnPlot* p = find_plot(plots, "equilibrium vs speed");
  REQUIRE(p);
  CHECK_THAT(p->script, Catch::Contains("set ylabel \"angle (rad)\""));
  CHECK_THAT(p->script, Catch::Contains("set y2label \"length (m)\""));
  CHECK_THAT(p->script, Catch::Contains("set y2tics"));
  const DrawnSeries* arm1 = find_series(*p, "pendulum1");
  // The arms turn together (phi1 = phi2 is kinematic): the second is dashed over the first.
  const DrawnSeries* arm2 = find_series(*p, "pendulum2 (on pendulum1)");
  const DrawnSeries* collar = find_series(*p, "collar (right axis)");
  REQUIRE(arm1);
  REQUIRE(arm2);
  REQUIRE(collar);
  CHECK(arm1->clause.find("axes x1y2") == std::string::npos);
  CHECK(arm2->clause.find("axes x1y2") == std::string::npos);
  CHECK(arm2->clause.find("dt (8,8)") != std::string::npos);
  CHECK(collar->clause.find("axes x1y2") != std::string::npos);
  // The angle drawn is the closed form's at every speed.
  REQUIRE(arm1->rows.size() == 11);
  for (const std::vector<double>& row : arm1->rows) {
    const governor::Point g = governor::solve(governor::Params::nominal(), row[0]);
    INFO("speed " << row[0]);
    CHECK(std::abs(row[1] - g.phi) < 1e-8);
    CHECK(row[1] == arm2->rows[&row - arm1->rows.data()][1]);
  }
  // The double pendulum's two angles differ, so neither is dashed, and nothing is on the right.
  Study dp = inline_study("double_pendulum", pendulum_model());
  dp.speeds = {0.0, 3.0, 5.0};
  dp.modes = {0};
  ToleranceCase c;
  c.name = "T";
  c.tolerances = {relative_tolerance(pendulum_model(), "L1", 0.06)};
  dp.cases = {c};
  dp.methods = {method_spec("first_order")};
  const Scratch dir2;
  const std::vector<DrawnPlot> dp_plots = drawn_plots(run_study(pendulum_model(), dp), dir2);
  const DrawnPlot* e = find_plot(dp_plots, "equilibrium vs speed");
  REQUIRE(e);
  CHECK(find_series(*e, "theta1"));
  CHECK(find_series(*e, "theta2"));
  CHECK(e->script.find("y2label") == std::string::npos);
}

TEST_CASE("sweep plots: the Campbell diagram's bands, order lines and critical speeds",
          "[sweep_plots]") {
  const Scratch dir;
  const StudyResult r = governor_run();
  const std::vector<DrawnPlot> plots = drawn_plots(r, dir);
  const DrawnPlot* p = find_plot(plots, "Campbell diagram");
  REQUIRE(p);
  // The band: first order's mean +- 3 std where its status is usable, shaded.
  const DrawnSeries* band = find_series(*p, "T: +-3 std, first order");
  REQUIRE(band);
  CHECK(band->clause.find("filledcurves") != std::string::npos);
  std::size_t k = 0;
  for (const MomentRow& row : r.rows) {
    if (row.method != "first_order" || !(row.status == Status::ok || row.status == Status::partial))
      continue;
    REQUIRE(k < band->rows.size());
    REQUIRE(band->rows[k].size() == 3);
    CHECK(band->rows[k][0] == row.speed);
    CHECK(std::abs(band->rows[k][1] - (row.mean - 3 * row.std)) <= 1e-12 * row.mean);
    CHECK(std::abs(band->rows[k][2] - (row.mean + 3 * row.std)) <= 1e-12 * row.mean);
    ++k;
  }
  CHECK(k == band->rows.size());
  CHECK(find_series(*p, "T: mean +-3 std, Monte Carlo"));
  // Each order line through the origin with its slope.
  for (double order : {1.0, 2.0}) {
    std::ostringstream t;
    t << "order " << order << " (frequency = " << order << " x speed)";
    const DrawnSeries* line = find_series(*p, t.str());
    REQUIRE(line);
    REQUIRE(line->rows.size() == 2);
    CHECK(line->rows[0][0] == 0.0);
    CHECK(std::abs(line->rows[1][1] - order * line->rows[1][0]) <= 1e-12 * line->rows[1][1]);
  }
  // The critical speeds drawn are the result's, on their order lines.
  const DrawnSeries* marks = find_series(*p, "critical speeds");
  REQUIRE(marks);
  REQUIRE(!r.critical_speeds.empty());
  REQUIRE(marks->rows.size() == r.critical_speeds.size());  // one case
  for (std::size_t i = 0; i < marks->rows.size(); ++i) {
    const CriticalSpeedRow& c = r.critical_speeds[i];
    CHECK(marks->rows[i][0] == c.speed);
    CHECK(std::abs(marks->rows[i][1] - c.order * c.speed) <= 1e-12 * c.speed);
  }
  // And the CSV and the JSON list them.
  const auto csv = read_csv(dir.dir() / "out" / "inline_critical_speeds.csv");
  REQUIRE(csv.size() == 1 + r.critical_speeds.size());
  CHECK(csv[0] == std::vector<std::string>{"case", "mode", "order", "speed", "std", "status"});
  for (std::size_t i = 0; i < r.critical_speeds.size(); ++i) {
    CHECK(std::stod(csv[i + 1][3]) == r.critical_speeds[i].speed);
    CHECK(std::stod(csv[i + 1][4]) == r.critical_speeds[i].std);
    CHECK(csv[i + 1][5] == "ok");
  }
}

TEST_CASE("sweep plots: the damping ratio's frame passes critical damping", "[sweep_plots]") {
  const Scratch dir;
  const StudyResult r = governor_run();
  const std::vector<DrawnPlot> plots = drawn_plots(r, dir);
  const DrawnPlot* p = find_plot(plots, "damping ratio vs speed");
  REQUIRE(p);
  // The nominal damping ratio peaks at 0.98 (the model card); the frame goes 10 % past the
  // larger of it and 1, and zeta = 1 is a line in the key.
  double top = 1.0;
  for (const NominalRow& n : r.nominal)
    for (double z : n.damping_ratios) top = std::max(top, z);
  CHECK(top == 1.0);
  CHECK(p->script.find("set yrange [0:1.1]") != std::string::npos);
  CHECK(p->script.find("1 with lines dt 2 lw 1.5 lc rgb \"#555555\" title \"critical damping\"") !=
        std::string::npos);
}

TEST_CASE("sweep plots and summary in rpm and Hz; the files in rad/s", "[sweep_plots]") {
  const StudyResult base = governor_run();
  for (const auto& [unit, name, per] :
       {std::tuple{FrequencyUnit::rpm, "rpm", 60 / (2 * std::numbers::pi)},
        std::tuple{FrequencyUnit::hertz, "Hz", 1 / (2 * std::numbers::pi)}}) {
    INFO(name);
    const Scratch dir;
    const StudyResult r = governor_run(unit);
    const std::vector<DrawnPlot> plots = drawn_plots(r, dir);
    const DrawnPlot* p = find_plot(plots, "std of mode 1");
    REQUIRE(p);
    CHECK(p->script.find(std::string("set xlabel \"speed (") + name + ")\"") != std::string::npos);
    CHECK(p->script.find(std::string("set ylabel \"std of damped frequency (") + name + ")\"") !=
          std::string::npos);
    const DrawnSeries* fo = find_series(*p, "T, first order");
    REQUIRE(fo);
    std::size_t k = 0;
    for (const MomentRow& row : base.rows) {
      if (row.method != "first_order" ||
          !(row.status == Status::ok || row.status == Status::partial))
        continue;
      REQUIRE(k < fo->rows.size());
      CHECK(std::abs(fo->rows[k][0] - per * row.speed) <= 1e-12 * per * row.speed);
      CHECK(std::abs(fo->rows[k][1] - per * row.std) <= 1e-12 * per * row.std);
      ++k;
    }
    CHECK(k == fo->rows.size());
    // The contributions' panels too: their speeds converted.
    const DrawnPlot* shares = find_plot(plots, "share of the first-order variance");
    REQUIRE(shares);
    CHECK(shares->script.find(std::string("set xlabel \"speed (") + name + ")\"") !=
          std::string::npos);
    CHECK(shares->script.find("\n" + number_text(per * 2.0) + " ") != std::string::npos);
    // The summary's largest std and its speed, converted.
    std::ostringstream os;
    print_summary(r, os);
    const std::string text = os.str();
    INFO(text);
    CHECK(text.find(std::string("damped frequencies (") + name + "; speed in " + name) !=
          std::string::npos);
    double top = 0, at = 0;
    for (const MomentRow& row : base.rows)
      if (row.method == "first_order" && row.std > top) top = row.std, at = row.speed;
    CHECK(text.find(table_number(per * top)) != std::string::npos);
    CHECK(text.find(table_number(per * at)) != std::string::npos);
    // The CSV keeps rad/s.
    const auto csv = read_csv(dir.dir() / "out" / "inline.csv");
    REQUIRE(csv.size() == 1 + r.rows.size());
    for (std::size_t i = 0; i < r.rows.size(); ++i)
      CHECK(std::stod(csv[i + 1][1]) == r.rows[i].speed);
  }
}

TEST_CASE("the CSV's relative_std is std over |mean|", "[sweep_plots]") {
  const Scratch dir;
  const StudyResult r = governor_run();
  write_report(r, dir.dir(), {.plots = false});
  const auto csv = read_csv(dir.dir() / "inline.csv");
  REQUIRE(csv.size() == 1 + r.rows.size());
  const auto& header = csv[0];
  const auto col = std::find(header.begin(), header.end(), "relative_std") - header.begin();
  REQUIRE(col < static_cast<long>(header.size()));
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const MomentRow& row = r.rows[i];
    const std::string& cell = csv[i + 1][static_cast<std::size_t>(col)];
    if (!(std::isfinite(row.mean) && row.mean != 0 && std::isfinite(row.std))) {
      CHECK(cell.empty());
      continue;
    }
    CHECK(std::abs(std::stod(cell) - row.std / std::abs(row.mean)) <= 1e-15 * std::stod(cell));
  }
}

}  // namespace spinvar::test
