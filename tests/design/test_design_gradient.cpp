// Exact design gradients against central differences of the whole pipeline (evaluate_design:
// the path from rest, equilibria, modes, sensitivities, stds) at seeded random designs inside
// the box and at its edges, for both plugins and the rotating chain, nominal values and
// tolerances, every objective and constraint kind and the validity rows.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "spinvar/design/design_evaluation.hpp"
#include "spinvar/model/plugin.hpp"
#include "support/support.hpp"

namespace spinvar::test {
namespace {

Tolerance relative(std::size_t param, double r, double value) {
  Tolerance t;
  t.parameter = param;
  t.relative = r;
  t.half_width = r * std::fabs(value);
  return t;
}

Tolerance absolute(std::size_t param, double half_width) {
  Tolerance t;
  t.parameter = param;
  t.half_width = half_width;
  t.distribution = Distribution::uniform;
  return t;
}

ConstraintSpec constraint(QuantityKind q, std::vector<double> speeds, int mode = 0) {
  ConstraintSpec c;
  c.quantity = q;
  c.mode = mode;
  c.speeds = std::move(speeds);
  c.min = 1e-3;
  c.max = 1e3;
  return c;
}

// Every differentiated value of an evaluation: the objective, each constraint value, each
// validity entry; and their exact gradients, one row each.
Eigen::VectorXd values_of(const DesignEvaluation& ev) {
  std::vector<double> v{ev.objective};
  for (const ConstraintValue& c : ev.constraints) v.push_back(c.value);
  v.insert(v.end(), ev.validity.begin(), ev.validity.end());
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

Eigen::MatrixXd gradients_of(const DesignEvaluation& ev, Eigen::Index n) {
  Eigen::MatrixXd g(values_of(ev).size(), n);
  Eigen::Index r = 0;
  g.row(r++) = ev.objective_gradient.transpose();
  for (const ConstraintValue& c : ev.constraints) g.row(r++) = c.gradient.transpose();
  for (const Eigen::VectorXd& v : ev.validity_gradient) g.row(r++) = v.transpose();
  return g;
}

// Checks every exact gradient of `pr` at `x` against Richardson-extrapolated central
// differences of evaluate_design, with steps of 1e-3 and 5e-4 of each variable's box width
// (the pipeline is defined past the box, so edges take central differences too). Each row is
// judged in the box's units (d value / d variable times the width), relative to its largest
// entry. Returns false when the design is not analysed (no gradient to check).
bool check_design(const Model& model, const DesignProblem& pr, const std::vector<double>& x,
                  double tolerance) {
  Workspace ws;
  const DesignEvaluation ev = evaluate_design(model, ws, pr, x, true);
  if (!ev.analysed || !std::isfinite(ev.objective)) return false;
  REQUIRE(ev.gradient_status == Status::ok);
  const auto n = static_cast<Eigen::Index>(x.size());
  const Eigen::VectorXd f0 = values_of(ev);
  REQUIRE(f0.allFinite());
  const Eigen::MatrixXd exact = gradients_of(ev, n);
  Eigen::MatrixXd fd(f0.size(), n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const DesignVariable& v = pr.variables[static_cast<std::size_t>(j)];
    const double width = v.upper - v.lower;
    auto central = [&](double h) {
      std::vector<double> a = x, b = x;
      a[static_cast<std::size_t>(j)] += h;
      b[static_cast<std::size_t>(j)] -= h;
      const DesignEvaluation A = evaluate_design(model, ws, pr, a);
      const DesignEvaluation B = evaluate_design(model, ws, pr, b);
      REQUIRE(A.analysed);
      REQUIRE(B.analysed);
      return Eigen::VectorXd((values_of(A) - values_of(B)) / (2 * h));
    };
    const double h = 1e-3 * width;
    fd.col(j) = (4.0 * central(0.5 * h) - central(h)) / 3.0 * width;
  }
  Eigen::MatrixXd scaled = exact;
  for (Eigen::Index j = 0; j < n; ++j) {
    const DesignVariable& v = pr.variables[static_cast<std::size_t>(j)];
    scaled.col(j) *= v.upper - v.lower;
  }
  for (Eigen::Index r = 0; r < f0.size(); ++r) {
    const double size = fd.row(r).cwiseAbs().maxCoeff();
    const double err = (scaled.row(r) - fd.row(r)).cwiseAbs().maxCoeff();
    INFO("row " << r << " (0 objective, then constraints, then validity) exact " << scaled.row(r)
                << " differences " << fd.row(r));
    // A value the design does not move: its exact gradient is zero to rounding.
    CHECK(err <= tolerance * std::max(size, 1e-12 * std::max(1.0, std::fabs(f0(r)))));
  }
  return true;
}

// Seeded random designs: `inside` strictly inside the box, then designs with every variable at
// one of its bounds or at a random point (a corner or an edge each).
std::vector<std::vector<double>> designs(const DesignProblem& pr, int inside, int edges,
                                         std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.05, 0.95);
  std::vector<std::vector<double>> out;
  for (int k = 0; k < inside + edges; ++k) {
    std::vector<double> x;
    for (const DesignVariable& v : pr.variables) {
      double t = u(rng);
      if (k >= inside) {
        const int pick = static_cast<int>(rng() % 3);
        if (pick < 2) t = pick;
      }
      x.push_back(pr.kind == DesignKind::optimise ? v.lower + t * (v.upper - v.lower)
                                                  : v.lower * std::pow(v.upper / v.lower, t));
    }
    out.push_back(x);
  }
  return out;
}

const std::vector<ObjectiveKind> kAnalysed = {ObjectiveKind::std, ObjectiveKind::mean_std,
                                              ObjectiveKind::max_std};

int check_all(const Model& model, DesignProblem pr, const std::vector<ObjectiveKind>& objectives,
              const std::vector<double>& objective_speeds, int inside, int edges,
              std::uint64_t seed) {
  int checked = 0;
  for (ObjectiveKind k : objectives) {
    pr.objective.kind = k;
    pr.objective.speeds = k == ObjectiveKind::std ? std::vector<double>{objective_speeds.front()}
                          : objective_needs_analysis(k) ? objective_speeds
                                                        : std::vector<double>{};
    for (const auto& x : designs(pr, inside, edges, seed)) {
      INFO("objective " << to_string(k) << " at design "
                        << Eigen::Map<const Eigen::VectorXd>(x.data(),
                                                             static_cast<Eigen::Index>(x.size()))
                               .transpose());
      if (check_design(model, pr, x, 1e-6)) ++checked;
    }
  }
  return checked;
}

}  // namespace

TEST_CASE("design gradients: the governor's nominal values, every quantity", "[design_gradient]") {
  const Model& model = governor_model();
  const ParameterSet& ps = model.parameters();
  DesignProblem pr;
  pr.parameters = ps.nominal();
  // Relative tolerances on two design variables (their covariance moves with them), absolute
  // ones elsewhere, and a correlation between the balls.
  pr.tolerances.tolerances = {relative(ps.index("k"), 0.06, pr.parameters[ps.index("k")]),
                              relative(ps.index("c"), 0.06, pr.parameters[ps.index("c")]),
                              relative(ps.index("ball_mass_1"), 0.06, 1.0),
                              relative(ps.index("ball_mass_2"), 0.06, 1.0),
                              absolute(ps.index("arm_length_2"), 0.004)};
  pr.tolerances.correlations = {{2, 3, 0.5}};
  pr.variables = {{ps.index("k"), 500, 2000, 1, 0},
                  {ps.index("c"), 200, 320, 1, 0},
                  {ps.index("free_length"), 0.12, 0.18, 1, 0}};
  pr.constraints = {constraint(QuantityKind::frequency, {9, 11}),
                    constraint(QuantityKind::natural_frequency, {10}),
                    constraint(QuantityKind::damping_ratio, {12}),
                    constraint(QuantityKind::std, {13})};
  pr.continuation_step = 1.0;
  std::vector<ObjectiveKind> all = kAnalysed;
  all.push_back(ObjectiveKind::change);
  CHECK(check_all(model, pr, all, {10, 11.5, 13}, 3, 2, 7) >= 16);
}

TEST_CASE("design gradients: the double pendulum's nominal values and its tolerances",
          "[design_gradient]") {
  const Model& model = pendulum_model();
  // m1, m2, L1, L2, g.
  const std::vector<double> p = model.parameters().nominal();
  DesignProblem pr;
  pr.parameters = p;
  pr.tolerances.tolerances = {relative(2, 0.05, p[2]), relative(3, 0.05, p[3]), absolute(0, 0.05)};
  pr.tolerances.correlations = {{0, 1, -0.4}};
  pr.constraints = {constraint(QuantityKind::frequency, {1.5}),
                    constraint(QuantityKind::std, {1.5, 5.0}),
                    constraint(QuantityKind::natural_frequency, {5.0}, 1)};
  SECTION("optimise: L2 and m2, on both sides of the bifurcation") {
    pr.variables = {{3, 0.6, 1.6, 1, 0}, {1, 1.0, 6.0, 1, 0}};
    std::vector<ObjectiveKind> all = kAnalysed;
    all.push_back(ObjectiveKind::change);
    CHECK(check_all(model, pr, all, {1.5, 5.0}, 3, 2, 11) >= 16);
  }
  SECTION("allocate: the relative tolerances of L1 and L2") {
    pr.kind = DesignKind::allocate;
    pr.variables = {{2, 0.005, 0.2, 1, 0}, {3, 0.005, 0.2, 2, 1}};
    std::vector<ObjectiveKind> all = kAnalysed;
    all.push_back(ObjectiveKind::cost);
    CHECK(check_all(model, pr, all, {1.5, 5.0}, 3, 2, 13) >= 16);
  }
}

TEST_CASE("design gradients: a damped rotating chain of three links", "[design_gradient]") {
  const Model model(
      PluginRegistry({std::string(SPINVAR_BINARY_DIR) + "/plugins"}).load("rotating_chain"),
      OptionValues{{"links", 3}, {"pin_springs", 1}});
  const ParameterSet& ps = model.parameters();
  DesignProblem pr;
  pr.parameters = ps.nominal();
  pr.tolerances.tolerances = {
      relative(ps.index("length_1"), 0.05, pr.parameters[ps.index("length_1")]),
      relative(ps.index("mass_2"), 0.05, pr.parameters[ps.index("mass_2")]),
      absolute(ps.index("pin_damping_2"), 0.004)};
  pr.variables = {{ps.index("mass_2"), 0.6, 1.6, 1, 0},
                  {ps.index("length_3"), 0.3, 0.7, 1, 0},
                  {ps.index("pin_stiffness_1"), 1.0, 4.0, 1, 0}};
  pr.constraints = {constraint(QuantityKind::damping_ratio, {3.0}),
                    constraint(QuantityKind::std, {5.0}, 1)};
  CHECK(check_all(model, pr, kAnalysed, {3.0, 5.0}, 2, 2, 17) >= 10);
}

}  // namespace spinvar::test
