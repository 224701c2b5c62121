#include "spinvar/analysis/sensitivity.hpp"

#include <algorithm>

#include "kernel/dense_inplace.hpp"
#include "spinvar/common/contract.hpp"

namespace spinvar {
namespace {

using cd = std::complex<double>;

// A real matrix times a complex vector, by parts, into y: each part copied out contiguous and
// multiplied into `out`, the steps Eigen takes for X * x.real() into a temporary.
template <class V>
void times(const Eigen::MatrixXd& X, const V& x, Eigen::VectorXcd& y, Eigen::VectorXd& part,
           Eigen::VectorXd& out) {
  y.resize(X.rows());
  part = x.real();
  out.noalias() = X * part;
  y.real() = out;
  part = x.imag();
  out.noalias() = X * part;
  y.imag() = out;
}
template <class V>
void times_transpose(const Eigen::MatrixXd& X, const V& x, Eigen::VectorXcd& y,
                     Eigen::VectorXd& part, Eigen::VectorXd& out) {
  y.resize(X.cols());
  part = x.real();
  out.noalias() = X.transpose() * part;
  y.real() = out;
  part = x.imag();
  out.noalias() = X.transpose() * part;
  y.imag() = out;
}

// A root to differentiate: a mode's eigenvalue, or the faster of a real pair, with its vectors.
struct Root {
  cd eigenvalue;
  const Eigen::VectorXcd* right = nullptr;
  const Eigen::VectorXcd* left = nullptr;
};

// The buffers of one thread's sensitivities, kept between points.
struct SensitivityScratch {
  Tangent full;
  Eigen::MatrixXd Fb, Phib, rhs, c, dz, dmult, A_u;
  BorderedSystem J;
  std::vector<cd> denom;
  Eigen::MatrixXcd Mc, Cc, Phi, Psi, numerators;
  Eigen::VectorXcd eigenvalues, phi, psi, Pphi, Ptpsi, tM, tC, tK, dRx;
  Eigen::VectorXd part, re, im, times_in, times_out;
  Eigen::RowVectorXcd row;
  ContractedDerivative d;
  std::vector<Root> roots;
  std::vector<std::size_t> real_pairs;
  Eigen::MatrixXcd dl;  // d lambda of every root
  Eigen::FullPivLU<Eigen::MatrixXd> Au;
  detail::LuSolver lu;
};

// d lambda / d b of every root in w.roots (eq. 27) into w.dl, the status and d q* / d b into s;
// zeros where it fails.
void eigenvalue_sensitivities(const Model& model, Workspace& ws, SensitivityScratch& w,
                              std::span<const double> params, double speed, const Equilibrium& eq,
                              const Linearisation& lin, Status modal_status,
                              std::span<const std::size_t> vars, Sensitivity& s) {
  const std::vector<Root>& roots = w.roots;
  const auto nm = static_cast<Eigen::Index>(roots.size());
  const auto nv = static_cast<Eigen::Index>(vars.size());
  w.dl.setZero(nm, nv);
  s.status = Status::ok;
  if (without_equilibrium(eq.status) || modal_status != Status::ok) {
    s.status = without_equilibrium(eq.status) ? eq.status : modal_status;
    s.dq.setZero(eq.q.size(), nv);
    return;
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
    s.dq.setZero(eq.q.size(), nv);
    return;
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
    const Root& root = roots[static_cast<std::size_t>(j)];
    // left^T (2 lambda M + C) right, its row-vector product kept in w.row.
    w.row.noalias() = root.left->transpose() * ((2.0 * root.eigenvalue) * w.Mc + w.Cc);
    denom[static_cast<std::size_t>(j)] = w.row * *root.right;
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
    const Root& root = roots[static_cast<std::size_t>(j)];
    eigenvalues(j) = root.eigenvalue;
    w.Phi.col(j).noalias() = R * *root.right;
    w.Psi.col(j).noalias() = R * *root.left;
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
    times(t.M, phi, w.tM, w.times_in, w.times_out);
    times(t.C, phi, w.tC, w.times_in, w.times_out);
    times(t.K, phi, w.tK, w.times_in, w.times_out);
    w.Pphi = (l * l) * w.tM + l * w.tC + w.tK;
    times_transpose(t.M, psi, w.tM, w.times_in, w.times_out);
    times_transpose(t.C, psi, w.tC, w.times_in, w.times_out);
    times_transpose(t.K, psi, w.tK, w.times_in, w.times_out);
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
      w.dl(j, k) = -numerators(j, k) / denom[static_cast<std::size_t>(j)];
  }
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

void sensitivities(const Model& model, Workspace& ws, std::span<const double> params, double speed,
                   const Equilibrium& eq, const Linearisation& lin, const ModalResult& modal,
                   std::span<const std::size_t> vars, Sensitivity& s) {
  SPINVAR_THROW_UNLESS(params.size() == model.parameters().size(), "one value per model parameter");
  SPINVAR_THROW_UNLESS(
      std::all_of(vars.begin(), vars.end(), [&](std::size_t v) { return v < params.size(); }),
      "design variables that index the model's parameters");
  SensitivityScratch& w = ws.sensitivity.get<SensitivityScratch>();
  // The roots to differentiate: each mode's eigenvalue, then (after them, in mode order) the
  // faster root of each pair of real roots, whose derivative the reported natural frequency
  // and damping ratio need; a conjugate's derivative is the conjugate's.
  std::vector<std::size_t>& real_pairs = w.real_pairs;
  real_pairs.clear();
  w.roots.clear();
  for (std::size_t j = 0; j < modal.modes.size(); ++j) {
    const Mode& mode = modal.modes[j];
    w.roots.push_back({mode.eigenvalue, &mode.right, &mode.left});
    if (mode.partner_right.size() > 0) real_pairs.push_back(j);
  }
  for (std::size_t j : real_pairs) {
    const Mode& mode = modal.modes[j];
    w.roots.push_back({mode.partner, &mode.partner_right, &mode.partner_left});
  }
  s.variables.assign(vars.begin(), vars.end());
  eigenvalue_sensitivities(model, ws, w, params, speed, eq, lin, modal.status, vars, s);
  const auto nm = static_cast<Eigen::Index>(modal.modes.size());
  const auto nv = static_cast<Eigen::Index>(vars.size());
  s.dlambda = w.dl.topRows(nm);
  s.dpartner.setZero(nm, nv);
  for (std::size_t r = 0; r < real_pairs.size(); ++r)
    s.dpartner.row(static_cast<Eigen::Index>(real_pairs[r])) =
        w.dl.row(nm + static_cast<Eigen::Index>(r));
  s.dfrequency.setZero(nm, nv);
  s.dnatural.setZero(nm, nv);
  s.ddamping.setZero(nm, nv);
  for (Eigen::Index j = 0; j < nm; ++j) {
    const Mode& mode = modal.modes[static_cast<std::size_t>(j)];
    const bool pair_of_reals = mode.partner_right.size() > 0;
    // The symmetric path's divergent mode pairs sqrt(-mu) with its negative.
    const bool mirrored = !pair_of_reals && mode.partner != std::conj(mode.eigenvalue) &&
                          mode.partner == -mode.eigenvalue;
    for (Eigen::Index k = 0; k < nv; ++k) {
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
}

Sensitivity sensitivities(const Model& model, Workspace& ws, std::span<const double> params,
                          double speed, const Equilibrium& eq, const Linearisation& lin,
                          const ModalResult& modal, std::span<const std::size_t> vars) {
  Sensitivity s;
  sensitivities(model, ws, params, speed, eq, lin, modal, vars, s);
  return s;
}

}  // namespace spinvar
