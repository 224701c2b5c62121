#pragma once
// Critical speeds: where a mode's damped frequency meets an engine order line omega = k Omega
// (the crossings of a Campbell diagram), refined to the crossing rather than read off the grid,
// with their first-order sensitivity to the design variables. Along the crossing
// h(Omega, b) = f(Omega, b) - k Omega = 0, so by the implicit function theorem
//   d Omega_c / d b = -(d f / d b) / (d f / d Omega - k).
#include <Eigen/Dense>
#include <limits>
#include <span>
#include <vector>

#include "spinvar/analysis/equilibrium_options.hpp"
#include "spinvar/analysis/evaluator.hpp"
#include "spinvar/common/status.hpp"
#include "spinvar/kernel/workspace.hpp"
#include "spinvar/model/model.hpp"

namespace spinvar {

struct CriticalSpeed {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  int mode = 0;        // 0-based
  double order = 1.0;  // k of omega = k Omega
  // ok; not_converged where the refinement did not close in on the crossing; otherwise the
  // mode's status at the crossing, or failed where its sensitivities could not be computed or
  // the crossing is tangent (d f / d Omega = k).
  Status status = Status::ok;
  double speed = kNaN;       // Omega_c, rad/s
  double slope = kNaN;       // d f / d Omega at the crossing (central difference along the speed)
  Eigen::VectorXd gradient;  // d Omega_c / d variables, in the order of `variables` below
  long evaluations = 0;      // points solved (each from rest, as a TrackedPath reaches it)
};

// Every crossing of `modes` (0-based) with every order in `orders` along `path` (design `p`,
// followed from rest), between neighbouring speeds where the mode is ok at both ends: the sign
// change of f - k Omega is closed by the Illinois method to 1e-12 of the speed, each trial
// point reached from rest by a TrackedPath (so that it tracks the same modes as the path).
// Crossings mode-major, then order, then speed.
std::vector<CriticalSpeed> critical_speeds(const Model& model, Workspace& ws,
                                           std::span<const double> p, const NominalPath& path,
                                           std::span<const int> modes,
                                           std::span<const double> orders,
                                           std::span<const std::size_t> variables,
                                           const EquilibriumOptions& options = {});

}  // namespace spinvar
