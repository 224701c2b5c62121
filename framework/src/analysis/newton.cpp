#include "analysis/newton.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "spinvar/common/contract.hpp"

namespace spinvar::detail {
namespace {

// Scale-aware merit: constraint violations weighted by the stiffness so that both parts of the
// bordered system count alike.
double merit(const Eigen::VectorXd& F, const Eigen::VectorXd& Phi, double w) {
  return 0.5 * (F.squaredNorm() + w * w * Phi.squaredNorm());
}

}  // namespace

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

void newton(const Model& model, Workspace& ws, NewtonScratch& scratch, std::span<const double> p,
            double speed, const Eigen::VectorXd& q0, const Eigen::VectorXd& lambda0,
            const EquilibriumOptions& opt, const Tangent* chord, Newton& out) {
  out.converged = false;
  out.iterations = 0;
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

Newton newton(const Model& model, Workspace& ws, NewtonScratch& scratch, std::span<const double> p,
              double speed, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
              const EquilibriumOptions& opt, const Tangent* chord) {
  Newton out;
  newton(model, ws, scratch, p, speed, q, lambda, opt, chord, out);
  return out;
}

}  // namespace spinvar::detail
