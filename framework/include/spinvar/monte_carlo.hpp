#pragma once
// Monte Carlo over the toleranced design variables: each sample follows the equilibrium along
// all speeds and tracks its modes; samples run in parallel (TBB), one random stream per
// sample index, reduced in index order, so results do not depend on the thread count.
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "spinvar/equilibrium.hpp"
#include "spinvar/uncertainty.hpp"

namespace spinvar {

struct MonteCarloOptions {
  std::size_t samples = 3000;
  std::uint64_t seed = 1;
  // Called with the number of finished samples, from any thread, serialised.
  std::function<void(std::size_t done, std::size_t total)> progress;
  void validate() const;  // throws std::invalid_argument
};

struct MonteCarloPoint {
  Status status = Status::ok;  // ok, partial (some samples failed), or why none succeeded
  double mean = 0.0, std = 0.0;
  double mean_se = 0.0;  // s / sqrt(n)
  double std_se = 0.0;   // from the sample fourth moment, without assuming normality
  double damping_ratio = 0.0;
  long evaluations = 0;  // samples that gave a frequency
  long failures = 0;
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

// Adds to a copy of the nominal parameters the toleranced variables' deviations for correlated
// standard normals z (one per tolerance of c): sigma z for a normal variable, T (2 Phi(z) - 1)
// for a uniform one (the Gaussian copula). draw_sample and the other designs share it.
void apply_marginals(std::span<const double> nominal, const ToleranceCase& c,
                     const Eigen::VectorXd& z, std::vector<double>& values);

// One sample: checks p against the parameter ranges (false if outside, e.g. a negative length),
// follows the equilibrium along `speeds`, tracks the modes, and writes the frequency and damping
// ratio of mode modes[m] at speed i into [i * modes.size() + m]. Entries where the mode does not
// oscillate (or there is no stable equilibrium) are left as the caller set them.
bool evaluate_sample(const Model& model, Workspace& ws, std::span<const double> p,
                     std::span<const double> speeds, std::span<const int> modes,
                     const EquilibriumOptions& eq, std::span<double> frequency,
                     std::span<double> damping);

// What n sampled designs gave: the frequency and damping ratio of each reported mode at each
// speed, sample-major: entry [(s * speeds + i) * modes + m], NaN where the mode does not
// oscillate or the design has no stable equilibrium (or lies outside the parameter ranges).
struct SampleValues {
  std::size_t samples = 0, speeds = 0, modes = 0;
  std::vector<double> frequency, damping;
  // The samples' values at speed i and mode m, in sample order.
  void point(std::size_t i, std::size_t m, std::vector<double>& x, std::vector<double>& z) const;
};

// Draws design `index` into `values` (a full parameter vector); called from any thread.
using DrawDesign = std::function<void(std::size_t index, std::vector<double>& values)>;

// Evaluates n designs in parallel (one workspace per thread, results stored by index) along the
// speeds with evaluate_sample. `progress` as in MonteCarloOptions; may be empty.
SampleValues evaluate_samples(const Model& model, std::size_t n, const DrawDesign& draw,
                              std::span<const double> speeds, std::span<const int> modes,
                              const EquilibriumOptions& eq,
                              const std::function<void(std::size_t, std::size_t)>& progress = {});

// `modes` are 0-based indices into the tracked modes (ascending natural frequency at the
// first speed).
MonteCarloResult monte_carlo(const Model& model, std::span<const double> nominal,
                             std::span<const double> speeds, std::span<const int> modes,
                             const ToleranceCase& c, const MonteCarloOptions& opt,
                             const EquilibriumOptions& eq = {});

// Sample statistics of x (NaN entries are failures), in index order.
MonteCarloPoint summarise(std::span<const double> x, std::span<const double> damping);

}  // namespace spinvar
