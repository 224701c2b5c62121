#include "spinvar/uncertainty/collocation.hpp"

#include <tbb/enumerable_thread_specific.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>

#include "common/parallel.hpp"
#include "spinvar/common/contract.hpp"
#include "spinvar/io/text_table.hpp"
#include "spinvar/kernel/workspace.hpp"
#include "spinvar/uncertainty/quadrature.hpp"

namespace spinvar {

void CollocationOptions::validate() const {
  constexpr std::string_view o = "CollocationOptions";
  detail::check_option(level >= 1 && level <= max_rule_points, o, "level", level,
                       "must be from 1 to " + std::to_string(max_rule_points));
  detail::check_option(grid == CollocationGrid::tensor || grid == CollocationGrid::smolyak, o,
                       "grid", static_cast<double>(static_cast<int>(grid)),
                       "must be tensor or smolyak");
}

Grid collocation_grid(const LatentSpace& space, const CollocationOptions& o) {
  const std::size_t d = space.dim();
  if (d == 0) {
    Grid g;
    g.weights = {1.0};
    return g;
  }
  const bool tensor = o.grid == CollocationGrid::tensor;
  const double n = tensor ? tensor_grid_size(d, o.level) : smolyak_grid_size(d, o.level);
  if (!(n <= max_collocation_nodes)) {
    char count[32];
    std::snprintf(count, sizeof count, "%.3g", n);
    throw std::invalid_argument(
        std::string("collocation level ") + std::to_string(o.level) + " on a " +
        (tensor ? "tensor" : "smolyak") + " grid over " + counted(d, "variable") + " needs " +
        count + " nodes, more than the " +
        std::to_string(static_cast<long>(max_collocation_nodes)) + " allowed: lower the level" +
        (tensor ? " or use \"grid\": \"smolyak\"" : ""));
  }
  return tensor ? tensor_grid(space.kinds(), o.level) : smolyak_grid(space.kinds(), o.level);
}

std::optional<std::vector<MonteCarloPoint>> grid_moments(
    const Model& model, std::span<const double> nominal, std::span<const double> speeds,
    std::span<const int> modes, const EquilibriumOptions& eq, const LatentSpace& space,
    const Grid& grid, const std::atomic<bool>* stop,
    const std::function<void(std::size_t, std::size_t)>& progress,
    std::span<const Quantity> quantities) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const std::size_t nq = quantities.size();
  const std::size_t points = speeds.size() * modes.size();
  const std::size_t nodes = grid.size();
  // Weighted sums per point, shifted by the first value seen (in node order) to keep the
  // variance free of cancellation: weight, sum w (f - s), sum w (f - s)^2, sum w zeta.
  struct Sums {
    bool shifted = false;
    double shift = 0.0, w = 0.0, s1 = 0.0, s2 = 0.0, zeta = 0.0;
    long valid = 0, failed = 0, untracked = 0;
  };
  std::vector<Sums> sums(points * nq);
  std::vector<double> f(collocation_chunk * points), z(collocation_chunk * points),
      wn(collocation_chunk * points);
  std::vector<unsigned char> lost(collocation_chunk * points);
  tbb::enumerable_thread_specific<Workspace> workspaces;
  for (std::size_t first = 0; first < nodes; first += collocation_chunk) {
    if (stop && stop->load()) return std::nullopt;
    const std::size_t count = std::min(collocation_chunk, nodes - first);
    std::fill(f.begin(), f.end(), kNaN);
    std::fill(z.begin(), z.end(), kNaN);
    std::fill(wn.begin(), wn.end(), kNaN);
    std::fill(lost.begin(), lost.end(), 0);
    detail::parallel_for(std::size_t{0}, count, [&](std::size_t begin, std::size_t end) {
      Workspace& ws = workspaces.local();
      std::vector<double> p;
      for (std::size_t i = begin; i != end; ++i) {
        space.map(nominal, grid.node(first + i), p);
        evaluate_sample(model, ws, p, speeds, modes, eq,
                        std::span<double>(f.data() + i * points, points),
                        std::span<double>(z.data() + i * points, points),
                        std::span<unsigned char>(lost.data() + i * points, points),
                        std::span<double>(wn.data() + i * points, points));
      }
    });
    for (std::size_t i = 0; i < count; ++i) {
      const double w = grid.weights[first + i];
      for (std::size_t j = 0; j < points; ++j)
        for (std::size_t q = 0; q < nq; ++q) {
          const std::size_t at = i * points + j;
          const double x = quantity_value(quantities[q], f[at], z[at], wn[at]);
          Sums& s = sums[j * nq + q];
          if (!std::isfinite(x)) {
            ++s.failed;
            if (lost[at]) ++s.untracked;
            continue;
          }
          if (!s.shifted) s.shifted = true, s.shift = x;
          const double dx = x - s.shift;
          s.w += w;
          s.s1 += w * dx;
          s.s2 += w * dx * dx;
          s.zeta += w * z[at];
          ++s.valid;
        }
    }
    if (progress) progress(first + count, nodes);
  }
  std::vector<MonteCarloPoint> out(points * nq);
  for (std::size_t j = 0; j < out.size(); ++j) {
    const Sums& s = sums[j];
    MonteCarloPoint& p = out[j];
    p.evaluations = s.valid;
    p.failures = s.failed;
    p.untracked = s.untracked;
    if (s.valid == 0 || !(s.w > 0)) {
      p.status = Status::failed;
      p.mean = p.std = p.mean_se = p.std_se = p.damping_ratio = kNaN;
      continue;
    }
    const double m1 = s.s1 / s.w;
    p.mean = s.shift + m1;
    p.std = std::sqrt(std::max(0.0, s.s2 / s.w - m1 * m1));
    p.mean_se = p.std_se = 0.0;
    p.damping_ratio = s.zeta / s.w;
    p.status = s.failed > 0 ? Status::partial : Status::ok;
  }
  return out;
}

}  // namespace spinvar
