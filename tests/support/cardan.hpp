#pragma once
// A test mechanism with damping, gyroscopic coupling and two degrees of freedom: a pendulum hung
// from the turning shaft by a Cardan joint, and its closed form derived by hand from the
// Lagrangian in the turning frame (independent of the framework's kernel).
//
// The shaft turns about z (up) at Omega; gravity points down it. The cross of the joint turns
// about the shaft's x axis by alpha, the pendulum about the cross's y axis by beta, both pins at
// the pivot on the axis. The cross has mass m0 at the pivot and principal inertia (J0x, J0y, J0z);
// the pendulum mass m with its centre at l below the pivot along its own -z axis and principal
// inertia (Ix, Iy, Iz) about that centre. A torsional spring-damper (k1, c1) ties the cross to the
// shaft and another (k2, c2) the pendulum to the cross.
//
// Pendulum orientation Rz(Omega t) Rx(alpha) Ry(beta); body angular velocity
//   w = Omega (-sb ca, sa, cb ca) + alpha' (cb, 0, sb) + beta' (0, 1, 0),
// inertia about the pivot A = Ix + m l^2, B = Iy + m l^2, Cz = Iz, so that
//   T2 = 1/2 [(A cb^2 + Cz sb^2 + J0x) alpha'^2 + B beta'^2]
//   T1 = Omega [(Cz - A) sb cb ca alpha' + B sa beta']
//   V_eff = -m g l ca cb + k1 alpha^2/2 + k2 beta^2/2
//           - Omega^2/2 [A sb^2 ca^2 + B sa^2 + Cz cb^2 ca^2 + J0y sa^2 + J0z ca^2].
// beta = 0 is always an equilibrium; alpha solves m g l sa + k1 alpha = Omega^2 B2 sa ca with
// B2 = B + J0y - J0z - Cz: alpha = 0 up to Omega_c^2 = (m g l + k1) / B2, then the pendulum cones.
// About (alpha*, 0): M = diag(A + J0x, B), C = [c1, G; -G, c2] with the gyroscopic
// G = Omega ca (Cz - A - B) (from d a_i/dq_j - d a_j/dq_i), and
//   K = diag(m g l ca + k1 - Omega^2 cos(2 alpha) B2, m g l ca + k2 - Omega^2 ca^2 (A - Cz)).
// The eigenvalues are the roots of det(lambda^2 M + lambda C + K), a quartic:
//   M1 M2 l^4 + (M1 c2 + M2 c1) l^3 + (M1 K2 + M2 K1 + c1 c2 + G^2) l^2 + (c1 K2 + c2 K1) l + K1
//   K2.
#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <complex>
#include <random>
#include <vector>

#include "spinvar/model/plugin_api.hpp"

namespace spinvar::test::cardan {

enum Index { kM, kL, kIx, kIy, kIz, kM0, kJ0x, kJ0y, kJ0z, kK1, kC1, kK2, kC2, kG, kParams };
constexpr const char* kNames[kParams] = {"m",   "l",   "Ix", "Iy", "Iz", "m0", "J0x",
                                         "J0y", "J0z", "k1", "c1", "k2", "c2", "g"};

class Plugin final : public ModelPlugin {
 public:
  std::string name() const override { return "cardan_pendulum"; }
  std::string description() const override { return "pendulum on a Cardan joint, test only"; }
  void build(ModelBuilder& b) const override {
    const double nominal[kParams] = {2.0,   0.5,   0.02, 0.026, 0.008, 0.3, 0.002,
                                     0.002, 0.001, 4.0,  0.3,   10.0,  0.5, 9.80665};
    const char* units[kParams] = {"kg",        "m",       "kg m^2",    "kg m^2", "kg m^2",
                                  "kg",        "kg m^2",  "kg m^2",    "kg m^2", "N m/rad",
                                  "N m s/rad", "N m/rad", "N m s/rad", "m/s^2"};
    Value v[kParams];
    for (int i = 0; i < kParams; ++i)
      v[i] = b.parameter({kNames[i], units[i], kNames[i], nominal[i],
                          i == kC1 || i == kC2 ? 0.0 : 1e-9, 1e6, i != kG});
    b.output("alpha", "rad");
    b.output("beta", "rad");
    Mechanism<Value>& m = b.mechanism();
    m.gravity = Vec3<Value>(0.0, 0.0, -v[kG]);
    Body<Value> shaft;
    shaft.name = "shaft";
    shaft.joint_axis = Vec3<Value>::UnitZ();
    shaft.driven = true;
    shaft.mass = 10.0;
    shaft.inertia = Mat3<Value>::Identity();
    m.bodies.push_back(shaft);
    Body<Value> cross;
    cross.name = "cross";
    cross.parent = 0;
    cross.joint_point = Vec3<Value>(0.0, 0.0, 0.3);
    cross.joint_axis = Vec3<Value>::UnitX();
    cross.mass = v[kM0];
    cross.inertia = Mat3<Value>::Zero();
    cross.inertia(0, 0) = v[kJ0x];
    cross.inertia(1, 1) = v[kJ0y];
    cross.inertia(2, 2) = v[kJ0z];
    m.bodies.push_back(cross);
    Body<Value> bob;
    bob.name = "pendulum";
    bob.parent = 1;
    bob.joint_axis = Vec3<Value>::UnitY();
    bob.mass = v[kM];
    bob.com = Vec3<Value>(0.0, 0.0, -v[kL]);
    bob.inertia = Mat3<Value>::Zero();
    bob.inertia(0, 0) = v[kIx];
    bob.inertia(1, 1) = v[kIy];
    bob.inertia(2, 2) = v[kIz];
    m.bodies.push_back(bob);
    JointSpring<Value> s1;
    s1.name = "pin_1";
    s1.body = 1;
    s1.stiffness = v[kK1];
    s1.damping = v[kC1];
    m.joint_springs.push_back(s1);
    JointSpring<Value> s2;
    s2.name = "pin_2";
    s2.body = 2;
    s2.stiffness = v[kK2];
    s2.damping = v[kC2];
    m.joint_springs.push_back(s2);
  }
};

inline const Model& model() {
  static const Model m(std::make_shared<Plugin>());
  return m;
}

// Random parameters that keep the coned branch stable (Ix <= Iy + J0y - J0z and k2 > k1 make
// K2 > 0 along it) and the inertias physically possible.
inline std::vector<double> random_params(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> p(kParams);
  p[kM] = 0.5 + 3.0 * u(rng);
  p[kL] = 0.2 + 0.8 * u(rng);
  p[kIx] = 0.01 + 0.02 * u(rng);
  p[kIy] = p[kIx] * (1.0 + 0.5 * u(rng));
  p[kIz] = (p[kIy] - p[kIx]) + 0.5 * p[kIx] * (0.2 + u(rng));  // |Ix - Iy| <= Iz <= Ix + Iy
  p[kM0] = 0.1 + u(rng);
  p[kJ0z] = 0.001 + 0.002 * u(rng);
  p[kJ0x] = p[kJ0z] * (1.0 + u(rng));
  p[kJ0y] = p[kJ0z] * (1.0 + 0.5 * u(rng));
  p[kK1] = 1.0 + 5.0 * u(rng);
  p[kC1] = 0.05 + 0.5 * u(rng);
  p[kK2] = p[kK1] * (1.5 + 2.0 * u(rng));
  p[kC2] = 0.05 + 0.5 * u(rng);
  p[kG] = 9.80665;
  return p;
}

// A hyper-dual number a + a1 e1 + a2 e2 + a12 e1 e2 (e1^2 = e2^2 = 0) over T, the test's own,
// for exact second derivatives of the closed forms.
template <class T>
struct HD {
  T v{}, a{}, b{}, ab{};
  HD() = default;
  HD(T x) : v(x) {}  // NOLINT
  HD(T x, T da, T db, T dab) : v(x), a(da), b(db), ab(dab) {}
  template <class U>
  HD<U> as() const {
    return {U(v), U(a), U(b), U(ab)};
  }
};
template <class T>
HD<T> operator+(const HD<T>& x, const HD<T>& y) {
  return {x.v + y.v, x.a + y.a, x.b + y.b, x.ab + y.ab};
}
template <class T>
HD<T> operator-(const HD<T>& x, const HD<T>& y) {
  return {x.v - y.v, x.a - y.a, x.b - y.b, x.ab - y.ab};
}
template <class T>
HD<T> operator-(const HD<T>& x) {
  return {-x.v, -x.a, -x.b, -x.ab};
}
template <class T>
HD<T> operator*(const HD<T>& x, const HD<T>& y) {
  return {x.v * y.v, x.v * y.a + x.a * y.v, x.v * y.b + x.b * y.v,
          x.v * y.ab + x.a * y.b + x.b * y.a + x.ab * y.v};
}
template <class T>
HD<T> apply(const HD<T>& x, T f, T f1, T f2) {
  return {f, f1 * x.a, f1 * x.b, f1 * x.ab + f2 * x.a * x.b};
}
template <class T>
HD<T> operator/(const HD<T>& x, const HD<T>& y) {
  const T r = T(1) / y.v;
  return x * apply(y, r, -r * r, T(2) * r * r * r);
}
inline HD<double> sin(const HD<double>& x) {
  return apply(x, std::sin(x.v), std::cos(x.v), -std::sin(x.v));
}
inline HD<double> cos(const HD<double>& x) {
  return apply(x, std::cos(x.v), -std::sin(x.v), -std::cos(x.v));
}

// The closed form at one speed: equilibrium angle, matrices and eigenvalues.
template <class T>
struct Point {
  T alpha{};
  std::array<T, 2> M{}, Kd{}, c{};  // M, K diagonals, dampers
  T G{};                            // gyroscopic coupling C(0, 1) = -C(1, 0)
};

// The equilibrium's alpha in doubles: 0 below the critical speed, else the root in (0, pi/2).
inline double alpha_double(const std::vector<double>& p, double w) {
  const double B = p[kIy] + p[kM] * p[kL] * p[kL];
  const double B2 = B + p[kJ0y] - p[kJ0z] - p[kIz];
  const double mgl = p[kM] * p[kG] * p[kL];
  const double k1 = p[kK1];
  if (w * w * B2 <= mgl + k1) return 0.0;
  auto f = [&](double a) {
    return mgl * std::sin(a) + k1 * a - w * w * B2 * std::sin(a) * std::cos(a);
  };
  // Bisection: f < 0 just above 0 past critical, f(pi/2) > 0.
  double lo = 1e-8, hi = std::acos(0.0);
  while (f(lo) >= 0 && lo > 1e-300) lo *= 0.5;
  for (int i = 0; i < 200 && hi - lo > 1e-16; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) < 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// The closed form over T = double or HD<double>: p may carry derivative seeds.
template <class T>
Point<T> point(const std::vector<T>& p, double w, double alpha0) {
  using std::cos;
  using std::sin;
  const T A = p[kIx] + p[kM] * p[kL] * p[kL], B = p[kIy] + p[kM] * p[kL] * p[kL], Cz = p[kIz];
  const T B2 = B + p[kJ0y] - p[kJ0z] - Cz;
  const T mgl = p[kM] * p[kG] * p[kL];
  const T w2 = T(w * w);
  Point<T> r;
  r.alpha = T(alpha0);
  if (alpha0 > 0) {
    // Newton on h(alpha) = mgl sa + k1 alpha - w^2 B2 sa ca, from the double root: each step
    // doubles the order of the derivatives that are exact.
    for (int it = 0; it < 4; ++it) {
      const T s = sin(r.alpha), c = cos(r.alpha);
      const T h = mgl * s + p[kK1] * r.alpha - w2 * B2 * s * c;
      const T dh = mgl * c + p[kK1] - w2 * B2 * (c * c - s * s);
      r.alpha = r.alpha - h / dh;
    }
  }
  const T ca = cos(r.alpha), sa = sin(r.alpha);
  r.M = {A + p[kJ0x], B};
  r.c = {p[kC1], p[kC2]};
  r.G = T(w) * ca * (Cz - A - B);
  r.Kd = {mgl * ca + p[kK1] - w2 * (ca * ca - sa * sa) * B2,
          mgl * ca + p[kK2] - w2 * ca * ca * (A - Cz)};
  return r;
}

// Coefficients of det(l^2 M + l C + K), highest power first.
template <class T>
std::array<T, 5> quartic(const Point<T>& q) {
  return {q.M[0] * q.M[1], q.M[0] * q.c[1] + q.M[1] * q.c[0],
          q.M[0] * q.Kd[1] + q.M[1] * q.Kd[0] + q.c[0] * q.c[1] + q.G * q.G,
          q.c[0] * q.Kd[1] + q.c[1] * q.Kd[0], q.Kd[0] * q.Kd[1]};
}

// The four roots of a real quartic, from its companion matrix.
inline std::vector<std::complex<double>> roots(const std::array<double, 5>& a) {
  Eigen::Matrix4d comp = Eigen::Matrix4d::Zero();
  for (int i = 0; i < 4; ++i) comp(0, i) = -a[static_cast<std::size_t>(i + 1)] / a[0];
  for (int i = 1; i < 4; ++i) comp(i, i - 1) = 1.0;
  Eigen::EigenSolver<Eigen::Matrix4d> es(comp);
  std::vector<std::complex<double>> r;
  for (int i = 0; i < 4; ++i) r.push_back(es.eigenvalues()(i));
  return r;
}

// A root of a polynomial with hyper-dual coefficients, from a double root by Newton: its
// derivatives along the coefficients' two seeds, to second order.
template <std::size_t N>
HD<std::complex<double>> polish(const std::array<HD<double>, N>& a, std::complex<double> root) {
  using C = HD<std::complex<double>>;
  C l(root);
  for (int it = 0; it < 4; ++it) {
    C p(0.0), dp(0.0);
    for (std::size_t k = 0; k < N; ++k) {
      dp = dp * l + p;
      p = p * l + a[k].template as<std::complex<double>>();
    }
    l = l - p / dp;
  }
  return l;
}

}  // namespace spinvar::test::cardan
