#include "spinvar/sensitivity.hpp"

namespace spinvar {

Sensitivity sensitivities(const Model& model, Workspace& ws, std::span<const double> params,
                          double speed, const Equilibrium& eq, const Linearisation& lin,
                          const ModalResult& modal, std::span<const std::size_t> vars) {
  using cd = std::complex<double>;
  Sensitivity s;
  s.variables.assign(vars.begin(), vars.end());
  const auto nm = static_cast<Eigen::Index>(modal.modes.size());
  const auto nv = static_cast<Eigen::Index>(vars.size());
  s.dlambda = Eigen::MatrixXcd::Zero(nm, nv);
  s.dfrequency = Eigen::MatrixXd::Zero(nm, nv);
  s.dnatural = Eigen::MatrixXd::Zero(nm, nv);
  s.ddamping = Eigen::MatrixXd::Zero(nm, nv);
  if (eq.status == Status::no_equilibrium || modal.status != Status::ok) {
    s.status = eq.status == Status::no_equilibrium ? eq.status : modal.status;
    return s;
  }
  const Tangent& t = eq.tangent;
  const auto n = t.K.rows(), m = t.A.rows();
  // The move of the equilibrium: J d(q, lambda)/db = (dF/db, -dPhi/db), J the bordered
  // Jacobian of eq. 16 with the constraints (the implicit function theorem).
  Eigen::MatrixXd Fb, Phib;
  evaluate_parameter_jacobian(model, ws, params, speed, eq.q, eq.multipliers, vars, Fb, Phib);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n + m, n + m);
  J.topLeftCorner(n, n) = t.K;
  J.topRightCorner(n, m) = t.A.transpose();
  J.bottomLeftCorner(m, n) = t.A;
  Eigen::MatrixXd rhs(n + m, nv);
  rhs.topRows(n) = Fb;
  rhs.bottomRows(m) = -Phib;
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(J);
  if (!lu.isInvertible()) {
    s.status = Status::near_bifurcation;
    return s;
  }
  const Eigen::MatrixXd dz = lu.solve(rhs);
  s.dq = dz.topRows(n);
  const Eigen::MatrixXd dmult = dz.bottomRows(m);

  // Denominators psi^T (2 lambda M + C) phi do not depend on the variable.
  std::vector<cd> denom(static_cast<std::size_t>(nm));
  const Eigen::MatrixXcd Mc = lin.M.cast<cd>(), Cc = lin.C.cast<cd>();
  for (Eigen::Index j = 0; j < nm; ++j) {
    const Mode& mode = modal.modes[static_cast<std::size_t>(j)];
    denom[static_cast<std::size_t>(j)] =
        mode.left.transpose() * ((2.0 * mode.eigenvalue) * Mc + Cc) * mode.right;
  }
  const Eigen::MatrixXd& R = eq.reduction.R;
  Tangent d;
  for (Eigen::Index k = 0; k < nv; ++k) {
    evaluate_tangent_derivative(model, ws, params, speed, eq.q, eq.multipliers, s.dq.col(k),
                                dmult.col(k), vars[static_cast<std::size_t>(k)], d);
    // d(R^T X R) = dR^T X R + R^T dX R + R^T X dR, with dR from the turning constraint normal.
    const Eigen::MatrixXd dR = reduction_derivative(eq.reduction, t.A, d.A);
    auto reduced = [&](const Eigen::MatrixXd& X, const Eigen::MatrixXd& dX) {
      return Eigen::MatrixXd(dR.transpose() * X * R + R.transpose() * dX * R +
                             R.transpose() * X * dR);
    };
    const Eigen::MatrixXd dM = reduced(t.M, d.M), dK = reduced(t.K, d.K);
    const Eigen::MatrixXd dC =
        lin.damped ? reduced(t.C, d.C) : Eigen::MatrixXd::Zero(dM.rows(), dM.cols());
    for (Eigen::Index j = 0; j < nm; ++j) {
      const Mode& mode = modal.modes[static_cast<std::size_t>(j)];
      const cd l = mode.eigenvalue;
      const Eigen::MatrixXcd dP = (l * l) * dM.cast<cd>() + l * dC.cast<cd>() + dK.cast<cd>();
      const cd num = mode.left.transpose() * dP * mode.right;
      const cd dl = -num / denom[static_cast<std::size_t>(j)];
      s.dlambda(j, k) = dl;
      const double a = std::abs(l);
      s.dfrequency(j, k) = dl.imag();
      s.dnatural(j, k) = a > 0 ? (std::conj(l) * dl).real() / a : 0.0;
      s.ddamping(j, k) = a > 0 ? -dl.real() / a + l.real() * s.dnatural(j, k) / (a * a) : 0.0;
    }
  }
  for (const Mode& mode : modal.modes)
    if (mode.status != Status::ok) s.status = mode.status;
  return s;
}

}  // namespace spinvar
