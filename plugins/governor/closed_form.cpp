#include "closed_form.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

namespace spinvar::governor {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Forward-mode dual number: value and one directional derivative.
struct Dual {
  double v = 0, d = 0;
  Dual() = default;
  Dual(double value, double deriv = 0) : v(value), d(deriv) {}  // NOLINT: implicit from double
};
Dual operator+(Dual a, Dual b) { return {a.v + b.v, a.d + b.d}; }
Dual operator-(Dual a, Dual b) { return {a.v - b.v, a.d - b.d}; }
Dual operator-(Dual a) { return {-a.v, -a.d}; }
Dual operator*(Dual a, Dual b) { return {a.v * b.v, a.d * b.v + a.v * b.d}; }
Dual operator/(Dual a, Dual b) { return {a.v / b.v, (a.d * b.v - a.v * b.d) / (b.v * b.v)}; }
Dual sin(Dual a) { return {std::sin(a.v), a.d * std::cos(a.v)}; }
Dual cos(Dual a) { return {std::cos(a.v), -a.d * std::sin(a.v)}; }
Dual sqrt(Dual a) {
  const double s = std::sqrt(a.v);
  return {s, a.d / (2 * s)};
}
double value(double a) { return a; }
double value(Dual a) { return a.v; }

// Everything at one pose, as functions of phi and the parameters.
template <class T>
struct Terms {
  T y, dy, d2y;  // collar height and its phi-derivatives
  T r;           // L cos(beta)
  T ext;         // spring extension s - l0, s = h - y
  T V, dV, d2V;  // V_eff and its phi-derivatives
  T M, C;
  T scale;  // size of the terms of V_eff', for tolerances
};

template <class T>
Terms<T> terms(const std::array<T, kParams>& b, T phi, double speed) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const double w2 = speed * speed;
  const T S = sin(phi), Cs = cos(phi);
  const T a = b[kLinkOffset], L = b[kLinkLength], h = b[kHingeHeight], g = b[kG];
  const T m1 = b[kBallMass1], m2 = b[kBallMass2], l1 = b[kArmLength1], l2 = b[kArmLength2];
  const T mc = b[kCollarMass], k = b[kK];
  Terms<T> t;
  // y = h - a cos phi - r, r = sqrt(L^2 - a^2 sin^2 phi).
  t.r = sqrt(L * L - a * a * S * S);
  const T q = a * a * S * Cs;                                                  // -r r'
  const T dr = -q / t.r;                                                       // r'
  const T d2r = -a * a * (Cs * Cs - S * S) / t.r - q * q / (t.r * t.r * t.r);  // r''
  t.y = h - a * Cs - t.r;
  t.dy = a * S - dr;
  t.d2y = a * Cs - d2r;
  t.ext = h - t.y - b[kFreeLength];
  const T G = m1 * l1 + m2 * l2, I = m1 * l1 * l1 + m2 * l2 * l2;
  t.V = g * (m1 + m2) * h - g * G * Cs + mc * g * t.y + T(0.5) * k * t.ext * t.ext -
        T(0.5 * w2) * I * S * S;
  // ds/dphi = -y'.
  t.dV = g * G * S + mc * g * t.dy - k * t.ext * t.dy - T(w2) * I * S * Cs;
  t.d2V = g * G * Cs + mc * g * t.d2y + k * t.dy * t.dy - k * t.ext * t.d2y -
          T(w2) * I * (Cs * Cs - S * S);
  t.M = I + T(2.0) * b[kBallInertia] + mc * t.dy * t.dy;
  t.C = b[kC] * t.dy * t.dy;
  // The spring's term k (h - y - l0) y' is a difference of lengths times k: its rounding is
  // k eps (|h| + |y| + |l0|), which a very stiff spring makes far larger than k |ext| itself.
  const double av = std::abs(value(a));
  const double lengths =
      std::abs(value(h)) + std::abs(value(t.y)) + std::abs(value(b[kFreeLength]));
  t.scale = T(std::abs(value(g * G)) + std::abs(value(mc * g)) * av +
              std::abs(value(k)) * lengths * av + w2 * std::abs(value(I)));
  return t;
}

Terms<double> terms_at(const Params& p, double speed, double phi) {
  return terms<double>(p.v, phi, speed);
}

std::array<Dual, kParams> lift(const Params& p) {
  std::array<Dual, kParams> b;
  for (int i = 0; i < kParams; ++i) b[i] = Dual(p.v[i]);
  return b;
}

// Partials at fixed phi in direction of parameter `dir`.
Terms<Dual> param_direction(const Params& p, double speed, double phi, int dir) {
  std::array<Dual, kParams> b = lift(p);
  b[dir].d = 1;
  return terms<Dual>(b, Dual(phi), speed);
}

// phi-derivatives at fixed parameters (d2V.d is V_eff''').
Terms<Dual> phi_direction(const Params& p, double speed, double phi) {
  return terms<Dual>(lift(p), Dual(phi, 1), speed);
}

double tension(const Terms<double>& t, const Params& p) {
  // Vertical balance of the collar: 2 T (r / L) + k (s - l0) - mc g = 0; the damper carries no
  // force at rest and the translational joint only reacts horizontally.
  const double cos_beta = t.r / p[kLinkLength];
  return (p[kCollarMass] * p[kG] - p[kK] * t.ext) / (2 * cos_beta);
}

// Zero of V_eff' in [lo, hi] with V_eff'(lo) < 0 < V_eff'(hi): Newton kept inside the bracket,
// bisection when a step leaves it or does not halve |f|; then polished, keeping the best iterate.
double refine(const Params& p, double speed, double lo, double hi) {
  double x = 0.5 * (lo + hi);
  double best = x, best_f = std::abs(terms_at(p, speed, x).dV);
  for (int it = 0; it < 200; ++it) {
    const Terms<double> t = terms_at(p, speed, x);
    const double f = t.dV;
    if (std::abs(f) < best_f) {
      best = x;
      best_f = std::abs(f);
    }
    if (f == 0) return x;
    if (f < 0) {
      lo = x;
    } else {
      hi = x;
    }
    if (hi - lo <= 4 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(x))) break;
    double next = t.d2V != 0 ? x - f / t.d2V : kNaN;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - x) <= 1e-3 * std::numeric_limits<double>::epsilon() * std::abs(x)) break;
    x = next;
  }
  // A few plain Newton steps from the best iterate, to squeeze the last bits.
  x = best;
  for (int it = 0; it < 4; ++it) {
    const Terms<double> t = terms_at(p, speed, x);
    if (t.d2V == 0) break;
    x -= t.dV / t.d2V;
    const double fx = std::abs(terms_at(p, speed, x).dV);
    if (!std::isfinite(fx)) break;
    if (fx < best_f) {
      best = x;
      best_f = fx;
    }
  }
  return best;
}

// Acceptance tolerance on |V_eff'| relative to the size of its terms.
constexpr double kResidualTol = 1e-12;

void fill(Point& pt, const Params& p, double speed, double phi) {
  const Terms<double> t = terms_at(p, speed, phi);
  pt.phi = phi;
  pt.collar = t.y;
  pt.M = t.M;
  pt.C = t.C;
  pt.K = t.d2V;
  pt.residual = std::abs(t.dV);
  pt.link_tension = tension(t, p);
  pt.stable = pt.converged && pt.K > 0 && pt.M > 0;
  for (ParamArray* a :
       {&pt.dfrequency, &pt.ddamping, &pt.dphi, &pt.dcollar, &pt.dM, &pt.dC, &pt.dK}) {
    a->fill(kNaN);
  }
  pt.frequency = kNaN;
  pt.damping_ratio = kNaN;
  const double disc = pt.C * pt.C - 4 * pt.M * pt.K;
  if (disc >= 0) {
    pt.lambda = {(-pt.C + std::sqrt(disc)) / (2 * pt.M), 0};
  } else {
    pt.lambda = {-pt.C / (2 * pt.M), std::sqrt(-disc) / (2 * pt.M)};
  }
  if (!pt.stable) return;
  pt.overdamped = disc >= 0;
  pt.damping_ratio = pt.C / (2 * std::sqrt(pt.K * pt.M));
  if (!pt.overdamped) pt.frequency = pt.lambda.imag();

  const Terms<Dual> tphi = phi_direction(p, speed, phi);
  for (int b = 0; b < kParams; ++b) {
    const Terms<Dual> tb = param_direction(p, speed, phi, b);
    // Implicit function theorem on V_eff'(phi*(b), b) = 0.
    const double dphi = -tb.dV.d / t.d2V;
    pt.dphi[b] = dphi;
    pt.dcollar[b] = tb.y.d + tphi.y.d * dphi;
    const Dual K(t.d2V, tb.d2V.d + tphi.d2V.d * dphi);
    const Dual M(t.M, tb.M.d + tphi.M.d * dphi);
    const Dual C(t.C, tb.C.d + tphi.C.d * dphi);
    pt.dK[b] = K.d;
    pt.dM[b] = M.d;
    pt.dC[b] = C.d;
    pt.ddamping[b] = (C / (Dual(2.0) * sqrt(K * M))).d;
    if (!pt.overdamped) {
      pt.dfrequency[b] = (sqrt(Dual(4.0) * M * K - C * C) / (Dual(2.0) * M)).d;
    }
  }
}

}  // namespace

Params Params::nominal() {
  Params p;
  p[kK] = 1000;
  p[kC] = 400;
  p[kFreeLength] = 0.15;
  p[kBallMass1] = 1;
  p[kBallMass2] = 1;
  p[kBallInertia] = 0.1;
  p[kArmLength1] = 0.16;
  p[kArmLength2] = 0.16;
  p[kLinkOffset] = 0.08;
  p[kLinkLength] = 0.1092;
  p[kCollarMass] = 1;
  p[kHingeHeight] = 0.2;
  p[kG] = 9.80665;
  return p;
}

bool Params::symmetric(double rel_tol) const {
  const auto close = [rel_tol](double x, double y) {
    return std::abs(x - y) <= rel_tol * std::max(std::abs(x), std::abs(y));
  };
  return close(v[kBallMass1], v[kBallMass2]) && close(v[kArmLength1], v[kArmLength2]);
}

double phi_max(const Params& p) {
  const double a = std::abs(p[kLinkOffset]), L = p[kLinkLength];
  return a < L ? std::numbers::pi : std::asin(L / a);
}

Point solve(const Params& p, double speed) {
  Point pt;
  pt.dfrequency.fill(kNaN);
  pt.ddamping.fill(kNaN);
  pt.dphi.fill(kNaN);
  pt.dcollar.fill(kNaN);
  pt.dM.fill(kNaN);
  pt.dC.fill(kNaN);
  pt.dK.fill(kNaN);
  pt.frequency = pt.damping_ratio = pt.link_tension = kNaN;
  for (double x : p.v) {
    if (!std::isfinite(x)) return pt;
  }
  if (!std::isfinite(speed) || !(p[kLinkLength] > 0)) return pt;

  // phi = 0 is always an equilibrium (y' = 0 there); near it V_eff' ~ V_eff''(0) phi.
  const double top = phi_max(p);
  constexpr int kGrid = 512;
  std::vector<double> cand;
  const double k0 = terms_at(p, speed, 0).d2V;
  if (k0 > 0) cand.push_back(0);
  double x_prev = 0, f_prev = k0;  // the sign of V_eff' just above 0
  for (int i = 1; i < kGrid; ++i) {
    const double x = top * i / kGrid;
    const double f = terms_at(p, speed, x).dV;
    if (!std::isfinite(f)) break;
    if (f_prev < 0 && f >= 0) cand.push_back(f == 0 ? x : refine(p, speed, i == 1 ? 0 : x_prev, x));
    x_prev = x;
    f_prev = f;
  }
  if (cand.empty()) {
    fill(pt, p, speed, 0);  // unconverged: report the pose at rest, no derivatives
    return pt;
  }
  pt.minima = int(cand.size());
  double phi = cand[0], v_best = terms_at(p, speed, phi).V;
  for (double c : cand) {
    const double v = terms_at(p, speed, c).V;
    if (v < v_best) {
      v_best = v;
      phi = c;
    }
  }
  const Terms<double> t = terms_at(p, speed, phi);
  pt.converged = std::isfinite(t.dV) && std::abs(t.dV) <= kResidualTol * t.scale;
  fill(pt, p, speed, phi);
  return pt;
}

double collar_height(const Params& p, double phi) { return terms_at(p, 0, phi).y; }
double collar_slope(const Params& p, double phi) { return terms_at(p, 0, phi).dy; }
double collar_curvature(const Params& p, double phi) { return terms_at(p, 0, phi).d2y; }
double potential(const Params& p, double speed, double phi) { return terms_at(p, speed, phi).V; }
double gradient(const Params& p, double speed, double phi) { return terms_at(p, speed, phi).dV; }
double stiffness(const Params& p, double speed, double phi) { return terms_at(p, speed, phi).d2V; }
double mass(const Params& p, double phi) { return terms_at(p, 0, phi).M; }
double damping(const Params& p, double phi) { return terms_at(p, 0, phi).C; }

ParamArray gradient_partials(const Params& p, double speed, double phi) {
  ParamArray out{};
  for (int b = 0; b < kParams; ++b) out[b] = param_direction(p, speed, phi, b).dV.d;
  return out;
}

ParamArray stiffness_partials(const Params& p, double speed, double phi) {
  ParamArray out{};
  for (int b = 0; b < kParams; ++b) out[b] = param_direction(p, speed, phi, b).d2V.d;
  return out;
}

double link_tension(const Params& p, double phi) { return tension(terms_at(p, 0, phi), p); }

std::array<double, 2> arm_link_tensions(const Params& p, double speed, double phi) {
  // Moments about O1 (z) on arm i: gravity -m_i g l_i sin phi, centrifugal
  // m_i Omega^2 l_i^2 sin phi cos phi, and the link pulling P toward O4, whose moment works out
  // to -T_i y' cos(beta). The ball's isotropic inertia adds no moment in steady spin.
  const Terms<double> t = terms_at(p, speed, phi);
  const double cos_beta = t.r / p[kLinkLength], w2 = speed * speed;
  const double S = std::sin(phi), Cs = std::cos(phi), den = t.dy * cos_beta;
  std::array<double, 2> out{};
  for (int i = 0; i < 2; ++i) {
    const double m = p[i == 0 ? kBallMass1 : kBallMass2], l = p[i == 0 ? kArmLength1 : kArmLength2];
    out[i] = den != 0 ? m * l * S * (w2 * l * Cs - p[kG]) / den : kNaN;
  }
  return out;
}

}  // namespace spinvar::governor
