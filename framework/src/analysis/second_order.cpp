#include "spinvar/analysis/second_order.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <limits>
#include <numeric>

#include "kernel/hyper_dual.hpp"
#include "model/instantiate.hpp"
#include "spinvar/common/contract.hpp"
#include "spinvar/kernel/dynamics.hpp"

namespace spinvar {

struct SecondOrderWorkspace::Impl {
  ScalarWorkspace<AD3> w;
};

SecondOrderWorkspace::SecondOrderWorkspace() : impl_(std::make_unique<Impl>()) {}
SecondOrderWorkspace::~SecondOrderWorkspace() = default;
SecondOrderWorkspace::SecondOrderWorkspace(SecondOrderWorkspace&&) noexcept = default;
SecondOrderWorkspace& SecondOrderWorkspace::operator=(SecondOrderWorkspace&&) noexcept = default;

namespace {

using cd = std::complex<double>;
using HDVec = Eigen::Matrix<HyperDual, Eigen::Dynamic, 1>;

// A hyper-dual matrix: value [0], along e1 [1], along e2 [2], mixed e1 e2 [3].
struct Parts {
  std::array<Eigen::MatrixXd, 4> p;
  void resize(Eigen::Index r, Eigen::Index c) {
    for (auto& x : p) x.setZero(r, c);
  }
  void set(Eigen::Index r, Eigen::Index c, const HyperDual& h) {
    p[0](r, c) = h.v;
    p[1](r, c) = h.e1;
    p[2](r, c) = h.e2;
    p[3](r, c) = h.e12;
  }
};

Parts operator*(const Parts& a, const Parts& b) {
  Parts r;
  r.p[0] = a.p[0] * b.p[0];
  r.p[1] = a.p[1] * b.p[0] + a.p[0] * b.p[1];
  r.p[2] = a.p[2] * b.p[0] + a.p[0] * b.p[2];
  r.p[3] = a.p[3] * b.p[0] + a.p[1] * b.p[2] + a.p[2] * b.p[1] + a.p[0] * b.p[3];
  return r;
}

Parts transpose(const Parts& a) {
  Parts r;
  for (int k = 0; k < 4; ++k)
    r.p[static_cast<std::size_t>(k)] = a.p[static_cast<std::size_t>(k)].transpose();
  return r;
}

Parts columns(const Parts& a, const std::vector<int>& idx) {
  Parts r;
  for (std::size_t k = 0; k < 4; ++k) {
    r.p[k].resize(a.p[k].rows(), static_cast<Eigen::Index>(idx.size()));
    for (std::size_t j = 0; j < idx.size(); ++j)
      r.p[k].col(static_cast<Eigen::Index>(j)) = a.p[k].col(idx[j]);
  }
  return r;
}

// A direction of the hyper-dual pass: coordinates, multipliers and parameters.
struct Direction {
  Eigen::VectorXd dq, dmu;
  Eigen::VectorXd dp;  // along the parameters; empty: none
};

struct PassResult {
  Parts F, Phi, K, C, M, A;
};

double der_value(const HDVec& d, Eigen::Index i, int part) {
  if (i >= d.size()) return 0.0;
  const HyperDual& h = d(i);
  return part == 0 ? h.v : part == 1 ? h.e1 : part == 2 ? h.e2 : h.e12;
}

// One pass of the kernel on AD3: coordinates q0 + e1 d1.dq + e2 d2.dq + e1 e2 dq12 (likewise the
// multipliers and the parameters), rates and accelerations seeded for the tangent matrices.
void pass(const Model& model, ScalarWorkspace<AD3>& w, std::span<const double> params, double speed,
          const Eigen::VectorXd& q0, const Eigen::VectorXd& mu0, const Direction& d1,
          const Direction& d2, const Eigen::VectorXd& dq12, const Eigen::VectorXd& dmu12,
          PassResult& out) {
  const std::size_t n = model.coordinates();
  const auto m = static_cast<std::size_t>(model.topology().constraints);
  const auto ni = static_cast<Eigen::Index>(n), mi = static_cast<Eigen::Index>(m);
  const int seeds = static_cast<int>(3 * n);
  const HDVec zero = HDVec::Constant(seeds, HyperDual(0.0));
  w.q.resize(n);
  w.qd.resize(n);
  w.qdd.resize(n);
  w.out.resize(n);
  w.lambda.resize(m);
  w.constraint.resize(m);
  w.params.resize(params.size());
  for (std::size_t j = 0; j < params.size(); ++j) {
    const auto jj = static_cast<Eigen::Index>(j);
    const double a = d1.dp.size() > jj ? d1.dp(jj) : 0.0;
    const double b = d2.dp.size() > jj ? d2.dp(jj) : 0.0;
    w.params[j] = AD3(HyperDual(params[j], a, b, 0.0), zero);
  }
  detail::instantiate<AD3>(
      model.tape(), model.mechanism_template(), std::span<const AD3>(w.params), w.nodes,
      [&zero](double x) { return AD3(HyperDual(x), zero); }, w.mechanism);
  w.built_model = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    w.q[i] = AD3(HyperDual(q0(k), d1.dq(k), d2.dq(k), dq12(k)), seeds, static_cast<int>(k));
    w.qd[i] = AD3(HyperDual(0.0), seeds, static_cast<int>(n + i));
    w.qdd[i] = AD3(HyperDual(0.0), seeds, static_cast<int>(2 * n + i));
  }
  for (std::size_t i = 0; i < m; ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    w.lambda[i] = AD3(HyperDual(mu0(k), d1.dmu(k), d2.dmu(k), dmu12(k)), zero);
  }
  dynamics_residual<AD3>(w.mechanism, model.topology(), speed, w.q, w.qd, w.qdd, w.lambda, w.out,
                         w.kin);
  out.F.resize(ni, 1);
  out.K.resize(ni, ni);
  out.C.resize(ni, ni);
  out.M.resize(ni, ni);
  for (Eigen::Index r = 0; r < ni; ++r) {
    const AD3& y = w.out[static_cast<std::size_t>(r)];
    out.F.set(r, 0, y.value());
    for (int part = 0; part < 4; ++part) {
      auto& K = out.K.p[static_cast<std::size_t>(part)];
      auto& C = out.C.p[static_cast<std::size_t>(part)];
      auto& M = out.M.p[static_cast<std::size_t>(part)];
      for (Eigen::Index c = 0; c < ni; ++c) {
        K(r, c) = -der_value(y.derivatives(), c, part);
        C(r, c) = -der_value(y.derivatives(), ni + c, part);
        M(r, c) = -der_value(y.derivatives(), 2 * ni + c, part);
      }
    }
  }
  out.Phi.resize(mi, 1);
  out.A.resize(mi, ni);
  if (m == 0) return;
  constraint_residual<AD3>(w.mechanism, model.topology(), w.q, w.constraint, w.kin, true);
  for (Eigen::Index r = 0; r < mi; ++r) {
    const AD3& y = w.constraint[static_cast<std::size_t>(r)];
    out.Phi.set(r, 0, y.value());
    for (int part = 0; part < 4; ++part)
      for (Eigen::Index c = 0; c < ni; ++c)
        out.A.p[static_cast<std::size_t>(part)](r, c) = der_value(y.derivatives(), c, part);
  }
}

// R of a fixed split, to second order: R_v = I, R_u = -A_u^-1 A_v, all parts.
Parts reduction_parts(const Reduction& red, const Parts& A, Eigen::Index n) {
  Parts R;
  const auto d = static_cast<Eigen::Index>(red.independent.size());
  R.resize(n, d);
  for (Eigen::Index j = 0; j < d; ++j)
    R.p[0](red.independent[static_cast<std::size_t>(j)], j) = 1.0;
  if (A.p[0].rows() == 0) return R;
  const Parts Au = columns(A, red.dependent), Av = columns(A, red.independent);
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(Au.p[0]);
  std::array<Eigen::MatrixXd, 4> X;  // A_u^-1 A_v
  X[0] = lu.solve(Av.p[0]);
  X[1] = lu.solve(Av.p[1] - Au.p[1] * X[0]);
  X[2] = lu.solve(Av.p[2] - Au.p[2] * X[0]);
  X[3] = lu.solve(Av.p[3] - Au.p[3] * X[0] - Au.p[1] * X[2] - Au.p[2] * X[1]);
  for (std::size_t k = 0; k < 4; ++k)
    for (std::size_t i = 0; i < red.dependent.size(); ++i)
      R.p[k].row(red.dependent[i]) = -X[k].row(static_cast<Eigen::Index>(i));
  return R;
}

Parts reduce(const Parts& R, const Parts& X) { return transpose(R) * X * R; }

}  // namespace

namespace {

// The derivatives along the parameter directions (columns of `directions`), the second ones
// for the pairs (i, j), i <= j, of `pairs` only; `variables` is left to the caller.
SecondOrderSensitivity second_order_pairs(
    const Model& model, SecondOrderWorkspace& ws, std::span<const double> params, double speed,
    const Equilibrium& eq, const Linearisation& lin, const ModalResult& modal,
    const Eigen::MatrixXd& directions,
    const std::vector<std::pair<Eigen::Index, Eigen::Index>>& pairs) {
  SecondOrderSensitivity s;
  const auto nm = static_cast<Eigen::Index>(modal.modes.size());
  const auto nv = directions.cols();
  const Tangent& t = eq.tangent;
  const auto n = static_cast<Eigen::Index>(model.coordinates());
  const Eigen::Index m = model.topology().constraints;
  s.dq = Eigen::MatrixXd::Zero(n, nv);
  s.d2q.assign(static_cast<std::size_t>(n), Eigen::MatrixXd::Zero(nv, nv));
  s.dlambda = Eigen::MatrixXcd::Zero(nm, nv);
  s.d2lambda.assign(static_cast<std::size_t>(nm), Eigen::MatrixXcd::Zero(nv, nv));
  s.d2frequency.assign(static_cast<std::size_t>(nm), Eigen::MatrixXd::Zero(nv, nv));
  s.mode_status.assign(static_cast<std::size_t>(nm), Status::failed);
  if (without_equilibrium(eq.status) || without_equilibrium(lin.status) ||
      lin.status == Status::failed || modal.status != Status::ok || !eq.reduction.valid) {
    s.status = without_equilibrium(eq.status) ? eq.status
               : modal.status != Status::ok   ? modal.status
                                              : Status::failed;
    std::fill(s.mode_status.begin(), s.mode_status.end(), s.status);
    return s;
  }
  ScalarWorkspace<AD3>& w = ws.impl().w;

  // The equilibrium's bordered Jacobian (eq. 16 with the constraints).
  const BorderedSystem J(t);
  if (!J.invertible()) {
    s.status = Status::near_bifurcation;
    std::fill(s.mode_status.begin(), s.mode_status.end(), s.status);
    return s;
  }
  const Eigen::VectorXd zn = Eigen::VectorXd::Zero(n), zm = Eigen::VectorXd::Zero(m);
  auto solve = [&](const Eigen::VectorXd& f, const Eigen::VectorXd& phi, Eigen::VectorXd& dq,
                   Eigen::VectorXd& dmu) {
    const Eigen::VectorXd z = J.solve(f, phi);
    dq = z.head(n);
    dmu = z.tail(m);
  };

  // First order: u_i = (z_i, e_i).
  std::vector<Direction> dir(static_cast<std::size_t>(nv));
  const Direction none{zn, zm, {}};
  PassResult r;
  for (Eigen::Index i = 0; i < nv; ++i) {
    Direction& d = dir[static_cast<std::size_t>(i)];
    d.dp = directions.col(i);
    d.dq = zn;
    d.dmu = zm;
    pass(model, w, params, speed, eq.q, eq.multipliers, d, none, zn, zm, r);
    ++s.evaluations;
    solve(r.F.p[1].col(0), r.Phi.p[1].col(0), d.dq, d.dmu);
    s.dq.col(i) = d.dq;
  }

  // Per mode: the bordered eigenvalue system at the nominal point.
  const Eigen::MatrixXcd M0 = lin.M.cast<cd>(), C0 = lin.C.cast<cd>(), K0 = lin.K.cast<cd>();
  const auto nd = M0.rows();
  struct ModeSystem {
    cd l;
    Eigen::VectorXcd x, c;
    Eigen::PartialPivLU<Eigen::MatrixXcd> lu;
    bool ok = false;
  };
  std::vector<ModeSystem> sys(static_cast<std::size_t>(nm));
  for (Eigen::Index k = 0; k < nm; ++k) {
    const Mode& mode = modal.modes[static_cast<std::size_t>(k)];
    ModeSystem& e = sys[static_cast<std::size_t>(k)];
    e.l = mode.eigenvalue;
    const double xn = mode.right.squaredNorm();
    if (!(xn > 0) || mode.right.size() != nd) continue;
    e.x = mode.right;
    e.c = mode.right.conjugate() / xn;  // c^T x = 1
    Eigen::MatrixXcd G = Eigen::MatrixXcd::Zero(nd + 1, nd + 1);
    G.topLeftCorner(nd, nd) = (e.l * e.l) * M0 + e.l * C0 + K0;
    G.topRightCorner(nd, 1) = ((2.0 * e.l) * M0 + C0) * e.x;
    G.bottomLeftCorner(1, nd) = e.c.transpose();
    e.lu.compute(G);
    const double scale = G.cwiseAbs().maxCoeff();
    // A defective (or repeated) eigenvalue makes G singular: no unique derivative.
    const Eigen::MatrixXcd check = e.lu.solve(Eigen::MatrixXcd::Identity(nd + 1, nd + 1));
    e.ok = check.allFinite() && scale > 0 && 1.0 / (check.cwiseAbs().maxCoeff() * scale) > 1e-13;
  }

  // Second order, one pair (i, j) at a time.
  for (const auto& pair : pairs) {
    const Eigen::Index i = pair.first, j = pair.second;
    {
      const Direction& di = dir[static_cast<std::size_t>(i)];
      const Direction& dj = dir[static_cast<std::size_t>(j)];
      // The equilibrium to second order: J z_ij = (d2F, -d2Phi) at fixed z.
      pass(model, w, params, speed, eq.q, eq.multipliers, di, dj, zn, zm, r);
      Eigen::VectorXd dq12, dmu12;
      solve(r.F.p[3].col(0), r.Phi.p[3].col(0), dq12, dmu12);
      for (Eigen::Index k = 0; k < n; ++k)
        s.d2q[static_cast<std::size_t>(k)](i, j) = s.d2q[static_cast<std::size_t>(k)](j, i) =
            dq12(k);
      // The tangent matrices along the equilibrium's path, to second order.
      pass(model, w, params, speed, eq.q, eq.multipliers, di, dj, dq12, dmu12, r);
      s.evaluations += 2;
      const Parts R = reduction_parts(eq.reduction, r.A, n);
      const Parts Mr = reduce(R, r.M), Kr = reduce(R, r.K);
      // The derivatives of C are kept even where the nominal C is negligible (a damper of zero
      // nominal value): the frequency is even in it, so its curvature is all there is.
      const Parts Cr = reduce(R, r.C);
      auto c = [](const Eigen::MatrixXd& x) { return Eigen::MatrixXcd(x.cast<cd>()); };
      for (Eigen::Index k = 0; k < nm; ++k) {
        ModeSystem& e = sys[static_cast<std::size_t>(k)];
        if (!e.ok) continue;
        const cd l = e.l;
        const Eigen::VectorXcd& x = e.x;
        auto T = [&](int p) {
          const auto q = static_cast<std::size_t>(p);
          return Eigen::MatrixXcd((l * l) * c(Mr.p[q]) + l * c(Cr.p[q]) + c(Kr.p[q]));
        };
        auto Tl = [&](int p) {  // d/dlambda of T along part p
          const auto q = static_cast<std::size_t>(p);
          return Eigen::MatrixXcd((2.0 * l) * c(Mr.p[q]) + c(Cr.p[q]));
        };
        auto first = [&](int p, Eigen::VectorXcd& dx, cd& dl) {
          Eigen::VectorXcd rhs = Eigen::VectorXcd::Zero(nd + 1);
          rhs.head(nd) = -(T(p) * x);
          const Eigen::VectorXcd z = e.lu.solve(rhs);
          dx = z.head(nd);
          dl = z(nd);
        };
        Eigen::VectorXcd xi, xj;
        cd li, lj;
        first(1, xi, li);
        first(2, xj, lj);
        const Eigen::MatrixXcd T0l = Tl(0);
        const Eigen::MatrixXcd M0c = c(Mr.p[0]);
        Eigen::VectorXcd rhs = Eigen::VectorXcd::Zero(nd + 1);
        rhs.head(nd) = -(T(3) * x + T(1) * xj + T(2) * xi + Tl(1) * (lj * x) + Tl(2) * (li * x) +
                         T0l * (li * xj + lj * xi) + (2.0 * li * lj) * (M0c * x));
        const cd lij = e.lu.solve(rhs)(nd);
        s.dlambda(k, i) = li;
        s.dlambda(k, j) = lj;
        s.d2lambda[static_cast<std::size_t>(k)](i, j) = lij;
        s.d2lambda[static_cast<std::size_t>(k)](j, i) = lij;
        s.d2frequency[static_cast<std::size_t>(k)](i, j) = lij.imag();
        s.d2frequency[static_cast<std::size_t>(k)](j, i) = lij.imag();
      }
    }
  }
  for (Eigen::Index k = 0; k < nm; ++k) {
    const Mode& mode = modal.modes[static_cast<std::size_t>(k)];
    Status& st = s.mode_status[static_cast<std::size_t>(k)];
    st = mode.status;
    if (!sys[static_cast<std::size_t>(k)].ok && st == Status::ok) st = Status::failed;
    if (st != Status::ok && s.status == Status::ok) s.status = st;
  }
  return s;
}

}  // namespace

SecondOrderSensitivity second_order_sensitivities(const Model& model, SecondOrderWorkspace& ws,
                                                  std::span<const double> params, double speed,
                                                  const Equilibrium& eq, const Linearisation& lin,
                                                  const ModalResult& modal,
                                                  std::span<const std::size_t> vars) {
  const auto nv = static_cast<Eigen::Index>(vars.size());
  Eigen::MatrixXd directions = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(params.size()), nv);
  std::vector<std::pair<Eigen::Index, Eigen::Index>> pairs;
  for (Eigen::Index i = 0; i < nv; ++i) {
    directions(static_cast<Eigen::Index>(vars[static_cast<std::size_t>(i)]), i) = 1.0;
    for (Eigen::Index j = i; j < nv; ++j) pairs.emplace_back(i, j);
  }
  SecondOrderSensitivity s =
      second_order_pairs(model, ws, params, speed, eq, lin, modal, directions, pairs);
  s.variables.assign(vars.begin(), vars.end());
  return s;
}

SecondOrderSensitivity second_order_directions(const Model& model, SecondOrderWorkspace& ws,
                                               std::span<const double> params, double speed,
                                               const Equilibrium& eq, const Linearisation& lin,
                                               const ModalResult& modal,
                                               const Eigen::MatrixXd& rows,
                                               const Eigen::MatrixXd& cols) {
  const auto np = static_cast<Eigen::Index>(params.size());
  SPINVAR_THROW_UNLESS(rows.rows() == np && cols.rows() == np,
                       "directions over the model's parameters");
  Eigen::MatrixXd directions(np, rows.cols() + cols.cols());
  directions << rows, cols;
  std::vector<std::pair<Eigen::Index, Eigen::Index>> pairs;
  for (Eigen::Index r = 0; r < rows.cols(); ++r)
    for (Eigen::Index c = 0; c < cols.cols(); ++c) pairs.emplace_back(r, rows.cols() + c);
  return second_order_pairs(model, ws, params, speed, eq, lin, modal, directions, pairs);
}

SecondOrderMoment second_order_moment(double nominal, const Eigen::VectorXd& g,
                                      const Eigen::MatrixXd& H, const ToleranceCase& c,
                                      Status point) {
  SecondOrderMoment m;
  m.status = point;
  const auto nt = static_cast<Eigen::Index>(c.tolerances.size());
  if (point != Status::ok || !std::isfinite(nominal) || !g.allFinite() || !H.allFinite() ||
      g.size() != nt || H.rows() != nt || H.cols() != nt) {
    if (m.status == Status::ok) m.status = Status::failed;
    m.mean = m.std = std::numeric_limits<double>::quiet_NaN();
    return m;
  }
  const Eigen::MatrixXd S = covariance(c);
  const Eigen::MatrixXd Hs = 0.5 * (H + H.transpose());
  const Eigen::MatrixXd HS = Hs * S;
  m.first_order_variance = g.dot(S * g);
  m.second_order_variance = 0.5 * (HS * HS).trace();
  // Excess kurtosis of uniform factors: groups of variables tied by correlation +-1.
  std::vector<Eigen::Index> root(static_cast<std::size_t>(nt));
  std::iota(root.begin(), root.end(), Eigen::Index{0});
  const auto find = [&](Eigen::Index a) {
    while (root[static_cast<std::size_t>(a)] != a) a = root[static_cast<std::size_t>(a)];
    return a;
  };
  const Eigen::MatrixXd rho = correlation(c);
  for (Eigen::Index a = 0; a < nt; ++a)
    for (Eigen::Index b = a + 1; b < nt; ++b)
      if (std::abs(rho(a, b)) >= 1.0 - 1e-12) root[static_cast<std::size_t>(find(b))] = find(a);
  for (Eigen::Index r = 0; r < nt; ++r) {
    if (find(r) != r) continue;
    bool uniform = true, independent = true;
    double h = 0.0;  // curvature along the group's unit-variance factor
    Eigen::VectorXd a = Eigen::VectorXd::Zero(nt);
    for (Eigen::Index k = 0; k < nt; ++k) {
      if (find(k) != r) {
        continue;
      }
      const Tolerance& t = c.tolerances[static_cast<std::size_t>(k)];
      uniform = uniform && t.distribution == Distribution::uniform;
      a(k) = (rho(r, k) < 0 ? -1.0 : 1.0) * standard_deviation(t);
    }
    for (Eigen::Index k = 0; k < nt; ++k)
      for (Eigen::Index l = 0; l < nt; ++l)
        if (find(k) == r && find(l) != r && rho(k, l) != 0.0) independent = false;
    if (!uniform || !independent) continue;
    h = a.dot(Hs * a);
    m.second_order_variance += 0.25 * (9.0 / 5.0 - 3.0) * h * h;
  }
  m.mean = nominal + 0.5 * HS.trace();
  m.std = std::sqrt(std::max(m.first_order_variance + m.second_order_variance, 0.0));
  return m;
}

}  // namespace spinvar
