#pragma once
// Exact derivatives of the multibody kernel by forward automatic differentiation (the lean
// scalars of lean.hpp, kLanes seeds a pass, any number of coordinates): the
// equilibrium residual, its tangent matrices (eqs. 12-14), the cut-joint Jacobian, and the
// parameter derivatives of all of them.
#include <Eigen/Dense>
#include <span>

#include "spinvar/kernel/reduction.hpp"
#include "spinvar/kernel/workspace.hpp"
#include "spinvar/model/model.hpp"

namespace spinvar {

// At (q, lambda) with qd = qdd = 0, for H = G(q, qd, qdd) - A^T lambda (eqs. 15-16):
// F = H, K = -dH/dq (with the multipliers' curvature terms), C = -dH/dqd, M = -dH/dqdd, and
// for closed loops Phi(q) and A = dPhi/dq. Open trees have empty Phi, A and lambda.
struct Tangent {
  Eigen::VectorXd F;
  Eigen::MatrixXd K, C, M;
  Eigen::VectorXd Phi;
  Eigen::MatrixXd A;
  // From evaluate_reduced_tangent: C R and M R along the reduction's columns, C and M empty.
  Eigen::MatrixXd CR, MR;
};

// F only, in double.
void evaluate_residual(const Model& model, Workspace& ws, std::span<const double> params,
                       double speed, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                       Eigen::VectorXd& F);

// F and Phi, in double, from one pass of the kinematics.
void evaluate_residual(const Model& model, Workspace& ws, std::span<const double> params,
                       double speed, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                       Eigen::VectorXd& F, Eigen::VectorXd& Phi);

// Phi only, in double.
void evaluate_constraints(const Model& model, Workspace& ws, std::span<const double> params,
                          const Eigen::VectorXd& q, Eigen::VectorXd& Phi);

// F, K, Phi, A; with `full`, also C and M.
void evaluate_tangent(const Model& model, Workspace& ws, std::span<const double> params,
                      double speed, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                      bool full, Tangent& out);

// What a Monte Carlo sample needs of a closed loop: F, K, Phi and A in full, the reduction
// (made from A, `preferred` as for reduce()), and C and M only along R's d columns (Tangent::CR,
// MR; C and M left empty): n + 2d seeds instead of 3n, after a positions-only pass of the
// cut-joint equations for A. An open tree gets evaluate_tangent's full tangent (R = I).
void evaluate_reduced_tangent(const Model& model, Workspace& ws, std::span<const double> params,
                              double speed, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                              const std::vector<int>& preferred, Tangent& out, Reduction& red);

// dF/db and dPhi/db for the listed parameters at fixed (q, lambda), one column each.
void evaluate_parameter_jacobian(const Model& model, Workspace& ws, std::span<const double> params,
                                 double speed, const Eigen::VectorXd& q,
                                 const Eigen::VectorXd& lambda, std::span<const std::size_t> vars,
                                 Eigen::MatrixXd& Fb, Eigen::MatrixXd& Phib);

// The derivative of F, K, C, M, Phi and A along (q + e dq, lambda + e dlambda,
// b + e unit(var)) at e = 0: with the equilibrium's own derivatives it is the total
// derivative including the move of the equilibrium.
void evaluate_tangent_derivative(const Model& model, Workspace& ws, std::span<const double> params,
                                 double speed, const Eigen::VectorXd& q,
                                 const Eigen::VectorXd& lambda, const Eigen::VectorXd& dq,
                                 const Eigen::VectorXd& dlambda, std::size_t var, Tangent& out);

// Second derivatives contracted with the modes, for eigenvalue sensitivities without forming
// dK, dC, dM: column j * vars + k (mode j, variable k) of
//   dP       = (l_j^2 dM + l_j dC + dK) phi_j   (dC left out unless `damped`),
//   dA_right = dA phi_j,   dA_left = dA psi_j,
// the total derivatives along (q + e dq_k, lambda + e dlambda_k, b + e unit(vars[k])), with
// l_j = eigenvalues(j), phi_j = right.col(j) and psi_j = left.col(j) in all n coordinates.
// One hyper-dual pass per mode and kVarLanes variables (a second, positions only, along psi for
// closed loops).
struct ContractedDerivative {
  Eigen::MatrixXcd dP, dA_right, dA_left;
};
void evaluate_contracted_derivative(const Model& model, Workspace& ws,
                                    std::span<const double> params, double speed,
                                    const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                                    const Eigen::VectorXcd& eigenvalues,
                                    const Eigen::MatrixXcd& right, const Eigen::MatrixXcd& left,
                                    bool damped, const Eigen::MatrixXd& dq,
                                    const Eigen::MatrixXd& dlambda,
                                    std::span<const std::size_t> vars, ContractedDerivative& out);

}  // namespace spinvar
