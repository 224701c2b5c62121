// First order (eq. 28 with the covariance of correlated variables): the mean is the nominal
// frequency, the variance g^T Cov g with g the multibody sensitivities of the nominal path.
// Each row carries a validity indicator: along the first-order direction u (the unit vector of
// the gradient in the correlated standard normals xi, where the design is b(xi) by the same
// marginals as the sampling methods), first order models the damped frequency as
// f(t u) = f0 + s t, s = |grad_xi f| its standard deviation. The whole pipeline is evaluated one
// standard deviation either side, t = +-1: the secant slope d = (f(u) - f(-u)) / 2 and the
// curvature k = f(u) - 2 f0 + f(-u) give
//   nonlinearity = sqrt((d - s)^2 + k^2 / 2) / s,
// the departure from the first-order model over the first-order term. For a quadratic in one
// direction d = s and it is the exact ratio of the second-order standard deviation to the first
// (for t ~ N(0, 1), f has variance s^2 + k^2 / 2); a kink (the bifurcation, where the stable
// branch changes and first order's slope blows up) or a square-root edge (critical damping)
// within a standard deviation shows as a large value. With one side without a stable
// equilibrium, the other's residual r = f(+-u) - f0 -+ s alone: sqrt(2) |r| / s. A departure
// below 1e-9 of the frequency (the pipeline's rounding) counts as 0.
// The two designs are first evaluated the quick way (quick_frequency): their equilibrium by
// chord iterations from the first-order prediction, their eigenvalue by Newton on the quadratic
// eigenproblem from the first-order one, the same values as the whole pipeline's to its
// rounding where both converge, at a fraction of its cost. It knows no stability, branch or
// tracking, so the whole pipeline (perturbed_frequency) takes over where the point is near
// trouble: a margin of the row, or the natural frequency (the bifurcation) or damping ratio
// (a Hopf point) of any mode at the point, or the row's gap to another mode within
// kQuickMargin standard deviations; where the quick way does not converge; and where the
// departure it gives is half the limit or more. Its time is the method's part "validity".
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "methods/method_detail.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/kernel/bordered_system.hpp"
#include "spinvar/model/uncertainty.hpp"
#include "spinvar/uncertainty/contributions.hpp"
#include "spinvar/uncertainty/monte_carlo.hpp"

namespace spinvar {
namespace {

// Relative size of the rounding in a frequency from the whole pipeline.
constexpr double kRoundingFloor = 1e-9;

double capped(double x) { return std::clamp(x, -kValidityCap, kValidityCap); }

// The standard deviations of margin `distance` over a first-order `std` (capped).
double margin(double distance, double std) {
  if (std > 0) return capped(distance / std);
  return distance > 0 ? kValidityCap : distance < 0 ? -kValidityCap : 0.0;
}

// Whether design p is within the parameters' ranges.
bool admissible(const Model& model, std::span<const double> p) {
  try {
    model.check_parameters(p);
  } catch (const std::invalid_argument&) {
    return false;
  }
  return true;
}

// A perturbed design's point, its buffers kept from one to the next.
struct PerturbedPoint {
  Equilibrium e;
  Linearisation lin;
  Eigen::MatrixXd work;
  ModalResult mr;
};

// The damped frequency of mode `mi` (tracked from the nominal point) of design `p` at speed
// index i, or NaN where it has no stable equilibrium there.
double perturbed_frequency(const MethodContext& x, Workspace& ws, PerturbedPoint& pp,
                           std::span<const double> p, std::size_t i, std::size_t mi) {
  if (!admissible(x.model, p)) return detail::kNaN;
  const Equilibrium& e0 = x.nominal.equilibria[i];
  Equilibrium& e = pp.e;
  solve_equilibrium(x.model, ws, p, x.speeds[i], e0.q, x.equilibrium, &e0.tangent, &e0.multipliers,
                    e);
  if (e.status != Status::ok) return detail::kNaN;
  // Only the frequency is read: no left vectors (ModalDetail::frequencies gives the same values
  // and the shapes tracking compares).
  ModalResult& mr = pp.mr;
  linearise(e, pp.lin, pp.work);
  modal_analysis(pp.lin, ModalDetail::frequencies, ws.modal, mr);
  pp.lin.spectrum.reset();  // the stability check's, for the next solve to write into
  if (mr.status != Status::ok) return detail::kNaN;
  track_modes(x.nominal.modal[i], mr, ws.modal);
  if (mi >= mr.modes.size()) return detail::kNaN;
  const Status st = mr.modes[mi].status;
  if (st != Status::ok && st != Status::overdamped && st != Status::near_bifurcation)
    return detail::kNaN;
  return mr.modes[mi].frequency;
}

// Margins (in first-order standard deviations) from which a point is far enough from trouble
// for the quick evaluation: twice the rule's. Near a bifurcation a frequency goes like a square
// root, whose zero is half its margin away, so a kink or an edge one standard deviation away
// shows in some margin below 2; and where the departure is smooth, the quick way measures it.
constexpr double kQuickMargin = 2.0 * kMarginLimit;
constexpr int kQuickIterations = 20;
// The quick equilibrium's last step, relative: its frequency to about as much, below the
// rounding floor.
constexpr double kQuickStep = 1e-10;

// The quick evaluation's buffers and its last solution (q, mu, l, x at design `from`), kept
// from one row to the next; `J` is the nominal bordered Jacobian (the chord) of speed index `at`.
struct QuickPoint {
  std::size_t at = static_cast<std::size_t>(-1);
  BorderedSystem J;
  Eigen::VectorXd q, mu, F, Phi, rhs, c, step;
  std::complex<double> l;
  Tangent t;
  Reduction red;
  Linearisation lin;
  Eigen::MatrixXd work;
  Eigen::MatrixXcd G, Mc, Cc, Kc;
  Eigen::VectorXcd x, r, z, w;
  Eigen::PartialPivLU<Eigen::MatrixXcd> lu;
};

// The damped frequency of mode `mi` of design `p` at speed index i, by chord iterations from
// the first-order prediction of the equilibrium and Newton on (lambda^2 M + lambda C + K) x = 0,
// c^T x = 1 from the first-order eigenvalue; predicted from the nominal point, or with
// `from_last` from the last solution at design `last` (the other side: then to second order).
// NaN where either does not converge, the reduction's split changes, or the roots are real.
double quick_frequency(const MethodContext& x, Workspace& ws, QuickPoint& qp,
                       std::span<const double> p, std::size_t i, std::size_t mi,
                       std::span<const double> last, bool from_last) {
  const NominalPath& path = x.nominal;
  const Equilibrium& e0 = path.equilibria[i];
  const Sensitivity& sens = path.sensitivities[i];
  const Mode& mode = path.modal[i].modes[mi];
  if (qp.at != i) {
    qp.J.compute(e0.tangent);
    qp.at = i;
  }
  if (!qp.J.invertible()) return detail::kNaN;
  const std::span<const double> from = from_last ? last : x.parameters;
  if (!from_last) {
    qp.q = e0.q;
    qp.mu = e0.multipliers;
    qp.l = mode.eigenvalue;
    qp.x = mode.right;
  }
  for (std::size_t j = 0; j < path.variables.size(); ++j) {
    const double db = p[path.variables[j]] - from[path.variables[j]];
    if (db == 0.0) continue;
    const auto col = static_cast<Eigen::Index>(j);
    qp.q += db * sens.dq.col(col);
    if (qp.mu.size() > 0) qp.mu += db * sens.dmultipliers.col(col);
    qp.l += db * sens.dlambda(static_cast<Eigen::Index>(mi), col);
  }
  const auto n = qp.q.size();
  bool converged = false;
  for (int it = 0; it < kQuickIterations && !converged; ++it) {
    evaluate_residual(x.model, ws, p, x.speeds[i], qp.q, qp.mu, qp.F, qp.Phi);
    qp.J.solve_into(qp.F, qp.Phi, qp.rhs, qp.c, qp.step);
    if (!qp.step.allFinite()) return detail::kNaN;
    qp.q += qp.step.head(n);
    qp.mu += qp.step.tail(qp.mu.size());
    converged = qp.step.head(n).lpNorm<Eigen::Infinity>() <=
                kQuickStep * (1.0 + qp.q.lpNorm<Eigen::Infinity>());
  }
  if (!converged) return detail::kNaN;
  evaluate_reduced_tangent(x.model, ws, p, x.speeds[i], qp.q, qp.mu,
                           x.model.preferred_independent(), qp.t, qp.red);
  if (!qp.red.valid || qp.red.independent != e0.reduction.independent) return detail::kNaN;
  reduce_tangent(qp.t, qp.red.R, qp.lin, qp.work);
  const auto nd = qp.lin.K.rows();
  if (qp.lin.status == Status::failed || mode.right.size() != nd) return detail::kNaN;
  // Newton on the bordered eigenproblem, x normalised by c^T x = 1 with c = conj(x0) / |x0|^2.
  const double xn = mode.right.squaredNorm();
  if (!(xn > 0)) return detail::kNaN;
  qp.Mc = qp.lin.M.cast<std::complex<double>>();
  qp.Cc = qp.lin.C.cast<std::complex<double>>();
  qp.Kc = qp.lin.K.cast<std::complex<double>>();
  qp.G.resize(nd + 1, nd + 1);
  qp.G.bottomLeftCorner(1, nd) = mode.right.adjoint() / xn;
  qp.G(nd, nd) = 0.0;
  qp.r.resize(nd + 1);
  std::complex<double>& l = qp.l;
  converged = false;
  for (int it = 0; it < kQuickIterations && !converged; ++it) {
    qp.G.topLeftCorner(nd, nd) = (l * l) * qp.Mc + l * qp.Cc + qp.Kc;
    qp.w.noalias() = qp.Mc * qp.x;
    qp.w *= 2.0 * l;
    qp.w.noalias() += qp.Cc * qp.x;
    qp.G.topRightCorner(nd, 1) = qp.w;
    qp.r.head(nd).noalias() = -(qp.G.topLeftCorner(nd, nd) * qp.x);
    qp.r(nd) = 1.0 - (qp.G.bottomLeftCorner(1, nd) * qp.x)(0);
    qp.lu.compute(qp.G);
    qp.z.noalias() = qp.lu.solve(qp.r);
    if (!qp.z.allFinite()) return detail::kNaN;
    qp.x += qp.z.head(nd);
    l += qp.z(nd);
    converged = std::abs(qp.z(nd)) <= 1e-13 * std::abs(l);
  }
  if (!converged || root_is_real(l, std::abs(l))) return detail::kNaN;
  return std::abs(l.imag());
}

// Whether the row's mode at point i is far enough from trouble for the quick evaluation (see
// the top of the file); the row's own margins are checked by the caller.
bool far_from_trouble(const MethodContext& x, const ToleranceCase& c, const Eigen::MatrixXd& cov,
                      std::size_t i, std::size_t mi, Eigen::VectorXd& a, Eigen::VectorXd& b) {
  const NominalPath& path = x.nominal;
  const Sensitivity& sens = path.sensitivities[i];
  const std::vector<Mode>& modes = path.modal[i].modes;
  if (sens.status != Status::ok || sens.dmultipliers.cols() != sens.dq.cols()) return false;
  const auto nt = static_cast<Eigen::Index>(c.tolerances.size());
  a.resize(nt);
  b.resize(nt);
  auto gather = [&](const Eigen::MatrixXd& d, std::size_t row, Eigen::VectorXd& g) {
    for (Eigen::Index j = 0; j < nt; ++j)
      g(j) = d(static_cast<Eigen::Index>(row),
               path.column(c.tolerances[static_cast<std::size_t>(j)].parameter));
  };
  auto far = [&](double distance, const Eigen::VectorXd& g) {
    const double sd = propagate(g, cov);
    return std::abs(distance) >= kQuickMargin * sd && (distance != 0.0 || sd > 0);
  };
  for (std::size_t j = 0; j < modes.size(); ++j) {
    if (modes[j].status != Status::ok) return false;
    gather(sens.dnatural, j, a);
    if (!far(modes[j].natural_frequency, a)) return false;
    gather(sens.ddamping, j, a);
    if (!(modes[j].damping_ratio == 0.0 && propagate(a, cov) == 0.0) &&
        !far(modes[j].damping_ratio, a))
      return false;
    if (j == mi) continue;
    gather(sens.dfrequency, j, a);
    gather(sens.dfrequency, mi, b);
    if (!far(modes[mi].frequency - modes[j].frequency, b - a)) return false;
  }
  return true;
}

// The slope of the marginal map b_j(z) at z = 0 (monte_carlo.hpp, apply_marginals).
double marginal_slope(const Tolerance& t) {
  return t.distribution == Distribution::normal
             ? standard_deviation(t)
             : 2.0 * t.half_width / std::sqrt(2.0 * std::numbers::pi);
}

// The departure from the first-order model f0 + s t of the frequencies fp and fm at t = +-1
// (see the top of the file; NaN where a side has no stable equilibrium), NaN with neither.
double departure(double f0, double s, double fp, double fm) {
  double departure;
  if (std::isfinite(fp) && std::isfinite(fm)) {
    const double d = 0.5 * (fp - fm), k = fp - 2.0 * f0 + fm;
    departure = std::sqrt((d - s) * (d - s) + 0.5 * k * k);
  } else if (std::isfinite(fp)) {
    departure = std::numbers::sqrt2 * std::abs(fp - f0 - s);
  } else if (std::isfinite(fm)) {
    departure = std::numbers::sqrt2 * std::abs(fm - f0 + s);
  } else {
    return detail::kNaN;
  }
  // Below the pipeline's rounding (Newton's tolerances) a departure is no departure.
  const double seen = std::max({std::abs(f0), std::isfinite(fp) ? std::abs(fp) : 0.0,
                                std::isfinite(fm) ? std::abs(fm) : 0.0});
  return departure <= kRoundingFloor * seen ? 0.0 : departure;
}

// What the indicator keeps from one row to the next.
struct IndicatorScratch {
  PerturbedPoint pp;
  QuickPoint qp;
  Eigen::VectorXd slope, a, u, z, ga, gb;
  std::vector<double> plus, minus;
};

// nonlinearity of the row (see the top of the file); gf and gz are the gradients of the
// frequency and the damping ratio over the case's variables; `quick`: the row is far enough
// from trouble for the quick evaluation.
double nonlinearity(const MethodContext& x, Workspace& ws, IndicatorScratch& w,
                    const ToleranceCase& c, const Eigen::MatrixXd& L, std::size_t i, std::size_t mi,
                    double f0, const Eigen::VectorXd& gf, const Eigen::VectorXd& gz, bool quick) {
  const auto nt = static_cast<Eigen::Index>(c.tolerances.size());
  w.slope.resize(nt);
  for (Eigen::Index j = 0; j < nt; ++j)
    w.slope(j) = marginal_slope(c.tolerances[static_cast<std::size_t>(j)]);
  w.a.noalias() = L.transpose() * w.slope.cwiseProduct(gf);
  const double s = w.a.norm();
  // The direction: the frequency's gradient, else the damping ratio's (an overdamped mode,
  // whose frequency is flat until critical damping), else the first variable.
  Eigen::VectorXd& u = w.u;
  u = w.a;
  if (!(s > 0)) u.noalias() = L.transpose() * w.slope.cwiseProduct(gz);
  if (!(u.norm() > 0)) u = Eigen::VectorXd::Unit(nt, 0);
  u.normalize();
  w.z.noalias() = L * u;
  apply_marginals(x.parameters, c, w.z, w.plus);
  w.z = -w.z;
  apply_marginals(x.parameters, c, w.z, w.minus);
  if (quick && s > 0 && admissible(x.model, w.plus) && admissible(x.model, w.minus)) {
    const double fp = quick_frequency(x, ws, w.qp, w.plus, i, mi, {}, false);
    const double fm =
        std::isfinite(fp) ? quick_frequency(x, ws, w.qp, w.minus, i, mi, w.plus, true) : fp;
    const double d = std::isfinite(fm) ? departure(f0, s, fp, fm) : detail::kNaN;
    if (d < 0.5 * kNonlinearityLimit * s) return margin(d, s);
  }
  const double d = departure(f0, s, perturbed_frequency(x, ws, w.pp, w.plus, i, mi),
                             perturbed_frequency(x, ws, w.pp, w.minus, i, mi));
  return std::isnan(d) ? kValidityCap : margin(d, s);
}

// The 2-norm condition number of the reduced stiffness, at most 1 / eps.
double condition_number(const Eigen::MatrixXd& K) {
  if (K.size() == 0 || !K.allFinite()) return detail::kNaN;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(K);
  const Eigen::VectorXd& sv = svd.singularValues();
  const double hi = sv(0), lo = sv(sv.size() - 1);
  if (!(hi > 0)) return 1.0 / std::numeric_limits<double>::epsilon();
  return hi / std::max(lo, hi * std::numeric_limits<double>::epsilon());
}

// A natural-frequency or damping-ratio row: both are smooth through critical damping (they come
// from the pair's product and sum), so an overdamped mode has them to first order like any
// other, and only zero natural frequency (the bifurcation, a kink) makes the row doubtful. The
// nonlinearity is the damped frequency's alone (two more analyses per point): left empty here.
MomentRow other_quantity_row(const ToleranceCase& c, double speed, int mode, Quantity q, Status st,
                             double natural, double zeta, const Eigen::VectorXd& gn,
                             const Eigen::VectorXd& gz, const Eigen::MatrixXd& cov, double residual,
                             double cond) {
  const bool has = std::isfinite(natural) && (st == Status::ok || st == Status::overdamped);
  const bool is_natural = q == Quantity::natural_frequency;
  MomentRow row = detail::first_order_row(c, speed, mode, "first_order",
                                          has ? (is_natural ? natural : zeta) : detail::kNaN,
                                          is_natural ? gn : gz, cov, has ? Status::ok : st, zeta);
  row.quantity = q;
  row.residual = residual;
  row.stiffness_condition = cond;
  if (!has || !(row.status == Status::ok || doubtful(row.status))) return row;
  row.damping_ratio = zeta;
  row.bifurcation_margin = margin(natural, propagate(gn, cov));
  row.damping_margin = margin(1.0 - zeta, propagate(gz, cov));
  // first_order_row's spread rule is the damped frequency's: the rule here is the natural
  // frequency's margin alone.
  row.status = first_order_verdict({.natural = row.bifurcation_margin});
  return row;
}

MethodOutput run_first_order(const MethodContext& x, const ToleranceCase& c, const std::any&) {
  const NominalPath& path = x.nominal;
  const Eigen::MatrixXd cov = covariance(c);
  const Eigen::MatrixXd L = correlation_factor(c);
  const auto nt = static_cast<Eigen::Index>(c.tolerances.size());
  Workspace ws;
  IndicatorScratch indicator;
  using Clock = std::chrono::steady_clock;
  Clock::duration indicator_time{};
  Eigen::VectorXd g, gz, gn;
  MethodOutput out;
  out.rows.reserve(x.speeds.size() * x.modes.size() * x.quantities.size());
  for (std::size_t i = 0; i < x.speeds.size(); ++i) {
    const double residual = path.equilibria[i].status == Status::no_equilibrium
                                ? detail::kNaN
                                : path.equilibria[i].scaled_residual;
    const double cond = path.linearisations[i].status == Status::ok
                            ? condition_number(path.linearisations[i].K)
                            : detail::kNaN;
    for (const int mode : x.modes) {
      const auto mi = static_cast<std::size_t>(mode);
      const Sensitivity& sens = path.sensitivities[i];
      g.setZero(nt);
      gz.setZero(nt);
      gn.setZero(nt);
      double natural = detail::kNaN;
      double nominal = detail::kNaN, zeta = detail::kNaN;
      Status st = mode_status(path, i, mi);
      const bool overdamped = st == Status::overdamped;
      if ((st == Status::ok || overdamped) &&
          sens.dfrequency.rows() > static_cast<Eigen::Index>(mi)) {
        nominal = path.modal[i].modes[mi].frequency;
        zeta = path.modal[i].modes[mi].damping_ratio;
        natural = path.modal[i].modes[mi].natural_frequency;
        for (Eigen::Index j = 0; j < nt; ++j) {
          const Eigen::Index col = path.column(c.tolerances[static_cast<std::size_t>(j)].parameter);
          g(j) = sens.dfrequency(static_cast<Eigen::Index>(mi), col);
          gz(j) = sens.ddamping(static_cast<Eigen::Index>(mi), col);
          gn(j) = sens.dnatural(static_cast<Eigen::Index>(mi), col);
        }
      } else if (st == Status::ok) {
        st = sens.status == Status::ok ? Status::failed : sens.status;
      }
      for (const Quantity q : x.quantities) {
        if (q != Quantity::frequency) {
          out.rows.push_back(other_quantity_row(c, x.speeds[i], mode + 1, q, st, natural, zeta, gn,
                                                gz, cov, residual, cond));
          continue;
        }
        MomentRow row;
        if (overdamped && std::isfinite(nominal)) {
          // The damped frequency is 0 in a neighbourhood of an overdamped design: first order
          // gives 0 +- 0, and the validity columns say how far critical damping is.
          row = detail::first_order_row(c, x.speeds[i], mode + 1, "first_order", nominal, g, cov,
                                        Status::ok, zeta);
          row.mean = 0.0;
          row.std = 0.0;
          row.damping_ratio = zeta;
          row.status = Status::overdamped;
        } else {
          row = detail::first_order_row(c, x.speeds[i], mode + 1, "first_order", nominal, g, cov,
                                        st, zeta);
        }
        row.residual = residual;
        row.stiffness_condition = cond;
        if (std::isfinite(nominal)) {
          row.bifurcation_margin = margin(nominal, propagate(g, cov));
          row.damping_margin = margin(1.0 - zeta, propagate(gz, cov));
          const double natural_margin = margin(natural, propagate(gn, cov));
          const bool quick = st == Status::ok && row.status == Status::ok &&
                             std::min({std::abs(row.bifurcation_margin), std::abs(natural_margin),
                                       std::abs(row.damping_margin)}) >= kQuickMargin &&
                             far_from_trouble(x, c, cov, i, mi, indicator.ga, indicator.gb);
          const Clock::time_point t0 = Clock::now();
          row.nonlinearity = nonlinearity(x, ws, indicator, c, L, i, mi, nominal, g, gz, quick);
          indicator_time += Clock::now() - t0;
          // The one rule (moments.hpp) names the row's status where first order is doubtful.
          if (row.status == Status::ok || doubtful(row.status))
            row.status = first_order_verdict({.frequency = row.bifurcation_margin,
                                              .natural = natural_margin,
                                              .damping = row.damping_margin,
                                              .nonlinearity = row.nonlinearity});
        }
        out.rows.push_back(std::move(row));
        if (st == Status::ok) {
          const std::vector<Contribution> parts = contributions(g, cov);
          for (std::size_t j = 0; j < parts.size(); ++j)
            out.contributions.push_back({c.name, x.speeds[i], mode + 1,
                                         x.model.parameters()[c.tolerances[j].parameter].name,
                                         parts[j].sensitivity, parts[j].std_part, parts[j].share});
        }
      }
    }
  }
  out.parts.push_back({"validity", std::chrono::duration<double>(indicator_time).count()});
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
