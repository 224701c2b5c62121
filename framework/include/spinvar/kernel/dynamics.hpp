#pragma once
// The multibody kernel: the equations of motion in relative coordinates by the velocity
// transformation (paper eqs. 1-9, 15). Templated on the coordinates' scalar S and the
// parameters' P separately (P = S unless given): instantiated for double, the lean engine
// scalars (Fwd of 8, 4, 2, 1 lanes over double parameters, Fwd over Fwd parameters, Hyper over
// the variables' lanes), AD3, and (for the tests' reference engine) Eigen's AD1, AD2.
#include <span>
#include <type_traits>

#include "spinvar/kernel/workspace.hpp"
#include "spinvar/model/mechanism.hpp"

namespace spinvar {

// out = G(q, qd, qdd) = Q* - M* qdd - Phi_q^T lambda over the non-driven coordinates: the sum of
// applied, inertial, spring-damper and joint spring-damper forces projected on each joint (B_R^T (Q
// - M xdd)), with the driven joint at constant `speed`. G = 0 is the equation of motion; at qd =
// qdd = 0 it is the dynamic equilibrium (eqs. 10, 16). `lambda` holds one multiplier per cut-joint
// equation, or is empty for an open tree; a distance multiplier is the link's tension in N.
// The positions may be in a scalar X of their own (KinematicScratch): Plain where only rates and
// accelerations are seeded.
template <class S, class P = S, class X = S>
void dynamics_residual(const Mechanism<P>& m, const Topology& t, double speed,
                       std::span<const std::type_identity_t<X>> q, std::span<const S> qd,
                       std::span<const S> qdd, std::span<const S> lambda, std::span<S> out,
                       KinematicScratch<S, X>& ks);

// out = Phi(q), the cut-joint equations (distance: |x_b - x_a| - length). With `reuse`, the
// positions already in `ks` (from dynamics_residual at the same q) are used.
template <class S, class P = S>
void constraint_residual(const Mechanism<P>& m, const Topology& t, std::span<const S> q,
                         std::span<S> out, KinematicScratch<S>& ks, bool reuse = false);

// out[i] = the length of point-to-point force element i at q (out: one entry per force).
void spring_lengths(const Mechanism<double>& m, const Topology& t, std::span<const double> q,
                    std::span<double> out, KinematicScratch<double>& ks);

#define SPINVAR_DYNAMICS_EXTERN(S, P)                                                       \
  extern template void dynamics_residual<S, P>(                                             \
      const Mechanism<P>&, const Topology&, double, std::span<const S>, std::span<const S>, \
      std::span<const S>, std::span<const S>, std::span<S>, KinematicScratch<S>&);          \
  extern template void constraint_residual<S, P>(const Mechanism<P>&, const Topology&,      \
                                                 std::span<const S>, std::span<S>,          \
                                                 KinematicScratch<S>&, bool);
// The (coordinate, parameter) scalar pairs the kernel is compiled for, one list for the
// declarations here and the instantiations. Each group is instantiated in a source of its own,
// so that a parallel build compiles them side by side: dynamics.cpp (double; AD3, internal to
// the library, in dynamics_second_order.cpp), tests/support/reference_kernel.cpp (Eigen's
// AutoDiffScalar: the tests' reference engine, outside the library), dynamics_forward.cpp
// (first derivatives at constant parameters, with the motion passes below),
// dynamics_parameters.cpp (along parameters) and dynamics_hyper.cpp (contracted second
// derivatives).
#define SPINVAR_KERNEL_SCALARS_DOUBLE(X) X(double, double)
#define SPINVAR_KERNEL_SCALARS_AUTODIFF(X) X(AD1, AD1) X(AD2, AD2) X(AD1X, AD1X) X(AD2X, AD2X)
#define SPINVAR_KERNEL_SCALARS_FORWARD(X) \
  X(Fwd, double) X(FwdOf<4>, double) X(FwdOf<2>, double) X(FwdOf<1>, double)
#define SPINVAR_KERNEL_SCALARS_PARAMETERS(X) \
  X(Fwd, Fwd) X(FwdOf<4>, FwdOf<4>) X(FwdOf<2>, FwdOf<2>) X(FwdOf<1>, FwdOf<1>)
#define SPINVAR_KERNEL_SCALARS_HYPER(X) \
  X(Hyper, VarOf<kVarLanes>) X(Hyper2, VarOf<2>) X(Hyper1, VarOf<1>)
#define SPINVAR_KERNEL_SCALARS(X)    \
  SPINVAR_KERNEL_SCALARS_DOUBLE(X)   \
  SPINVAR_KERNEL_SCALARS_AUTODIFF(X) \
  SPINVAR_KERNEL_SCALARS_FORWARD(X)  \
  SPINVAR_KERNEL_SCALARS_PARAMETERS(X) SPINVAR_KERNEL_SCALARS_HYPER(X)
SPINVAR_KERNEL_SCALARS(SPINVAR_DYNAMICS_EXTERN)
#undef SPINVAR_DYNAMICS_EXTERN

#define SPINVAR_MOTION_EXTERN(S)                                                 \
  extern template void dynamics_residual<S, double, Plain>(                      \
      const Mechanism<double>&, const Topology&, double, std::span<const Plain>, \
      std::span<const S>, std::span<const S>, std::span<const S>, std::span<S>,  \
      KinematicScratch<S, Plain>&);
// Rates and accelerations seeded, positions Plain (tangent.cpp's motion passes; instantiated in
// dynamics_forward.cpp).
#define SPINVAR_MOTION_SCALARS(X) X(Fwd) X(FwdOf<4>) X(FwdOf<2>) X(FwdOf<1>)
SPINVAR_MOTION_SCALARS(SPINVAR_MOTION_EXTERN)
#undef SPINVAR_MOTION_EXTERN

}  // namespace spinvar
