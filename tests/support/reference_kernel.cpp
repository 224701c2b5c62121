// The kernel compiled for Eigen's AutoDiffScalar (dynamics.hpp's AUTODIFF group): the tests'
// reference engine (reference_engine.hpp) and the benchmarks' scalar comparison. The library
// itself never runs it, so it is built here, for what links the tests or the benchmarks, and not
// flattened: inlining moves no rounding, and flattened it took five times as long to compile.
#define SPINVAR_NO_FLATTEN
#include "kernel/dynamics.hxx"

namespace spinvar {

SPINVAR_KERNEL_SCALARS_AUTODIFF(SPINVAR_DYNAMICS_INSTANTIATE)

}  // namespace spinvar
