#include "spinvar/design/design_gradient.hpp"

#include <algorithm>
#include <cmath>

#include "kernel/hyper_dual.hpp"
#include "spinvar/analysis/moments.hpp"
#include "spinvar/common/contract.hpp"

namespace spinvar {

struct DesignGradients::Point {
  bool has_first = false;
  Sensitivity first;                          // along the design variables (optimise)
  std::map<int, ModeValueGradient> with_std;  // per mode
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

}  // namespace

DesignGradients::Point& DesignGradients::point(std::size_t i) {
  std::unique_ptr<Point>& slot = points_[i];
  if (!slot) slot = std::make_unique<Point>();
  Point& pt = *slot;
  if (!pt.has_first && problem_.kind == DesignKind::optimise) {
    const NominalPath& path = analysis_.evaluation.path;
    const std::vector<std::size_t> design = design_parameters(problem_);
    sensitivities(model_, ws_, params_, path.speeds[i], path.equilibria[i], path.linearisations[i],
                  path.modal[i], design, pt.first);
    passes_ += static_cast<long>(design.size());
    pt.has_first = true;
  }
  return pt;
}

ModeValueGradient DesignGradients::at(double speed, int mode, bool with_std) {
  const std::vector<double>& asked = analysis_.request.speeds;
  const auto k =
      static_cast<std::size_t>(std::lower_bound(asked.begin(), asked.end(), speed) - asked.begin());
  SPINVAR_THROW_UNLESS(k < asked.size() && asked[k] == speed, "an analysed speed");
  const std::size_t i = analysis_.evaluation.at[k];
  if (!with_std) return first_order(i, mode);
  std::unique_ptr<Point>& slot = points_[i];
  if (!slot) slot = std::make_unique<Point>();
  const auto it = slot->with_std.find(mode);
  if (it != slot->with_std.end()) return it->second;
  ModeValueGradient g = with_std_at(i, mode);
  points_[i]->with_std.emplace(mode, g);
  return g;
}

ModeValueGradient DesignGradients::blank(std::size_t i, int mode) const {
  const auto n = static_cast<Eigen::Index>(problem_.variables.size());
  ModeValueGradient g;
  g.frequency = g.natural_frequency = g.damping_ratio = Eigen::VectorXd::Zero(n);
  g.status = mode_status(analysis_.evaluation.path, i, static_cast<std::size_t>(mode));
  return g;
}

ModeValueGradient DesignGradients::first_order(std::size_t i, int mode) {
  ModeValueGradient g = blank(i, mode);
  if (g.status != Status::ok && g.status != Status::overdamped) return g;
  g.status = Status::ok;
  if (problem_.kind != DesignKind::optimise) return g;
  const Point& pt = point(i);
  if (pt.first.status != Status::ok && pt.first.status != Status::overdamped) {
    g.status = pt.first.status;
    return g;
  }
  const auto row = static_cast<Eigen::Index>(mode);
  g.frequency = pt.first.dfrequency.row(row).transpose();
  g.natural_frequency = pt.first.dnatural.row(row).transpose();
  g.damping_ratio = pt.first.ddamping.row(row).transpose();
  return g;
}

ModeValueGradient DesignGradients::with_std_at(std::size_t i, int mode) {
  const auto n = static_cast<Eigen::Index>(problem_.variables.size());
  ModeValueGradient g = blank(i, mode);
  if (g.status != Status::ok) return g;
  const NominalPath& path = analysis_.evaluation.path;
  const auto m = static_cast<std::size_t>(mode);
  const Mode& md = path.modal[i].modes[m];
  const bool optimise = problem_.kind == DesignKind::optimise;
  const auto row = static_cast<Eigen::Index>(mode);

  // The gradients over the toleranced variables of the frequency, the natural frequency and
  // the damping ratio (rows), from the analysis' own sensitivities.
  const Sensitivity* s = i < path.sensitivities.size() ? &path.sensitivities[i] : nullptr;
  if (!s || s->status != Status::ok || s->dfrequency.rows() <= row) {
    g.status = s && s->status != Status::ok ? s->status : Status::failed;
    return g;
  }
  const std::vector<Tolerance>& tols = tolerances_.tolerances;
  const auto nt = static_cast<Eigen::Index>(tols.size());
  Eigen::MatrixXd G(3, nt);
  G.row(0) = s->dfrequency.row(row);
  G.row(1) = s->dnatural.row(row);
  G.row(2) = s->ddamping.row(row);

  // Their standard deviations (S = D R D) and the derivatives of D along each design variable.
  const Eigen::MatrixXd R = correlation(tolerances_);
  Eigen::VectorXd sd(nt);
  Eigen::MatrixXd dsd = Eigen::MatrixXd::Zero(nt, n);  // d D_jj / d design variable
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
      dsd(j, d) = per_width * dwidth;
    }
  }
  const Eigen::MatrixXd S = sd.asDiagonal() * R * sd.asDiagonal();
  const Eigen::Vector3d distance(md.frequency, md.natural_frequency, 1.0 - md.damping_ratio);
  Eigen::Vector3d sigma;
  for (Eigen::Index x = 0; x < 3; ++x) {
    const Eigen::VectorXd gx = G.row(x).transpose();
    sigma(x) = std::sqrt(std::max(gx.dot(S * gx), 0.0));
  }
  // The validity rule's excess: the largest of 3 sigma_x / |distance_x|.
  Eigen::Index active = 0;
  double largest = -1.0;
  for (Eigen::Index x = 0; x < 3; ++x) {
    const double term =
        sigma(x) > 0 ? kMarginLimit * sigma(x) / std::max(std::fabs(distance(x)), 1e-300) : 0.0;
    if (term > largest) largest = term, active = x;
  }

  // d sigma_x: (g' S dg + g' dD R D g) / sigma. The first term is the mixed second derivative
  // along the design variable and the direction w = S g / sigma of the toleranced variables.
  std::vector<Eigen::Index> wanted{0};
  if (active != 0) wanted.push_back(active);
  Eigen::MatrixXd dsigma = Eigen::MatrixXd::Zero(3, n);
  for (Eigen::Index x : wanted) {
    if (!(sigma(x) > 0)) continue;
    const Eigen::VectorXd gx = G.row(x).transpose();
    const Eigen::VectorXd RDg = R * sd.cwiseProduct(gx);
    for (Eigen::Index d = 0; d < n; ++d)
      dsigma(x, d) = dsd.col(d).cwiseProduct(gx).dot(RDg) / sigma(x);
  }
  if (optimise) {
    const auto np = static_cast<Eigen::Index>(params_.size());
    Eigen::MatrixXd rows = Eigen::MatrixXd::Zero(np, n), cols = Eigen::MatrixXd::Zero(np, 0);
    for (Eigen::Index d = 0; d < n; ++d)
      rows(static_cast<Eigen::Index>(problem_.variables[static_cast<std::size_t>(d)].parameter),
           d) = 1.0;
    std::vector<Eigen::Index> along;  // the quantity of each column
    for (Eigen::Index x : wanted) {
      if (!(sigma(x) > 0)) continue;
      const Eigen::VectorXd w = S * G.row(x).transpose() / sigma(x);
      cols.conservativeResize(np, cols.cols() + 1);
      cols.col(cols.cols() - 1).setZero();
      for (Eigen::Index j = 0; j < nt; ++j)
        cols(static_cast<Eigen::Index>(tols[static_cast<std::size_t>(j)].parameter),
             cols.cols() - 1) += w(j);
      along.push_back(x);
    }
    if (!second_ws_) second_ws_ = std::make_unique<SecondOrderWorkspace>();
    const SecondOrderSensitivity so =
        second_order_directions(model_, *second_ws_, params_, path.speeds[i], path.equilibria[i],
                                path.linearisations[i], path.modal[i], rows, cols);
    passes_ += so.evaluations;
    const Status st = so.mode_status.size() > m ? so.mode_status[m] : Status::failed;
    if (st != Status::ok || md.frequency <= 0) {
      g.status = st == Status::ok ? Status::failed : st;
      return g;
    }
    const std::complex<double> l = md.eigenvalue;
    for (Eigen::Index d = 0; d < n; ++d) {
      const std::complex<double> ld = so.dlambda(row, d);
      const ReportedDerivative first = reported_derivatives(md, ld, std::conj(ld));
      g.frequency(d) = first.dfrequency;
      g.natural_frequency(d) = first.dnatural;
      g.damping_ratio(d) = first.ddamping;
      for (std::size_t c = 0; c < along.size(); ++c) {
        const Eigen::Index cw = n + static_cast<Eigen::Index>(c);
        const std::complex<double> lw = so.dlambda(row, cw), ldw = so.d2lambda[m](d, cw);
        // A conjugate pair: frequency Im l, natural frequency |l|, damping ratio -Re l / |l|,
        // along d (e1), along w (e2) and mixed (e12).
        const HyperDual re(l.real(), ld.real(), lw.real(), ldw.real());
        const HyperDual im(l.imag(), ld.imag(), lw.imag(), ldw.imag());
        const HyperDual r = sqrt(re * re + im * im);
        const HyperDual mixed[] = {im, r, -re / r};
        dsigma(along[c], d) += mixed[along[c]].e12;
      }
    }
  }
  g.std = dsigma.row(0).transpose();

  const Eigen::MatrixXd ddistance = (Eigen::MatrixXd(3, n) << g.frequency.transpose(),
                                     g.natural_frequency.transpose(), -g.damping_ratio.transpose())
                                        .finished();
  const double a = distance(active), sign = a < 0 ? -1.0 : 1.0;
  g.excess = kMarginLimit * (dsigma.row(active).transpose() / std::fabs(a) -
                             sigma(active) * sign * ddistance.row(active).transpose() / (a * a));
  if (sigma(active) == 0.0) g.excess.setZero();
  g.status = Status::ok;
  return g;
}

}  // namespace spinvar
