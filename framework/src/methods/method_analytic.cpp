// The plugin's closed form ("analytic"): its frequencies and their analytic gradients,
// propagated to first order like the multibody sensitivities. A closed form gives the damped
// frequency alone, so the rows are the frequency's whatever else the study asks for.
#include <cmath>

#include "methods/method_detail.hpp"
#include "spinvar/model/uncertainty.hpp"

namespace spinvar {
namespace {

MethodOutput run_analytic(const MethodContext& x, const ToleranceCase& c, const std::any&) {
  const Eigen::MatrixXd cov = covariance(c);
  const auto nt = static_cast<Eigen::Index>(c.tolerances.size());
  MethodOutput out;
  for (std::size_t i = 0; i < x.speeds.size(); ++i)
    for (const int mode : x.modes) {
      const auto mi = static_cast<std::size_t>(mode);
      const ReferencePoint& ref = x.nominal.references[i];
      Eigen::VectorXd g = Eigen::VectorXd::Zero(nt);
      double nominal = detail::kNaN, zeta = detail::kNaN;
      Status st = ref.status;
      if (st == Status::ok && mi < ref.modes.size()) {
        st = ref.modes[mi].status;
        nominal = ref.modes[mi].frequency;
        zeta = ref.modes[mi].damping_ratio;
        for (Eigen::Index j = 0; j < nt; ++j)
          g(j) = ref.modes[mi].dfrequency[c.tolerances[static_cast<std::size_t>(j)].parameter];
      } else if (st == Status::ok) {
        st = Status::failed;
      }
      MomentRow row =
          detail::first_order_row(c, x.speeds[i], mode + 1, "analytic", nominal, g, cov, st, zeta);
      if (st == Status::overdamped && std::isfinite(zeta)) {
        // As first order: the damped frequency is 0 in a neighbourhood of an overdamped design.
        row.mean = row.std = 0.0;
        row.damping_ratio = zeta;
      }
      out.rows.push_back(row);
    }
  return out;
}

}  // namespace

extern constinit const Method analytic_method{
    .name = "analytic",
    .label = "analytic",
    .plot_style = "with lines lw 2 dt 2",
    .needs = {.closed_form = true},
    .read_options = nullptr,
    .run = run_analytic,
    .frequency_only = true,
};

}  // namespace spinvar
