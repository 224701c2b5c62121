#pragma once
// Exact derivatives of the multibody kernel by forward automatic differentiation: the
// equilibrium residual, its tangent matrices (eqs. 12-14), their parameter derivatives.
#include <Eigen/Dense>
#include <span>

#include "spinvar/model.hpp"
#include "spinvar/workspace.hpp"

namespace spinvar {

// F = G(q, 0, 0) and the matrices of the linearised motion at q (qd = qdd = 0):
// K = -dG/dq, C = -dG/dqd, M = -dG/dqdd.
struct Tangent {
  Eigen::VectorXd F;
  Eigen::MatrixXd K, C, M;
};

// F only, in double.
void evaluate_residual(const Model& model, Workspace& ws, std::span<const double> params,
                       double speed, const Eigen::VectorXd& q, Eigen::VectorXd& F);

// F and K; with `full`, also C and M.
void evaluate_tangent(const Model& model, Workspace& ws, std::span<const double> params,
                      double speed, const Eigen::VectorXd& q, bool full, Tangent& out);

// dF/db for the listed parameters at fixed q (one column per parameter).
void evaluate_parameter_jacobian(const Model& model, Workspace& ws,
                                 std::span<const double> params, double speed,
                                 const Eigen::VectorXd& q, std::span<const std::size_t> vars,
                                 Eigen::MatrixXd& Fb);

// The derivative of F, K, C, M along the path (q + e dq, b + e unit(var)) at e = 0: with
// dq = dq*/db it is the total derivative including the move of the equilibrium.
void evaluate_tangent_derivative(const Model& model, Workspace& ws,
                                 std::span<const double> params, double speed,
                                 const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                                 std::size_t var, Tangent& out);

}  // namespace spinvar
