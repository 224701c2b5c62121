// The kernel compiled for first derivatives at constant parameters, and the motion passes over
// Plain positions (dynamics.hpp's groups).
#include "kernel/dynamics.hxx"

namespace spinvar {

SPINVAR_KERNEL_SCALARS_FORWARD(SPINVAR_DYNAMICS_INSTANTIATE)
SPINVAR_MOTION_SCALARS(SPINVAR_MOTION_INSTANTIATE)

}  // namespace spinvar
