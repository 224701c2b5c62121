// Second order: the mean with the Hessian term and the variance with the fourth-moment terms,
// from exact second derivatives of the eigenvalues (second_order.hpp):
//   mean = f0 + 1/2 tr(H S),  var = g^T S g + 1/2 tr((H S)^2) (+ the uniform kurtosis term).
#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <complex>

#include "common/parallel.hpp"
#include "methods/method_detail.hpp"
#include "spinvar/analysis/moments.hpp"
#include "spinvar/analysis/second_order.hpp"
#include "spinvar/analysis/sensitivity.hpp"
#include "spinvar/model/uncertainty.hpp"

namespace spinvar {
namespace {

// The gradient g and Hessian H of quantity q of a conjugate pair lambda = a + i b over the case's
// variables (their columns `col` in s), by the chain rule from d lambda and d2 lambda:
//   wn = |lambda|:  wn_i = (a a_i + b b_i) / wn,
//                   wn_ij = (a_i a_j + b_i b_j + a a_ij + b b_ij - wn_i wn_j) / wn;
//   zeta = -a / wn: zeta_i = (-a_i - zeta wn_i) / wn,
//                   zeta_ij = (-a_ij - zeta_i wn_j - zeta_j wn_i - zeta wn_ij) / wn
// (from the product rule on a = -zeta wn), and the damped frequency b itself.
void pair_derivatives(Quantity q, std::complex<double> lambda, const SecondOrderSensitivity& s,
                      std::size_t mi, const std::vector<Eigen::Index>& col, Eigen::VectorXd& g,
                      Eigen::MatrixXd& H) {
  const auto nt = g.size();
  const auto m = static_cast<Eigen::Index>(mi);
  auto d = [&](Eigen::Index a) { return s.dlambda(m, col[static_cast<std::size_t>(a)]); };
  auto d2 = [&](Eigen::Index a, Eigen::Index b) {
    return s.d2lambda[mi](col[static_cast<std::size_t>(a)], col[static_cast<std::size_t>(b)]);
  };
  if (q == Quantity::frequency) {
    for (Eigen::Index a = 0; a < nt; ++a) {
      g(a) = d(a).imag();
      for (Eigen::Index b = 0; b < nt; ++b)
        H(a, b) =
            s.d2frequency[mi](col[static_cast<std::size_t>(a)], col[static_cast<std::size_t>(b)]);
    }
    return;
  }
  const double re = lambda.real(), im = lambda.imag(), wn = std::abs(lambda), zeta = -re / wn;
  Eigen::VectorXd dwn(nt), dzeta(nt);
  for (Eigen::Index a = 0; a < nt; ++a) {
    dwn(a) = (re * d(a).real() + im * d(a).imag()) / wn;
    dzeta(a) = (-d(a).real() - zeta * dwn(a)) / wn;
  }
  for (Eigen::Index a = 0; a < nt; ++a)
    for (Eigen::Index b = 0; b < nt; ++b) {
      const std::complex<double> da = d(a), db = d(b), dab = d2(a, b);
      const double wab = (da.real() * db.real() + da.imag() * db.imag() + re * dab.real() +
                          im * dab.imag() - dwn(a) * dwn(b)) /
                         wn;
      H(a, b) = q == Quantity::natural_frequency
                    ? wab
                    : (-dab.real() - dzeta(a) * dwn(b) - dzeta(b) * dwn(a) - zeta * wab) / wn;
    }
  g = q == Quantity::natural_frequency ? dwn : dzeta;
}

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

  const Eigen::MatrixXd cov = covariance(c);
  MethodOutput out;
  for (std::size_t i = 0; i < x.speeds.size(); ++i) {
    out.evaluations += sens[i].evaluations;
    for (const int mode : x.modes) {
      const auto mi = static_cast<std::size_t>(mode);
      const Status point = mode_status(path, i, mi);
      const SecondOrderSensitivity& s = sens[i];
      const Status ms = mi < s.mode_status.size() ? s.mode_status[mi] : Status::failed;
      const bool has = point == Status::ok && ms == Status::ok;
      // The first-order margins of the natural frequency and the damping ratio, which name the
      // cause of a doubtful row (the one rule, moments.hpp).
      auto margins = [&] {
        const Mode& md = path.modal[i].modes[mi];
        Eigen::VectorXd gn(nt), gz(nt);
        for (Eigen::Index a = 0; a < nt; ++a) {
          const std::complex<double> dl =
              s.dlambda(static_cast<Eigen::Index>(mi), col[static_cast<std::size_t>(a)]);
          const ReportedDerivative rd = reported_derivatives(md, dl, std::conj(dl));
          gn(a) = rd.dnatural;
          gz(a) = rd.ddamping;
        }
        const double sn = propagate(gn, cov), sz = propagate(gz, cov);
        return FirstOrderMargins{.natural = sn > 0 ? md.natural_frequency / sn : detail::kNaN,
                                 .damping = sz > 0 ? (1.0 - md.damping_ratio) / sz : detail::kNaN};
      };
      for (const Quantity q : x.quantities) {
        Status st = point;
        Eigen::VectorXd g = Eigen::VectorXd::Zero(nt);
        Eigen::MatrixXd H = Eigen::MatrixXd::Zero(nt, nt);
        double nominal = detail::kNaN, zeta = detail::kNaN;
        if (has) {
          const Mode& md = path.modal[i].modes[mi];
          nominal = q == Quantity::frequency           ? md.frequency
                    : q == Quantity::natural_frequency ? md.natural_frequency
                                                       : md.damping_ratio;
          zeta = md.damping_ratio;
          pair_derivatives(q, md.eigenvalue, s, mi, col, g, H);
        } else if (st == Status::ok) {
          st = ms;
        }
        SecondOrderMoment sm = second_order_moment(nominal, g, H, c, st);
        if (sm.status == Status::ok && q == Quantity::frequency &&
            !(3.0 * sm.std <= kFirstOrderSpreadLimit * sm.mean)) {
          // As for first order, a 3 sigma band that reaches zero frequency is not to be trusted;
          // its cause named by the one rule from the first-order margins.
          const Status why = first_order_verdict(margins());
          sm.status = why == Status::near_critical_damping ? why : Status::near_bifurcation;
        } else if (sm.status == Status::ok && q != Quantity::frequency) {
          // The natural frequency and the damping ratio are smooth through critical damping:
          // only zero natural frequency (the bifurcation) within the limit makes them doubtful.
          FirstOrderMargins m = margins();
          m.damping = detail::kNaN;
          sm.status = first_order_verdict(m);
        }
        const bool usable = sm.status == Status::ok || doubtful(sm.status);
        out.rows.push_back({c.name, x.speeds[i], mode + 1, q, "second_order", sm.mean, sm.std, 0.0,
                            0.0, usable ? zeta : detail::kNaN, 1, 0.0, sm.status});
      }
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
