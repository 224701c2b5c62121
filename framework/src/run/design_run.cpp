#include "spinvar/run/design_run.hpp"

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "spinvar/uncertainty/contributions.hpp"
#include "spinvar/uncertainty/monte_carlo.hpp"

namespace spinvar {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The speeds to draw: the named ones and a margin of a quarter of their span on each side.
std::vector<double> profile_speeds(const DesignProblem& pr) {
  std::vector<double> v = named_speeds(pr, true);
  if (v.empty()) return v;
  const double lo = v.front(), hi = v.back();
  const double span = hi > lo ? hi - lo : std::max(hi, 1.0);
  const double a = std::max(0.0, lo - 0.25 * span), b = hi + 0.25 * span;
  constexpr int n = 121;
  for (int i = 0; i < n; ++i) v.push_back(a + (b - a) * i / (n - 1));
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

int profile_mode(const DesignProblem& pr) {
  const ObjectiveKind k = pr.objective.kind;
  if (k == ObjectiveKind::max_std || k == ObjectiveKind::mean_std || k == ObjectiveKind::std)
    return pr.objective.mode;
  for (const ConstraintSpec& c : pr.constraints)
    if (c.quantity == QuantityKind::std || c.quantity == QuantityKind::peak_std_speed)
      return c.mode;
  return pr.constraints.empty() ? 0 : pr.constraints.front().mode;
}

void add_contributions(DesignStudyResult& r, const std::string& design,
                       const std::vector<ProfilePoint>& profile, const ToleranceCase& c,
                       const std::vector<double>& at) {
  const Eigen::MatrixXd cov = covariance(c);
  for (const ProfilePoint& pt : profile) {
    if (!std::binary_search(at.begin(), at.end(), pt.speed)) continue;
    if (pt.gradient.size() != cov.rows()) continue;
    const std::vector<Contribution> parts = contributions(pt.gradient, cov);
    for (std::size_t i = 0; i < parts.size(); ++i)
      r.contributions.push_back({design, pt.speed, r.profile_mode + 1,
                                 r.parameter_names[c.tolerances[i].parameter], parts[i].sensitivity,
                                 parts[i].std_part, parts[i].share});
  }
}

}  // namespace

DesignStudyResult run_design_study(const Model& model, const DesignStudy& study,
                                   const DesignRunOptions& options) {
  const Clock::time_point t0 = Clock::now();
  options.validate();
  check_design_study(study, model);
  // The Monte Carlo check as well as the starts keep to the thread count asked for.
  const int threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(threads));
  DesignStudyResult r;
  r.study = study.name;
  r.plugin = model.name();
  r.kind = study.problem.kind;
  r.algorithm = study.problem.optimiser.algorithm;
  r.settings = study.source;
  for (const auto& p : model.parameters().all()) {
    r.parameter_names.push_back(p.name);
    r.parameter_units.push_back(p.unit);
  }
  for (const DesignVariable& v : study.problem.variables)
    r.variable_names.push_back(model.parameters()[v.parameter].name);
  for (const Tolerance& t : study.problem.tolerances.tolerances)
    r.tolerance_names.push_back(model.parameters()[t.parameter].name);

  r.result = optimise_design(model, study.problem, options);
  const DesignProblem& pr = r.result.problem;  // its bands resolved once, by the optimiser

  // Profiles and contributions, before and after.
  r.profile_mode = profile_mode(pr);
  const std::vector<double> speeds = profile_speeds(pr);
  Workspace ws;
  const DesignEvaluation& s = r.result.start;
  const DesignEvaluation& o = r.result.optimum;
  r.profile_start = first_order_profile(model, ws, s.parameters, s.tolerances, r.profile_mode,
                                        speeds, pr.equilibrium, pr.continuation_step);
  r.profile_optimum = first_order_profile(model, ws, o.parameters, o.tolerances, r.profile_mode,
                                          speeds, pr.equilibrium, pr.continuation_step);
  add_contributions(r, "start", r.profile_start, s.tolerances, speeds);
  add_contributions(r, "optimum", r.profile_optimum, o.tolerances, speeds);

  // Monte Carlo at the optimum: the objective's and constraints' speeds, and the peaks found.
  if (study.check.enabled) {
    const Clock::time_point tc = Clock::now();
    MonteCarloCheckResult& mc = r.check;
    mc.run = true;
    mc.samples = study.check.samples;
    mc.seed = study.check.seed;
    std::vector<double> at = named_speeds(pr, false);
    for (const ConstraintValue& cv : o.constraints)
      if (cv.quantity == QuantityKind::peak_std_speed && std::isfinite(cv.speed))
        at.push_back(cv.speed);
    std::sort(at.begin(), at.end());
    at.erase(std::unique(at.begin(), at.end()), at.end());
    const std::vector<double> path = continuation_path(at, pr.continuation_step);
    const std::vector<int> modes{r.profile_mode};
    MonteCarloOptions mo;
    mo.samples = mc.samples;
    mo.seed = mc.seed;
    mo.stop = options.stop;
    if (options.progress)
      mo.progress = [&](std::size_t done, std::size_t total) {
        if (done % std::max<std::size_t>(1, total / 10) == 0 || done == total)
          options.progress("monte carlo check: " + std::to_string(done) + "/" +
                           std::to_string(total) + " samples");
      };
    const MonteCarloResult res =
        monte_carlo(model, o.parameters, path, modes, o.tolerances, mo, pr.equilibrium);
    const std::vector<ProfilePoint> fo =
        first_order_profile(model, ws, o.parameters, o.tolerances, r.profile_mode, at,
                            pr.equilibrium, pr.continuation_step);
    mc.agrees = !at.empty();
    for (std::size_t i = 0; i < at.size(); ++i) {
      const auto j =
          static_cast<std::size_t>(std::find(path.begin(), path.end(), at[i]) - path.begin());
      const MonteCarloPoint& pt = res.points[j][0];
      CheckPoint cp;
      cp.speed = at[i];
      cp.mode = r.profile_mode;
      cp.status = fo[i].status != Status::ok ? fo[i].status : pt.status;
      cp.first_order_mean = fo[i].frequency;
      cp.first_order_std = fo[i].std;
      cp.mean = pt.mean;
      cp.std = pt.std;
      cp.mean_se = pt.mean_se;
      cp.std_se = pt.std_se;
      cp.std_z = pt.std_se > 0 ? std::fabs(pt.std - fo[i].std) / pt.std_se : 0.0;
      cp.mean_z = pt.mean_se > 0 ? std::fabs(pt.mean - fo[i].frequency) / pt.mean_se : 0.0;
      cp.agrees = cp.status == Status::ok && std::isfinite(cp.std_z) && cp.std_z <= kCheckSigmas;
      mc.agrees = mc.agrees && cp.agrees;
      mc.points.push_back(cp);
    }
    mc.seconds = since(tc);
  }
  r.seconds = since(t0);
  return r;
}

}  // namespace spinvar
