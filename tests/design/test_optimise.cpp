// The optimisation layer: known optima for every algorithm family, gradients against exact
// ones from an independent closed form and against differences of the analysis, re-evaluated
// optima, thread independence, and bad options.
#include <catch2/catch.hpp>
#include <cmath>
#include <map>

#include "plugins/double_pendulum/closed_form.hpp"
#include "plugins/governor/closed_form.hpp"
#include "spinvar/common/errors.hpp"
#include "spinvar/design/optimise.hpp"
#include "spinvar/model/plugin.hpp"
#include "spinvar/run/design_run.hpp"
#include "spinvar/study/design_study.hpp"
#include "support/governor_rule.hpp"
#include "support/scratch.hpp"
#include "support/support.hpp"

namespace spinvar::test {
using spinvar::test::governor_model;

namespace {

namespace dp = double_pendulum;
namespace json = boost::json;

// Parameter order of the double pendulum plugin (as its closed form): m1, m2, L1, L2, g.
constexpr std::size_t kM1 = 0, kM2 = 1, kL1 = 2, kL2 = 3;

Tolerance relative(std::size_t param, double r, double value) {
  Tolerance t;
  t.parameter = param;
  t.relative = r;
  t.half_width = r * value;
  return t;
}

// Allocation of relative tolerances on L1, L2, m1, m2 so that the std of mode 1 at one speed is
// at most s. With g_i = d omega / d b_i from the closed form, std^2 = sum a_i T_i^2 with
// a_i = (g_i b_i / 3)^2; the least sum w_i / T_i on that ellipsoid (Lagrange) is
// T_i = kappa (w_i / a_i)^(1/3), kappa = s / sqrt(sum a_i^(1/3) w_i^(2/3)).
struct Allocation {
  DesignProblem problem;
  std::vector<double> optimum;
  double cost = 0.0;
};

Allocation allocation_problem(double speed, double s, const std::string& algorithm) {
  const std::vector<double> p = pendulum_model().parameters().nominal();
  Allocation a;
  DesignProblem& pr = a.problem;
  pr.kind = DesignKind::allocate;
  pr.parameters = p;
  const std::size_t params[] = {kL1, kL2, kM1, kM2};
  const double weights[] = {1, 1, 2, 2};
  for (std::size_t i = 0; i < 4; ++i) {
    pr.tolerances.tolerances.push_back(relative(params[i], 0.05, p[params[i]]));
    pr.variables.push_back({params[i], 1e-3, 0.6, weights[i], i});
  }
  pr.objective.kind = ObjectiveKind::cost;
  ConstraintSpec c;
  c.quantity = QuantityKind::std;
  c.speeds = {speed};
  c.max = s;
  pr.constraints.push_back(c);
  pr.optimiser.algorithm = algorithm;
  pr.optimiser.max_evaluations = 3000;
  pr.optimiser.xtol_rel = 1e-10;

  const dp::Point cf = dp::solve(dp_params(p), speed);
  double sum = 0.0;
  std::vector<double> ai;
  for (std::size_t i = 0; i < 4; ++i) {
    const double g = cf.domega(0, static_cast<int>(params[i]));
    ai.push_back(std::pow(g * p[params[i]] / 3.0, 2));
    sum += std::cbrt(ai[i]) * std::pow(weights[i], 2.0 / 3.0);
  }
  const double kappa = s / std::sqrt(sum);
  for (std::size_t i = 0; i < 4; ++i) {
    a.optimum.push_back(kappa * std::cbrt(weights[i] / ai[i]));
    a.cost += weights[i] / a.optimum[i];
  }
  return a;
}

// Forward-mode number with two directions and their mixed second derivative: exact second
// derivatives of the closed form below, independent of the framework's autodiff.
struct HD {
  double v = 0, a = 0, b = 0, ab = 0;
};
HD operator+(HD x, HD y) { return {x.v + y.v, x.a + y.a, x.b + y.b, x.ab + y.ab}; }
HD operator-(HD x, HD y) { return {x.v - y.v, x.a - y.a, x.b - y.b, x.ab - y.ab}; }
HD operator*(HD x, HD y) {
  return {x.v * y.v, x.a * y.v + x.v * y.a, x.b * y.v + x.v * y.b,
          x.ab * y.v + x.a * y.b + x.b * y.a + x.v * y.ab};
}
HD operator*(double k, HD x) { return {k * x.v, k * x.a, k * x.b, k * x.ab}; }
HD inv(HD x) {
  const double f = 1 / x.v, f1 = -f * f, f2 = 2 * f * f * f;
  return {f, f1 * x.a, f1 * x.b, f1 * x.ab + f2 * x.a * x.b};
}
HD operator/(HD x, HD y) { return x * inv(y); }
HD sqrt(HD x) {
  const double f = std::sqrt(x.v), f1 = 0.5 / f, f2 = -0.25 / (f * x.v);
  return {f, f1 * x.a, f1 * x.b, f1 * x.ab + f2 * x.a * x.b};
}

// The lower natural frequency of the double pendulum hanging straight down (below its critical
// speed), from det(K - w^2 M) = 0 with M, K of the vertical pose written out by hand.
HD omega1(HD m1, HD m2, HD L1, HD L2, double W, double g) {
  const HD M11 = (HD{1.0 / 3} * m1 + m2) * L1 * L1, M12 = 0.5 * (m2 * L1 * L2),
           M22 = (1.0 / 3) * (m2 * L2 * L2);
  const HD K11 = g * ((0.5 * m1 + m2) * L1) - (W * W) * M11, K12 = -(W * W) * M12,
           K22 = (0.5 * g) * (m2 * L2) - (W * W) * M22;
  const HD a = M11 * M22 - M12 * M12, b = M11 * K22 + M22 * K11 - 2.0 * (M12 * K12),
           c = K11 * K22 - K12 * K12;
  return sqrt((b - sqrt(b * b - 4.0 * (a * c))) / (2.0 * a));
}

// d omega / d x and d2 omega / dx dy at p (indices into m1, m2, L1, L2).
std::pair<double, double> omega_derivs(const std::vector<double>& p, std::size_t x, std::size_t y,
                                       double W) {
  HD v[4];
  for (std::size_t i = 0; i < 4; ++i) v[i] = {p[i], i == x ? 1.0 : 0.0, i == y ? 1.0 : 0.0, 0};
  const HD w = omega1(v[0], v[1], v[2], v[3], W, p[4]);
  return {w.a, w.ab};
}

}  // namespace

TEST_CASE("allocation: every constrained algorithm family finds the Lagrange optimum",
          "[optimise][slow]") {
  for (const std::string alg : {"LD_SLSQP", "LD_MMA", "LD_CCSAQ", "LN_COBYLA", "GN_ISRES"}) {
    INFO(alg);
    const bool global = alg == "GN_ISRES";
    // The global pass needs thousands of analyses: below the critical speed they are cheap.
    const double speed = global ? 2.0 : 5.0, s = global ? 0.004 : 0.004;
    Allocation a = allocation_problem(speed, s, alg);
    if (global) a.problem.continuation_step = 2.0;
    for (std::size_t i = 0; i < 4; ++i) {
      REQUIRE(a.optimum[i] > a.problem.variables[i].lower);
      REQUIRE(a.optimum[i] < a.problem.variables[i].upper);
    }
    a.problem.optimiser.starts = 1;
    if (global) a.problem.optimiser.max_evaluations = 8000;
    const DesignResult r = optimise_design(pendulum_model(), a.problem, {2, {}});
    CHECK(r.optimum.feasible);
    const double tol = global ? 3e-2 : 1e-5;
    CHECK(std::abs(r.optimum.objective - a.cost) <= tol * a.cost);
    if (!global)
      for (std::size_t i = 0; i < 4; ++i)
        CHECK(std::abs(r.optimum.design[i] - a.optimum[i]) <= 1e-3 * a.optimum[i]);
  }
}

TEST_CASE("bounds only: BOBYQA, DIRECT and SLSQP find a closed form's interior minimum",
          "[optimise]") {
  // std of mode 1 at 1.5 rad/s from a 6 % tolerance on L1, moving m2: an interior minimum.
  const double W = 1.5;
  std::vector<double> p = pendulum_model().parameters().nominal();
  auto reference = [&](double m2) {
    std::vector<double> q = p;
    q[kM2] = m2;
    return std::abs(omega_derivs(q, kL1, kL1, W).first) * 0.06 * q[kL1] / 3.0;
  };
  // Golden section on the closed form.
  double lo = 0.5, hi = 30.0;
  const double r = (std::sqrt(5.0) - 1) / 2;
  double x1 = hi - r * (hi - lo), x2 = lo + r * (hi - lo);
  while (hi - lo > 1e-9) {
    if (reference(x1) < reference(x2)) {
      hi = x2;
      x2 = x1;
      x1 = hi - r * (hi - lo);
    } else {
      lo = x1;
      x1 = x2;
      x2 = lo + r * (hi - lo);
    }
  }
  const double m2_star = 0.5 * (lo + hi), f_star = reference(m2_star);
  REQUIRE(m2_star > 1.0);
  REQUIRE(m2_star < 25.0);
  REQUIRE(reference(0.5) > f_star * (1 + 1e-4));
  REQUIRE(reference(30.0) > f_star * (1 + 1e-6));

  for (const std::string alg : {"LN_BOBYQA", "GN_DIRECT_L", "LD_SLSQP", "LN_COBYLA"}) {
    INFO(alg);
    DesignProblem pr;
    pr.parameters = p;
    pr.tolerances.tolerances.push_back(relative(kL1, 0.06, p[kL1]));
    pr.variables.push_back({kM2, 0.5, 30.0, 1.0, 0});
    pr.objective = {ObjectiveKind::std, 0, {W}};
    pr.optimiser.algorithm = alg;
    pr.optimiser.max_evaluations = 400;
    pr.optimiser.xtol_rel = 1e-10;
    pr.optimiser.starts = 2;
    const DesignResult res = optimise_design(pendulum_model(), pr, {2, {}});
    CHECK(res.optimum.feasible);
    CHECK(std::abs(res.optimum.objective - f_star) <= 1e-7 * f_star);
    CHECK(std::abs(res.optimum.design[0] - m2_star) <= 0.05 * m2_star);
  }
}

TEST_CASE("the std gradient, exact and by differences, matches the closed form's", "[optimise]") {
  // Design L2 and m2; relative 6 % tolerances on L1 and L2 (so T(L2) moves with L2).
  const double W = 1.5, rr = 0.06;
  std::vector<double> p = pendulum_model().parameters().nominal();
  p[kL2] = 0.8;
  p[kM2] = 2.0;
  DesignProblem pr;
  pr.parameters = p;
  pr.tolerances.tolerances = {relative(kL1, rr, p[kL1]), relative(kL2, rr, p[kL2])};
  pr.variables = {{kL2, 0.5, 2.0, 1.0, 0}, {kM2, 1.0, 10.0, 1.0, 0}};
  pr.objective = {ObjectiveKind::std, 0, {W}};

  // Exact: std^2 = (r L1 w_L1 / 3)^2 + (r L2 w_L2 / 3)^2.
  const auto [w1, w12] = omega_derivs(p, kL1, kL2, W);
  const auto [w2, w22] = omega_derivs(p, kL2, kL2, W);
  const auto [w1_, w1m] = omega_derivs(p, kL1, kM2, W);
  const auto [w2_, w2m] = omega_derivs(p, kL2, kM2, W);
  const double s1 = rr * p[kL1] / 3, s2 = rr * p[kL2] / 3;
  const double std = std::hypot(s1 * w1, s2 * w2);
  const double dL2 =
      (s1 * s1 * w1 * w12 + (rr / 3) * (rr / 3) * (p[kL2] * w2 * w2) + s2 * s2 * w2 * w22) / std;
  const double dm2 = (s1 * s1 * w1 * w1m + s2 * s2 * w2 * w2m) / std;

  Workspace ws;
  const std::vector<double> unit = {(p[kL2] - 0.5) / 1.5, (p[kM2] - 1.0) / 9.0};
  for (GradientSource g : {GradientSource::exact, GradientSource::differences}) {
    INFO(to_string(g));
    pr.optimiser.gradients = g;
    const ScaledPoint sp = evaluate_scaled(pendulum_model(), ws, pr, unit, true, 1.0);
    REQUIRE(sp.ok);
    CHECK(sp.exact == (g == GradientSource::exact));
    CHECK(std::abs(sp.objective - std) <= 1e-9 * std);
    const double tol = g == GradientSource::exact ? 1e-9 : 1e-6;
    CHECK(std::abs(sp.objective_gradient(0) / 1.5 - dL2) <= tol * std::abs(dL2));
    CHECK(std::abs(sp.objective_gradient(1) / 9.0 - dm2) <= tol * std::abs(dm2));
  }
}

TEST_CASE("exact gradients of every objective and constraint against differences of the analysis",
          "[optimise]") {
  const Model& model = governor_model();
  const ParameterSet& ps = model.parameters();
  DesignProblem pr;
  pr.parameters = ps.nominal();
  pr.parameters[ps.index("c")] = 250.0;  // well damped but oscillating across the band
  for (const char* n : {"k", "c", "ball_mass_1", "arm_length_2"})
    pr.tolerances.tolerances.push_back(relative(ps.index(n), 0.06, pr.parameters[ps.index(n)]));
  pr.variables = {{ps.index("k"), 500, 2000, 1, 0},
                  {ps.index("c"), 200, 600, 1, 0},
                  {ps.index("free_length"), 0.12, 0.18, 1, 0}};
  auto constraint = [](QuantityKind q, std::vector<double> speeds) {
    ConstraintSpec c;
    c.quantity = q;
    c.speeds = std::move(speeds);
    c.min = 0.01;
    c.max = 100.0;
    return c;
  };
  pr.constraints = {constraint(QuantityKind::frequency, {9, 11}),
                    constraint(QuantityKind::natural_frequency, {10}),
                    constraint(QuantityKind::damping_ratio, {12}),
                    constraint(QuantityKind::std, {13})};
  ConstraintSpec within = constraint(QuantityKind::natural_frequency, {8});
  within.min.reset();
  within.max.reset();
  within.within = 0.1;
  pr.constraints.push_back(within);
  Workspace ws;
  resolve_bands(model, ws, pr);
  // Interior and at a box edge (one-sided differences there).
  const std::vector<std::vector<double>> points = {{0.35, 0.2, 0.55}, {0.35, 0.0, 1.0}};
  for (ObjectiveKind k : {ObjectiveKind::max_std, ObjectiveKind::mean_std, ObjectiveKind::std,
                          ObjectiveKind::change}) {
    pr.objective.kind = k;
    pr.objective.speeds = k == ObjectiveKind::std      ? std::vector<double>{11.0}
                          : k == ObjectiveKind::change ? std::vector<double>{}
                                                       : std::vector<double>{10, 11.5, 13};
    for (const auto& u : points) {
      INFO("objective " << to_string(k) << " at u = " << u[0] << ", " << u[1] << ", " << u[2]);
      const ScaledPoint sp = evaluate_scaled(model, ws, pr, u, true, 1.0);
      REQUIRE(sp.ok);
      CHECK(sp.exact);  // the default: one analysis, no differences
      CHECK(sp.analyses == 1);
      for (std::size_t j = 0; j < 3; ++j) {
        // A wider, centred or inward stencil than the evaluator's own.
        const double h = 2e-4;
        std::vector<double> a = u, b = u;
        const double ha = std::min(h, 1.0 - u[j]), hb = std::min(h, u[j]);
        a[j] += ha;
        b[j] -= hb;
        double fd_obj;
        Eigen::VectorXd fd_c;
        if (ha > 0 && hb > 0) {
          const ScaledPoint A = evaluate_scaled(model, ws, pr, a, false, 1.0);
          const ScaledPoint B = evaluate_scaled(model, ws, pr, b, false, 1.0);
          fd_obj = (A.objective - B.objective) / (ha + hb);
          fd_c = (A.constraints - B.constraints) / (ha + hb);
        } else {  // second-order one-sided, inward, with a smaller step (its error is larger)
          const double s = ha > 0 ? 1.0 : -1.0, h = 4e-5;
          std::vector<double> a2 = u;
          a[j] = u[j] + s * h;
          a2[j] = u[j] + 2 * s * h;
          const ScaledPoint A = evaluate_scaled(model, ws, pr, a, false, 1.0);
          const ScaledPoint A2 = evaluate_scaled(model, ws, pr, a2, false, 1.0);
          fd_obj = s * (-3 * sp.objective + 4 * A.objective - A2.objective) / (2 * h);
          fd_c = s * (-3 * sp.constraints + 4 * A.constraints - A2.constraints) / (2 * h);
        }
        const auto jj = static_cast<Eigen::Index>(j);
        CHECK(std::abs(sp.objective_gradient(jj) - fd_obj) <=
              2e-5 * std::max(1e-3, std::abs(fd_obj)));
        for (Eigen::Index i = 0; i < fd_c.size(); ++i) {
          INFO("constraint row " << i << " variable " << j << " evaluator "
                                 << sp.constraint_gradient(i, jj) << " test " << fd_c(i));
          CHECK(std::abs(sp.constraint_gradient(i, jj) - fd_c(i)) <=
                2e-5 * std::max(1e-3, std::abs(fd_c(i))));
        }
      }
    }
  }
}

TEST_CASE("an allocation optimum holds when re-evaluated by the closed form, for 1 and 2 threads",
          "[optimise][parallel]") {
  Allocation a = allocation_problem(4.0, 0.01, "LD_SLSQP");
  a.problem.constraints[0].speeds = {3.5, 4.0, 4.5, 5.0, 6.0};
  a.problem.optimiser.starts = 3;
  const DesignResult r1 = optimise_design(pendulum_model(), a.problem, {1, {}});
  const DesignResult r2 = optimise_design(pendulum_model(), a.problem, {2, {}});
  REQUIRE(r1.optimum.feasible);
  CHECK(r1.optimum.design == r2.optimum.design);
  CHECK(r1.optimum.objective == r2.optimum.objective);
  CHECK(r1.evaluations == r2.evaluations);
  // The closed form's sensitivities with the optimum's tolerances: every speed within bound,
  // the tightest one active.
  const std::vector<double> p = pendulum_model().parameters().nominal();
  double tightest = 0.0;
  for (double w : a.problem.constraints[0].speeds) {
    const dp::Point cf = dp::solve(dp_params(p), w);
    double var = 0.0;
    for (const Tolerance& t : r1.optimum.tolerances.tolerances) {
      const double g = cf.domega(0, static_cast<int>(t.parameter));
      var += std::pow(g * t.half_width / 3.0, 2);
    }
    CHECK(std::sqrt(var) <= 0.01 * (1 + 1e-6));
    tightest = std::max(tightest, std::sqrt(var));
  }
  CHECK(tightest >= 0.01 * (1 - 1e-5));
}

TEST_CASE("a design that fails the analysis is infeasible with finite values", "[optimise]") {
  // Governor with very heavy damping: the mode is overdamped at 12 rad/s, so a damped
  // frequency and its std do not exist there.
  const Model& model = governor_model();
  const ParameterSet& ps = model.parameters();
  DesignProblem pr;
  pr.parameters = ps.nominal();
  pr.tolerances.tolerances.push_back(relative(ps.index("k"), 0.06, 1000.0));
  pr.variables = {{ps.index("c"), 100, 5000, 1, 0}};
  pr.objective = {ObjectiveKind::max_std, 0, {12.0}};
  Workspace ws;
  const DesignEvaluation ev = evaluate_design(model, ws, pr, std::vector<double>{5000.0});
  CHECK_FALSE(ev.feasible);
  CHECK_FALSE(ev.analysed);
  CHECK(ev.status == Status::overdamped);
  const ScaledPoint sp = evaluate_scaled(model, ws, pr, std::vector<double>{1.0}, true, 1.0);
  CHECK_FALSE(sp.ok);
  CHECK(std::isfinite(sp.objective));
  CHECK(sp.objective_gradient.allFinite());
  // The nominal design with 6 % on k, c, the balls and the arms sits near critical damping at
  // 11 rad/s: flagged for that cause, values present, infeasible.
  for (const char* n : {"c", "ball_mass_1", "ball_mass_2", "arm_length_1", "arm_length_2"})
    pr.tolerances.tolerances.push_back(relative(ps.index(n), 0.06, pr.parameters[ps.index(n)]));
  pr.objective.speeds = {11.0};
  const DesignEvaluation near = evaluate_design(model, ws, pr, std::vector<double>{400.0});
  CHECK(near.status == Status::near_critical_damping);
  CHECK(near.analysed);
  CHECK_FALSE(near.feasible);
  CHECK(std::isfinite(near.objective));
  REQUIRE(near.validity.size() == 1);
  // The validity row is the rule's excess less 1: from the closed form's derivatives, where
  // critical damping is nearer than zero natural frequency.
  const governor::Params cp = governor::Params::nominal();
  const governor::Point pt = governor::solve(cp, 11.0);
  REQUIRE(pt.stable);
  REQUIRE_FALSE(pt.overdamped);
  std::vector<std::pair<int, double>> sigmas;
  for (const Tolerance& t : pr.tolerances.tolerances) {
    const int b = static_cast<int>(t.parameter);
    REQUIRE(governor::kParamNames[b] == ps[t.parameter].name);
    sigmas.push_back({b, t.relative * cp[b] / 3.0});
  }
  const GovernorSpread gs = governor_spread(pt, sigmas);
  INFO("closed form: 3 sigma / omega " << 3 * gs.frequency_std / gs.frequency << ", 3 sigma / "
                                       << "(1 - zeta) " << 3 * gs.damping_std / (1 - gs.damping));
  REQUIRE(gs.excess > 1.0);
  CHECK(gs.damping_std / (1 - gs.damping) > gs.natural_std / gs.natural);
  CHECK(std::abs(near.validity[0] - (gs.excess - 1.0)) <= 1e-9 * gs.excess);
}

TEST_CASE("peak std speed: the grid's largest refined by Brent", "[optimise]") {
  // Governor, k toleranced: the std peaks near critical damping, between 10 and 15 rad/s.
  const Model& model = governor_model();
  const ParameterSet& ps = model.parameters();
  const std::vector<double> p = ps.nominal();
  ToleranceCase c;
  c.tolerances.push_back(relative(ps.index("k"), 0.03, 1000.0));
  std::vector<double> grid;
  for (int i = 0; i <= 26; ++i) grid.push_back(4.0 + i);
  Workspace ws;
  const Peak pk = find_peak_std(model, ws, p, c, 0, grid);
  REQUIRE(pk.status == Status::ok);
  CHECK(pk.speed > 4.0);
  CHECK(pk.speed < 30.0);
  CHECK(std::abs(pk.speed - grid[pk.grid_index]) <= 1.0);
  // No speed nearby on a fine profile has a larger std, and the refined value beats the grid.
  std::vector<double> fine;
  for (int i = -50; i <= 50; ++i) fine.push_back(pk.speed + i * 0.01);
  const auto prof = first_order_profile(model, ws, p, c, 0, fine);
  for (const auto& pt : prof) {
    REQUIRE(pt.status == Status::ok);
    CHECK(pt.std <= pk.std * (1 + 1e-9));
  }
  CHECK(pk.std >= pk.grid_std[pk.grid_index]);
}

TEST_CASE("design study files: bad options name the field", "[optimise]") {
  const Scratch dir;
  const PluginRegistry reg({std::string(SPINVAR_BINARY_DIR) + "/plugins"});
  std::shared_ptr<const Model> model;
  const ParametersOf params_of = [&](const std::string& name) {
    model = std::make_shared<const Model>(reg.load(name));
    return model->parameters();
  };
  const json::object base = json::parse(R"({
    "study": "t", "kind": "optimise", "plugin": "governor",
    "case": {"name": "a", "tolerances": {"k": {"relative": 0.06}, "c": {"absolute": 20}}},
    "design": {"k": {"min": 500, "max": 2000}},
    "objective": {"minimise": "max_std", "mode": 1, "speeds": {"from": 10, "to": 14, "count": 3}},
    "constraints": [{"quantity": "damping_ratio", "mode": 1, "speed": 12, "min": 0.5}],
    "optimiser": {"algorithm": "LD_SLSQP"}})")
                                .as_object();
  auto load = [&](const json::object& o) {
    return load_design_study(dir.write_json("s.json", o), params_of);
  };
  REQUIRE_NOTHROW(load(base));
  auto fails = [&](json::object o, const std::string& path, const std::string& words) {
    INFO(json::serialize(o));
    try {
      const DesignStudy s = load(o);
      check_design_study(s, *model);
      FAIL("no error");
    } catch (const InputError& e) {
      CHECK(e.json_path() == path);
      CHECK_THAT(e.what(), Catch::Contains(words));
      CHECK_THAT(e.what(), Catch::Contains("s.json"));
    }
  };
  json::object o = base;
  o["optimiser"].as_object()["algorithm"] = "LD_SLQP";
  fails(o, "optimiser.algorithm", "did you mean 'LD_SLSQP'");
  o = base;
  o["design"].as_object()["k"] = json::parse(R"({"min": 2000, "max": 500})");
  fails(o, "design.k.min", "not below max");
  o = base;
  o["design"].as_object()["k"] = json::parse(R"({"min": 1500, "max": 2000})");
  fails(o, "design.k", "outside its bounds");
  o = base;
  o["constraints"].as_array()[0].as_object()["max"] = 0.4;
  fails(o, "constraints[0].min", "above max");
  o = base;
  o["constraints"] = json::parse(R"([{"quantity": "peak_std_speed", "mode": 1,
      "search": {"from": 9, "to": 11, "count": 5}, "outside": [8, 12], "margin": 1}])");
  o["optimiser"].as_object()["algorithm"] = "LN_COBYLA";
  fails(o, "constraints[0].search", "could never hold");
  o = base;
  o["optimiser"].as_object()["gradients"] = "analytic";
  fails(o, "optimiser.gradients", "\"exact\" or \"differences\"");
  o = base;
  o["optimiser"].as_object()["difference_step"] = 0.5;
  fails(o, "optimiser.difference_step", "(0, 0.1)");
  o = base;
  o["optimiser"].as_object()["gradients"] = "differences";
  REQUIRE_NOTHROW(load(o));
  CHECK(load(o).problem.optimiser.gradients == GradientSource::differences);
  o = base;
  o["objective"].as_object()["mode"] = 2;
  fails(o, "objective.mode", "has 1 mode, got mode 2");
  o = base;
  o["constraints"] = json::parse(R"([{"quantity": "peak_std_speed", "mode": 1,
      "search": {"from": 4, "to": 30, "count": 27}, "outside": [8, 12], "margin": 3}])");
  fails(o, "optimiser.algorithm", "needs gradients");
  o = base;
  o["optimiser"].as_object()["algorithm"] = "LN_BOBYQA";
  fails(o, "optimiser.algorithm", "bounds only");
  o = base;
  o["objective"].as_object()["speeds"] = json::parse(R"({"values": []})");
  fails(o, "objective.speeds.values", "non-empty");

  json::object al = json::parse(R"({
    "study": "t", "kind": "allocate", "plugin": "governor",
    "case": {"name": "a", "tolerances": {"k": {"relative": 0.06}, "c": {"absolute": 20}}},
    "allocate": {"k": {"min": 0.01, "max": 0.2, "weight": 1}},
    "constraints": [{"quantity": "std", "mode": 1, "speed": 12, "max": 0.1}]})")
                        .as_object();
  REQUIRE_NOTHROW(load(al));
  al["allocate"].as_object()["c"] = json::parse(R"({"min": 0.01, "max": 0.2})");
  fails(al, "allocate.c", "absolute");
  al["allocate"].as_object().erase("c");
  al["allocate"].as_object()["k"].as_object()["weight"] = -1;
  fails(al, "allocate.k.weight", "positive");
}

TEST_CASE("a design study end to end: optimum feasible and confirmed by Monte Carlo",
          "[optimise][slow]") {
  const Scratch dir;
  const PluginRegistry reg({std::string(SPINVAR_BINARY_DIR) + "/plugins"});
  std::shared_ptr<const Model> model;
  const ParametersOf params_of = [&](const std::string& name) {
    model = std::make_shared<const Model>(reg.load(name));
    return model->parameters();
  };
  const DesignStudy s = load_design_study(
      std::string(SPINVAR_SOURCE_DIR) + "/studies/double_pendulum_allocation.json", params_of);
  const DesignStudyResult r = run_design_study(*model, s, {2, {}});
  CHECK(r.result.optimum.feasible);
  CHECK(r.check.run);
  CHECK(r.check.agrees);
  CHECK(r.result.optimum.objective < r.result.start.objective);
  // Contributions: shares at each speed sum to 1.
  std::map<std::pair<std::string, double>, double> sums;
  for (const auto& c : r.contributions) sums[{c.case_name, c.speed}] += c.share;
  REQUIRE_FALSE(sums.empty());
  for (const auto& [k, v] : sums) CHECK(std::abs(v - 1.0) < 1e-12);
}

}  // namespace spinvar::test
