#pragma once
// The path a design takes from rest to the speeds asked of it: continuation with step control,
// the modes tracked by MAC from step to step. A step is refined where the equilibrium moves fast,
// changes branch or status, or the match of the modes is ambiguous, so that what a speed reports
// does not depend on which other speeds were asked (a sample across a bifurcation on a coarse
// grid tracks as on a fine one), and a single speed lands on the branch a sweep reaches.
#include <memory>
#include <span>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/kernel/workspace.hpp"
#include "spinvar/model/model.hpp"

namespace spinvar {

// What a TrackedPath keeps; given to one path after another (a Monte Carlo sample after the
// next), its buffers are reused.
struct TrackedPathState {
  ContinuationState continuation;
  Linearisation trial_lin, lin;
  ModalResult trial_modal, modal, reference;
  Eigen::MatrixXd work;
  EquilibriumOptions no_search;  // the path's options without the branch search
};

class TrackedPath {
 public:
  // Starts at rest (speed 0) from the plugin's initial coordinates. `detail` is how much of each
  // mode the points report (ModalDetail::frequencies computes what tracking needs). The model,
  // workspace, parameters and options must outlive the path; `state`, if given, too.
  TrackedPath(const Model& model, Workspace& ws, std::span<const double> params,
              const EquilibriumOptions& opt, ModalDetail detail, TrackedPathState* state = nullptr);

  // Moves on to `speed` (not below the last one) in the steps the path needs. Afterwards
  // equilibrium(), linearisation() and modal() are those at `speed`, valid until the next call.
  void advance(double speed);

  const Equilibrium& equilibrium() const { return cont_.last(); }
  const Linearisation& linearisation() const { return s_.lin; }
  // Modes tracked from rest; its status is that of the modal analysis at this speed.
  const ModalResult& modal() const { return s_.modal; }
  double speed() const { return cont_.last_speed(); }
  // Set once a step at min_speed_step could still not match the modes: from there on, which
  // mode is which is not known.
  bool tracking_lost() const { return lost_; }
  int steps() const { return cont_.accepted(); }  // accepted steps so far, the start included
  int trials() const { return trials_; }          // equilibria solved so far

 private:
  // Solves, linearises and analyses the trial point at `speed`, and tracks its modes from the
  // reference; returns whether the step from the last point is refused. `last_chance`: the step
  // is the smallest, and will be taken.
  bool try_step(double speed, bool last_chance, bool& ambiguous);
  void accept();

  const Model& model_;
  Workspace& ws_;
  const EquilibriumOptions& opt_;
  ModalDetail detail_;
  std::unique_ptr<TrackedPathState> own_;  // only without a caller's state: none to allocate
  TrackedPathState& s_;
  Continuation cont_;
  bool have_reference_ = false;  // a point with a modal result has been accepted
  bool reference_is_current_ = false;
  bool lost_ = false;
  double step_ = 0.0;  // the next step to try; 0: the whole way to the next speed
  int trials_ = 0;
};

// The stable equilibrium at `speed` as a machine spinning up from rest reaches it: a
// TrackedPath through 0, step, 2 step, ... (at most 2000 of them) to `speed`.
Equilibrium equilibrium_at(const Model& model, Workspace& ws, std::span<const double> params,
                           double speed, const EquilibriumOptions& opt = {}, double step = 0.05);

}  // namespace spinvar
