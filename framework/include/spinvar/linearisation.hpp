#pragma once
// The linearised motion about an equilibrium (eqs. 11-14, and 21-24 on the independent
// coordinates of a closed loop): M vdd + C vd + K v = 0.
#include <Eigen/Dense>

#include "spinvar/equilibrium.hpp"
#include "spinvar/status.hpp"

namespace spinvar {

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

// Decides the kind of problem by scale-free tests: C is negligible when |C|^2 <= 1e-24 |K||M|.
// Carries the equilibrium's spectrum along (Linearisation::spectrum).
Linearisation linearise(const Equilibrium& eq);
// The same into `out`, whose buffers (and `work`'s) are reused: no allocation once they have
// their sizes.
void linearise(const Equilibrium& eq, Linearisation& out, Eigen::MatrixXd& work);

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

// The spectrum if it was computed from exactly lin's matrices, else null.
const Spectrum* spectrum_of(const Linearisation& lin);

}  // namespace spinvar
