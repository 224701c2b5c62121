#include "spinvar/dynamics.hpp"

#include "dynamics_kernel.hpp"
#include "hyper_dual.hpp"  // AD3, for the exact second derivatives (second_order.cpp)

namespace spinvar {

void spring_lengths(const Mechanism<double>& m, const Topology& t, std::span<const double> q,
                    std::span<double> out, KinematicScratch<double>& k) {
  kernel_detail::kinematics(m, t, 0.0, q, q, q, false, k);
  for (std::size_t i = 0; i < m.forces.size(); ++i) {
    const SpringDamper<double>& f = m.forces[i];
    out[i] = (kernel_detail::point_world(t, k, f.body_b, f.point_b) -
              kernel_detail::point_world(t, k, f.body_a, f.point_a))
                 .norm();
  }
}

#define SPINVAR_DYNAMICS_INSTANTIATE(S, P)                                                        \
  template void dynamics_residual<S, P>(                                                          \
      const Mechanism<P>&, const Topology&, double, std::span<const S>, std::span<const S>,       \
      std::span<const S>, std::span<const S>, std::span<S>, KinematicScratch<S>&);                \
  template void constraint_residual<S, P>(const Mechanism<P>&, const Topology&,                   \
                                          std::span<const S>, std::span<S>, KinematicScratch<S>&, \
                                          bool);
SPINVAR_KERNEL_SCALARS(SPINVAR_DYNAMICS_INSTANTIATE)
#define SPINVAR_MOTION_INSTANTIATE(S)                                            \
  template void dynamics_residual<S, double, Plain>(                             \
      const Mechanism<double>&, const Topology&, double, std::span<const Plain>, \
      std::span<const S>, std::span<const S>, std::span<const S>, std::span<S>,  \
      KinematicScratch<S, Plain>&);
SPINVAR_MOTION_SCALARS(SPINVAR_MOTION_INSTANTIATE)
SPINVAR_DYNAMICS_INSTANTIATE(AD3, AD3)

}  // namespace spinvar
