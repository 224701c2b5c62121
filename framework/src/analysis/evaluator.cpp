#include "spinvar/analysis/evaluator.hpp"

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <cmath>

#include "common/parallel.hpp"
#include "spinvar/analysis/moments.hpp"
#include "spinvar/analysis/tracking.hpp"
#include "spinvar/common/contract.hpp"
#include "spinvar/model/uncertainty.hpp"

namespace spinvar {

std::vector<double> continuation_path(std::span<const double> needed, double step) {
  SPINVAR_THROW_UNLESS(step > 0, "a continuation step > 0");
  std::vector<double> path{0.0};
  for (double w : needed) {
    const double from = path.back();
    if (w <= from) continue;
    const int n = static_cast<int>(std::ceil((w - from) / step - 1e-9));
    for (int i = 1; i < n; ++i) path.push_back(from + (w - from) * i / n);
    path.push_back(w);
  }
  return path;
}

Eigen::Index NominalPath::column(std::size_t param) const {
  const auto it = std::lower_bound(variables.begin(), variables.end(), param);
  return static_cast<Eigen::Index>(it - variables.begin());
}

NominalPath follow_path(const Model& model, Workspace& ws, std::span<const double> p,
                        std::span<const double> speeds, const EquilibriumOptions& options) {
  SPINVAR_THROW_UNLESS(std::is_sorted(speeds.begin(), speeds.end()), "increasing speeds");
  const std::size_t n = speeds.size();
  NominalPath path;
  path.speeds.assign(speeds.begin(), speeds.end());
  path.equilibria.resize(n);
  path.linearisations.resize(n);
  path.modal.resize(n);
  TrackedPath walk(model, ws, p, options, ModalDetail::full);
  for (std::size_t i = 0; i < n; ++i) {
    walk.advance(speeds[i]);
    path.equilibria[i] = walk.equilibrium();
    path.linearisations[i] = walk.linearisation();
    path.modal[i] = walk.modal();
    if (walk.tracking_lost())
      for (Mode& m : path.modal[i].modes)
        if (m.status != Status::unstable) m.status = Status::tracking_failed;
  }
  return path;
}

void add_sensitivities(const Model& model, Workspace& ws, std::span<const double> p,
                       NominalPath& path, std::vector<std::size_t> variables,
                       std::span<const std::size_t> at, bool parallel) {
  const std::size_t n = path.speeds.size();
  SPINVAR_THROW_UNLESS(std::all_of(at.begin(), at.end(), [&](std::size_t i) { return i < n; }),
                       "points of the path");
  path.variables = std::move(variables);
  path.sensitivities.assign(n, Sensitivity{});
  auto one = [&](Workspace& w, std::size_t i) {
    sensitivities(model, w, p, path.speeds[i], path.equilibria[i], path.linearisations[i],
                  path.modal[i], path.variables, path.sensitivities[i]);
  };
  if (!parallel) {
    for (std::size_t i : at) one(ws, i);
    return;
  }
  tbb::enumerable_thread_specific<Workspace> tls;
  detail::parallel_for(std::size_t{0}, at.size(), [&](std::size_t k) { one(tls.local(), at[k]); });
}

Status mode_status(const NominalPath& path, std::size_t i, std::size_t mode) {
  const Equilibrium& e = path.equilibria[i];
  const ModalResult& m = path.modal[i];
  if (e.status != Status::ok) return e.status;
  if (m.status != Status::ok) return m.status;
  if (mode >= m.modes.size()) return Status::failed;
  return m.modes[mode].status;
}

ModeValue mode_value(const NominalPath& path, std::size_t i, std::size_t mode,
                     const Eigen::MatrixXd* covariance) {
  ModeValue v;
  v.status = mode_status(path, i, mode);
  if (v.status != Status::ok && v.status != Status::overdamped) return v;
  const Mode& m = path.modal[i].modes[mode];
  v.natural_frequency = m.natural_frequency;
  v.damping_ratio = m.damping_ratio;
  if (v.status == Status::overdamped) return v;
  v.frequency = m.frequency;
  if (!covariance) return v;
  const Sensitivity* s = i < path.sensitivities.size() ? &path.sensitivities[i] : nullptr;
  if (!s || s->status != Status::ok || s->dfrequency.rows() <= static_cast<Eigen::Index>(mode)) {
    v.status = s && s->status != Status::ok ? s->status : Status::failed;
    return v;
  }
  const auto row = static_cast<Eigen::Index>(mode);
  const Eigen::VectorXd g = s->dfrequency.row(row).transpose();
  const FirstOrderMoment fm = first_order_moment(m.frequency, g, *covariance, Status::ok);
  v.std = fm.std;
  v.spread = fm.spread;
  v.gradient = g;
  // Margins in standard deviations, as the study's first-order rows have them.
  auto margin = [&](double distance, const Eigen::MatrixXd& d) {
    const double sd = propagate(d.row(row).transpose(), *covariance);
    return sd > 0 ? distance / sd : std::numeric_limits<double>::infinity();
  };
  const FirstOrderMargins fom{.frequency = margin(m.frequency, s->dfrequency),
                              .natural = margin(m.natural_frequency, s->dnatural),
                              .damping = margin(1.0 - m.damping_ratio, s->ddamping)};
  v.excess = first_order_excess(fom);
  v.status = fm.status == Status::ok || doubtful(fm.status) ? first_order_verdict(fom) : fm.status;
  return v;
}

Evaluation evaluate(const Model& model, Workspace& ws, std::span<const double> p,
                    const EvaluationRequest& rq) {
  SPINVAR_THROW_UNLESS(std::is_sorted(rq.speeds.begin(), rq.speeds.end()), "increasing speeds");
  SPINVAR_THROW_UNLESS(rq.speeds.empty() || rq.speeds.front() >= 0, "non-negative speeds");
  SPINVAR_THROW_UNLESS(rq.sensitivities.empty() || rq.sensitivities.size() == rq.speeds.size(),
                       "one sensitivity flag per asked speed");
  const auto nv = static_cast<Eigen::Index>(rq.variables.size());
  const bool with_std = rq.covariance.size() > 0;
  SPINVAR_THROW_UNLESS(!with_std || (rq.covariance.rows() == nv && rq.covariance.cols() == nv),
                       "a covariance over the variables");
  Evaluation ev;
  ev.path = rq.continuation_step > 0
                ? follow_path(model, ws, p, continuation_path(rq.speeds, rq.continuation_step),
                              rq.equilibrium)
                : follow_path(model, ws, p, rq.speeds, rq.equilibrium);
  const std::vector<double>& path = ev.path.speeds;
  ev.at.reserve(rq.speeds.size());
  for (std::size_t k = 0; k < rq.speeds.size(); ++k)
    ev.at.push_back(
        rq.continuation_step > 0
            ? static_cast<std::size_t>(std::lower_bound(path.begin(), path.end(), rq.speeds[k]) -
                                       path.begin())
            : k);

  // Sensitivities where asked and an equilibrium exists; one pass serves every mode.
  auto wanted = [&](std::size_t k) {
    return rq.sensitivities.empty() ? !rq.variables.empty()
                                    : static_cast<bool>(rq.sensitivities[k]);
  };
  std::vector<std::size_t> at;
  for (std::size_t k = 0; k < ev.at.size(); ++k)
    if (wanted(k) && !without_equilibrium(ev.path.equilibria[ev.at[k]].status))
      at.push_back(ev.at[k]);
  at.erase(std::unique(at.begin(), at.end()), at.end());  // a speed asked twice: one point
  if (!rq.variables.empty())
    add_sensitivities(model, ws, p, ev.path, rq.variables, at, rq.parallel);

  ev.values.resize(rq.speeds.size());
  for (std::size_t k = 0; k < rq.speeds.size(); ++k)
    for (int mode : rq.modes)
      ev.values[k].push_back(mode_value(ev.path, ev.at[k], static_cast<std::size_t>(mode),
                                        with_std && wanted(k) ? &rq.covariance : nullptr));
  return ev;
}

}  // namespace spinvar
