#include "spinvar/run/accuracy_run.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "common/parallel.hpp"
#include "spinvar/common/contract.hpp"
#include "spinvar/common/errors.hpp"
#include "spinvar/io/text_table.hpp"
#include "spinvar/kernel/workspace.hpp"
#include "spinvar/run/sweep.hpp"
#include "spinvar/uncertainty/collocation.hpp"
#include "spinvar/uncertainty/monte_carlo.hpp"
#include "spinvar/uncertainty/quadrature.hpp"

namespace spinvar {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// A normal latent variable is integrated over +-kRange (the mass beyond is 1.5e-17).
constexpr double kRange = 8.5;

double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string sci(double x) {
  std::ostringstream s;
  s.precision(2);
  s << std::scientific << x;
  return s.str();
}

// The integrand of a reference: per mode and quantity (mode-major) the indicator of a value,
// and the value's deviation from `shift`, scaled by `scale`, and its square (each about 1, so
// one tolerance fits all), at a latent point.
class Integrand {
 public:
  Integrand(const Model& model, std::span<const double> nominal, const LatentSpace& space,
            double speed, std::span<const int> modes, std::span<const Quantity> quantities,
            const EquilibriumOptions& eq)
      : model_(model), nominal_(nominal), space_(space), speed_(speed), eq_(eq) {
    modes_.assign(modes.begin(), modes.end());
    quantities_.assign(quantities.begin(), quantities.end());
  }
  std::size_t values() const { return modes_.size() * quantities_.size(); }
  std::size_t components() const { return 3 * values(); }
  std::span<const int> modes() const { return modes_; }
  std::span<const Quantity> quantities() const { return quantities_; }
  void set_scaling(std::vector<double> shift, std::vector<double> scale) {
    shift_ = std::move(shift), scale_ = std::move(scale);
  }
  // The values at latent point x (NaN where there is none).
  void values(std::span<const double> x, std::span<double> v) const {
    Workspace& ws = workspaces_.local();
    const std::size_t nm = modes_.size(), nq = quantities_.size();
    std::vector<double> p, f(nm, kNaN), z(nm, kNaN), wn(nm, kNaN);
    space_.map(nominal_, x, p);
    const double speeds[1] = {speed_};
    evaluate_sample(model_, ws, p, speeds, modes_, eq_, f, z, {}, wn);
    for (std::size_t m = 0; m < nm; ++m)
      for (std::size_t q = 0; q < nq; ++q)
        v[m * nq + q] = quantity_value(quantities_[q], f[m], z[m], wn[m]);
  }
  // The components, each times `weight` (the density).
  void operator()(std::span<const double> x, double weight, std::span<double> out) const {
    std::vector<double> v(values());
    values(x, v);
    for (std::size_t j = 0; j < v.size(); ++j) {
      const bool ok = std::isfinite(v[j]);
      const double d = ok ? (v[j] - shift_[j]) / scale_[j] : 0.0;
      out[3 * j] = ok ? weight : 0.0;
      out[3 * j + 1] = weight * d;
      out[3 * j + 2] = weight * d * d;
    }
  }

 private:
  const Model& model_;
  std::span<const double> nominal_;
  const LatentSpace& space_;
  double speed_;
  const EquilibriumOptions& eq_;
  std::vector<int> modes_;
  std::vector<Quantity> quantities_;
  std::vector<double> shift_, scale_;
  mutable tbb::enumerable_thread_specific<Workspace> workspaces_;
};

// Integral of the integrand over the latent box with per-component error estimates.
struct Integral {
  std::vector<double> value, error;
  long evaluations = 0;
  bool converged = true;
};

double density(RuleKind k, double x) {
  return k == RuleKind::hermite ? std::exp(-0.5 * x * x) / std::sqrt(2.0 * std::numbers::pi) : 0.5;
}
double lower(RuleKind k) { return k == RuleKind::hermite ? -kRange : -1.0; }

// Adaptive Gauss-Kronrod over one or two latent variables (the second nested in the first).
Integral adaptive(const Integrand& f, const LatentSpace& space, double tol,
                  std::size_t max_intervals) {
  const std::size_t nc = f.components();
  const std::vector<RuleKind>& k = space.kinds();
  Integral r;
  std::atomic<long> evaluations{0};
  AdaptiveResult a;
  if (k.size() == 1) {
    a = adaptive_gauss_kronrod(
        [&](double x, std::span<double> out) {
          const double pt[1] = {x};
          f(pt, density(k[0], x), out);
        },
        nc, lower(k[0]), -lower(k[0]), tol, tol, max_intervals);
    evaluations = static_cast<long>(a.evaluations);
  } else {
    std::atomic<bool> inner_converged{true};
    a = adaptive_gauss_kronrod(
        [&](double x0, std::span<double> out) {
          const AdaptiveResult in = adaptive_gauss_kronrod(
              [&](double x1, std::span<double> o) {
                const double pt[2] = {x0, x1};
                f(pt, density(k[0], x0) * density(k[1], x1), o);
              },
              nc, lower(k[1]), -lower(k[1]), 0.1 * tol, 0.1 * tol, max_intervals);
          evaluations += static_cast<long>(in.evaluations);
          if (!in.converged) inner_converged = false;
          std::copy(in.value.begin(), in.value.end(), out.begin());
        },
        nc, lower(k[0]), -lower(k[0]), tol, tol, max_intervals);
    r.converged = inner_converged;
  }
  r.value = a.value;
  r.error = a.error;
  r.converged = r.converged && a.converged;
  r.evaluations = evaluations;
  return r;
}

// A quadrature on a grid (no error estimate of its own).
Integral on_grid(const Integrand& f, const Grid& g) {
  const std::size_t nc = f.components();
  std::vector<double> vals(g.size() * nc);
  detail::parallel_for(std::size_t{0}, g.size(), [&](std::size_t i) {
    f(g.node(i), 1.0, std::span<double>(vals.data() + i * nc, nc));
  });
  Integral r;
  r.value.assign(nc, 0.0);
  r.error.assign(nc, 0.0);
  for (std::size_t i = 0; i < g.size(); ++i)
    for (std::size_t j = 0; j < nc; ++j) r.value[j] += g.weights[i] * vals[i * nc + j];
  r.evaluations = static_cast<long>(g.size());
  return r;
}

// Mean and std of mode m from an integral (undoing the scaling).
std::pair<double, double> moments_of(const Integral& in, std::size_t m, double shift,
                                     double scale) {
  const double s0 = in.value[3 * m], s1 = in.value[3 * m + 1] / s0, s2 = in.value[3 * m + 2] / s0;
  return {shift + scale * s1, scale * std::sqrt(std::max(0.0, s2 - s1 * s1))};
}

}  // namespace

std::vector<AccuracyReference> accuracy_reference(
    const Model& model, std::span<const double> parameters, const ToleranceCase& c, double speed,
    std::span<const int> modes, const ReferenceOptions& opt, const EquilibriumOptions& eq,
    std::span<const Quantity> quantities) {
  const Clock::time_point t0 = Clock::now();
  const LatentSpace space(c);
  const std::size_t nq = quantities.size(), nm = modes.size() * nq, d = space.dim();
  Integrand f(model, parameters, space, speed, modes, quantities, eq);
  std::vector<AccuracyReference> refs(nm);
  for (std::size_t m = 0; m < nm; ++m)
    refs[m].speed = speed, refs[m].mode = modes[m / nq] + 1, refs[m].quantity = quantities[m % nq];
  // Scaling from a small Gauss grid: the shift is its mean, the scale its standard deviation.
  std::vector<double> shift(nm, 0.0), scale(nm, 1.0);
  long evaluations = 0;
  if (d > 0) {
    const Grid pilot = d <= 2 ? tensor_grid(space.kinds(), 5) : smolyak_grid(space.kinds(), 3);
    const auto pm = grid_moments(model, parameters, std::span<const double>(&speed, 1), f.modes(),
                                 eq, space, pilot, nullptr, {}, f.quantities());
    evaluations += static_cast<long>(pilot.size());
    for (std::size_t m = 0; m < nm; ++m) {
      const MonteCarloPoint& p = (*pm)[m];
      if (std::isfinite(p.mean)) shift[m] = p.mean;
      const double floor = 1e-9 * std::max(1.0, std::abs(shift[m]));
      scale[m] = std::isfinite(p.std) && p.std > floor ? p.std : floor;
    }
  }
  f.set_scaling(shift, scale);
  Integral fine, coarse;
  std::string how;
  if (d == 0) {
    fine = on_grid(f, collocation_grid(space, {}));
    coarse = fine;
    how = "no toleranced variable: the nominal design";
  } else if (d <= 2) {
    fine = adaptive(f, space, opt.tolerance, opt.max_intervals);
    coarse = adaptive(f, space, 100 * opt.tolerance, opt.max_intervals);
    std::string vars;
    for (RuleKind k : space.kinds())
      vars += std::string(vars.empty() ? "" : " x ") +
              (k == RuleKind::hermite ? "normal on +-8.5 sigma" : "uniform on +-T");
    how = std::string(
              "adaptive Gauss-Kronrod (G7/K15, bisection where the error is largest, so "
              "kinks and square-root edges are resolved)") +
          (d == 2 ? ", nested over 2 variables" : " over 1 variable") + " (" + vars +
          "), relative tolerance " + sci(opt.tolerance) +
          "; error: the larger of the Kronrod-Gauss estimate and the change from tolerance " +
          sci(100 * opt.tolerance);
  } else {
    int level = 1;
    while (level < max_collocation_level &&
           smolyak_grid_size(d, level + 1) <= 0.8 * opt.max_evaluations)
      ++level;
    fine = on_grid(f, smolyak_grid(space.kinds(), level));
    coarse = on_grid(f, smolyak_grid(space.kinds(), std::max(1, level - 1)));
    how = "Smolyak sparse grid of Gauss rules, level " + std::to_string(level) + " over " +
          counted(d, "variable") + "; error: the change from level " +
          std::to_string(std::max(1, level - 1));
  }
  evaluations += fine.evaluations + coarse.evaluations;
  const double seconds = since(t0);
  for (std::size_t m = 0; m < nm; ++m) {
    AccuracyReference& r = refs[m];
    r.how = how;
    r.evaluations = evaluations;
    r.seconds = seconds;
    r.converged = fine.converged;
    r.valid_fraction = fine.value[3 * m];
    if (!(fine.value[3 * m] > 1e-12)) {
      r.status = Status::failed;
      r.mean = r.std = r.mean_error = r.std_error = kNaN;
      continue;
    }
    const auto [mean, std] = moments_of(fine, m, shift[m], scale[m]);
    const auto [cm, cs] = moments_of(coarse, m, shift[m], scale[m]);
    r.mean = mean, r.std = std;
    const double s0 = fine.value[3 * m], s1 = fine.value[3 * m + 1] / s0;
    const double e0 = fine.error[3 * m], e1 = fine.error[3 * m + 1], e2 = fine.error[3 * m + 2];
    const double gk_mean = scale[m] * (e1 + std::abs(s1) * e0) / s0;
    const double gk_var = scale[m] * scale[m] * (e2 + 2 * std::abs(s1) * e1 + e0) / s0;
    r.mean_error = std::max(gk_mean, std::abs(mean - cm));
    r.std_error = std::max(std > 0 ? gk_var / (2 * std) : std::sqrt(gk_var), std::abs(std - cs));
    r.status = r.valid_fraction < 1.0 - 1e-9 ? Status::partial : Status::ok;
    if (!fine.converged) r.status = Status::not_converged;
  }
  return refs;
}

void AccuracyRunOptions::validate() const {
  detail::check_option(threads >= 0, "AccuracyRunOptions", "threads", threads,
                       "must be >= 0 (0: all cores)");
  equilibrium.validate();
}

AccuracyResult run_accuracy_study(const Model& model, const AccuracyStudy& study,
                                  const AccuracyRunOptions& opt) {
  opt.validate();
  study.reference.validate();
  check_accuracy_study(study, model);
  model.check_parameters(study.parameters);
  const Clock::time_point start = Clock::now();
  const int threads = opt.threads > 0 ? opt.threads : tbb::info::default_concurrency();
  AccuracyResult res;
  res.study = study.name;
  res.description = study.description;
  res.plugin = model.name();
  res.case_name = study.tolerances.name;
  res.points = study.points;
  for (int m : study.modes) res.modes.push_back(m + 1);
  res.quantities = study.quantities;
  res.variables = study.tolerances.tolerances.size();
  res.latent = LatentSpace(study.tolerances).dim();
  res.target_error = study.target_error;
  res.threads = threads;
  res.settings = study.source;
  auto say = [&](const std::string& s) {
    if (opt.progress) opt.progress(s);
  };
  RunOptions ro;
  ro.threads = threads;
  ro.equilibrium = opt.equilibrium;
  for (std::size_t k = 0; k < study.points.size(); ++k) {
    const double speed = study.points[k].speed;
    std::vector<AccuracyReference> refs;
    {
      const tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                                      static_cast<std::size_t>(threads));
      refs = accuracy_reference(model, study.parameters, study.tolerances, speed, study.modes,
                                study.reference, opt.equilibrium, study.quantities);
    }
    for (AccuracyReference& r : refs) r.point = k;
    say("point " + std::to_string(k + 1) + "/" + std::to_string(study.points.size()) + " (speed " +
        sci(speed) + " rad/s): reference in " + sci(refs[0].seconds) + " s, " +
        counted(refs[0].evaluations, "evaluation"));
    for (const AccuracySetting& s : study.settings) {
      Study st;
      st.file = study.file;
      st.name = study.name;
      st.plugin = study.plugin;
      st.parameters = study.parameters;
      st.speeds = {speed};
      st.modes = study.modes;
      st.cases = {study.tolerances};
      st.methods = {s.spec};
      st.quantities = study.quantities;
      const StudyResult r = run_study(model, st, ro);
      const double seconds = r.timings.empty() ? kNaN : r.timings[0].seconds;
      const long evaluations = r.timings.empty() ? 0 : r.timings[0].evaluations;
      for (const AccuracyReference& ref : refs)
        for (const MomentRow& row : r.rows) {
          if (row.mode != ref.mode || row.quantity != ref.quantity) continue;
          AccuracyRow a;
          a.point = k;
          a.speed = speed;
          a.mode = ref.mode;
          a.quantity = ref.quantity;
          a.method = std::string(s.spec.name());
          a.setting = s.setting;
          a.mean = row.mean;
          a.std = row.std;
          a.mean_error = std::abs(row.mean - ref.mean);
          a.std_error = std::abs(row.std - ref.std);
          a.seconds = seconds;
          a.evaluations = evaluations;
          a.status = row.status;
          res.rows.push_back(std::move(a));
        }
    }
    res.references.insert(res.references.end(), refs.begin(), refs.end());
  }
  res.seconds = since(start);
  return res;
}

}  // namespace spinvar
