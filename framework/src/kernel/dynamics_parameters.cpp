// The kernel compiled for first derivatives along parameters (dynamics.hpp's groups).
#include "kernel/dynamics.hxx"

namespace spinvar {

SPINVAR_KERNEL_SCALARS_PARAMETERS(SPINVAR_DYNAMICS_INSTANTIATE)

}  // namespace spinvar
