#pragma once
// A robust design problem: what moves (nominal values, "optimise", or tolerances, "allocate"),
// the objective and constraints over the first-order analysis, and NLopt's options.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/model/uncertainty.hpp"

namespace spinvar {

enum class DesignKind { optimise, allocate };
enum class ObjectiveKind { max_std, mean_std, std, change, cost };
enum class QuantityKind { frequency, natural_frequency, damping_ratio, std, peak_std_speed };

enum class GradientSource { exact, differences };

std::string_view to_string(DesignKind k);
std::string_view to_string(GradientSource g);
std::string_view to_string(ObjectiveKind k);
std::string_view to_string(QuantityKind k);

// Does the objective read the first-order std (max_std, mean_std, std)?
constexpr bool objective_needs_analysis(ObjectiveKind k) {
  return k == ObjectiveKind::max_std || k == ObjectiveKind::mean_std || k == ObjectiveKind::std;
}
// Does a constraint on the quantity read the first-order std?
constexpr bool needs_std(QuantityKind q) {
  return q == QuantityKind::std || q == QuantityKind::peak_std_speed;
}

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
  // How gradient-based algorithms get their gradients: exact (design_gradient.hpp), or central
  // differences of the whole analysis with `difference_step`.
  GradientSource gradients = GradientSource::exact;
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

// The design vector of the start design (the model's values, the case's relative tolerances).
std::vector<double> start_design(const DesignProblem& problem);

// The bound of its box a design variable sits at: within kBoundTolerance times the box's width
// of it (an optimiser ends on a bound or a rounding step short of it). An optimum there is
// where the box, not the objective, stopped it.
enum class BoundSide { none, lower, upper };
inline constexpr double kBoundTolerance = 1e-6;
std::string_view to_string(BoundSide b);  // "lower", "upper"; "none"
// Per variable, for a design vector (physical values, as start_design gives).
std::vector<BoundSide> bounds_reached(const DesignProblem& problem, std::span<const double> design);

// Does `problem` have gradients for every objective and constraint? (peak_std_speed has none.)
bool has_gradients(const DesignProblem& problem);

// The speeds the objective and the constraints name, sorted and unique; with the peak search
// grids when `with_search`.
std::vector<double> named_speeds(const DesignProblem& problem, bool with_search);

}  // namespace spinvar
