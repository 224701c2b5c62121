#pragma once
// The sampling pipeline that plain Monte Carlo, quasi Monte Carlo and Latin hypercube sampling
// share: a design drawn per sample index follows the equilibrium along all speeds and tracks its
// modes; samples run in parallel (TBB), their moments accumulated in fixed blocks of indices and
// the blocks folded in index order, so results do not depend on the thread count and memory not
// on the sample count.
#include <atomic>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/quantity.hpp"
#include "spinvar/model/uncertainty.hpp"

namespace spinvar {

// Every sample with a stable equilibrium counts: an overdamped mode's damped frequency is 0
// (modal.hpp), so the statistics include it. A sample without a stable equilibrium (or outside
// the parameter ranges, or whose mode is unstable) has no frequency: it is counted in
// `failures`, and the point's status is then `partial` (the statistics are those of the designs
// with a stable equilibrium) with failures / (evaluations + failures) saying how many.
struct MonteCarloPoint {
  Status status = Status::ok;  // ok, partial (some samples failed), or failed (fewer than 2 values)
  double mean = 0.0, std = 0.0;
  double mean_se = 0.0;  // s / sqrt(n)
  double std_se = 0.0;   // from the sample fourth moment, without assuming normality
  double damping_ratio = 0.0;
  long evaluations = 0;  // samples that gave a frequency (overdamped ones included)
  long failures = 0;     // samples without a frequency
  long overdamped = 0;   // of the evaluations, those whose mode was overdamped (frequency 0)
  long untracked = 0;    // of the failures, those whose modes could not be told apart
  double overdamped_fraction() const;       // overdamped / (evaluations + failures)
  double failed_fraction() const;           // failures / (evaluations + failures)
  double tracking_failed_fraction() const;  // untracked / (evaluations + failures)
};

// Adds to a copy of the nominal parameters the toleranced variables' deviations for correlated
// standard normals z (one per tolerance of c): sigma z for a normal variable, T (2 Phi(z) - 1)
// for a uniform one (the Gaussian copula). draw_sample and the other designs share it.
void apply_marginals(std::span<const double> nominal, const ToleranceCase& c,
                     const Eigen::VectorXd& z, std::vector<double>& values);

// One sample: checks p against the parameter ranges (false if outside, e.g. a negative length),
// follows its own path from rest through `speeds` (increasing; a TrackedPath, whose steps do not
// depend on the other speeds asked), and writes the frequency and damping ratio of mode modes[m]
// at speed i into [i * modes.size() + m]. An overdamped mode gives frequency 0 and its damping
// ratio (>= 1); entries without a value (no stable equilibrium, a failed modal analysis, an
// unstable mode, modes no longer told apart) are left as the caller set them, and where the
// modes could not be told apart `untracked`, if given, is set to 1. `natural`, if given, gets
// the natural frequency where `frequency` gets a value.
bool evaluate_sample(const Model& model, Workspace& ws, std::span<const double> p,
                     std::span<const double> speeds, std::span<const int> modes,
                     const EquilibriumOptions& eq, std::span<double> frequency,
                     std::span<double> damping, std::span<unsigned char> untracked = {},
                     std::span<double> natural = {});

// The value of quantity q from a sample's frequency, damping ratio and natural frequency.
inline double quantity_value(Quantity q, double frequency, double damping, double natural) {
  return q == Quantity::frequency ? frequency : q == Quantity::damping_ratio ? damping : natural;
}

// Running moments of one frequency over samples: the count, the mean and the sums of the 2nd,
// 3rd and 4th powers of the deviations from it (Welford's update one value at a time; two sets
// merged by the pairwise formulas of Chan, Golub and LeVeque 1979 and Pebay 2008), the sum of
// the damping ratios, and the samples that gave no value.
struct Moments {
  std::int64_t n = 0, failures = 0;
  std::int64_t overdamped = 0;  // of the n values, those with a damping ratio >= 1
  std::int64_t untracked = 0;   // of the failures, those whose modes were not told apart
  double mean = 0.0, m2 = 0.0, m3 = 0.0, m4 = 0.0;
  double zeta = 0.0;  // sum of the damping ratios of the n values
  // Adds one sample's value x (NaN: a failure, `untracked` if its modes were not told apart) and
  // its damping ratio (>= 1: overdamped).
  void add(double x, double damping, bool untracked = false);
  // Adds another set of samples; the result depends on the order of the merges, which callers
  // keep fixed (by sample index) so that numbers do not depend on the thread count.
  void merge(const Moments& b);
};

// The statistics of a set: mean, std (n - 1), their standard errors; failed when n < 2.
MonteCarloPoint summarise(const Moments& m);

// Samples are evaluated in blocks of consecutive indices, each block's moments computed on its
// own (in index order), and the blocks folded in index order: the same numbers for any thread
// count, and memory that does not grow with the number of samples. `segments` are consecutive
// runs of samples (the replicates of a replicated design; one segment otherwise) that no block
// crosses.
struct SampleLayout {
  std::vector<std::size_t> segments;
  std::size_t block = 64;  // samples per block; part of the summation order, so of the numbers
  std::size_t samples() const;
  std::uint64_t blocks() const;
};

// What the folded blocks hold, one entry per (speed, mode, quantity),
// [(speed * modes + mode) * quantities + quantity]: the pooled
// moments, and for a replicated design the moments of the replicate in progress and of the
// finished replicates' means and standard deviations. A checkpoint stores it; folding resumes
// from it to exactly the numbers of an uninterrupted run.
struct SampleReduction {
  bool replicated = false;
  std::uint64_t blocks = 0;  // blocks folded so far
  std::size_t samples = 0;   // samples in them
  std::vector<Moments> pooled, replicate, means, stds;
  // An empty reduction over `points` values per sample.
  static SampleReduction start(std::size_t points, bool replicated);
  // The statistics of entry j: the pooled moments; for a replicated design with the standard
  // errors taken from the spread of the replicates' estimates (sd / sqrt(replicates), NaN with
  // fewer than two replicates that gave two values).
  MonteCarloPoint point(std::size_t j) const;
};

// Bytes a reduction over `points` values holds while `threads` threads evaluate: the folded
// state plus the blocks in flight (for the memory check before a run).
std::size_t reduction_memory(std::size_t points, bool replicated, std::size_t threads);

// Draws design `index` into `values` (a full parameter vector); called from any thread.
using DrawDesign = std::function<void(std::size_t index, std::vector<double>& values)>;

// How a reduction may be stopped and watched. All optional.
struct SamplingControl {
  // Checked before every sample: once set, the blocks not yet folded are abandoned.
  const std::atomic<bool>* stop = nullptr;
  // After each folded block, serially and in block order (e.g. to checkpoint the state).
  std::function<void(const SampleReduction&)> folded;
  // After each folded block: samples done (including those of a resumed state) and in all.
  std::function<void(std::size_t done, std::size_t total)> progress;
};

// Evaluates the samples of `layout` with evaluate_sample along the speeds, in parallel (one
// workspace per thread; at most a few blocks per thread in flight), folding blocks
// state.blocks, state.blocks + 1, ... into `state` in index order, each quantity of
// `quantities` its own entry (every entry's damping ratios and overdamped count are the
// mode's). Returns true when every block is folded, false when control.stop stopped it (state
// then holds every finished block).
bool reduce_samples(const Model& model, const SampleLayout& layout, const DrawDesign& draw,
                    std::span<const double> speeds, std::span<const int> modes,
                    const EquilibriumOptions& eq, SampleReduction& state,
                    const SamplingControl& control = {},
                    std::span<const Quantity> quantities = default_quantities);

// Sample statistics of x (NaN entries are failures), accumulated in index order.
MonteCarloPoint summarise(std::span<const double> x, std::span<const double> damping);

}  // namespace spinvar
