// Second order: the mean with the Hessian term and the variance with the fourth-moment terms,
// from exact second derivatives of the eigenvalues (second_order.hpp):
//   mean = f0 + 1/2 tr(H S),  var = g^T S g + 1/2 tr((H S)^2) (+ the uniform kurtosis term).
#include <tbb/enumerable_thread_specific.h>

#include <algorithm>

#include "common/parallel.hpp"
#include "methods/method_detail.hpp"
#include "spinvar/analysis/moments.hpp"
#include "spinvar/analysis/second_order.hpp"
#include "spinvar/analysis/sensitivity.hpp"
#include "spinvar/model/uncertainty.hpp"

namespace spinvar {
namespace {

MethodOutput run_second_order(const MethodContext& x, const ToleranceCase& c, const std::any&) {
  const NominalPath& path = x.nominal;
  const auto nt = static_cast<Eigen::Index>(c.tolerances.size());
  // The case's variables, each once, and where each tolerance's column is.
  std::vector<std::size_t> vars;
  for (const Tolerance& t : c.tolerances) vars.push_back(t.parameter);
  std::sort(vars.begin(), vars.end());
  vars.erase(std::unique(vars.begin(), vars.end()), vars.end());
  std::vector<Eigen::Index> col(static_cast<std::size_t>(nt));
  for (Eigen::Index j = 0; j < nt; ++j)
    col[static_cast<std::size_t>(j)] = static_cast<Eigen::Index>(
        std::lower_bound(vars.begin(), vars.end(),
                         c.tolerances[static_cast<std::size_t>(j)].parameter) -
        vars.begin());

  // One result per speed, computed in parallel and kept by index (thread-count independent).
  std::vector<SecondOrderSensitivity> sens(x.speeds.size());
  tbb::enumerable_thread_specific<SecondOrderWorkspace> workspaces;
  detail::parallel_for(std::size_t{0}, x.speeds.size(), [&](std::size_t i) {
    const Equilibrium& e = path.equilibria[i];
    if (e.status != Status::ok || path.modal[i].status != Status::ok) return;
    sens[i] = second_order_sensitivities(x.model, workspaces.local(), x.parameters, x.speeds[i], e,
                                         path.linearisations[i], path.modal[i], vars);
  });

  MethodOutput out;
  for (std::size_t i = 0; i < x.speeds.size(); ++i) {
    out.evaluations += sens[i].evaluations;
    for (const int mode : x.modes) {
      const auto mi = static_cast<std::size_t>(mode);
      Status st = mode_status(path, i, mi);
      Eigen::VectorXd g = Eigen::VectorXd::Zero(nt);
      Eigen::MatrixXd H = Eigen::MatrixXd::Zero(nt, nt);
      double nominal = detail::kNaN, zeta = detail::kNaN;
      const SecondOrderSensitivity& s = sens[i];
      const Status ms = mi < s.mode_status.size() ? s.mode_status[mi] : Status::failed;
      if (st == Status::ok && ms == Status::ok) {
        nominal = path.modal[i].modes[mi].frequency;
        zeta = path.modal[i].modes[mi].damping_ratio;
        for (Eigen::Index a = 0; a < nt; ++a) {
          g(a) = s.dlambda(static_cast<Eigen::Index>(mi), col[static_cast<std::size_t>(a)]).imag();
          for (Eigen::Index b = 0; b < nt; ++b)
            H(a, b) = s.d2frequency[mi](col[static_cast<std::size_t>(a)],
                                        col[static_cast<std::size_t>(b)]);
        }
      } else if (st == Status::ok) {
        st = ms;
      }
      SecondOrderMoment sm = second_order_moment(nominal, g, H, c, st);
      // As for first order, a 3 sigma band that reaches zero frequency is not to be trusted; its
      // cause named by the one rule (moments.hpp), from the first-order margins of the natural
      // frequency and the damping ratio.
      if (sm.status == Status::ok && !(3.0 * sm.std <= kFirstOrderSpreadLimit * sm.mean)) {
        const Mode& md = path.modal[i].modes[mi];
        Eigen::VectorXd gn(nt), gz(nt);
        for (Eigen::Index a = 0; a < nt; ++a) {
          const std::complex<double> dl =
              s.dlambda(static_cast<Eigen::Index>(mi), col[static_cast<std::size_t>(a)]);
          const ReportedDerivative rd = reported_derivatives(md, dl, std::conj(dl));
          gn(a) = rd.dnatural;
          gz(a) = rd.ddamping;
        }
        const Eigen::MatrixXd cov = covariance(c);
        const double sn = propagate(gn, cov), sz = propagate(gz, cov);
        const Status why =
            first_order_verdict({.natural = sn > 0 ? md.natural_frequency / sn : detail::kNaN,
                                 .damping = sz > 0 ? (1.0 - md.damping_ratio) / sz : detail::kNaN});
        sm.status = why == Status::near_critical_damping ? why : Status::near_bifurcation;
      }
      const bool usable = sm.status == Status::ok || doubtful(sm.status);
      out.rows.push_back({c.name, x.speeds[i], mode + 1, "second_order", sm.mean, sm.std, 0.0, 0.0,
                          usable ? zeta : detail::kNaN, 1, 0.0, sm.status});
    }
  }
  return out;
}

}  // namespace

extern constinit const Method second_order_method{
    .name = "second_order",
    .label = "second order",
    .plot_style = "with lines lw 2 dt 4",
    .needs = {.nominal_path = true},
    .read_options = nullptr,
    .run = run_second_order,
};

}  // namespace spinvar
