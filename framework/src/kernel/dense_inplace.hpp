#pragma once
// Eigen 3.4's decompositions where they make temporaries on every call, spelled out over the
// same internal steps with those temporaries kept between calls: bit for bit what Eigen gives
// (tested against it), and no allocation once the buffers have their sizes.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace spinvar::detail {

// SelfAdjointEigenSolver<MatrixXd>::compute: Eigen's Householder back-accumulation makes a
// workspace vector each call.
struct SymmetricEigen {
  Eigen::MatrixXd vectors;
  Eigen::VectorXd values, subdiag, hcoeffs, work;
  Eigen::ComputationInfo info = Eigen::InvalidInput;

  void compute(const Eigen::MatrixXd& matrix, bool with_vectors) {
    const Eigen::Index n = matrix.cols();
    values.resize(n);
    if (n == 1) {
      vectors = matrix;
      values(0) = vectors(0, 0);
      if (with_vectors) vectors.setOnes(n, n);
      info = Eigen::Success;
      return;
    }
    Eigen::MatrixXd& mat = vectors;
    mat = matrix.template triangularView<Eigen::Lower>();
    double scale = mat.cwiseAbs().maxCoeff();
    if (scale == 0.0) scale = 1.0;
    mat.template triangularView<Eigen::Lower>() /= scale;
    subdiag.resize(n - 1);
    hcoeffs.resize(n - 1);
    Eigen::internal::tridiagonalization_inplace(mat, hcoeffs);
    values = mat.diagonal().real();
    subdiag = mat.template diagonal<-1>().real();
    if (with_vectors) {
      using Householder = Eigen::Tridiagonalization<Eigen::MatrixXd>::HouseholderSequenceType;
      Householder(mat, hcoeffs.conjugate()).setLength(n - 1).setShift(1).evalTo(mat, work);
    }
    info = Eigen::internal::computeFromTridiagonal_impl(
        values, subdiag, Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>::m_maxIterations,
        with_vectors, vectors);
    values *= scale;
  }
};

// GeneralizedSelfAdjointEigenSolver<MatrixXd>::compute(A, B) (A x = lambda B x): Eigen makes its
// Cholesky factor and C = L^-1 A L^-T afresh each call. Like Eigen, a failed Cholesky is not
// reported; `info` is the symmetric solver's.
struct GeneralizedSymmetricEigen {
  Eigen::LLT<Eigen::MatrixXd> chol;
  Eigen::MatrixXd C;
  SymmetricEigen eig;

  void compute(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, bool with_vectors = true) {
    chol.compute(B);
    C = A.template selfadjointView<Eigen::Lower>();
    chol.matrixL().template solveInPlace<Eigen::OnTheLeft>(C);
    chol.matrixU().template solveInPlace<Eigen::OnTheRight>(C);
    eig.compute(C, with_vectors);
    if (with_vectors) chol.matrixU().solveInPlace(eig.vectors);
  }
  Eigen::ComputationInfo info() const { return eig.info; }
  const Eigen::VectorXd& eigenvalues() const { return eig.values; }
  const Eigen::MatrixXd& eigenvectors() const { return eig.vectors; }
};

// dst = lu.solve(b), as FullPivLU::_solve_impl, with `c` for its permuted right-hand side (of
// b's own type: Eigen's triangular solves order their operations differently for a vector and
// for a matrix of one column).
template <class Rhs, class Dst, class Buffer>
void lu_solve(const Eigen::FullPivLU<Eigen::MatrixXd>& lu, const Rhs& b, Dst& dst, Buffer& c) {
  const Eigen::Index rows = lu.rows(), cols = lu.cols(), pivots = lu.rank();
  const Eigen::Index small = std::min(rows, cols);
  dst.resize(cols, b.cols());
  if (pivots == 0) {
    dst.setZero();
    return;
  }
  c = lu.permutationP() * b;
  lu.matrixLU()
      .topLeftCorner(small, small)
      .template triangularView<Eigen::UnitLower>()
      .solveInPlace(c.topRows(small));
  if (rows > cols)
    c.bottomRows(rows - cols) -= lu.matrixLU().bottomRows(rows - cols) * c.topRows(cols);
  lu.matrixLU()
      .topLeftCorner(pivots, pivots)
      .template triangularView<Eigen::Upper>()
      .solveInPlace(c.topRows(pivots));
  for (Eigen::Index i = 0; i < pivots; ++i)
    dst.row(lu.permutationQ().indices().coeff(i)) = c.row(i);
  for (Eigen::Index i = pivots; i < lu.matrixLU().cols(); ++i)
    dst.row(lu.permutationQ().indices().coeff(i)).setZero();
}

// FullPivLU<MatrixXd>'s solve, transposed solve and rcond(), whose temporaries (the permuted
// right-hand side, the inverse permutation, the estimator's vectors) are kept here.
struct LuSolver {
  // The permuted right-hand side, of the right-hand side's own type: Eigen's triangular solves
  // order their operations differently for a vector and for a matrix of one column.
  Eigen::MatrixXd c;
  Eigen::VectorXd cv, v, sign, old_sign, rhs;
  Eigen::VectorXi inverse_p;

  template <class Rhs>
  auto& buffer() {
    if constexpr (Rhs::ColsAtCompileTime == 1)
      return cv;
    else
      return c;
  }

  // dst = lu.solve(b), as FullPivLU::_solve_impl.
  template <class Rhs, class Dst>
  void solve(const Eigen::FullPivLU<Eigen::MatrixXd>& lu, const Rhs& b, Dst& dst) {
    lu_solve(lu, b, dst, buffer<Rhs>());
  }

  // dst = lu.transpose().solve(b) for one column, as FullPivLU::_solve_impl_transposed<false>.
  void solve_transposed(const Eigen::FullPivLU<Eigen::MatrixXd>& lu, const Eigen::VectorXd& b,
                        Eigen::VectorXd& dst) {
    const Eigen::Index rows = lu.rows(), cols = lu.cols(), pivots = lu.rank();
    const Eigen::Index small = std::min(rows, cols);
    dst.resize(rows);
    if (pivots == 0) {
      dst.setZero();
      return;
    }
    Eigen::VectorXd& c = cv;
    c = lu.permutationQ().inverse() * b;
    lu.matrixLU()
        .topLeftCorner(pivots, pivots)
        .template triangularView<Eigen::Upper>()
        .transpose()
        .solveInPlace(c.topRows(pivots));
    lu.matrixLU()
        .topLeftCorner(small, small)
        .template triangularView<Eigen::UnitLower>()
        .transpose()
        .solveInPlace(c.topRows(small));
    const auto& p = lu.permutationP().indices();
    inverse_p.resize(p.size());
    for (Eigen::Index i = 0; i < p.size(); ++i) inverse_p(p(i)) = static_cast<int>(i);
    for (Eigen::Index i = 0; i < small; ++i) dst.row(inverse_p(i)) = c.row(i);
    for (Eigen::Index i = small; i < rows; ++i) dst.row(inverse_p(i)).setZero();
  }

  // lu.rcond() of the matrix `a` that lu decomposed: Hager's and Higham's estimate of
  // ||a^-1||_1, as Eigen's rcond_invmatrix_L1_norm_estimate, with a's own 1-norm.
  double rcond(const Eigen::FullPivLU<Eigen::MatrixXd>& lu, const Eigen::MatrixXd& a) {
    const Eigen::Index n = lu.rows();
    if (n == 0) return std::numeric_limits<double>::infinity();
    const double norm = a.cwiseAbs().colwise().sum().maxCoeff();
    if (norm == 0.0) return 0.0;
    if (n == 1) return 1.0;
    rhs.setOnes(n);
    rhs /= static_cast<double>(n);
    solve(lu, rhs, v);
    double lower = v.lpNorm<1>();
    double old_lower = lower;
    sign.resize(n);
    Eigen::Index at = -1, old_at = -1;
    for (int k = 0; k < 4; ++k) {
      for (Eigen::Index i = 0; i < n; ++i) sign(i) = v(i) < 0.0 ? -1.0 : 1.0;
      if (k > 0 && sign == old_sign) break;  // old_sign was set in iteration k - 1
      solve_transposed(lu, sign, v);
      v.cwiseAbs().maxCoeff(&at);
      if (at == old_at) break;
      rhs.setZero(n);
      rhs(at) = 1.0;
      solve(lu, rhs, v);
      lower = v.lpNorm<1>();
      if (lower <= old_lower) break;
      old_sign = sign;
      old_at = at;
      old_lower = lower;
    }
    double alternating = 1.0;
    rhs.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      rhs(i) = alternating * (1.0 + (static_cast<double>(i) / static_cast<double>(n - 1)));
      alternating = -alternating;
    }
    solve(lu, rhs, v);
    const double alternate = (2.0 * v.lpNorm<1>()) / (3.0 * static_cast<double>(n));
    const double inverse_norm = std::max(lower, alternate);
    return inverse_norm == 0.0 ? 0.0 : (1.0 / inverse_norm) / norm;
  }
};

}  // namespace spinvar::detail
