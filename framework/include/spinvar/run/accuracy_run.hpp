#pragma once
// Runs an accuracy study: at each point (speed) a reference quadrature of each mode's mean and
// standard deviation, then every method setting through run_study at that speed alone, timed
// (wall clock, with the shared steps it needs), its errors against the reference.
#include <functional>
#include <string>
#include <vector>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/common/status.hpp"
#include "spinvar/model/model.hpp"
#include "spinvar/study/accuracy_study.hpp"

namespace spinvar {

// How one point's reference was made and how accurate it is, per mode and quantity.
struct AccuracyReference {
  std::size_t point = 0;  // index into the study's points
  double speed = 0.0;
  int mode = 1;  // 1-based
  Quantity quantity = Quantity::frequency;
  double mean = 0.0, std = 0.0;  // in the quantity's unit
  // Estimated errors: the larger of the quadrature's own estimate and the change from a
  // coarser quadrature (tolerance 100 x looser, or a sparse grid one level lower).
  double mean_error = 0.0, std_error = 0.0;
  double valid_fraction = 1.0;  // probability mass of designs that gave a frequency
  std::string how;              // "adaptive Gauss-Kronrod (G7/K15) over 1 variable, ..."
  long evaluations = 0;         // model evaluations of the fine and the coarse quadrature
  double seconds = 0.0;
  bool converged = true;
  Status status = Status::ok;  // failed: no design gave a frequency
};

// One method setting's result at one point, mode and quantity: the CSV's row.
struct AccuracyRow {
  std::size_t point = 0;
  double speed = 0.0;
  int mode = 1;
  Quantity quantity = Quantity::frequency;
  std::string method, setting;
  double mean = 0.0, std = 0.0;
  double mean_error = 0.0, std_error = 0.0;  // |method - reference|, in the quantity's unit
  double seconds = 0.0;                      // wall time of the run at this point (all modes)
  long evaluations = 0;
  Status status = Status::ok;
};

struct AccuracyResult {
  std::string study, description, plugin, case_name;
  std::vector<AccuracyPoint> points;
  std::vector<int> modes;  // 1-based
  std::vector<Quantity> quantities{Quantity::frequency};
  std::size_t variables = 0, latent = 0;
  std::vector<AccuracyReference> references;  // point-major, then mode, then quantity
  std::vector<AccuracyRow> rows;              // point-major, then setting, mode, quantity
  double target_error = 0.01;                 // the study's: a share of the reference std
  int threads = 1;
  double seconds = 0.0;
  boost::json::object settings;  // the study as read
};

struct AccuracyRunOptions {
  int threads = 0;  // 0: all cores
  EquilibriumOptions equilibrium;
  std::function<void(const std::string&)> progress;
  void validate() const;  // throws std::invalid_argument naming the field and its rule
};

// Throws InputError (check_accuracy_study) before any work.
AccuracyResult run_accuracy_study(const Model& model, const AccuracyStudy& study,
                                  const AccuracyRunOptions& options = {});

// The reference moments of each quantity of `modes` (0-based) at `speed` over case `c` (what
// the study's references hold; mode-major, then quantity), with `threads` already set by the
// caller.
std::vector<AccuracyReference> accuracy_reference(
    const Model& model, std::span<const double> parameters, const ToleranceCase& c, double speed,
    std::span<const int> modes, const ReferenceOptions& options, const EquilibriumOptions& eq = {},
    std::span<const Quantity> quantities = default_quantities);

}  // namespace spinvar
