// The kernel compiled for the contracted second derivatives (dynamics.hpp's groups).
#include "kernel/dynamics.hxx"

namespace spinvar {

SPINVAR_KERNEL_SCALARS_HYPER(SPINVAR_DYNAMICS_INSTANTIATE)

}  // namespace spinvar
