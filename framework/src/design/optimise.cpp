#include "spinvar/design/optimise.hpp"

#include <nlopt.h>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <atomic>
#include <boost/math/tools/minima.hpp>
#include <chrono>
#include <cmath>
#include <exception>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "common/parallel.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/analysis/sensitivity.hpp"
#include "spinvar/common/contract.hpp"
#include "spinvar/common/errors.hpp"
#include "spinvar/uncertainty/moments.hpp"

namespace spinvar {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// A failed design's scaled objective and constraint values: finite, clearly worse than any
// design that was analysed.
constexpr double kPenalty = 1e3;
constexpr double kViolated = 1.0;

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

bool needs_std(QuantityKind q) {
  return q == QuantityKind::std || q == QuantityKind::peak_std_speed;
}
bool objective_needs_analysis(ObjectiveKind k) {
  return k == ObjectiveKind::max_std || k == ObjectiveKind::mean_std || k == ObjectiveKind::std;
}

// What one mode gives at one analysed speed.
struct ModeValue {
  Status status = Status::failed;
  double frequency = kNaN, natural = kNaN, damping = kNaN, std = kNaN;
  double spread = kNaN;      // 3 sigma / frequency
  Eigen::VectorXd gradient;  // d frequency / d b over the toleranced variables, when a std was
                             // asked
};

// The speeds a problem needs, each with the modes asked there and whether a std is needed.
struct Need {
  std::vector<int> modes;  // 0-based, sorted unique
  bool std = false;
};
using Plan = std::map<double, Need>;

void add_need(Plan& plan, double speed, int mode, bool std) {
  Need& n = plan[speed];
  if (std::find(n.modes.begin(), n.modes.end(), mode) == n.modes.end()) {
    n.modes.push_back(mode);
    std::sort(n.modes.begin(), n.modes.end());
  }
  n.std = n.std || std;
}

Plan plan_of(const DesignProblem& pr) {
  Plan plan;
  if (objective_needs_analysis(pr.objective.kind))
    for (double w : pr.objective.speeds) add_need(plan, w, pr.objective.mode, true);
  for (const ConstraintSpec& c : pr.constraints) {
    const auto& speeds = c.quantity == QuantityKind::peak_std_speed ? c.search : c.speeds;
    for (double w : speeds) add_need(plan, w, c.mode, needs_std(c.quantity));
  }
  return plan;
}

// From rest to the highest needed speed, no step above `step`, every needed speed on it.
std::vector<double> path_speeds(const std::vector<double>& needed, double step) {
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

Status mode_status(const Equilibrium& e, const ModalResult& m, std::size_t mode) {
  if (e.status != Status::ok) return e.status;
  if (m.status != Status::ok) return m.status;
  if (mode >= m.modes.size()) return Status::failed;
  return m.modes[mode].status;
}

// Indices of the toleranced parameters, the columns of the sensitivities.
std::vector<std::size_t> toleranced(const ToleranceCase& c) {
  std::vector<std::size_t> v;
  for (const auto& t : c.tolerances) v.push_back(t.parameter);
  return v;
}

// The mode values at one analysed point; the std only if asked and the mode oscillates.
ModeValue mode_value(const Model& model, Workspace& ws, std::span<const double> p, double speed,
                     const Equilibrium& eq, const Linearisation& lin, const ModalResult& modal,
                     int mode, const std::vector<std::size_t>& vars, const Eigen::MatrixXd& cov,
                     bool want_std, const Sensitivity* sens) {
  ModeValue v;
  const auto mi = static_cast<std::size_t>(mode);
  v.status = mode_status(eq, modal, mi);
  if (v.status != Status::ok && v.status != Status::overdamped) return v;
  const Mode& m = modal.modes[mi];
  v.natural = m.natural_frequency;
  v.damping = m.damping_ratio;
  if (v.status == Status::overdamped) return v;
  v.frequency = m.frequency;
  if (!want_std) return v;
  Sensitivity local;
  const Sensitivity* s = sens;
  if (!s) {
    local = sensitivities(model, ws, p, speed, eq, lin, modal, vars);
    s = &local;
  }
  if (s->status != Status::ok || s->dfrequency.rows() <= static_cast<Eigen::Index>(mi)) {
    v.status = s->status == Status::ok ? Status::failed : s->status;
    return v;
  }
  const Eigen::VectorXd g = s->dfrequency.row(static_cast<Eigen::Index>(mi)).transpose();
  const FirstOrderMoment fm = first_order_moment(m.frequency, g, cov, Status::ok);
  v.status = fm.status;
  v.std = fm.std;
  v.spread = fm.spread;
  v.gradient = g;
  return v;
}

// The analysis of one design at every speed its plan needs.
struct Analysis {
  Status status = Status::ok;
  std::string reason;
  std::map<double, std::map<int, ModeValue>> values;
  std::vector<double> path;
  std::vector<Equilibrium> equilibria;
  std::vector<ModalResult> modal;
  std::vector<Linearisation> lin;
};

Analysis analyse(const Model& model, Workspace& ws, std::span<const double> p,
                 const ToleranceCase& c, const Plan& plan, const DesignProblem& pr) {
  Analysis a;
  if (plan.empty()) return a;
  std::vector<double> needed;
  for (const auto& kv : plan) needed.push_back(kv.first);
  a.path = path_speeds(needed, pr.continuation_step);
  a.equilibria = follow_equilibrium(model, ws, p, a.path, pr.equilibrium);
  const std::size_t n = a.path.size();
  a.lin.resize(n);
  a.modal.resize(n);
  // Modes tracked from the last analysed speed, across failed points, as on the nominal path.
  std::size_t last = n;
  Eigen::MatrixXd work;
  for (std::size_t i = 0; i < n; ++i) {
    if (a.equilibria[i].status != Status::ok) continue;
    linearise(a.equilibria[i], a.lin[i], work);
    modal_analysis(a.lin[i], ModalDetail::full, ws.modal, a.modal[i]);
    if (a.modal[i].status != Status::ok) continue;
    if (last < n) track_modes(a.modal[last], a.modal[i], ws.modal);
    last = i;
  }
  const std::vector<std::size_t> vars = toleranced(c);
  const Eigen::MatrixXd cov = covariance(c);
  Sensitivity sens;  // one point's, its buffers reused at the next
  for (std::size_t i = 0; i < n; ++i) {
    const auto it = plan.find(a.path[i]);
    if (it == plan.end()) continue;
    // One sensitivity pass serves every mode asked at the point.
    const bool analysed = a.equilibria[i].status == Status::ok && a.modal[i].status == Status::ok;
    if (it->second.std && analysed)
      sensitivities(model, ws, p, a.path[i], a.equilibria[i], a.lin[i], a.modal[i], vars, sens);
    for (int mode : it->second.modes)
      a.values[a.path[i]][mode] =
          mode_value(model, ws, p, a.path[i], a.equilibria[i], a.lin[i], a.modal[i], mode, vars,
                     cov, it->second.std, analysed ? &sens : nullptr);
  }
  return a;
}

std::string describe_failure(Status s, const std::string& what, int mode, double speed) {
  std::ostringstream os;
  os << what << " of mode " << mode + 1 << " at " << speed << " rad/s: " << to_string(s);
  return os.str();
}

double scale_of(double bound) { return std::fabs(bound) > 1e-300 ? std::fabs(bound) : 1.0; }

}  // namespace

std::string_view to_string(DesignKind k) {
  return k == DesignKind::optimise ? "optimise" : "allocate";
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

Peak find_peak_std(const Model& model, Workspace& ws, std::span<const double> p,
                   const ToleranceCase& c, int mode, std::span<const double> search,
                   const EquilibriumOptions& eq, double continuation_step) {
  DesignProblem pr;
  pr.equilibrium = eq;
  pr.continuation_step = continuation_step;
  Plan plan;
  for (double w : search) add_need(plan, w, mode, true);
  const Analysis a = analyse(model, ws, p, c, plan, pr);
  Peak peak;
  peak.grid_std.assign(search.size(), kNaN);
  double best = -1.0;
  for (std::size_t i = 0; i < search.size(); ++i) {
    const ModeValue& v = a.values.at(search[i]).at(mode);
    const bool has =
        std::isfinite(v.std) && (v.status == Status::ok || v.status == Status::near_bifurcation);
    if (!has) {  // a hole in the curve: no peak to speak of
      peak.status = v.status == Status::ok ? Status::failed : v.status;
      peak.grid_index = i;
      peak.speed = kNaN;
      return peak;
    }
    if (v.status == Status::near_bifurcation) peak.status = v.status;
    peak.max_spread = std::max(peak.max_spread, v.spread);
    peak.grid_std[i] = v.std;
    if (v.std > best) best = v.std, peak.grid_index = i;
  }
  const std::size_t k = peak.grid_index;
  peak.std = best;
  peak.speed = search[k];
  if (search.size() < 2) return peak;
  // Brent's method between the grid neighbours, each probe continued from the nearest
  // analysed point of the path (its equilibrium and its mode order).
  const double lo = search[k == 0 ? 0 : k - 1];
  const double hi = search[std::min(k + 1, search.size() - 1)];
  const std::vector<std::size_t> vars = toleranced(c);
  const Eigen::MatrixXd cov = covariance(c);
  auto path_index = [&](double w) {
    const auto it = std::lower_bound(a.path.begin(), a.path.end(), w);
    std::size_t j = static_cast<std::size_t>(it - a.path.begin());
    if (j >= a.path.size()) j = a.path.size() - 1;
    if (j > 0 && std::fabs(a.path[j - 1] - w) < std::fabs(a.path[j] - w)) --j;
    return j;
  };
  auto negative_std = [&](double w) {
    const std::size_t j = path_index(w);
    const Equilibrium& near = a.equilibria[j];
    if (near.status != Status::ok) return 0.0;
    const Equilibrium e =
        solve_equilibrium(model, ws, p, w, near.q, eq, &near.tangent, &near.multipliers);
    if (e.status != Status::ok) return 0.0;
    const Linearisation lin = linearise(e);
    ModalResult modal;
    modal_analysis(lin, ModalDetail::full, ws.modal, modal);
    if (modal.status != Status::ok) return 0.0;
    if (a.modal[j].status == Status::ok) track_modes(a.modal[j], modal, ws.modal);
    const ModeValue v = mode_value(model, ws, p, w, e, lin, modal, mode, vars, cov, true, nullptr);
    return v.status == Status::ok || v.status == Status::near_bifurcation ? -v.std : 0.0;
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
  DesignProblem pr;
  pr.equilibrium = eq;
  pr.continuation_step = continuation_step;
  Plan plan;
  for (double w : speeds) add_need(plan, w, mode, true);
  const Analysis a = analyse(model, ws, p, c, plan, pr);
  std::vector<ProfilePoint> out;
  for (double w : speeds) {
    ProfilePoint pt;
    pt.speed = w;
    const ModeValue& v = a.values.at(w).at(mode);
    pt.status = v.status;
    pt.frequency = v.frequency;
    pt.damping_ratio = v.damping;
    pt.std = v.std;
    pt.gradient = v.gradient;  // from the analysis's own sensitivity pass
    out.push_back(std::move(pt));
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

std::vector<double> continuation_path(std::span<const double> needed, double step) {
  return path_speeds(std::vector<double>(needed.begin(), needed.end()), step);
}

DesignEvaluation evaluate_design(const Model& model, Workspace& ws, const DesignProblem& pr,
                                 std::span<const double> x) {
  if (x.size() != pr.variables.size())
    throw std::invalid_argument("evaluate_design: " + std::to_string(x.size()) + " values for " +
                                std::to_string(pr.variables.size()) + " design variables");
  DesignEvaluation ev;
  ev.design.assign(x.begin(), x.end());
  ev.parameters = pr.parameters;
  ev.tolerances = pr.tolerances;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const DesignVariable& v = pr.variables[i];
    if (pr.kind == DesignKind::optimise)
      ev.parameters[v.parameter] = x[i];
    else
      ev.tolerances.tolerances[v.tolerance].relative = x[i];
  }
  for (Tolerance& t : ev.tolerances.tolerances)
    if (t.relative > 0) t.half_width = t.relative * std::fabs(ev.parameters[t.parameter]);
  // flag: first order not to be trusted, values exist; fail: values are missing. The first
  // hard failure wins over an earlier flag as the reported status.
  ev.analysed = true;
  auto flag = [&](Status s, const std::string& why) {
    if (ev.status == Status::ok) {
      ev.status = s == Status::ok ? Status::failed : s;
      ev.reason = why;
    }
  };
  auto fail = [&](Status s, const std::string& why) {
    if (ev.analysed && ev.status == Status::near_bifurcation) ev.status = Status::ok;
    if (ev.analysed) flag(s, why);
    ev.analysed = false;
  };
  // A std at one speed: flagged or failed by its status, its validity row kept.
  auto use_std = [&](const ModeValue* v, int mode, double w, const char* what) {
    const Status st = v ? v->status : Status::failed;
    if (!v || !std::isfinite(v->std) || (st != Status::ok && st != Status::near_bifurcation)) {
      fail(st == Status::ok ? Status::failed : st, describe_failure(st, what, mode, w));
      return false;
    }
    if (st == Status::near_bifurcation) flag(st, describe_failure(st, what, mode, w));
    ev.validity.push_back(v->spread - 1.0);
    return true;
  };
  try {
    model.check_parameters(ev.parameters);
  } catch (const std::invalid_argument& e) {
    fail(Status::failed, e.what());
  }

  // Every value that exists is computed, so a failed design still shows what it has; the
  // first failure makes it infeasible (and NLopt sees only the penalty).
  const bool valid = ev.analysed;
  Analysis a;
  if (valid) a = analyse(model, ws, ev.parameters, ev.tolerances, plan_of(pr), pr);
  auto value_at = [&](double w, int mode) -> const ModeValue* {
    const auto it = a.values.find(w);
    if (it == a.values.end()) return nullptr;
    const auto jt = it->second.find(mode);
    return jt == it->second.end() ? nullptr : &jt->second;
  };

  // The objective.
  const ObjectiveSpec& o = pr.objective;
  switch (o.kind) {
    case ObjectiveKind::change: {
      double s = 0.0;
      for (std::size_t i = 0; i < x.size(); ++i) {
        const double b0 = pr.parameters[pr.variables[i].parameter];
        const double d = (x[i] - b0) / scale_of(b0);
        s += d * d;
      }
      ev.objective = s;
      break;
    }
    case ObjectiveKind::cost: {
      double s = 0.0;
      for (std::size_t i = 0; i < x.size(); ++i) s += pr.variables[i].weight / x[i];
      ev.objective = s;
      break;
    }
    default: {
      double mx = 0.0, sum = 0.0;
      bool all = valid;
      for (double w : o.speeds) {
        const ModeValue* v = value_at(w, o.mode);
        if (!use_std(v, o.mode, w, "std")) {
          all = false;
          continue;
        }
        mx = std::max(mx, v->std);
        sum += v->std;
      }
      if (all)
        ev.objective =
            o.kind == ObjectiveKind::mean_std ? sum / static_cast<double>(o.speeds.size()) : mx;
    }
  }

  // The constraints, one row per speed (one per constraint for peak_std_speed).
  for (std::size_t k = 0; k < pr.constraints.size(); ++k) {
    const ConstraintSpec& c = pr.constraints[k];
    if (c.quantity == QuantityKind::peak_std_speed) {
      ConstraintValue cv;
      cv.constraint = k;
      cv.quantity = c.quantity;
      cv.mode = c.mode;
      cv.min = c.band_lo - c.margin;
      cv.max = c.band_hi + c.margin;
      cv.speed = cv.value = kNaN;
      const double half = 0.5 * (*cv.max - *cv.min);
      double inside = kViolated;
      if (valid) {
        const Peak pk = find_peak_std(model, ws, ev.parameters, ev.tolerances, c.mode, c.search,
                                      pr.equilibrium, pr.continuation_step);
        const std::string why =
            describe_failure(pk.status, "peak std search", c.mode, c.search[pk.grid_index]);
        if (pk.status == Status::near_bifurcation)
          flag(pk.status, why);
        else if (pk.status != Status::ok)
          fail(pk.status, why);
        if (std::isfinite(pk.speed)) ev.validity.push_back(pk.max_spread - 1.0);
        if (std::isfinite(pk.speed)) {
          cv.speed = pk.speed;
          cv.value = pk.speed;
          // How far inside the forbidden interval the peak lies, over its half width.
          inside = std::min(pk.speed - *cv.min, *cv.max - pk.speed) / half;
        }
      }
      cv.scaled = {inside};
      ev.constraints.push_back(cv);
      continue;
    }
    for (std::size_t i = 0; i < c.speeds.size(); ++i) {
      const double w = c.speeds[i];
      ConstraintValue cv;
      cv.constraint = k;
      cv.quantity = c.quantity;
      cv.mode = c.mode;
      cv.speed = w;
      cv.min = c.min;
      cv.max = c.max;
      if (c.within) {
        if (i < c.within_min.size()) cv.min = c.within_min[i];
        if (i < c.within_max.size()) cv.max = c.within_max[i];
      }
      const ModeValue* v = value_at(w, c.mode);
      double value = kNaN;
      Status st = v ? v->status : Status::failed;
      if (v) switch (c.quantity) {
          case QuantityKind::frequency:
            value = v->frequency;
            if (st == Status::near_bifurcation) st = Status::ok;
            break;
          case QuantityKind::natural_frequency:
            value = v->natural;
            if (st == Status::overdamped || st == Status::near_bifurcation) st = Status::ok;
            break;
          case QuantityKind::damping_ratio:
            value = v->damping;
            if (st == Status::overdamped || st == Status::near_bifurcation) st = Status::ok;
            break;
          case QuantityKind::std:
            value = v->std;
            break;
          case QuantityKind::peak_std_speed:
            break;
        }
      if (c.quantity == QuantityKind::std) {
        if (!use_std(v, c.mode, w, "std")) value = kNaN;
      } else {
        if (!std::isfinite(value) && st == Status::ok) st = Status::failed;
        if (st != Status::ok)
          fail(st, describe_failure(st, std::string(to_string(c.quantity)), c.mode, w));
      }
      cv.value = value;
      for (const auto& [bound, upper] : {std::pair{cv.min, false}, std::pair{cv.max, true}}) {
        if (!bound) continue;
        cv.scaled.push_back(std::isfinite(value)
                                ? (upper ? value - *bound : *bound - value) / scale_of(*bound)
                                : kViolated);
      }
      ev.constraints.push_back(cv);
    }
  }

  ev.max_violation = 0.0;
  for (ConstraintValue& cv : ev.constraints) {
    double worst = -std::numeric_limits<double>::infinity();
    for (double g : cv.scaled) worst = std::max(worst, g);
    cv.satisfied = std::isfinite(cv.value) && worst <= pr.optimiser.constraint_tolerance;
    ev.max_violation = std::max(ev.max_violation, std::max(worst, 0.0));
  }
  for (double g : ev.validity) ev.max_violation = std::max(ev.max_violation, g);
  if (!ev.analysed) ev.max_violation = std::max(ev.max_violation, kViolated);
  ev.feasible = ev.status == Status::ok && std::all_of(ev.constraints.begin(), ev.constraints.end(),
                                                       [](const auto& c) { return c.satisfied; });
  return ev;
}

DesignEvaluation resolve_bands(const Model& model, Workspace& ws, DesignProblem& pr) {
  for (ConstraintSpec& c : pr.constraints) {
    c.within_min.clear();
    c.within_max.clear();
  }
  // At the start design, without the bands (they are what is being found).
  DesignProblem plain = pr;
  for (ConstraintSpec& c : plain.constraints)
    if (c.within) c.min.reset(), c.max.reset();
  const DesignEvaluation ev = evaluate_design(model, ws, plain, start_design(pr));
  std::size_t row = 0;
  for (std::size_t k = 0; k < pr.constraints.size(); ++k) {
    ConstraintSpec& c = pr.constraints[k];
    const std::size_t rows = c.quantity == QuantityKind::peak_std_speed ? 1 : c.speeds.size();
    if (c.within) {
      for (std::size_t i = 0; i < rows; ++i) {
        const double v = ev.constraints[row + i].value;
        if (!std::isfinite(v)) {
          std::ostringstream os;
          os << "constraints[" << k << "].within: " << to_string(c.quantity) << " of mode "
             << c.mode + 1 << " at " << c.speeds[i] << " rad/s has no value at the start design ("
             << ev.reason << ")";
          throw std::invalid_argument(os.str());
        }
        c.within_min.push_back(v - *c.within * std::fabs(v));
        c.within_max.push_back(v + *c.within * std::fabs(v));
      }
    }
    row += rows;
  }
  return evaluate_design(model, ws, pr, start_design(pr));
}

namespace {

// Objective (scaled) and flattened scaled constraints of one design.
struct Flat {
  bool ok = false;
  double objective = kPenalty;
  Eigen::VectorXd constraints;
};

// Validity rows follow the constraints: one per std speed of the objective and of std
// constraints, one per peak search.
std::size_t validity_rows(const DesignProblem& pr) {
  std::size_t n = objective_needs_analysis(pr.objective.kind) ? pr.objective.speeds.size() : 0;
  for (const ConstraintSpec& c : pr.constraints)
    n += c.quantity == QuantityKind::std              ? c.speeds.size()
         : c.quantity == QuantityKind::peak_std_speed ? 1
                                                      : 0;
  return n;
}

std::size_t constraint_rows(const DesignProblem& pr) {
  std::size_t n = validity_rows(pr);
  for (const ConstraintSpec& c : pr.constraints) {
    if (c.quantity == QuantityKind::peak_std_speed) {
      n += 1;
      continue;
    }
    const bool lo = c.within ? true : c.min.has_value();
    const bool hi = c.within ? true : c.max.has_value();
    n += c.speeds.size() * ((lo ? 1 : 0) + (hi ? 1 : 0));
  }
  return n;
}

// Nominal values map linearly onto [0, 1]; tolerances logarithmically, since a tolerance is a
// scale (the cost w / T and the std ~ T are then smooth and alike at both ends of the box).
double physical(const DesignProblem& pr, const DesignVariable& v, double u) {
  if (pr.kind == DesignKind::allocate) return v.lower * std::pow(v.upper / v.lower, u);
  return v.lower + u * (v.upper - v.lower);
}

double dphysical(const DesignProblem& pr, const DesignVariable& v, double x) {
  if (pr.kind == DesignKind::allocate) return x * std::log(v.upper / v.lower);
  return v.upper - v.lower;
}

double unit_of(const DesignProblem& pr, const DesignVariable& v, double x) {
  if (v.upper <= v.lower) return 0.0;
  if (pr.kind == DesignKind::allocate) return std::log(x / v.lower) / std::log(v.upper / v.lower);
  return (x - v.lower) / (v.upper - v.lower);
}

std::vector<double> to_physical(const DesignProblem& pr, std::span<const double> u) {
  std::vector<double> x(u.size());
  for (std::size_t i = 0; i < u.size(); ++i) x[i] = physical(pr, pr.variables[i], u[i]);
  return x;
}

Flat flatten(const DesignEvaluation& ev, const DesignProblem& pr, double objective_scale) {
  Flat f;
  const std::size_t m = constraint_rows(pr);
  f.constraints = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(m), kViolated);
  f.ok = ev.analysed && std::isfinite(ev.objective) && ev.validity.size() == validity_rows(pr);
  if (!f.ok) return f;
  f.objective = ev.objective / objective_scale;
  Eigen::Index r = 0;
  for (const ConstraintValue& cv : ev.constraints)
    for (double g : cv.scaled)
      if (r < f.constraints.size()) f.constraints(r++) = std::isfinite(g) ? g : kViolated;
  for (double g : ev.validity)
    if (r < f.constraints.size()) f.constraints(r++) = g;
  return f;
}

}  // namespace

ScaledPoint evaluate_scaled(const Model& model, Workspace& ws, const DesignProblem& pr,
                            std::span<const double> unit, bool gradient, double objective_scale) {
  const std::size_t n = unit.size();
  auto run = [&](std::span<const double> u) {
    return flatten(evaluate_design(model, ws, pr, to_physical(pr, u)), pr, objective_scale);
  };
  ScaledPoint sp;
  const Flat centre = run(unit);
  sp.analyses = 1;
  sp.ok = centre.ok;
  sp.objective = centre.objective;
  sp.constraints = centre.constraints;
  if (!gradient) return sp;
  const auto m = centre.constraints.size();
  sp.objective_gradient = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  sp.constraint_gradient = Eigen::MatrixXd::Zero(m, static_cast<Eigen::Index>(n));
  if (!centre.ok) return sp;
  const double h = pr.optimiser.difference_step;
  const bool analysed_objective = objective_needs_analysis(pr.objective.kind);
  std::vector<double> u(unit.begin(), unit.end());
  for (std::size_t j = 0; j < n; ++j) {
    const auto jj = static_cast<Eigen::Index>(j);
    // Central where the stencil stays in the box, second-order one-sided at its edges.
    const double u0 = unit[j];
    Flat a, b;
    double ga = 0.0;
    Eigen::VectorXd gc;
    auto at = [&](double uj) {
      u[j] = uj;
      Flat f = run(u);
      u[j] = u0;
      ++sp.analyses;
      return f;
    };
    if (u0 - h >= 0.0 && u0 + h <= 1.0) {
      a = at(u0 + h);
      b = at(u0 - h);
      if (a.ok && b.ok) {
        ga = (a.objective - b.objective) / (2 * h);
        gc = (a.constraints - b.constraints) / (2 * h);
      } else if (a.ok) {
        ga = (a.objective - centre.objective) / h;
        gc = (a.constraints - centre.constraints) / h;
      } else if (b.ok) {
        ga = (centre.objective - b.objective) / h;
        gc = (centre.constraints - b.constraints) / h;
      }
    } else {
      const double s = u0 + h <= 1.0 ? 1.0 : -1.0;
      a = at(u0 + s * h);
      b = at(u0 + 2 * s * h);
      if (a.ok && b.ok) {
        ga = s * (-3 * centre.objective + 4 * a.objective - b.objective) / (2 * h);
        gc = s * (-3 * centre.constraints + 4 * a.constraints - b.constraints) / (2 * h);
      } else if (a.ok) {
        ga = s * (a.objective - centre.objective) / h;
        gc = s * (a.constraints - centre.constraints) / h;
      }
    }
    if (analysed_objective) sp.objective_gradient(jj) = ga;
    if (gc.size() == m) sp.constraint_gradient.col(jj) = gc;
  }
  // change and cost: exact.
  if (!analysed_objective) {
    const std::vector<double> x = to_physical(pr, unit);
    for (std::size_t j = 0; j < n; ++j) {
      const DesignVariable& v = pr.variables[j];
      const double width = dphysical(pr, v, x[j]);
      double d = 0.0;
      if (pr.objective.kind == ObjectiveKind::change) {
        const double b0 = pr.parameters[v.parameter];
        d = 2.0 * (x[j] - b0) / (scale_of(b0) * scale_of(b0));
      } else {
        d = -v.weight / (x[j] * x[j]);
      }
      sp.objective_gradient(static_cast<Eigen::Index>(j)) = d * width / objective_scale;
    }
  }
  return sp;
}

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
                        std::to_string(evaluations) + " evaluations");
    cached =
        evaluate_scaled(*model, ws, *problem, std::span<const double>(u, n), grad, objective_scale);
    analyses += cached.analyses;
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

// Quasi-random starts: a Halton sequence shifted by a seeded rotation (Cranley-Patterson).
std::uint64_t splitmix(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double radical_inverse(std::uint64_t i, unsigned base) {
  double f = 1.0, r = 0.0;
  while (i > 0) {
    f /= base;
    r += f * static_cast<double>(i % base);
    i /= base;
  }
  return r;
}

constexpr unsigned kPrimes[] = {2,  3,  5,  7,  11, 13, 17, 19, 23, 29, 31, 37, 41,
                                43, 47, 53, 59, 61, 67, 71, 73, 79, 83, 89, 97};

std::vector<double> quasi_random_start(std::size_t dim, std::uint64_t seed, int index) {
  std::uint64_t state = seed;
  std::vector<double> u(dim);
  for (std::size_t j = 0; j < dim; ++j) {
    const double shift = static_cast<double>(splitmix(state) >> 11) * 0x1.0p-53;
    const unsigned base = kPrimes[j % std::size(kPrimes)];
    double v = radical_inverse(static_cast<std::uint64_t>(index), base) + shift;
    v -= std::floor(v);
    u[j] = v;
  }
  return u;
}

}  // namespace

DesignResult optimise_design(const Model& model, DesignProblem pr,
                             const DesignRunOptions& options) {
  const Clock::time_point t0 = Clock::now();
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
  const double scale = result.start.status == Status::ok && std::isfinite(result.start.objective) &&
                               std::fabs(result.start.objective) > 1e-300
                           ? std::fabs(result.start.objective)
                           : 1.0;

  const std::vector<double> x0 = start_design(pr);
  std::vector<double> u0(n);
  for (std::size_t j = 0; j < n; ++j) u0[j] = unit_of(pr, pr.variables[j], x0[j]);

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
       << total.load() << " evaluations";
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
    std::vector<double> u = k == 0 ? u0 : quasi_random_start(n, pr.optimiser.seed, k);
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
  report(true);
  result.seconds = since(t0);
  return result;
}

}  // namespace spinvar
