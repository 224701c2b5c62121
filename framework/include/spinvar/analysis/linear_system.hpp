#pragma once
// The linearised motion on the independent coordinates, M vdd + C vd + K v = 0 (eqs. 11-14, and
// 21-24 for a closed loop), built from a tangent: below both the equilibrium's stability check
// and linearise(), so that their matrices are the same.
#include <Eigen/Dense>
#include <memory>

#include "spinvar/common/status.hpp"
#include "spinvar/kernel/tangent.hpp"

namespace spinvar {

// The eigen-decomposition the stability check made of the linearised motion, kept so that the
// modal analysis of the very same matrices (compared entry by entry) need not repeat it.
struct Spectrum {
  Eigen::MatrixXd K, C, M;  // the reduced matrices it was computed from (linearise's)
  bool symmetric = false;   // (K, M) symmetric-definite: values and vectors below
  Eigen::VectorXd values;   // ascending, with M-normalised vectors
  Eigen::MatrixXd vectors;
  Eigen::VectorXcd first_order;  // otherwise: the eigenvalues of x' = A x, x = (v, vd)
};

struct Linearisation {
  Status status = Status::ok;
  Eigen::MatrixXd M, C, K;
  // qd = R vd: the reduction's velocity map at this equilibrium (identity for an open tree), so
  // that mode shapes compare in all coordinates whatever the split of the coordinates.
  Eigen::MatrixXd R;
  bool damped = false;     // C matters (damping or gyroscopic terms)
  bool symmetric = false;  // M and K symmetric: with C = 0 the symmetric-definite path applies
  std::shared_ptr<const Spectrum> spectrum;  // the equilibrium's (spectrum_of checks it)
};

// R^T (M, C, K) R with linearise's tests and symmetrisation; status ok, or failed if not
// finite. The stability check and linearise both build on it, so their matrices are the same.
Linearisation reduce_tangent(const Tangent& t, const Eigen::MatrixXd& R);
void reduce_tangent(const Tangent& t, const Eigen::MatrixXd& R, Linearisation& out,
                    Eigen::MatrixXd& work);

// The first-order form x' = A x, x = (v, vd), of lin.
Eigen::MatrixXd first_order_matrix(const Linearisation& lin);
// Into A, with the caller's LU of M and buffer X.
void first_order_matrix(const Linearisation& lin, Eigen::MatrixXd& A,
                        Eigen::PartialPivLU<Eigen::MatrixXd>& lu, Eigen::MatrixXd& X);

}  // namespace spinvar
