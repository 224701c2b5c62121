// Latin hypercube sampling: one sample in each of n strata of every variable (sampling.hpp).
// The standard errors are plain Monte Carlo's s / sqrt(n); for the mean they are an upper bound
// (the variance of a Latin hypercube mean is at most n / (n - 1) times that of n independent
// samples, Owen 1997).
#include "io/json_reader.hpp"
#include "methods/method_sampling.hpp"

namespace spinvar {
namespace {

MethodOutput run_latin_hypercube(const MethodContext& x, const ToleranceCase& c,
                                 const std::any& options) {
  const auto& s = std::any_cast<const SamplingOptions&>(options);
  s.validate();
  SampleLayout layout;
  layout.segments = {s.samples};
  return detail::run_design(x, c, "latin_hypercube", "latin hypercube", layout, false,
                            detail::unit_design(x, c, [&](std::size_t k, std::span<double> u) {
                              latin_hypercube_point(k, s.samples, s.seed, u);
                            }));
}

}  // namespace

extern constinit const Method latin_hypercube_method{
    .name = "latin_hypercube",
    .label = "Latin hypercube",
    .plot_style = "with points pt 4 ps 0.9",
    .needs = {},
    .read_options = detail::read_sampling_options,
    .run = run_latin_hypercube,
    .memory = detail::plain_sampling_memory,
};

}  // namespace spinvar
