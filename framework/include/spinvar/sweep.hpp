#pragma once
// A study over speeds and tolerance cases: the nominal path, then each method asked for.
// Parallel with TBB over speeds (first order, analytic) and samples (Monte Carlo); the numbers
// are the same for any thread count.
#include <functional>
#include <string>

#include "spinvar/equilibrium.hpp"
#include "spinvar/model.hpp"
#include "spinvar/results.hpp"
#include "spinvar/study.hpp"

namespace spinvar {

struct RunOptions {
  int threads = 0;  // 0: all cores
  EquilibriumOptions equilibrium;
  std::function<void(const std::string&)> progress;  // a progress line, for stderr
};

// Throws InputError where the study asks for what the model cannot give (a mode beyond its
// degrees of freedom, the analytic method from a plugin without a closed form).
StudyResult run_study(const Model& model, const Study& study, const RunOptions& opt = {});

}  // namespace spinvar
