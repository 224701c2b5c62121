#include "spinvar/analysis/moments.hpp"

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

}  // namespace spinvar
