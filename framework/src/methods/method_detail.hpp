#pragma once
// Pieces shared by the method entries (internal to the library).
#include <Eigen/Dense>
#include <limits>
#include <string_view>

#include "spinvar/analysis/moments.hpp"
#include "spinvar/methods/method_context.hpp"

namespace spinvar::detail {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The row of a first-order propagation (eq. 28) of a frequency `nominal` with gradient `g` over
// the case's variables: the damping ratio is kept where the moment is usable. The row is the
// damped frequency's; a caller propagating another quantity sets `quantity`.
inline MomentRow first_order_row(const ToleranceCase& c, double speed, int mode,
                                 std::string_view method, double nominal, const Eigen::VectorXd& g,
                                 const Eigen::MatrixXd& cov, Status st, double zeta) {
  const FirstOrderMoment fm = first_order_moment(nominal, g, cov, st);
  const bool usable = fm.status == Status::ok || doubtful(fm.status);
  return {c.name,
          speed,
          mode,
          Quantity::frequency,
          std::string(method),
          fm.mean,
          fm.std,
          0.0,
          0.0,
          usable ? zeta : kNaN,
          1,
          0.0,
          fm.status};
}

}  // namespace spinvar::detail
