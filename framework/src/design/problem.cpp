#include "spinvar/design/problem.hpp"

#include <nlopt.h>

#include <algorithm>

#include "spinvar/common/contract.hpp"

namespace spinvar {
std::string_view to_string(DesignKind k) {
  return k == DesignKind::optimise ? "optimise" : "allocate";
}

std::string_view to_string(GradientSource g) {
  return g == GradientSource::exact ? "exact" : "differences";
}

std::string_view to_string(ObjectiveKind k) {
  switch (k) {
    case ObjectiveKind::max_std:
      return "max_std";
    case ObjectiveKind::mean_std:
      return "mean_std";
    case ObjectiveKind::std:
      return "std";
    case ObjectiveKind::change:
      return "change";
    case ObjectiveKind::cost:
      return "cost";
  }
  return "?";
}

std::string_view to_string(QuantityKind k) {
  switch (k) {
    case QuantityKind::frequency:
      return "frequency";
    case QuantityKind::natural_frequency:
      return "natural_frequency";
    case QuantityKind::damping_ratio:
      return "damping_ratio";
    case QuantityKind::std:
      return "std";
    case QuantityKind::peak_std_speed:
      return "peak_std_speed";
  }
  return "?";
}

namespace {

struct AlgorithmEntry {
  const char* name;
  nlopt_algorithm id;
  bool gradient, constraints, global;
};

// The algorithms spinvar drives: gradient-based ones get central-difference gradients.
constexpr AlgorithmEntry kAlgorithms[] = {
    {"LD_SLSQP", NLOPT_LD_SLSQP, true, true, false},
    {"LD_MMA", NLOPT_LD_MMA, true, true, false},
    {"LD_CCSAQ", NLOPT_LD_CCSAQ, true, true, false},
    {"LD_LBFGS", NLOPT_LD_LBFGS, true, false, false},
    {"LN_COBYLA", NLOPT_LN_COBYLA, false, true, false},
    {"LN_BOBYQA", NLOPT_LN_BOBYQA, false, false, false},
    {"LN_NELDERMEAD", NLOPT_LN_NELDERMEAD, false, false, false},
    {"LN_SBPLX", NLOPT_LN_SBPLX, false, false, false},
    {"GN_ISRES", NLOPT_GN_ISRES, false, true, true},
    {"GN_ORIG_DIRECT", NLOPT_GN_ORIG_DIRECT, false, true, true},
    {"GN_ORIG_DIRECT_L", NLOPT_GN_ORIG_DIRECT_L, false, true, true},
    {"GN_DIRECT", NLOPT_GN_DIRECT, false, false, true},
    {"GN_DIRECT_L", NLOPT_GN_DIRECT_L, false, false, true},
    {"GN_CRS2_LM", NLOPT_GN_CRS2_LM, false, false, true},
    {"GN_ESCH", NLOPT_GN_ESCH, false, false, true},
};

}  // namespace

std::optional<AlgorithmInfo> algorithm_info(std::string_view name) {
  for (const auto& a : kAlgorithms)
    if (name == a.name)
      return AlgorithmInfo{static_cast<int>(a.id), a.gradient, a.constraints, a.global};
  return std::nullopt;
}

std::vector<std::string> supported_algorithms() {
  std::vector<std::string> v;
  for (const auto& a : kAlgorithms) v.emplace_back(a.name);
  return v;
}

void OptimiserOptions::validate() const {
  constexpr std::string_view o = "OptimiserOptions";
  detail::check_option(algorithm_info(algorithm).has_value(), o, "algorithm", "'" + algorithm + "'",
                       "must be an NLopt algorithm spinvar supports");
  detail::check_option(starts >= 1, o, "starts", starts, "must be >= 1");
  detail::check_option(max_evaluations >= 1, o, "max_evaluations", max_evaluations, "must be >= 1");
  detail::check_option(xtol_rel >= 0, o, "xtol_rel", xtol_rel, "must be >= 0");
  detail::check_option(ftol_rel >= 0, o, "ftol_rel", ftol_rel, "must be >= 0");
  detail::check_option(max_seconds >= 0, o, "max_seconds", max_seconds, "must be >= 0");
  detail::check_option(constraint_tolerance > 0, o, "constraint_tolerance", constraint_tolerance,
                       "must be > 0");
  detail::check_option(difference_step > 0 && difference_step < 0.1, o, "difference_step",
                       difference_step, "must be in (0, 0.1)");
}

bool has_gradients(const DesignProblem& pr) {
  return std::none_of(pr.constraints.begin(), pr.constraints.end(), [](const ConstraintSpec& c) {
    return c.quantity == QuantityKind::peak_std_speed;
  });
}

std::vector<double> start_design(const DesignProblem& pr) {
  std::vector<double> x;
  for (const DesignVariable& v : pr.variables)
    x.push_back(pr.kind == DesignKind::optimise ? pr.parameters[v.parameter]
                                                : pr.tolerances.tolerances[v.tolerance].relative);
  return x;
}

std::string_view to_string(BoundSide b) {
  return b == BoundSide::lower ? "lower" : b == BoundSide::upper ? "upper" : "none";
}

std::vector<BoundSide> bounds_reached(const DesignProblem& pr, std::span<const double> design) {
  SPINVAR_THROW_UNLESS(design.size() == pr.variables.size(), "one value per design variable");
  std::vector<BoundSide> out;
  for (std::size_t i = 0; i < design.size(); ++i) {
    const DesignVariable& v = pr.variables[i];
    const double tol = kBoundTolerance * (v.upper - v.lower);
    out.push_back(design[i] <= v.lower + tol   ? BoundSide::lower
                  : design[i] >= v.upper - tol ? BoundSide::upper
                                               : BoundSide::none);
  }
  return out;
}

std::vector<double> named_speeds(const DesignProblem& pr, bool with_search) {
  std::vector<double> v;
  if (objective_needs_analysis(pr.objective.kind))
    v.insert(v.end(), pr.objective.speeds.begin(), pr.objective.speeds.end());
  for (const ConstraintSpec& c : pr.constraints) {
    if (c.quantity != QuantityKind::peak_std_speed)
      v.insert(v.end(), c.speeds.begin(), c.speeds.end());
    else if (with_search)
      v.insert(v.end(), c.search.begin(), c.search.end());
  }
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

}  // namespace spinvar
