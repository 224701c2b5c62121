// Plain Monte Carlo: seeded samples of the toleranced variables, each followed along all speeds
// (monte_carlo.hpp), with the standard errors of the mean and of the standard deviation.
#include <algorithm>
#include <limits>

#include "method_detail.hpp"
#include "spinvar/monte_carlo.hpp"
#include "study_detail.hpp"

namespace spinvar {
namespace {

std::any read_monte_carlo(const detail::Reader& r, const boost::json::object& o,
                          const std::string& path) {
  SamplingOptions s;
  r.check_keys(o, path, {"samples", "seed"});
  if (const boost::json::value* v = o.if_contains("samples"))
    s.samples = static_cast<std::size_t>(r.integer(
        *v, path + ".samples", 2, std::numeric_limits<std::int64_t>::max(), "an integer >= 2"));
  if (const boost::json::value* v = o.if_contains("seed")) s.seed = r.seed(*v, path + ".seed");
  return s;
}

MethodOutput run_monte_carlo(const MethodContext& x, const ToleranceCase& c,
                             const std::any& options) {
  const auto& s = std::any_cast<const SamplingOptions&>(options);
  MonteCarloOptions mo;
  mo.samples = s.samples;
  mo.seed = s.seed;
  const std::string label = "monte carlo, case " + c.name;
  mo.progress = [&](std::size_t done, std::size_t total) {
    if (done % std::max<std::size_t>(1, total / 10) == 0 || done == total)
      x.say(label + ": " + std::to_string(done) + "/" + std::to_string(total) + " samples");
  };
  const MonteCarloResult mc =
      monte_carlo(x.model, x.parameters, x.speeds, x.modes, c, mo, x.equilibrium);
  MethodOutput out;
  out.evaluations = static_cast<long>(mo.samples * x.speeds.size());
  for (std::size_t i = 0; i < x.speeds.size(); ++i)
    for (std::size_t m = 0; m < x.modes.size(); ++m) {
      const MonteCarloPoint& pt = mc.points[i][m];
      out.rows.push_back({c.name, x.speeds[i], x.modes[m] + 1, "monte_carlo", pt.mean, pt.std,
                          pt.mean_se, pt.std_se, pt.damping_ratio, pt.evaluations, 0.0, pt.status});
    }
  return out;
}

}  // namespace

extern constinit const Method monte_carlo_method{
    .name = "monte_carlo",
    .label = "Monte Carlo",
    .plot_style = "with points pt 7 ps 0.9",
    .needs = {},
    .read_options = read_monte_carlo,
    .run = run_monte_carlo,
};

}  // namespace spinvar
