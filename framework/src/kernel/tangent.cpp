// The residual, the constraints and the first derivatives (the tangent matrices).
#include "spinvar/kernel/tangent.hpp"

#include <algorithm>
#include <complex>
#include <type_traits>
#include <vector>

#include "kernel/tangent.hxx"
#include "spinvar/common/contract.hpp"
#include "spinvar/kernel/dynamics.hpp"

namespace spinvar {

using namespace tangent_detail;

void evaluate_residual(const Model& model, Workspace& ws, std::span<const double> params,
                       double speed, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                       Eigen::VectorXd& F) {
  const std::size_t n = model.coordinates();
  SPINVAR_DEMAND(static_cast<std::size_t>(q.size()) == n);
  SPINVAR_DEMAND(params.size() == model.parameters().size());
  auto& w = ws.d;
  prepare(w, n, static_cast<std::size_t>(lambda.size()));
  build_at(model, w, params);
  std::copy(q.data(), q.data() + n, w.q.begin());
  std::fill(w.qd.begin(), w.qd.end(), 0.0);
  std::fill(w.qdd.begin(), w.qdd.end(), 0.0);
  std::copy(lambda.data(), lambda.data() + lambda.size(), w.lambda.begin());
  dynamics_residual<double>(w.mechanism, model.topology(), speed, w.q, w.qd, w.qdd, w.lambda, w.out,
                            w.kin);
  F = Eigen::Map<const Eigen::VectorXd>(w.out.data(), static_cast<Eigen::Index>(n));
}

void evaluate_residual(const Model& model, Workspace& ws, std::span<const double> params,
                       double speed, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                       Eigen::VectorXd& F, Eigen::VectorXd& Phi) {
  evaluate_residual(model, ws, params, speed, q, lambda, F);
  const std::size_t m = constraints_of(model);
  auto& w = ws.d;
  prepare(w, model.coordinates(), m);
  // The positions of the residual's pass at this very q.
  constraint_residual<double>(w.mechanism, model.topology(), w.q, w.constraint, w.kin, true);
  Phi = Eigen::Map<const Eigen::VectorXd>(w.constraint.data(), static_cast<Eigen::Index>(m));
}

void evaluate_constraints(const Model& model, Workspace& ws, std::span<const double> params,
                          const Eigen::VectorXd& q, Eigen::VectorXd& Phi) {
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  auto& w = ws.d;
  prepare(w, n, m);
  build_at(model, w, params);
  std::copy(q.data(), q.data() + n, w.q.begin());
  constraint_residual<double>(w.mechanism, model.topology(), w.q, w.constraint, w.kin);
  Phi = Eigen::Map<const Eigen::VectorXd>(w.constraint.data(), static_cast<Eigen::Index>(m));
}

namespace {

// One pass of the coordinate seeds [start, start + count) of tangent_passes, in W lanes: F, K
// and (with `constraints`) Phi and A.
template <int W>
void coordinate_pass(const Model& model, Workspace& ws, std::span<const double> params,
                     double speed, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                     std::size_t start, std::size_t count, bool constraints, Tangent& out) {
  using F = FwdOf<W>;
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  auto& w = ws.forward<W>();
  prepare(w, n, m);
  build_at(model, w, params);
  set_state(w, q, lambda);
  for (std::size_t l = 0; l < count; ++l) w.q[start + l].d[l] = 1.0;
  dynamics_residual<F, double>(w.mechanism, model.topology(), speed, w.q, w.qd, w.qdd, w.lambda,
                               w.out, w.kin);
  for (std::size_t r = 0; r < n; ++r) {
    const F& y = w.out[r];
    const auto ri = static_cast<Eigen::Index>(r);
    if (start == 0) out.F(ri) = y.v;
    for (std::size_t l = 0; l < count; ++l)
      out.K(ri, static_cast<Eigen::Index>(start + l)) = -y.d[l];
  }
  if (!constraints || m == 0) return;
  constraint_residual<F, double>(w.mechanism, model.topology(), w.q, w.constraint, w.kin, true);
  for (std::size_t r = 0; r < m; ++r) {
    const F& y = w.constraint[r];
    const auto ri = static_cast<Eigen::Index>(r);
    if (start == 0) out.Phi(ri) = y.v;
    for (std::size_t l = 0; l < count; ++l)
      out.A(ri, static_cast<Eigen::Index>(start + l)) = y.d[l];
  }
}

// One pass of the rate and acceleration seeds [start, start + count) of tangent_passes (seed s
// < d: qd along direction s; else qdd along s - d), in W lanes. The positions carry no seed, so
// they are Plain: the lanes a full pass would give, less the zero ones.
template <int W>
void motion_pass(const Model& model, Workspace& ws, std::span<const double> params, double speed,
                 const Eigen::VectorXd& q, const Eigen::VectorXd& lambda, std::size_t start,
                 std::size_t count, std::size_t d, const Eigen::MatrixXd* B, Eigen::MatrixXd& CB,
                 Eigen::MatrixXd& MB) {
  using F = FwdOf<W>;
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  auto& w = ws.motion<W>();
  prepare(w, n, m);
  build_at(model, w, params);
  set_state(w, q, lambda);
  for (std::size_t l = 0; l < count; ++l) {
    const std::size_t s = start + l;
    const std::size_t j = s < d ? s : s - d;
    std::vector<F>& x = s < d ? w.qd : w.qdd;
    if (!B) {
      x[j].d[l] = 1.0;
      continue;
    }
    for (std::size_t i = 0; i < n; ++i)
      x[i].d[l] = (*B)(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
  }
  dynamics_residual<F, double, Plain>(w.mechanism, model.topology(), speed, w.q, w.qd, w.qdd,
                                      w.lambda, w.out, w.kin);
  for (std::size_t r = 0; r < n; ++r) {
    const F& y = w.out[r];
    const auto ri = static_cast<Eigen::Index>(r);
    for (std::size_t l = 0; l < count; ++l) {
      const std::size_t s = start + l;
      if (s < d)
        CB(ri, static_cast<Eigen::Index>(s)) = -y.d[l];
      else
        MB(ri, static_cast<Eigen::Index>(s - d)) = -y.d[l];
    }
  }
}

// The seeded passes both tangents share, at constant parameters: q (F, K and, with
// `constraints`, Phi and A), then qd and qdd along `d` directions, the columns of *B or (B null)
// the unit vectors, giving C B and M B in CB and MB. Each lane is computed on its own, so the
// passes' widths change the cost, never a rounding.
void tangent_passes(const Model& model, Workspace& ws, std::span<const double> params, double speed,
                    const Eigen::VectorXd& q, const Eigen::VectorXd& lambda, std::size_t d,
                    const Eigen::MatrixXd* B, bool constraints, Tangent& out, Eigen::MatrixXd& CB,
                    Eigen::MatrixXd& MB) {
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  const auto ni = static_cast<Eigen::Index>(n), di = static_cast<Eigen::Index>(d);
  out.F.resize(ni);
  out.K.resize(ni, ni);
  CB.resize(ni, di);
  MB.resize(ni, di);
  if (constraints) {
    out.Phi.resize(static_cast<Eigen::Index>(m));
    out.A.resize(static_cast<Eigen::Index>(m), ni);
  }
  for_each_pass(n, [&](auto w, std::size_t start, std::size_t count) {
    coordinate_pass<decltype(w)::value>(model, ws, params, speed, q, lambda, start, count,
                                        constraints, out);
  });
  for_each_pass(2 * d, [&](auto w, std::size_t start, std::size_t count) {
    motion_pass<decltype(w)::value>(model, ws, params, speed, q, lambda, start, count, d, B, CB,
                                    MB);
  });
}

// Phi and A = dPhi/dq, from the cut-joint equations alone, seeds [start, start + count).
template <int W>
void constraint_pass(const Model& model, Workspace& ws, std::span<const double> params,
                     const Eigen::VectorXd& q, std::size_t start, std::size_t count, Tangent& out) {
  using F = FwdOf<W>;
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  auto& w = ws.forward<W>();
  prepare(w, n, m);
  build_at(model, w, params);
  for (std::size_t i = 0; i < n; ++i) w.q[i] = F(q(static_cast<Eigen::Index>(i)));
  for (std::size_t l = 0; l < count; ++l) w.q[start + l].d[l] = 1.0;
  constraint_residual<F, double>(w.mechanism, model.topology(), w.q, w.constraint, w.kin, false);
  for (std::size_t r = 0; r < m; ++r) {
    const auto ri = static_cast<Eigen::Index>(r);
    if (start == 0) out.Phi(ri) = w.constraint[r].v;
    for (std::size_t l = 0; l < count; ++l)
      out.A(ri, static_cast<Eigen::Index>(start + l)) = w.constraint[r].d[l];
  }
}

}  // namespace

void evaluate_tangent(const Model& model, Workspace& ws, std::span<const double> params,
                      double speed, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                      bool full, Tangent& out) {
  const std::size_t n = model.coordinates();
  SPINVAR_DEMAND(static_cast<std::size_t>(q.size()) == n);
  SPINVAR_DEMAND(params.size() == model.parameters().size());
  // Without `full`, C and M are left as they were.
  Eigen::MatrixXd none_c, none_m;
  tangent_passes(model, ws, params, speed, q, lambda, full ? n : 0, nullptr, true, out,
                 full ? out.C : none_c, full ? out.M : none_m);
}

void evaluate_reduced_tangent(const Model& model, Workspace& ws, std::span<const double> params,
                              double speed, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                              const std::vector<int>& preferred, Tangent& out, Reduction& red) {
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  if (m == 0) {
    evaluate_tangent(model, ws, params, speed, q, lambda, true, out);
    out.CR.resize(0, 0);
    out.MR.resize(0, 0);
    reduce(out.A, n, preferred, red, ws.reduction);
    return;
  }
  // A first, for the reduction that the rates and accelerations are seeded along.
  out.Phi.resize(static_cast<Eigen::Index>(m));
  out.A.resize(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(n));
  for_each_pass(n, [&](auto w, std::size_t start, std::size_t count) {
    constraint_pass<decltype(w)::value>(model, ws, params, q, start, count, out);
  });
  reduce(out.A, n, preferred, red, ws.reduction);
  out.C.resize(0, 0);
  out.M.resize(0, 0);
  // Seeds: the n coordinates (K), then qd along each column of R (C R), then qdd (M R).
  tangent_passes(model, ws, params, speed, q, lambda,
                 red.valid ? static_cast<std::size_t>(red.R.cols()) : 0, &red.R, false, out, out.CR,
                 out.MR);
}

}  // namespace spinvar
