#pragma once
// Exact derivatives, with respect to a design vector (physical units), of what one design's
// first-order analysis gives at each analysed point: what the optimiser's gradients are made of.
//
//   optimise (nominal values p): the frequency, natural frequency and damping ratio from the
//   first-order sensitivities along p (the equilibrium's move included). The std of the damped
//   frequency over the toleranced variables b is s = sqrt(g' S g), g = d frequency / db, so
//     ds/dp = (g' S dg/dp + g' dD R D g) / s,   dg/dp = Im d2 lambda / db dp,
//   with S = D R D (D the standard deviations, R the correlations): a relative tolerance
//   T = r |p| moves its D with its own nominal, an absolute one does not. The first term is one
//   mixed second derivative per design variable, along p and along the direction w = S g / s of
//   the toleranced variables (second_order_directions, the equilibrium's move to second order
//   included): one kernel pass per design variable and per direction, two per pair, whatever
//   the number of toleranced variables.
//   allocate (relative tolerances r): g does not move, D does (dD/dr = D / r).
// The same for the natural frequency's and the damping ratio's stds, which the first-order
// validity rule (moments.hpp) reads: its excess is the largest of 3 s_x / |distance_x|, and its
// gradient that of the largest term.
#include <Eigen/Dense>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "spinvar/analysis/second_order.hpp"
#include "spinvar/design/design_analysis.hpp"
#include "spinvar/design/problem.hpp"

namespace spinvar {

// Derivatives of one mode's values (evaluator.hpp's ModeValue) at one analysed point.
struct ModeValueGradient {
  Status status = Status::failed;  // ok, or why a derivative could not be formed
  Eigen::VectorXd frequency, natural_frequency, damping_ratio;
  Eigen::VectorXd std;     // of the damped frequency's first-order std (with_std only)
  Eigen::VectorXd excess;  // of ModeValue::excess (with_std only)
};

// The gradients of one analysed design, each point's computed once, when first asked.
class DesignGradients {
 public:
  // `params` and `tolerances` are the design's (DesignEvaluation::parameters, ::tolerances);
  // `analysis` is its analyse_design; all must outlive this object.
  DesignGradients(const Model& model, Workspace& ws, const DesignProblem& problem,
                  std::span<const double> params, const ToleranceCase& tolerances,
                  const DesignAnalysis& analysis);
  ~DesignGradients();
  DesignGradients(const DesignGradients&) = delete;
  DesignGradients& operator=(const DesignGradients&) = delete;

  // Mode `mode` at asked speed `speed` (one of analysis.request.speeds).
  ModeValueGradient at(double speed, int mode, bool with_std);
  long kernel_passes() const { return passes_; }

 private:
  struct Point;
  Point& point(std::size_t path_index);
  ModeValueGradient blank(std::size_t path_index, int mode) const;  // zeros, the mode's status
  ModeValueGradient first_order(std::size_t path_index, int mode);
  ModeValueGradient with_std_at(std::size_t path_index, int mode);
  const Model& model_;
  Workspace& ws_;
  const DesignProblem& problem_;
  std::span<const double> params_;
  const ToleranceCase& tolerances_;
  const DesignAnalysis& analysis_;
  std::unique_ptr<SecondOrderWorkspace> second_ws_;
  std::map<std::size_t, std::unique_ptr<Point>> points_;
  long passes_ = 0;
};

}  // namespace spinvar
