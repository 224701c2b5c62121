#include "spinvar/kernel/dynamics.hpp"

#include "kernel/dynamics.hxx"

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

// The other scalars' instantiations are in dynamics_*.cpp (dynamics.hpp).
SPINVAR_KERNEL_SCALARS_DOUBLE(SPINVAR_DYNAMICS_INSTANTIATE)

}  // namespace spinvar
