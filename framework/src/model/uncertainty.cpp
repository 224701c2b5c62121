#include "spinvar/model/uncertainty.hpp"

#include <cmath>

namespace spinvar {

double standard_deviation(const Tolerance& t) {
  return t.distribution == Distribution::normal ? t.half_width / 3.0
                                                : t.half_width / std::sqrt(3.0);
}

Eigen::MatrixXd correlation(const ToleranceCase& c) {
  const auto n = static_cast<Eigen::Index>(c.tolerances.size());
  Eigen::MatrixXd rho = Eigen::MatrixXd::Identity(n, n);
  for (const auto& k : c.correlations) {
    rho(static_cast<Eigen::Index>(k.a), static_cast<Eigen::Index>(k.b)) = k.rho;
    rho(static_cast<Eigen::Index>(k.b), static_cast<Eigen::Index>(k.a)) = k.rho;
  }
  return rho;
}

Eigen::MatrixXd covariance(const ToleranceCase& c) {
  const auto n = static_cast<Eigen::Index>(c.tolerances.size());
  Eigen::VectorXd s(n);
  for (Eigen::Index i = 0; i < n; ++i)
    s(i) = standard_deviation(c.tolerances[static_cast<std::size_t>(i)]);
  return s.asDiagonal() * correlation(c) * s.asDiagonal();
}

Eigen::MatrixXd correlation_factor(const ToleranceCase& c) {
  // Eigen-decomposition rather than Cholesky: correlation 1 makes the matrix singular.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(correlation(c));
  const Eigen::VectorXd d = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return es.eigenvectors() * d.asDiagonal();
}

double propagate(const Eigen::VectorXd& g, const Eigen::MatrixXd& cov) {
  // cov g on the stack up to kOnStack variables (no allocation a point), by the product Eigen
  // evaluates g.dot(cov * g) with.
  constexpr int kOnStack = 16;
  double v;
  if (g.size() <= kOnStack) {
    Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kOnStack, 1> cg(g.size());
    cg.noalias() = cov * g;
    v = g.dot(cg);
  } else {
    v = g.dot(cov * g);
  }
  return std::sqrt(std::max(v, 0.0));
}

}  // namespace spinvar
