#include "spinvar/analysis/linearisation.hpp"

namespace spinvar {

void linearise(const Equilibrium& eq, Linearisation& lin, Eigen::MatrixXd& work) {
  if (without_equilibrium(eq.status) || !eq.reduction.valid) {
    lin = Linearisation{};
    lin.status = without_equilibrium(eq.status) ? eq.status : Status::failed;
    return;
  }
  reduce_tangent(eq.tangent, eq.reduction.R, lin, work);
  if (lin.status == Status::failed) return;
  lin.status = eq.status;
  lin.spectrum = eq.spectrum;
}

Linearisation linearise(const Equilibrium& eq) {
  Linearisation lin;
  Eigen::MatrixXd work;
  linearise(eq, lin, work);
  return lin;
}

const Spectrum* spectrum_of(const Linearisation& lin) {
  const Spectrum* s = lin.spectrum.get();
  if (!s || s->K.rows() != lin.K.rows() || s->K.cols() != lin.K.cols() ||
      s->C.rows() != lin.C.rows() || s->C.cols() != lin.C.cols() || s->M.rows() != lin.M.rows() ||
      s->M.cols() != lin.M.cols())
    return nullptr;
  // Exact equality: a caller that changed the matrices gets a fresh decomposition.
  if (s->K != lin.K || s->C != lin.C || s->M != lin.M) return nullptr;
  return s;
}

}  // namespace spinvar
