// Critical speeds (the Campbell diagram's crossings of a mode with an engine order line) against
// the closed forms: the crossing found by bisection on the closed form's frequency, its
// sensitivity by central differences of that crossing, and the std of a study's case from them.
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <vector>

#include "plugins/double_pendulum/closed_form.hpp"
#include "plugins/governor/closed_form.hpp"
#include "spinvar/analysis/critical_speed.hpp"
#include "spinvar/run/sweep.hpp"
#include "support/support.hpp"

using namespace spinvar;
using namespace spinvar::test;

namespace {

// The root of g on [a, b] (a sign change) by bisection to the last bit: independent of the
// Illinois refinement under test.
double bisect(const std::function<double(double)>& g, double a, double b) {
  double ga = g(a);
  for (int i = 0; i < 200 && b - a > 0; ++i) {
    const double m = 0.5 * (a + b);
    if (m <= a || m >= b) break;
    const double gm = g(m);
    if ((gm < 0) == (ga < 0))
      a = m, ga = gm;
    else
      b = m;
  }
  return 0.5 * (a + b);
}

// Every sign change of g on a fine grid over [0, top], refined.
std::vector<double> roots(const std::function<double(double)>& g, double top) {
  std::vector<double> out;
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    const double a = top * i / n, b = top * (i + 1) / n;
    const double ga = g(a), gb = g(b);
    if (std::isfinite(ga) && std::isfinite(gb) && (ga < 0) != (gb < 0))
      out.push_back(bisect(g, a, b));
  }
  return out;
}

}  // namespace

TEST_CASE("critical speeds of the double pendulum against its closed form", "[critical_speed]") {
  const Model& model = pendulum_model();
  const std::vector<double> p = model.parameters().nominal();
  std::vector<double> speeds;
  for (int i = 0; i <= 50; ++i) speeds.push_back(0.2 * i);
  Workspace ws;
  const NominalPath path = follow_path(model, ws, p, speeds);
  const std::vector<int> modes = {0, 1};
  const std::vector<double> orders = {1.0, 2.0, 0.5};
  const std::vector<std::size_t> vars = {2, 3};  // L1, L2
  const std::vector<CriticalSpeed> found = critical_speeds(model, ws, p, path, modes, orders, vars);
  std::size_t checked = 0;
  for (int m : modes)
    for (double k : orders) {
      // The closed form's crossings, away from the bifurcation (where omega_1 = 0 is no crossing).
      const auto h = [&](std::span<const double> q, double w) {
        const double_pendulum::Point pt = double_pendulum::solve(dp_params(q), w);
        return pt.stable ? pt.omega(m) - k * w : std::nan("");
      };
      const std::vector<double> want = roots([&](double w) { return h(p, w); }, 10.0);
      std::vector<const CriticalSpeed*> got;
      for (const CriticalSpeed& c : found)
        if (c.mode == m && c.order == k) got.push_back(&c);
      INFO("mode " << m + 1 << ", order " << k);
      REQUIRE(got.size() == want.size());
      for (std::size_t i = 0; i < want.size(); ++i) {
        const CriticalSpeed& c = *got[i];
        CHECK(c.status == Status::ok);
        CHECK(std::abs(c.speed - want[i]) < 1e-9 * want[i]);
        // d Omega_c / d L by central differences of the closed form's crossing.
        for (std::size_t j = 0; j < vars.size(); ++j) {
          const double d = 1e-6 * p[vars[j]];
          std::vector<double> up = p, down = p;
          up[vars[j]] += d;
          down[vars[j]] -= d;
          const auto near = [&](std::span<const double> q) {
            return bisect([&](double w) { return h(q, w); }, want[i] * 0.99, want[i] * 1.01);
          };
          const double fd = (near(up) - near(down)) / (2 * d);
          CHECK(std::abs(c.gradient(static_cast<Eigen::Index>(j)) - fd) <=
                1e-6 * std::abs(fd) + 1e-9);
        }
        ++checked;
      }
    }
  // The shipped model has crossings (mode 1 with orders 1, 2 and 1/2 below the bifurcation).
  CHECK(checked >= 3);
}

TEST_CASE("critical speeds of the governor in a study: CSV rows with each case's std",
          "[critical_speed]") {
  const Model& model = governor_model();
  Study s = inline_study("governor", model);
  for (int i = 0; i <= 40; ++i) s.speeds.push_back(0.25 * i);
  s.modes = {0};
  ToleranceCase c3, c6;
  c3.name = "k3";
  c3.tolerances = {relative_tolerance(model, "k", 0.03)};
  c6.name = "k6";
  c6.tolerances = {relative_tolerance(model, "k", 0.06), relative_tolerance(model, "c", 0.06)};
  s.cases = {c3, c6};
  s.methods = {method_spec("first_order")};
  s.engine_orders = {1.0, 2.0};
  const StudyResult r = run_study(model, s);
  const governor::Params nominal = governor::Params::nominal();
  const auto h = [](const governor::Params& q, double k, double w) {
    const governor::Point pt = governor::solve(q, w);
    return pt.stable && !pt.overdamped ? pt.frequency - k * w : std::nan("");
  };
  std::size_t rows = 0;
  for (double k : s.engine_orders) {
    const std::vector<double> want = roots([&](double w) { return h(nominal, k, w); }, 10.0);
    REQUIRE(want.size() == 1);
    const double wc = want[0];
    // The crossing's sensitivity to k and c by central differences of the closed form.
    const auto moved = [&](int b, double d) {
      governor::Params q = nominal;
      q[b] += d;
      return bisect([&](double w) { return h(q, k, w); }, 0.99 * wc, 1.01 * wc);
    };
    const double dk = 1e-6 * nominal[governor::kK], dc = 1e-6 * nominal[governor::kC];
    const double gk = (moved(governor::kK, dk) - moved(governor::kK, -dk)) / (2 * dk);
    const double gc = (moved(governor::kC, dc) - moved(governor::kC, -dc)) / (2 * dc);
    const double sk3 = 0.03 * nominal[governor::kK] / 3, sk6 = 0.06 * nominal[governor::kK] / 3,
                 sc6 = 0.06 * nominal[governor::kC] / 3;
    for (const CriticalSpeedRow& row : r.critical_speeds) {
      if (row.order != k) continue;
      INFO("order " << k << ", case " << row.case_name);
      ++rows;
      CHECK(row.mode == 1);
      CHECK(row.status == Status::ok);
      CHECK(std::abs(row.speed - wc) < 1e-9 * wc);
      const double want_std =
          row.case_name == "k3" ? std::abs(gk) * sk3 : std::hypot(gk * sk6, gc * sc6);
      CHECK(std::abs(row.std - want_std) < 1e-5 * want_std);
    }
  }
  CHECK(rows == 4);  // two orders, two cases
  // No engine orders: no crossings looked for.
  s.engine_orders = {};
  CHECK(run_study(model, s).critical_speeds.empty());
}
