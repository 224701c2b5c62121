#pragma once
// The sampling methods' shared run (internal): a design of n points in the unit cube mapped onto
// the case's variables, evaluated along the speeds, summarised per speed and mode.
#include <functional>
#include <string>
#include <vector>

#include "method_detail.hpp"
#include "spinvar/sampling.hpp"

namespace spinvar::detail {

// points: n x tolerances, row-major, in (0, 1). summary(x, zeta) gives one row's statistics.
inline MethodOutput run_design(
    const MethodContext& x, const ToleranceCase& c, std::string_view method,
    const std::string& label, const std::vector<double>& points,
    const std::function<MonteCarloPoint(std::span<const double>, std::span<const double>)>&
        summary) {
  const std::size_t d = c.tolerances.size();
  const std::size_t n = d == 0 ? 0 : points.size() / d;
  const Eigen::MatrixXd L = correlation_factor(c);
  const SampleValues v = evaluate_samples(
      x.model, n,
      [&](std::size_t s, std::vector<double>& p) {
        map_unit_sample(x.parameters, c, L, std::span<const double>(points).subspan(s * d, d), p);
      },
      x.speeds, x.modes, x.equilibrium,
      [&](std::size_t done, std::size_t total) {
        if (done % std::max<std::size_t>(1, total / 10) == 0 || done == total)
          x.say(label + ", case " + c.name + ": " + std::to_string(done) + "/" +
                std::to_string(total) + " samples");
      });
  MethodOutput out;
  out.evaluations = static_cast<long>(n * x.speeds.size());
  std::vector<double> f, z;
  for (std::size_t i = 0; i < x.speeds.size(); ++i)
    for (std::size_t m = 0; m < x.modes.size(); ++m) {
      v.point(i, m, f, z);
      const MonteCarloPoint pt = summary(f, z);
      out.rows.push_back({c.name, x.speeds[i], x.modes[m] + 1, std::string(method), pt.mean, pt.std,
                          pt.mean_se, pt.std_se, pt.damping_ratio, pt.evaluations, 0.0, pt.status});
    }
  return out;
}

}  // namespace spinvar::detail
