#include "spinvar/sweep.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <limits>

#include "spinvar/errors.hpp"
#include "spinvar/linearisation.hpp"
#include "spinvar/modal.hpp"
#include "spinvar/moments.hpp"
#include "spinvar/monte_carlo.hpp"
#include "spinvar/sensitivity.hpp"

namespace spinvar {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Status of one reported mode at one nominal point.
Status mode_status(const Equilibrium& e, const ModalResult& m, std::size_t mode) {
  if (e.status != Status::ok) return e.status;
  if (m.status != Status::ok) return m.status;
  if (mode >= m.modes.size()) return Status::failed;
  return m.modes[mode].status;
}

}  // namespace

StudyResult run_study(const Model& model, const Study& study, const RunOptions& opt) {
  const Clock::time_point start = Clock::now();
  opt.equilibrium.validate();
  const int threads = opt.threads > 0 ? opt.threads : tbb::info::default_concurrency();
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(threads));
  const std::string file = study.file.string();
  model.check_parameters(study.parameters);
  const std::vector<double>& p = study.parameters;
  const std::vector<double>& speeds = study.speeds;
  const std::size_t ns = speeds.size();
  const std::size_t dof =
      model.coordinates() - static_cast<std::size_t>(model.topology().constraints);
  std::vector<int> modes;  // 0-based
  for (std::size_t i = 0; i < study.modes.size(); ++i) {
    if (study.modes[i] < 1 || static_cast<std::size_t>(study.modes[i]) > dof)
      throw InputError(file, "modes[" + std::to_string(i) + "]",
                       "model '" + model.name() + "' has " + std::to_string(dof) +
                           " modes, got mode " + std::to_string(study.modes[i]));
    modes.push_back(study.modes[i] - 1);
  }
  const std::size_t nm = modes.size();
  bool want_first = false, want_analytic = false;
  for (std::size_t k = 0; k < study.methods.size(); ++k) {
    want_first |= study.methods[k].kind == MethodKind::first_order;
    if (study.methods[k].kind == MethodKind::analytic) {
      want_analytic = true;
      if (!model.plugin().has_reference())
        throw InputError(file, "methods[" + std::to_string(k) + "]",
                         "plugin '" + model.name() + "' has no closed-form reference");
    }
  }
  auto say = [&](const std::string& s) {
    if (opt.progress) opt.progress(s);
  };

  StudyResult r;
  r.study = study.name;
  r.plugin = model.name();
  r.output_names = model.output_names();
  r.modes = study.modes;
  for (const auto& c : study.cases) r.cases.push_back(c.name);
  for (const auto& m : study.methods) r.methods.emplace_back(method_name(m.kind));
  r.threads = threads;
  r.settings = study.source;

  // The nominal path: continuation is sequential along the speed.
  const Clock::time_point t_nominal = Clock::now();
  Workspace ws;
  const std::vector<Equilibrium> path = follow_equilibrium(model, ws, p, speeds, opt.equilibrium);
  std::vector<Linearisation> lin(ns);
  std::vector<ModalResult> modal(ns);
  for (std::size_t i = 0; i < ns; ++i) {
    lin[i] = linearise(path[i]);
    modal[i] = modal_analysis(lin[i]);
    if (i > 0 && modal[i].status == Status::ok && modal[i - 1].status == Status::ok)
      track_modes(modal[i - 1], modal[i]);
  }
  const double nominal_seconds = since(t_nominal);
  r.nominal.resize(ns);
  std::vector<double> out(r.output_names.size());
  for (std::size_t i = 0; i < ns; ++i) {
    NominalRow& row = r.nominal[i];
    row.speed = speeds[i];
    row.status = path[i].status;
    row.stable = path[i].stable;
    if (path[i].status != Status::no_equilibrium) {
      model.plugin().outputs(p, std::span<const double>(path[i].q.data(), path[i].q.size()), out);
      row.outputs = out;
    }
    for (int m : modes) {
      const auto mi = static_cast<std::size_t>(m);
      const Status st = mode_status(path[i], modal[i], mi);
      const bool has = mi < modal[i].modes.size();
      row.mode_status.push_back(st);
      row.frequencies.push_back(has && st != Status::overdamped ? modal[i].modes[mi].frequency
                                                                : kNaN);
      row.damping_ratios.push_back(has ? modal[i].modes[mi].damping_ratio : kNaN);
    }
  }

  // Every variable toleranced in some case: sensitivities are computed once for all cases.
  std::vector<std::size_t> vars;
  for (const auto& c : study.cases)
    for (const auto& t : c.tolerances) vars.push_back(t.parameter);
  std::sort(vars.begin(), vars.end());
  vars.erase(std::unique(vars.begin(), vars.end()), vars.end());
  auto column_of = [&](std::size_t param) {
    return static_cast<Eigen::Index>(std::lower_bound(vars.begin(), vars.end(), param) -
                                     vars.begin());
  };

  std::vector<Sensitivity> sens;
  double first_seconds = 0.0;
  if (want_first) {
    say("first order: sensitivities at " + std::to_string(ns) + " speeds");
    const Clock::time_point t = Clock::now();
    sens.resize(ns);
    tbb::enumerable_thread_specific<Workspace> tls;
    tbb::parallel_for(std::size_t{0}, ns, [&](std::size_t i) {
      sens[i] = sensitivities(model, tls.local(), p, speeds[i], path[i], lin[i], modal[i], vars);
    });
    first_seconds = nominal_seconds + since(t);
  }
  std::vector<ReferencePoint> refs;
  double analytic_seconds = 0.0;
  if (want_analytic) {
    say("analytic: closed form at " + std::to_string(ns) + " speeds");
    const Clock::time_point t = Clock::now();
    refs.resize(ns);
    tbb::parallel_for(std::size_t{0}, ns,
                      [&](std::size_t i) { refs[i] = model.plugin().reference(p, speeds[i]); });
    analytic_seconds = since(t);
  }

  std::vector<double> mc_seconds(study.methods.size(), 0.0);
  std::vector<long> mc_evals(study.methods.size(), 0);
  for (const ToleranceCase& c : study.cases) {
    const Eigen::MatrixXd cov = covariance(c);
    const auto nt = static_cast<Eigen::Index>(c.tolerances.size());
    for (std::size_t k = 0; k < study.methods.size(); ++k) {
      const MethodSpec& method = study.methods[k];
      const std::string name(method_name(method.kind));
      if (method.kind == MethodKind::monte_carlo) {
        MonteCarloOptions mo;
        mo.samples = method.samples;
        mo.seed = method.seed;
        const std::string label = "monte carlo, case " + c.name;
        mo.progress = [&](std::size_t done, std::size_t total) {
          if (done % std::max<std::size_t>(1, total / 10) == 0 || done == total)
            say(label + ": " + std::to_string(done) + "/" + std::to_string(total) + " samples");
        };
        const Clock::time_point t = Clock::now();
        const MonteCarloResult mc = monte_carlo(model, p, speeds, modes, c, mo, opt.equilibrium);
        const double secs = since(t);
        mc_seconds[k] += secs;
        mc_evals[k] += static_cast<long>(mo.samples * ns);
        for (std::size_t i = 0; i < ns; ++i)
          for (std::size_t m = 0; m < nm; ++m) {
            const MonteCarloPoint& pt = mc.points[i][m];
            r.rows.push_back({c.name, speeds[i], modes[m] + 1, name, pt.mean, pt.std, pt.mean_se,
                              pt.std_se, pt.damping_ratio, pt.evaluations,
                              secs / static_cast<double>(ns * nm), pt.status});
          }
        continue;
      }
      for (std::size_t i = 0; i < ns; ++i)
        for (std::size_t m = 0; m < nm; ++m) {
          const auto mi = static_cast<std::size_t>(modes[m]);
          Eigen::VectorXd g(nt);
          double nominal = kNaN;
          Status st;
          double zeta = kNaN;
          double secs;
          if (method.kind == MethodKind::first_order) {
            st = mode_status(path[i], modal[i], mi);
            if (st == Status::ok && sens[i].dfrequency.rows() > static_cast<Eigen::Index>(mi)) {
              nominal = modal[i].modes[mi].frequency;
              zeta = modal[i].modes[mi].damping_ratio;
              for (Eigen::Index j = 0; j < nt; ++j)
                g(j) = sens[i].dfrequency(
                    static_cast<Eigen::Index>(mi),
                    column_of(c.tolerances[static_cast<std::size_t>(j)].parameter));
            } else if (st == Status::ok) {
              st = sens[i].status == Status::ok ? Status::failed : sens[i].status;
            }
            secs = first_seconds / static_cast<double>(ns * nm);
          } else {
            const ReferencePoint& ref = refs[i];
            st = ref.status;
            if (st == Status::ok && mi < ref.modes.size()) {
              st = ref.modes[mi].status;
              nominal = ref.modes[mi].frequency;
              zeta = ref.modes[mi].damping_ratio;
              for (Eigen::Index j = 0; j < nt; ++j)
                g(j) =
                    ref.modes[mi].dfrequency[c.tolerances[static_cast<std::size_t>(j)].parameter];
            } else if (st == Status::ok) {
              st = Status::failed;
            }
            secs = analytic_seconds / static_cast<double>(ns * nm);
          }
          const FirstOrderMoment fm = first_order_moment(nominal, g, cov, st);
          r.rows.push_back(
              {c.name, speeds[i], modes[m] + 1, name, fm.mean, fm.std, 0.0, 0.0,
               fm.status == Status::ok || fm.status == Status::near_bifurcation ? zeta : kNaN, 1,
               secs, fm.status});
        }
    }
  }
  for (std::size_t k = 0; k < study.methods.size(); ++k) {
    const MethodKind kind = study.methods[k].kind;
    MethodTiming t;
    t.method = std::string(method_name(kind));
    if (kind == MethodKind::first_order) {
      t.seconds = first_seconds;
      t.evaluations = static_cast<long>(ns);
    } else if (kind == MethodKind::analytic) {
      t.seconds = analytic_seconds;
      t.evaluations = static_cast<long>(ns);
    } else {
      t.seconds = mc_seconds[k];
      t.evaluations = mc_evals[k];
    }
    r.timings.push_back(t);
  }
  r.seconds = since(start);
  return r;
}

}  // namespace spinvar
