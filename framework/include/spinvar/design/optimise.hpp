#pragma once
// Robust design: NLopt drives the first-order variance analysis (equilibrium, linearisation,
// modal, sensitivities, moments) to move nominal values ("optimise") or to choose tolerances
// ("allocate"). A box beside the sweep: it asks the analysis for exactly the speeds its
// objective and constraints name, and hands NLopt plain, finite numbers.
#include <Eigen/Dense>
#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/common/status.hpp"
#include "spinvar/model/model.hpp"
#include "spinvar/model/uncertainty.hpp"

namespace spinvar {

enum class DesignKind { optimise, allocate };
enum class ObjectiveKind { max_std, mean_std, std, change, cost };
enum class QuantityKind { frequency, natural_frequency, damping_ratio, std, peak_std_speed };

std::string_view to_string(DesignKind k);
std::string_view to_string(ObjectiveKind k);
std::string_view to_string(QuantityKind k);

struct DesignVariable {
  std::size_t parameter = 0;  // model parameter index
  // optimise: bounds of the nominal value; allocate: bounds of the relative tolerance T / |b|.
  double lower = 0.0, upper = 0.0;
  double weight = 1.0;        // allocate: the cost is sum(weight / T_relative)
  std::size_t tolerance = 0;  // allocate: position in the case's tolerances
};

struct ObjectiveSpec {
  ObjectiveKind kind = ObjectiveKind::max_std;
  int mode = 0;                // 0-based
  std::vector<double> speeds;  // max_std, mean_std: the set; std: one speed; change, cost: none
};

struct ConstraintSpec {
  QuantityKind quantity = QuantityKind::damping_ratio;
  int mode = 0;                // 0-based
  std::vector<double> speeds;  // where it must hold (every speed); not for peak_std_speed
  std::optional<double> min, max;
  // A relative band around the quantity's value at the start design: resolved per speed into
  // min and max when the optimisation starts (see resolve_bands).
  std::optional<double> within;
  std::vector<double> within_min, within_max;  // per speed, filled by resolve_bands
  // peak_std_speed: the largest std over `search` (a grid, then Brent's method between the
  // grid neighbours of the largest) must lie at least `margin` outside [band_lo, band_hi].
  std::vector<double> search;
  double band_lo = 0.0, band_hi = 0.0, margin = 0.0;
};

struct OptimiserOptions {
  std::string algorithm = "LN_COBYLA";  // any NLopt name supported (see algorithm_info)
  int starts = 1;                       // the start design, then seeded quasi-random points
  std::uint64_t seed = 1;
  int max_evaluations = 2000;  // per start: objective calls by NLopt
  double xtol_rel = 1e-8;      // NLopt's relative step tolerance, in the [0, 1] variables
  double ftol_rel = 0.0;       // 0: not used
  double max_seconds = 0.0;    // per start; 0: no limit
  // Constraints are scaled by their bounds; this is the violation taken as satisfied.
  double constraint_tolerance = 1e-6;
  double difference_step = 1e-5;  // central differences, in the [0, 1] variables
  void validate() const;          // throws std::invalid_argument naming the option
};

// What an NLopt algorithm needs and allows. Unknown names give nullopt.
struct AlgorithmInfo {
  int id = 0;  // nlopt_algorithm
  bool gradient = false;
  bool constraints = false;  // nonlinear inequality constraints
  bool global = false;
};
std::optional<AlgorithmInfo> algorithm_info(std::string_view name);
std::vector<std::string> supported_algorithms();

struct DesignProblem {
  DesignKind kind = DesignKind::optimise;
  std::vector<double> parameters;  // the start design: the model's values (and the study's set)
  ToleranceCase tolerances;        // relative tolerances follow a moving nominal; absolute stay
  std::vector<DesignVariable> variables;
  ObjectiveSpec objective;
  std::vector<ConstraintSpec> constraints;
  OptimiserOptions optimiser;
  EquilibriumOptions equilibrium;
  // The equilibrium is followed from rest in steps of at most this (rad/s), as a machine spins
  // up, so each design lands on the branch it would reach in service.
  double continuation_step = 0.5;
};

// One value of a constraint at one speed (peak_std_speed: at the peak it found).
struct ConstraintValue {
  std::size_t constraint = 0;  // index into DesignProblem::constraints
  QuantityKind quantity = QuantityKind::damping_ratio;
  int mode = 0;                    // 0-based
  double speed = 0.0;              // rad/s; the peak's speed for peak_std_speed
  double value = 0.0;              // NaN when the analysis failed there
  std::optional<double> min, max;  // peak_std_speed: the band edges +- margin
  std::vector<double> scaled;      // NLopt's form: <= 0 when satisfied, one per bound
  bool satisfied = false;
};

struct DesignEvaluation {
  // ok, or the first trouble: near_bifurcation (first order not to be trusted; the values
  // exist and `validity` measures how far), or a failure (no equilibrium, overdamped where a
  // damped frequency is needed, ...) that leaves values missing (analysed is false).
  Status status = Status::ok;
  bool analysed = false;
  std::string reason;          // where and why it failed, empty when ok
  std::vector<double> design;  // the design vector (physical units), one per variable
  std::vector<double> parameters;
  ToleranceCase tolerances;  // the half-widths of this design
  double objective = std::numeric_limits<double>::quiet_NaN();
  std::vector<ConstraintValue> constraints;
  // 3 sigma / frequency - 1 at every speed whose std is used (one entry, the largest, per peak
  // search): first order is trusted where it is <= 0. NLopt sees these as constraints, so a
  // design flagged near a bifurcation or critical damping is infeasible but not a plateau.
  std::vector<double> validity;
  bool feasible = false;  // status ok and every constraint satisfied
  double max_violation = 0.0;
  long analyses = 1;  // first-order analyses behind it (1 here; more with differences)
};

// The design vector of the start design (the model's values, the case's relative tolerances).
std::vector<double> start_design(const DesignProblem& problem);

// Fills within_min / within_max of every `within` constraint from the start design. Returns the
// start design's evaluation; throws std::invalid_argument if a band cannot be resolved there.
DesignEvaluation resolve_bands(const Model& model, Workspace& ws, DesignProblem& problem);

// Analyses one design (physical units, one value per variable): never throws on numerical
// trouble (the status says it), throws std::invalid_argument on a vector of the wrong size.
DesignEvaluation evaluate_design(const Model& model, Workspace& ws, const DesignProblem& problem,
                                 std::span<const double> design);

// The objective and every scaled constraint (in the order of DesignEvaluation::constraints,
// each bound flattened) with their gradients in the [0, 1] variables, by central differences
// of the analysis (one-sided at the box edges); change and cost have exact gradients. The
// [0, 1] variables are linear in nominal values and logarithmic in tolerances.
// Failed designs give a finite penalty and violated constraints, with zero gradients.
struct ScaledPoint {
  bool ok = false;
  double objective = 0.0;
  Eigen::VectorXd objective_gradient;  // empty when not asked for
  Eigen::VectorXd constraints;
  Eigen::MatrixXd constraint_gradient;  // constraints x variables
  long analyses = 0;
};
ScaledPoint evaluate_scaled(const Model& model, Workspace& ws, const DesignProblem& problem,
                            std::span<const double> unit, bool gradient, double objective_scale);

// Does `problem` have gradients for every objective and constraint? (peak_std_speed has none.)
bool has_gradients(const DesignProblem& problem);

// The speed of the largest first-order std of `mode` over `search` for parameters p and the
// tolerances c: the grid's largest, then Brent's method between its neighbours. Status is not
// ok if any grid point fails or is flagged near a bifurcation.
struct Peak {
  Status status = Status::ok;  // near_bifurcation: some grid point is flagged (values exist)
  double speed = 0.0, std = 0.0;
  double max_spread = 0.0;  // the largest 3 sigma / frequency over the grid
  std::size_t grid_index = 0;
  std::vector<double> grid_std;  // per search speed (NaN where it failed)
};
Peak find_peak_std(const Model& model, Workspace& ws, std::span<const double> p,
                   const ToleranceCase& c, int mode, std::span<const double> search,
                   const EquilibriumOptions& eq = {}, double continuation_step = 0.5);

// The first-order analysis of `mode` along `speeds` (sorted, increasing), the equilibrium
// followed from rest: what the report draws and what the contributions split.
struct ProfilePoint {
  double speed = 0.0;
  Status status = Status::failed;  // ok, overdamped, near_bifurcation, no_equilibrium, ...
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

// The speeds the objective and the constraints name, sorted and unique; with the peak search
// grids when `with_search`.
std::vector<double> named_speeds(const DesignProblem& problem, bool with_search);

// The speeds the equilibrium is followed through to reach `needed` from rest.
std::vector<double> continuation_path(std::span<const double> needed, double step);

struct HistoryRow {
  int start = 0;
  int evaluation = 0;  // 1-based within the start
  double objective = 0.0;
  double max_violation = 0.0;
  bool feasible = false;
  double best = std::numeric_limits<double>::quiet_NaN();  // best feasible so far in the start
  std::vector<double> design;
};

struct StartResult {
  std::vector<double> initial, final;
  DesignEvaluation evaluation;  // the final point, re-evaluated
  int evaluations = 0;
  long analyses = 0;
  std::string result;  // NLopt's return code
};

struct DesignResult {
  DesignEvaluation start;    // the start design
  DesignEvaluation optimum;  // the best start's final point, re-evaluated
  std::vector<StartResult> starts;
  std::vector<HistoryRow> history;  // start-major
  int best_start = 0;
  long evaluations = 0;  // NLopt objective calls over all starts
  long analyses = 0;     // first-order analyses, differences included
  double seconds = 0.0;
  int threads = 1;
};

struct DesignRunOptions {
  int threads = 0;  // 0: all cores
  // Called now and then with a one-line progress report, from any thread, serialised.
  std::function<void(const std::string&)> progress;
  // Checked before every analysis: once set, the run throws Interrupted (within one analysis).
  const std::atomic<bool>* stop = nullptr;
};

// Multi-start optimisation, the starts in parallel (each with its own workspace and NLopt
// object); the result does not depend on the thread count. Throws std::invalid_argument for
// options NLopt or the problem cannot take (gradient-based algorithm without gradients, bounds-
// only algorithm with constraints), and rethrows what a callback threw.
DesignResult optimise_design(const Model& model, DesignProblem problem,
                             const DesignRunOptions& options = {});

}  // namespace spinvar
