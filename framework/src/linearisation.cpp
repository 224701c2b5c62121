#include "spinvar/linearisation.hpp"

namespace spinvar {

Linearisation reduce_tangent(const Tangent& t, const Eigen::MatrixXd& R) {
  Linearisation lin;
  // On the constraint manifold (eqs. 22-24): t.K already holds the multipliers' curvature
  // terms, so R^T K R is the Hessian of the effective potential along the manifold.
  lin.R = R;
  // A reduced tangent (evaluate_reduced_tangent) holds C R and M R only.
  const bool reduced = t.M.size() == 0 && t.MR.rows() == t.K.rows() && t.MR.cols() == R.cols() &&
                       t.CR.rows() == t.K.rows() && t.CR.cols() == R.cols();
  // An open tree's R is the identity: its products are exact copies (x 1 + 0), so take them.
  const bool identity = R.rows() == R.cols() && R.rows() == t.K.rows() && R.isIdentity(0.0);
  if (identity && !reduced && t.M.rows() == R.rows() && t.C.rows() == R.rows()) {
    lin.M = t.M;
    lin.C = t.C;
    lin.K = t.K;
  } else {
    if (reduced) {
      lin.M = R.transpose() * t.MR;
      lin.C = R.transpose() * t.CR;
    } else {
      lin.M = R.transpose() * t.M * R;
      lin.C = R.transpose() * t.C * R;
    }
    lin.K = R.transpose() * t.K * R;
  }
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
    // 0.5 (X + X^T) in place: entry (i, j) and (j, i) are the same sum, so no temporary.
    for (Eigen::MatrixXd* X : {&lin.K, &lin.M})
      for (Eigen::Index j = 0; j < X->cols(); ++j)
        for (Eigen::Index i = 0; i <= j; ++i) {
          const double v = 0.5 * ((*X)(i, j) + (*X)(j, i));
          (*X)(i, j) = v;
          (*X)(j, i) = v;
        }
  }
  lin.status = Status::ok;
  return lin;
}

Linearisation linearise(const Equilibrium& eq) {
  Linearisation lin;
  if (without_equilibrium(eq.status)) {
    lin.status = eq.status;
    return lin;
  }
  if (!eq.reduction.valid) {
    lin.status = Status::failed;
    return lin;
  }
  lin = reduce_tangent(eq.tangent, eq.reduction.R);
  if (lin.status == Status::failed) return lin;
  lin.status = eq.status;
  lin.spectrum = eq.spectrum;
  return lin;
}

Eigen::MatrixXd first_order_matrix(const Linearisation& lin) {
  const auto n = lin.K.rows();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(lin.M);
  A.topRightCorner(n, n).setIdentity();
  A.bottomLeftCorner(n, n) = -lu.solve(lin.K);
  A.bottomRightCorner(n, n) = -lu.solve(lin.C);
  return A;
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
