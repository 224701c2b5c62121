#pragma once
// The scalars the kernels are instantiated on (framework-internal: plugins never see them).
// Two widths: mechanisms of up to kSmallCoordinates coordinates use derivative vectors of fixed
// maximum size, kept off the heap (the fast path of the paper's models); larger ones use
// heap-allocated derivative vectors of any length. There is no upper limit on coordinates.
#include <Eigen/Dense>
#include <unsupported/Eigen/AutoDiff>

#include "spinvar/kernel/lean.hpp"

namespace spinvar {

inline constexpr int kSmallCoordinates = 12;
inline constexpr int kMaxDerivatives = 3 * kSmallCoordinates;  // of the small width

using Derivatives = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDerivatives, 1>;
// First derivatives with respect to up to kMaxDerivatives seeds.
using AD1 = Eigen::AutoDiffScalar<Derivatives>;
// A dual number: the derivative along one direction.
using Dual = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
// Jacobian entries that themselves carry a directional derivative: d/de (dG/dx).
using Derivatives2 = Eigen::Matrix<Dual, Eigen::Dynamic, 1, 0, kMaxDerivatives, 1>;
using AD2 = Eigen::AutoDiffScalar<Derivatives2>;

// The same for any number of seeds.
using DerivativesX = Eigen::VectorXd;
using AD1X = Eigen::AutoDiffScalar<DerivativesX>;
using Derivatives2X = Eigen::Matrix<Dual, Eigen::Dynamic, 1>;
using AD2X = Eigen::AutoDiffScalar<Derivatives2X>;

// The derivative engine's own scalars (lean.hpp): first derivatives in chunks of kLanes seeds
// (any number of coordinates, no heap); and hyper-dual numbers for the contracted second
// derivatives of the sensitivities: the outer two lanes are the real and imaginary parts of one
// mode's direction, the inner kVarLanes lanes the design variables' directions. A chunk of one
// or two variables takes the narrower HyperOf<1> or <2>: each lane is computed by itself, so the
// width changes the cost, never a rounding.
inline constexpr int kLanes = 8;
inline constexpr int kVarLanes = 4;
template <int W>
using FwdOf = Lean<double, W>;
using Fwd = FwdOf<kLanes>;
template <int V>
using VarOf = Lean<double, V>;  // a hyper-dual's parameters: the variables' lanes only
using VarFwd = VarOf<kVarLanes>;
template <int V>
using HyperOf = Lean<VarOf<V>, 2>;
using Hyper = HyperOf<kVarLanes>;
using Hyper2 = HyperOf<2>;
using Hyper1 = HyperOf<1>;

inline double value_of(double x) { return x; }
inline double value_of(const AD1& x) { return x.value(); }
inline double value_of(const Dual& x) { return x.value(); }
inline double value_of(const AD2& x) { return x.value().value(); }
inline double value_of(const AD1X& x) { return x.value(); }
inline double value_of(const AD2X& x) { return x.value().value(); }

}  // namespace spinvar
