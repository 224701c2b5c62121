#pragma once
// The stability check of a converged equilibrium (internal to the library): the reduced
// stiffness's eigenvalues, or the first-order form's where there is damping or gyroscopy, and
// the unstable directions for branch switching.
#include <Eigen/Dense>
#include <memory>
#include <vector>

#include "kernel/dense_inplace.hpp"
#include "spinvar/analysis/linear_system.hpp"
#include "spinvar/kernel/reduction.hpp"
#include "spinvar/kernel/tangent.hpp"

namespace spinvar::detail {

// Unstable directions: the first `count` of `v`, whose buffers are kept.
struct Directions {
  std::vector<Eigen::VectorXd> v;
  std::size_t count = 0;
  Eigen::VectorXd& add() {
    if (count == v.size()) v.emplace_back();
    return v[count++];
  }
  void assign(const Directions& o) {
    count = 0;
    for (std::size_t i = 0; i < o.count; ++i) add() = o.v[i];
  }
};

// The stability check's matrices and decompositions.
struct StabilityScratch {
  Directions directions;  // the last check's
  Linearisation lin;
  Eigen::MatrixXd work, Ks, A, X;
  detail::GeneralizedSymmetricEigen symmetric;
  Eigen::EigenSolver<Eigen::MatrixXd> general;
  Eigen::PartialPivLU<Eigen::MatrixXd> lu;
};

// Stability of the linearised motion on the independent coordinates, and the stiffness
// eigen-pairs for branch switching (mapped back to all coordinates).
struct StabilityCheck {
  bool stable = false;
  double min_stiffness = 0.0;
};

// Sets `spectrum` to what the modal analysis can reuse, or null, and w.directions.
StabilityCheck check_stability(const Tangent& full, const Reduction& red, double tol,
                               StabilityScratch& w, std::shared_ptr<const Spectrum>& spectrum);

}  // namespace spinvar::detail
