#include "spinvar/reduction.hpp"

#include <algorithm>

namespace spinvar {
namespace {

Eigen::MatrixXd columns(const Eigen::MatrixXd& A, const std::vector<int>& idx) {
  Eigen::MatrixXd out(A.rows(), static_cast<Eigen::Index>(idx.size()));
  for (std::size_t j = 0; j < idx.size(); ++j)
    out.col(static_cast<Eigen::Index>(j)) = A.col(idx[j]);
  return out;
}

bool fill(Reduction& r, const Eigen::MatrixXd& A, std::size_t n) {
  const Eigen::MatrixXd Au = columns(A, r.dependent), Av = columns(A, r.independent);
  Eigen::FullPivLU<Eigen::MatrixXd> lu(Au);
  // Reject a split whose A_u is nearly singular relative to A.
  if (!lu.isInvertible() || lu.rcond() < 1e-10) return false;
  const Eigen::MatrixXd Ru = -lu.solve(Av);
  const auto d = static_cast<Eigen::Index>(r.independent.size());
  r.R = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), d);
  for (Eigen::Index j = 0; j < d; ++j) r.R(r.independent[static_cast<std::size_t>(j)], j) = 1.0;
  for (std::size_t i = 0; i < r.dependent.size(); ++i)
    r.R.row(r.dependent[i]) = Ru.row(static_cast<Eigen::Index>(i));
  r.valid = true;
  return true;
}

}  // namespace

Reduction reduce(const Eigen::MatrixXd& A, std::size_t n, const std::vector<int>& preferred) {
  Reduction r;
  if (A.rows() == 0) {
    for (std::size_t i = 0; i < n; ++i) r.independent.push_back(static_cast<int>(i));
    r.R = Eigen::MatrixXd::Identity(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
    r.valid = true;
    return r;
  }
  const auto m = static_cast<std::size_t>(A.rows());
  if (preferred.size() == n - m) {
    r.independent = preferred;
    for (std::size_t i = 0; i < n; ++i)
      if (std::find(preferred.begin(), preferred.end(), static_cast<int>(i)) == preferred.end())
        r.dependent.push_back(static_cast<int>(i));
    if (fill(r, A, n)) return r;
  }
  r = {};
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  const auto& perm = qr.colsPermutation().indices();
  for (std::size_t i = 0; i < n; ++i)
    (i < m ? r.dependent : r.independent).push_back(perm(static_cast<Eigen::Index>(i)));
  std::sort(r.dependent.begin(), r.dependent.end());
  std::sort(r.independent.begin(), r.independent.end());
  fill(r, A, n);
  return r;
}

Eigen::MatrixXd reduction_derivative(const Reduction& r, const Eigen::MatrixXd& A,
                                     const Eigen::MatrixXd& dA) {
  Eigen::MatrixXd dR = Eigen::MatrixXd::Zero(r.R.rows(), r.R.cols());
  if (A.rows() == 0) return dR;
  const Eigen::MatrixXd Au = columns(A, r.dependent);
  const Eigen::MatrixXd dAu = columns(dA, r.dependent), dAv = columns(dA, r.independent);
  Eigen::MatrixXd Ru(static_cast<Eigen::Index>(r.dependent.size()), r.R.cols());
  for (std::size_t i = 0; i < r.dependent.size(); ++i)
    Ru.row(static_cast<Eigen::Index>(i)) = r.R.row(r.dependent[i]);
  const Eigen::MatrixXd dRu = -Au.fullPivLu().solve(dAv + dAu * Ru);
  for (std::size_t i = 0; i < r.dependent.size(); ++i)
    dR.row(r.dependent[i]) = dRu.row(static_cast<Eigen::Index>(i));
  return dR;
}

}  // namespace spinvar
