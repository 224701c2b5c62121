#include "closed_form.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <utility>

namespace spinvar::double_pendulum {
namespace {

// V_eff, M and all their theta-derivatives are linear in the coefficients c = (gA, gB, P, Q, R),
// so every quantity is sum_j c_j * basis_j(theta) and its parameter partial is
// sum_j (dc_j/db) * basis_j(theta).
constexpr int kCoefs = 5;
enum : int { kGA = 0, kGB = 1, kP = 2, kQ = 3, kR = 4 };
using Coefs = Eigen::Matrix<double, kCoefs, 1>;
using CoefJacobian = Eigen::Matrix<double, kCoefs, kParams>;
template <class T>
using Basis = std::array<T, kCoefs>;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Coefs coefs(const Params& p) {
  Coefs c;
  c[kGA] = p.g * (p.m1 / 2 + p.m2) * p.L1;
  c[kGB] = p.g * p.m2 * p.L2 / 2;
  c[kP] = (p.m1 / 3 + p.m2) * p.L1 * p.L1;
  c[kQ] = p.m2 * p.L1 * p.L2;
  c[kR] = p.m2 * p.L2 * p.L2 / 3;
  return c;
}

CoefJacobian coef_partials(const Params& p) {
  CoefJacobian d = CoefJacobian::Zero();
  d(kGA, kM1) = p.g * p.L1 / 2;
  d(kGA, kM2) = p.g * p.L1;
  d(kGA, kL1) = p.g * (p.m1 / 2 + p.m2);
  d(kGA, kG) = (p.m1 / 2 + p.m2) * p.L1;
  d(kGB, kM2) = p.g * p.L2 / 2;
  d(kGB, kL2) = p.g * p.m2 / 2;
  d(kGB, kG) = p.m2 * p.L2 / 2;
  d(kP, kM1) = p.L1 * p.L1 / 3;
  d(kP, kM2) = p.L1 * p.L1;
  d(kP, kL1) = 2 * (p.m1 / 3 + p.m2) * p.L1;
  d(kQ, kM2) = p.L1 * p.L2;
  d(kQ, kL1) = p.m2 * p.L2;
  d(kQ, kL2) = p.m2 * p.L1;
  d(kR, kM2) = p.L2 * p.L2 / 3;
  d(kR, kL2) = 2 * p.m2 * p.L2 / 3;
  return d;
}

struct Trig {
  double s1, c1, s2, c2;
  explicit Trig(const Eigen::Vector2d& th)
      : s1(std::sin(th[0])), c1(std::cos(th[0])), s2(std::sin(th[1])), c2(std::cos(th[1])) {}
};

Eigen::Matrix2d sym(double a, double b, double d) {
  Eigen::Matrix2d m;
  m << a, b, b, d;
  return m;
}

Basis<double> potential_basis(double w2, const Eigen::Vector2d& th) {
  const Trig t(th);
  return {-t.c1, -t.c2, -w2 / 2 * t.s1 * t.s1, -w2 / 2 * t.s1 * t.s2, -w2 / 2 * t.s2 * t.s2};
}

Basis<Eigen::Vector2d> gradient_basis(double w2, const Eigen::Vector2d& th) {
  const Trig t(th);
  return {Eigen::Vector2d(t.s1, 0), Eigen::Vector2d(0, t.s2), Eigen::Vector2d(-w2 * t.s1 * t.c1, 0),
          Eigen::Vector2d(-w2 / 2 * t.c1 * t.s2, -w2 / 2 * t.s1 * t.c2),
          Eigen::Vector2d(0, -w2 * t.s2 * t.c2)};
}

Basis<Eigen::Matrix2d> hessian_basis(double w2, const Eigen::Vector2d& th) {
  const Trig t(th);
  const double h = -w2 / 2;
  return {sym(t.c1, 0, 0), sym(0, 0, t.c2), sym(-w2 * std::cos(2 * th[0]), 0, 0),
          sym(-h * t.s1 * t.s2, h * t.c1 * t.c2, -h * t.s1 * t.s2),
          sym(0, 0, -w2 * std::cos(2 * th[1]))};
}

Basis<Eigen::Matrix2d> third_basis(double w2, const Eigen::Vector2d& th, int k) {
  const Trig t(th);
  const double h = -w2 / 2;
  const Eigen::Matrix2d z = Eigen::Matrix2d::Zero();
  if (k == 0) {
    return {sym(-t.s1, 0, 0), z, sym(2 * w2 * std::sin(2 * th[0]), 0, 0),
            sym(-h * t.c1 * t.s2, -h * t.s1 * t.c2, -h * t.c1 * t.s2), z};
  }
  return {z, sym(0, 0, -t.s2), z, sym(-h * t.s1 * t.c2, -h * t.c1 * t.s2, -h * t.s1 * t.c2),
          sym(0, 0, 2 * w2 * std::sin(2 * th[1]))};
}

Basis<Eigen::Matrix2d> mass_basis(const Eigen::Vector2d& th) {
  const Eigen::Matrix2d z = Eigen::Matrix2d::Zero();
  return {z, z, sym(1, 0, 0), sym(0, std::cos(th[0] - th[1]) / 2, 0), sym(0, 0, 1)};
}

Basis<Eigen::Matrix2d> mass_derivative_basis(const Eigen::Vector2d& th, int k) {
  const Eigen::Matrix2d z = Eigen::Matrix2d::Zero();
  const double s = std::sin(th[0] - th[1]) / 2;
  return {z, z, z, sym(0, k == 0 ? -s : s, 0), z};
}

template <class T>
T combine(const Basis<T>& basis, const Coefs& c) {
  T out = c[0] * basis[0];
  for (int j = 1; j < kCoefs; ++j) out += c[j] * basis[j];
  return out;
}

// Force scale of the problem, for tolerances relative to the size of the terms in grad V_eff.
double force_scale(const Coefs& c, double w2) {
  return c[kGA] + c[kGB] + w2 * (c[kP] + c[kQ] + c[kR]);
}

struct Problem {
  Coefs c;
  double w2;
  double V(const Eigen::Vector2d& th) const { return combine(potential_basis(w2, th), c); }
  Eigen::Vector2d grad(const Eigen::Vector2d& th) const {
    return combine(gradient_basis(w2, th), c);
  }
  Eigen::Matrix2d hess(const Eigen::Vector2d& th) const {
    return combine(hessian_basis(w2, th), c);
  }
};

struct Eigen2 {
  Eigen::Vector2d values;   // ascending
  Eigen::Matrix2d vectors;  // columns
};

// 2x2 symmetric eigenproblem by one Jacobi rotation (Golub & Van Loan, sym.schur2): accurate
// for small eigenvalues and free of the warnings GCC 12 raises inside Eigen's dense solvers.
Eigen2 symmetric_eigen(const Eigen::Matrix2d& S) {
  const double a = S(0, 0), b = (S(0, 1) + S(1, 0)) / 2, d = S(1, 1);
  double c = 1, s = 0;
  if (b != 0) {
    const double tau = (d - a) / (2 * b);
    const double t = (tau >= 0 ? 1.0 : -1.0) / (std::abs(tau) + std::hypot(1.0, tau));
    c = 1 / std::hypot(1.0, t);
    s = t * c;
  }
  Eigen2 e;
  e.values << a - s / c * b, d + s / c * b;
  e.vectors << c, s, -s, c;
  if (e.values[0] > e.values[1]) {
    std::swap(e.values[0], e.values[1]);
    e.vectors.col(0).swap(e.vectors.col(1));
  }
  return e;
}

// K x = lam M x with M symmetric positive definite; vectors M-normalised.
Eigen2 generalized_eigen(const Eigen::Matrix2d& K, const Eigen::Matrix2d& M) {
  // M = L L^T by hand, then the standard problem for L^-1 K L^-T.
  const double l11 = std::sqrt(M(0, 0)), l21 = M(1, 0) / l11;
  const double l22 = std::sqrt(M(1, 1) - l21 * l21);
  Eigen::Matrix2d Linv;
  Linv << 1 / l11, 0, -l21 / (l11 * l22), 1 / l22;
  Eigen2 e = symmetric_eigen(Linv * K * Linv.transpose());
  e.vectors = Linv.transpose() * e.vectors;
  return e;
}

bool positive_definite(const Eigen::Matrix2d& K) {
  return K(0, 0) > 0 && K(0, 0) * K(1, 1) - K(0, 1) * K(1, 0) > 0;
}

// Modified Newton descent on V_eff (so it cannot climb to the saddle at the vertical), then
// plain Newton on grad V_eff to polish; returns the iterate with the smallest gradient.
Eigen::Vector2d minimise(const Problem& pr, Eigen::Vector2d th, double scale) {
  for (int it = 0; it < 200; ++it) {
    const Eigen::Vector2d g = pr.grad(th);
    if (g.lpNorm<Eigen::Infinity>() < 1e-9 * scale) break;
    const Eigen2 es = symmetric_eigen(pr.hess(th));
    const Eigen::Vector2d lam = es.values.cwiseAbs().cwiseMax(1e-6 * scale);
    Eigen::Vector2d d = -es.vectors * (es.vectors.transpose() * g).cwiseQuotient(lam);
    if (d.norm() > 0.5) d *= 0.5 / d.norm();
    const double v0 = pr.V(th), slope = g.dot(d);
    bool accepted = false;
    for (double a = 1; a > 1e-12; a /= 2) {
      const Eigen::Vector2d t = th + a * d;
      if (pr.V(t) <= v0 + 1e-4 * a * slope) {
        th = t;
        accepted = true;
        break;
      }
    }
    if (!accepted) break;  // V_eff flat to rounding: leave the rest to Newton
  }
  Eigen::Vector2d best = th;
  double best_g = pr.grad(th).lpNorm<Eigen::Infinity>();
  int stalls = 0;
  for (int it = 0; it < 30 && stalls < 3; ++it) {
    const Eigen::Matrix2d H = pr.hess(th);
    const double det = H.determinant();
    if (det == 0) break;
    Eigen::Matrix2d Hinv;
    Hinv << H(1, 1), -H(0, 1), -H(1, 0), H(0, 0);
    th -= Hinv * pr.grad(th) / det;
    const double gn = pr.grad(th).lpNorm<Eigen::Infinity>();
    if (!std::isfinite(gn)) break;
    if (gn < best_g) {
      best = th;
      best_g = gn;
      stalls = 0;
    } else {
      ++stalls;
    }
  }
  return best;
}

// Acceptance tolerance on |grad V_eff| relative to the force scale.
constexpr double kGradTol = 1e-13;

bool acceptable(const Problem& pr, const Eigen::Vector2d& th, double scale) {
  // theta2 > 0 excludes the folded minimum (theta2 ~ -pi/2) that appears at high speeds.
  return th.allFinite() && th[0] > 0 && th[0] < std::numbers::pi && th[1] > 0 &&
         pr.grad(th).lpNorm<Eigen::Infinity>() <= kGradTol * scale &&
         positive_definite(pr.hess(th));
}

// Start on the pitchfork: theta ~ eps phi with the critical mode phi of the pose at rest and
// eps^2 = 6 (Omega^2 - omega_c^2) / D4, D4 the fourth derivative of V_eff along phi at 0.
Eigen::Vector2d pitchfork_start(const Problem& pr, double wc) {
  const Coefs& c = pr.c;
  const Eigen::Matrix2d Kg = sym(c[kGA], 0, c[kGB]);
  const Eigen::Matrix2d M0 = sym(c[kP], c[kQ] / 2, c[kR]);
  Eigen::Vector2d phi = generalized_eigen(Kg, M0).vectors.col(0);
  if (phi[0] < 0) phi = -phi;
  const double f1 = phi[0], f2 = phi[1], w2 = pr.w2;
  const double d4 = -c[kGA] * std::pow(f1, 4) - c[kGB] * std::pow(f2, 4) +
                    4 * w2 * (c[kP] * std::pow(f1, 4) + c[kR] * std::pow(f2, 4)) +
                    2 * w2 * c[kQ] * f1 * f2 * (f1 * f1 + f2 * f2);
  const double cap = 1.3 / phi.lpNorm<Eigen::Infinity>();
  double eps = cap;
  if (d4 > 0) eps = std::min(cap, std::sqrt(6 * (w2 - wc * wc) / d4));
  return eps * phi;
}

// Follows the branch in speed from close above the critical speed up to `speed`.
Eigen::Vector2d continue_in_speed(const Coefs& c, double speed, double wc) {
  const double w_lo = wc * std::sqrt(1 + 1e-4);
  constexpr int kSteps = 200;
  Eigen::Vector2d th;
  for (int i = 0; i <= kSteps; ++i) {
    const double w = w_lo * std::pow(speed / w_lo, double(i) / kSteps);
    const Problem pr{c, w * w};
    th = minimise(pr, i == 0 ? pitchfork_start(pr, wc) : th, force_scale(c, pr.w2));
  }
  return th;
}

std::optional<Eigen::Vector2d> deflected(const Params& p, double speed, double wc) {
  const Problem pr{coefs(p), speed * speed};
  const double scale = force_scale(pr.c, pr.w2);
  for (const Eigen::Vector2d& start : {pitchfork_start(pr, wc), Eigen::Vector2d(1.0, 1.2)}) {
    const Eigen::Vector2d th = minimise(pr, start, scale);
    if (acceptable(pr, th, scale)) return th;
  }
  if (speed > wc * std::sqrt(1 + 1e-4)) {
    const Eigen::Vector2d th = continue_in_speed(pr.c, speed, wc);
    if (acceptable(pr, th, scale)) return th;
  }
  return std::nullopt;
}

void fill(Point& pt, const Params& p, double speed, const Eigen::Vector2d& th, bool singular) {
  const Coefs c = coefs(p);
  const double w2 = speed * speed;
  pt.theta1 = th[0];
  pt.theta2 = th[1];
  pt.M = combine(mass_basis(th), c);
  pt.K = combine(hessian_basis(w2, th), c);
  pt.gradient_norm = combine(gradient_basis(w2, th), c).lpNorm<Eigen::Infinity>();
  pt.dtheta.setConstant(kNaN);
  pt.domega.setConstant(kNaN);

  const Eigen2 es = generalized_eigen(pt.K, pt.M);
  const Eigen::Vector2d lam = es.values;
  pt.modes = es.vectors;
  for (int i = 0; i < 2; ++i) {
    const double lead = pt.modes(0, i) != 0 ? pt.modes(0, i) : pt.modes(1, i);
    if (lead < 0) pt.modes.col(i) *= -1;
    pt.omega[i] = lam[i] > 0 ? std::sqrt(lam[i]) : 0;
  }
  pt.stable = pt.converged && !singular && lam[0] > 0 && positive_definite(pt.K);
  if (singular) pt.omega[0] = 0;  // its computed value is rounding noise
  if (!pt.converged || singular) return;

  // Implicit function theorem on grad V_eff(theta*(b), b) = 0.
  const CoefJacobian dc = coef_partials(p);
  const Basis<Eigen::Vector2d> gb = gradient_basis(w2, th);
  ParamJacobian dgrad;
  for (int b = 0; b < kParams; ++b) dgrad.col(b) = combine(gb, Coefs(dc.col(b)));
  // K^-1 = Phi Lam^-1 Phi^T since Phi^T K Phi = Lam and Phi^T M Phi = I.
  if (lam[0] == 0 || lam[1] == 0) return;
  pt.dtheta = -pt.modes * lam.cwiseInverse().asDiagonal() * pt.modes.transpose() * dgrad;
  if (!pt.stable) return;

  const Basis<Eigen::Matrix2d> hb = hessian_basis(w2, th), mb = mass_basis(th);
  const std::array<Eigen::Matrix2d, 2> dK_dth = {combine(third_basis(w2, th, 0), c),
                                                 combine(third_basis(w2, th, 1), c)};
  const std::array<Eigen::Matrix2d, 2> dM_dth = {combine(mass_derivative_basis(th, 0), c),
                                                 combine(mass_derivative_basis(th, 1), c)};
  for (int b = 0; b < kParams; ++b) {
    const Coefs dcb = dc.col(b);
    const Eigen::Matrix2d dK =
        combine(hb, dcb) + dK_dth[0] * pt.dtheta(0, b) + dK_dth[1] * pt.dtheta(1, b);
    const Eigen::Matrix2d dM =
        combine(mb, dcb) + dM_dth[0] * pt.dtheta(0, b) + dM_dth[1] * pt.dtheta(1, b);
    for (int i = 0; i < 2; ++i) {
      const Eigen::Vector2d phi = pt.modes.col(i);
      const double dlam = phi.dot((dK - lam[i] * dM) * phi);
      pt.domega(i, b) = dlam / (2 * pt.omega[i]);
    }
  }
}

}  // namespace

Eigen::Vector2d rest_frequencies(const Params& p) {
  // det(Kg - lam M0) = 0 with Kg = diag(gA, gB), M0 = M(0): a quadratic in lam.
  const Coefs c = coefs(p);
  const double a = c[kP] * c[kR] - c[kQ] * c[kQ] / 4;
  const double b = c[kGA] * c[kR] + c[kGB] * c[kP];
  const double cc = c[kGA] * c[kGB];
  const double root = std::sqrt(std::max(0.0, b * b - 4 * a * cc));
  // Citardauq form for the small root avoids cancellation.
  const double lam1 = 2 * cc / (b + root), lam2 = (b + root) / (2 * a);
  return {std::sqrt(lam1), std::sqrt(lam2)};
}

double critical_speed(const Params& p) { return rest_frequencies(p)[0]; }

Point solve(const Params& p, double speed) {
  Point pt;
  if (!std::isfinite(speed)) return pt;  // not converged, and no NaN pose
  const double wc = critical_speed(p);
  const double delta = (speed * speed - wc * wc) / (wc * wc);
  const bool singular = std::abs(delta) <= kCriticalBand;
  Eigen::Vector2d th = Eigen::Vector2d::Zero();
  pt.converged = true;
  if (delta > kCriticalBand) {
    const std::optional<Eigen::Vector2d> r = deflected(p, speed, wc);
    pt.converged = r.has_value();
    if (r) th = *r;
  }
  fill(pt, p, speed, th, singular);
  return pt;
}

double potential(const Params& p, double speed, const Eigen::Vector2d& theta) {
  return combine(potential_basis(speed * speed, theta), coefs(p));
}

Eigen::Vector2d gradient(const Params& p, double speed, const Eigen::Vector2d& theta) {
  return combine(gradient_basis(speed * speed, theta), coefs(p));
}

Eigen::Matrix2d hessian(const Params& p, double speed, const Eigen::Vector2d& theta) {
  return combine(hessian_basis(speed * speed, theta), coefs(p));
}

Eigen::Matrix2d hessian_derivative(const Params& p, double speed, const Eigen::Vector2d& theta,
                                   int k) {
  return combine(third_basis(speed * speed, theta, k), coefs(p));
}

ParamJacobian gradient_partials(const Params& p, double speed, const Eigen::Vector2d& theta) {
  const CoefJacobian dc = coef_partials(p);
  const Basis<Eigen::Vector2d> gb = gradient_basis(speed * speed, theta);
  ParamJacobian out;
  for (int b = 0; b < kParams; ++b) out.col(b) = combine(gb, Coefs(dc.col(b)));
  return out;
}

Eigen::Matrix2d hessian_partial(const Params& p, double speed, const Eigen::Vector2d& theta,
                                int b) {
  return combine(hessian_basis(speed * speed, theta), Coefs(coef_partials(p).col(b)));
}

Eigen::Matrix2d mass(const Params& p, const Eigen::Vector2d& theta) {
  return combine(mass_basis(theta), coefs(p));
}

Eigen::Matrix2d mass_derivative(const Params& p, const Eigen::Vector2d& theta, int k) {
  return combine(mass_derivative_basis(theta, k), coefs(p));
}

Eigen::Matrix2d mass_partial(const Params& p, const Eigen::Vector2d& theta, int b) {
  return combine(mass_basis(theta), Coefs(coef_partials(p).col(b)));
}

}  // namespace spinvar::double_pendulum
