#pragma once
// First-order moments of a frequency (eq. 28 generalised to several correlated variables):
// the mean is the nominal value, the variance g^T Cov g with g the frequency's gradient.
#include <Eigen/Dense>

#include "spinvar/common/status.hpp"

namespace spinvar {

struct FirstOrderMoment {
  Status status = Status::ok;
  double mean = 0.0;
  double std = 0.0;
  // 3 sigma over the mean. Above kFirstOrderSpreadLimit the linearisation reaches zero
  // frequency within the tolerance band and cannot be trusted (near a bifurcation or
  // critical damping): the status says so.
  double spread = 0.0;
};

inline constexpr double kFirstOrderSpreadLimit = 1.0;

// `point` is the status of the nominal point (mode); anything but ok is passed through.
FirstOrderMoment first_order_moment(double nominal, const Eigen::VectorXd& gradient,
                                    const Eigen::MatrixXd& covariance, Status point);

}  // namespace spinvar
