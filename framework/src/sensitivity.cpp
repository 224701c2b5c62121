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
  Eigen::MatrixXd Fb;
  evaluate_parameter_jacobian(model, ws, params, speed, eq.q, vars, Fb);
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(eq.tangent.K);
  if (!lu.isInvertible()) {
    s.status = Status::near_bifurcation;
    return s;
  }
  s.dq = lu.solve(Fb);

  // Denominators psi^T (2 lambda M + C) phi do not depend on the variable.
  std::vector<cd> denom(static_cast<std::size_t>(nm));
  const Eigen::MatrixXcd Mc = lin.M.cast<cd>(), Cc = lin.C.cast<cd>();
  for (Eigen::Index j = 0; j < nm; ++j) {
    const Mode& m = modal.modes[static_cast<std::size_t>(j)];
    denom[static_cast<std::size_t>(j)] =
        m.left.transpose() * ((2.0 * m.eigenvalue) * Mc + Cc) * m.right;
  }
  Tangent d;
  for (Eigen::Index k = 0; k < nv; ++k) {
    evaluate_tangent_derivative(model, ws, params, speed, eq.q, s.dq.col(k),
                                vars[static_cast<std::size_t>(k)], d);
    if (!lin.damped) d.C.setZero();
    for (Eigen::Index j = 0; j < nm; ++j) {
      const Mode& m = modal.modes[static_cast<std::size_t>(j)];
      const cd l = m.eigenvalue;
      const Eigen::MatrixXcd dP =
          (l * l) * d.M.cast<cd>() + l * d.C.cast<cd>() + d.K.cast<cd>();
      const cd num = m.left.transpose() * dP * m.right;
      const cd dl = -num / denom[static_cast<std::size_t>(j)];
      s.dlambda(j, k) = dl;
      const double a = std::abs(l);
      s.dfrequency(j, k) = dl.imag();
      s.dnatural(j, k) = a > 0 ? (std::conj(l) * dl).real() / a : 0.0;
      s.ddamping(j, k) = a > 0 ? -dl.real() / a + l.real() * s.dnatural(j, k) / (a * a) : 0.0;
    }
  }
  for (const Mode& m : modal.modes)
    if (m.status != Status::ok) s.status = m.status;
  return s;
}

}  // namespace spinvar
