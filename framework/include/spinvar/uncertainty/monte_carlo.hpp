#pragma once
// Plain Monte Carlo over the toleranced design variables, on the sampling pipeline
// (sampling_pipeline.hpp): one random stream per sample index.
#include <atomic>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "spinvar/uncertainty/sampling_pipeline.hpp"

namespace spinvar {

struct MonteCarloOptions {
  std::size_t samples = 3000;
  std::uint64_t seed = 1;
  // Called with the number of finished samples after each block, serialised.
  std::function<void(std::size_t done, std::size_t total)> progress;
  // Checked before every sample: once set, monte_carlo throws Interrupted.
  const std::atomic<bool>* stop = nullptr;
  void validate() const;  // throws std::invalid_argument
};

struct MonteCarloResult {
  std::vector<std::vector<MonteCarloPoint>> points;  // [speed][reported mode]
  std::size_t samples = 0;
};

// Draws sample `index` of the toleranced variables into `values` (a copy of the nominal
// parameters): normals with sigma = T/3, uniforms on +-T through a Gaussian copula.
void draw_sample(std::span<const double> nominal, const ToleranceCase& c,
                 const Eigen::MatrixXd& correlation_factor, std::uint64_t seed, std::uint64_t index,
                 std::vector<double>& values);

// `modes` are 0-based indices into the tracked modes (ascending natural frequency at the
// first speed).
MonteCarloResult monte_carlo(const Model& model, std::span<const double> nominal,
                             std::span<const double> speeds, std::span<const int> modes,
                             const ToleranceCase& c, const MonteCarloOptions& opt,
                             const EquilibriumOptions& eq = {});

}  // namespace spinvar
