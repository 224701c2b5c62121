#pragma once
// Each toleranced variable's share of a first-order variance: a tolerance engineer's first
// question is which tolerance to tighten.
#include <Eigen/Dense>
#include <vector>

namespace spinvar {

struct Contribution {
  double sensitivity = 0.0;  // d frequency / d b_i
  double std_part = 0.0;     // |g_i| sigma_i: the std if b_i alone varied
  // g_i (Cov g)_i / (g^T Cov g): the variance's share; covariance terms split evenly between
  // the pair, so the shares sum to 1 (a negative correlation can make one negative).
  double share = 0.0;
};

// One entry per toleranced variable, in the order of the covariance. With zero variance every
// share is 0.
std::vector<Contribution> contributions(const Eigen::VectorXd& gradient,
                                        const Eigen::MatrixXd& covariance);

}  // namespace spinvar
