#include "spinvar/tangent.hpp"

#include "spinvar/dynamics.hpp"

namespace spinvar {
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
// derivatives of the first term.
template <class S>
S constant(double v, int seeds);
template <>
double constant<double>(double v, int) {
  return v;
}
template <>
AD1 constant<AD1>(double v, int seeds) {
  return AD1(v, Derivatives::Zero(seeds));
}

template <class S>
void set_constants(std::vector<S>& out, std::span<const double> v, int seeds = 0) {
  for (std::size_t j = 0; j < v.size(); ++j) out[j] = constant<S>(v[j], seeds);
}

using Derivatives2 = Eigen::Matrix<Dual, Eigen::Dynamic, 1, 0, kMaxDerivatives, 1>;
AD2 constant2(double v, double slope, int seeds) {
  return AD2(Dual(v, D1(slope)), Derivatives2::Constant(seeds, Dual(0.0)));
}

// The same for the literals a plugin writes into its mechanism (S(12), Identity(), ...): a
// product of two empty-derivative scalars next to a full one is exactly what Eigen cannot mend.
void coerce(AD1& x, int seeds) {
  if (x.derivatives().size() == 0) x.derivatives() = Derivatives::Zero(seeds);
}
void coerce(AD2& x, int seeds) {
  if (x.derivatives().size() == 0) x.derivatives() = Derivatives2::Constant(seeds, Dual(0.0));
}
template <class S, int R, int C>
void coerce(Eigen::Matrix<S, R, C>& m, int seeds) {
  for (Eigen::Index i = 0; i < m.size(); ++i) coerce(m.data()[i], seeds);
}
template <class S>
void coerce(Mechanism<S>& m, int seeds) {
  coerce(m.gravity, seeds);
  for (Body<S>& b : m.bodies) {
    coerce(b.joint_point, seeds);
    coerce(b.joint_axis, seeds);
    coerce(b.mass, seeds);
    coerce(b.com, seeds);
    coerce(b.inertia, seeds);
  }
  for (SpringDamper<S>& f : m.forces) {
    coerce(f.point_a, seeds);
    coerce(f.point_b, seeds);
    coerce(f.stiffness, seeds);
    coerce(f.free_length, seeds);
    coerce(f.damping, seeds);
  }
  for (CutJoint<S>& c : m.cut_joints) {
    coerce(c.point_a, seeds);
    coerce(c.point_b, seeds);
    coerce(c.length, seeds);
  }
}

std::size_t constraints_of(const Model& model) {
  return static_cast<std::size_t>(model.topology().constraints);
}

std::span<const double> span_of(const Eigen::VectorXd& v) {
  return std::span<const double>(v.data(), static_cast<std::size_t>(v.size()));
}

}  // namespace

void evaluate_residual(const Model& model, Workspace& ws, std::span<const double> params,
                       double speed, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                       Eigen::VectorXd& F) {
  const std::size_t n = model.coordinates();
  auto& w = ws.d;
  prepare(w, n, static_cast<std::size_t>(lambda.size()));
  model.plugin().build(params, w.mechanism);
  set_constants(w.q, span_of(q));
  std::fill(w.qd.begin(), w.qd.end(), 0.0);
  std::fill(w.qdd.begin(), w.qdd.end(), 0.0);
  set_constants(w.lambda, span_of(lambda));
  dynamics_residual<double>(w.mechanism, model.topology(), speed, w.q, w.qd, w.qdd, w.lambda, w.out,
                            w.kin);
  F = Eigen::Map<const Eigen::VectorXd>(w.out.data(), static_cast<Eigen::Index>(n));
}

void evaluate_constraints(const Model& model, Workspace& ws, std::span<const double> params,
                          const Eigen::VectorXd& q, Eigen::VectorXd& Phi) {
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  auto& w = ws.d;
  prepare(w, n, m);
  model.plugin().build(params, w.mechanism);
  set_constants(w.q, span_of(q));
  constraint_residual<double>(w.mechanism, model.topology(), w.q, w.constraint, w.kin);
  Phi = Eigen::Map<const Eigen::VectorXd>(w.constraint.data(), static_cast<Eigen::Index>(m));
}

void evaluate_tangent(const Model& model, Workspace& ws, std::span<const double> params,
                      double speed, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                      bool full, Tangent& out) {
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  const auto ni = static_cast<Eigen::Index>(n), mi = static_cast<Eigen::Index>(m);
  const int seeds = static_cast<int>(full ? 3 * n : n);
  auto& w = ws.a1;
  prepare(w, n, m);
  w.params.resize(params.size());
  set_constants(w.params, params, seeds);
  model.plugin().build(std::span<const AD1>(w.params), w.mechanism);
  coerce(w.mechanism, seeds);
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

void evaluate_parameter_jacobian(const Model& model, Workspace& ws, std::span<const double> params,
                                 double speed, const Eigen::VectorXd& q,
                                 const Eigen::VectorXd& lambda, std::span<const std::size_t> vars,
                                 Eigen::MatrixXd& Fb, Eigen::MatrixXd& Phib) {
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  auto& w = ws.a1;
  prepare(w, n, m);
  w.params.resize(params.size());
  Fb.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(vars.size()));
  Phib.resize(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(vars.size()));
  // Chunks of at most kMaxDerivatives seeds.
  for (std::size_t start = 0; start < vars.size(); start += kMaxDerivatives) {
    const std::size_t count = std::min<std::size_t>(kMaxDerivatives, vars.size() - start);
    const int seeds = static_cast<int>(count);
    set_constants(w.params, params, seeds);
    for (std::size_t s = 0; s < count; ++s)
      w.params[vars[start + s]] = AD1(params[vars[start + s]], seeds, static_cast<int>(s));
    model.plugin().build(std::span<const AD1>(w.params), w.mechanism);
    coerce(w.mechanism, seeds);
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

void evaluate_tangent_derivative(const Model& model, Workspace& ws, std::span<const double> params,
                                 double speed, const Eigen::VectorXd& q,
                                 const Eigen::VectorXd& lambda, const Eigen::VectorXd& dq,
                                 const Eigen::VectorXd& dlambda, std::size_t var, Tangent& out) {
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  const auto ni = static_cast<Eigen::Index>(n), mi = static_cast<Eigen::Index>(m);
  const int seeds = static_cast<int>(3 * n);
  auto& w = ws.a2;
  prepare(w, n, m);
  w.params.resize(params.size());
  for (std::size_t j = 0; j < params.size(); ++j)
    w.params[j] = constant2(params[j], j == var ? 1.0 : 0.0, seeds);
  model.plugin().build(std::span<const AD2>(w.params), w.mechanism);
  coerce(w.mechanism, seeds);
  for (std::size_t i = 0; i < n; ++i) {
    const int k = static_cast<int>(i);
    w.q[i] = AD2(Dual(q(k), D1(dq(k))), seeds, k);
    w.qd[i] = AD2(Dual(0.0), seeds, static_cast<int>(n) + k);
    w.qdd[i] = AD2(Dual(0.0), seeds, 2 * static_cast<int>(n) + k);
  }
  for (std::size_t i = 0; i < m; ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    w.lambda[i] = constant2(lambda(k), dlambda(k), seeds);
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

}  // namespace spinvar
