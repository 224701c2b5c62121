#include "spinvar/tangent.hpp"

#include "spinvar/dynamics.hpp"

namespace spinvar {
namespace {

template <class S>
void prepare(ScalarWorkspace<S>& w, std::size_t n) {
  w.q.resize(n);
  w.qd.resize(n);
  w.qdd.resize(n);
  w.out.resize(n);
}

// Reads d out / d seed as a dense block; entries that never saw a seed have no derivatives.
template <class Der>
double der_at(const Der& d, Eigen::Index i) {
  return i < d.size() ? d(i) : 0.0;
}

}  // namespace

void evaluate_residual(const Model& model, Workspace& ws, std::span<const double> params,
                       double speed, const Eigen::VectorXd& q, Eigen::VectorXd& F) {
  const std::size_t n = model.coordinates();
  auto& w = ws.d;
  prepare(w, n);
  model.plugin().build(params, w.mechanism);
  for (std::size_t i = 0; i < n; ++i) {
    w.q[i] = q(static_cast<Eigen::Index>(i));
    w.qd[i] = 0.0;
    w.qdd[i] = 0.0;
  }
  dynamics_residual<double>(w.mechanism, model.topology(), speed, w.q, w.qd, w.qdd, {}, w.out,
                            w.kin);
  F = Eigen::Map<const Eigen::VectorXd>(w.out.data(), static_cast<Eigen::Index>(n));
}

void evaluate_tangent(const Model& model, Workspace& ws, std::span<const double> params,
                      double speed, const Eigen::VectorXd& q, bool full, Tangent& out) {
  const std::size_t n = model.coordinates();
  const auto ni = static_cast<Eigen::Index>(n);
  const int seeds = static_cast<int>(full ? 3 * n : n);
  auto& w = ws.a1;
  prepare(w, n);
  w.params.resize(params.size());
  for (std::size_t j = 0; j < params.size(); ++j) w.params[j] = AD1(params[j]);
  model.plugin().build(std::span<const AD1>(w.params), w.mechanism);
  for (std::size_t i = 0; i < n; ++i) {
    const int k = static_cast<int>(i);
    w.q[i] = AD1(q(k), seeds, k);
    w.qd[i] = full ? AD1(0.0, seeds, static_cast<int>(n) + k) : AD1(0.0);
    w.qdd[i] = full ? AD1(0.0, seeds, 2 * static_cast<int>(n) + k) : AD1(0.0);
  }
  dynamics_residual<AD1>(w.mechanism, model.topology(), speed, w.q, w.qd, w.qdd, {}, w.out,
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
}

void evaluate_parameter_jacobian(const Model& model, Workspace& ws,
                                 std::span<const double> params, double speed,
                                 const Eigen::VectorXd& q, std::span<const std::size_t> vars,
                                 Eigen::MatrixXd& Fb) {
  const std::size_t n = model.coordinates();
  auto& w = ws.a1;
  prepare(w, n);
  w.params.resize(params.size());
  Fb.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(vars.size()));
  // Chunks of at most kMaxDerivatives seeds.
  for (std::size_t start = 0; start < vars.size(); start += kMaxDerivatives) {
    const std::size_t count = std::min<std::size_t>(kMaxDerivatives, vars.size() - start);
    for (std::size_t j = 0; j < params.size(); ++j) w.params[j] = AD1(params[j]);
    for (std::size_t s = 0; s < count; ++s)
      w.params[vars[start + s]] =
          AD1(params[vars[start + s]], static_cast<int>(count), static_cast<int>(s));
    model.plugin().build(std::span<const AD1>(w.params), w.mechanism);
    for (std::size_t i = 0; i < n; ++i) {
      w.q[i] = AD1(q(static_cast<Eigen::Index>(i)));
      w.qd[i] = AD1(0.0);
      w.qdd[i] = AD1(0.0);
    }
    dynamics_residual<AD1>(w.mechanism, model.topology(), speed, w.q, w.qd, w.qdd, {}, w.out,
                           w.kin);
    for (std::size_t r = 0; r < n; ++r)
      for (std::size_t s = 0; s < count; ++s)
        Fb(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(start + s)) =
            der_at(w.out[r].derivatives(), static_cast<Eigen::Index>(s));
  }
}

void evaluate_tangent_derivative(const Model& model, Workspace& ws,
                                 std::span<const double> params, double speed,
                                 const Eigen::VectorXd& q, const Eigen::VectorXd& dq,
                                 std::size_t var, Tangent& out) {
  const std::size_t n = model.coordinates();
  const auto ni = static_cast<Eigen::Index>(n);
  const int seeds = static_cast<int>(3 * n);
  auto& w = ws.a2;
  prepare(w, n);
  w.params.resize(params.size());
  using D1 = Eigen::Matrix<double, 1, 1>;
  for (std::size_t j = 0; j < params.size(); ++j)
    w.params[j] = AD2(Dual(params[j], D1(j == var ? 1.0 : 0.0)));
  model.plugin().build(std::span<const AD2>(w.params), w.mechanism);
  for (std::size_t i = 0; i < n; ++i) {
    const int k = static_cast<int>(i);
    w.q[i] = AD2(Dual(q(k), D1(dq(k))), seeds, k);
    w.qd[i] = AD2(Dual(0.0), seeds, static_cast<int>(n) + k);
    w.qdd[i] = AD2(Dual(0.0), seeds, 2 * static_cast<int>(n) + k);
  }
  dynamics_residual<AD2>(w.mechanism, model.topology(), speed, w.q, w.qd, w.qdd, {}, w.out,
                         w.kin);
  out.F.resize(ni);
  out.K.resize(ni, ni);
  out.C.resize(ni, ni);
  out.M.resize(ni, ni);
  for (Eigen::Index r = 0; r < ni; ++r) {
    const AD2& y = w.out[static_cast<std::size_t>(r)];
    out.F(r) = y.value().derivatives()(0);
    const auto& d = y.derivatives();
    auto slope = [&](Eigen::Index i) { return i < d.size() ? d(i).derivatives()(0) : 0.0; };
    for (Eigen::Index c = 0; c < ni; ++c) {
      out.K(r, c) = -slope(c);
      out.C(r, c) = -slope(ni + c);
      out.M(r, c) = -slope(2 * ni + c);
    }
  }
}

}  // namespace spinvar
