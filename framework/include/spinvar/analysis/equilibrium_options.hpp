#pragma once
// How the equilibrium is solved and followed: Newton's, the line search's, the branch search's
// and the continuation's constants, with their defaults in one place.
#include <vector>

namespace spinvar {

struct EquilibriumOptions {
  int max_iterations = 60;
  double step_tolerance = 1e-12;  // converged when |dq| <= tol (1 + |q|), infinity norms,
  // and the residual is small on its own scale (scaled_residual <= residual_tolerance): the
  // step alone can be small where the Jacobian is large or the line search stalls.
  double residual_tolerance = 1e-9;
  double max_step = 0.5;  // largest Newton step per iteration, in coordinate units
  // Trial distances along an unstable mode when stepping off a lost equilibrium.
  std::vector<double> branch_steps{0.05, 0.15, 0.4, 1.0};
  double stability_tolerance = 1e-10;  // relative; marginal (zero) eigenvalues count as stable
  // The line search along Newton's step: alpha = 1, 1/2, 1/4, ... down to min_step_fraction,
  // a trial accepted on sufficient decrease of the merit, m(alpha) <= (1 - armijo alpha) m(0).
  double min_step_fraction = 1.0 / 64.0;
  double armijo = 1e-4;
  // A chord iteration (the tangent of a nearby point, one residual an iteration) goes on while a
  // full step cuts the merit below chord_contraction of its value; then exact Newton.
  double chord_contraction = 0.0625;
  // Where Newton is singular or does not descend (open trees): Levenberg-Marquardt with damping
  // lm_damping max(diag K^T K), times lm_growth after each of at most lm_tries refused steps.
  double lm_damping = 1e-6;
  double lm_growth = 10.0;
  int lm_tries = 12;
  // Keep of a closed loop's C and M only C R and M R (evaluate_reduced_tangent): what the
  // stability check and the modes need, not the sensitivities (which then evaluate the full
  // tangent themselves). Monte Carlo samples set it.
  bool reduced_tangent = false;
  // Continuation along the speed (TrackedPath, tracking.hpp): a step is halved, down to
  // min_speed_step (rad/s), while in it a coordinate moves by more than max_coordinate_move
  // (rad or m), the equilibrium changes branch or status, or the modes' match is ambiguous (the
  // MAC margin, track_modes, below mac_margin). What a speed reports then does not depend on the
  // other speeds asked.
  double max_coordinate_move = 0.25;
  double mac_margin = 0.2;
  double min_speed_step = 1e-2;
  // Just past a bifurcation whose stable branch grows steeply (one arm a million times lighter
  // than the other) that branch lies beyond every step of the branch search. Where a step from a
  // stable point ends unstable, the continuation looks look_ahead (relative) further on, where
  // the branch has moved out to where the search reaches it, and walks back along it. 0: never.
  double look_ahead = 0.02;
  void validate() const;  // throws std::invalid_argument naming the field and its rule
};

}  // namespace spinvar
