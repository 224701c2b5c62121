#pragma once
// The design layer's binding to the first-order evaluator (evaluator.hpp): one analysis of a
// design at every speed its objective and constraints name (the peak searches' grids
// included), and the peak search and profiles read from such an analysis.
#include <Eigen/Dense>
#include <limits>
#include <span>
#include <vector>

#include "spinvar/analysis/evaluator.hpp"
#include "spinvar/design/problem.hpp"

namespace spinvar {

// One design's first-order analysis: the evaluation and where each asked speed's values are.
struct DesignAnalysis {
  EvaluationRequest request;  // the asked speeds (sorted, unique), the union of the modes
  Evaluation evaluation;
  // The values of `mode` at asked speed `speed` (exactly one of request.speeds), or null.
  const ModeValue* value(double speed, int mode) const;
};

// Analyses design (p, c) at every speed that `problem`'s objective and constraints name, with
// the std where one is used; the path from rest in steps of problem.continuation_step.
DesignAnalysis analyse_design(const Model& model, Workspace& ws, std::span<const double> p,
                              const ToleranceCase& c, const DesignProblem& problem);

// The speed of the largest first-order std of `mode` over `search` for parameters p and the
// tolerances c: the grid's largest, then Brent's method between its neighbours. Status is not
// ok if any grid point fails or is doubtful (moments.hpp's rule).
struct Peak {
  Status status = Status::ok;  // doubtful(status): the first doubtful grid point's (values exist)
  double speed = 0.0, std = 0.0;
  double max_excess = 0.0;  // the largest ModeValue::excess over the grid
  std::size_t grid_index = 0;
  std::vector<double> grid_std;  // per search speed (NaN where it failed)
};
Peak find_peak_std(const Model& model, Workspace& ws, std::span<const double> p,
                   const ToleranceCase& c, int mode, std::span<const double> search,
                   const EquilibriumOptions& eq = {}, double continuation_step = 0.5);
// The same from an analysis whose asked speeds include `search` with the std (analyse_design
// of a problem with that peak constraint): the grid is read, not analysed again.
Peak find_peak_std(const Model& model, Workspace& ws, std::span<const double> p, int mode,
                   std::span<const double> search, const DesignAnalysis& analysis,
                   const EquilibriumOptions& eq);

// The first-order analysis of `mode` along `speeds` (sorted, increasing), the equilibrium
// followed from rest: what the report draws and what the contributions split.
struct ProfilePoint {
  double speed = 0.0;
  Status status = Status::failed;  // ok, overdamped, a doubtful one, no_equilibrium, ...
  double frequency = std::numeric_limits<double>::quiet_NaN();
  double damping_ratio = std::numeric_limits<double>::quiet_NaN();
  double std = std::numeric_limits<double>::quiet_NaN();
  Eigen::VectorXd gradient;  // d frequency / d b over the toleranced variables (empty if none)
};
std::vector<ProfilePoint> first_order_profile(const Model& model, Workspace& ws,
                                              std::span<const double> p, const ToleranceCase& c,
                                              int mode, std::span<const double> speeds,
                                              const EquilibriumOptions& eq = {},
                                              double continuation_step = 0.5);

}  // namespace spinvar
