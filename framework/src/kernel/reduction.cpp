#include "spinvar/kernel/reduction.hpp"

#include <algorithm>

#include "kernel/dense_inplace.hpp"

namespace spinvar {
namespace {

struct ReductionScratch {
  Eigen::MatrixXd Au, Av, Ru;
  Eigen::FullPivLU<Eigen::MatrixXd> lu;
  detail::LuSolver solver;
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr;
};

void columns(const Eigen::MatrixXd& A, const std::vector<int>& idx, Eigen::MatrixXd& out) {
  out.resize(A.rows(), static_cast<Eigen::Index>(idx.size()));
  for (std::size_t j = 0; j < idx.size(); ++j)
    out.col(static_cast<Eigen::Index>(j)) = A.col(idx[j]);
}

Eigen::MatrixXd columns(const Eigen::MatrixXd& A, const std::vector<int>& idx) {
  Eigen::MatrixXd out;
  columns(A, idx, out);
  return out;
}

bool fill(Reduction& r, const Eigen::MatrixXd& A, std::size_t n, ReductionScratch& s) {
  columns(A, r.dependent, s.Au);
  columns(A, r.independent, s.Av);
  s.lu.compute(s.Au);
  // Reject a split whose A_u is nearly singular relative to A.
  if (!s.lu.isInvertible() || s.solver.rcond(s.lu, s.Au) < 1e-10) return false;
  s.solver.solve(s.lu, s.Av, s.Ru);  // R_u = -A_u^-1 A_v
  const auto d = static_cast<Eigen::Index>(r.independent.size());
  r.R.setZero(static_cast<Eigen::Index>(n), d);
  for (Eigen::Index j = 0; j < d; ++j) r.R(r.independent[static_cast<std::size_t>(j)], j) = 1.0;
  for (std::size_t i = 0; i < r.dependent.size(); ++i)
    r.R.row(r.dependent[i]) = -s.Ru.row(static_cast<Eigen::Index>(i));
  r.valid = true;
  return true;
}

}  // namespace

void reduce(const Eigen::MatrixXd& A, std::size_t n, const std::vector<int>& preferred,
            Reduction& r, StepScratch& scratch) {
  if (&preferred == &r.independent) {  // r's own split, which is cleared below
    const std::vector<int> copy = preferred;
    reduce(A, n, copy, r, scratch);
    return;
  }
  r.valid = false;
  r.independent.clear();
  r.dependent.clear();
  if (A.rows() == 0) {
    for (std::size_t i = 0; i < n; ++i) r.independent.push_back(static_cast<int>(i));
    r.R.setIdentity(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
    r.valid = true;
    return;
  }
  ReductionScratch& s = scratch.get<ReductionScratch>();
  const auto m = static_cast<std::size_t>(A.rows());
  if (preferred.size() == n - m) {
    r.independent = preferred;
    for (std::size_t i = 0; i < n; ++i)
      if (std::find(preferred.begin(), preferred.end(), static_cast<int>(i)) == preferred.end())
        r.dependent.push_back(static_cast<int>(i));
    if (fill(r, A, n, s)) return;
    r.independent.clear();
    r.dependent.clear();
  }
  s.qr.compute(A);
  const auto& perm = s.qr.colsPermutation().indices();
  for (std::size_t i = 0; i < n; ++i)
    (i < m ? r.dependent : r.independent).push_back(perm(static_cast<Eigen::Index>(i)));
  std::sort(r.dependent.begin(), r.dependent.end());
  std::sort(r.independent.begin(), r.independent.end());
  if (!fill(r, A, n, s)) r.R.resize(0, 0);
}

Reduction reduce(const Eigen::MatrixXd& A, std::size_t n, const std::vector<int>& preferred) {
  Reduction r;
  StepScratch scratch;
  reduce(A, n, preferred, r, scratch);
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
