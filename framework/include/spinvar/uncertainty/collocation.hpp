#pragma once
// Stochastic collocation: the moments of each frequency as quadratures over the toleranced
// variables (quadrature.hpp), every node one full evaluation of the model through Monte Carlo's
// per-sample path (evaluate_sample: equilibrium along the speeds, linearisation, modes), so a
// node that fails or does not oscillate counts as a Monte Carlo sample would.
#include <atomic>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/model/model.hpp"
#include "spinvar/uncertainty/monte_carlo.hpp"
#include "spinvar/uncertainty/quadrature.hpp"

namespace spinvar {

enum class CollocationGrid { tensor, smolyak };

struct CollocationOptions {
  int level = 3;  // points per variable of the tensor rule; the Smolyak level
  CollocationGrid grid = CollocationGrid::tensor;
  void validate() const;  // throws std::invalid_argument naming the field and its rule
};

inline constexpr int max_collocation_level = 20;
// The most nodes a collocation run may take (about a minute of model evaluations on 2 cores).
inline constexpr double max_collocation_nodes = 2e6;

// The grid of `options` over `space`'s latent variables (one node of weight 1 when the case has
// none). Throws std::invalid_argument naming the level, the grid and the node count when it
// would exceed max_collocation_nodes.
Grid collocation_grid(const LatentSpace& space, const CollocationOptions& options);

// Nodes evaluated per parallel chunk: the values of one chunk are held, then folded in node
// order (bounded memory, the same numbers for any thread count).
inline constexpr std::size_t collocation_chunk = 1024;

// The weighted moments of each (speed, mode, quantity),
// [(speed * modes.size() + mode) * quantities.size() + quantity], over `grid`
// mapped through `space`: mean, standard deviation (the weighted variance, clamped at 0 where
// a sparse grid's negative weights make it negative), mean damping ratio, `evaluations` the
// nodes that gave a value and `failures` those that did not. Nodes without a value are left
// out and the others' weights renormalised (status partial, as Monte Carlo's); no node with a
// value, or weights of the valid nodes summing to at most 0: failed. mean_se and std_se are 0
// (the error of a quadrature is not statistical). Parallel over nodes (TBB, one workspace per
// thread). Returns nullopt when `stop` was set before the end.
std::optional<std::vector<MonteCarloPoint>> grid_moments(
    const Model& model, std::span<const double> nominal, std::span<const double> speeds,
    std::span<const int> modes, const EquilibriumOptions& eq, const LatentSpace& space,
    const Grid& grid, const std::atomic<bool>* stop = nullptr,
    const std::function<void(std::size_t done, std::size_t total)>& progress = {},
    std::span<const Quantity> quantities = default_quantities);

}  // namespace spinvar
