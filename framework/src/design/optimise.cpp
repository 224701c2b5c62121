#include "spinvar/design/optimise.hpp"

#include <nlopt.h>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "common/parallel.hpp"
#include "spinvar/common/contract.hpp"
#include "spinvar/common/errors.hpp"
#include "spinvar/io/text_table.hpp"
#include "spinvar/uncertainty/sampling.hpp"

namespace spinvar {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using detail::kPenalty;
using detail::kViolated;

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

}  // namespace

namespace {

// One start's NLopt run: its own workspace, its own nlopt_opt, a cache so that the objective
// and constraint callbacks at the same point share one analysis.
struct StartRun {
  const Model* model = nullptr;
  const DesignProblem* problem = nullptr;
  double objective_scale = 1.0;
  bool gradient = false;
  int start = 0;
  Workspace ws;
  std::vector<double> cached_u;
  bool cached_grad = false;
  ScaledPoint cached;
  std::vector<HistoryRow> history;
  long analyses = 0;
  int evaluations = 0;
  long differenced = 0;  // points where an exact gradient was asked but differences were taken
  std::string differenced_reason;
  double best = kNaN;
  std::exception_ptr error;
  nlopt_opt opt = nullptr;
  std::atomic<long>* total = nullptr;
  std::function<void()> tick;
  const std::atomic<bool>* stop = nullptr;

  const ScaledPoint& point(const double* u, bool grad) {
    const std::size_t n = problem->variables.size();
    if (cached_u.size() == n && std::equal(u, u + n, cached_u.begin()) && (cached_grad || !grad))
      return cached;
    if (stop && stop->load(std::memory_order_relaxed))
      throw Interrupted("stopped in start " + std::to_string(start + 1) + " after " +
                        counted(evaluations, "evaluation"));
    cached =
        evaluate_scaled(*model, ws, *problem, std::span<const double>(u, n), grad, objective_scale);
    analyses += cached.analyses;
    if (!cached.differences_reason.empty() && differenced++ == 0)
      differenced_reason = cached.differences_reason;
    cached_u.assign(u, u + n);
    cached_grad = grad;
    return cached;
  }
};

double objective_cb(unsigned n, const double* u, double* grad, void* data) {
  auto* s = static_cast<StartRun*>(data);
  try {
    const ScaledPoint& p = s->point(u, grad != nullptr);
    if (grad)
      for (unsigned j = 0; j < n; ++j) grad[j] = p.objective_gradient(j);
    ++s->evaluations;
    HistoryRow h;
    h.start = s->start;
    h.evaluation = s->evaluations;
    h.objective = p.ok ? p.objective * s->objective_scale : kNaN;
    double viol = p.ok ? 0.0 : kViolated;
    for (Eigen::Index i = 0; i < p.constraints.size(); ++i) viol = std::max(viol, p.constraints(i));
    h.max_violation = viol;
    h.feasible = p.ok && viol <= s->problem->optimiser.constraint_tolerance;
    if (h.feasible && !(h.objective >= s->best)) s->best = h.objective;
    h.best = s->best;
    h.design = to_physical(*s->problem, std::span<const double>(u, n));
    s->history.push_back(std::move(h));
    if (s->total) ++*s->total;
    if (s->tick) s->tick();
    return p.objective;
  } catch (...) {
    s->error = std::current_exception();
    nlopt_force_stop(s->opt);
    return kPenalty;
  }
}

void constraints_cb(unsigned m, double* result, unsigned n, const double* u, double* grad,
                    void* data) {
  auto* s = static_cast<StartRun*>(data);
  try {
    const ScaledPoint& p = s->point(u, grad != nullptr);
    for (unsigned i = 0; i < m; ++i) {
      result[i] = p.constraints(i);
      if (grad)
        for (unsigned j = 0; j < n; ++j) grad[i * n + j] = p.constraint_gradient(i, j);
    }
  } catch (...) {
    s->error = std::current_exception();
    nlopt_force_stop(s->opt);
    for (unsigned i = 0; i < m; ++i) result[i] = kViolated;
  }
}

}  // namespace

void DesignRunOptions::validate() const {
  detail::check_option(threads >= 0, "DesignRunOptions", "threads", threads,
                       "must be >= 0 (0: all cores)");
}

DesignResult optimise_design(const Model& model, DesignProblem pr,
                             const DesignRunOptions& options) {
  const Clock::time_point t0 = Clock::now();
  options.validate();
  pr.optimiser.validate();
  pr.equilibrium.validate();
  const AlgorithmInfo alg = *algorithm_info(pr.optimiser.algorithm);
  const std::size_t n = pr.variables.size();
  if (n == 0) throw std::invalid_argument("no design variables");
  if (alg.gradient && !has_gradients(pr))
    throw std::invalid_argument("algorithm '" + pr.optimiser.algorithm +
                                "' needs gradients, but a peak_std_speed constraint has none "
                                "(the peak's speed jumps where two peaks trade places); use a "
                                "derivative-free algorithm such as LN_COBYLA or GN_ISRES");
  if (!alg.constraints && !pr.constraints.empty())
    throw std::invalid_argument("algorithm '" + pr.optimiser.algorithm +
                                "' handles bounds only, but the study has " +
                                std::to_string(pr.constraints.size()) +
                                " constraint(s); use LD_SLSQP, LD_MMA, LD_CCSAQ, LN_COBYLA or "
                                "GN_ISRES");
  const int threads = options.threads > 0 ? options.threads : tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(threads));

  DesignResult result;
  result.threads = threads;
  {
    Workspace ws;
    result.start = resolve_bands(model, ws, pr);
  }
  result.problem = pr;
  const double scale = result.start.status == Status::ok && std::isfinite(result.start.objective) &&
                               std::fabs(result.start.objective) > 1e-300
                           ? std::fabs(result.start.objective)
                           : 1.0;

  const std::vector<double> x0 = start_design(pr);
  const std::vector<double> u0 = to_unit(pr, x0);

  const int starts = pr.optimiser.starts;
  std::vector<std::unique_ptr<StartRun>> runs(static_cast<std::size_t>(starts));
  std::atomic<long> total{0};
  std::mutex progress_mutex;
  Clock::time_point last_report = Clock::now();
  std::atomic<int> finished{0};
  auto report = [&](bool force) {
    if (!options.progress) return;
    std::lock_guard<std::mutex> lock(progress_mutex);
    if (!force && since(last_report) < 0.5) return;
    last_report = Clock::now();
    std::ostringstream os;
    os << pr.optimiser.algorithm << ": " << finished.load() << "/" << starts << " starts done, "
       << counted(total.load(), "evaluation");
    options.progress(os.str());
  };

  result.starts.resize(static_cast<std::size_t>(starts));
  detail::parallel_for(0, starts, [&](int k) {
    auto run = std::make_unique<StartRun>();
    run->model = &model;
    run->problem = &pr;
    run->objective_scale = scale;
    run->gradient = alg.gradient;
    run->start = k;
    run->total = &total;
    run->tick = [&] { report(false); };
    run->stop = options.stop;
    std::vector<double> u(n);
    if (k == 0)
      u = u0;
    else
      halton_point(static_cast<std::uint64_t>(k), pr.optimiser.seed, u);
    StartResult sr;
    sr.initial = k == 0 ? x0 : to_physical(pr, u);

    nlopt_opt opt = nlopt_create(static_cast<nlopt_algorithm>(alg.id), static_cast<unsigned>(n));
    run->opt = opt;
    std::vector<double> lo(n, 0.0), hi(n, 1.0);
    nlopt_set_lower_bounds(opt, lo.data());
    nlopt_set_upper_bounds(opt, hi.data());
    nlopt_set_min_objective(opt, objective_cb, run.get());
    const std::size_t m = constraint_rows(pr);
    if (m > 0) {
      std::vector<double> tol(m, pr.optimiser.constraint_tolerance * 0.1);
      nlopt_add_inequality_mconstraint(opt, static_cast<unsigned>(m), constraints_cb, run.get(),
                                       tol.data());
    }
    nlopt_set_maxeval(opt, pr.optimiser.max_evaluations);
    if (pr.optimiser.xtol_rel > 0) nlopt_set_xtol_rel(opt, pr.optimiser.xtol_rel);
    if (pr.optimiser.ftol_rel > 0) nlopt_set_ftol_rel(opt, pr.optimiser.ftol_rel);
    if (pr.optimiser.max_seconds > 0) nlopt_set_maxtime(opt, pr.optimiser.max_seconds);
    // ISRES, ESCH and CRS draw random numbers: seed them per start for reproducible runs.
    nlopt_srand(pr.optimiser.seed * 1000003ull + static_cast<unsigned long>(k));
    double f = 0.0;
    const nlopt_result code = nlopt_optimize(opt, u.data(), &f);
    nlopt_destroy(opt);
    run->opt = nullptr;
    sr.result = nlopt_result_to_string(code);
    sr.final = to_physical(pr, u);
    sr.evaluation = evaluate_design(model, run->ws, pr, sr.final);
    sr.evaluations = run->evaluations;
    sr.analyses = run->analyses + 1;
    runs[static_cast<std::size_t>(k)] = std::move(run);
    result.starts[static_cast<std::size_t>(k)] = std::move(sr);
    ++finished;
    report(false);
  });
  for (const auto& r : runs)
    if (r->error) std::rethrow_exception(r->error);

  // The best: feasible first, then the lowest objective, then the lowest start index.
  int best = 0;
  auto better = [](const DesignEvaluation& a, const DesignEvaluation& b) {
    if (a.feasible != b.feasible) return a.feasible;
    if (a.feasible) return a.objective < b.objective;
    return a.max_violation < b.max_violation;
  };
  for (int k = 1; k < starts; ++k)
    if (better(result.starts[static_cast<std::size_t>(k)].evaluation,
               result.starts[static_cast<std::size_t>(best)].evaluation))
      best = k;
  result.best_start = best;
  result.optimum = result.starts[static_cast<std::size_t>(best)].evaluation;
  for (const auto& r : runs) {
    result.history.insert(result.history.end(), r->history.begin(), r->history.end());
    result.evaluations += r->evaluations;
  }
  for (const auto& s : result.starts) result.analyses += s.analyses;
  if (alg.gradient) {
    result.gradients = to_string(pr.optimiser.gradients);
    if (pr.optimiser.gradients == GradientSource::differences)
      result.gradient_note = "asked for (optimiser.gradients)";
    long differenced = 0;
    for (const auto& r : runs) {
      if (r->differenced > 0 && differenced == 0) result.gradient_note = r->differenced_reason;
      differenced += r->differenced;
    }
    if (differenced > 0)
      result.gradient_note =
          "differences at " + counted(static_cast<std::size_t>(differenced), "point") +
          " where an exact gradient could not be formed (first: " + result.gradient_note + ")";
  }
  report(true);
  result.seconds = since(t0);
  return result;
}

}  // namespace spinvar
