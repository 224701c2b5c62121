#pragma once
// The scalars the kernels are instantiated on. Fixed maximum sizes keep autodiff off the heap.
#include <Eigen/Dense>
#include <unsupported/Eigen/AutoDiff>

namespace spinvar {

inline constexpr int kMaxCoordinates = 12;
inline constexpr int kMaxDerivatives = 3 * kMaxCoordinates;

using Derivatives = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDerivatives, 1>;
// First derivatives with respect to up to kMaxDerivatives seeds.
using AD1 = Eigen::AutoDiffScalar<Derivatives>;
// A dual number: the derivative along one direction.
using Dual = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
// Jacobian entries that themselves carry a directional derivative: d/de (dG/dx).
using AD2 = Eigen::AutoDiffScalar<Eigen::Matrix<Dual, Eigen::Dynamic, 1, 0, kMaxDerivatives, 1>>;

inline double value_of(double x) { return x; }
inline double value_of(const AD1& x) { return x.value(); }
inline double value_of(const Dual& x) { return x.value(); }
inline double value_of(const AD2& x) { return x.value().value(); }

}  // namespace spinvar
