#pragma once
// Exact second derivatives of the eigenvalues with respect to the design variables, and the
// second-order moments built on them (the `second_order` method).
//
// The derivatives are total: along the design variables b the equilibrium moves,
// q*(b), lambda*(b), to second order by the implicit function theorem,
//   J z_i  = (dF/db_i, -dPhi/db_i),                              J = [K A^T; A 0],
//   J z_ij = (d2F[u_i, u_j], -d2Phi[u_i, u_j]),                  u_i = (z_i, e_i),
// (d2 the second directional derivative of the residual F and the cut-joint equations Phi at
// fixed z, then along u_i and u_j), and M, C, K (and the reduction R of a closed loop) follow
// it to second order. Every derivative comes from forward automatic differentiation through the
// multibody kernel on hyper-dual numbers (framework/src/kernel/hyper_dual.hpp), never from
// differences. The eigenvalue's second derivative is that of the bordered system
//   (lambda^2 M + lambda C + K) x = 0,  c^T x = 1
// (c fixed), whose Jacobian [P, P' x; c^T, 0] is invertible at a simple eigenvalue.
#include <Eigen/Dense>
#include <memory>
#include <span>
#include <vector>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/common/status.hpp"
#include "spinvar/model/model.hpp"
#include "spinvar/model/uncertainty.hpp"

namespace spinvar {

// Per-thread scratch of the hyper-dual kernel (one per thread, like Workspace).
class SecondOrderWorkspace {
 public:
  SecondOrderWorkspace();
  ~SecondOrderWorkspace();
  SecondOrderWorkspace(SecondOrderWorkspace&&) noexcept;
  SecondOrderWorkspace& operator=(SecondOrderWorkspace&&) noexcept;
  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

struct SecondOrderSensitivity {
  Status status = Status::ok;                // of the point: the equilibrium's move
  std::vector<Status> mode_status;           // [mode]: the mode's own, or failed (defective)
  std::vector<std::size_t> variables;        // parameter indices: rows and columns below
  Eigen::MatrixXd dq;                        // d q* / d b: coordinates x variables
  std::vector<Eigen::MatrixXd> d2q;          // [coordinate] d2 q* / db db: variables x variables
  Eigen::MatrixXcd dlambda;                  // modes x variables
  std::vector<Eigen::MatrixXcd> d2lambda;    // [mode] variables x variables
  std::vector<Eigen::MatrixXd> d2frequency;  // [mode] of Im(lambda)
  long evaluations = 0;                      // hyper-dual kernel passes
};

// The first and second derivatives of every mode of `modal` (in its order) with respect to the
// parameters `vars`, at the equilibrium `eq` with its linearisation `lin`. A singular bordered
// Jacobian of the equilibrium makes the point near_bifurcation; a singular one of an eigenvalue
// (a defective pair at critical damping) makes that mode failed; a mode's own status is passed on
// in mode_status. `status` is the point's, or the first mode's that is not ok.
SecondOrderSensitivity second_order_sensitivities(const Model& model, SecondOrderWorkspace& ws,
                                                  std::span<const double> params, double speed,
                                                  const Equilibrium& eq, const Linearisation& lin,
                                                  const ModalResult& modal,
                                                  std::span<const std::size_t> vars);

// The same along directions in the parameters (columns of `rows` and of `cols`, one entry per
// model parameter) for the mixed pairs (row r, col c) alone: dlambda is modes x (rows, then
// cols), d2lambda[mode] and d2frequency[mode] are over the same directions with the mixed pairs
// (and their mirror images) filled, zero elsewhere; `variables` is empty. The cost is one kernel
// pass per direction and two per pair. A direction that combines the toleranced variables (the
// covariance times a gradient) gives a std's derivative along every row in one pair each: the
// design gradient's derivatives of the sensitivities along the nominal values.
SecondOrderSensitivity second_order_directions(const Model& model, SecondOrderWorkspace& ws,
                                               std::span<const double> params, double speed,
                                               const Equilibrium& eq, const Linearisation& lin,
                                               const ModalResult& modal,
                                               const Eigen::MatrixXd& rows,
                                               const Eigen::MatrixXd& cols);

// Second-order moments of f(b) ~ f0 + g^T x + 1/2 x^T H x, x = b - b0 over the case's variables
// (in the order of c.tolerances), with x of zero mean and covariance S (covariance(c)):
//   mean     = f0 + 1/2 tr(H S)
//   variance = g^T S g + 1/2 tr(H S H S) + 1/4 sum_u (kappa_u - 3) h_uu^2
// The first two terms are exact for normal x (their odd moments vanish, so the linear and the
// quadratic part are uncorrelated, and E[x_i x_j x_k x_l] = S_ij S_kl + S_ik S_jl + S_il S_jk).
// The last is the excess kurtosis of uniform variables (kappa = 9/5, that of a normal 3): over
// independent unit-variance factors u (a variable, or a group with correlation +-1, which the
// samplers draw as one), h_uu the curvature along u. It is exact for uniform variables that are
// independent of the others or fully correlated with them; a uniform variable with a partial
// correlation (drawn through a Gaussian copula) keeps the normal fourth moments, an approximation.
struct SecondOrderMoment {
  Status status = Status::ok;
  double mean = 0.0, std = 0.0;
  double first_order_variance = 0.0;   // g^T S g
  double second_order_variance = 0.0;  // the rest (may be negative only through the kurtosis term)
};

SecondOrderMoment second_order_moment(double nominal, const Eigen::VectorXd& gradient,
                                      const Eigen::MatrixXd& hessian, const ToleranceCase& c,
                                      Status point);

}  // namespace spinvar
