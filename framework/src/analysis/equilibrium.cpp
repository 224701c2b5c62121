#include "spinvar/analysis/equilibrium.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>

#include "kernel/dense_inplace.hpp"
#include "spinvar/analysis/linear_system.hpp"
#include "spinvar/common/contract.hpp"

namespace spinvar {
namespace {

struct Newton {
  bool converged = false;
  int iterations = 0;
  Eigen::VectorXd q, lambda;
};

// Scale-aware merit: constraint violations weighted by the stiffness so that both parts of the
// bordered system count alike.
double merit(const Eigen::VectorXd& F, const Eigen::VectorXd& Phi, double w) {
  return 0.5 * (F.squaredNorm() + w * w * Phi.squaredNorm());
}

// The residual on its own scale (Equilibrium::scaled_residual): the forces against the stiffness
// times the coordinates' size, the constraint violation against the coordinates' size.
double scaled_residual(const Eigen::VectorXd& F, const Eigen::VectorXd& Phi,
                       const Eigen::MatrixXd& K, const Eigen::VectorXd& q) {
  const double size = 1.0 + (q.size() ? q.lpNorm<Eigen::Infinity>() : 0.0);
  const double kinf = K.size() ? K.cwiseAbs().rowwise().sum().maxCoeff() : 0.0;
  const double f = F.size() ? F.lpNorm<Eigen::Infinity>() : 0.0;
  const double c = Phi.size() ? Phi.lpNorm<Eigen::Infinity>() : 0.0;
  return std::max(f / (kinf * size + std::numeric_limits<double>::min()), c / size);
}

// Newton on H(q, lambda) = 0, Phi(q) = 0 (eqs. 10 and 16) with a backtracking line search and
// a Levenberg-Marquardt fallback. `chord` (the tangent at a nearby point) is used first, so
// that an iteration costs one residual instead of an autodiff pass, until the iterations stop
// contracting; then exact Newton.
// Newton's buffers, kept in the thread's workspace so that an iteration allocates nothing once
// they have their sizes. No value survives from one solve to the next.
struct NewtonScratch {
  Tangent t;
  Eigen::VectorXd Ftry, Phitry, step, qt, lt, rhs, c;
  BorderedSystem lu;
  // The Levenberg-Marquardt fallback's.
  Eigen::MatrixXd KtK, H;
  Eigen::VectorXd g, lm_step, none;
  Eigen::LDLT<Eigen::MatrixXd> ldlt;
};

// Unstable directions: the first `count` of `v`, whose buffers are kept.
struct Directions {
  std::vector<Eigen::VectorXd> v;
  std::size_t count = 0;
  Eigen::VectorXd& add() {
    if (count == v.size()) v.emplace_back();
    return v[count++];
  }
  void assign(const Directions& o) {
    count = 0;
    for (std::size_t i = 0; i < o.count; ++i) add() = o.v[i];
  }
};

// The stability check's matrices and decompositions.
struct StabilityScratch {
  Directions directions;  // the last check's
  Linearisation lin;
  Eigen::MatrixXd work, Ks, A, X;
  detail::GeneralizedSymmetricEigen symmetric;
  Eigen::EigenSolver<Eigen::MatrixXd> general;
  Eigen::PartialPivLU<Eigen::MatrixXd> lu;
};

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

// Into `out` (its q and lambda buffers reused). An iterate that turns non-finite leaves q and
// lambda empty.
void newton(const Model& model, Workspace& ws, std::span<const double> p, double speed,
            const Eigen::VectorXd& q0, const Eigen::VectorXd& lambda0,
            const EquilibriumOptions& opt, const Tangent* chord, Newton& out) {
  out.converged = false;
  out.iterations = 0;
  NewtonScratch& scratch = ws.equilibrium.get<EquilibriumScratch>().newton;
  Tangent& t = scratch.t;
  Eigen::VectorXd &Ftry = scratch.Ftry, &Phitry = scratch.Phitry;
  Eigen::VectorXd &q = out.q, &lambda = out.lambda;
  q = q0;
  const auto n = q.size();
  const auto m = static_cast<Eigen::Index>(model.topology().constraints);
  if (lambda0.size() != m)
    lambda.setZero(m);
  else
    lambda = lambda0;
  auto fail = [&] {
    q.resize(0);
    lambda.resize(0);
  };
  bool exact = chord == nullptr || chord->K.rows() != n || chord->A.rows() != m;
  BorderedSystem& lu = scratch.lu;
  lu.reset();
  double w = 1.0;
  const Eigen::MatrixXd* stiffness = exact ? &t.K : &chord->K;  // for the residual's scale
  if (!exact) {
    lu.compute(*chord);
    w = lu.scale();
    exact = !lu.invertible();
  }
  auto trial = [&](const Eigen::VectorXd& qt, const Eigen::VectorXd& lt) {
    if (m > 0)
      evaluate_residual(model, ws, p, speed, qt, lt, Ftry, Phitry);
    else
      evaluate_residual(model, ws, p, speed, qt, lt, Ftry);
    return Ftry.allFinite() && Phitry.allFinite() ? merit(Ftry, Phitry, w)
                                                  : std::numeric_limits<double>::infinity();
  };
  Phitry.resize(m);
  // Ftry and Phitry hold the residual at q when the last trial was accepted: a chord iteration
  // takes it instead of evaluating it again (one residual pass an iteration, not two).
  bool at_trial = false;
  for (int it = 0; it < opt.max_iterations; ++it) {
    out.iterations = it + 1;
    if (!exact && at_trial) {
      t.F.swap(Ftry);
      t.Phi.swap(Phitry);
    } else if (exact) {
      evaluate_tangent(model, ws, p, speed, q, lambda, false, t);
      if (!t.K.allFinite() || !t.A.allFinite()) return fail();
      stiffness = &t.K;
      lu.compute(t);
      w = lu.scale();
    } else {
      if (m > 0) {
        evaluate_residual(model, ws, p, speed, q, lambda, t.F, t.Phi);
      } else {
        evaluate_residual(model, ws, p, speed, q, lambda, t.F);
        t.Phi.resize(0);
      }
    }
    if (!t.F.allFinite() || !t.Phi.allFinite()) return fail();
    const double phi = merit(t.F, t.Phi, w);
    if (phi == 0.0) {
      out.converged = true;
      break;
    }
    // Kept at its size between iterations (no reallocation); `have_step` says it holds one.
    Eigen::VectorXd& step = scratch.step;
    const bool have_step = lu.invertible();
    if (have_step) lu.solve_into(t.F, t.Phi, scratch.rhs, scratch.c, step);
    bool accepted = false;
    at_trial = false;
    double taken = 0.0;
    if (have_step && step.size() == n + m && step.allFinite()) {
      const double big = step.head(n).lpNorm<Eigen::Infinity>();
      if (big > opt.max_step) step *= opt.max_step / big;
      Eigen::VectorXd &qt = scratch.qt, &lt = scratch.lt;
      for (double alpha = 1.0; alpha >= opt.min_step_fraction; alpha *= 0.5) {
        qt = q + alpha * step.head(n);
        lt = lambda + alpha * step.tail(m);
        const double mt = trial(qt, lt);
        if (mt <= (1.0 - opt.armijo * alpha) * phi) {
          taken = alpha * step.head(n).lpNorm<Eigen::Infinity>();
          if (!exact && (alpha < 1.0 || mt > opt.chord_contraction * phi)) exact = true;
          q = qt;
          lambda = lt;
          accepted = at_trial = true;
          break;
        }
      }
    }
    if (!accepted && !exact) {
      exact = true;
      continue;
    }
    if (!accepted && m == 0) {
      // Levenberg-Marquardt fallback where Newton is singular or does not descend.
      Eigen::MatrixXd &KtK = scratch.KtK, &H = scratch.H;
      Eigen::VectorXd &g = scratch.g, &s = scratch.lm_step, &qt = scratch.qt;
      KtK.noalias() = t.K.transpose() * t.K;
      g.noalias() = t.K.transpose() * t.F;
      double mu = opt.lm_damping * (KtK.diagonal().maxCoeff() + 1e-300);
      for (int k = 0; k < opt.lm_tries && !accepted; ++k, mu *= opt.lm_growth) {
        H = KtK + mu * Eigen::MatrixXd::Identity(n, n);
        scratch.ldlt.compute(H);
        s = scratch.ldlt.solve(g);
        const double big = s.lpNorm<Eigen::Infinity>();
        if (!(big < std::numeric_limits<double>::infinity())) continue;
        if (big > opt.max_step) s *= opt.max_step / big;
        qt = q + s;
        if (trial(qt, lambda) < phi) {
          taken = s.lpNorm<Eigen::Infinity>();
          q += s;
          accepted = true;
        }
      }
    }
    if (!accepted) {
      // No decrease possible: converged if already at roundoff (step and residual), else stuck.
      out.converged = have_step && step.size() == n + m &&
                      step.head(n).lpNorm<Eigen::Infinity>() <=
                          opt.step_tolerance * (1.0 + q.lpNorm<Eigen::Infinity>()) &&
                      scaled_residual(t.F, t.Phi, *stiffness, q) <= opt.residual_tolerance;
      break;
    }
    // Ftry and Phitry hold the residual at the accepted point.
    if (taken <= opt.step_tolerance * (1.0 + q.lpNorm<Eigen::Infinity>()) &&
        scaled_residual(Ftry, m > 0 ? Phitry : scratch.none, *stiffness, q) <=
            opt.residual_tolerance) {
      out.converged = true;
      break;
    }
  }
}

Newton newton(const Model& model, Workspace& ws, std::span<const double> p, double speed,
              const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
              const EquilibriumOptions& opt, const Tangent* chord = nullptr) {
  Newton out;
  newton(model, ws, p, speed, q, lambda, opt, chord, out);
  return out;
}

// Stability of the linearised motion on the independent coordinates, and the stiffness
// eigen-pairs for branch switching (mapped back to all coordinates).
struct StabilityCheck {
  bool stable = false;
  double min_stiffness = 0.0;
};

// `spectrum`'s own object if nothing else shares it (the equilibrium Continuation recycles), so
// that its buffers are reused; else a new one. It was made non-const (make_shared<Spectrum>).
Spectrum& writable(std::shared_ptr<const Spectrum>& spectrum) {
  if (spectrum && spectrum.use_count() == 1) return const_cast<Spectrum&>(*spectrum);
  auto fresh = std::make_shared<Spectrum>();
  Spectrum& s = *fresh;
  spectrum = std::move(fresh);
  return s;
}

// Sets `spectrum` to what the modal analysis can reuse, or null, and w.directions.
StabilityCheck check_stability(const Tangent& full, const Reduction& red, double tol,
                               StabilityScratch& w, std::shared_ptr<const Spectrum>& spectrum) {
  StabilityCheck s;
  w.directions.count = 0;
  if (!red.valid) {
    spectrum.reset();
    return s;
  }
  const Eigen::MatrixXd& R = red.R;
  // The matrices linearise() will give the modal analysis, so that it can reuse the
  // decompositions made here.
  Linearisation& lin = w.lin;
  reduce_tangent(full, R, lin, w.work);
  if (lin.status != Status::ok) {
    spectrum.reset();
    return s;
  }
  const Eigen::MatrixXd &K = lin.K, &M = lin.M, &C = lin.C;
  w.Ks = 0.5 * (K + K.transpose());
  detail::GeneralizedSymmetricEigen& es = w.symmetric;
  es.compute(w.Ks, M);
  if (es.info() != Eigen::Success) {
    spectrum.reset();
    return s;
  }
  const Eigen::VectorXd& mu = es.eigenvalues();
  const double scale = mu.cwiseAbs().maxCoeff() + std::numeric_limits<double>::min();
  s.min_stiffness = mu.minCoeff();
  for (Eigen::Index i = 0; i < mu.size(); ++i) {
    if (mu(i) >= -tol * scale) continue;
    Eigen::VectorXd& v = w.directions.add();
    v.noalias() = R * es.eigenvectors().col(i);
    v /= v.lpNorm<Eigen::Infinity>();
    for (Eigen::Index k = 0; k < v.size(); ++k)
      if (std::abs(v(k)) > 1e-6) {
        if (v(k) < 0) v = -v;
        break;
      }
  }
  // Each field is set or emptied, as in a new one.
  Spectrum& sp = writable(spectrum);
  sp.K = K;
  sp.C = C;
  sp.M = M;
  sp.symmetric = false;
  const bool conservative = C.squaredNorm() <= 1e-24 * K.norm() * M.norm() &&
                            (K - K.transpose()).norm() <= 1e-10 * (K.norm() + 1e-300);
  if (conservative) {
    s.stable = w.directions.count == 0;
    sp.first_order.resize(0);
    // The modal analysis's symmetric-definite path solves (lin.K, lin.M): the same as (Ks, M)
    // only where linearise symmetrised K (0.5 (K + K^T) of a symmetric K is K exactly).
    if (!lin.damped && lin.symmetric) {
      sp.symmetric = true;
      sp.values = mu;
      sp.vectors = es.eigenvectors();
    } else {
      sp.values.resize(0);
      sp.vectors.resize(0, 0);
    }
    return s;
  }
  sp.values.resize(0);
  sp.vectors.resize(0, 0);
  // Damping or gyroscopic terms: judge by the eigenvalues of the first-order form.
  first_order_matrix(lin, w.A, w.lu, w.X);
  w.general.compute(w.A, false);
  if (w.general.info() != Eigen::Success) {
    spectrum.reset();
    return s;
  }
  sp.first_order = w.general.eigenvalues();
  const double lscale = 1.0 + sp.first_order.cwiseAbs().maxCoeff();
  s.stable = sp.first_order.real().maxCoeff() <= tol * 1e2 * lscale;
  return s;
}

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

}  // namespace

void EquilibriumOptions::validate() const {
  constexpr std::string_view o = "EquilibriumOptions";
  detail::check_option(max_iterations >= 1, o, "max_iterations", max_iterations, "must be >= 1");
  detail::check_option(step_tolerance > 0.0, o, "step_tolerance", step_tolerance, "must be > 0");
  detail::check_option(residual_tolerance > 0.0, o, "residual_tolerance", residual_tolerance,
                       "must be > 0");
  detail::check_option(max_step > 0.0, o, "max_step", max_step, "must be > 0");
  detail::check_option(stability_tolerance >= 0.0, o, "stability_tolerance", stability_tolerance,
                       "must be >= 0");
  for (std::size_t i = 0; i < branch_steps.size(); ++i)
    detail::check_option(branch_steps[i] > 0.0, o, "branch_steps[" + std::to_string(i) + "]",
                         branch_steps[i], "must be > 0");
  detail::check_option(min_step_fraction > 0.0 && min_step_fraction <= 1.0, o, "min_step_fraction",
                       min_step_fraction, "must be in (0, 1]");
  detail::check_option(armijo >= 0.0 && armijo < 1.0, o, "armijo", armijo, "must be in [0, 1)");
  detail::check_option(chord_contraction > 0.0 && chord_contraction < 1.0, o, "chord_contraction",
                       chord_contraction, "must be in (0, 1)");
  detail::check_option(lm_damping > 0.0, o, "lm_damping", lm_damping, "must be > 0");
  detail::check_option(lm_growth > 1.0, o, "lm_growth", lm_growth, "must be > 1");
  detail::check_option(lm_tries >= 0, o, "lm_tries", lm_tries, "must be >= 0");
}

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
  newton(model, ws, p, speed, guess, scratch.lambda, opt, chord, scratch.first);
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
  // Of the stable equilibria found from +-step along a direction, the one on the positive side
  // of the direction wins, whichever side Newton started from.
  for (std::size_t i = 0; i < b.directions.count; ++i) {
    const Eigen::VectorXd& dir = b.directions.v[i];
    for (double step : opt.branch_steps) {
      bool have = false;
      for (double sign : {1.0, -1.0}) {
        b.start = b.base + sign * step * dir;
        newton(model, ws, p, speed, b.start, b.base_lambda, opt, nullptr, b.nw);
        if (!b.nw.converged) continue;
        if (first.converged && (b.nw.q - b.base).lpNorm<Eigen::Infinity>() <= 1e-8) continue;
        StabilityCheck sc2;
        finish(model, ws, p, speed, b.nw, opt, sc2, b.e);
        if (!b.e.stable) continue;
        const bool positive = (b.e.q - b.base).dot(dir) > 0.0;
        if (!have || positive) {
          std::swap(b.found, b.e);
          have = true;
        }
        if (positive) break;
      }
      if (have) {
        b.found.switched_branch = true;
        b.found.iterations += first.iterations;
        std::swap(out, b.found);
        return;
      }
    }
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

const Equilibrium& Continuation::next(double speed) {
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
  // Into the equilibrium two speeds back, no longer needed: its buffers are reused.
  Equilibrium& e = s_.before;
  solve_equilibrium(model_, ws_, params_, speed, guess, opt_, chord, lambda, e);
  if (e.status != Status::ok && prev && guess != prev->q) {
    Equilibrium again =
        solve_equilibrium(model_, ws_, params_, speed, prev->q, opt_, chord, lambda);
    if (again.status == Status::ok || e.status == Status::no_equilibrium) e = std::move(again);
  }
  std::swap(s_.last, s_.before);
  before_speed_ = last_speed_;
  last_speed_ = speed;
  ++count_;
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

Equilibrium equilibrium_at(const Model& model, Workspace& ws, std::span<const double> p,
                           double speed, const EquilibriumOptions& opt, double step) {
  const auto steps = static_cast<int>(std::clamp(std::ceil(speed / step) + 1.0, 2.0, 2001.0));
  std::vector<double> speeds(static_cast<std::size_t>(steps));
  for (int i = 0; i < steps; ++i) speeds[static_cast<std::size_t>(i)] = speed * i / (steps - 1);
  Continuation c(model, ws, p, opt);
  for (std::size_t i = 0; i + 1 < speeds.size(); ++i) c.next(speeds[i]);
  return c.next(speeds.back());
}

double find_critical_speed(const Model& model, Workspace& ws, std::span<const double> p, double lo,
                           double hi, const Eigen::VectorXd& guess, double tolerance) {
  // Along the branch that continues from `guess` without switching: Newton only.
  EquilibriumOptions opt;
  auto stiffness = [&](double speed, Eigen::VectorXd& q) {
    const Eigen::VectorXd lambda = start_multipliers(model, ws, p, speed, q);
    const Newton nw = newton(model, ws, p, speed, q, lambda, opt);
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
