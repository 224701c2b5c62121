#include "spinvar/linearisation.hpp"

namespace spinvar {

Linearisation linearise(const Equilibrium& eq) {
  Linearisation lin;
  if (without_equilibrium(eq.status)) {
    lin.status = eq.status;
    return lin;
  }
  const Tangent& t = eq.tangent;
  if (!eq.reduction.valid) {
    lin.status = Status::failed;
    return lin;
  }
  // On the constraint manifold (eqs. 22-24): t.K already holds the multipliers' curvature
  // terms, so R^T K R is the Hessian of the effective potential along the manifold.
  const Eigen::MatrixXd& R = eq.reduction.R;
  lin.R = R;
  lin.M = R.transpose() * t.M * R;
  lin.C = R.transpose() * t.C * R;
  lin.K = R.transpose() * t.K * R;
  if (!lin.M.allFinite() || !lin.C.allFinite() || !lin.K.allFinite()) {
    lin.status = Status::failed;
    return lin;
  }
  const double kn = lin.K.norm(), mn = lin.M.norm();
  lin.damped = lin.C.squaredNorm() > 1e-24 * kn * mn;
  lin.symmetric = (lin.K - lin.K.transpose()).norm() <= 1e-10 * (kn + 1e-300) &&
                  (lin.M - lin.M.transpose()).norm() <= 1e-12 * (mn + 1e-300);
  if (!lin.damped) lin.C.setZero();
  if (lin.symmetric) {
    lin.K = 0.5 * (lin.K + lin.K.transpose()).eval();
    lin.M = 0.5 * (lin.M + lin.M.transpose()).eval();
  }
  lin.status = eq.status;
  return lin;
}

}  // namespace spinvar
