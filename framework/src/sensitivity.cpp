#include "spinvar/sensitivity.hpp"

#include "dense_inplace.hpp"

namespace spinvar {
namespace {

using cd = std::complex<double>;

// A real matrix times a complex vector, by parts, into y.
template <class V>
void times(const Eigen::MatrixXd& X, const V& x, Eigen::VectorXcd& y) {
  y.resize(X.rows());
  y.real() = X * x.real();
  y.imag() = X * x.imag();
}
template <class V>
void times_transpose(const Eigen::MatrixXd& X, const V& x, Eigen::VectorXcd& y) {
  y.resize(X.cols());
  y.real() = X.transpose() * x.real();
  y.imag() = X.transpose() * x.imag();
}

// The buffers of one thread's sensitivities, kept between points.
struct SensitivityScratch {
  Tangent full;
  Eigen::MatrixXd Fb, Phib, rhs, c, dz, dmult, A_u;
  BorderedSystem J;
  std::vector<cd> denom;
  Eigen::MatrixXcd Mc, Cc, Phi, Psi, numerators;
  Eigen::VectorXcd eigenvalues, phi, psi, Pphi, Ptpsi, tM, tC, tK, dRx;
  Eigen::VectorXd part, re, im;
  ContractedDerivative d;
  Eigen::FullPivLU<Eigen::MatrixXd> Au;
  detail::LuSolver lu;
};

// d lambda / d b of every root in `modal` (eq. 27); dfrequency, dnatural and ddamping are left
// for the mapping to the reported quantities (reported_derivatives).
Sensitivity eigenvalue_sensitivities(const Model& model, Workspace& ws,
                                     std::span<const double> params, double speed,
                                     const Equilibrium& eq, const Linearisation& lin,
                                     const ModalResult& modal, std::span<const std::size_t> vars) {
  SensitivityScratch& w = ws.sensitivity.get<SensitivityScratch>();
  Sensitivity s;
  s.variables.assign(vars.begin(), vars.end());
  const auto nm = static_cast<Eigen::Index>(modal.modes.size());
  const auto nv = static_cast<Eigen::Index>(vars.size());
  s.dlambda = Eigen::MatrixXcd::Zero(nm, nv);
  s.dfrequency = Eigen::MatrixXd::Zero(nm, nv);
  s.dnatural = Eigen::MatrixXd::Zero(nm, nv);
  s.ddamping = Eigen::MatrixXd::Zero(nm, nv);
  if (without_equilibrium(eq.status) || modal.status != Status::ok) {
    s.status = without_equilibrium(eq.status) ? eq.status : modal.status;
    return s;
  }
  // A reduced tangent (a Monte Carlo sample's) lacks the full C and M that eq. 27 takes.
  const bool reduced = eq.tangent.M.rows() != eq.tangent.K.rows();
  if (reduced) evaluate_tangent(model, ws, params, speed, eq.q, eq.multipliers, true, w.full);
  const Tangent& t = reduced ? w.full : eq.tangent;
  const auto n = t.K.rows(), m = t.A.rows();
  // The move of the equilibrium: J d(q, lambda)/db = (dF/db, -dPhi/db), J the bordered
  // Jacobian of eq. 16 with the constraints (the implicit function theorem).
  evaluate_parameter_jacobian(model, ws, params, speed, eq.q, eq.multipliers, vars, w.Fb, w.Phib);
  BorderedSystem& J = w.J;
  J.compute(t);
  if (!J.invertible()) {
    s.status = Status::near_bifurcation;
    return s;
  }
  J.solve_into(w.Fb, w.Phib, w.rhs, w.c, w.dz);
  s.dq = w.dz.topRows(n);
  const Eigen::MatrixXd& dmult = w.dmult = w.dz.bottomRows(m);

  // Denominators psi^T (2 lambda M + C) phi do not depend on the variable.
  std::vector<cd>& denom = w.denom;
  denom.resize(static_cast<std::size_t>(nm));
  w.Mc = lin.M.cast<cd>();
  w.Cc = lin.C.cast<cd>();
  for (Eigen::Index j = 0; j < nm; ++j) {
    const Mode& mode = modal.modes[static_cast<std::size_t>(j)];
    denom[static_cast<std::size_t>(j)] =
        mode.left.transpose() * ((2.0 * mode.eigenvalue) * w.Mc + w.Cc) * mode.right;
  }
  // Contract before differentiating: per mode and variable, psi^T d(R^T P R) phi with
  // P = l^2 M + l C + K is Psi^T dP Phi + (dR psi)^T P Phi + Psi^T P (dR phi), Phi = R phi and
  // Psi = R psi in all coordinates; dP Phi, dA Phi and dA Psi come from one hyper-dual pass per
  // mode and kVarLanes variables, never the matrices dK, dC, dM. For a closed loop, dR x has
  // the dependent rows -A_u^-1 dA (R x) (reduction_derivative) and zero independent rows.
  const Eigen::MatrixXd& R = eq.reduction.R;
  Eigen::VectorXcd& eigenvalues = w.eigenvalues;
  eigenvalues.resize(nm);
  w.Phi.resize(n, nm);
  w.Psi.resize(n, nm);
  for (Eigen::Index j = 0; j < nm; ++j) {
    const Mode& mode = modal.modes[static_cast<std::size_t>(j)];
    eigenvalues(j) = mode.eigenvalue;
    w.Phi.col(j).noalias() = R * mode.right;
    w.Psi.col(j).noalias() = R * mode.left;
  }
  ContractedDerivative& d = w.d;
  // dC even where the nominal C vanishes (lin.damped false): a toleranced damper of nominal
  // value zero moves the eigenvalue off the imaginary axis.
  evaluate_contracted_derivative(model, ws, params, speed, eq.q, eq.multipliers, eigenvalues, w.Phi,
                                 w.Psi, true, s.dq, dmult, vars, d);
  const std::vector<int>& dependent = eq.reduction.dependent;
  if (m > 0) {
    w.A_u.resize(m, m);
    for (std::size_t i = 0; i < dependent.size(); ++i)
      w.A_u.col(static_cast<Eigen::Index>(i)) = t.A.col(dependent[i]);
    w.Au.compute(w.A_u);
  }
  // dR x into w.dRx, from dA x.
  const auto dR_times = [&](const auto& dAx) -> const Eigen::VectorXcd& {
    Eigen::VectorXcd& y = w.dRx;
    y.setZero(n);
    w.part = dAx.real();
    w.lu.solve(w.Au, w.part, w.re);
    w.part = dAx.imag();
    w.lu.solve(w.Au, w.part, w.im);
    for (std::size_t i = 0; i < dependent.size(); ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      y(dependent[i]) = -cd(w.re(ii), w.im(ii));
    }
    return y;
  };
  Eigen::MatrixXcd& numerators = w.numerators;
  numerators.resize(nm, nv);
  for (Eigen::Index j = 0; j < nm; ++j) {
    const cd l = eigenvalues(j);
    const Eigen::VectorXcd &phi = w.phi = w.Phi.col(j), &psi = w.psi = w.Psi.col(j);
    times(t.M, phi, w.tM);
    times(t.C, phi, w.tC);
    times(t.K, phi, w.tK);
    w.Pphi = (l * l) * w.tM + l * w.tC + w.tK;
    times_transpose(t.M, psi, w.tM);
    times_transpose(t.C, psi, w.tC);
    times_transpose(t.K, psi, w.tK);
    w.Ptpsi = (l * l) * w.tM + l * w.tC + w.tK;
    for (Eigen::Index k = 0; k < nv; ++k) {
      const Eigen::Index c = j * nv + k;
      cd num = psi.cwiseProduct(d.dP.col(c)).sum();
      if (m > 0) {
        num += dR_times(d.dA_left.col(c)).cwiseProduct(w.Pphi).sum();
        num += w.Ptpsi.cwiseProduct(dR_times(d.dA_right.col(c))).sum();
      }
      numerators(j, k) = num;
    }
  }
  for (Eigen::Index k = 0; k < nv; ++k) {
    for (Eigen::Index j = 0; j < nm; ++j)
      s.dlambda(j, k) = -numerators(j, k) / denom[static_cast<std::size_t>(j)];
  }
  return s;
}

}  // namespace

ReportedDerivative reported_derivatives(const Mode& mode, std::complex<double> dlambda,
                                        std::complex<double> dpartner) {
  ReportedDerivative r;
  const std::complex<double> l = mode.eigenvalue, p = mode.partner;
  const double wn = mode.natural_frequency;
  if (!(wn > 0)) return r;
  // wn^2 = |l p| and 2 zeta wn = -(l + p) (modal.hpp); l p is real for a conjugate or a real pair.
  const double product = (l * p).real(), dproduct = (dlambda * p + l * dpartner).real();
  const double dsum = (dlambda + dpartner).real();
  r.dnatural = (product < 0 ? -dproduct : dproduct) / (2.0 * wn);
  r.ddamping = -dsum / (2.0 * wn) - mode.damping_ratio * r.dnatural / wn;
  r.dfrequency = mode.frequency > 0 ? dlambda.imag() : 0.0;
  return r;
}

Sensitivity sensitivities(const Model& model, Workspace& ws, std::span<const double> params,
                          double speed, const Equilibrium& eq, const Linearisation& lin,
                          const ModalResult& modal, std::span<const std::size_t> vars) {
  // The roots to differentiate: each mode's eigenvalue, then (after them, in mode order) the
  // faster root of each pair of real roots, whose derivative the reported natural frequency
  // and damping ratio need; a conjugate's derivative is the conjugate's.
  std::vector<std::size_t> real_pairs;
  for (std::size_t j = 0; j < modal.modes.size(); ++j)
    if (modal.modes[j].partner_right.size() > 0) real_pairs.push_back(j);
  Sensitivity s;
  if (real_pairs.empty()) {
    s = eigenvalue_sensitivities(model, ws, params, speed, eq, lin, modal, vars);
  } else {
    ModalResult roots = modal;
    for (std::size_t j : real_pairs) {
      Mode fast;
      fast.eigenvalue = modal.modes[j].partner;
      fast.right = modal.modes[j].partner_right;
      fast.left = modal.modes[j].partner_left;
      roots.modes.push_back(std::move(fast));
    }
    s = eigenvalue_sensitivities(model, ws, params, speed, eq, lin, roots, vars);
  }
  const auto nm = static_cast<Eigen::Index>(modal.modes.size());
  if (s.dlambda.rows() > nm) {
    const Eigen::MatrixXcd partners = s.dlambda.bottomRows(s.dlambda.rows() - nm);
    s.dlambda.conservativeResize(nm, Eigen::NoChange);
    s.dpartner = Eigen::MatrixXcd::Zero(nm, s.dlambda.cols());
    for (std::size_t r = 0; r < real_pairs.size(); ++r)
      s.dpartner.row(static_cast<Eigen::Index>(real_pairs[r])) =
          partners.row(static_cast<Eigen::Index>(r));
  } else {
    s.dpartner = Eigen::MatrixXcd::Zero(s.dlambda.rows(), s.dlambda.cols());
  }
  s.dfrequency.setZero(nm, s.dlambda.cols());
  s.dnatural.setZero(nm, s.dlambda.cols());
  s.ddamping.setZero(nm, s.dlambda.cols());
  if (s.dlambda.rows() != nm) return s;  // the modal result failed: no derivatives
  for (Eigen::Index j = 0; j < nm; ++j) {
    const Mode& mode = modal.modes[static_cast<std::size_t>(j)];
    const bool pair_of_reals = mode.partner_right.size() > 0;
    // The symmetric path's divergent mode pairs sqrt(-mu) with its negative.
    const bool mirrored = !pair_of_reals && mode.partner != std::conj(mode.eigenvalue) &&
                          mode.partner == -mode.eigenvalue;
    for (Eigen::Index k = 0; k < s.dlambda.cols(); ++k) {
      const std::complex<double> dl = s.dlambda(j, k);
      const std::complex<double> dp = pair_of_reals ? s.dpartner(j, k)
                                      : mirrored    ? -dl
                                                    : std::conj(dl);
      s.dpartner(j, k) = dp;
      const ReportedDerivative d = reported_derivatives(mode, dl, dp);
      s.dfrequency(j, k) = d.dfrequency;
      s.dnatural(j, k) = d.dnatural;
      s.ddamping(j, k) = d.ddamping;
    }
  }
  if (s.status == Status::ok)
    for (const Mode& mode : modal.modes)
      if (mode.status != Status::ok) s.status = mode.status;
  return s;
}

}  // namespace spinvar
