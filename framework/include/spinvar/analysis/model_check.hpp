#pragma once
// The checks `spinvar check` runs on a plugin, for plugin authors: parameters declared with
// units and bounds, the mechanism assembles, the mass matrix is symmetric positive definite,
// the equilibrium is found, and the autodiff sensitivities agree with central differences of
// the whole pipeline (gradient_check.hpp).
#include <span>
#include <string>
#include <vector>

#include "spinvar/model/model.hpp"

namespace spinvar {

struct CheckItem {
  std::string name;  // what was checked
  bool passed = false;
  std::string detail;  // why it failed, or what was found
};

struct ModelCheck {
  bool ok = false;  // every item passed
  std::vector<CheckItem> items;
  std::string report() const;  // one line per item: PASS/FAIL, name, detail
};

// At parameters p and driving speed `speed`; `tolerance` is the gradient check's.
ModelCheck check_model(const Model& model, std::span<const double> p, double speed,
                       double tolerance = 1e-6);

}  // namespace spinvar
