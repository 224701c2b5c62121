#pragma once
// A study over speeds and tolerance cases: the nominal path, then each method asked for.
// Parallel with TBB over speeds (first order, analytic) and samples (Monte Carlo); the numbers
// are the same for any thread count.
#include <atomic>
#include <cstddef>
#include <functional>
#include <string>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/methods/results.hpp"
#include "spinvar/model/model.hpp"
#include "spinvar/run/checkpoint.hpp"
#include "spinvar/study/study.hpp"

namespace spinvar {

struct RunOptions {
  int threads = 0;  // 0: all cores
  EquilibriumOptions equilibrium;
  std::function<void(const std::string&)> progress;  // a progress line, for stderr
  // Set (by a signal handler, say) to stop the run: checked before every sample and between
  // runs; the finished work goes to `checkpoint` and run_study throws Interrupted.
  const std::atomic<bool>* stop = nullptr;
  // Where finished runs and folded sample blocks are kept, and read back from when resuming;
  // may be null.
  Checkpoint* checkpoint = nullptr;
  // Bytes the run may hold (estimate_memory); 0: default_memory_limit().
  std::size_t memory_limit = 0;
  void validate() const;  // throws std::invalid_argument naming the field and its rule
};

// What a run of `study` on `threads` threads holds at most, in bytes, from the sizes alone:
// the nominal path, the result rows and their report text, and the largest method's own state
// (for the sampling methods the blocks in flight; it does not grow with the sample count).
std::size_t estimate_memory(const Model& model, const Study& study, int threads);

// Half the physical memory, or less under a lower address-space limit (RLIMIT_AS).
std::size_t default_memory_limit();

// Throws InputError where the study asks for what the model cannot give (a mode beyond its
// degrees of freedom, the analytic method from a plugin without a closed form) or more memory
// than opt.memory_limit, before any work. Throws Interrupted when opt.stop is set (see above).
StudyResult run_study(const Model& model, const Study& study, const RunOptions& opt = {});

}  // namespace spinvar
