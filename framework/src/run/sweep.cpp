#include "spinvar/run/sweep.hpp"

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <ctime>
#include <iterator>
#include <limits>

#include "common/parallel.hpp"
#include "spinvar/analysis/critical_speed.hpp"
#include "spinvar/common/contract.hpp"
#include "spinvar/common/errors.hpp"
#include "spinvar/io/text_table.hpp"
#include "spinvar/methods/method_context.hpp"
#include "spinvar/model/uncertainty.hpp"

namespace spinvar {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// CPU time of the whole process (every thread), seconds.
double cpu_now() {
  timespec ts{};
  ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Wall time, CPU time and model evaluations of one shared step of the nominal path.
struct StepCost {
  double seconds = 0.0;
  long evaluations = 0;
  double cpu = 0.0;
};

// Everything the study asks that the model cannot give is an input error, before any work.
// Returns what the methods need together.
MethodNeeds check(const Model& model, const Study& study, const RunOptions& opt) {
  opt.validate();
  const std::string file = study.file.string();
  model.check_parameters(study.parameters);
  MethodNeeds needs;
  const std::size_t dof =
      model.coordinates() - static_cast<std::size_t>(model.topology().constraints);
  for (std::size_t i = 0; i < study.modes.size(); ++i) {
    if (study.modes[i] < 0 || static_cast<std::size_t>(study.modes[i]) >= dof)
      throw InputError(file, "modes[" + std::to_string(i) + "]",
                       "model '" + model.name() + "' has " + counted(dof, "mode") + ", got mode " +
                           std::to_string(study.modes[i] + 1));
  }
  for (std::size_t k = 0; k < study.methods.size(); ++k) {
    const Method* m = study.methods[k].method;
    if (m == nullptr || m->run == nullptr)
      throw std::invalid_argument("run_study: methods[" + std::to_string(k) + "] has no method");
    if (m->needs.closed_form && !model.plugin().has_reference())
      throw InputError(file, "methods[" + std::to_string(k) + "]",
                       "plugin '" + model.name() + "' has no closed-form reference");
    needs.nominal_path |= m->needs.nominal_path || m->needs.sensitivities;
    needs.sensitivities |= m->needs.sensitivities;
    needs.closed_form |= m->needs.closed_form;
  }
  return needs;
}

// A run that would not fit is refused before any work, with the estimate.
void check_memory(const Model& model, const Study& study, const RunOptions& opt, int threads) {
  const std::size_t need = estimate_memory(model, study, threads);
  const std::size_t limit = opt.memory_limit > 0 ? opt.memory_limit : default_memory_limit();
  constexpr double MiB = 1024.0 * 1024.0;
  if (need > limit)
    throw InputError(
        study.file.string(), "",
        "expected a run within the memory limit of " +
            std::to_string(static_cast<long long>(std::ceil(limit / MiB))) +
            " MiB, got an estimate of " +
            std::to_string(static_cast<long long>(std::ceil(need / MiB))) + " MiB (" +
            counted(study.speeds.size(), "speed") + " x " + counted(study.modes.size(), "mode") +
            " x " + counted(study.cases.size(), "case") + " x " +
            counted(study.methods.size(), "method") + ", " + counted(threads, "thread") + ")");
}

// The nominal CSV's rows: equilibrium outputs and each reported mode at each speed.
std::vector<NominalRow> nominal_rows(const Model& model, const Study& study,
                                     const NominalPath& path) {
  std::vector<NominalRow> rows(study.speeds.size());
  std::vector<double> out(model.output_names().size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Equilibrium& e = path.equilibria[i];
    const ModalResult& modal = path.modal[i];
    NominalRow& row = rows[i];
    row.speed = study.speeds[i];
    row.status = e.status;
    row.stable = e.stable;
    if (e.status != Status::no_equilibrium) {
      model.outputs(study.parameters, std::span<const double>(e.q.data(), e.q.size()), out);
      row.outputs = out;
    }
    for (int m : study.modes) {
      const auto mi = static_cast<std::size_t>(m);
      const Status st = mode_status(path, i, mi);
      const bool has = mi < modal.modes.size();
      row.mode_status.push_back(st);
      row.frequencies.push_back(has ? modal.modes[mi].frequency : kNaN);  // 0 if overdamped
      row.damping_ratios.push_back(has ? modal.modes[mi].damping_ratio : kNaN);
    }
  }
  return rows;
}

// Every variable toleranced in some case, once each, sorted (the sensitivities' columns).
std::vector<std::size_t> toleranced_variables(const Study& study) {
  std::vector<std::size_t> variables;
  for (const auto& c : study.cases)
    for (const auto& tol : c.tolerances) variables.push_back(tol.parameter);
  std::sort(variables.begin(), variables.end());
  variables.erase(std::unique(variables.begin(), variables.end()), variables.end());
  return variables;
}

// Sensitivities to every variable toleranced in some case, once for all cases.
StepCost add_sensitivities(const Model& model, const Study& study, NominalPath& path) {
  const Clock::time_point t = Clock::now();
  const double c0 = cpu_now();
  std::vector<std::size_t> variables = toleranced_variables(study);
  const std::size_t ns = study.speeds.size();
  std::vector<std::size_t> at(ns);
  for (std::size_t i = 0; i < ns; ++i) at[i] = i;
  Workspace ws;
  spinvar::add_sensitivities(model, ws, study.parameters, path, std::move(variables), at, true);
  return {since(t), static_cast<long>(ns), cpu_now() - c0};
}

// The plugin's closed form at every speed.
StepCost add_references(const Model& model, const Study& study, NominalPath& path) {
  const Clock::time_point t = Clock::now();
  const double c0 = cpu_now();
  const std::size_t ns = study.speeds.size();
  path.references.resize(ns);
  detail::parallel_for(std::size_t{0}, ns, [&](std::size_t i) {
    path.references[i] = model.reference(study.parameters, study.speeds[i]);
  });
  return {since(t), static_cast<long>(ns), cpu_now() - c0};
}

// The Campbell diagram's crossings on the nominal path, each with its first-order std per case.
void add_critical_speeds(const Model& model, const Study& study, const NominalPath& path,
                         const RunOptions& opt, StudyResult& r) {
  const std::vector<std::size_t> variables = toleranced_variables(study);
  Workspace ws;
  const std::vector<CriticalSpeed> found =
      critical_speeds(model, ws, study.parameters, path, study.modes, study.engine_orders,
                      variables, opt.equilibrium);
  for (const ToleranceCase& c : study.cases) {
    const Eigen::MatrixXd cov = covariance(c);
    for (const CriticalSpeed& x : found) {
      CriticalSpeedRow row{c.name, x.mode + 1, x.order, x.speed, kNaN, x.status};
      if (x.status == Status::ok) {
        Eigen::VectorXd g(static_cast<Eigen::Index>(c.tolerances.size()));
        for (std::size_t j = 0; j < c.tolerances.size(); ++j) {
          const auto at =
              std::lower_bound(variables.begin(), variables.end(), c.tolerances[j].parameter);
          g(static_cast<Eigen::Index>(j)) = x.gradient(at - variables.begin());
        }
        row.std = std::sqrt(std::max(0.0, g.dot(cov * g)));
      }
      r.critical_speeds.push_back(row);
    }
  }
}

// The shared steps' cost charged to a method: each step it needs, once for the study.
StepCost shared_cost(const MethodNeeds& needs, const StepCost& nominal, const StepCost& sens,
                     const StepCost& refs) {
  StepCost c;
  if (needs.nominal_path || needs.sensitivities) c.seconds += nominal.seconds, c.cpu += nominal.cpu;
  if (needs.sensitivities)
    c.seconds += sens.seconds, c.evaluations += sens.evaluations, c.cpu += sens.cpu;
  if (needs.closed_form)
    c.seconds += refs.seconds, c.evaluations += refs.evaluations, c.cpu += refs.cpu;
  return c;
}

// The result's description of the study, before anything is computed.
StudyResult result_header(const Model& model, const Study& study, int threads) {
  StudyResult r;
  r.study = study.name;
  r.plugin = model.name();
  r.output_names = model.output_names();
  r.output_units = model.output_units();
  for (int m : study.modes) r.modes.push_back(m + 1);
  r.quantities = study.quantities;
  for (const auto& c : study.cases) r.cases.push_back(c.name);
  for (const auto& m : study.methods) r.methods.emplace_back(m.name());
  r.threads = threads;
  r.settings = study.source;
  r.paper = study.paper;
  r.units = study.units;
  r.engine_orders = study.engine_orders;
  return r;
}

// Seconds at least between checkpoint writes, after a sampling run's folded block or a finished
// run (a stop writes it at once): a crash loses no more than that, and a study of quick runs
// does not spend as long writing its checkpoint as computing them.
constexpr double kCheckpointInterval = 2.0;

// Method k's run for case ci through the checkpoint, if any: a run finished before is read back,
// a sampling run resumes from its folded blocks, and a stop request ends the study with the
// checkpoint written. `time` is the run's own, the earlier blocks' included and the checkpoint's
// writing not (that is the study's, not the method's); `written` the checkpoint's last write.
MethodOutput run_resumable(const Study& study, const MethodSpec& spec, const MethodContext& context,
                           std::size_t ci, std::size_t k, const RunOptions& opt, RunTime& time,
                           Clock::time_point& written) {
  Checkpoint* ck = opt.checkpoint;
  RunTime prior;  // the time of a run (or its blocks) read back from the checkpoint
  if (ck)
    if (const Checkpoint::Finished* f = ck->finished(ci, k)) {
      time = f->time;
      return f->output;
    }
  const std::string what = std::string(spec.name()) + ", case " + study.cases[ci].name;
  auto interrupt = [&](const std::string& where) {
    std::string m = "stopped " + where;
    if (ck) {
      ck->write();
      m += "; " + std::to_string(ck->finished_count()) + " of " +
           std::to_string(study.cases.size() * study.methods.size()) +
           " method runs finished, kept with the finished blocks of samples in " +
           ck->file().string();
    }
    throw Interrupted(m);
  };
  if (opt.stop && opt.stop->load()) interrupt("before " + what);
  SamplingCheckpoint sc;
  sc.stop = opt.stop;
  if (ck)
    if (const Checkpoint::Partial* p = ck->partial(ci, k)) {
      sc.resume = p->state;
      prior = p->time;
    }
  const Clock::time_point t = Clock::now();
  const double c0 = cpu_now();
  auto so_far = [&] { return RunTime{prior.wall + since(t), prior.cpu + cpu_now() - c0}; };
  auto write_if_due = [&] {
    if (since(written) < kCheckpointInterval) return;
    ck->write();
    written = Clock::now();
  };
  std::size_t folded = sc.resume ? sc.resume->samples : 0;
  sc.folded = [&](const SampleReduction& s) {
    folded = s.samples;
    if (!ck) return;
    ck->set_partial(ci, k, s, so_far());
    write_if_due();
  };
  MethodContext cx = context;
  cx.sampling = &sc;
  MethodOutput out = spec.method->run(cx, study.cases[ci], spec.options);
  time = so_far();
  if (out.interrupted) interrupt("in " + what + " after " + std::to_string(folded) + " samples");
  if (ck) {
    ck->finish(ci, k, out, time);
    write_if_due();
  }
  return out;
}

// The timing line `name`, made (after the others) where there is none yet.
MethodTiming& timing_line(StudyResult& r, const std::string& name) {
  for (MethodTiming& t : r.timings)
    if (t.method == name) return t;
  return r.timings.emplace_back(MethodTiming{name});
}

// Each method once per case, case-major, into r.rows and r.timings. A method's time is the
// shared steps it needs (`shared[k]`, once for the study) plus its own runs, less the parts it
// timed on its own (MethodPart), which get lines of their own after the methods' (their CPU
// time the run's in proportion to their wall time), in r.timings and after all the cases' in
// r.case_timings; each row gets the time of its case's run, parts included, and shared steps
// spread over the case's rows.
void run_methods(const Study& study, const MethodContext& context,
                 const std::vector<StepCost>& shared, const RunOptions& opt, StudyResult& r) {
  const std::size_t points = context.speeds.size() * context.modes.size();
  for (std::size_t k = 0; k < study.methods.size(); ++k)
    r.timings.push_back({std::string(study.methods[k].name()), shared[k].seconds,
                         shared[k].evaluations, shared[k].cpu});
  std::vector<CaseTiming> part_lines;
  Clock::time_point written = Clock::now();
  for (const ToleranceCase& c : study.cases)
    for (std::size_t k = 0; k < study.methods.size(); ++k) {
      const MethodSpec& spec = study.methods[k];
      RunTime own;
      MethodOutput out =
          run_resumable(study, spec, context, &c - study.cases.data(), k, opt, own, written);
      const std::size_t rows_per_case =
          points * (spec.method->frequency_only ? 1 : context.quantities.size());
      assert(out.rows.size() == rows_per_case);
      const double per_row = (shared[k].seconds + own.wall) / static_cast<double>(rows_per_case);
      const double cpu_per_wall = own.wall > 0 ? own.cpu / own.wall : 1.0;
      for (const MethodPart& p : out.parts) {
        const std::string name = std::string(spec.name()) + "_" + p.name;
        const double cpu = p.seconds * cpu_per_wall;
        own.wall -= p.seconds;
        own.cpu -= cpu;
        MethodTiming& line = timing_line(r, name);
        line.seconds += p.seconds;
        line.cpu_seconds += cpu;
        part_lines.push_back({c.name, name, p.seconds, cpu, 0});
      }
      r.timings[k].seconds += own.wall;
      r.timings[k].cpu_seconds += own.cpu;
      r.timings[k].evaluations += out.evaluations;
      r.case_timings.push_back({c.name, std::string(spec.name()), shared[k].seconds + own.wall,
                                shared[k].cpu + own.cpu, shared[k].evaluations + out.evaluations});
      for (MomentRow& row : out.rows) {
        row.seconds = per_row;
        r.rows.push_back(std::move(row));
      }
      std::move(out.contributions.begin(), out.contributions.end(),
                std::back_inserter(r.contributions));
    }
  r.case_timings.insert(r.case_timings.end(), part_lines.begin(), part_lines.end());
}

}  // namespace

void RunOptions::validate() const {
  detail::check_option(threads >= 0, "RunOptions", "threads", threads,
                       "must be >= 0 (0: all cores)");
  equilibrium.validate();
}

StudyResult run_study(const Model& model, const Study& study, const RunOptions& opt) {
  const Clock::time_point start = Clock::now();
  const MethodNeeds needs = check(model, study, opt);
  const int threads = opt.threads > 0 ? opt.threads : tbb::info::default_concurrency();
  check_memory(model, study, opt, threads);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(threads));
  auto say = [&](const std::string& s) {
    if (opt.progress) opt.progress(s);
  };
  const std::size_t ns = study.speeds.size();
  StudyResult r = result_header(model, study, threads);

  // The nominal path is always followed: the nominal CSV reports it. The other shared steps
  // only when a method needs them.
  const Clock::time_point t = Clock::now();
  const double c0 = cpu_now();
  Workspace ws;
  NominalPath path = follow_path(model, ws, study.parameters, study.speeds, opt.equilibrium);
  const StepCost nominal_cost{since(t), 0, cpu_now() - c0};
  r.nominal = nominal_rows(model, study, path);
  StepCost sens_cost, refs_cost;
  if (needs.sensitivities) {
    say("first order: sensitivities at " + counted(ns, "speed"));
    sens_cost = add_sensitivities(model, study, path);
  }
  if (needs.closed_form) {
    say("analytic: closed form at " + counted(ns, "speed"));
    refs_cost = add_references(model, study, path);
  }

  std::vector<StepCost> shared;
  for (const MethodSpec& spec : study.methods)
    shared.push_back(shared_cost(spec.method->needs, nominal_cost, sens_cost, refs_cost));
  const MethodContext context{
      model,           study.parameters, study.speeds, study.modes,     path,
      opt.equilibrium, opt.progress,     nullptr,      study.quantities};
  run_methods(study, context, shared, opt, r);
  if (!study.engine_orders.empty()) {
    say("critical speeds: crossings with " + counted(study.engine_orders.size(), "engine order"));
    add_critical_speeds(model, study, path, opt, r);
  }
  r.seconds = since(start);
  return r;
}

}  // namespace spinvar
