// The kernel compiled for AD3, the exact second derivatives (second_order.cpp): internal to the
// library, and the slowest of the kernel's instantiations to compile, so in a source of its own.
#include "kernel/dynamics.hxx"
#include "kernel/hyper_dual.hpp"

namespace spinvar {

SPINVAR_DYNAMICS_INSTANTIATE(AD3, AD3)

}  // namespace spinvar
