#include "spinvar/design/design_analysis.hpp"

#include <algorithm>
#include <boost/math/tools/minima.hpp>
#include <cmath>

namespace spinvar {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Indices of the toleranced parameters, the columns of the sensitivities.
std::vector<std::size_t> toleranced(const ToleranceCase& c) {
  std::vector<std::size_t> v;
  for (const auto& t : c.tolerances) v.push_back(t.parameter);
  return v;
}

// An asked speed with whether its std is used; merged into sorted unique speeds.
struct Asked {
  double speed;
  bool std;
};

EvaluationRequest request_of(std::vector<Asked> asked, std::vector<int> modes,
                             const ToleranceCase& c, const EquilibriumOptions& eq,
                             double continuation_step) {
  std::stable_sort(asked.begin(), asked.end(),
                   [](const Asked& a, const Asked& b) { return a.speed < b.speed; });
  EvaluationRequest rq;
  for (const Asked& a : asked) {
    if (!rq.speeds.empty() && rq.speeds.back() == a.speed) {
      rq.sensitivities.back() = rq.sensitivities.back() || a.std;
      continue;
    }
    rq.speeds.push_back(a.speed);
    rq.sensitivities.push_back(a.std);
  }
  std::sort(modes.begin(), modes.end());
  modes.erase(std::unique(modes.begin(), modes.end()), modes.end());
  rq.modes = std::move(modes);
  rq.variables = toleranced(c);
  rq.covariance = covariance(c);
  rq.continuation_step = continuation_step;
  rq.equilibrium = eq;
  return rq;
}

DesignAnalysis run(const Model& model, Workspace& ws, std::span<const double> p,
                   EvaluationRequest rq) {
  DesignAnalysis a;
  a.request = std::move(rq);
  if (!a.request.speeds.empty()) a.evaluation = evaluate(model, ws, p, a.request);
  return a;
}

}  // namespace

const ModeValue* DesignAnalysis::value(double speed, int mode) const {
  const auto& s = request.speeds;
  const auto it = std::lower_bound(s.begin(), s.end(), speed);
  if (it == s.end() || *it != speed || evaluation.values.empty()) return nullptr;
  const auto m = std::lower_bound(request.modes.begin(), request.modes.end(), mode);
  if (m == request.modes.end() || *m != mode) return nullptr;
  return &evaluation.values[static_cast<std::size_t>(it - s.begin())]
                           [static_cast<std::size_t>(m - request.modes.begin())];
}

DesignAnalysis analyse_design(const Model& model, Workspace& ws, std::span<const double> p,
                              const ToleranceCase& c, const DesignProblem& pr) {
  std::vector<Asked> asked;
  std::vector<int> modes;
  if (objective_needs_analysis(pr.objective.kind)) {
    for (double w : pr.objective.speeds) asked.push_back({w, true});
    modes.push_back(pr.objective.mode);
  }
  for (const ConstraintSpec& k : pr.constraints) {
    const auto& speeds = k.quantity == QuantityKind::peak_std_speed ? k.search : k.speeds;
    for (double w : speeds) asked.push_back({w, needs_std(k.quantity)});
    modes.push_back(k.mode);
  }
  return run(
      model, ws, p,
      request_of(std::move(asked), std::move(modes), c, pr.equilibrium, pr.continuation_step));
}

Peak find_peak_std(const Model& model, Workspace& ws, std::span<const double> p,
                   const ToleranceCase& c, int mode, std::span<const double> search,
                   const EquilibriumOptions& eq, double continuation_step) {
  std::vector<Asked> asked;
  for (double w : search) asked.push_back({w, true});
  const DesignAnalysis a =
      run(model, ws, p, request_of(std::move(asked), {mode}, c, eq, continuation_step));
  return find_peak_std(model, ws, p, mode, search, a, eq);
}

Peak find_peak_std(const Model& model, Workspace& ws, std::span<const double> p, int mode,
                   std::span<const double> search, const DesignAnalysis& a,
                   const EquilibriumOptions& eq) {
  Peak peak;
  peak.grid_std.assign(search.size(), kNaN);
  double best = -1.0;
  for (std::size_t i = 0; i < search.size(); ++i) {
    const ModeValue* v = a.value(search[i], mode);
    const bool has = v && std::isfinite(v->std) && (v->status == Status::ok || doubtful(v->status));
    if (!has) {  // a hole in the curve: no peak to speak of
      peak.status = !v || v->status == Status::ok ? Status::failed : v->status;
      peak.grid_index = i;
      peak.speed = kNaN;
      return peak;
    }
    if (doubtful(v->status) && peak.status == Status::ok) peak.status = v->status;
    peak.max_excess = std::max(peak.max_excess, v->excess);
    peak.grid_std[i] = v->std;
    if (v->std > best) best = v->std, peak.grid_index = i;
  }
  const std::size_t k = peak.grid_index;
  peak.std = best;
  peak.speed = search[k];
  if (search.size() < 2) return peak;
  // Brent's method between the grid neighbours, each probe continued from the nearest
  // analysed point of the path (its equilibrium and its mode order).
  const double lo = search[k == 0 ? 0 : k - 1];
  const double hi = search[std::min(k + 1, search.size() - 1)];
  const NominalPath& path = a.evaluation.path;
  const std::vector<double>& speeds = path.speeds;
  auto path_index = [&](double w) {
    const auto it = std::lower_bound(speeds.begin(), speeds.end(), w);
    std::size_t j = static_cast<std::size_t>(it - speeds.begin());
    if (j >= speeds.size()) j = speeds.size() - 1;
    if (j > 0 && std::fabs(speeds[j - 1] - w) < std::fabs(speeds[j] - w)) --j;
    return j;
  };
  const std::size_t probe_at[] = {0};
  auto negative_std = [&](double w) {
    const std::size_t j = path_index(w);
    const Equilibrium& near = path.equilibria[j];
    if (near.status != Status::ok) return 0.0;
    NominalPath probe;
    probe.speeds = {w};
    probe.equilibria = {
        solve_equilibrium(model, ws, p, w, near.q, eq, &near.tangent, &near.multipliers)};
    if (probe.equilibria[0].status != Status::ok) return 0.0;
    probe.linearisations = {linearise(probe.equilibria[0])};
    probe.modal.resize(1);
    modal_analysis(probe.linearisations[0], ModalDetail::full, ws.modal, probe.modal[0]);
    if (probe.modal[0].status != Status::ok) return 0.0;
    if (path.modal[j].status == Status::ok) track_modes(path.modal[j], probe.modal[0], ws.modal);
    add_sensitivities(model, ws, p, probe, a.request.variables, probe_at);
    const ModeValue v = mode_value(probe, 0, static_cast<std::size_t>(mode), &a.request.covariance);
    return v.status == Status::ok || doubtful(v.status) ? -v.std : 0.0;
  };
  std::uintmax_t iterations = 60;
  const auto r = boost::math::tools::brent_find_minima(
      negative_std, lo, hi, std::numeric_limits<double>::digits / 2, iterations);
  if (-r.second > peak.std) {
    peak.speed = r.first;
    peak.std = -r.second;
  }
  return peak;
}

std::vector<ProfilePoint> first_order_profile(const Model& model, Workspace& ws,
                                              std::span<const double> p, const ToleranceCase& c,
                                              int mode, std::span<const double> speeds,
                                              const EquilibriumOptions& eq,
                                              double continuation_step) {
  std::vector<Asked> asked;
  for (double w : speeds) asked.push_back({w, true});
  const DesignAnalysis a =
      run(model, ws, p, request_of(std::move(asked), {mode}, c, eq, continuation_step));
  std::vector<ProfilePoint> out;
  for (double w : speeds) {
    ProfilePoint pt;
    pt.speed = w;
    const ModeValue& v = *a.value(w, mode);
    pt.status = v.status;
    pt.frequency = v.frequency;
    pt.damping_ratio = v.damping_ratio;
    pt.std = v.std;
    pt.gradient = v.gradient;  // from the analysis's own sensitivity pass
    out.push_back(std::move(pt));
  }
  return out;
}

}  // namespace spinvar
