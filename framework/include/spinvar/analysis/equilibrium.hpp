#pragma once
// Dynamic equilibrium at constant speed (eq. 10): Newton with a line search, a stability check
// on the linearised motion, branch switching where the equilibrium has lost stability, and
// continuation along the speed.
#include <Eigen/Dense>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "spinvar/analysis/equilibrium_options.hpp"
#include "spinvar/analysis/linear_system.hpp"
#include "spinvar/common/status.hpp"
#include "spinvar/kernel/bordered_system.hpp"
#include "spinvar/kernel/reduction.hpp"
#include "spinvar/kernel/tangent.hpp"
#include "spinvar/kernel/workspace.hpp"
#include "spinvar/model/model.hpp"

namespace spinvar {

struct Equilibrium {
  Status status = Status::no_equilibrium;  // ok (stable), unstable, no_equilibrium
  Eigen::VectorXd q;                       // relative coordinates, non-driven joints
  Eigen::VectorXd multipliers;  // one per cut-joint equation (a distance joint: tension, N)
  Reduction reduction;          // independent coordinates and qd = R vd (R = I if open)
  bool stable = false;
  bool switched_branch = false;  // found by stepping off an equilibrium that lost stability
  int iterations = 0;
  double residual = 0.0;  // |F| (infinity norm) at q
  // |F| / (|K| (1 + |q|) + |Phi| weight), infinity norms: the residual against the forces the
  // stiffness makes over the coordinates' size (and the constraint violation likewise).
  double scaled_residual = 0.0;
  double min_stiffness = 0.0;  // smallest eigenvalue of (sym K, M): where it crosses 0, a branch
  Tangent tangent;  // F, K, C, M (and Phi, A) at q, all coordinates (or C R, M R: reduced_tangent)
  std::shared_ptr<const Spectrum> spectrum;  // from the stability check, if it got that far
};

// The stable equilibrium at `speed` reached from `guess`; if Newton lands on an unstable
// one, steps off along its unstable modes (positive first component first, so a symmetric
// pitchfork takes the conventional side) and keeps the first stable equilibrium found.
// `chord`, if given (say, the tangent at the previous speed), is used for chord iterations
// first; `multipliers` start the closed-loop iteration (least squares at `guess` otherwise).
Equilibrium solve_equilibrium(const Model& model, Workspace& ws, std::span<const double> params,
                              double speed, const Eigen::VectorXd& guess,
                              const EquilibriumOptions& opt = {}, const Tangent* chord = nullptr,
                              const Eigen::VectorXd* multipliers = nullptr);
// The same into `out`, whose buffers (and spectrum, if nothing else shares it) are reused: where
// Newton lands on a stable equilibrium, no allocation once they have their sizes. `guess`,
// `chord` and `multipliers` must not be parts of `out`.
void solve_equilibrium(const Model& model, Workspace& ws, std::span<const double> params,
                       double speed, const Eigen::VectorXd& guess, const EquilibriumOptions& opt,
                       const Tangent* chord, const Eigen::VectorXd* multipliers, Equilibrium& out);

// What a Continuation keeps: the start, the predictor's guess and the last two equilibria.
// Given to one Continuation after another (one sample after the next), its buffers are reused.
struct ContinuationState {
  Eigen::VectorXd start, guess;
  Equilibrium last, before, trial, retry;
  Equilibrium ahead, walk;  // the look-ahead's (EquilibriumOptions::look_ahead)
  // The path's options without the branch search, made where a look-ahead first runs (their
  // branch steps are a vector: a state made per sample allocates nothing until then).
  std::optional<EquilibriumOptions> walk_options;
};

// Continuation one speed at a time from the plugin's initial coordinates, with a secant
// predictor through the last two equilibria, which are all it keeps: for a caller that uses each
// point and moves on (a Monte Carlo sample stores no tangents of its other speeds). The model,
// workspace, parameters and options must outlive it.
class Continuation {
 public:
  // `state`, if given, holds what it keeps (else the Continuation itself does); it must outlive
  // the Continuation and serve one at a time.
  Continuation(const Model& model, Workspace& ws, std::span<const double> params,
               const EquilibriumOptions& opt, ContinuationState* state = nullptr);
  // The equilibrium at the next speed of the sequence; valid until the next call.
  const Equilibrium& next(double speed);
  // The same in two steps, for a caller that may refuse a step and try a shorter one: the
  // equilibrium at `speed` predicted from the accepted ones (solved with `opt`, if given, instead
  // of the path's options), and nothing kept until accept().
  const Equilibrium& trial(double speed, const EquilibriumOptions* opt = nullptr);
  void accept();
  // The last accepted equilibrium (none before the first accept) and its speed.
  const Equilibrium& last() const { return s_.last; }
  double last_speed() const { return last_speed_; }
  int accepted() const { return count_; }

 private:
  const Model& model_;
  Workspace& ws_;
  std::span<const double> params_;
  const EquilibriumOptions& opt_;
  // Solves ahead of `speed` and walks back along the stable branch found there; true if it
  // reached `speed` stable, in s_.trial.
  bool look_ahead(double speed, const EquilibriumOptions& opt, const Equilibrium& prev);
  ContinuationState own_;
  ContinuationState& s_;
  double last_speed_ = 0.0, before_speed_ = 0.0, trial_speed_ = 0.0;
  int count_ = 0;
};

// Continuation along `speeds` (in the given order) from the plugin's initial coordinates,
// with a secant predictor. One result per speed.
std::vector<Equilibrium> follow_equilibrium(const Model& model, Workspace& ws,
                                            std::span<const double> params,
                                            std::span<const double> speeds,
                                            const EquilibriumOptions& opt = {});

// The speed in [lo, hi] where the smallest stiffness eigenvalue of the equilibrium reached
// from `guess` crosses zero (bisection along the branch from lo). Returns a negative value if
// it does not change sign.
double find_critical_speed(const Model& model, Workspace& ws, std::span<const double> params,
                           double lo, double hi, const Eigen::VectorXd& guess,
                           double tolerance = 1e-10);

}  // namespace spinvar
