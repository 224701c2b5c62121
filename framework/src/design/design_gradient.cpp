#include "spinvar/design/design_gradient.hpp"

#include <algorithm>
#include <cmath>

#include "kernel/hyper_dual.hpp"
#include "spinvar/analysis/moments.hpp"
#include "spinvar/common/contract.hpp"

namespace spinvar {

struct DesignGradients::Point {
  bool has_first = false, has_second = false;
  Sensitivity first;              // along the design variables (optimise)
  SecondOrderSensitivity second;  // the mixed block design x toleranced (optimise)
};

DesignGradients::DesignGradients(const Model& model, Workspace& ws, const DesignProblem& problem,
                                 std::span<const double> params, const ToleranceCase& tolerances,
                                 const DesignAnalysis& analysis)
    : model_(model),
      ws_(ws),
      problem_(problem),
      params_(params),
      tolerances_(tolerances),
      analysis_(analysis) {}

DesignGradients::~DesignGradients() = default;

namespace {

std::vector<std::size_t> design_parameters(const DesignProblem& pr) {
  std::vector<std::size_t> v;
  for (const DesignVariable& d : pr.variables) v.push_back(d.parameter);
  return v;
}

std::vector<std::size_t> toleranced_parameters(const ToleranceCase& c) {
  std::vector<std::size_t> v;
  for (const Tolerance& t : c.tolerances) v.push_back(t.parameter);
  return v;
}

Eigen::Index column_of(const std::vector<std::size_t>& sorted, std::size_t param) {
  return static_cast<Eigen::Index>(std::lower_bound(sorted.begin(), sorted.end(), param) -
                                   sorted.begin());
}

}  // namespace

DesignGradients::Point& DesignGradients::point(std::size_t i, bool second) {
  std::unique_ptr<Point>& slot = points_[i];
  if (!slot) slot = std::make_unique<Point>();
  Point& pt = *slot;
  const NominalPath& path = analysis_.evaluation.path;
  const std::vector<std::size_t> design = design_parameters(problem_);
  if (second && !pt.has_second) {
    if (!second_ws_) second_ws_ = std::make_unique<SecondOrderWorkspace>();
    const std::vector<std::size_t> tol = toleranced_parameters(tolerances_);
    pt.second = second_order_block(model_, *second_ws_, params_, path.speeds[i], path.equilibria[i],
                                   path.linearisations[i], path.modal[i], design, tol);
    passes_ += pt.second.evaluations;
    pt.has_second = true;
  }
  if (!second && !pt.has_first) {
    sensitivities(model_, ws_, params_, path.speeds[i], path.equilibria[i], path.linearisations[i],
                  path.modal[i], design, pt.first);
    passes_ += static_cast<long>(design.size());
    pt.has_first = true;
  }
  return pt;
}

ModeValueGradient DesignGradients::at(double speed, int mode, bool with_std) {
  const auto n = static_cast<Eigen::Index>(problem_.variables.size());
  ModeValueGradient g;
  g.frequency = g.natural_frequency = g.damping_ratio = Eigen::VectorXd::Zero(n);
  const std::vector<double>& asked = analysis_.request.speeds;
  const auto k =
      static_cast<std::size_t>(std::lower_bound(asked.begin(), asked.end(), speed) - asked.begin());
  SPINVAR_THROW_UNLESS(k < asked.size() && asked[k] == speed, "an analysed speed");
  const std::size_t i = analysis_.evaluation.at[k];
  const NominalPath& path = analysis_.evaluation.path;
  const auto m = static_cast<std::size_t>(mode);
  g.status = mode_status(path, i, m);
  if (g.status != Status::ok && g.status != Status::overdamped) return g;
  const Mode& md = path.modal[i].modes[m];
  const bool optimise = problem_.kind == DesignKind::optimise;
  const auto row = static_cast<Eigen::Index>(mode);

  if (!with_std) {
    g.status = Status::ok;
    if (!optimise) return g;
    const Point& pt = point(i, false);
    if (pt.first.status != Status::ok && pt.first.status != Status::overdamped) {
      g.status = pt.first.status;
      return g;
    }
    g.frequency = pt.first.dfrequency.row(row).transpose();
    g.natural_frequency = pt.first.dnatural.row(row).transpose();
    g.damping_ratio = pt.first.ddamping.row(row).transpose();
    return g;
  }

  // The gradients over the toleranced variables of the frequency, the natural frequency and
  // the damping ratio (rows), and their derivatives along each design variable.
  const std::vector<Tolerance>& tols = tolerances_.tolerances;
  const auto nt = static_cast<Eigen::Index>(tols.size());
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(3, nt);
  std::vector<Eigen::MatrixXd> dG(static_cast<std::size_t>(n), Eigen::MatrixXd::Zero(3, nt));
  if (optimise) {
    const Point& pt = point(i, true);
    const SecondOrderSensitivity& so = pt.second;
    const Status st = so.mode_status.size() > m ? so.mode_status[m] : Status::failed;
    if (st != Status::ok || md.frequency <= 0) {
      g.status = st == Status::ok ? Status::failed : st;
      return g;
    }
    const std::vector<std::size_t>& vars = so.variables;
    const std::complex<double> l = md.eigenvalue;
    for (Eigen::Index d = 0; d < n; ++d) {
      const Eigen::Index cd =
          column_of(vars, problem_.variables[static_cast<std::size_t>(d)].parameter);
      const std::complex<double> ld = so.dlambda(row, cd);
      const ReportedDerivative first = reported_derivatives(md, ld, std::conj(ld));
      g.frequency(d) = first.dfrequency;
      g.natural_frequency(d) = first.dnatural;
      g.damping_ratio(d) = first.ddamping;
      for (Eigen::Index j = 0; j < nt; ++j) {
        const Eigen::Index cb = column_of(vars, tols[static_cast<std::size_t>(j)].parameter);
        const std::complex<double> lb = so.dlambda(row, cb), ldb = so.d2lambda[m](cd, cb);
        // A conjugate pair: frequency Im l, natural frequency |l|, damping ratio -Re l / |l|,
        // along d (e1), along b (e2) and mixed (e12).
        const HyperDual re(l.real(), ld.real(), lb.real(), ldb.real());
        const HyperDual im(l.imag(), ld.imag(), lb.imag(), ldb.imag());
        const HyperDual r = sqrt(re * re + im * im);
        const HyperDual z = -re / r;
        G(0, j) = im.e2;
        G(1, j) = r.e2;
        G(2, j) = z.e2;
        Eigen::MatrixXd& D = dG[static_cast<std::size_t>(d)];
        D(0, j) = im.e12;
        D(1, j) = r.e12;
        D(2, j) = z.e12;
      }
    }
  } else {
    const Sensitivity* s = i < path.sensitivities.size() ? &path.sensitivities[i] : nullptr;
    if (!s || s->status != Status::ok || s->dfrequency.rows() <= row) {
      g.status = s ? s->status : Status::failed;
      if (g.status == Status::ok) g.status = Status::failed;
      return g;
    }
    G.row(0) = s->dfrequency.row(row);
    G.row(1) = s->dnatural.row(row);
    G.row(2) = s->ddamping.row(row);
  }

  // The standard deviations and their derivatives along each design variable: S = D R D.
  const Eigen::MatrixXd R = correlation(tolerances_);
  Eigen::VectorXd sd(nt);
  std::vector<Eigen::VectorXd> dsd(static_cast<std::size_t>(n), Eigen::VectorXd::Zero(nt));
  for (Eigen::Index j = 0; j < nt; ++j) {
    const Tolerance& t = tols[static_cast<std::size_t>(j)];
    sd(j) = standard_deviation(t);
    Tolerance unit = t;  // the standard deviation per unit half-width
    unit.half_width = 1.0;
    const double per_width = standard_deviation(unit);
    for (Eigen::Index d = 0; d < n; ++d) {
      const DesignVariable& v = problem_.variables[static_cast<std::size_t>(d)];
      double dwidth = 0.0;  // d half_width / d design variable
      if (optimise && t.relative > 0 && v.parameter == t.parameter)
        dwidth = t.relative * (params_[t.parameter] < 0 ? -1.0 : 1.0);
      else if (!optimise && v.tolerance == static_cast<std::size_t>(j))
        dwidth = std::fabs(params_[t.parameter]);
      dsd[static_cast<std::size_t>(d)](j) = per_width * dwidth;
    }
  }
  const Eigen::MatrixXd S = sd.asDiagonal() * R * sd.asDiagonal();
  Eigen::Vector3d sigma;
  Eigen::MatrixXd dsigma(3, n);
  for (Eigen::Index x = 0; x < 3; ++x) {
    const Eigen::VectorXd gx = G.row(x).transpose();
    sigma(x) = std::sqrt(std::max(gx.dot(S * gx), 0.0));
    for (Eigen::Index d = 0; d < n; ++d) {
      const auto dd = static_cast<std::size_t>(d);
      const Eigen::VectorXd dgx = dG[dd].row(x).transpose();
      const Eigen::VectorXd dDg = dsd[dd].cwiseProduct(gx);  // dD g
      const Eigen::VectorXd RDg = R * sd.cwiseProduct(gx);   // R D g
      dsigma(x, d) = sigma(x) > 0 ? (gx.dot(S * dgx) + dDg.dot(RDg)) / sigma(x) : 0.0;
    }
  }
  g.std = dsigma.row(0).transpose();

  // The validity rule's excess: the largest of 3 sigma_x / |distance_x|.
  const Eigen::Vector3d distance(md.frequency, md.natural_frequency, 1.0 - md.damping_ratio);
  const Eigen::MatrixXd ddistance = (Eigen::MatrixXd(3, n) << g.frequency.transpose(),
                                     g.natural_frequency.transpose(), -g.damping_ratio.transpose())
                                        .finished();
  Eigen::Index active = 0;
  double largest = -1.0;
  for (Eigen::Index x = 0; x < 3; ++x) {
    const double term =
        sigma(x) > 0 ? kMarginLimit * sigma(x) / std::max(std::fabs(distance(x)), 1e-300) : 0.0;
    if (term > largest) largest = term, active = x;
  }
  const double a = distance(active), sign = a < 0 ? -1.0 : 1.0;
  g.excess = kMarginLimit * (dsigma.row(active).transpose() / std::fabs(a) -
                             sigma(active) * sign * ddistance.row(active).transpose() / (a * a));
  if (sigma(active) == 0.0) g.excess.setZero();
  g.status = Status::ok;
  return g;
}

}  // namespace spinvar
