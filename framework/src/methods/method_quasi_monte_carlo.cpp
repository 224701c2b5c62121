// Randomised quasi Monte Carlo: Owen-scrambled Sobol points, in independent scramblings whose
// spread gives the standard errors (sampling.hpp).
#include "io/json_reader.hpp"
#include "methods/method_sampling.hpp"
#include "spinvar/common/contract.hpp"

namespace spinvar {
namespace {

struct QuasiMonteCarloOptions {
  std::size_t samples = 4096;  // in all, over the scramblings
  std::uint64_t seed = 1;
  std::size_t scramblings = 8;
  void validate() const {
    constexpr std::string_view o = "QuasiMonteCarloOptions";
    detail::check_option(scramblings >= 2 && scramblings <= 1'000'000, o, "scramblings",
                         static_cast<double>(scramblings), "must be from 2 to 1000000");
    detail::check_option(samples >= 2 * scramblings && samples <= max_samples, o, "samples",
                         static_cast<double>(samples),
                         "must be from 2 scramblings to " + std::to_string(max_samples));
  }
};

std::any read_quasi_monte_carlo(const detail::Reader& r, const boost::json::object& o,
                                const std::string& path) {
  QuasiMonteCarloOptions q;
  r.check_keys(o, path, {"samples", "seed", "scramblings"});
  if (const boost::json::value* v = o.if_contains("scramblings"))
    q.scramblings = static_cast<std::size_t>(
        r.integer(*v, path + ".scramblings", 2, 1'000'000, "an integer from 2 to 1000000"));
  if (const boost::json::value* v = o.if_contains("samples")) {
    q.samples = detail::read_samples(r, *v, path + ".samples",
                                     static_cast<std::int64_t>(2 * q.scramblings));
  } else if (q.samples < 2 * q.scramblings) {
    q.samples = 2 * q.scramblings;
  }
  if (const boost::json::value* v = o.if_contains("seed")) q.seed = r.seed(*v, path + ".seed");
  return q;
}

MethodOutput run_quasi_monte_carlo(const MethodContext& x, const ToleranceCase& c,
                                   const std::any& options) {
  const auto& q = std::any_cast<const QuasiMonteCarloOptions&>(options);
  q.validate();
  // Scrambling k holds samples / scramblings points (the first ones one more for a remainder),
  // each the start of the same Sobol sequence under its own scramble.
  const std::size_t base = q.samples / q.scramblings, rem = q.samples % q.scramblings;
  SampleLayout layout;
  layout.segments.assign(q.scramblings, base);
  for (std::size_t k = 0; k < rem; ++k) ++layout.segments[k];
  return detail::run_design(
      x, c, "quasi_monte_carlo", "quasi monte carlo", layout, true,
      detail::unit_design(x, c, [&q, base, rem](std::size_t s, std::span<double> u) {
        // Sample s is point i of scrambling k.
        std::size_t k, i;
        if (s < rem * (base + 1)) {
          k = s / (base + 1), i = s % (base + 1);
        } else {
          k = rem + (s - rem * (base + 1)) / base;
          i = (s - rem * (base + 1)) % base;
        }
        sobol_point(i, q.seed + 0x9E3779B97F4A7C15ull * k, u);
      }));
}

}  // namespace

extern constinit const Method quasi_monte_carlo_method{
    .name = "quasi_monte_carlo",
    .label = "quasi Monte Carlo",
    .plot_style = "with points pt 6 ps 0.9",
    .needs = {},
    .read_options = read_quasi_monte_carlo,
    .run = run_quasi_monte_carlo,
    .memory = [](const std::any&, std::size_t points,
                 std::size_t threads) { return reduction_memory(points, true, threads); },
};

}  // namespace spinvar
