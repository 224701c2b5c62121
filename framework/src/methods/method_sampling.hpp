#pragma once
// The sampling methods' shared run (internal): a design of samples drawn one at a time, their
// moments folded block by block along the speeds (monte_carlo.hpp), one row per speed and mode.
// The run stops where the sweep asks (MethodContext::sampling) and resumes from a checkpoint.
#include <functional>
#include <string>
#include <vector>

#include "io/json_reader.hpp"
#include "methods/method_detail.hpp"
#include "spinvar/uncertainty/sampling.hpp"

namespace spinvar::detail {

// Point s of a design in the unit cube, into u (one value per tolerance of the case).
using UnitPoint = std::function<void(std::size_t s, std::span<double> u)>;

// A design's samples mapped onto the case's variables (map_unit_sample).
inline DrawDesign unit_design(const MethodContext& x, const ToleranceCase& c, UnitPoint unit) {
  return [&x, &c, L = correlation_factor(c), unit = std::move(unit)](std::size_t s,
                                                                     std::vector<double>& p) {
    std::vector<double> u(c.tolerances.size());
    unit(s, u);
    map_unit_sample(x.parameters, c, L, u, p);
  };
}

// The rows of a sampling method: `layout` drawn by `draw`; `replicated` takes the standard
// errors from the spread of the segments' estimates (sampling.hpp), not from s / sqrt(n).
inline MethodOutput run_design(const MethodContext& x, const ToleranceCase& c,
                               std::string_view method, const std::string& label,
                               const SampleLayout& layout, bool replicated,
                               const DrawDesign& draw) {
  const std::size_t nq = x.quantities.size();
  const std::size_t points = x.speeds.size() * x.modes.size() * nq;
  SamplingCheckpoint* ck = x.sampling;
  SampleReduction state =
      ck && ck->resume ? *ck->resume : SampleReduction::start(points, replicated);
  const std::size_t total = layout.samples();
  SamplingControl control;
  if (ck) control.stop = ck->stop, control.folded = ck->folded;
  // A line at every tenth of the samples.
  control.progress = [&, shown = state.samples * 10 / total](std::size_t done,
                                                             std::size_t all) mutable {
    if (done * 10 / all == shown) return;
    shown = done * 10 / all;
    x.say(label + ", case " + c.name + ": " + std::to_string(done) + "/" + std::to_string(all) +
          " samples");
  };
  MethodOutput out;
  if (!reduce_samples(x.model, layout, draw, x.speeds, x.modes, x.equilibrium, state, control,
                      x.quantities)) {
    out.interrupted = true;
    return out;
  }
  out.evaluations = static_cast<long>(total * x.speeds.size());
  for (std::size_t i = 0; i < x.speeds.size(); ++i)
    for (std::size_t m = 0; m < x.modes.size(); ++m)
      for (std::size_t q = 0; q < nq; ++q) {
        const MonteCarloPoint pt = state.point((i * x.modes.size() + m) * nq + q);
        MomentRow row{
            c.name,         x.speeds[i], x.modes[m] + 1, x.quantities[q], std::string(method),
            pt.mean,        pt.std,      pt.mean_se,     pt.std_se,       pt.damping_ratio,
            pt.evaluations, 0.0,         pt.status};
        row.overdamped_fraction = pt.overdamped_fraction();
        row.failed_fraction = pt.failed_fraction();
        row.tracking_failed_fraction = pt.tracking_failed_fraction();
        out.rows.push_back(std::move(row));
      }
  return out;
}

// A sampling method's `samples` option: an integer from `lo` to max_samples.
inline std::size_t read_samples(const Reader& r, const boost::json::value& v,
                                const std::string& path, std::int64_t lo = 2) {
  return static_cast<std::size_t>(
      r.integer(v, path, lo, max_samples,
                "an integer from " + std::to_string(lo) + " to " + std::to_string(max_samples)));
}

// The options {"samples", "seed"} of Monte Carlo and Latin hypercube.
inline std::any read_sampling_options(const Reader& r, const boost::json::object& o,
                                      const std::string& path) {
  SamplingOptions s;
  r.check_keys(o, path, {"samples", "seed"});
  if (const boost::json::value* v = o.if_contains("samples"))
    s.samples = read_samples(r, *v, path + ".samples");
  if (const boost::json::value* v = o.if_contains("seed")) s.seed = r.seed(*v, path + ".seed");
  return s;
}

// Memory of a plain (not replicated) sampling run.
inline std::size_t plain_sampling_memory(const std::any&, std::size_t points, std::size_t threads) {
  return reduction_memory(points, false, threads);
}

}  // namespace spinvar::detail
