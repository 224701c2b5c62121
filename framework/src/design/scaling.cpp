#include "spinvar/design/scaling.hpp"

#include <cmath>

#include "spinvar/design/problem.hpp"

namespace spinvar {
namespace {

using detail::kPenalty;
using detail::kViolated;
using detail::scale_of;

// Objective (scaled) and flattened scaled constraints of one design.
struct Flat {
  bool ok = false;
  double objective = kPenalty;
  Eigen::VectorXd constraints;
};

// Validity rows follow the constraints: one per std speed of the objective and of std
// constraints, one per peak search.
std::size_t validity_rows(const DesignProblem& pr) {
  std::size_t n = objective_needs_analysis(pr.objective.kind) ? pr.objective.speeds.size() : 0;
  for (const ConstraintSpec& c : pr.constraints)
    n += c.quantity == QuantityKind::std              ? c.speeds.size()
         : c.quantity == QuantityKind::peak_std_speed ? 1
                                                      : 0;
  return n;
}

}  // namespace

std::size_t constraint_rows(const DesignProblem& pr) {
  std::size_t n = validity_rows(pr);
  for (const ConstraintSpec& c : pr.constraints) {
    if (c.quantity == QuantityKind::peak_std_speed) {
      n += 1;
      continue;
    }
    const bool lo = c.within ? true : c.min.has_value();
    const bool hi = c.within ? true : c.max.has_value();
    n += c.speeds.size() * ((lo ? 1 : 0) + (hi ? 1 : 0));
  }
  return n;
}

namespace {

double physical(const DesignProblem& pr, const DesignVariable& v, double u) {
  if (pr.kind == DesignKind::allocate) return v.lower * std::pow(v.upper / v.lower, u);
  return v.lower + u * (v.upper - v.lower);
}

double dphysical(const DesignProblem& pr, const DesignVariable& v, double x) {
  if (pr.kind == DesignKind::allocate) return x * std::log(v.upper / v.lower);
  return v.upper - v.lower;
}

double unit_of(const DesignProblem& pr, const DesignVariable& v, double x) {
  if (v.upper <= v.lower) return 0.0;
  if (pr.kind == DesignKind::allocate) return std::log(x / v.lower) / std::log(v.upper / v.lower);
  return (x - v.lower) / (v.upper - v.lower);
}

}  // namespace

std::vector<double> to_physical(const DesignProblem& pr, std::span<const double> u) {
  std::vector<double> x(u.size());
  for (std::size_t i = 0; i < u.size(); ++i) x[i] = physical(pr, pr.variables[i], u[i]);
  return x;
}

std::vector<double> to_unit(const DesignProblem& pr, std::span<const double> x) {
  std::vector<double> u(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) u[i] = unit_of(pr, pr.variables[i], x[i]);
  return u;
}

namespace {

Flat flatten(const DesignEvaluation& ev, const DesignProblem& pr, double objective_scale) {
  Flat f;
  const std::size_t m = constraint_rows(pr);
  f.constraints = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(m), kViolated);
  f.ok = ev.analysed && std::isfinite(ev.objective) && ev.validity.size() == validity_rows(pr);
  if (!f.ok) return f;
  f.objective = ev.objective / objective_scale;
  Eigen::Index r = 0;
  for (const ConstraintValue& cv : ev.constraints)
    for (double g : cv.scaled)
      if (r < f.constraints.size()) f.constraints(r++) = std::isfinite(g) ? g : kViolated;
  for (double g : ev.validity)
    if (r < f.constraints.size()) f.constraints(r++) = g;
  return f;
}

}  // namespace

ScaledPoint evaluate_scaled(const Model& model, Workspace& ws, const DesignProblem& pr,
                            std::span<const double> unit, bool gradient, double objective_scale) {
  const std::size_t n = unit.size();
  const bool exact = gradient && pr.optimiser.gradients == GradientSource::exact;
  auto run = [&](std::span<const double> u) {
    return flatten(evaluate_design(model, ws, pr, to_physical(pr, u)), pr, objective_scale);
  };
  ScaledPoint sp;
  const std::vector<double> x = to_physical(pr, unit);
  const DesignEvaluation ev = evaluate_design(model, ws, pr, x, exact);
  const Flat centre = flatten(ev, pr, objective_scale);
  sp.analyses = 1;
  sp.ok = centre.ok;
  sp.objective = centre.objective;
  sp.constraints = centre.constraints;
  if (!gradient) return sp;
  const auto m = centre.constraints.size();
  sp.objective_gradient = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  sp.constraint_gradient = Eigen::MatrixXd::Zero(m, static_cast<Eigen::Index>(n));
  if (!centre.ok) return sp;
  // d x / d u per variable.
  Eigen::RowVectorXd width(static_cast<Eigen::Index>(n));
  for (std::size_t j = 0; j < n; ++j)
    width(static_cast<Eigen::Index>(j)) = dphysical(pr, pr.variables[j], x[j]);
  if (exact && ev.gradient_status == Status::ok) {
    sp.exact = true;
    sp.objective_gradient = ev.objective_gradient.cwiseProduct(width.transpose()) / objective_scale;
    Eigen::Index r = 0;
    auto row = [&](const Eigen::VectorXd& g, double factor) {
      if (r >= m) return;
      if (g.size() == static_cast<Eigen::Index>(n))
        sp.constraint_gradient.row(r) = factor * g.transpose().cwiseProduct(width);
      ++r;
    };
    for (const ConstraintValue& cv : ev.constraints)
      for (const auto& [bound, upper] : {std::pair{cv.min, false}, std::pair{cv.max, true}})
        if (bound) row(cv.gradient, (upper ? 1.0 : -1.0) / scale_of(*bound));
    for (const Eigen::VectorXd& g : ev.validity_gradient) row(g, 1.0);
    return sp;
  }
  if (exact) sp.differences_reason = ev.gradient_reason;
  const double h = pr.optimiser.difference_step;
  const bool analysed_objective = objective_needs_analysis(pr.objective.kind);
  std::vector<double> u(unit.begin(), unit.end());
  for (std::size_t j = 0; j < n; ++j) {
    const auto jj = static_cast<Eigen::Index>(j);
    // Central where the stencil stays in the box, second-order one-sided at its edges.
    const double u0 = unit[j];
    Flat a, b;
    double ga = 0.0;
    Eigen::VectorXd gc;
    auto at = [&](double uj) {
      u[j] = uj;
      Flat f = run(u);
      u[j] = u0;
      ++sp.analyses;
      return f;
    };
    if (u0 - h >= 0.0 && u0 + h <= 1.0) {
      a = at(u0 + h);
      b = at(u0 - h);
      if (a.ok && b.ok) {
        ga = (a.objective - b.objective) / (2 * h);
        gc = (a.constraints - b.constraints) / (2 * h);
      } else if (a.ok) {
        ga = (a.objective - centre.objective) / h;
        gc = (a.constraints - centre.constraints) / h;
      } else if (b.ok) {
        ga = (centre.objective - b.objective) / h;
        gc = (centre.constraints - b.constraints) / h;
      }
    } else {
      const double s = u0 + h <= 1.0 ? 1.0 : -1.0;
      a = at(u0 + s * h);
      b = at(u0 + 2 * s * h);
      if (a.ok && b.ok) {
        ga = s * (-3 * centre.objective + 4 * a.objective - b.objective) / (2 * h);
        gc = s * (-3 * centre.constraints + 4 * a.constraints - b.constraints) / (2 * h);
      } else if (a.ok) {
        ga = s * (a.objective - centre.objective) / h;
        gc = s * (a.constraints - centre.constraints) / h;
      }
    }
    if (analysed_objective) sp.objective_gradient(jj) = ga;
    if (gc.size() == m) sp.constraint_gradient.col(jj) = gc;
  }
  // change and cost: exact.
  if (!analysed_objective)
    sp.objective_gradient =
        closed_form_objective_gradient(pr, x).cwiseProduct(width.transpose()) / objective_scale;
  return sp;
}

}  // namespace spinvar
