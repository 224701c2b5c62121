// The second derivatives by hyper-dual passes: the tangent's total derivative along a variable
// and the derivatives contracted with the modes.
#include <algorithm>
#include <complex>
#include <type_traits>
#include <vector>

#include "kernel/tangent.hxx"
#include "spinvar/kernel/dynamics.hpp"
#include "spinvar/kernel/tangent.hpp"

namespace spinvar {

using namespace tangent_detail;

namespace {

// The hyper-dual pass shared by the two second-derivative entry points: outer lanes t0, t1
// along (q, qd, qdd) directions tq, tqd, tqdd (n x 2 each), inner lanes e0..e3 along the
// variables vars[first..first+count) with the equilibrium's moves dq, dlambda (columns
// first..). Leaves the residual and (when `constraints`) the cut-joint equations in w.
template <class W>
void hyper_pass(const Model& model, W& w, std::span<const double> params, double speed,
                const Eigen::VectorXd& q, const Eigen::VectorXd& lambda, const double* tq,
                const double* tqd, const double* tqdd, const Eigen::MatrixXd& dq,
                const Eigen::MatrixXd& dlambda, std::span<const std::size_t> vars,
                std::size_t first, std::size_t count, bool rebuild, bool constraints) {
  using H = typename W::Scalar;
  using P = typename W::Param;
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  if (rebuild) {
    w.params.resize(params.size());
    for (std::size_t j = 0; j < params.size(); ++j) w.params[j] = P(params[j]);
    for (std::size_t l = 0; l < count; ++l) w.params[vars[first + l]].d[l] += 1.0;
    build(model, w);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const auto ii = static_cast<Eigen::Index>(i);
    H& x = w.q[i];
    x = H(q(ii));
    for (std::size_t l = 0; l < count; ++l) x.v.d[l] = dq(ii, static_cast<Eigen::Index>(first + l));
    H& xd = w.qd[i];
    H& xdd = w.qdd[i];
    xd = H(0.0);
    xdd = H(0.0);
    for (int t = 0; t < 2; ++t) {
      const std::size_t at = static_cast<std::size_t>(t) * n + i;
      x.d[static_cast<std::size_t>(t)].v = tq[at];
      xd.d[static_cast<std::size_t>(t)].v = tqd ? tqd[at] : 0.0;
      xdd.d[static_cast<std::size_t>(t)].v = tqdd ? tqdd[at] : 0.0;
    }
  }
  for (std::size_t i = 0; i < m; ++i) {
    const auto ii = static_cast<Eigen::Index>(i);
    w.lambda[i] = H(lambda(ii));
    for (std::size_t l = 0; l < count; ++l)
      w.lambda[i].v.d[l] = dlambda(ii, static_cast<Eigen::Index>(first + l));
  }
  dynamics_residual<H, P>(w.mechanism, model.topology(), speed, w.q, w.qd, w.qdd, w.lambda, w.out,
                          w.kin);
  if (constraints && m > 0)
    constraint_residual<H, P>(w.mechanism, model.topology(), w.q, w.constraint, w.kin, true);
}

}  // namespace

void evaluate_tangent_derivative(const Model& model, Workspace& ws, std::span<const double> params,
                                 double speed, const Eigen::VectorXd& q,
                                 const Eigen::VectorXd& lambda, const Eigen::VectorXd& dq,
                                 const Eigen::VectorXd& dlambda, std::size_t var, Tangent& out) {
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  const auto ni = static_cast<Eigen::Index>(n), mi = static_cast<Eigen::Index>(m);
  auto& w = ws.h1;
  prepare(w, n, m);
  out.F.resize(ni);
  out.K.resize(ni, ni);
  out.C.resize(ni, ni);
  out.M.resize(ni, ni);
  out.Phi.resize(mi);
  out.A.resize(mi, ni);
  const std::size_t vars[1] = {var};
  const Eigen::MatrixXd dqm = dq, dlm = dlambda;
  // Two unit seeds of (q, qd, qdd) a pass along the outer lanes.
  std::vector<double> tq(2 * n), tqd(2 * n), tqdd(2 * n);
  for (std::size_t start = 0; start < 3 * n; start += 2) {
    std::fill(tq.begin(), tq.end(), 0.0);
    std::fill(tqd.begin(), tqd.end(), 0.0);
    std::fill(tqdd.begin(), tqdd.end(), 0.0);
    const std::size_t count = std::min<std::size_t>(2, 3 * n - start);
    for (std::size_t t = 0; t < count; ++t) {
      const std::size_t s = start + t;
      std::vector<double>& x = s < n ? tq : s < 2 * n ? tqd : tqdd;
      x[t * n + s % n] = 1.0;
    }
    hyper_pass(model, w, params, speed, q, lambda, tq.data(), tqd.data(), tqdd.data(), dqm, dlm,
               vars, 0, 1, start == 0, true);
    for (std::size_t r = 0; r < n; ++r) {
      const Hyper1& y = w.out[r];
      const auto ri = static_cast<Eigen::Index>(r);
      if (start == 0) out.F(ri) = y.v.d[0];
      for (std::size_t t = 0; t < count; ++t) {
        const std::size_t s = start + t;
        Eigen::MatrixXd& X = s < n ? out.K : s < 2 * n ? out.C : out.M;
        X(ri, static_cast<Eigen::Index>(s % n)) = -y.d[t].d[0];
      }
    }
    for (std::size_t r = 0; r < m; ++r) {
      const Hyper1& y = w.constraint[r];
      const auto ri = static_cast<Eigen::Index>(r);
      if (start == 0) out.Phi(ri) = y.v.d[0];
      for (std::size_t t = 0; t < count; ++t)
        if (start + t < n) out.A(ri, static_cast<Eigen::Index>(start + t)) = y.d[t].d[0];
    }
  }
}

namespace {

// One chunk of evaluate_contracted_derivative: variables vars[first, first + count) in the
// inner lanes of H, every mode in turn in the outer two.
template <class H>
void contract_chunk(const Model& model, Workspace& ws, std::span<const double> params, double speed,
                    const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                    const Eigen::VectorXcd& eigenvalues, const Eigen::MatrixXcd& right,
                    const Eigen::MatrixXcd& left, bool damped, const Eigen::MatrixXd& dq,
                    const Eigen::MatrixXd& dlambda, std::span<const std::size_t> vars,
                    std::size_t first, std::size_t count, ContractedDerivative& out) {
  using Inner = decltype(H{}.v);  // the parameters' scalar too
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  const std::size_t nm = static_cast<std::size_t>(eigenvalues.size()), nv = vars.size();
  auto& w = ws.hyper<H>();
  prepare(w, n, m);
  // The outer directions of mode j: real and imaginary parts of (phi, lambda phi, lambda^2 phi),
  // and of (psi, 0, 0) for the constraints' second pass; two columns of n each.
  auto& dir = ws.directions;
  dir.resize(8 * n);
  double* tq = dir.data();
  double* tqd = tq + 2 * n;
  double* tqdd = tqd + 2 * n;
  double* tl = tqdd + 2 * n;
  for (std::size_t j = 0; j < nm; ++j) {
    const auto jj = static_cast<Eigen::Index>(j);
    const std::complex<double> l = eigenvalues(jj);
    for (std::size_t i = 0; i < n; ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      const std::complex<double> p = right(ii, jj), lp = l * p, llp = l * lp;
      tq[i] = p.real();
      tq[n + i] = p.imag();
      tqd[i] = lp.real();
      tqd[n + i] = lp.imag();
      tqdd[i] = llp.real();
      tqdd[n + i] = llp.imag();
      tl[i] = left(ii, jj).real();
      tl[n + i] = left(ii, jj).imag();
    }
    hyper_pass(model, w, params, speed, q, lambda, tq, damped ? tqd : nullptr, tqdd, dq, dlambda,
               vars, first, count, j == 0, true);
    // d/de of d/dt H along t = re + i im is -(l^2 dM + l dC + dK) phi.
    for (std::size_t r = 0; r < n; ++r) {
      const H& y = w.out[r];
      for (std::size_t l2 = 0; l2 < count; ++l2)
        out.dP(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(j * nv + first + l2)) =
            -std::complex<double>(y.d[0].d[l2], y.d[1].d[l2]);
    }
    if (m == 0) continue;
    for (std::size_t r = 0; r < m; ++r) {
      const H& y = w.constraint[r];
      for (std::size_t l2 = 0; l2 < count; ++l2)
        out.dA_right(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(j * nv + first + l2)) =
            std::complex<double>(y.d[0].d[l2], y.d[1].d[l2]);
    }
    // dA psi: the cut-joint equations alone, along the left vector.
    for (std::size_t i = 0; i < n; ++i) {
      H& x = w.q[i];
      for (int t = 0; t < 2; ++t) {
        x.d[static_cast<std::size_t>(t)] = Inner(0.0);
        x.d[static_cast<std::size_t>(t)].v = tl[static_cast<std::size_t>(t) * n + i];
      }
    }
    constraint_residual<H, Inner>(w.mechanism, model.topology(), w.q, w.constraint, w.kin, false);
    for (std::size_t r = 0; r < m; ++r) {
      const H& y = w.constraint[r];
      for (std::size_t l2 = 0; l2 < count; ++l2)
        out.dA_left(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(j * nv + first + l2)) =
            std::complex<double>(y.d[0].d[l2], y.d[1].d[l2]);
    }
  }
}

}  // namespace

void evaluate_contracted_derivative(const Model& model, Workspace& ws,
                                    std::span<const double> params, double speed,
                                    const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                                    const Eigen::VectorXcd& eigenvalues,
                                    const Eigen::MatrixXcd& right, const Eigen::MatrixXcd& left,
                                    bool damped, const Eigen::MatrixXd& dq,
                                    const Eigen::MatrixXd& dlambda,
                                    std::span<const std::size_t> vars, ContractedDerivative& out) {
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  const std::size_t nm = static_cast<std::size_t>(eigenvalues.size()), nv = vars.size();
  const auto cols = static_cast<Eigen::Index>(nm * nv);
  out.dP.resize(static_cast<Eigen::Index>(n), cols);
  out.dA_right.resize(static_cast<Eigen::Index>(m), cols);
  out.dA_left.resize(static_cast<Eigen::Index>(m), cols);
  // Chunks of four variables, the last of one or two in a narrower scalar (a hyper-dual
  // operation costs about (inner width + 1) times a double one).
  for (std::size_t first = 0; first < nv;) {
    const std::size_t left_over = nv - first;
    const std::size_t count = std::min<std::size_t>(kVarLanes, left_over);
    if (count >= 3)
      contract_chunk<Hyper>(model, ws, params, speed, q, lambda, eigenvalues, right, left, damped,
                            dq, dlambda, vars, first, count, out);
    else if (count == 2)
      contract_chunk<Hyper2>(model, ws, params, speed, q, lambda, eigenvalues, right, left, damped,
                             dq, dlambda, vars, first, count, out);
    else
      contract_chunk<Hyper1>(model, ws, params, speed, q, lambda, eigenvalues, right, left, damped,
                             dq, dlambda, vars, first, count, out);
    first += count;
  }
}

}  // namespace spinvar
