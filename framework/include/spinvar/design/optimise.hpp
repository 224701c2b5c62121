#pragma once
// Robust design: NLopt drives the first-order variance analysis (equilibrium, linearisation,
// modal, sensitivities, moments) to move nominal values ("optimise") or to choose tolerances
// ("allocate"). A box beside the sweep: it asks the analysis for exactly the speeds its
// objective and constraints name, and hands NLopt plain, finite numbers. The problem
// (problem.hpp), one design's analysis (design_analysis.hpp), its objective and constraints
// (design_evaluation.hpp) and NLopt's scaled view of them (scaling.hpp) are the steps below.
#include <atomic>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "spinvar/design/design_analysis.hpp"
#include "spinvar/design/design_evaluation.hpp"
#include "spinvar/design/problem.hpp"
#include "spinvar/design/scaling.hpp"

namespace spinvar {

struct HistoryRow {
  int start = 0;
  int evaluation = 0;  // 1-based within the start
  double objective = 0.0;
  double max_violation = 0.0;
  bool feasible = false;
  double best = std::numeric_limits<double>::quiet_NaN();  // best feasible so far in the start
  std::vector<double> design;
};

struct StartResult {
  std::vector<double> initial, final;
  DesignEvaluation evaluation;  // the final point, re-evaluated
  int evaluations = 0;
  long analyses = 0;
  std::string result;  // NLopt's return code
};

struct DesignResult {
  DesignProblem problem;     // as optimised: its `within` bands resolved at the start design
  DesignEvaluation start;    // the start design
  DesignEvaluation optimum;  // the best start's final point, re-evaluated
  std::vector<StartResult> starts;
  std::vector<HistoryRow> history;  // start-major
  int best_start = 0;
  long evaluations = 0;  // NLopt objective calls over all starts
  long analyses = 0;     // first-order analyses, differences included
  // Where the gradients came from: "exact", "differences" or "none" (a derivative-free
  // algorithm), and why differences were taken (asked for, or at how many points an exact
  // gradient could not be formed and the first reason), empty otherwise.
  std::string gradients = "none";
  std::string gradient_note;
  double seconds = 0.0;
  int threads = 1;
};

struct DesignRunOptions {
  int threads = 0;  // 0: all cores
  // Called now and then with a one-line progress report, from any thread, serialised.
  std::function<void(const std::string&)> progress;
  // Checked before every analysis: once set, the run throws Interrupted (within one analysis).
  const std::atomic<bool>* stop = nullptr;
  void validate() const;  // throws std::invalid_argument naming the field and its rule
};

// Multi-start optimisation, the starts in parallel (each with its own workspace and NLopt
// object); the result does not depend on the thread count. Throws std::invalid_argument for
// options NLopt or the problem cannot take (gradient-based algorithm without gradients, bounds-
// only algorithm with constraints), and rethrows what a callback threw.
DesignResult optimise_design(const Model& model, DesignProblem problem,
                             const DesignRunOptions& options = {});

}  // namespace spinvar
