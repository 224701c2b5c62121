#pragma once
// What NLopt sees: the design variables mapped onto [0, 1], the objective over its scale, the
// constraints flattened, and their gradients.
#include <Eigen/Dense>
#include <span>
#include <string>
#include <vector>

#include "spinvar/design/design_evaluation.hpp"

namespace spinvar {

namespace detail {
// A failed design's scaled objective: finite, clearly worse than any design that was analysed.
inline constexpr double kPenalty = 1e3;
}  // namespace detail

// Nominal values map linearly onto [0, 1]; tolerances logarithmically, since a tolerance is a
// scale (the cost w / T and the std ~ T are then smooth and alike at both ends of the box).
std::vector<double> to_physical(const DesignProblem& problem, std::span<const double> unit);
std::vector<double> to_unit(const DesignProblem& problem, std::span<const double> design);

// NLopt's constraint rows: each bound of each constraint row, then the validity rows (one per
// std speed of the objective and of std constraints, one per peak search).
std::size_t constraint_rows(const DesignProblem& problem);

// The objective and every scaled constraint (in the order of DesignEvaluation::constraints,
// each bound flattened) with their gradients in the [0, 1] variables: exact
// (evaluate_design's, problem.optimiser.gradients exact), or by central differences of the
// analysis (one-sided at the box edges), asked for or where an exact one could not be formed;
// change and cost have exact gradients either way. The [0, 1] variables are linear in nominal
// values and logarithmic in tolerances.
// Failed designs give a finite penalty and violated constraints, with zero gradients.
struct ScaledPoint {
  bool ok = false;
  double objective = 0.0;
  Eigen::VectorXd objective_gradient;  // empty when not asked for
  Eigen::VectorXd constraints;
  Eigen::MatrixXd constraint_gradient;  // constraints x variables
  long analyses = 0;
  bool exact = false;              // the gradient is the exact one
  std::string differences_reason;  // why differences were taken where exact ones were asked
};
ScaledPoint evaluate_scaled(const Model& model, Workspace& ws, const DesignProblem& problem,
                            std::span<const double> unit, bool gradient, double objective_scale);

}  // namespace spinvar
