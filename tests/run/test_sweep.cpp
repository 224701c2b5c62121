// The study runner: methods agree where they should, thread count does not matter.
#include <catch2/catch.hpp>

#include "spinvar/common/errors.hpp"
#include "spinvar/methods/method_context.hpp"
#include "spinvar/run/sweep.hpp"
#include "support/support.hpp"

using namespace spinvar;
using namespace spinvar::test;

namespace {
Study small_study(std::vector<MethodSpec> methods) {
  const Model& model = pendulum_model();
  Study s;
  s.file = "inline.json";
  s.name = "small";
  s.plugin = "double_pendulum";
  s.parameters = model.parameters().nominal();
  for (int i = 0; i <= 30; ++i) s.speeds.push_back(0.2 * i);
  s.modes = {0, 1};
  ToleranceCase c;
  c.name = "T6";
  c.tolerances = {{2, 0.06, Distribution::normal}, {3, 0.06, Distribution::normal}};
  s.cases = {c};
  c.name = "T6m";
  c.tolerances.push_back({0, 0.15, Distribution::normal});
  c.correlations = {{0, 1, 0.5}};
  s.cases.push_back(c);
  s.methods = std::move(methods);
  return s;
}
}  // namespace

TEST_CASE("first order through the multibody formulation equals the analytic method", "[sweep]") {
  const Study s = small_study({method_spec("first_order"), method_spec("analytic")});
  const StudyResult r = run_study(pendulum_model(), s);
  REQUIRE(r.rows.size() == 2 * 2 * 31 * 2);
  CHECK(r.nominal.size() == 31);
  std::size_t compared = 0;
  for (std::size_t c = 0; c < 2; ++c)
    for (std::size_t i = 0; i < 31 * 2; ++i) {
      const MomentRow& fo = r.rows[c * 124 + i];
      const MomentRow& an = r.rows[c * 124 + 62 + i];
      REQUIRE(fo.method == "first_order");
      REQUIRE(an.method == "analytic");
      REQUIRE(fo.speed == an.speed);
      if (std::abs(fo.speed - 2.679) < 0.05) continue;  // both flag it; the numbers are huge
      // The analytic rows judge by 3 sigma against the frequency alone; first order by the
      // whole rule, its nonlinearity too: what the analytic rows doubt, first order doubts.
      if (doubtful(an.status)) CHECK(doubtful(fo.status));
      if (!doubtful(fo.status)) CHECK(fo.status == an.status);
      if (fo.status != Status::ok && !doubtful(fo.status)) continue;
      CHECK(std::abs(fo.mean - an.mean) < 1e-8 * an.mean);
      CHECK(std::abs(fo.std - an.std) < 1e-8 * an.std);
      ++compared;
    }
  CHECK(compared > 100);
  REQUIRE(r.timings.size() == 3);  // and first order's validity indicator on its own
  CHECK(r.timings[2].method == "first_order_validity");
}

TEST_CASE("a study gives the same rows on 1 and 2 threads", "[sweep][parallel]") {
  Study s = small_study(
      {method_spec("first_order"), method_spec("monte_carlo", SamplingOptions{100, 3})});
  RunOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const StudyResult a = run_study(pendulum_model(), s, one);
  const StudyResult b = run_study(pendulum_model(), s, two);
  REQUIRE(a.rows.size() == b.rows.size());
  for (std::size_t i = 0; i < a.rows.size(); ++i) {
    CHECK(a.rows[i].mean == b.rows[i].mean);
    CHECK(a.rows[i].std == b.rows[i].std);
    CHECK(a.rows[i].status == b.rows[i].status);
  }
}

TEST_CASE("a mode beyond the model's degrees of freedom is an input error", "[sweep]") {
  Study s = small_study({method_spec("first_order")});
  s.modes = {0, 2};
  CHECK_THROWS_AS(run_study(pendulum_model(), s), InputError);
}

TEST_CASE("the memory estimate does not grow with the samples; a run above the limit is refused",
          "[sweep]") {
  SamplingOptions few, many;
  few.samples = 1'000'000;
  many.samples = 100'000'000;
  const Model& model = pendulum_model();
  const Study a = small_study({method_spec("first_order"), method_spec("monte_carlo", few)});
  const Study b = small_study({method_spec("first_order"), method_spec("monte_carlo", many)});
  const std::size_t need = estimate_memory(model, a, 2);
  CHECK(need == estimate_memory(model, b, 2));
  CHECK(need < std::size_t{64} << 20);  // 31 speeds: well under 64 MiB
  CHECK(need < default_memory_limit());
  // Refused before any work: no progress line, and the message gives the estimate.
  RunOptions o;
  o.memory_limit = std::size_t{1} << 20;
  int lines = 0;
  o.progress = [&](const std::string&) { ++lines; };
  CHECK_THROWS_WITH(run_study(model, b, o),
                    Catch::Contains("inline.json") && Catch::Contains("memory limit of 1 MiB") &&
                        Catch::Contains("got an estimate of") && Catch::Contains("MiB"));
  CHECK(lines == 0);
  // More speeds need more: the estimate follows the study's size.
  Study c = a;
  for (int i = 31; i < 3100; ++i) c.speeds.push_back(0.2 * i);
  CHECK(estimate_memory(model, c, 2) > 10 * need);
}

namespace {

// A method outside the table, to check that run_study dispatches through the descriptor only:
// the nominal frequency with no spread, needing the nominal path and nothing else.
int nominal_runs = 0;
MethodOutput run_nominal(const MethodContext& x, const ToleranceCase& c, const std::any& options) {
  ++nominal_runs;
  CHECK(std::any_cast<int>(options) == 42);
  CHECK(x.nominal.sensitivities.empty());  // not asked for, not computed
  CHECK(x.nominal.references.empty());
  MethodOutput out;
  for (std::size_t i = 0; i < x.speeds.size(); ++i)
    for (int mode : x.modes) {
      const auto mi = static_cast<std::size_t>(mode);
      const Status st = mode_status(x.nominal, i, mi);
      const double f = st == Status::ok ? x.nominal.modal[i].modes[mi].frequency : 0.0;
      out.rows.push_back({c.name, x.speeds[i], mode + 1, Quantity::frequency, "nominal", f, 0.0,
                          0.0, 0.0, 0.0, 1, 0.0, st});
    }
  out.evaluations = 5;
  return out;
}
constexpr Method nominal_method{
    .name = "nominal",
    .label = "nominal",
    .plot_style = "with lines",
    .needs = {.nominal_path = true},
    .read_options = nullptr,
    .run = run_nominal,
};

}  // namespace

TEST_CASE("run_study dispatches through the method descriptor", "[sweep]") {
  Study s = small_study({MethodSpec{&nominal_method, 42}});
  s.paper = PaperTiming{"Table 9", 1.0, 50.0, 50.0};
  nominal_runs = 0;
  const StudyResult r = run_study(pendulum_model(), s);
  CHECK(nominal_runs == 2);  // once per case
  CHECK(r.methods == std::vector<std::string>{"nominal"});
  REQUIRE(r.rows.size() == 2 * 31 * 2);
  CHECK(r.rows.front().case_name == "T6");
  CHECK(r.rows.back().case_name == "T6m");
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    const MomentRow& row = r.rows[i];
    CHECK(row.method == "nominal");
    CHECK(row.seconds >= 0.0);  // the sweep spreads the measured time over the rows
    const NominalRow& n = r.nominal[(i / 2) % 31];
    CHECK(row.speed == n.speed);
    if (row.status == Status::ok)
      CHECK(row.mean == n.frequencies[static_cast<std::size_t>(row.mode - 1)]);
  }
  REQUIRE(r.timings.size() == 1);
  CHECK(r.timings[0].method == "nominal");
  CHECK(r.timings[0].evaluations == 2 * 5);  // its own evaluations; the nominal path has none
  REQUIRE(r.paper);
  CHECK(r.paper->table == "Table 9");
}

TEST_CASE("first order and analytic are charged the steps they need", "[sweep]") {
  const StudyResult r = run_study(
      pendulum_model(), small_study({method_spec("first_order"), method_spec("analytic")}));
  REQUIRE(r.timings.size() == 3);
  // One sensitivity or closed-form evaluation per speed for the whole study, not per case.
  CHECK(r.timings[0].evaluations == 31);
  CHECK(r.timings[1].evaluations == 31);
  CHECK(r.timings[0].seconds > 0.0);
  // First order's validity indicator has a line of its own, its time not in first order's.
  CHECK(r.timings[2].method == "first_order_validity");
  CHECK(r.timings[2].evaluations == 0);
  CHECK(r.timings[2].seconds > 0.0);
  CHECK(!r.paper);
}

TEST_CASE("a spec without a method is refused", "[sweep]") {
  Study s = small_study({MethodSpec{}});
  CHECK_THROWS_AS(run_study(pendulum_model(), s), std::invalid_argument);
}

TEST_CASE("quasi Monte Carlo and Latin hypercube agree with Monte Carlo on the pendulum",
          "[sweep]") {
  Study s = small_study({method_spec("monte_carlo", SamplingOptions{2000, 5}),
                         method_spec("quasi_monte_carlo"),
                         method_spec("latin_hypercube", SamplingOptions{1000, 2})});
  s.speeds = {0.0, 0.5, 1.0, 1.5, 2.0};  // away from the bifurcation at 2.679 rad/s
  s.cases.resize(1);
  RunOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const StudyResult r = run_study(pendulum_model(), s, two);
  const std::size_t per = s.speeds.size() * 2;
  REQUIRE(r.rows.size() == 3 * per);
  for (std::size_t i = 0; i < per; ++i) {
    const MomentRow& mc = r.rows[i];
    const MomentRow& qmc = r.rows[per + i];
    const MomentRow& lhs = r.rows[2 * per + i];
    REQUIRE(qmc.method == "quasi_monte_carlo");
    REQUIRE(lhs.method == "latin_hypercube");
    REQUIRE(mc.status == Status::ok);
    CHECK(qmc.status == Status::ok);
    CHECK(lhs.status == Status::ok);
    CHECK(qmc.evaluations == 4096);
    CHECK(lhs.evaluations == 1000);
    INFO("speed " << mc.speed << " mode " << mc.mode << ": mc " << mc.mean << " +- " << mc.mean_se
                  << ", qmc " << qmc.mean << " +- " << qmc.mean_se);
    CHECK(std::abs(qmc.mean - mc.mean) < 4 * std::hypot(mc.mean_se, qmc.mean_se));
    CHECK(std::abs(lhs.mean - mc.mean) < 4 * std::hypot(mc.mean_se, lhs.mean_se));
    CHECK(std::abs(qmc.std - mc.std) < 4 * std::hypot(mc.std_se, qmc.std_se));
    CHECK(std::abs(lhs.std - mc.std) < 4 * std::hypot(mc.std_se, lhs.std_se));
    CHECK(qmc.mean_se < 0.2 * mc.mean_se);  // with twice the samples, far more than sqrt(2)
    // Each against the exact moments (a 20 x 20 Gauss-Hermite rule on the closed form, L1 and L2
    // at sigma 0.02 m), within 4.5 of its own standard errors.
    const auto [x, wt] = gauss_hermite(20);
    double m1 = 0, m2 = 0;
    for (int a = 0; a < 20; ++a)
      for (int b = 0; b < 20; ++b) {
        double_pendulum::Params q = dp_params(s.parameters);
        q.L1 += 0.02 * x(a);
        q.L2 += 0.02 * x(b);
        const double f = double_pendulum::solve(q, mc.speed).omega(mc.mode - 1);
        m1 += wt(a) * wt(b) * f;
        m2 += wt(a) * wt(b) * f * f;
      }
    const double exact_std = std::sqrt(m2 - m1 * m1);
    for (const MomentRow* row : {&mc, &qmc, &lhs}) {
      INFO(row->method << ": " << row->mean << " +- " << row->mean_se << ", std " << row->std
                       << " +- " << row->std_se << "; exact " << m1 << ", " << exact_std);
      CHECK(std::abs(row->mean - m1) <= 4.5 * row->mean_se);
      CHECK(std::abs(row->std - exact_std) <= 4.5 * row->std_se);
    }
  }
  // The same numbers on one thread.
  const StudyResult a = run_study(pendulum_model(), s, one);
  for (std::size_t i = 0; i < r.rows.size(); ++i) {
    CHECK(a.rows[i].mean == r.rows[i].mean);
    CHECK(a.rows[i].std == r.rows[i].std);
    CHECK(a.rows[i].mean_se == r.rows[i].mean_se);
  }
  REQUIRE(r.timings.size() == 3);
  CHECK(r.timings[1].evaluations == 4096 * 5);
}

namespace spinvar::test {

TEST_CASE("timings per case: each method with the shared steps it needs, wall and CPU", "[sweep]") {
  const Study s = small_study(
      {method_spec("first_order"), method_spec("monte_carlo", SamplingOptions{200, 3})});
  RunOptions two;
  two.threads = 2;
  const StudyResult r = run_study(pendulum_model(), s, two);
  // 2 cases x 2 methods, case-major, then first order's validity indicator per case.
  REQUIRE(r.case_timings.size() == 6);
  for (std::size_t i = 4; i < 6; ++i) {
    CHECK(r.case_timings[i].case_name == s.cases[i - 4].name);
    CHECK(r.case_timings[i].method == "first_order_validity");
    CHECK(r.case_timings[i].wall_seconds > 0);
  }
  double sum_mc_wall = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    const CaseTiming& t = r.case_timings[i];
    CHECK(t.case_name == s.cases[i / 2].name);
    CHECK(t.method == (i % 2 == 0 ? "first_order" : "monte_carlo"));
    CHECK(t.wall_seconds > 0);
    CHECK(t.cpu_seconds >= 0);
    // CPU time over at most two threads cannot exceed twice the wall time; the margin is the
    // clocks' grain and their reads' skew on a loaded machine, not a speed.
    CHECK(t.cpu_seconds <= 2 * t.wall_seconds + 0.25);
    if (t.method == "monte_carlo") {
      CHECK(t.evaluations == 200 * 31);
      sum_mc_wall += t.wall_seconds;
    } else {
      CHECK(t.evaluations == 31);  // the shared sensitivity pass, charged to each case
    }
  }
  // The study's per-method wall time is the per-case runs plus the shared steps once.
  for (const MethodTiming& m : r.timings)
    if (m.method == "monte_carlo") CHECK(m.seconds == Approx(sum_mc_wall).epsilon(1e-9));
}

}  // namespace spinvar::test
