// First order (eq. 28 with the covariance of correlated variables): the mean is the nominal
// frequency, the variance g^T Cov g with g the multibody sensitivities of the nominal path.
#include "method_detail.hpp"
#include "spinvar/contributions.hpp"
#include "spinvar/uncertainty.hpp"

namespace spinvar {
namespace {

MethodOutput run_first_order(const MethodContext& x, const ToleranceCase& c, const std::any&) {
  const NominalPath& path = x.nominal;
  const Eigen::MatrixXd cov = covariance(c);
  const auto nt = static_cast<Eigen::Index>(c.tolerances.size());
  MethodOutput out;
  for (std::size_t i = 0; i < x.speeds.size(); ++i)
    for (const int mode : x.modes) {
      const auto mi = static_cast<std::size_t>(mode);
      const Sensitivity& sens = path.sensitivities[i];
      Eigen::VectorXd g = Eigen::VectorXd::Zero(nt);
      double nominal = detail::kNaN, zeta = detail::kNaN;
      Status st = nominal_mode_status(path, i, mi);
      if (st == Status::ok && sens.dfrequency.rows() > static_cast<Eigen::Index>(mi)) {
        nominal = path.modal[i].modes[mi].frequency;
        zeta = path.modal[i].modes[mi].damping_ratio;
        for (Eigen::Index j = 0; j < nt; ++j)
          g(j) = sens.dfrequency(static_cast<Eigen::Index>(mi),
                                 path.column(c.tolerances[static_cast<std::size_t>(j)].parameter));
      } else if (st == Status::ok) {
        st = sens.status == Status::ok ? Status::failed : sens.status;
      }
      out.rows.push_back(detail::first_order_row(c, x.speeds[i], mode + 1, "first_order", nominal,
                                                 g, cov, st, zeta));
      if (st == Status::ok) {
        const std::vector<Contribution> parts = contributions(g, cov);
        for (std::size_t j = 0; j < parts.size(); ++j)
          out.contributions.push_back({c.name, x.speeds[i], mode + 1,
                                       x.model.parameters()[c.tolerances[j].parameter].name,
                                       parts[j].sensitivity, parts[j].std_part, parts[j].share});
      }
    }
  return out;
}

}  // namespace

extern constinit const Method first_order_method{
    .name = "first_order",
    .label = "first order",
    .plot_style = "with lines lw 2 dt 1",
    .needs = {.nominal_path = true, .sensitivities = true},
    .read_options = nullptr,
    .run = run_first_order,
};

}  // namespace spinvar
