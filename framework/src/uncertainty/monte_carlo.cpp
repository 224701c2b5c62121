#include "spinvar/uncertainty/monte_carlo.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "common/splitmix.hpp"
#include "spinvar/common/contract.hpp"
#include "spinvar/common/errors.hpp"
#include "spinvar/io/text_table.hpp"

namespace spinvar {

void MonteCarloOptions::validate() const {
  detail::check_option(samples >= 2, "MonteCarloOptions", "samples", static_cast<double>(samples),
                       "must be >= 2 (a standard deviation needs two samples)");
}

void draw_sample(std::span<const double> nominal, const ToleranceCase& c, const Eigen::MatrixXd& L,
                 std::uint64_t seed, std::uint64_t index, std::vector<double>& values) {
  detail::SplitMix mix{seed};
  detail::SplitMix rng{mix.next() ^ (index * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull)};
  const auto k = static_cast<Eigen::Index>(c.tolerances.size());
  Eigen::VectorXd xi(k);
  for (Eigen::Index i = 0; i < k; i += 2) {
    // Box-Muller: two independent normals per pair of uniforms.
    const double r = std::sqrt(-2.0 * std::log(rng.uniform()));
    const double a = 2.0 * std::numbers::pi * rng.uniform();
    xi(i) = r * std::cos(a);
    if (i + 1 < k) xi(i + 1) = r * std::sin(a);
  }
  apply_marginals(nominal, c, L * xi, values);
}

MonteCarloResult monte_carlo(const Model& model, std::span<const double> nominal,
                             std::span<const double> speeds, std::span<const int> modes,
                             const ToleranceCase& c, const MonteCarloOptions& opt,
                             const EquilibriumOptions& eq) {
  opt.validate();
  const Eigen::MatrixXd L = correlation_factor(c);
  SampleLayout layout;
  layout.segments = {opt.samples};
  SampleReduction state = SampleReduction::start(speeds.size() * modes.size(), false);
  SamplingControl control;
  control.progress = opt.progress;
  control.stop = opt.stop;
  const bool whole = reduce_samples(
      model, layout,
      [&](std::size_t s, std::vector<double>& p) { draw_sample(nominal, c, L, opt.seed, s, p); },
      speeds, modes, eq, state, control);
  if (!whole)
    throw Interrupted("stopped in Monte Carlo after " + std::to_string(state.samples) + " of " +
                      counted(opt.samples, "sample"));
  MonteCarloResult r;
  r.samples = opt.samples;
  r.points.assign(speeds.size(), std::vector<MonteCarloPoint>(modes.size()));
  for (std::size_t i = 0; i < speeds.size(); ++i)
    for (std::size_t m = 0; m < modes.size(); ++m)
      r.points[i][m] = state.point(i * modes.size() + m);
  return r;
}

}  // namespace spinvar
