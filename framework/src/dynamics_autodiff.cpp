// The kernel compiled for Eigen's AutoDiffScalar, the tests' reference engine (dynamics.hpp's
// groups).
#include "dynamics_kernel.hpp"

namespace spinvar {

SPINVAR_KERNEL_SCALARS_AUTODIFF(SPINVAR_DYNAMICS_INSTANTIATE)

}  // namespace spinvar
