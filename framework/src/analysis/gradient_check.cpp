#include "spinvar/analysis/gradient_check.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/analysis/sensitivity.hpp"
#include "spinvar/analysis/tracking.hpp"

namespace spinvar {
namespace {

// What the pipeline's frequencies are good to: Newton's tolerance carried through the
// linearisation and the eigen solver, relative to the value, with an absolute floor.
constexpr double kNoise = 1e-11;
constexpr double kNoiseFloor = 1e-14;
constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr double kPrecise = 1e-2;

// Each mode's frequency and damping ratio, in turn: [2 j] and [2 j + 1].
Eigen::VectorXd values_of(const ModalResult& m) {
  const auto n = static_cast<Eigen::Index>(m.modes.size());
  Eigen::VectorXd out(2 * n);
  for (Eigen::Index j = 0; j < n; ++j) {
    out(2 * j) = m.modes[static_cast<std::size_t>(j)].frequency;
    out(2 * j + 1) = m.modes[static_cast<std::size_t>(j)].damping_ratio;
  }
  return out;
}

// The frequencies and damping ratios of every mode at `params` (tracked to `base`), from the
// equilibrium continued from `from`; false if there is none.
bool values_at(const Model& model, Workspace& ws, const std::vector<double>& params, double speed,
               const Equilibrium& from, const ModalResult& base, const EquilibriumOptions& opt,
               Eigen::VectorXd& out) {
  const Equilibrium e =
      solve_equilibrium(model, ws, params, speed, from.q, opt, nullptr, &from.multipliers);
  if (e.status != Status::ok) return false;
  ModalResult m = modal_analysis(linearise(e));
  if (m.status != Status::ok || m.modes.size() != base.modes.size()) return false;
  track_modes(base, m, ws.modal);
  out = values_of(m);
  return true;
}

}  // namespace

GradientCheck check_gradients(const Model& model, std::span<const double> params, double speed,
                              double tolerance, const EquilibriumOptions& opt) {
  GradientCheck out;
  model.check_parameters(params);
  Workspace ws;
  const std::vector<double> p(params.begin(), params.end());
  const Equilibrium eq = equilibrium_at(model, ws, p, speed, opt);
  const Linearisation lin = linearise(eq);
  const ModalResult modal = modal_analysis(lin);
  out.status = eq.status != Status::ok ? eq.status : modal.status;
  if (out.status != Status::ok) return out;
  const std::vector<std::size_t> vars = model.parameters().design_variables();
  const Sensitivity s = sensitivities(model, ws, p, speed, eq, lin, modal, vars);
  const auto nm = static_cast<Eigen::Index>(modal.modes.size());
  const Eigen::VectorXd f0 = values_of(modal);
  double top_f = 0.0, top_z = 1.0;
  for (Eigen::Index j = 0; j < nm; ++j) {
    top_f = std::max(top_f, std::abs(f0(2 * j)));
    top_z = std::max(top_z, std::abs(f0(2 * j + 1)));
  }
  std::ostringstream report;
  report.precision(10);
  double worst_excess = -1.0;
  bool all = true;
  for (std::size_t k = 0; k < vars.size(); ++k) {
    const std::size_t v = vars[k];
    const Parameter& par = model.parameters()[v];
    // Steps on the parameter's own scale (its range's where it is 0), inside its range.
    const double range = par.upper - par.lower;
    const double scale = p[v] != 0.0 ? std::abs(p[v]) : std::min(1.0, range);
    const double room = std::min(0.5 * (p[v] - par.lower), 0.5 * (par.upper - p[v]));
    if (!(room > 0.0)) {
      report << "d/d" << par.name << ": not checked, at a bound of its range\n";
      continue;
    }
    // Per entry, of the starting steps 1e-3, 4e-3, 1.6e-2 and 6.4e-2 of the scale, the one whose
    // difference has the smallest estimated error: a parameter that moves the values little
    // (a small inertia) needs a longer step to rise above the pipeline's precision.
    Eigen::VectorXd fd = Eigen::VectorXd::Zero(2 * nm), at = Eigen::VectorXd::Zero(2 * nm);
    Eigen::VectorXd error = Eigen::VectorXd::Constant(2 * nm, kInfinity);
    bool differenced = false;
    for (double factor : {1e-3, 4e-3, 1.6e-2, 6.4e-2}) {
      const double h = std::min(factor * scale, room);
      // Central differences at h, h/2, h/4 and two Richardson extrapolations (error O(h^6)).
      Eigen::VectorXd d[3];
      bool ok = true;
      for (int i = 0; i < 3 && ok; ++i) {
        const double hi = std::ldexp(h, -i);
        std::vector<double> lo = p, up = p;
        lo[v] -= hi;
        up[v] += hi;
        Eigen::VectorXd a, b;
        ok = values_at(model, ws, lo, speed, eq, modal, opt, a) &&
             values_at(model, ws, up, speed, eq, modal, opt, b);
        if (ok) d[i] = (b - a) / (2.0 * hi);
      }
      if (!ok) break;  // a longer step would leave the equilibrium's branch too
      differenced = true;
      const Eigen::VectorXd r1a = (4.0 * d[1] - d[0]) / 3.0, r1b = (4.0 * d[2] - d[1]) / 3.0;
      const Eigen::VectorXd r2 = (16.0 * r1b - r1a) / 15.0;
      const double hmin = h / 4.0;
      for (Eigen::Index j = 0; j < 2 * nm; ++j) {
        const double truncation = std::abs(r2(j) - r1b(j));
        const double rounding = 2.0 * (kNoise * std::abs(f0(j)) + kNoiseFloor) / hmin;
        if (truncation + rounding < error(j)) {
          fd(j) = r2(j);
          error(j) = truncation + rounding;
          at(j) = hmin;
        }
      }
      if (h == room) break;
    }
    if (!differenced) {
      out.status = Status::failed;
      out.worst = "d/d" + par.name + ": no equilibrium or modes at a shifted value";
      return out;
    }
    for (Eigen::Index j = 0; j < 2 * nm; ++j) {
      const auto mode = static_cast<Eigen::Index>(j / 2);
      const bool frequency = j % 2 == 0;
      const auto kk = static_cast<Eigen::Index>(k);
      const double ad = frequency ? s.dfrequency(mode, kk) : s.ddamping(mode, kk);
      const double estimated = error(j), hmin = at(j);
      // A derivative below this is zero at the pipeline's precision: on the scale of the largest
      // frequency (of damping ratios, at least 1) over the parameter's.
      const double size = std::max(std::abs(fd(j)), 1e-9 * (frequency ? top_f : top_z) / scale);
      const double diff = std::abs(ad - fd(j));
      const double relative = std::isfinite(diff) ? diff / size : kInfinity;
      const double accepted = tolerance * size + 3.0 * estimated;
      // A difference that no step makes precise to 1 % (of itself, or of 1e-4 of the natural
      // scale, a change of the value by itself over one of the parameter) confirms nothing.
      const double natural = (frequency ? top_f : top_z) / scale;
      const bool precise = estimated <= kPrecise * std::max(std::abs(fd(j)), 1e-4 * natural);
      const double excess = std::isfinite(diff) && precise ? diff / accepted : kInfinity;
      const std::string what = "mode " + std::to_string(mode + 1) + ", d" +
                               (frequency ? "frequency" : "damping_ratio") + "/d" + par.name;
      report << what << ": autodiff " << ad + 0.0 << ", difference " << fd(j) + 0.0 << " (step "
             << hmin << ", estimated error " << estimated << ")\n";
      out.max_error = std::max(out.max_error, relative);
      if (!(excess <= 1.0)) all = false;
      if (excess > worst_excess) {
        worst_excess = excess;
        std::ostringstream w;
        w.precision(6);
        w << what << ": autodiff " << ad + 0.0 << " vs difference " << fd(j) + 0.0
          << " (smallest step " << hmin << ", estimated error of the difference " << estimated
          << ")";
        out.worst = w.str();
        out.worst_relative = relative;
      }
    }
  }
  out.report = report.str();
  out.ok = all;
  return out;
}

}  // namespace spinvar
