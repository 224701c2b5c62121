#include "spinvar/design/design_evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "spinvar/design/design_analysis.hpp"
#include "spinvar/design/design_gradient.hpp"

namespace spinvar {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using detail::kViolated;
using detail::scale_of;

std::string describe_failure(Status s, const std::string& what, int mode, double speed) {
  std::ostringstream os;
  os << what << " of mode " << mode + 1 << " at " << speed << " rad/s: " << to_string(s);
  return os.str();
}

}  // namespace

DesignEvaluation evaluate_design(const Model& model, Workspace& ws, const DesignProblem& pr,
                                 std::span<const double> x, bool gradient) {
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
    if (ev.analysed && doubtful(ev.status)) ev.status = Status::ok;
    if (ev.analysed) flag(s, why);
    ev.analysed = false;
  };
  // The gradients, each point's formed once when first asked (after the analysis below).
  std::unique_ptr<DesignGradients> grads;
  const auto n = static_cast<Eigen::Index>(x.size());
  auto gradient_at = [&](double w, int mode, bool with_std, const std::string& what) {
    ModeValueGradient g;
    if (!grads) return g;
    g = grads->at(w, mode, with_std);
    if (g.status != Status::ok && ev.gradient_status == Status::ok) {
      ev.gradient_status = g.status;
      ev.gradient_reason = describe_failure(g.status, what + " gradient", mode, w);
    }
    return g;
  };
  auto or_zero = [&](const Eigen::VectorXd& v) {
    return v.size() == n && v.allFinite() ? v : Eigen::VectorXd(Eigen::VectorXd::Zero(n));
  };
  // A std at one speed: flagged or failed by its status, its validity row kept.
  auto use_std = [&](const ModeValue* v, int mode, double w, const char* what) {
    const Status st = v ? v->status : Status::failed;
    if (!v || !std::isfinite(v->std) || (st != Status::ok && !doubtful(st))) {
      fail(st == Status::ok ? Status::failed : st, describe_failure(st, what, mode, w));
      return false;
    }
    if (doubtful(st)) flag(st, describe_failure(st, what, mode, w));
    ev.validity.push_back(v->excess - 1.0);
    if (grads) ev.validity_gradient.push_back(or_zero(gradient_at(w, mode, true, what).excess));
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
  DesignAnalysis a;
  if (valid) a = analyse_design(model, ws, ev.parameters, ev.tolerances, pr);
  auto value_at = [&](double w, int mode) { return a.value(w, mode); };
  if (gradient && valid)
    grads = std::make_unique<DesignGradients>(model, ws, pr, ev.parameters, ev.tolerances, a);
  if (gradient) ev.objective_gradient = closed_form_objective_gradient(pr, x);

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
      // max_std's gradient is that of the first speed with the largest std (a subgradient of
      // the max where speeds tie).
      double mx = 0.0, sum = 0.0;
      Eigen::VectorXd dmx = Eigen::VectorXd::Zero(n), dsum = Eigen::VectorXd::Zero(n);
      bool all = valid;
      for (double w : o.speeds) {
        const ModeValue* v = value_at(w, o.mode);
        if (!use_std(v, o.mode, w, "std")) {
          all = false;
          continue;
        }
        const Eigen::VectorXd d =
            grads ? or_zero(gradient_at(w, o.mode, true, "std").std) : Eigen::VectorXd();
        if (v->std > mx && grads) dmx = d;
        if (grads) dsum += d;
        mx = std::max(mx, v->std);
        sum += v->std;
      }
      const double count = static_cast<double>(o.speeds.size());
      if (all) ev.objective = o.kind == ObjectiveKind::mean_std ? sum / count : mx;
      if (grads) ev.objective_gradient = o.kind == ObjectiveKind::mean_std ? dsum / count : dmx;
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
        // The grid was analysed with the rest of the design.
        const Peak pk =
            find_peak_std(model, ws, ev.parameters, c.mode, c.search, a, pr.equilibrium);
        const std::string why =
            describe_failure(pk.status, "peak std search", c.mode, c.search[pk.grid_index]);
        if (doubtful(pk.status))
          flag(pk.status, why);
        else if (pk.status != Status::ok)
          fail(pk.status, why);
        if (std::isfinite(pk.speed)) {
          ev.validity.push_back(pk.max_excess - 1.0);
          if (grads) ev.validity_gradient.push_back(Eigen::VectorXd::Zero(n));
        }
        if (grads && ev.gradient_status == Status::ok) {
          ev.gradient_status = Status::failed;
          ev.gradient_reason = "peak_std_speed has no exact gradient";
        }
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
            if (doubtful(st)) st = Status::ok;
            break;
          case QuantityKind::natural_frequency:
            value = v->natural_frequency;
            if (st == Status::overdamped || doubtful(st)) st = Status::ok;
            break;
          case QuantityKind::damping_ratio:
            value = v->damping_ratio;
            if (st == Status::overdamped || doubtful(st)) st = Status::ok;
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
      if (grads && std::isfinite(value)) {
        const std::string what(to_string(c.quantity));
        const ModeValueGradient g = gradient_at(w, c.mode, c.quantity == QuantityKind::std, what);
        cv.gradient = or_zero(c.quantity == QuantityKind::frequency           ? g.frequency
                              : c.quantity == QuantityKind::natural_frequency ? g.natural_frequency
                              : c.quantity == QuantityKind::damping_ratio     ? g.damping_ratio
                                                                              : g.std);
      }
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
  if (grads) ev.gradient_passes = grads->kernel_passes();
  ev.feasible = ev.status == Status::ok && std::all_of(ev.constraints.begin(), ev.constraints.end(),
                                                       [](const auto& c) { return c.satisfied; });
  return ev;
}

Eigen::VectorXd closed_form_objective_gradient(const DesignProblem& pr, std::span<const double> x) {
  const auto n = static_cast<Eigen::Index>(x.size());
  Eigen::VectorXd d = Eigen::VectorXd::Zero(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    const DesignVariable& v = pr.variables[jj];
    if (pr.objective.kind == ObjectiveKind::change) {
      const double b0 = pr.parameters[v.parameter];
      d(j) = 2.0 * (x[jj] - b0) / (scale_of(b0) * scale_of(b0));
    } else if (pr.objective.kind == ObjectiveKind::cost) {
      d(j) = -v.weight / (x[jj] * x[jj]);
    }
  }
  return d;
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

}  // namespace spinvar
