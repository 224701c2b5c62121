// Randomised quasi Monte Carlo: Owen-scrambled Sobol points, in independent scramblings whose
// spread gives the standard errors (sampling.hpp).
#include <limits>

#include "method_sampling.hpp"
#include "study_detail.hpp"

namespace spinvar {
namespace {

struct QuasiMonteCarloOptions {
  std::size_t samples = 4096;  // in all, over the scramblings
  std::uint64_t seed = 1;
  std::size_t scramblings = 8;
};

std::any read_quasi_monte_carlo(const detail::Reader& r, const boost::json::object& o,
                                const std::string& path) {
  QuasiMonteCarloOptions q;
  r.check_keys(o, path, {"samples", "seed", "scramblings"});
  if (const boost::json::value* v = o.if_contains("scramblings"))
    q.scramblings = static_cast<std::size_t>(
        r.integer(*v, path + ".scramblings", 2, 1'000'000, "an integer from 2 to 1000000"));
  if (const boost::json::value* v = o.if_contains("samples")) {
    const auto lo = static_cast<std::int64_t>(2 * q.scramblings);
    q.samples = static_cast<std::size_t>(
        r.integer(*v, path + ".samples", lo, std::numeric_limits<std::uint32_t>::max(),
                  "an integer >= " + std::to_string(lo) + " (2 per scrambling) and < 2^32"));
  } else if (q.samples < 2 * q.scramblings) {
    q.samples = 2 * q.scramblings;
  }
  if (const boost::json::value* v = o.if_contains("seed")) q.seed = r.seed(*v, path + ".seed");
  return q;
}

MethodOutput run_quasi_monte_carlo(const MethodContext& x, const ToleranceCase& c,
                                   const std::any& options) {
  const auto& q = std::any_cast<const QuasiMonteCarloOptions&>(options);
  const std::size_t d = c.tolerances.size();
  // Scrambling k holds samples / scramblings points (the first ones one more for a remainder),
  // each the start of the same Sobol sequence under its own scramble.
  std::vector<std::size_t> sizes(q.scramblings, q.samples / q.scramblings);
  for (std::size_t k = 0; k < q.samples % q.scramblings; ++k) ++sizes[k];
  std::vector<double> points;
  points.reserve(q.samples * d);
  for (std::size_t k = 0; k < q.scramblings; ++k) {
    const std::vector<double> u = sobol_points(sizes[k], d, q.seed + 0x9E3779B97F4A7C15ull * k);
    points.insert(points.end(), u.begin(), u.end());
  }
  return detail::run_design(x, c, "quasi_monte_carlo", "quasi monte carlo", points,
                            [&](std::span<const double> f, std::span<const double> z) {
                              return replicated_summary(f, z, sizes);
                            });
}

}  // namespace

extern constinit const Method quasi_monte_carlo_method{
    .name = "quasi_monte_carlo",
    .label = "quasi Monte Carlo",
    .plot_style = "with points pt 6 ps 0.9",
    .needs = {},
    .read_options = read_quasi_monte_carlo,
    .run = run_quasi_monte_carlo,
};

}  // namespace spinvar
