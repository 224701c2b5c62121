#include "spinvar/analysis/linear_system.hpp"

namespace spinvar {

void reduce_tangent(const Tangent& t, const Eigen::MatrixXd& R, Linearisation& lin,
                    Eigen::MatrixXd& work) {
  lin.spectrum.reset();
  lin.damped = lin.symmetric = false;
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
    // (R^T X) R in two steps, as Eigen evaluates the triple product, through `work`.
    if (reduced) {
      lin.M.noalias() = R.transpose() * t.MR;
      lin.C.noalias() = R.transpose() * t.CR;
    } else {
      work.noalias() = R.transpose() * t.M;
      lin.M.noalias() = work * R;
      work.noalias() = R.transpose() * t.C;
      lin.C.noalias() = work * R;
    }
    work.noalias() = R.transpose() * t.K;
    lin.K.noalias() = work * R;
  }
  if (!lin.M.allFinite() || !lin.C.allFinite() || !lin.K.allFinite()) {
    lin.status = Status::failed;
    return;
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
}

Linearisation reduce_tangent(const Tangent& t, const Eigen::MatrixXd& R) {
  Linearisation lin;
  Eigen::MatrixXd work;
  reduce_tangent(t, R, lin, work);
  return lin;
}

void first_order_matrix(const Linearisation& lin, Eigen::MatrixXd& A,
                        Eigen::PartialPivLU<Eigen::MatrixXd>& lu, Eigen::MatrixXd& X) {
  const auto n = lin.K.rows();
  A.setZero(2 * n, 2 * n);
  lu.compute(lin.M);
  A.topRightCorner(n, n).setIdentity();
  // -solve() evaluates the solve first too: the same numbers.
  X = lu.solve(lin.K);
  A.bottomLeftCorner(n, n) = -X;
  X = lu.solve(lin.C);
  A.bottomRightCorner(n, n) = -X;
}

Eigen::MatrixXd first_order_matrix(const Linearisation& lin) {
  Eigen::MatrixXd A, X;
  Eigen::PartialPivLU<Eigen::MatrixXd> lu;
  first_order_matrix(lin, A, lu, X);
  return A;
}

}  // namespace spinvar
