#pragma once
// A robust-design study from start to finish: the optimisation, the first-order profiles and
// variance contributions before and after, and the Monte Carlo check of the optimum.
#include <string>
#include <vector>

#include "spinvar/design/optimise.hpp"
#include "spinvar/methods/results.hpp"
#include "spinvar/study/design_study.hpp"

namespace spinvar {

// Monte Carlo at one speed of the optimum against its first-order moments.
struct CheckPoint {
  double speed = 0.0;
  int mode = 0;  // 0-based
  Status status = Status::ok;
  double first_order_mean = 0.0, first_order_std = 0.0;
  double mean = 0.0, std = 0.0, mean_se = 0.0, std_se = 0.0;
  double std_z = 0.0;   // |std - first-order std| / std_se
  double mean_z = 0.0;  // |mean - nominal| / mean_se
  bool agrees = false;  // std_z <= kCheckSigmas and the Monte Carlo point is ok
};
inline constexpr double kCheckSigmas = 3.0;

struct MonteCarloCheckResult {
  bool run = false;
  std::size_t samples = 0;
  std::uint64_t seed = 0;
  std::vector<CheckPoint> points;
  bool agrees = false;  // at every point
  double seconds = 0.0;
};

struct DesignStudyResult {
  std::string study, plugin;
  DesignKind kind = DesignKind::optimise;
  std::string algorithm;
  std::vector<std::string> variable_names;   // one per design variable
  std::vector<std::string> parameter_names;  // the model's
  std::vector<std::string> parameter_units;  // the model's, "N/m"
  std::vector<std::string> tolerance_names;  // the case's toleranced parameters
  DesignResult result;                       // its problem as run, bands resolved
  int profile_mode = 0;                      // 0-based
  std::vector<ProfilePoint> profile_start, profile_optimum;
  std::vector<ContributionRow> contributions;  // case "start" or "optimum"
  MonteCarloCheckResult check;
  double seconds = 0.0;
  boost::json::object settings;
};

DesignStudyResult run_design_study(const Model& model, const DesignStudy& study,
                                   const DesignRunOptions& options = {});

}  // namespace spinvar
