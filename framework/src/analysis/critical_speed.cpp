#include "spinvar/analysis/critical_speed.hpp"

#include <algorithm>
#include <cmath>

#include "spinvar/analysis/sensitivity.hpp"

namespace spinvar {
namespace {

// The mode at one speed as a path from rest reaches it: the same tracking as the sweep's.
struct Point {
  NominalPath path;
  Status status = Status::failed;
  double frequency = CriticalSpeed::kNaN;
};

Point point_at(const Model& model, Workspace& ws, std::span<const double> p, double speed,
               std::size_t mode, const EquilibriumOptions& options) {
  Point pt;
  const double speeds[1] = {speed};
  pt.path = follow_path(model, ws, p, speeds, options);
  pt.status = mode_status(pt.path, 0, mode);
  if (pt.status == Status::ok) pt.frequency = pt.path.modal[0].modes[mode].frequency;
  return pt;
}

}  // namespace

std::vector<CriticalSpeed> critical_speeds(const Model& model, Workspace& ws,
                                           std::span<const double> p, const NominalPath& path,
                                           std::span<const int> modes,
                                           std::span<const double> orders,
                                           std::span<const std::size_t> variables,
                                           const EquilibriumOptions& options) {
  std::vector<CriticalSpeed> out;
  const std::size_t n = path.speeds.size();
  for (const int mode : modes) {
    const auto mi = static_cast<std::size_t>(mode);
    // f - k Omega at each speed where the mode is ok (NaN elsewhere: no crossing there).
    std::vector<double> f(n, CriticalSpeed::kNaN);
    for (std::size_t i = 0; i < n; ++i)
      if (mode_status(path, i, mi) == Status::ok) f[i] = path.modal[i].modes[mi].frequency;
    for (const double k : orders)
      for (std::size_t i = 0; i + 1 < n; ++i) {
        double a = path.speeds[i], b = path.speeds[i + 1];
        double ha = f[i] - k * a, hb = f[i + 1] - k * b;
        if (!(std::isfinite(ha) && std::isfinite(hb))) continue;
        // A crossing at a grid speed belongs to the interval that starts there.
        if (ha != 0.0 && !((ha < 0) != (hb < 0) && hb != 0.0)) continue;
        CriticalSpeed c;
        c.mode = mode;
        c.order = k;
        // Illinois: regula falsi that halves the weight of an end kept twice, so that both
        // ends close in; each trial point from rest.
        double x = a;
        Point at;
        bool converged = ha == 0.0;
        int kept = 0;  // +1: a kept twice in a row, -1: b
        for (int it = 0; !converged && it < 100; ++it) {
          x = b - hb * (b - a) / (hb - ha);
          if (!(x > a && x < b)) x = 0.5 * (a + b);
          at = point_at(model, ws, p, x, mi, options);
          ++c.evaluations;
          if (at.status != Status::ok) break;
          const double hx = at.frequency - k * x;
          if (hx == 0.0 || b - a <= 1e-12 * std::max(1.0, x)) {
            converged = true;
            break;
          }
          if ((hx < 0) == (hb < 0)) {
            b = x, hb = hx;
            if (kept == 1) ha *= 0.5;
            kept = 1;
          } else {
            a = x, ha = hx;
            if (kept == -1) hb *= 0.5;
            kept = -1;
          }
          if (std::abs(hx) <= 1e-14 * std::max(1.0, k * x)) converged = true;
        }
        if (c.evaluations == 0) {
          at = point_at(model, ws, p, x, mi, options);
          ++c.evaluations;
        }
        c.speed = x;
        if (!converged || at.status != Status::ok) {
          c.status = converged ? at.status : Status::not_converged;
          out.push_back(std::move(c));
          continue;
        }
        // The slope along the speed by a central difference, its step well inside the
        // interval's scale (truncation ~ d^2, rounding ~ 1e-16 / d, both far below 1e-8).
        const double d = 1e-5 * std::max(x, 1e-3);
        const Point lo = point_at(model, ws, p, std::max(0.0, x - d), mi, options);
        const Point hi = point_at(model, ws, p, x + d, mi, options);
        c.evaluations += 2;
        c.slope = (hi.frequency - lo.frequency) / (x + d - std::max(0.0, x - d));
        const Sensitivity s = sensitivities(model, ws, p, x, at.path.equilibria[0],
                                            at.path.linearisations[0], at.path.modal[0], variables);
        const double denominator = c.slope - k;
        if (s.status != Status::ok || !std::isfinite(c.slope) || denominator == 0.0) {
          c.status = s.status != Status::ok ? s.status : Status::failed;
        } else {
          c.gradient = -s.dfrequency.row(static_cast<Eigen::Index>(mi)).transpose() / denominator;
        }
        out.push_back(std::move(c));
      }
  }
  return out;
}

}  // namespace spinvar
