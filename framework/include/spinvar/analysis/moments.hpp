#pragma once
// First-order moments of a frequency (eq. 28 generalised to several correlated variables):
// the mean is the nominal value, the variance g^T Cov g with g the frequency's gradient.
#include <Eigen/Dense>
#include <limits>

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

// The one rule for trusting first order: the study's status column, the terminal's warning, the
// plots and the optimiser's flags all apply it. First order is doubtful where zero damped
// frequency, zero natural frequency or critical damping is within kMarginLimit of its standard
// deviations, or where its second-order term is kNonlinearityLimit of it or more.
inline constexpr double kNonlinearityLimit = 0.1, kMarginLimit = 3.0;

// Each in first-order standard deviations; NaN where not known (it then does not count).
struct FirstOrderMargins {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double frequency = kNaN;     // damped frequency / its std: to zero damped frequency
  double natural = kNaN;       // natural frequency / its std: to the equilibrium's bifurcation
  double damping = kNaN;       // (1 - damping ratio) / its std, negative past critical damping
  double nonlinearity = kNaN;  // the second-order term over the first-order one
  bool overdamped = false;     // the damped frequency is 0 by definition: its margin is none
};

// How far past the rule: the largest of kMarginLimit / |margin| and nonlinearity /
// kNonlinearityLimit; above 1 doubtful.
double first_order_excess(const FirstOrderMargins& m);

// ok, or the cause of the doubt: near_critical_damping where critical damping is nearer (in
// standard deviations) than zero natural frequency, else near_bifurcation, where a margin is
// inside the limit (a damped frequency goes to zero at either); nonlinear where only the
// nonlinearity is past its limit.
Status first_order_verdict(const FirstOrderMargins& m);

}  // namespace spinvar
