#pragma once
// The linearised motion about an equilibrium (eqs. 11-14, and 21-24 on the independent
// coordinates of a closed loop): M vdd + C vd + K v = 0.
#include <Eigen/Dense>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linear_system.hpp"
#include "spinvar/common/status.hpp"

namespace spinvar {

// Decides the kind of problem by scale-free tests: C is negligible when |C|^2 <= 1e-24 |K||M|.
// Carries the equilibrium's spectrum along (Linearisation::spectrum).
Linearisation linearise(const Equilibrium& eq);
// The same into `out`, whose buffers (and `work`'s) are reused: no allocation once they have
// their sizes.
void linearise(const Equilibrium& eq, Linearisation& out, Eigen::MatrixXd& work);

// The spectrum if it was computed from exactly lin's matrices, else null.
const Spectrum* spectrum_of(const Linearisation& lin);

}  // namespace spinvar
