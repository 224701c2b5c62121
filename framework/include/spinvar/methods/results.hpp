#pragma once
// What a study run produces, independent of how it is written out.
#include <boost/json.hpp>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "spinvar/analysis/quantity.hpp"
#include "spinvar/common/status.hpp"
#include "spinvar/io/units.hpp"

namespace spinvar {

// Where a validity measure is unbounded (no first-order spread, or no design one standard
// deviation away with a stable equilibrium), it is written as this large finite value.
inline constexpr double kValidityCap = 1e9;

// One row of the long-form CSV: a moment of one quantity of one mode at one speed by one method.
struct MomentRow {
  std::string case_name;
  double speed = 0.0;
  int mode = 1;  // 1-based
  Quantity quantity = Quantity::frequency;
  std::string method;    // "first_order", "analytic", "monte_carlo"
  double mean = 0.0;     // of the quantity: rad/s for the frequencies, none for the damping ratio
  double std = 0.0;      // in the quantity's unit
  double mean_se = 0.0;  // Monte Carlo standard error of the mean; 0 otherwise
  double std_se = 0.0;   // Monte Carlo standard error of the standard deviation; 0 otherwise
  double damping_ratio = 0.0;
  long evaluations = 0;  // model evaluations behind the row (samples for Monte Carlo)
  double seconds = 0.0;  // CPU time attributed to the row
  Status status = Status::ok;
  // NaN below means "not applicable to this method" (an empty CSV field).
  // Sampling methods: the shares of the samples whose mode is overdamped (counted, with damped
  // frequency 0) and of those without a value (no stable equilibrium; the status is then
  // `partial` and the statistics are those of the others), and of those, the samples without a
  // value because their modes could not be told apart along their path.
  double overdamped_fraction = std::numeric_limits<double>::quiet_NaN();
  double failed_fraction = std::numeric_limits<double>::quiet_NaN();
  double tracking_failed_fraction = std::numeric_limits<double>::quiet_NaN();
  // First order's validity (first_order rows, method_first_order.cpp): the second-order term
  // over the first-order one along the first-order direction, and the number of first-order
  // standard deviations to zero frequency (the bifurcation) and to critical damping (negative
  // past it); at most kValidityCap.
  double nonlinearity = std::numeric_limits<double>::quiet_NaN();
  double bifurcation_margin = std::numeric_limits<double>::quiet_NaN();
  double damping_margin = std::numeric_limits<double>::quiet_NaN();
  // The nominal equilibrium at this speed (methods on the nominal path): Newton's scaled
  // residual and the 2-norm condition number of the reduced stiffness K.
  double residual = std::numeric_limits<double>::quiet_NaN();
  double stiffness_condition = std::numeric_limits<double>::quiet_NaN();
};

// One toleranced variable's part of a first-order variance (see contributions.hpp).
struct ContributionRow {
  std::string case_name;  // the tolerance case (a design study: "start" or "optimum")
  double speed = 0.0;
  int mode = 1;  // 1-based
  std::string parameter;
  double sensitivity = 0.0, std_part = 0.0, share = 0.0;
};

// A critical speed of the Campbell diagram: where a mode's nominal damped frequency meets an
// engine order line omega = order * speed, with its first-order std over one tolerance case.
struct CriticalSpeedRow {
  std::string case_name;
  int mode = 1;  // 1-based
  double order = 1.0;
  double speed = 0.0;  // rad/s
  double std = 0.0;    // rad/s; NaN where the status is not ok
  Status status = Status::ok;
};

// The nominal design at one speed: equilibrium and modal result.
struct NominalRow {
  double speed = 0.0;
  Status status = Status::ok;
  bool stable = true;
  std::vector<double> outputs;         // the plugin's output coordinates (e.g. theta1, theta2)
  std::vector<double> frequencies;     // per reported mode, rad/s
  std::vector<double> damping_ratios;  // per reported mode
  std::vector<Status> mode_status;     // per reported mode
};

struct MethodTiming {
  std::string method;
  double seconds = 0.0;  // wall time of the method over the whole study
  long evaluations = 0;
  double cpu_seconds = 0.0;  // CPU time of the process (all threads) over the same spans
};

// One method on one case: what a study of that case alone would cost, the shared steps of the
// nominal path the method needs included (so first order and Monte Carlo compare like with
// like, as the paper's per-example CPU-time ratio does).
struct CaseTiming {
  std::string case_name, method;
  double wall_seconds = 0.0, cpu_seconds = 0.0;
  long evaluations = 0;
};

// A published timing to compare the run with (a study's optional "paper" field): first order
// against Monte Carlo, as in the paper's Table 1 (double pendulum) and Table 4 (governor).
struct PaperTiming {
  std::string table;  // where the figures come from, e.g. "Table 1"
  double first_order_seconds = 0.0;
  double monte_carlo_seconds = 0.0;
  double ratio = 0.0;  // Monte Carlo over first order as published (rounded there)
};

struct StudyResult {
  std::string study;
  std::string plugin;
  std::vector<std::string> output_names;
  std::vector<std::string> output_units;                  // per output; empty: unknown
  std::vector<int> modes;                                 // the reported mode numbers, 1-based
  std::vector<Quantity> quantities{Quantity::frequency};  // those propagated, in study order
  std::vector<std::string> cases;                         // case names in study order
  std::vector<std::string> methods;                       // method names in study order
  std::vector<NominalRow> nominal;                        // one per speed
  std::vector<MomentRow> rows;                    // case-major, then method, speed, mode, quantity
  std::vector<ContributionRow> contributions;     // first-order rows that have a variance
  std::vector<double> engine_orders;              // the Campbell diagram's order lines
  std::vector<CriticalSpeedRow> critical_speeds;  // case-major, then mode, order, speed
  std::vector<MethodTiming> timings;
  std::vector<CaseTiming> case_timings;  // case-major, then method
  int threads = 1;
  double seconds = 0.0;
  boost::json::object settings;      // the validated study as it ran
  std::optional<PaperTiming> paper;  // from the study, for the timing table and the JSON
  FrequencyUnit units = FrequencyUnit::rad_per_s;  // of the plots and the summary (files: rad/s)
};

}  // namespace spinvar
