// Stochastic collocation: tensor Gauss-Hermite (Gauss-Legendre for an independent uniform
// variable) or a Smolyak sparse grid of them over the case's variables (collocation.hpp), each
// node one full evaluation of the model through Monte Carlo's per-sample path.
#include <string>

#include "io/json_reader.hpp"
#include "methods/method_detail.hpp"
#include "spinvar/io/text_table.hpp"
#include "spinvar/uncertainty/collocation.hpp"

namespace spinvar {
namespace {

std::any read_collocation(const detail::Reader& r, const boost::json::object& o,
                          const std::string& path) {
  CollocationOptions c;
  r.check_keys(o, path, {"level", "grid"});
  if (const boost::json::value* v = o.if_contains("level"))
    c.level = static_cast<int>(
        r.integer(*v, path + ".level", 1, max_collocation_level,
                  "an integer from 1 to " + std::to_string(max_collocation_level)));
  if (const boost::json::value* v = o.if_contains("grid")) {
    const std::string g = r.string(*v, path + ".grid");
    if (g == "tensor")
      c.grid = CollocationGrid::tensor;
    else if (g == "smolyak")
      c.grid = CollocationGrid::smolyak;
    else
      r.fail(path + ".grid", "expected 'tensor' or 'smolyak', got " + detail::in_quotes(g) +
                                 detail::suggestion(g, {"tensor", "smolyak"}));
  }
  return c;
}

MethodOutput run_collocation(const MethodContext& x, const ToleranceCase& c,
                             const std::any& options) {
  const auto& o = std::any_cast<const CollocationOptions&>(options);
  o.validate();
  const LatentSpace space(c);
  Grid grid;
  try {
    grid = collocation_grid(space, o);
  } catch (const std::invalid_argument& e) {
    throw InputError("", "methods: collocation, case " + c.name, e.what());
  }
  x.say("collocation, case " + c.name + ": " + counted(grid.size(), "node") + " over " +
        counted(space.dim(), "variable"));
  const std::atomic<bool>* stop = x.sampling ? x.sampling->stop : nullptr;
  const auto points = grid_moments(x.model, x.parameters, x.speeds, x.modes, x.equilibrium, space,
                                   grid, stop, {}, x.quantities);
  MethodOutput out;
  if (!points) {
    out.interrupted = true;
    return out;
  }
  out.evaluations = static_cast<long>(grid.size() * x.speeds.size());
  for (std::size_t i = 0; i < x.speeds.size(); ++i)
    for (std::size_t m = 0; m < x.modes.size(); ++m)
      for (std::size_t q = 0; q < x.quantities.size(); ++q) {
        const MonteCarloPoint& pt = (*points)[(i * x.modes.size() + m) * x.quantities.size() + q];
        MomentRow row{c.name,        x.speeds[i],      x.modes[m] + 1, x.quantities[q],
                      "collocation", pt.mean,          pt.std,         pt.mean_se,
                      pt.std_se,     pt.damping_ratio, pt.evaluations, 0.0,
                      pt.status};
        // The nodes without a value (weighted nodes, so a share of nodes, not of probability).
        row.failed_fraction = pt.failed_fraction();
        row.tracking_failed_fraction = pt.tracking_failed_fraction();
        out.rows.push_back(std::move(row));
      }
  return out;
}

}  // namespace

extern constinit const Method collocation_method{
    .name = "collocation",
    .label = "collocation",
    .plot_style = "with linespoints pt 4 ps 0.9 lw 1.5 dt 3",
    .needs = {},
    .read_options = read_collocation,
    .run = run_collocation,
    .memory = [](const std::any&, std::size_t points, std::size_t) -> std::size_t {
      return 3 * collocation_chunk * points * sizeof(double) + 64 * points;
    },
};

}  // namespace spinvar
