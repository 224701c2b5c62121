#include "spinvar/uncertainty/contributions.hpp"

#include <cmath>

namespace spinvar {

std::vector<Contribution> contributions(const Eigen::VectorXd& g, const Eigen::MatrixXd& cov) {
  const Eigen::VectorXd cg = cov * g;
  const double var = g.dot(cg);
  std::vector<Contribution> out(static_cast<std::size_t>(g.size()));
  for (Eigen::Index i = 0; i < g.size(); ++i) {
    Contribution& c = out[static_cast<std::size_t>(i)];
    c.sensitivity = g(i);
    c.std_part = std::fabs(g(i)) * std::sqrt(std::max(cov(i, i), 0.0));
    c.share = var > 0 ? g(i) * cg(i) / var : 0.0;
  }
  return out;
}

}  // namespace spinvar
