#pragma once
// A check plugin authors can call: the autodiff sensitivities of every mode against central
// differences of the whole pipeline (equilibrium, linearisation, modal analysis).
#include <span>
#include <string>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/model/model.hpp"

namespace spinvar {

struct GradientCheck {
  bool ok = false;
  double max_error = 0.0;      // max |autodiff - difference| / (1 + |difference|)
  std::string worst;           // "mode M, d<quantity>/d<parameter>" of the largest error
  std::string report;          // one line per mode and variable
  Status status = Status::ok;  // of the nominal point; checks need an ok point
};

// Relative step 1e-6 (1e-9 absolute for parameters at zero); frequencies and damping ratios.
GradientCheck check_gradients(const Model& model, std::span<const double> params, double speed,
                              double tolerance = 1e-6, const EquilibriumOptions& opt = {});

}  // namespace spinvar
