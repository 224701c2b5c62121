#pragma once
// A check plugin authors can call: the autodiff sensitivities of every mode against central
// differences of the whole pipeline (equilibrium, linearisation, modal analysis).
#include <span>
#include <string>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/model/model.hpp"

namespace spinvar {

// Each derivative of each mode's frequency and damping ratio against a central difference of
// the whole pipeline on the parameter's own scale: steps h, h/2 and h/4 extrapolated twice
// (Richardson; error O(h^6)), with the difference's error estimated from the last extrapolation
// (truncation) and the pipeline's precision over the step (rounding), for h = 1e-3, 4e-3, 1.6e-2
// and 6.4e-2 of |p| (of its range where p = 0; inside the range), keeping per entry the h of the
// smallest estimated error. An entry passes when the difference is precise to 1 % and
//   |autodiff - difference| <= tolerance * |difference| + 3 * estimated error,
// with |difference| floored at what is zero at the pipeline's precision (1e-9 of the largest
// frequency, or of damping ratios at least 1, over the parameter's scale).
struct GradientCheck {
  bool ok = false;
  double max_error = 0.0;  // the largest |autodiff - difference| / |difference| (floored)
  // The entry furthest from passing: "mode M, d<quantity>/d<parameter>: autodiff A vs
  // difference D (smallest step h, estimated error of the difference E)", and its relative error.
  std::string worst;
  double worst_relative = 0.0;
  std::string report;          // one line per mode, quantity and variable
  Status status = Status::ok;  // of the nominal point; checks need an ok point
};

GradientCheck check_gradients(const Model& model, std::span<const double> params, double speed,
                              double tolerance = 1e-6, const EquilibriumOptions& opt = {});

}  // namespace spinvar
