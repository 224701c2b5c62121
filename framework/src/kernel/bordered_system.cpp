#include "spinvar/kernel/bordered_system.hpp"

#include <algorithm>

#include "kernel/dense_inplace.hpp"

namespace spinvar {

void BorderedSystem::compute(const Tangent& t) {
  n_ = t.K.rows();
  m_ = t.A.rows();
  scale_ = std::max(1.0, t.K.norm());
  J_.setZero(n_ + m_, n_ + m_);
  J_.topLeftCorner(n_, n_) = t.K;
  J_.topRightCorner(n_, m_) = scale_ * t.A.transpose();
  J_.bottomLeftCorner(m_, n_) = scale_ * t.A;
  lu_.compute(J_);
  computed_ = true;
}

namespace {

// Eigen 3.4's triangular_solve_matrix (FullPivLU::solve's steps 2 and 3) for one right-hand
// side, spelled out without its packing buffers: panels of max(mr, nr) columns solved column by
// column, the rows past each panel updated by the panel's products summed in column order and
// then subtracted (its gebp kernel with alpha = -1). The same operations in the same order, so
// the same solution to the last bit; test_equilibrium checks it against FullPivLU::solve. Below
// 48 unknowns Eigen makes one cache block of the whole matrix, which this assumes.
constexpr Eigen::Index kPanel =
    std::max<Eigen::Index>(Eigen::internal::gebp_traits<double, double>::mr,
                           Eigen::internal::gebp_traits<double, double>::nr);
constexpr Eigen::Index kOneBlock = 48;

// x <- L^-1 x, L the unit lower triangle of the leading s x s block of lu.
void unit_lower_solve(const Eigen::MatrixXd& lu, Eigen::Index s, double* x) {
  for (Eigen::Index k1 = 0; k1 < s; k1 += kPanel) {
    const Eigen::Index w = std::min(s - k1, kPanel);
    for (Eigen::Index k = 0; k < w; ++k) {
      const Eigen::Index i = k1 + k;
      const double b = x[i];
      for (Eigen::Index r = i + 1; r < k1 + w; ++r) x[r] -= b * lu(r, i);
    }
    for (Eigen::Index r = k1 + w; r < s; ++r) {
      double acc = 0.0;
      for (Eigen::Index k = k1; k < k1 + w; ++k) acc = lu(r, k) * x[k] + acc;
      x[r] = acc * -1.0 + x[r];
    }
  }
}

// x <- U^-1 x, U the upper triangle of the leading s x s block of lu.
void upper_solve(const Eigen::MatrixXd& lu, Eigen::Index s, double* x) {
  for (Eigen::Index k1 = 0; k1 < s; k1 += kPanel) {
    const Eigen::Index w = std::min(s - k1, kPanel);
    for (Eigen::Index k = 0; k < w; ++k) {
      const Eigen::Index i = s - k1 - k - 1;
      const double a = 1.0 / lu(i, i);
      x[i] *= a;
      const double b = x[i];
      for (Eigen::Index r = s - k1 - w; r < i; ++r) x[r] -= b * lu(r, i);
    }
    const Eigen::Index block = s - k1 - w;  // the panel's first column; rows above it remain
    for (Eigen::Index r = 0; r < block; ++r) {
      double acc = 0.0;
      for (Eigen::Index k = block; k < block + w; ++k) acc = lu(r, k) * x[k] + acc;
      x[r] = acc * -1.0 + x[r];
    }
  }
}

}  // namespace

void BorderedSystem::solve_into(const Eigen::VectorXd& F, const Eigen::VectorXd& Phi,
                                Eigen::VectorXd& rhs, Eigen::VectorXd& c,
                                Eigen::VectorXd& out) const {
  const Eigen::Index size = n_ + m_;
  if (size >= kOneBlock) {
    out = solve(F, Phi);
    return;
  }
  rhs.resize(size);
  rhs.head(n_) = F;
  if (m_ > 0) rhs.tail(m_) = -scale_ * Phi;
  // FullPivLU::solve's four steps (Eigen 3.4, FullPivLU::_solve_impl) on a square matrix.
  const Eigen::Index pivots = lu_.rank();
  out.resize(size);
  if (pivots == 0) {
    out.setZero();
  } else {
    c.resize(size);
    c = lu_.permutationP() * rhs;
    unit_lower_solve(lu_.matrixLU(), size, c.data());
    upper_solve(lu_.matrixLU(), pivots, c.data());
    const auto& q = lu_.permutationQ().indices();
    for (Eigen::Index i = 0; i < pivots; ++i) out(q(i)) = c(i);
    for (Eigen::Index i = pivots; i < size; ++i) out(q(i)) = 0.0;
  }
  out.tail(m_) *= scale_;
}

void BorderedSystem::solve_into(const Eigen::MatrixXd& F, const Eigen::MatrixXd& Phi,
                                Eigen::MatrixXd& rhs, Eigen::MatrixXd& c,
                                Eigen::MatrixXd& out) const {
  rhs.resize(n_ + m_, F.cols());
  rhs.topRows(n_) = F;
  if (m_ > 0) rhs.bottomRows(m_) = -scale_ * Phi;
  detail::lu_solve(lu_, rhs, out, c);
  out.bottomRows(m_) *= scale_;
}

Eigen::MatrixXd BorderedSystem::solve(const Eigen::MatrixXd& F, const Eigen::MatrixXd& Phi) const {
  Eigen::MatrixXd rhs(n_ + m_, F.cols());
  rhs.topRows(n_) = F;
  if (m_ > 0) rhs.bottomRows(m_) = -scale_ * Phi;
  Eigen::MatrixXd z = lu_.solve(rhs);
  z.bottomRows(m_) *= scale_;
  return z;
}

}  // namespace spinvar
