// The path a design takes from rest (tracking.hpp): what a speed reports does not depend on the
// other speeds asked, across the bifurcations of a 3-D gyroscopic mechanism (the cardan_rod test
// plugin) and of the paper's double pendulum; a single speed lands where a sweep does; the match
// of the modes reports its margin.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include "plugins/double_pendulum/closed_form.hpp"
#include "spinvar/analysis/evaluator.hpp"
#include "spinvar/analysis/second_order.hpp"
#include "spinvar/analysis/tracking.hpp"
#include "spinvar/model/plugin.hpp"
#include "spinvar/uncertainty/monte_carlo.hpp"
#include "support/support.hpp"

using namespace spinvar;
using namespace spinvar::test;

namespace {

const Model& cardan_rod() {
  static const Model model(PluginRegistry({SPINVAR_TEST_PLUGIN_DIR}).load("cardan_rod"));
  return model;
}

std::vector<double> grid(double to, double step) {
  const auto n = static_cast<int>(std::lround(to / step));
  std::vector<double> s;
  for (int i = 0; i <= n; ++i) s.push_back(to * i / n);
  return s;
}

ToleranceCase relative(const Model& model, std::vector<std::string> names, double t) {
  ToleranceCase c;
  c.name = "T";
  const std::vector<double> p = model.parameters().nominal();
  for (const std::string& n : names) {
    Tolerance tol;
    tol.parameter = model.parameters().index(n);
    tol.relative = t;
    tol.half_width = t * std::fabs(p[tol.parameter]);
    c.tolerances.push_back(tol);
  }
  return c;
}

// Monte Carlo of the same samples on a coarse grid and on a fine one that contains it: every
// coarse speed gives the fine grid's numbers (equilibria converged to Newton's tolerance along
// different steps), and no sample loses its modes.
void same_on_both_grids(const Model& model, const ToleranceCase& c, double to, double coarse,
                        double fine, std::size_t samples) {
  const std::vector<double> p = model.parameters().nominal();
  const std::vector<int> modes{0, 1};
  MonteCarloOptions mo;
  mo.samples = samples;
  mo.seed = 7;
  const std::vector<double> a = grid(to, coarse), b = grid(to, fine);
  const MonteCarloResult ra = monte_carlo(model, p, a, modes, c, mo);
  const MonteCarloResult rb = monte_carlo(model, p, b, modes, c, mo);
  const auto every = static_cast<std::size_t>(std::lround(coarse / fine));
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t m = 0; m < modes.size(); ++m) {
      INFO("speed " << a[i] << " mode " << m + 1);
      const MonteCarloPoint& x = ra.points[i][m];
      const MonteCarloPoint& y = rb.points[i * every][m];
      REQUIRE(b[i * every] == a[i]);
      CHECK(x.status == Status::ok);
      CHECK(x.untracked == 0);
      CHECK(x.evaluations == y.evaluations);
      CHECK(std::fabs(x.mean - y.mean) <= 1e-9 * std::fabs(y.mean));
      CHECK(std::fabs(x.std - y.std) <= 1e-7 * y.std + 1e-12);
    }
}

}  // namespace

TEST_CASE("tracking: the Cardan rod's Monte Carlo across its bifurcation is grid-independent",
          "[tracking]") {
  // In-plane until about 4.4 rad/s, out of the plane (+-alpha) to about 5.5, in-plane again.
  same_on_both_grids(cardan_rod(), relative(cardan_rod(), {"k", "L"}, 0.05), 6.0, 0.25, 0.05, 100);
}

TEST_CASE("tracking: the double pendulum past its bifurcation on a coarse grid", "[tracking]") {
  same_on_both_grids(pendulum_model(), relative(pendulum_model(), {"L1", "L2"}, 0.06), 5.0, 0.5,
                     0.05, 100);
}

TEST_CASE("tracking: Monte Carlo agrees with first order across the Cardan rod's branches",
          "[tracking]") {
  // Where first order holds (away from the two bifurcations, where the soft mode's frequency
  // passes through zero), the samples' spread is first order's and their mean the second-order
  // one (within 4 standard errors, no slack); a sample whose modes were
  // swapped by tracking would add the gap between the modes (about 11 rad/s) to it.
  const Model& model = cardan_rod();
  const ToleranceCase c = relative(model, {"k", "L"}, 0.05);
  const std::vector<double> p = model.parameters().nominal();
  const std::vector<double> speeds = grid(6.0, 0.25);
  MonteCarloOptions mo;
  mo.samples = 200;
  mo.seed = 3;
  const std::vector<int> modes{0, 1};
  const MonteCarloResult mc = monte_carlo(model, p, speeds, modes, c, mo);
  EvaluationRequest rq;
  rq.speeds = speeds;
  rq.modes = modes;
  for (const Tolerance& t : c.tolerances) rq.variables.push_back(t.parameter);
  rq.covariance = covariance(c);
  Workspace ws;
  const Evaluation ev = evaluate(model, ws, p, rq);
  // The second-order mean on the same nominal path: Monte Carlo's mean within its error of it.
  const NominalPath path = follow_path(model, ws, p, speeds);
  std::vector<std::size_t> vars = rq.variables;
  std::sort(vars.begin(), vars.end());
  // Where each tolerance's variable is among the sorted ones (second_order_moment takes the
  // case's order).
  std::vector<Eigen::Index> col;
  for (std::size_t v : rq.variables)
    col.push_back(std::find(vars.begin(), vars.end(), v) - vars.begin());
  const auto nt = static_cast<Eigen::Index>(col.size());
  SecondOrderWorkspace sws;
  int compared = 0;
  for (std::size_t i = 0; i < speeds.size(); ++i) {
    const double w = speeds[i];
    const bool holds = w <= 3.75 || (w >= 4.75 && w <= 5.0) || w >= 5.75;
    for (std::size_t m = 0; m < 2; ++m) {
      INFO("speed " << w << " mode " << m + 1);
      const MonteCarloPoint& x = mc.points[i][m];
      const ModeValue& fo = ev.values[i][m];
      REQUIRE(fo.status == Status::ok);
      CHECK(x.std < 0.5);  // a swapped sample alone would give more
      if (!holds) continue;
      const SecondOrderSensitivity so = second_order_sensitivities(
          model, sws, p, w, path.equilibria[i], path.linearisations[i], path.modal[i], vars);
      REQUIRE(so.mode_status[m] == Status::ok);
      Eigen::VectorXd g(nt);
      Eigen::MatrixXd h(nt, nt);
      for (Eigen::Index a = 0; a < nt; ++a) {
        g(a) = so.dlambda(static_cast<Eigen::Index>(m), col[a]).imag();
        for (Eigen::Index b = 0; b < nt; ++b) h(a, b) = so.d2frequency[m](col[a], col[b]);
      }
      const SecondOrderMoment sm =
          second_order_moment(path.modal[i].modes[m].frequency, g, h, c, Status::ok);
      REQUIRE(sm.status == Status::ok);
      INFO("first order " << fo.frequency << " +- " << fo.std << ", second-order mean " << sm.mean
                          << ", Monte Carlo " << x.mean << " +- " << x.mean_se);
      CHECK(std::fabs(x.mean - sm.mean) <= 4.0 * x.mean_se);
      CHECK(std::fabs(x.std - fo.std) <= 4.0 * x.std_se + 0.1 * fo.std);
      ++compared;
    }
  }
  CHECK(compared >= 30);
}

TEST_CASE("tracking: a single speed lands on the branch a sweep reports", "[tracking]") {
  const Model& model = cardan_rod();
  const std::vector<double> p = model.parameters().nominal();
  const std::vector<double> speeds = grid(6.0, 0.05);
  Workspace ws;
  const NominalPath path = follow_path(model, ws, p, speeds, {});
  for (double w : {4.5, 5.0, 5.25, 6.0}) {
    INFO("speed " << w);
    const auto k = static_cast<std::size_t>(std::lround(w / 0.05));
    REQUIRE(path.speeds[k] == w);
    const Equilibrium e = equilibrium_at(model, ws, p, w, {}, 1.0);  // steps the path refines
    REQUIRE(e.status == Status::ok);
    CHECK((e.q - path.equilibria[k].q).lpNorm<Eigen::Infinity>() <= 1e-9);
  }
  // In the plane (joint 1 at 0) before the first bifurcation and after the second, out of it
  // between them.
  auto at = [&](double w) {
    return path.equilibria[static_cast<std::size_t>(std::lround(w / 0.05))];
  };
  CHECK(std::fabs(at(4.0).q(0)) <= 1e-9);
  CHECK(std::fabs(at(5.0).q(0)) > 0.3);
  CHECK(std::fabs(at(6.0).q(0)) <= 1e-9);
}

TEST_CASE(
    "tracking: one speed of a double pendulum lands on its stable branch at mass ratios "
    "1e-6 to 1e6",
    "[tracking]") {
  // The closed form's bent equilibrium (plugins/double_pendulum/closed_form.hpp), reached by
  // continuation from rest. With one arm a million times lighter than the other two modes lose
  // stability at the same speed: stepping off the vertical along either reaches only a partly
  // bent equilibrium, and the search steps off along their sum and difference too. Within 0.1 %
  // past the critical speed the bent arm is already beyond every step of the search (theta2 0.45
  // at 1.0003): the continuation looks ahead and walks back.
  const Model& model = pendulum_model();
  for (const auto& [m1, m2] : {std::pair{3.0, 3e-6}, std::pair{3.0, 3e-2}, std::pair{3e-2, 3.0},
                               std::pair{3e-6, 3.0}, std::pair{1e6, 1.0}, std::pair{1.0, 1e6}})
    for (double f : {1.0003, 1.001, 1.01, 1.3, 3.0}) {
      std::vector<double> p = model.parameters().nominal();
      p[model.parameters().index("m1")] = m1;
      p[model.parameters().index("m2")] = m2;
      const double_pendulum::Params cp{m1, m2, p[2], p[3], p[4]};
      const double w = f * double_pendulum::critical_speed(cp);
      INFO("m1 " << m1 << ", m2 " << m2 << ", speed " << w);
      const double_pendulum::Point ref = double_pendulum::solve(cp, w);
      REQUIRE(ref.converged);
      REQUIRE(ref.stable);
      Workspace ws;
      const Equilibrium e = equilibrium_at(model, ws, p, w);
      REQUIRE(e.status == Status::ok);
      CHECK(std::fabs(e.q(0) - ref.theta1) <= 1e-8);
      CHECK(std::fabs(e.q(0) + e.q(1) - ref.theta2) <= 1e-8);
    }
}

TEST_CASE("tracking: the match of two modes reports its margin", "[tracking]") {
  auto result = [](Eigen::Vector2cd a, Eigen::Vector2cd b) {
    ModalResult r;
    for (const Eigen::Vector2cd& s : {a, b}) {
      Mode m;
      m.eigenvalue = {0.0, static_cast<double>(r.modes.size()) + 1.0};
      m.shape = s.normalized();
      m.right = m.shape;
      r.modes.push_back(m);
    }
    return r;
  };
  const Eigen::Vector2cd x(1.0, 0.0), y(0.0, 1.0), d(1.0, 1.0);
  const ModalResult previous = result(x, y);
  ModalResult same = result(x, y);
  CHECK(std::fabs(track_modes(previous, same) - 1.0) <= 1e-12);
  ModalResult swapped = result(y, x);
  CHECK(std::fabs(track_modes(previous, swapped) - 1.0) <= 1e-12);
  CHECK(swapped.modes[0].shape.isApprox(x));  // reordered
  // Shapes at 45 degrees to both: either match is as good as the other.
  ModalResult half = result(d, Eigen::Vector2cd(1.0, -1.0));
  CHECK(std::fabs(track_modes(previous, half)) <= 1e-12);
  // Non-orthogonal shapes matched to themselves: the full margin, whatever their own MAC.
  const ModalResult skew = result(x, Eigen::Vector2cd(1.0, 2.0));
  ModalResult skew_again = skew;
  CHECK(std::fabs(track_modes(skew, skew_again) - 1.0) <= 1e-12);
  // One mode: nothing to match.
  ModalResult one;
  one.modes.push_back(previous.modes[0]);
  CHECK(track_modes(one, one) == 1.0);
}
