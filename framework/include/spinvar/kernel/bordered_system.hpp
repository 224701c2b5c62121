#pragma once
// Newton's linear system for a closed loop, the tangent bordered by the cut-joint Jacobian.
#include <Eigen/Dense>

#include "spinvar/kernel/tangent.hpp"

namespace spinvar {

// The bordered system of eq. 16 with the constraints, [K A^T; A 0] (dq, dlambda) = (F, -Phi),
// factorised once: Newton's step, and the equilibrium's move with a design variable (implicit
// function theorem). The constraint rows and the multipliers are scaled by s = max(1, |K|)
// inside, so that a very stiff mechanism (k of 1e9 N/m against constraint gradients of order
// 1) does not look singular to the LU's pivot threshold; solve() returns unscaled dlambda.
class BorderedSystem {
 public:
  BorderedSystem() = default;
  explicit BorderedSystem(const Tangent& t) { compute(t); }
  void compute(const Tangent& t);
  bool invertible() const { return computed_ && lu_.isInvertible(); }
  double scale() const { return scale_; }  // s, also the weight of Phi in Newton's merit
  // (dq; dlambda) stacked, one column per column of F (n rows) and Phi (m rows).
  Eigen::MatrixXd solve(const Eigen::MatrixXd& F, const Eigen::MatrixXd& Phi) const;
  // The same for one column, bit for bit, into `out` with the caller's buffers rhs and c: no
  // allocation once they have their sizes (below 48 unknowns).
  void solve_into(const Eigen::VectorXd& F, const Eigen::VectorXd& Phi, Eigen::VectorXd& rhs,
                  Eigen::VectorXd& c, Eigen::VectorXd& out) const;
  // solve() into `out`, bit for bit, with the caller's buffers rhs and c.
  void solve_into(const Eigen::MatrixXd& F, const Eigen::MatrixXd& Phi, Eigen::MatrixXd& rhs,
                  Eigen::MatrixXd& c, Eigen::MatrixXd& out) const;
  // As if just constructed (not invertible), keeping the buffers.
  void reset() {
    computed_ = false;
    n_ = m_ = 0;
    scale_ = 1.0;
  }

 private:
  Eigen::MatrixXd J_;
  Eigen::FullPivLU<Eigen::MatrixXd> lu_;
  Eigen::Index n_ = 0, m_ = 0;
  double scale_ = 1.0;
  bool computed_ = false;
};

}  // namespace spinvar
