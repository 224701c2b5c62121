// The governor through the general closed-loop formulation, against the symmetric closed form
// derived directly (plugins/governor/closed_form), differences of the pipeline and Monte Carlo.
#include <catch2/catch.hpp>
#include <random>

#include "plugins/governor/closed_form.hpp"
#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/analysis/moments.hpp"
#include "spinvar/analysis/sensitivity.hpp"
#include "spinvar/uncertainty/monte_carlo.hpp"
#include "support/support.hpp"

using namespace spinvar;
using namespace spinvar::test;
namespace gv = spinvar::governor;

namespace {

gv::Params closed_params(const std::vector<double>& p) {
  gv::Params c;
  for (int i = 0; i < gv::kParams; ++i) c[i] = p[static_cast<std::size_t>(i)];
  return c;
}

struct Point {
  Equilibrium eq;
  Linearisation lin;
  ModalResult modal;
};

// The stable branch at `speed`, followed from rest as a machine spinning up would.
Point at(const std::vector<double>& p, double speed, Workspace& ws) {
  std::vector<double> speeds;
  const int steps = std::max(2, static_cast<int>(speed / 0.25) + 1);
  for (int i = 0; i < steps; ++i) speeds.push_back(speed * i / (steps - 1));
  Point r;
  r.eq = follow_equilibrium(governor_model(), ws, p, speeds).back();
  r.lin = linearise(r.eq);
  r.modal = modal_analysis(r.lin);
  return r;
}

Point again(const std::vector<double>& p, double speed, Workspace& ws, const Equilibrium& near) {
  Point r;
  r.eq = solve_equilibrium(governor_model(), ws, p, speed, near.q, {}, nullptr, &near.multipliers);
  r.lin = linearise(r.eq);
  r.modal = modal_analysis(r.lin);
  return r;
}

std::vector<double> random_symmetric(std::mt19937_64& rng) {
  std::vector<double> p = governor_model().parameters().nominal();
  std::uniform_real_distribution<double> f(0.95, 1.05);
  for (int i : {gv::kK, gv::kFreeLength, gv::kBallInertia, gv::kLinkOffset, gv::kCollarMass})
    p[static_cast<std::size_t>(i)] *= f(rng);
  p[gv::kC] *= 0.9 * f(rng);  // keep away from critical damping
  const double mb = f(rng), l = f(rng);
  p[gv::kBallMass1] *= mb;
  p[gv::kBallMass2] *= mb;
  p[gv::kArmLength1] *= l;
  p[gv::kArmLength2] *= l;
  return p;
}

}  // namespace

TEST_CASE(
    "governor: equilibrium, reduced M C K, eigenvalue and damping ratio equal the closed "
    "form to 1e-8",
    "[governor]") {
  const Model& model = governor_model();
  REQUIRE(model.coordinates() == 3);
  REQUIRE(model.dof() == 1);
  Workspace ws;
  std::mt19937_64 rng(5);
  for (int set = 0; set < 5; ++set) {
    const std::vector<double> p = set == 0 ? model.parameters().nominal() : random_symmetric(rng);
    std::vector<double> speeds;
    for (int i = 0; i <= 60; ++i) speeds.push_back(0.5 * i);
    const auto path = follow_equilibrium(model, ws, p, speeds);
    for (std::size_t i = 0; i < speeds.size(); ++i) {
      const gv::Point ref = gv::solve(closed_params(p), speeds[i]);
      INFO("set " << set << " speed " << speeds[i]);
      REQUIRE(ref.converged);
      REQUIRE(path[i].status == Status::ok);
      CHECK(rel_err(path[i].q(0), ref.phi) < 1e-8);
      CHECK(rel_err(path[i].q(1), ref.phi) < 1e-8);
      CHECK(rel_err(path[i].q(2), ref.collar) < 1e-8);
      const Linearisation lin = linearise(path[i]);
      REQUIRE(lin.damped);
      CHECK(rel_err(lin.M(0, 0), ref.M) < 1e-8);
      CHECK(rel_err(lin.C(0, 0), ref.C) < 1e-8);
      // The Hessian of the effective potential along the manifold, multiplier terms included.
      CHECK(rel_err(lin.K(0, 0), ref.K) < 1e-8);
      const ModalResult m = modal_analysis(lin);
      REQUIRE(m.modes.size() == 1);
      if (ref.overdamped) {
        // Two real roots: the slower one, and the partner (-C - sqrt(C^2 - 4 M K)) / (2 M).
        CHECK(m.modes[0].status == Status::overdamped);
        const double partner =
            (-ref.C - std::sqrt(ref.C * ref.C - 4.0 * ref.M * ref.K)) / (2.0 * ref.M);
        CHECK(rel_err(m.modes[0].eigenvalue.real(), ref.lambda.real()) < 1e-8);
        CHECK(rel_err(m.modes[0].partner.real(), partner) < 1e-8);
        CHECK(rel_err(m.modes[0].natural_frequency, std::sqrt(ref.K / ref.M)) < 1e-8);
        CHECK(rel_err(m.modes[0].damping_ratio, ref.C / (2.0 * std::sqrt(ref.K * ref.M))) < 1e-8);
        continue;
      }
      CHECK(std::abs(m.modes[0].eigenvalue - ref.lambda) < 1e-8 * std::abs(ref.lambda));
      CHECK(rel_err(m.modes[0].damping_ratio, ref.damping_ratio) < 1e-8);
      CHECK(rel_err(m.modes[0].frequency, ref.frequency) < 1e-8);
    }
  }
}

TEST_CASE(
    "governor: the damping ratio peaks a little below 1 between 10 and 15 rad/s, where the "
    "damped frequency is lowest",
    "[governor]") {
  Workspace ws;
  const auto p = governor_model().parameters().nominal();
  std::vector<double> speeds;
  for (int i = 0; i <= 300; ++i) speeds.push_back(0.1 * i);
  const auto path = follow_equilibrium(governor_model(), ws, p, speeds);
  double peak = 0, at_peak = 0, lowest = 1e9, at_lowest = 0;
  for (std::size_t i = 0; i < speeds.size(); ++i) {
    const ModalResult m = modal_analysis(linearise(path[i]));
    REQUIRE(m.modes[0].status == Status::ok);
    if (m.modes[0].damping_ratio > peak) peak = m.modes[0].damping_ratio, at_peak = speeds[i];
    if (m.modes[0].frequency < lowest) lowest = m.modes[0].frequency, at_lowest = speeds[i];
  }
  CHECK(at_peak > 10.0);
  CHECK(at_peak < 15.0);
  CHECK(peak < 1.0);
  CHECK(peak > 0.95);
  CHECK(std::abs(at_lowest - at_peak) < 1.0);
}

TEST_CASE("governor: multipliers are the links' tensions", "[governor]") {
  Workspace ws;
  const auto p = governor_model().parameters().nominal();
  for (double w : {0.0, 5.0, 12.0, 20.0, 30.0}) {
    const Point r = at(p, w, ws);
    const gv::Point ref = gv::solve(closed_params(p), w);
    INFO("speed " << w);
    REQUIRE(r.eq.multipliers.size() == 2);
    // Against the collar's free-body balance: 2 T cos(beta) + spring force = collar weight.
    const double hand = gv::link_tension(closed_params(p), ref.phi);
    // Relative, or at the mechanism's weight where a tension passes through zero.
    const double weight = (p[gv::kBallMass1] + p[gv::kBallMass2] + p[gv::kCollarMass]) * p[gv::kG];
    CHECK(std::abs(r.eq.multipliers(0) - hand) <= 1e-8 * std::max(std::abs(hand), weight));
    CHECK(std::abs(r.eq.multipliers(1) - hand) <= 1e-8 * std::max(std::abs(hand), weight));
  }
}

TEST_CASE(
    "governor: sensitivities to every design variable match central differences of the "
    "pipeline, one ball or arm at a time",
    "[governor]") {
  const Model& model = governor_model();
  Workspace ws;
  const auto p = model.parameters().nominal();
  const std::vector<std::size_t> vars = model.parameters().design_variables();
  REQUIRE(vars.size() == 12);
  double worst_fd = 0, worst_cf = 0;
  for (double w : {0.0, 6.0, 12.0, 22.0, 30.0}) {
    const Point r = at(p, w, ws);
    REQUIRE(r.eq.status == Status::ok);
    const Sensitivity s = sensitivities(model, ws, p, w, r.eq, r.lin, r.modal, vars);
    REQUIRE(s.status == Status::ok);
    const gv::Point ref = gv::solve(closed_params(p), w);
    const double f0 = r.modal.modes[0].frequency;
    const double qs = std::max(1.0, r.eq.q.lpNorm<Eigen::Infinity>());
    for (std::size_t k = 0; k < vars.size(); ++k) {
      INFO("speed " << w << " variable " << model.parameters()[vars[k]].name);
      const double pk = p[vars[k]];
      // The pipeline's frequency, damping ratio and equilibrium as functions of p_k alone.
      auto pipeline = [&](double x) {
        std::vector<double> q = p;
        q[vars[k]] = x;
        const Point a = again(q, w, ws, r.eq);
        REQUIRE(a.eq.status == Status::ok);
        Eigen::VectorXd v(2 + a.eq.q.size());
        v << a.modal.modes[0].frequency, a.modal.modes[0].damping_ratio, a.eq.q;
        return v;
      };
      const Eigen::VectorXd fd = five_point(pipeline, pk, 1e-4 * std::abs(pk));
      const auto kk = static_cast<Eigen::Index>(k);
      // Floors at the differences' rounding (eps over the relative step) over the tolerance.
      const double ef = scaled_error(s.dfrequency(0, kk), fd(0), pk, 1e-4 * f0);
      const double ez = scaled_error(s.ddamping(0, kk), fd(1), pk, 1e-4);
      const double eq = scaled_error(Eigen::VectorXd(s.dq.col(kk)),
                                     Eigen::VectorXd(fd.tail(r.eq.q.size())), pk, 1e-4 * qs);
      // The closed form moves both balls (arms) by symmetry; its derivative to one is half.
      const double ec = scaled_error(s.dfrequency(0, kk), ref.dfrequency[vars[k]], pk, 1e-6 * f0);
      worst_fd = std::max({worst_fd, ef, ez, eq});
      worst_cf = std::max(worst_cf, ec);
      // Measured: 7.9e-8 against the differences (near critical damping, at 12 rad/s), 1.2e-10
      // against the closed form.
      CHECK(ef <= 1e-6);
      CHECK(ez <= 1e-6);
      CHECK(eq <= 1e-6);
      CHECK(ec <= 1e-9);
    }
  }
  WARN("scaled errors: against differences " << worst_fd << ", against the closed form "
                                             << worst_cf);
}

TEST_CASE("governor: one heavier ball makes the equilibrium asymmetric", "[governor]") {
  Workspace ws;
  std::vector<double> p = governor_model().parameters().nominal();
  p[gv::kBallMass1] = 1.2;
  p[gv::kArmLength2] = 0.15;
  const Point r = at(p, 15.0, ws);
  REQUIRE(r.eq.status == Status::ok);
  // The shared collar keeps both link points level (equal offsets), so the arms still agree;
  // the links then carry different tensions.
  CHECK(std::abs(r.eq.q(0) - r.eq.q(1)) < 1e-10);
  CHECK(std::abs(r.eq.multipliers(0) - r.eq.multipliers(1)) > 1e-3);
  const gv::Point ref = gv::solve(closed_params(p), 15.0);
  CHECK(rel_err(r.eq.q(0), ref.phi) < 1e-8);
  CHECK(rel_err(r.modal.modes[0].frequency, ref.frequency) < 1e-8);
  const auto t = gv::arm_link_tensions(closed_params(p), 15.0, ref.phi);
  const double weight = (p[gv::kBallMass1] + p[gv::kBallMass2] + p[gv::kCollarMass]) * p[gv::kG];
  CHECK(std::abs(r.eq.multipliers(0) - t[0]) <= 1e-8 * std::max(std::abs(t[0]), weight));
  CHECK(std::abs(r.eq.multipliers(1) - t[1]) <= 1e-8 * std::max(std::abs(t[1]), weight));
}

TEST_CASE("governor: the automatic choice of independent coordinate gives the same modes",
          "[governor]") {
  Workspace ws;
  const auto p = governor_model().parameters().nominal();
  const Point r = at(p, 12.0, ws);
  const Reduction automatic = reduce(r.eq.tangent.A, 3);
  REQUIRE(automatic.valid);
  REQUIRE(automatic.independent.size() == 1);
  Equilibrium other = r.eq;
  other.reduction = automatic;
  const ModalResult m = modal_analysis(linearise(other));
  CHECK(std::abs(m.modes[0].eigenvalue - r.modal.modes[0].eigenvalue) <
        1e-10 * std::abs(r.modal.modes[0].eigenvalue));
  // A preferred split with a singular A_u falls back to pivoted QR.
  const Reduction fallback = reduce(Eigen::MatrixXd::Identity(2, 3), 3, {0});
  CHECK(fallback.valid);
  CHECK(fallback.independent == std::vector<int>{2});
}

TEST_CASE("governor: past critical damping the mode is overdamped, with no frequency",
          "[governor]") {
  Workspace ws;
  std::vector<double> p = governor_model().parameters().nominal();
  p[gv::kC] = 2000.0;
  const Point r = at(p, 12.0, ws);
  REQUIRE(r.eq.status == Status::ok);
  REQUIRE(r.modal.modes.size() == 1);
  CHECK(r.modal.modes[0].status == Status::overdamped);
  CHECK(r.modal.modes[0].frequency == 0.0);
  const gv::Point ref = gv::solve(closed_params(p), 12.0);
  CHECK(ref.overdamped);
  CHECK(rel_err(r.modal.modes[0].eigenvalue.real(), ref.lambda.real()) < 1e-8);
  const double partner = (-ref.C - std::sqrt(ref.C * ref.C - 4.0 * ref.M * ref.K)) / (2.0 * ref.M);
  CHECK(rel_err(r.modal.modes[0].partner.real(), partner) < 1e-8);
  CHECK(rel_err(r.modal.modes[0].natural_frequency, std::sqrt(ref.K / ref.M)) < 1e-8);
  CHECK(rel_err(r.modal.modes[0].damping_ratio, ref.C / (2.0 * std::sqrt(ref.K * ref.M))) < 1e-8);
  const auto fo = first_order_moment(r.modal.modes[0].frequency, Eigen::VectorXd::Zero(1),
                                     Eigen::MatrixXd::Identity(1, 1), r.modal.modes[0].status);
  CHECK(fo.status == Status::overdamped);
}

TEST_CASE("governor: Monte Carlo agrees with first order away from critical damping",
          "[governor][slow]") {
  const Model& model = governor_model();
  const auto p = model.parameters().nominal();
  // Away from critical damping (10-15 rad/s) and from rest, where k sits close to the pitchfork
  // at which the hanging pose takes over and first order is visibly off.
  const std::vector<double> speeds{20.0, 25.0, 30.0};
  const std::vector<int> modes{0};
  ToleranceCase c;
  c.tolerances = {{gv::kK, 30.0, Distribution::normal},
                  {gv::kBallMass1, 0.03, Distribution::normal},
                  {gv::kBallMass2, 0.03, Distribution::normal}};
  c.correlations = {{1, 2, 1.0}};
  MonteCarloOptions o;
  o.samples = 2000;
  const MonteCarloResult mc = monte_carlo(model, p, speeds, modes, c, o);
  Workspace ws;
  const std::vector<std::size_t> vars{gv::kK, gv::kBallMass1, gv::kBallMass2};
  for (std::size_t i = 0; i < speeds.size(); ++i) {
    const Point r = at(p, speeds[i], ws);
    const Sensitivity s = sensitivities(model, ws, p, speeds[i], r.eq, r.lin, r.modal, vars);
    const double sd = propagate(s.dfrequency.row(0).transpose(), covariance(c));
    const MonteCarloPoint& pt = mc.points[i][0];
    INFO("speed " << speeds[i]);
    REQUIRE(pt.status == Status::ok);
    CHECK(std::abs(pt.mean - r.modal.modes[0].frequency) < 4 * pt.mean_se + 0.05 * sd);
    CHECK(std::abs(pt.std - sd) < 4 * pt.std_se + 0.03 * sd);
  }
}

TEST_CASE("governor: a sensitivity asked alone equals its column among all variables",
          "[governor]") {
  // Regression: with a single parameter seeded, constant-only autodiff expressions used to drop
  // derivatives (Eigen cannot make an expression coherent).
  const Model& model = governor_model();
  Workspace ws;
  const auto p = model.parameters().nominal();
  const std::vector<std::size_t> all = model.parameters().design_variables();
  for (double w : {6.0, 12.0}) {
    const Point r = at(p, w, ws);
    const Sensitivity s = sensitivities(model, ws, p, w, r.eq, r.lin, r.modal, all);
    for (std::size_t k = 0; k < all.size(); ++k) {
      const std::vector<std::size_t> one{all[k]};
      const Sensitivity s1 = sensitivities(model, ws, p, w, r.eq, r.lin, r.modal, one);
      INFO("speed " << w << " variable " << model.parameters()[all[k]].name);
      CHECK(std::abs(s1.dfrequency(0, 0) - s.dfrequency(0, static_cast<Eigen::Index>(k))) <=
            1e-12 * (1.0 + std::abs(s.dfrequency(0, static_cast<Eigen::Index>(k)))));
      CHECK((s1.dq.col(0) - s.dq.col(static_cast<Eigen::Index>(k))).norm() <=
            1e-12 * (1.0 + s.dq.col(static_cast<Eigen::Index>(k)).norm()));
    }
  }
}

TEST_CASE("governor: the reduced tangent of a Monte Carlo sample gives the full tangent's modes",
          "[governor]") {
  // C R and M R seeded along the reduction's columns against R^T C R and R^T M R from the full
  // matrices: the same numbers up to the order of the sums, so 1e-13, not bit for bit.
  const Model& model = governor_model();
  Workspace ws;
  std::vector<double> p = model.parameters().nominal();
  p[gv::kBallMass2] *= 1.2;  // asymmetric: a general R
  const Point full = at(p, 12.0, ws);
  REQUIRE(full.eq.status == Status::ok);
  EquilibriumOptions opt;
  opt.reduced_tangent = true;
  const Equilibrium eq =
      solve_equilibrium(model, ws, p, 12.0, full.eq.q, opt, &full.eq.tangent, &full.eq.multipliers);
  REQUIRE(eq.status == Status::ok);
  CHECK(eq.tangent.C.size() == 0);
  CHECK(eq.tangent.M.size() == 0);
  REQUIRE(eq.tangent.MR.cols() == 1);
  CHECK(rel_err(eq.tangent.MR, full.eq.tangent.M * full.eq.reduction.R) <= 1e-13);
  CHECK(rel_err(eq.tangent.CR, full.eq.tangent.C * full.eq.reduction.R) <= 1e-13);
  CHECK(rel_err(eq.tangent.K, full.eq.tangent.K) <= 1e-13);
  const Linearisation lin = linearise(eq);
  CHECK(rel_err(lin.M, full.lin.M) <= 1e-13);
  CHECK(rel_err(lin.C, full.lin.C) <= 1e-13);
  const ModalResult modal = modal_analysis(lin);
  REQUIRE(modal.modes.size() == full.modal.modes.size());
  for (std::size_t j = 0; j < modal.modes.size(); ++j)
    CHECK(std::abs(modal.modes[j].eigenvalue - full.modal.modes[j].eigenvalue) <=
          1e-12 * std::abs(full.modal.modes[j].eigenvalue));
  // Sensitivities of such an equilibrium evaluate the full tangent for themselves.
  const std::vector<std::size_t> vars = model.parameters().design_variables();
  const Sensitivity a = sensitivities(model, ws, p, 12.0, eq, lin, modal, vars);
  const Sensitivity b = sensitivities(model, ws, p, 12.0, full.eq, full.lin, full.modal, vars);
  REQUIRE(a.status == Status::ok);
  CHECK(rel_err(a.dfrequency, b.dfrequency) <= 1e-10);
  // And a whole Monte Carlo sample's path against the nominal path's frequencies.
  const std::vector<double> speeds{0.0, 5.0, 10.0, 12.0, 20.0, 30.0};
  const std::vector<int> modes{0};
  std::vector<double> f(speeds.size()), z(speeds.size());
  REQUIRE(evaluate_sample(model, ws, p, speeds, modes, {}, f, z));
  const std::vector<Equilibrium> path = follow_equilibrium(model, ws, p, speeds);
  for (std::size_t i = 0; i < speeds.size(); ++i) {
    CAPTURE(speeds[i]);
    const ModalResult m = modal_analysis(linearise(path[i]));
    REQUIRE(m.status == Status::ok);
    CHECK(std::abs(f[i] - m.modes[0].frequency) <= 1e-12 * std::max(1.0, m.modes[0].frequency));
    CHECK(std::abs(z[i] - m.modes[0].damping_ratio) <= 1e-12);
  }
}
