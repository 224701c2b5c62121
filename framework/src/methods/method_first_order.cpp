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
// below 1e-9 of the frequency (the pipeline's rounding) counts as 0. It costs two equilibria
// and modal analyses per point, the method's part "validity" (timed on its own).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "methods/method_detail.hpp"
#include "spinvar/analysis/linearisation.hpp"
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
  try {
    x.model.check_parameters(p);
  } catch (const std::invalid_argument&) {
    return detail::kNaN;
  }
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

// The slope of the marginal map b_j(z) at z = 0 (monte_carlo.hpp, apply_marginals).
double marginal_slope(const Tolerance& t) {
  return t.distribution == Distribution::normal
             ? standard_deviation(t)
             : 2.0 * t.half_width / std::sqrt(2.0 * std::numbers::pi);
}

// nonlinearity of the row (see the top of the file); gf and gz are the gradients of the
// frequency and the damping ratio over the case's variables.
double nonlinearity(const MethodContext& x, Workspace& ws, PerturbedPoint& pp,
                    const ToleranceCase& c, const Eigen::MatrixXd& L, std::size_t i, std::size_t mi,
                    double f0, const Eigen::VectorXd& gf, const Eigen::VectorXd& gz) {
  const auto nt = static_cast<Eigen::Index>(c.tolerances.size());
  Eigen::VectorXd slope(nt);
  for (Eigen::Index j = 0; j < nt; ++j)
    slope(j) = marginal_slope(c.tolerances[static_cast<std::size_t>(j)]);
  const Eigen::VectorXd a = L.transpose() * slope.cwiseProduct(gf);
  const double s = a.norm();
  // The direction: the frequency's gradient, else the damping ratio's (an overdamped mode,
  // whose frequency is flat until critical damping), else the first variable.
  Eigen::VectorXd u = a;
  if (!(s > 0)) u = L.transpose() * slope.cwiseProduct(gz);
  if (!(u.norm() > 0)) u = Eigen::VectorXd::Unit(nt, 0);
  u.normalize();
  std::vector<double> p;
  apply_marginals(x.parameters, c, L * u, p);
  const double fp = perturbed_frequency(x, ws, pp, p, i, mi);
  apply_marginals(x.parameters, c, -(L * u), p);
  const double fm = perturbed_frequency(x, ws, pp, p, i, mi);
  double departure;
  if (std::isfinite(fp) && std::isfinite(fm)) {
    const double d = 0.5 * (fp - fm), k = fp - 2.0 * f0 + fm;
    departure = std::sqrt((d - s) * (d - s) + 0.5 * k * k);
  } else if (std::isfinite(fp)) {
    departure = std::numbers::sqrt2 * std::abs(fp - f0 - s);
  } else if (std::isfinite(fm)) {
    departure = std::numbers::sqrt2 * std::abs(fm - f0 + s);
  } else {
    return kValidityCap;
  }
  // Below the pipeline's rounding (Newton's tolerances) a departure is no departure.
  const double seen = std::max({std::abs(f0), std::isfinite(fp) ? std::abs(fp) : 0.0,
                                std::isfinite(fm) ? std::abs(fm) : 0.0});
  if (departure <= kRoundingFloor * seen) departure = 0.0;
  return margin(departure, s);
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
  PerturbedPoint pp;
  using Clock = std::chrono::steady_clock;
  Clock::duration indicator_time{};
  MethodOutput out;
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
      Eigen::VectorXd g = Eigen::VectorXd::Zero(nt), gz = Eigen::VectorXd::Zero(nt),
                      gn = Eigen::VectorXd::Zero(nt);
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
          const Clock::time_point t0 = Clock::now();
          row.nonlinearity = nonlinearity(x, ws, pp, c, L, i, mi, nominal, g, gz);
          indicator_time += Clock::now() - t0;
          row.bifurcation_margin = margin(nominal, propagate(g, cov));
          row.damping_margin = margin(1.0 - zeta, propagate(gz, cov));
          // The one rule (moments.hpp) names the row's status where first order is doubtful.
          if (row.status == Status::ok || doubtful(row.status))
            row.status = first_order_verdict({.frequency = row.bifurcation_margin,
                                              .natural = margin(natural, propagate(gn, cov)),
                                              .damping = row.damping_margin,
                                              .nonlinearity = row.nonlinearity});
        }
        out.rows.push_back(row);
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
