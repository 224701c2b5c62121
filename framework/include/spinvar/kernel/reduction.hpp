#pragma once
// Closed loops: the split of the relative coordinates into dependent u and independent v and
// the velocity reduction qd = R vd of eqs. 17-19, from the cut-joint Jacobian A = dPhi/dq.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "spinvar/kernel/workspace.hpp"

namespace spinvar {

struct Reduction {
  std::vector<int> independent;  // coordinate indices of v, in order
  std::vector<int> dependent;    // coordinate indices of u
  Eigen::MatrixXd R;             // n x (n - m): rows of v are the identity, rows of u -A_u^-1 A_v
  bool valid = false;            // A_u invertible
};

// Chooses the independent coordinates: `preferred` if A_u is then well conditioned, otherwise
// by column-pivoted QR of A (the best-conditioned columns become the dependent ones). An empty
// A (open tree) gives R = I.
Reduction reduce(const Eigen::MatrixXd& A, std::size_t coordinates,
                 const std::vector<int>& preferred = {});
// The same into `out`, reusing its buffers and the scratch's: no allocation once they have
// their sizes.
void reduce(const Eigen::MatrixXd& A, std::size_t coordinates, const std::vector<int>& preferred,
            Reduction& out, StepScratch& scratch);

// R for a fixed split at a new A (for its derivative: dR_u = -A_u^-1 (dA_v + dA_u R_u)).
Eigen::MatrixXd reduction_derivative(const Reduction& r, const Eigen::MatrixXd& A,
                                     const Eigen::MatrixXd& dA);

}  // namespace spinvar
