#pragma once
// One design's objective and constraints: what NLopt's callbacks and the report read.
#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "spinvar/common/status.hpp"
#include "spinvar/design/problem.hpp"
#include "spinvar/model/model.hpp"

namespace spinvar {

namespace detail {
// A violated constraint's scaled value: finite, clearly violated.
inline constexpr double kViolated = 1.0;
// What a bound's constraint is divided by: its size, or 1 at 0.
inline double scale_of(double bound) { return std::fabs(bound) > 1e-300 ? std::fabs(bound) : 1.0; }
}  // namespace detail

// One value of a constraint at one speed (peak_std_speed: at the peak it found).
struct ConstraintValue {
  std::size_t constraint = 0;  // index into DesignProblem::constraints
  QuantityKind quantity = QuantityKind::damping_ratio;
  int mode = 0;                    // 0-based
  double speed = 0.0;              // rad/s; the peak's speed for peak_std_speed
  double value = 0.0;              // NaN when the analysis failed there
  std::optional<double> min, max;  // peak_std_speed: the band edges +- margin
  std::vector<double> scaled;      // NLopt's form: <= 0 when satisfied, one per bound
  bool satisfied = false;
  Eigen::VectorXd gradient;  // d value / d design, when asked (evaluate_design's `gradient`)
};

struct DesignEvaluation {
  // ok, or the first trouble: near_bifurcation (first order not to be trusted; the values
  // exist and `validity` measures how far), or a failure (no equilibrium, overdamped where a
  // damped frequency is needed, ...) that leaves values missing (analysed is false).
  Status status = Status::ok;
  bool analysed = false;
  std::string reason;          // where and why it failed, empty when ok
  std::vector<double> design;  // the design vector (physical units), one per variable
  std::vector<double> parameters;
  ToleranceCase tolerances;  // the half-widths of this design
  double objective = std::numeric_limits<double>::quiet_NaN();
  std::vector<ConstraintValue> constraints;
  // 3 sigma / frequency - 1 at every speed whose std is used (one entry, the largest, per peak
  // search): first order is trusted where it is <= 0. NLopt sees these as constraints, so a
  // design flagged near a bifurcation or critical damping is infeasible but not a plateau.
  std::vector<double> validity;
  bool feasible = false;  // status ok and every constraint satisfied
  double max_violation = 0.0;
  long analyses = 1;  // first-order analyses behind it (1 here; more with differences)
  // When asked (evaluate_design's `gradient`), the exact derivatives with respect to the design
  // vector (physical units) of the objective, of every ConstraintValue::value and of every
  // validity entry (design_gradient.hpp). gradient_status not ok: a derivative could not be
  // formed (gradient_reason says where; a defective eigenvalue, say), and they are not to be
  // used. A design that was not analysed has none.
  Eigen::VectorXd objective_gradient;
  std::vector<Eigen::VectorXd> validity_gradient;
  Status gradient_status = Status::ok;
  std::string gradient_reason;
  long gradient_passes = 0;  // hyper-dual and first-order kernel passes behind them
};

// Fills within_min / within_max of every `within` constraint from the start design. Returns the
// start design's evaluation; throws std::invalid_argument if a band cannot be resolved there.
DesignEvaluation resolve_bands(const Model& model, Workspace& ws, DesignProblem& problem);

// Analyses one design (physical units, one value per variable): never throws on numerical
// trouble (the status says it), throws std::invalid_argument on a vector of the wrong size.
// With `gradient`, the exact gradients too (problem.hpp's has_gradients must hold).
DesignEvaluation evaluate_design(const Model& model, Workspace& ws, const DesignProblem& problem,
                                 std::span<const double> design, bool gradient = false);

// The change and cost objectives' gradients (their closed forms), physical units; zero for the
// other objectives.
Eigen::VectorXd closed_form_objective_gradient(const DesignProblem& problem,
                                               std::span<const double> design);

}  // namespace spinvar
