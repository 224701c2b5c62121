#pragma once
// The derivative engine as it was before the lean scalars (Eigen AutoDiffScalar: one nested pass
// per design variable building the full dK, dC, dM), kept verbatim as an exactness reference for
// the tests only. Included by one test file; not part of the framework.
#include <Eigen/Dense>
#include <algorithm>
#include <complex>
#include <span>
#include <type_traits>
#include <vector>

#include "model/instantiate.hpp"
#include "spinvar/analysis/sensitivity.hpp"
#include "spinvar/kernel/autodiff.hpp"
#include "spinvar/kernel/dynamics.hpp"
#include "spinvar/kernel/reduction.hpp"
#include "spinvar/kernel/tangent.hpp"
#include "spinvar/model/model.hpp"

namespace spinvar::reference {

struct RefWorkspace {
  ScalarWorkspace<double> d;
  ScalarWorkspace<AD1> a1;
  ScalarWorkspace<AD2> a2;
  ScalarWorkspace<AD1X> x1;
  ScalarWorkspace<AD2X> x2;
};

namespace {

using D1 = Eigen::Matrix<double, 1, 1>;

template <class S>
void prepare(ScalarWorkspace<S>& w, std::size_t n, std::size_t m) {
  w.q.resize(n);
  w.qd.resize(n);
  w.qdd.resize(n);
  w.out.resize(n);
  w.lambda.resize(m);
  w.constraint.resize(m);
}

// Entries that never saw a seed carry no derivatives at all.
template <class Der>
double der_at(const Der& d, Eigen::Index i) {
  return i < d.size() ? d(i) : 0.0;
}

// Every input carries a full-length (zero) derivative vector. Eigen 3.4's AutoDiffScalar cannot
// resize an expression whose operands all have empty derivatives (make_coherent on an
// expression), so a sum like k (l - l0) + c * rate with c and rate constant silently drops the
// derivatives of the first term. The mechanism's constants get them as it is instantiated.
template <class S>
S constant(double v, int seeds) {
  if constexpr (std::is_same_v<S, double>)
    return v;
  else
    return S(v, S::DerType::Zero(seeds));
}

template <class S>
void set_constants(std::vector<S>& out, std::span<const double> v, int seeds = 0) {
  for (std::size_t j = 0; j < v.size(); ++j) out[j] = constant<S>(v[j], seeds);
}

// A nested scalar: value v with slope `slope` along the outer direction, no inner seeds.
template <class S2>
S2 constant2(double v, double slope, int seeds) {
  return S2(Dual(v, D1(slope)), S2::DerType::Constant(seeds, Dual(0.0)));
}

template <class S>
void build(const Model& model, ScalarWorkspace<S>& w, int seeds) {
  if constexpr (std::is_same_v<S, double>) {
    (void)seeds;
    detail::instantiate<S>(
        model.tape(), model.mechanism_template(), std::span<const S>(w.params), w.nodes,
        [](double x) { return x; }, w.mechanism);
  } else if constexpr (std::is_same_v<S, AD2> || std::is_same_v<S, AD2X>) {
    detail::instantiate<S>(
        model.tape(), model.mechanism_template(), std::span<const S>(w.params), w.nodes,
        [seeds](double x) { return constant2<S>(x, 0.0, seeds); }, w.mechanism);
  } else {
    detail::instantiate<S>(
        model.tape(), model.mechanism_template(), std::span<const S>(w.params), w.nodes,
        [seeds](double x) { return constant<S>(x, seeds); }, w.mechanism);
  }
  w.built_model = 0;  // seeded parameters: not reusable
}

// The mechanism at constant parameters p (no parameter seeds), built only if the workspace does
// not hold it already.
template <class S>
void build_at(const Model& model, ScalarWorkspace<S>& w, std::span<const double> p, int seeds) {
  if (w.built_model == model.id() && w.built_seeds == seeds &&
      std::equal(p.begin(), p.end(), w.built_params.begin(), w.built_params.end()))
    return;
  w.params.resize(p.size());
  set_constants(w.params, p, seeds);
  build(model, w, seeds);
  w.built_model = model.id();
  w.built_seeds = seeds;
  w.built_params.assign(p.begin(), p.end());
}

std::size_t constraints_of(const Model& model) {
  return static_cast<std::size_t>(model.topology().constraints);
}

std::span<const double> span_of(const Eigen::VectorXd& v) {
  return std::span<const double>(v.data(), static_cast<std::size_t>(v.size()));
}

bool small(const Model& model) { return model.coordinates() <= kSmallCoordinates; }

}  // namespace

inline void evaluate_residual(const Model& model, RefWorkspace& ws, std::span<const double> params,
                              double speed, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                              Eigen::VectorXd& F) {
  const std::size_t n = model.coordinates();
  auto& w = ws.d;
  prepare(w, n, static_cast<std::size_t>(lambda.size()));
  build_at(model, w, params, 0);
  set_constants(w.q, span_of(q));
  std::fill(w.qd.begin(), w.qd.end(), 0.0);
  std::fill(w.qdd.begin(), w.qdd.end(), 0.0);
  set_constants(w.lambda, span_of(lambda));
  dynamics_residual<double>(w.mechanism, model.topology(), speed, w.q, w.qd, w.qdd, w.lambda, w.out,
                            w.kin);
  F = Eigen::Map<const Eigen::VectorXd>(w.out.data(), static_cast<Eigen::Index>(n));
}

inline void evaluate_constraints(const Model& model, RefWorkspace& ws,
                                 std::span<const double> params, const Eigen::VectorXd& q,
                                 Eigen::VectorXd& Phi) {
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  auto& w = ws.d;
  prepare(w, n, m);
  build_at(model, w, params, 0);
  set_constants(w.q, span_of(q));
  constraint_residual<double>(w.mechanism, model.topology(), w.q, w.constraint, w.kin);
  Phi = Eigen::Map<const Eigen::VectorXd>(w.constraint.data(), static_cast<Eigen::Index>(m));
}

namespace {

template <class AD1>
void tangent(const Model& model, ScalarWorkspace<AD1>& w, std::span<const double> params,
             double speed, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda, bool full,
             Tangent& out) {
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  const auto ni = static_cast<Eigen::Index>(n), mi = static_cast<Eigen::Index>(m);
  const int seeds = static_cast<int>(full ? 3 * n : n);
  prepare(w, n, m);
  build_at(model, w, params, seeds);
  for (std::size_t i = 0; i < n; ++i) {
    const int k = static_cast<int>(i);
    w.q[i] = AD1(q(k), seeds, k);
    w.qd[i] = full ? AD1(0.0, seeds, static_cast<int>(n) + k) : constant<AD1>(0.0, seeds);
    w.qdd[i] = full ? AD1(0.0, seeds, 2 * static_cast<int>(n) + k) : constant<AD1>(0.0, seeds);
  }
  set_constants(w.lambda, m > 0 ? span_of(lambda) : std::span<const double>(), seeds);
  dynamics_residual<AD1>(w.mechanism, model.topology(), speed, w.q, w.qd, w.qdd, w.lambda, w.out,
                         w.kin);
  out.F.resize(ni);
  out.K.resize(ni, ni);
  if (full) {
    out.C.resize(ni, ni);
    out.M.resize(ni, ni);
  }
  for (Eigen::Index r = 0; r < ni; ++r) {
    const AD1& y = w.out[static_cast<std::size_t>(r)];
    out.F(r) = y.value();
    for (Eigen::Index c = 0; c < ni; ++c) {
      out.K(r, c) = -der_at(y.derivatives(), c);
      if (full) {
        out.C(r, c) = -der_at(y.derivatives(), ni + c);
        out.M(r, c) = -der_at(y.derivatives(), 2 * ni + c);
      }
    }
  }
  out.Phi.resize(mi);
  out.A.resize(mi, ni);
  if (m == 0) return;
  constraint_residual<AD1>(w.mechanism, model.topology(), w.q, w.constraint, w.kin, true);
  for (Eigen::Index r = 0; r < mi; ++r) {
    const AD1& y = w.constraint[static_cast<std::size_t>(r)];
    out.Phi(r) = y.value();
    for (Eigen::Index c = 0; c < ni; ++c) out.A(r, c) = der_at(y.derivatives(), c);
  }
}

}  // namespace

inline void evaluate_tangent(const Model& model, RefWorkspace& ws, std::span<const double> params,
                             double speed, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                             bool full, Tangent& out) {
  if (small(model))
    tangent(model, ws.a1, params, speed, q, lambda, full, out);
  else
    tangent(model, ws.x1, params, speed, q, lambda, full, out);
}

namespace {

template <class AD1>
void parameter_jacobian(const Model& model, ScalarWorkspace<AD1>& w, std::size_t chunk,
                        std::span<const double> params, double speed, const Eigen::VectorXd& q,
                        const Eigen::VectorXd& lambda, std::span<const std::size_t> vars,
                        Eigen::MatrixXd& Fb, Eigen::MatrixXd& Phib) {
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  prepare(w, n, m);
  w.params.resize(params.size());
  Fb.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(vars.size()));
  Phib.resize(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(vars.size()));
  // Chunks of at most `chunk` seeds.
  for (std::size_t start = 0; start < vars.size(); start += chunk) {
    const std::size_t count = std::min<std::size_t>(chunk, vars.size() - start);
    const int seeds = static_cast<int>(count);
    set_constants(w.params, params, seeds);
    // Added, not assigned: a variable listed twice gets both seeds (both columns).
    for (std::size_t s = 0; s < count; ++s)
      w.params[vars[start + s]].derivatives()(static_cast<Eigen::Index>(s)) += 1.0;
    build(model, w, seeds);
    set_constants(w.q, span_of(q), seeds);
    std::fill(w.qd.begin(), w.qd.end(), constant<AD1>(0.0, seeds));
    std::fill(w.qdd.begin(), w.qdd.end(), constant<AD1>(0.0, seeds));
    set_constants(w.lambda, m > 0 ? span_of(lambda) : std::span<const double>(), seeds);
    dynamics_residual<AD1>(w.mechanism, model.topology(), speed, w.q, w.qd, w.qdd, w.lambda, w.out,
                           w.kin);
    for (std::size_t r = 0; r < n; ++r)
      for (std::size_t s = 0; s < count; ++s)
        Fb(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(start + s)) =
            der_at(w.out[r].derivatives(), static_cast<Eigen::Index>(s));
    if (m == 0) continue;
    constraint_residual<AD1>(w.mechanism, model.topology(), w.q, w.constraint, w.kin, true);
    for (std::size_t r = 0; r < m; ++r)
      for (std::size_t s = 0; s < count; ++s)
        Phib(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(start + s)) =
            der_at(w.constraint[r].derivatives(), static_cast<Eigen::Index>(s));
  }
}

}  // namespace

inline void evaluate_parameter_jacobian(const Model& model, RefWorkspace& ws,
                                        std::span<const double> params, double speed,
                                        const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                                        std::span<const std::size_t> vars, Eigen::MatrixXd& Fb,
                                        Eigen::MatrixXd& Phib) {
  if (small(model))
    parameter_jacobian(model, ws.a1, kMaxDerivatives, params, speed, q, lambda, vars, Fb, Phib);
  else
    parameter_jacobian(model, ws.x1, std::max<std::size_t>(vars.size(), 1), params, speed, q,
                       lambda, vars, Fb, Phib);
}

namespace {

template <class AD2>
void tangent_derivative(const Model& model, ScalarWorkspace<AD2>& w, std::span<const double> params,
                        double speed, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                        const Eigen::VectorXd& dq, const Eigen::VectorXd& dlambda, std::size_t var,
                        Tangent& out) {
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  const auto ni = static_cast<Eigen::Index>(n), mi = static_cast<Eigen::Index>(m);
  const int seeds = static_cast<int>(3 * n);
  prepare(w, n, m);
  w.params.resize(params.size());
  for (std::size_t j = 0; j < params.size(); ++j)
    w.params[j] = constant2<AD2>(params[j], j == var ? 1.0 : 0.0, seeds);
  build(model, w, seeds);
  for (std::size_t i = 0; i < n; ++i) {
    const int k = static_cast<int>(i);
    w.q[i] = AD2(Dual(q(k), D1(dq(k))), seeds, k);
    w.qd[i] = AD2(Dual(0.0), seeds, static_cast<int>(n) + k);
    w.qdd[i] = AD2(Dual(0.0), seeds, 2 * static_cast<int>(n) + k);
  }
  for (std::size_t i = 0; i < m; ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    w.lambda[i] = constant2<AD2>(lambda(k), dlambda(k), seeds);
  }
  dynamics_residual<AD2>(w.mechanism, model.topology(), speed, w.q, w.qd, w.qdd, w.lambda, w.out,
                         w.kin);
  out.F.resize(ni);
  out.K.resize(ni, ni);
  out.C.resize(ni, ni);
  out.M.resize(ni, ni);
  auto slope = [](const AD2& y, Eigen::Index i) {
    const auto& d = y.derivatives();
    return i < d.size() ? d(i).derivatives()(0) : 0.0;
  };
  for (Eigen::Index r = 0; r < ni; ++r) {
    const AD2& y = w.out[static_cast<std::size_t>(r)];
    out.F(r) = y.value().derivatives()(0);
    for (Eigen::Index c = 0; c < ni; ++c) {
      out.K(r, c) = -slope(y, c);
      out.C(r, c) = -slope(y, ni + c);
      out.M(r, c) = -slope(y, 2 * ni + c);
    }
  }
  out.Phi.resize(mi);
  out.A.resize(mi, ni);
  if (m == 0) return;
  constraint_residual<AD2>(w.mechanism, model.topology(), w.q, w.constraint, w.kin, true);
  for (Eigen::Index r = 0; r < mi; ++r) {
    const AD2& y = w.constraint[static_cast<std::size_t>(r)];
    out.Phi(r) = y.value().derivatives()(0);
    for (Eigen::Index c = 0; c < ni; ++c) out.A(r, c) = slope(y, c);
  }
}

}  // namespace

inline void evaluate_tangent_derivative(const Model& model, RefWorkspace& ws,
                                        std::span<const double> params, double speed,
                                        const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                                        const Eigen::VectorXd& dq, const Eigen::VectorXd& dlambda,
                                        std::size_t var, Tangent& out) {
  if (small(model))
    tangent_derivative(model, ws.a2, params, speed, q, lambda, dq, dlambda, var, out);
  else
    tangent_derivative(model, ws.x2, params, speed, q, lambda, dq, dlambda, var, out);
}

inline Sensitivity sensitivities(const Model& model, RefWorkspace& ws,
                                 std::span<const double> params, double speed,
                                 const Equilibrium& eq, const Linearisation& lin,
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

}  // namespace spinvar::reference
