#include "spinvar/analysis/equilibrium.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>

#include "analysis/newton.hpp"
#include "analysis/stability.hpp"
#include "spinvar/analysis/linear_system.hpp"
#include "spinvar/common/contract.hpp"

namespace spinvar {
namespace {

using detail::check_stability;
using detail::Directions;
using detail::Newton;
using detail::NewtonScratch;
using detail::scaled_residual;
using detail::StabilityCheck;
using detail::StabilityScratch;

// The starting multipliers' least squares.
struct MultiplierScratch {
  Tangent t;
  Eigen::VectorXd zero, AF;
  Eigen::MatrixXd AAt;
  Eigen::LDLT<Eigen::MatrixXd> ldlt;
};

// The branch search's, which runs once a sample where the equilibrium loses stability (and
// where Newton does not converge from the plugin's start).
struct BranchScratch {
  Newton first, nw;
  Eigen::VectorXd lambda0, base, base_lambda, start;
  Directions directions;
  // The first unstable equilibrium the search reached that is not its base, and its unstable
  // directions: where two modes lose stability together, one step off reaches a partly bent
  // equilibrium, and a second step off it the stable one.
  bool have_second = false;
  Eigen::VectorXd second, second_lambda;
  Directions second_directions;
  Tangent t;
  Reduction red;
  std::shared_ptr<const Spectrum> spectrum;
  Equilibrium best, e, found;
};

struct EquilibriumScratch {
  BranchScratch branch;
  NewtonScratch newton;
  StabilityScratch stability;
  MultiplierScratch multipliers;
  Newton first;            // the first Newton solve of solve_equilibrium
  Eigen::VectorXd lambda;  // its starting multipliers
};

// The equilibrium at Newton's converged point, into `e` (its buffers reused).
void finish(const Model& model, Workspace& ws, std::span<const double> p, double speed,
            const Newton& nw, const EquilibriumOptions& opt, StabilityCheck& sc, Equilibrium& e) {
  e.switched_branch = false;
  e.q = nw.q;
  e.multipliers = nw.lambda;
  e.iterations = nw.iterations;
  if (opt.reduced_tangent) {
    evaluate_reduced_tangent(model, ws, p, speed, e.q, e.multipliers, model.preferred_independent(),
                             e.tangent, e.reduction);
  } else {
    evaluate_tangent(model, ws, p, speed, e.q, e.multipliers, true, e.tangent);
    e.tangent.CR.resize(0, 0);
    e.tangent.MR.resize(0, 0);
  }
  e.residual = std::max(e.tangent.F.lpNorm<Eigen::Infinity>(),
                        e.tangent.Phi.size() ? e.tangent.Phi.lpNorm<Eigen::Infinity>() : 0.0);
  e.scaled_residual = scaled_residual(e.tangent.F, e.tangent.Phi, e.tangent.K, e.q);
  if (!opt.reduced_tangent)
    reduce(e.tangent.A, model.coordinates(), model.preferred_independent(), e.reduction,
           ws.reduction);
  sc = check_stability(e.tangent, e.reduction, opt.stability_tolerance,
                       ws.equilibrium.get<EquilibriumScratch>().stability, e.spectrum);
  e.min_stiffness = sc.min_stiffness;
  e.stable = sc.stable;
  e.status = !e.reduction.valid ? Status::failed : sc.stable ? Status::ok : Status::unstable;
}

Equilibrium finish(const Model& model, Workspace& ws, std::span<const double> p, double speed,
                   const Newton& nw, const EquilibriumOptions& opt, StabilityCheck& sc) {
  Equilibrium e;
  finish(model, ws, p, speed, nw, opt, sc, e);
  return e;
}

// Newton closing in on a pose where the cut joints' constraint gradients become dependent (a
// dead centre: two links in line with the arms they drive) stalls there, because the bordered
// system turns singular. Told apart from a plain failure by its last iterate: A of deficient
// rank and the forces in balance on the scale Newton's own convergence test uses, loosened to
// the square root of its tolerance for the slow, linear convergence to a singular root. Marks
// `e` singular_configuration at that pose.
void mark_dead_centre(const Model& model, Workspace& ws, std::span<const double> p, double speed,
                      const Newton& nw, const EquilibriumOptions& opt, Equilibrium& e) {
  constexpr double kRank = 1e-6;  // relative smallest singular value of A
  if (model.topology().constraints == 0 ||
      nw.q.size() != static_cast<Eigen::Index>(model.coordinates()))
    return;
  Tangent t;
  evaluate_tangent(model, ws, p, speed, nw.q, nw.lambda, true, t);
  if (!t.A.allFinite() || !t.F.allFinite() || !t.K.allFinite() || t.A.rows() == 0) return;
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(t.A).singularValues();
  if (!(sv(0) > 0) || sv(sv.size() - 1) > kRank * sv(0)) return;
  const double scaled = scaled_residual(t.F, t.Phi, t.K, nw.q);
  if (!(scaled <= std::sqrt(opt.residual_tolerance))) return;
  e.status = Status::singular_configuration;
  e.q = nw.q;
  e.multipliers = nw.lambda;
  e.scaled_residual = scaled;
  e.residual = std::max(t.F.lpNorm<Eigen::Infinity>(), t.Phi.lpNorm<Eigen::Infinity>());
  e.tangent = std::move(t);
}

// Least squares at q with zero multipliers, into `lambda`.
void start_multipliers(const Model& model, Workspace& ws, std::span<const double> p, double speed,
                       const Eigen::VectorXd& q, Eigen::VectorXd& lambda) {
  const auto m = static_cast<Eigen::Index>(model.topology().constraints);
  if (m == 0) {
    lambda.resize(0);
    return;
  }
  MultiplierScratch& s = ws.equilibrium.get<EquilibriumScratch>().multipliers;
  s.zero.setZero(m);
  evaluate_tangent(model, ws, p, speed, q, s.zero, false, s.t);
  s.AAt.noalias() = s.t.A * s.t.A.transpose();
  s.AF.noalias() = s.t.A * s.t.F;
  s.ldlt.compute(s.AAt);
  lambda = s.ldlt.solve(s.AF);
}

Eigen::VectorXd start_multipliers(const Model& model, Workspace& ws, std::span<const double> p,
                                  double speed, const Eigen::VectorXd& q) {
  Eigen::VectorXd lambda;
  start_multipliers(model, ws, p, speed, q, lambda);
  return lambda;
}

// Steps off b.base along each of b.directions by each of opt.branch_steps, both ways, and moves
// the first stable equilibrium found into `out`: of those found from +-step along a direction,
// the one on the positive side of the direction, whichever side Newton started from. Keeps the
// first unstable one that is not the base (when none was kept yet) for a second search.
// `skip_base`: an equilibrium Newton lands back on at the base does not count.
bool branch_search(const Model& model, Workspace& ws, std::span<const double> p, double speed,
                   const EquilibriumOptions& opt, bool skip_base, EquilibriumScratch& scratch,
                   Equilibrium& out) {
  BranchScratch& b = scratch.branch;
  for (std::size_t i = 0; i < b.directions.count; ++i) {
    const Eigen::VectorXd& dir = b.directions.v[i];
    for (double step : opt.branch_steps) {
      bool have = false;
      for (double sign : {1.0, -1.0}) {
        b.start = b.base + sign * step * dir;
        detail::newton(model, ws, scratch.newton, p, speed, b.start, b.base_lambda, opt, nullptr,
                       b.nw);
        if (!b.nw.converged) continue;
        if (skip_base && (b.nw.q - b.base).lpNorm<Eigen::Infinity>() <= 1e-8) continue;
        StabilityCheck sc2;
        finish(model, ws, p, speed, b.nw, opt, sc2, b.e);
        if (!b.e.stable) {
          if (!b.have_second && b.e.status == Status::unstable) {
            b.have_second = true;
            b.second = b.e.q;
            b.second_lambda = b.e.multipliers;
            b.second_directions.assign(scratch.stability.directions);
          }
          continue;
        }
        const bool positive = (b.e.q - b.base).dot(dir) > 0.0;
        if (!have || positive) {
          std::swap(b.found, b.e);
          have = true;
        }
        if (positive) break;
      }
      if (have) {
        b.found.switched_branch = true;
        std::swap(out, b.found);
        return true;
      }
    }
  }
  return false;
}

}  // namespace

void solve_equilibrium(const Model& model, Workspace& ws, std::span<const double> p, double speed,
                       const Eigen::VectorXd& guess, const EquilibriumOptions& opt,
                       const Tangent* chord, const Eigen::VectorXd* multipliers, Equilibrium& out) {
  SPINVAR_THROW_UNLESS(p.size() == model.parameters().size(), "one value per model parameter");
  SPINVAR_THROW_UNLESS(static_cast<std::size_t>(guess.size()) == model.coordinates(),
                       "a starting guess with one value per coordinate");
  EquilibriumScratch& scratch = ws.equilibrium.get<EquilibriumScratch>();
  if (multipliers && multipliers->size() == model.topology().constraints)
    scratch.lambda = *multipliers;
  else
    start_multipliers(model, ws, p, speed, guess, scratch.lambda);
  detail::newton(model, ws, scratch.newton, p, speed, guess, scratch.lambda, opt, chord,
                 scratch.first);
  StabilityCheck sc;
  if (scratch.first.converged) {
    finish(model, ws, p, speed, scratch.first, opt, sc, out);
    if (out.stable) return;
  }
  // No stable equilibrium yet. The branch search's Newton solves and stability checks reuse
  // the scratch above, so it works on its own copies.
  BranchScratch& b = scratch.branch;
  const Newton& first = b.first;
  b.first = scratch.first;
  b.lambda0 = scratch.lambda;
  b.have_second = false;
  if (first.converged) {
    std::swap(b.best, out);  // the unstable equilibrium, returned if no stable one is found
    b.base = b.best.q;
    b.base_lambda = b.best.multipliers;
    b.directions.assign(scratch.stability.directions);
  } else {
    b.base = guess;
    b.base_lambda = b.lambda0;
    b.directions.count = 0;
    evaluate_tangent(model, ws, p, speed, guess, b.lambda0, true, b.t);
    if (b.t.K.allFinite() && b.t.M.allFinite()) {
      reduce(b.t.A, model.coordinates(), model.preferred_independent(), b.red, ws.reduction);
      check_stability(b.t, b.red, opt.stability_tolerance, scratch.stability, b.spectrum);
      b.directions.assign(scratch.stability.directions);
    }
  }
  auto found = [&](bool skip_base) {
    if (!branch_search(model, ws, p, speed, opt, skip_base, scratch, out)) return false;
    out.iterations += first.iterations;
    return true;
  };
  if (found(first.converged)) return;
  // Where two modes lost stability together the stable branch may leave along a combination of
  // them: the sum and the difference of the first two directions.
  if (b.directions.count >= 2) {
    const Eigen::VectorXd d0 = b.directions.v[0], d1 = b.directions.v[1];
    b.directions.count = 0;
    b.directions.add() = (d0 + d1).normalized();
    b.directions.add() = (d0 - d1).normalized();
    if (found(first.converged)) return;
  }
  if (b.have_second) {
    b.base = b.second;
    b.base_lambda = b.second_lambda;
    b.directions.assign(b.second_directions);
    if (found(true)) return;
  }
  if (first.converged) {
    std::swap(out, b.best);
    return;
  }
  // No equilibrium: a new one, as from the start.
  Equilibrium none;
  none.q = guess;
  none.multipliers = b.lambda0;
  none.status = Status::no_equilibrium;
  none.iterations = first.iterations;
  mark_dead_centre(model, ws, p, speed, first, opt, none);
  out = std::move(none);
}

Equilibrium solve_equilibrium(const Model& model, Workspace& ws, std::span<const double> p,
                              double speed, const Eigen::VectorXd& guess,
                              const EquilibriumOptions& opt, const Tangent* chord,
                              const Eigen::VectorXd* multipliers) {
  Equilibrium out;
  solve_equilibrium(model, ws, p, speed, guess, opt, chord, multipliers, out);
  return out;
}

Continuation::Continuation(const Model& model, Workspace& ws, std::span<const double> params,
                           const EquilibriumOptions& opt, ContinuationState* state)
    : model_(model), ws_(ws), params_(params), opt_(opt), s_(state ? *state : own_) {
  s_.start.resize(static_cast<Eigen::Index>(model.coordinates()));
  model.initial_coordinates(params, std::span<double>(s_.start.data(), s_.start.size()));
}

const Equilibrium& Continuation::trial(double speed, const EquilibriumOptions* options) {
  const EquilibriumOptions& opt = options ? *options : opt_;
  Eigen::VectorXd& guess = s_.guess;
  guess = s_.start;
  const Equilibrium* prev = count_ >= 1 && s_.last.status == Status::ok ? &s_.last : nullptr;
  if (prev) guess = prev->q;
  // Secant predictor, but not across a branch switch. (A quadratic one through three
  // equilibria saved 0.2-0.6 Newton iterations a point but moved the converged equilibria within
  // Newton's tolerance: near the bifurcation the frequencies by up to 3e-12 relative.)
  if (prev && count_ >= 2 && s_.before.status == Status::ok && !prev->switched_branch) {
    const double h0 = last_speed_ - before_speed_;
    if (h0 != 0.0) guess += (prev->q - s_.before.q) * ((speed - last_speed_) / h0);
  }
  const Tangent* chord = prev ? &prev->tangent : nullptr;
  const Eigen::VectorXd* lambda = prev ? &prev->multipliers : nullptr;
  Equilibrium& e = s_.trial;
  solve_equilibrium(model_, ws_, params_, speed, guess, opt, chord, lambda, e);
  if (e.status != Status::ok && prev && guess != prev->q) {
    Equilibrium& again = s_.retry;
    solve_equilibrium(model_, ws_, params_, speed, prev->q, opt, chord, lambda, again);
    if (again.status == Status::ok || e.status == Status::no_equilibrium) std::swap(e, again);
  }
  if (e.status == Status::unstable && prev && speed > last_speed_ && opt.look_ahead > 0.0 &&
      !opt.branch_steps.empty())
    look_ahead(speed, opt, *prev);
  trial_speed_ = speed;
  return e;
}

bool Continuation::look_ahead(double speed, const EquilibriumOptions& opt,
                              const Equilibrium& prev) {
  Equilibrium& a = s_.ahead;
  const double far = speed * (1.0 + opt.look_ahead);
  solve_equilibrium(model_, ws_, params_, far, prev.q, opt, nullptr, &prev.multipliers, a);
  if (a.status != Status::ok) return false;
  // Back along that branch without the search (which could leave it), in steps halved where a
  // coordinate moves too far or the branch is lost: its amplitude grows like the root of the
  // distance from the bifurcation, steeply near it.
  if (!s_.walk_options) s_.walk_options.emplace();
  EquilibriumOptions& walk = *s_.walk_options;
  walk = opt;
  walk.branch_steps.clear();
  double at = far, h = far - speed;
  const double smallest = 1e-9 * (1.0 + speed);
  for (int solves = 0; at > speed && solves < 200; ++solves) {
    const double to = at - h < speed + 0.1 * h ? speed : at - h;
    solve_equilibrium(model_, ws_, params_, to, a.q, walk, &a.tangent, &a.multipliers, s_.walk);
    if (s_.walk.status != Status::ok ||
        (s_.walk.q - a.q).lpNorm<Eigen::Infinity>() > opt.max_coordinate_move) {
      if (h <= smallest) return false;
      h *= 0.5;
      continue;
    }
    s_.walk.iterations += a.iterations;
    std::swap(a, s_.walk);
    at = to;
    h *= 2.0;
  }
  if (at > speed) return false;
  a.switched_branch = true;
  std::swap(s_.trial, a);
  return true;
}

void Continuation::accept() {
  // The equilibrium two steps back is no longer needed: its buffers serve the next trial.
  std::swap(s_.before, s_.last);
  std::swap(s_.last, s_.trial);
  before_speed_ = last_speed_;
  last_speed_ = trial_speed_;
  ++count_;
}

const Equilibrium& Continuation::next(double speed) {
  trial(speed);
  accept();
  return s_.last;
}

std::vector<Equilibrium> follow_equilibrium(const Model& model, Workspace& ws,
                                            std::span<const double> p,
                                            std::span<const double> speeds,
                                            const EquilibriumOptions& opt) {
  std::vector<Equilibrium> path;
  path.reserve(speeds.size());
  Continuation c(model, ws, p, opt);
  for (double s : speeds) path.push_back(c.next(s));
  return path;
}

double find_critical_speed(const Model& model, Workspace& ws, std::span<const double> p, double lo,
                           double hi, const Eigen::VectorXd& guess, double tolerance) {
  // Along the branch that continues from `guess` without switching: Newton only.
  EquilibriumOptions opt;
  auto stiffness = [&](double speed, Eigen::VectorXd& q) {
    const Eigen::VectorXd lambda = start_multipliers(model, ws, p, speed, q);
    const Newton nw = detail::newton(model, ws, ws.equilibrium.get<EquilibriumScratch>().newton, p,
                                     speed, q, lambda, opt);
    if (!nw.converged) return std::numeric_limits<double>::quiet_NaN();
    q = nw.q;
    StabilityCheck sc;
    finish(model, ws, p, speed, nw, opt, sc);
    return sc.min_stiffness;
  };
  Eigen::VectorXd qlo = guess, qhi = guess;
  const double flo = stiffness(lo, qlo);
  const double fhi = stiffness(hi, qhi);
  if (!(flo * fhi < 0.0)) return -1.0;
  const double sign_lo = flo > 0 ? 1.0 : -1.0;
  while (hi - lo > tolerance * (1.0 + hi)) {
    const double mid = 0.5 * (lo + hi);
    Eigen::VectorXd qm = qlo;
    const double fm = stiffness(mid, qm);
    if (std::isnan(fm)) return -1.0;
    if (fm * sign_lo > 0) {
      lo = mid;
      qlo = qm;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

}  // namespace spinvar
