#pragma once
// Numerical outcomes are values carried in results, never exceptions (DESIGN.md).
#include <string_view>

namespace spinvar {

enum class Status {
  ok,
  unstable,        // an equilibrium was found but it is not stable
  no_equilibrium,  // Newton failed from every start
  not_converged,   // an iterative step ran out of iterations
  overdamped,      // the mode does not oscillate (real eigenvalues)
  // First order is not to be trusted here (first_order_verdict, moments.hpp), by its cause: an
  // equilibrium bifurcation within 3 sigma (the natural frequency reaches zero), critical damping
  // within 3 sigma, or neither but its second-order term a tenth of it or more.
  near_bifurcation,
  partial,  // Monte Carlo: some samples failed and were left out
  // Newton closed in on a dead centre (the cut joints' constraints dependent, say two links in
  // line), where the rigid model fixes neither the multipliers nor the linearised stiffness.
  singular_configuration,
  // Along the path from rest, a step at the smallest speed step could not tell the modes apart
  // (their shapes alike): from there on which mode is which is not known.
  tracking_failed,
  near_critical_damping,
  nonlinear,
  failed  // anything else numerical (singular matrix, eigen solver failure)
};

// First order's values exist but are not to be trusted (first_order_verdict, moments.hpp).
constexpr bool doubtful(Status s) {
  return s == Status::near_bifurcation || s == Status::near_critical_damping ||
         s == Status::nonlinear;
}

// No equilibrium to linearise: none found, or only a singular one.
constexpr bool without_equilibrium(Status s) {
  return s == Status::no_equilibrium || s == Status::singular_configuration;
}

constexpr std::string_view to_string(Status s) {
  switch (s) {
    case Status::ok:
      return "ok";
    case Status::unstable:
      return "unstable";
    case Status::no_equilibrium:
      return "no_equilibrium";
    case Status::not_converged:
      return "not_converged";
    case Status::overdamped:
      return "overdamped";
    case Status::near_bifurcation:
      return "near_bifurcation";
    case Status::partial:
      return "partial";
    case Status::singular_configuration:
      return "singular_configuration";
    case Status::tracking_failed:
      return "tracking_failed";
    case Status::near_critical_damping:
      return "near_critical_damping";
    case Status::nonlinear:
      return "nonlinear";
    case Status::failed:
      return "failed";
  }
  return "failed";
}

}  // namespace spinvar
