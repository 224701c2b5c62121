#include "spinvar/tangent.hpp"

#include <algorithm>
#include <complex>
#include <type_traits>
#include <vector>

#include "instantiate.hpp"
#include "spinvar/dynamics.hpp"

namespace spinvar {
namespace {

template <class W>
void prepare(W& w, std::size_t n, std::size_t m) {
  if (w.q.size() == n && w.lambda.size() == m) return;  // sized by the last call
  w.q.resize(n);
  w.qd.resize(n);
  w.qdd.resize(n);
  w.out.resize(n);
  w.lambda.resize(m);
  w.constraint.resize(m);
}

// The mechanism at the parameters in w.params (constants lifted to the parameter scalar with
// zero lanes).
template <class W>
void build(const Model& model, W& w) {
  using P = typename W::Param;
  detail::instantiate<P>(
      model, std::span<const P>(w.params), w.nodes, [](double x) { return P(x); }, w.mechanism);
  w.built_model = 0;  // possibly seeded parameters: not reusable
}

// The mechanism at constant parameters p (no parameter seeds), built only if the workspace does
// not hold it already.
template <class W>
void build_at(const Model& model, W& w, std::span<const double> p) {
  using P = typename W::Param;
  if (w.built_model == model.id() &&
      std::equal(p.begin(), p.end(), w.built_params.begin(), w.built_params.end()))
    return;
  w.params.resize(p.size());
  for (std::size_t j = 0; j < p.size(); ++j) w.params[j] = P(p[j]);
  build(model, w);
  w.built_model = model.id();
  w.built_params.assign(p.begin(), p.end());
}

// A pass's unseeded state at (q, lambda): the positions in the workspace's position scalar, the
// multipliers in its scalar, rates and accelerations zero (w sized by prepare).
template <class W>
void set_state(W& w, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda) {
  using S = typename std::decay_t<decltype(w.qd)>::value_type;
  using X = typename std::decay_t<decltype(w.q)>::value_type;
  for (std::size_t i = 0; i < w.lambda.size(); ++i)
    w.lambda[i] = S(lambda(static_cast<Eigen::Index>(i)));
  for (std::size_t i = 0; i < w.q.size(); ++i) {
    w.q[i] = X(q(static_cast<Eigen::Index>(i)));
    w.qd[i] = S(0.0);
    w.qdd[i] = S(0.0);
  }
}

// f(std::integral_constant<int, W>{}, start, count) for each first-derivative pass over `seeds`
// seeds, in order: W = 8, 4, 2 or 1 lanes, the narrowest its remaining seeds fill. A pass costs
// about (lanes + 1) double evaluations, so 5 or 6 seeds take 4 + 1 or 4 + 2 rather than 8.
template <class F>
void for_each_pass(std::size_t seeds, F&& f) {
  for (std::size_t start = 0; start < seeds;) {
    const std::size_t left = seeds - start;
    const std::size_t width = left >= 7 ? 8 : left >= 3 ? 4 : left;
    const std::size_t count = std::min(width, left);
    switch (width) {
      case 8:
        f(std::integral_constant<int, 8>{}, start, count);
        break;
      case 4:
        f(std::integral_constant<int, 4>{}, start, count);
        break;
      case 2:
        f(std::integral_constant<int, 2>{}, start, count);
        break;
      default:
        f(std::integral_constant<int, 1>{}, start, count);
    }
    start += count;
  }
}

std::size_t constraints_of(const Model& model) {
  return static_cast<std::size_t>(model.topology().constraints);
}

}  // namespace

void evaluate_residual(const Model& model, Workspace& ws, std::span<const double> params,
                       double speed, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                       Eigen::VectorXd& F) {
  const std::size_t n = model.coordinates();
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

namespace {

// Columns [start, start + count) of evaluate_parameter_jacobian, in W lanes.
template <int W>
void parameter_pass(const Model& model, Workspace& ws, std::span<const double> params, double speed,
                    const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                    std::span<const std::size_t> vars, std::size_t start, std::size_t count,
                    Eigen::MatrixXd& Fb, Eigen::MatrixXd& Phib) {
  using F = FwdOf<W>;
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  auto& w = ws.forward_params<W>();
  prepare(w, n, m);
  w.params.resize(params.size());
  for (std::size_t j = 0; j < params.size(); ++j) w.params[j] = F(params[j]);
  // Added, not assigned: a variable listed twice gets both seeds (both columns).
  for (std::size_t l = 0; l < count; ++l) w.params[vars[start + l]].d[l] += 1.0;
  build(model, w);
  set_state(w, q, lambda);
  dynamics_residual<F>(w.mechanism, model.topology(), speed, w.q, w.qd, w.qdd, w.lambda, w.out,
                       w.kin);
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t l = 0; l < count; ++l)
      Fb(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(start + l)) = w.out[r].d[l];
  if (m == 0) return;
  constraint_residual<F>(w.mechanism, model.topology(), w.q, w.constraint, w.kin, true);
  for (std::size_t r = 0; r < m; ++r)
    for (std::size_t l = 0; l < count; ++l)
      Phib(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(start + l)) =
          w.constraint[r].d[l];
}

}  // namespace

void evaluate_parameter_jacobian(const Model& model, Workspace& ws, std::span<const double> params,
                                 double speed, const Eigen::VectorXd& q,
                                 const Eigen::VectorXd& lambda, std::span<const std::size_t> vars,
                                 Eigen::MatrixXd& Fb, Eigen::MatrixXd& Phib) {
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  Fb.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(vars.size()));
  Phib.resize(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(vars.size()));
  for_each_pass(vars.size(), [&](auto w, std::size_t start, std::size_t count) {
    parameter_pass<decltype(w)::value>(model, ws, params, speed, q, lambda, vars, start, count, Fb,
                                       Phib);
  });
}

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
