// The kernel compiled for AD3, the exact second derivatives (second_order.cpp): internal to the
// library, in a source of its own. Not flattened: flattened, it took 221 s of a 2-core machine's
// 7-minute build of the command (the critical path of paper.sh), unflattened 7 s, for a second-
// order method a few times slower per point; no shipped sweep uses it (docs/performance.md).
#define SPINVAR_NO_FLATTEN
#include "kernel/dynamics.hxx"
#include "kernel/hyper_dual.hpp"

namespace spinvar {

SPINVAR_DYNAMICS_INSTANTIATE(AD3, AD3)

}  // namespace spinvar
