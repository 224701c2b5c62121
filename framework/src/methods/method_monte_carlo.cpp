// Plain Monte Carlo: seeded samples of the toleranced variables, each followed along all speeds
// (monte_carlo.hpp), with the standard errors of the mean and of the standard deviation.
#include "methods/method_sampling.hpp"
#include "spinvar/uncertainty/monte_carlo.hpp"

namespace spinvar {
namespace {

MethodOutput run_monte_carlo(const MethodContext& x, const ToleranceCase& c,
                             const std::any& options) {
  const auto& s = std::any_cast<const SamplingOptions&>(options);
  s.validate();
  SampleLayout layout;
  layout.segments = {s.samples};
  return detail::run_design(x, c, "monte_carlo", "monte carlo", layout, false,
                            [&, L = correlation_factor(c)](std::size_t k, std::vector<double>& p) {
                              draw_sample(x.parameters, c, L, s.seed, k, p);
                            });
}

}  // namespace

extern constinit const Method monte_carlo_method{
    .name = "monte_carlo",
    .label = "Monte Carlo",
    .plot_style = "with points pt 7 ps 0.9",
    .needs = {},
    .read_options = detail::read_sampling_options,
    .run = run_monte_carlo,
    .memory = detail::plain_sampling_memory,
};

}  // namespace spinvar
