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
};

// Decides the kind of problem by scale-free tests: C is negligible when |C|^2 <= 1e-24 |K||M|.
Linearisation linearise(const Equilibrium& eq);

}  // namespace spinvar
