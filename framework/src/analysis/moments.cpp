#include "spinvar/analysis/moments.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "spinvar/model/uncertainty.hpp"

namespace spinvar {

FirstOrderMoment first_order_moment(double nominal, const Eigen::VectorXd& gradient,
                                    const Eigen::MatrixXd& covariance, Status point) {
  FirstOrderMoment m;
  m.status = point;
  if (point != Status::ok || !gradient.allFinite() || !std::isfinite(nominal)) {
    if (m.status == Status::ok) m.status = Status::failed;
    m.mean = m.std = std::numeric_limits<double>::quiet_NaN();
    return m;
  }
  m.mean = nominal;
  m.std = propagate(gradient, covariance);
  m.spread = nominal > 0 ? 3.0 * m.std / nominal : std::numeric_limits<double>::infinity();
  if (m.spread > kFirstOrderSpreadLimit) m.status = Status::near_bifurcation;
  return m;
}

namespace {

struct Excess {
  double frequency = 0, natural = 0, damping = 0, nonlinearity = 0;
};

Excess excess_of(const FirstOrderMargins& m) {
  auto over = [](double margin) {
    return std::isnan(margin) ? 0.0 : kMarginLimit / std::max(std::abs(margin), 1e-300);
  };
  Excess e;
  e.frequency = m.overdamped ? 0.0 : over(m.frequency);
  e.natural = over(m.natural);
  e.damping = over(m.damping);
  e.nonlinearity = std::isnan(m.nonlinearity) ? 0.0 : m.nonlinearity / kNonlinearityLimit;
  return e;
}

}  // namespace

double first_order_excess(const FirstOrderMargins& m) {
  const Excess e = excess_of(m);
  return std::max({e.frequency, e.natural, e.damping, e.nonlinearity});
}

Status first_order_verdict(const FirstOrderMargins& m) {
  const Excess e = excess_of(m);
  if (!(std::max({e.frequency, e.natural, e.damping, e.nonlinearity}) > 1.0)) return Status::ok;
  if (std::max({e.frequency, e.natural, e.damping}) > 1.0)
    return e.damping > e.natural ? Status::near_critical_damping : Status::near_bifurcation;
  return Status::nonlinear;
}

}  // namespace spinvar
