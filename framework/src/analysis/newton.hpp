#pragma once
// Newton's method for the equilibrium equations (internal to the library): the bordered system
// with a backtracking line search and a Levenberg-Marquardt fallback.
#include <Eigen/Dense>
#include <span>

#include "spinvar/analysis/equilibrium_options.hpp"
#include "spinvar/kernel/bordered_system.hpp"
#include "spinvar/kernel/tangent.hpp"
#include "spinvar/kernel/workspace.hpp"
#include "spinvar/model/model.hpp"

namespace spinvar::detail {

struct Newton {
  bool converged = false;
  int iterations = 0;
  Eigen::VectorXd q, lambda;
};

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

// The residual on its own scale (Equilibrium::scaled_residual): the forces against the stiffness
// times the coordinates' size, the constraint violation against the coordinates' size.
double scaled_residual(const Eigen::VectorXd& F, const Eigen::VectorXd& Phi,
                       const Eigen::MatrixXd& K, const Eigen::VectorXd& q);

// Newton on H(q, lambda) = 0, Phi(q) = 0 (eqs. 10 and 16) with a backtracking line search and
// a Levenberg-Marquardt fallback. `chord` (the tangent at a nearby point) is used first, so
// that an iteration costs one residual instead of an autodiff pass, until the iterations stop
// contracting; then exact Newton. Into `out` (its q and lambda buffers reused); an iterate that
// turns non-finite leaves q and lambda empty.
void newton(const Model& model, Workspace& ws, NewtonScratch& scratch, std::span<const double> p,
            double speed, const Eigen::VectorXd& q0, const Eigen::VectorXd& lambda0,
            const EquilibriumOptions& opt, const Tangent* chord, Newton& out);
Newton newton(const Model& model, Workspace& ws, NewtonScratch& scratch, std::span<const double> p,
              double speed, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
              const EquilibriumOptions& opt, const Tangent* chord = nullptr);

}  // namespace spinvar::detail
