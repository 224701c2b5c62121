#pragma once
// The first-order evaluator: a design's equilibria, tracked modes, sensitivities and first-order
// standard deviations along a path of speeds from rest. Every caller that needs them goes
// through here (the sweep's nominal path and so the first- and second-order methods and the
// accuracy study, the optimiser's objectives and constraints, the design study's profiles and
// its Monte Carlo check): one path builder, one tracking loop, one mode status.
#include <Eigen/Dense>
#include <limits>
#include <span>
#include <vector>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/analysis/sensitivity.hpp"
#include "spinvar/model/model.hpp"

namespace spinvar {

// From rest to the highest of `needed` (increasing), no step above `step`, every needed speed
// on the path.
std::vector<double> continuation_path(std::span<const double> needed, double step);

// A design along a path of speeds.
struct NominalPath {
  std::vector<double> speeds;                 // rad/s, increasing
  std::vector<Equilibrium> equilibria;        // [speed], continued from rest
  std::vector<Linearisation> linearisations;  // [speed]
  std::vector<ModalResult> modal;             // [speed], modes tracked along the speed
  // Where asked for (empty otherwise):
  std::vector<std::size_t> variables;      // parameter indices, the sensitivities' columns
  std::vector<Sensitivity> sensitivities;  // [speed]; a point without them has empty matrices
  std::vector<ReferencePoint> references;  // [speed], the plugin's closed form

  // Column of parameter `param` in `sensitivities` (sorted `variables` only).
  Eigen::Index column(std::size_t param) const;
};

// Follows the equilibrium of design `p` along `speeds` and linearises and analyses every point;
// modes are tracked from the last speed with a modal result, across failed points.
NominalPath follow_path(const Model& model, Workspace& ws, std::span<const double> p,
                        std::span<const double> speeds, const EquilibriumOptions& options = {});

// Sensitivities of every mode to `variables` at the path's points `at`, into
// path.sensitivities. `parallel`: the points on TBB threads with a workspace each
// (a point's result is the same on any thread), else in `ws`.
void add_sensitivities(const Model& model, Workspace& ws, std::span<const double> p,
                       NominalPath& path, std::vector<std::size_t> variables,
                       std::span<const std::size_t> at, bool parallel = false);

// Status of mode `mode` (0-based) at point i: the equilibrium's, then the modal analysis', then
// the mode's own.
Status mode_status(const NominalPath& path, std::size_t i, std::size_t mode);

// What one mode gives at one point.
// NaN where the status leaves a value undefined.
struct ModeValue {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  Status status = Status::failed;
  double frequency = kNaN;  // damped, rad/s; NaN when overdamped
  double natural_frequency = kNaN, damping_ratio = kNaN;
  double std = kNaN;     // first-order std of the damped frequency
  double spread = kNaN;  // 3 std / frequency
  // first_order_excess of the std's margins (moments.hpp; no nonlinearity): above 1 the status
  // is first_order_verdict's cause of doubt.
  double excess = kNaN;
  Eigen::VectorXd gradient;  // d frequency / d variables, where a std was computed
};

// The values of mode `mode` at point i of `path`; with a `covariance` (over path.variables) and
// the point's sensitivities, the first-order std of its damped frequency too, judged by the
// one rule (moments.hpp) on its margins to zero frequency and to critical damping.
ModeValue mode_value(const NominalPath& path, std::size_t i, std::size_t mode,
                     const Eigen::MatrixXd* covariance);

// What an evaluation is asked for.
struct EvaluationRequest {
  std::vector<double> speeds;          // the speeds asked, increasing
  std::vector<int> modes;              // 0-based, the values reported at each asked speed
  std::vector<std::size_t> variables;  // sensitivity columns (parameter indices)
  // Per asked speed, whether its sensitivities (and std) are wanted; empty: at every speed when
  // `variables` is not empty. They are computed where an equilibrium exists.
  std::vector<bool> sensitivities;
  Eigen::MatrixXd covariance;      // over `variables`; empty: no std
  double continuation_step = 0.0;  // > 0: the path from rest with no step above it; 0: `speeds`
  EquilibriumOptions equilibrium;
  bool parallel = false;  // the sensitivities on TBB threads
};

struct Evaluation {
  NominalPath path;
  std::vector<std::size_t> at;                 // the path index of each asked speed
  std::vector<std::vector<ModeValue>> values;  // [asked speed][request.modes entry]
};

// One evaluation of design `p`: the path, its sensitivities and each asked mode's values.
Evaluation evaluate(const Model& model, Workspace& ws, std::span<const double> p,
                    const EvaluationRequest& request);

}  // namespace spinvar
