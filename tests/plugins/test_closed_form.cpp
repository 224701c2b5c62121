// Checks the closed-form double pendulum against things written independently here: energies
// integrated over the bars in the inertial frame, finite differences, the hand-solved critical
// speed and scaling laws of the model.
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "plugins/double_pendulum/closed_form.hpp"

namespace dp = spinvar::double_pendulum;
using Eigen::Matrix2d;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

constexpr double kPi = std::numbers::pi;

double& param(dp::Params& p, int b) {
  switch (b) {
    case dp::kM1:
      return p.m1;
    case dp::kM2:
      return p.m2;
    case dp::kL1:
      return p.L1;
    case dp::kL2:
      return p.L2;
    default:
      return p.g;
  }
}

double param(const dp::Params& p, int b) {
  dp::Params q = p;
  return param(q, b);
}

std::vector<dp::Params> random_params(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> mass(1, 5), length(0.5, 2);
  std::vector<dp::Params> out;
  for (int i = 0; i < n; ++i) {
    dp::Params p;
    p.m1 = mass(rng);
    p.m2 = mass(rng);
    p.L1 = length(rng);
    p.L2 = length(rng);
    out.push_back(p);
  }
  return out;
}

// Three-point Gauss-Legendre on [0, 1]: exact for the quadratics in s integrated below.
constexpr std::array<double, 3> kGaussX = {0.5 - 0.3872983346207417, 0.5, 0.5 + 0.3872983346207417};
constexpr std::array<double, 3> kGaussW = {5.0 / 18, 8.0 / 18, 5.0 / 18};

// Point at fraction u along bar `bar`, in the frame turning with the shaft (x radial, z up).
Vector3d bar_point(const dp::Params& p, const Vector2d& th, int bar, double u) {
  const double x1 = p.L1 * std::sin(th[0]), z1 = -p.L1 * std::cos(th[0]);
  if (bar == 0) return {u * x1, 0, u * z1};
  return {x1 + u * p.L2 * std::sin(th[1]), 0, z1 - u * p.L2 * std::cos(th[1])};
}

// d bar_point / d theta_k, by differentiating the two lines above.
Vector3d bar_point_rate(const dp::Params& p, const Vector2d& th, int bar, double u, int k) {
  if (k == 0) {
    const double f = bar == 0 ? u : 1.0;
    return {f * p.L1 * std::cos(th[0]), 0, f * p.L1 * std::sin(th[0])};
  }
  if (bar == 0) return Vector3d::Zero();
  return {u * p.L2 * std::cos(th[1]), 0, u * p.L2 * std::sin(th[1])};
}

// Kinetic energy in the inertial frame at the instant the turning frame coincides with it:
// v = Omega e_z x r + sum_k dr/dtheta_k thetadot_k.
double kinetic_energy(const dp::Params& p, double speed, const Vector2d& th, const Vector2d& thd) {
  double T = 0;
  for (int bar = 0; bar < 2; ++bar) {
    const double m = bar == 0 ? p.m1 : p.m2;
    for (int q = 0; q < 3; ++q) {
      const Vector3d r = bar_point(p, th, bar, kGaussX[q]);
      const Vector3d v = speed * Vector3d::UnitZ().cross(r) +
                         bar_point_rate(p, th, bar, kGaussX[q], 0) * thd[0] +
                         bar_point_rate(p, th, bar, kGaussX[q], 1) * thd[1];
      T += 0.5 * m * kGaussW[q] * v.squaredNorm();
    }
  }
  return T;
}

double gravity_potential(const dp::Params& p, const Vector2d& th) {
  double V = 0;
  for (int bar = 0; bar < 2; ++bar) {
    const double m = bar == 0 ? p.m1 : p.m2;
    for (int q = 0; q < 3; ++q) V += m * kGaussW[q] * p.g * bar_point(p, th, bar, kGaussX[q]).z();
  }
  return V;
}

// Routh's effective potential for a steadily driven coordinate: V - T|_{thetadot = 0}.
double v_eff(const dp::Params& p, double speed, const Vector2d& th) {
  return gravity_potential(p, th) - kinetic_energy(p, speed, th, Vector2d::Zero());
}

Vector2d fd_gradient(const dp::Params& p, double speed, const Vector2d& th, double h) {
  Vector2d g;
  for (int k = 0; k < 2; ++k) {
    const Vector2d e = h * Vector2d::Unit(k);
    g[k] = (v_eff(p, speed, th + e) - v_eff(p, speed, th - e)) / (2 * h);
  }
  return g;
}

Matrix2d fd_hessian(const dp::Params& p, double speed, const Vector2d& th, double h) {
  Matrix2d H;
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      const Vector2d a = h * Vector2d::Unit(i), b = h * Vector2d::Unit(j);
      H(i, j) = (v_eff(p, speed, th + a + b) - v_eff(p, speed, th + a - b) -
                 v_eff(p, speed, th - a + b) + v_eff(p, speed, th - a - b)) /
                (4 * h * h);
    }
  }
  return H;
}

// Size of the terms of grad V_eff, for absolute tolerances.
double force_scale(const dp::Params& p, double speed) {
  const double m = p.m1 + p.m2, L = p.L1 + p.L2;
  return m * L * (p.g + speed * speed * L);
}

std::vector<Vector2d> sample_angles() {
  return {Vector2d(0, 0), Vector2d(0.3, -0.7), Vector2d(1.1, 1.4), Vector2d(-2.0, 2.5),
          Vector2d(1.5, -1.5)};
}

// Derivative of `f(solve(p, speed))` in parameter b, by central differences.
template <class F>
Eigen::VectorXd fd_solve(const dp::Params& p, double speed, int b, double rel_step, F f) {
  dp::Params lo = p, hi = p;
  const double h = rel_step * param(hi, b);
  param(hi, b) += h;
  param(lo, b) -= h;
  const dp::Point a = dp::solve(hi, speed), c = dp::solve(lo, speed);
  REQUIRE(a.stable);
  REQUIRE(c.stable);
  return (f(a) - f(c)) / (2 * h);
}

}  // namespace

TEST_CASE("critical speed of the nominal pendulum", "[closed_form]") {
  const dp::Params p;
  // det(diag(gA, gB) - lam M0) = 0 solved by hand for m = 3 kg, L = 1 m.
  const double by_hand = std::sqrt(p.g * (3 - 6 / std::sqrt(7.0)));
  CHECK(dp::critical_speed(p) == Approx(by_hand).epsilon(1e-12));
  CHECK(dp::critical_speed(p) == Approx(2.679).margin(1e-3));
  CHECK(dp::rest_frequencies(p)[1] ==
        Approx(std::sqrt(p.g * (3 + 6 / std::sqrt(7.0)))).epsilon(1e-12));

  const dp::Point rest = dp::solve(p, 0);
  REQUIRE(rest.stable);
  CHECK(rest.omega[0] == Approx(dp::critical_speed(p)).epsilon(1e-12));
}

TEST_CASE("below the critical speed omega_i^2 = omega_i(0)^2 - Omega^2", "[closed_form]") {
  std::vector<dp::Params> params = random_params(10, 11);
  params.insert(params.begin(), dp::Params{});
  for (const dp::Params& p : params) {
    const double wc = dp::critical_speed(p);
    const dp::Point rest = dp::solve(p, 0);
    REQUIRE(rest.stable);
    for (double f : {0.1, 0.5, 0.9, 0.99}) {
      const double w = f * wc;
      const dp::Point pt = dp::solve(p, w);
      REQUIRE(pt.converged);
      REQUIRE(pt.stable);
      CHECK(pt.theta1 == 0);
      CHECK(pt.theta2 == 0);
      for (int i = 0; i < 2; ++i) {
        const double w0sq = rest.omega[i] * rest.omega[i];
        CHECK(pt.omega[i] * pt.omega[i] == Approx(w0sq - w * w).margin(1e-10 * w0sq));
      }
    }
    // Just above, the vertical pose is no longer a minimum and the result leaves it.
    CHECK(dp::hessian(p, 1.001 * wc, Vector2d::Zero()).determinant() < 0);
    const dp::Point above = dp::solve(p, 1.001 * wc);
    REQUIRE(above.stable);
    CHECK(above.theta1 > 0);
  }
}

TEST_CASE("mass matrix and effective potential from the inertial kinetic energy", "[closed_form]") {
  for (const dp::Params& p : random_params(5, 3)) {
    for (double w : {0.0, 2.0, 7.5}) {
      for (const Vector2d& th : sample_angles()) {
        // T = T0 + l.qd + 1/2 qd^T M qd: these second differences give M_ij exactly.
        const double T0 = kinetic_energy(p, w, th, Vector2d::Zero());
        Matrix2d M_ref;
        for (int i = 0; i < 2; ++i) {
          for (int j = 0; j < 2; ++j) {
            M_ref(i, j) = kinetic_energy(p, w, th, Vector2d::Unit(i) + Vector2d::Unit(j)) -
                          kinetic_energy(p, w, th, Vector2d::Unit(i)) -
                          kinetic_energy(p, w, th, Vector2d::Unit(j)) + T0;
          }
        }
        const double Mscale = M_ref.norm();
        CHECK((dp::mass(p, th) - M_ref).norm() <= 1e-12 * Mscale);
        // No term linear in thetadot: no gyroscopic matrix.
        for (int k = 0; k < 2; ++k) {
          const double lin = kinetic_energy(p, w, th, Vector2d::Unit(k)) -
                             kinetic_energy(p, w, th, -Vector2d::Unit(k));
          CHECK(std::abs(lin) <= 1e-12 * (Mscale + T0));
        }
        // Same effective potential up to a constant.
        const double c0 = v_eff(p, w, Vector2d::Zero()) - dp::potential(p, w, Vector2d::Zero());
        CHECK(v_eff(p, w, th) - dp::potential(p, w, th) ==
              Approx(c0).margin(1e-12 * force_scale(p, w)));
      }
    }
  }
}

TEST_CASE("gradient and hessian against finite differences of V_eff", "[closed_form]") {
  for (const dp::Params& p : random_params(5, 4)) {
    for (double w : {0.0, 2.5, 6.0, 12.0}) {
      const double s = force_scale(p, w);
      for (const Vector2d& th : sample_angles()) {
        CHECK((dp::gradient(p, w, th) - fd_gradient(p, w, th, 1e-5)).lpNorm<Eigen::Infinity>() <=
              1e-8 * s);
        CHECK((dp::hessian(p, w, th) - fd_hessian(p, w, th, 1e-4)).lpNorm<Eigen::Infinity>() <=
              1e-6 * s);
        // Tighter: hessian against differences of the gradient, and third derivatives.
        for (int k = 0; k < 2; ++k) {
          const Vector2d e = 1e-6 * Vector2d::Unit(k);
          const Vector2d dg = (dp::gradient(p, w, th + e) - dp::gradient(p, w, th - e)) / 2e-6;
          CHECK((dp::hessian(p, w, th).col(k) - dg).lpNorm<Eigen::Infinity>() <= 1e-8 * s);
          const Matrix2d dH = (dp::hessian(p, w, th + e) - dp::hessian(p, w, th - e)) / 2e-6;
          CHECK((dp::hessian_derivative(p, w, th, k) - dH).lpNorm<Eigen::Infinity>() <= 1e-8 * s);
          const Matrix2d dM = (dp::mass(p, th + e) - dp::mass(p, th - e)) / 2e-6;
          CHECK((dp::mass_derivative(p, th, k) - dM).lpNorm<Eigen::Infinity>() <=
                1e-8 * dp::mass(p, th).norm());
        }
      }
    }
  }
}

TEST_CASE("parameter partials at fixed theta against finite differences", "[closed_form]") {
  for (const dp::Params& p : random_params(4, 5)) {
    for (double w : {0.0, 3.0, 9.0}) {
      for (const Vector2d& th : sample_angles()) {
        const dp::ParamJacobian dg = dp::gradient_partials(p, w, th);
        for (int b = 0; b < dp::kParams; ++b) {
          dp::Params hi = p, lo = p;
          const double h = 1e-5 * param(hi, b);
          param(hi, b) += h;
          param(lo, b) -= h;
          const double s = force_scale(p, w) / param(hi, b);
          // Independent: mixed differences of the integrated V_eff.
          const Vector2d ref =
              (fd_gradient(hi, w, th, 1e-5) - fd_gradient(lo, w, th, 1e-5)) / (2 * h);
          CHECK((dg.col(b) - ref).lpNorm<Eigen::Infinity>() <= 1e-5 * s);
          // Tight: differences of the tested functions themselves.
          const Vector2d ref2 = (dp::gradient(hi, w, th) - dp::gradient(lo, w, th)) / (2 * h);
          CHECK((dg.col(b) - ref2).lpNorm<Eigen::Infinity>() <= 1e-8 * s);
          const Matrix2d dH = (dp::hessian(hi, w, th) - dp::hessian(lo, w, th)) / (2 * h);
          CHECK((dp::hessian_partial(p, w, th, b) - dH).lpNorm<Eigen::Infinity>() <= 1e-8 * s);
          const Matrix2d dM = (dp::mass(hi, th) - dp::mass(lo, th)) / (2 * h);
          CHECK((dp::mass_partial(p, th, b) - dM).lpNorm<Eigen::Infinity>() <=
                1e-8 * dp::mass(p, th).norm() / param(hi, b));
        }
      }
    }
  }
}

TEST_CASE("modes are mass-normalised eigenvectors of (K, M)", "[closed_form]") {
  for (const dp::Params& p : random_params(10, 6)) {
    for (double w : {0.0, 2.0, 4.0, 8.0, 12.0}) {
      const dp::Point pt = dp::solve(p, w);
      REQUIRE(pt.stable);
      const Vector2d th(pt.theta1, pt.theta2);
      CHECK((pt.M - dp::mass(p, th)).norm() == 0);
      CHECK((pt.K - dp::hessian(p, w, th)).norm() == 0);
      CHECK((pt.modes.transpose() * pt.M * pt.modes - Matrix2d::Identity()).norm() <= 1e-12);
      const Matrix2d lam = pt.omega.cwiseAbs2().asDiagonal();
      CHECK((pt.K * pt.modes - pt.M * pt.modes * lam).norm() <= 1e-12 * pt.K.norm());
      CHECK(pt.omega[0] > 0);
      CHECK(pt.omega[0] < pt.omega[1]);
      CHECK(pt.modes(0, 0) >= 0);
      CHECK(pt.modes(0, 1) >= 0);
    }
  }
}

TEST_CASE("deflected branch above the critical speed", "[closed_form]") {
  std::vector<dp::Params> params = random_params(30, 7);
  params.insert(params.begin(), dp::Params{});
  for (const dp::Params& p : params) {
    const double wc = dp::critical_speed(p);
    std::vector<double> speeds = {1.0001 * wc, 1.01 * wc, 1.2 * wc, 2 * wc};
    for (double w = 3; w <= 12; w += 1.5) {
      if (w > 1.0001 * wc) speeds.push_back(w);
    }
    speeds.push_back(12);
    for (double w : speeds) {
      const dp::Point pt = dp::solve(p, w);
      REQUIRE(pt.converged);
      REQUIRE(pt.stable);
      const Vector2d th(pt.theta1, pt.theta2);
      CHECK(dp::gradient(p, w, th).lpNorm<Eigen::Infinity>() <= 1e-14 * force_scale(p, w));
      CHECK(pt.theta1 > 0);
      CHECK(pt.theta2 > pt.theta1);
      CHECK(pt.theta2 < kPi / 2);
      CHECK(pt.dtheta.allFinite());
      CHECK(pt.domega.allFinite());
    }
  }
}

TEST_CASE("angles grow towards pi/2 and frequencies rise above critical", "[closed_form]") {
  const dp::Params p;
  const double wc = dp::critical_speed(p);
  dp::Point prev = dp::solve(p, 1.001 * wc);
  for (double w = 1.01 * wc; w <= 12; w *= 1.05) {
    const dp::Point pt = dp::solve(p, w);
    REQUIRE(pt.stable);
    CHECK(pt.theta1 > prev.theta1);
    CHECK(pt.theta2 > prev.theta2);
    CHECK(pt.omega[0] > prev.omega[0]);
    CHECK(pt.omega[1] > prev.omega[1]);
    prev = pt;
  }
  double gap = kPi / 2;
  for (double w : {12.0, 30.0, 100.0, 300.0}) {
    const dp::Point pt = dp::solve(p, w);
    REQUIRE(pt.stable);
    CHECK(pt.theta2 > pt.theta1);
    CHECK(kPi / 2 - pt.theta1 < gap);
    gap = kPi / 2 - pt.theta1;
  }
  CHECK(gap < 1e-3);
  CHECK(gap > 0);
}

TEST_CASE("at and near the critical speed the result is flagged, not NaN", "[closed_form]") {
  for (const dp::Params& p : random_params(5, 8)) {
    const double wc = dp::critical_speed(p);
    const dp::Point at = dp::solve(p, wc);
    CHECK(at.converged);
    CHECK_FALSE(at.stable);
    CHECK(at.theta1 == 0);
    CHECK(at.theta2 == 0);
    CHECK(at.omega.allFinite());
    CHECK(at.omega[0] == 0);
    const double w2 = dp::rest_frequencies(p)[1];
    CHECK(at.omega[1] == Approx(std::sqrt(w2 * w2 - wc * wc)).epsilon(1e-10));
    CHECK(at.dtheta.hasNaN());  // undefined there, and flagged by stable = false
    CHECK(at.modes.allFinite());
    CHECK(at.K.allFinite());
    for (double d : {-1e-9, 1e-9}) {
      const dp::Point pt = dp::solve(p, wc * (1 + d));
      CHECK(pt.converged);
      CHECK(pt.stable);
      CHECK(pt.omega.allFinite());
      CHECK(pt.domega.allFinite());
      // omega_1^2 ~ wc^2 - Omega^2 below; twice Omega^2 - wc^2 on the pitchfork above.
      const double expected = wc * std::sqrt(2 * std::abs(d) * (d > 0 ? 2 : 1));
      CHECK(pt.omega[0] == Approx(expected).epsilon(1e-3));
    }
  }
}

TEST_CASE("dtheta and domega against finite differences of solve", "[closed_form]") {
  std::vector<dp::Params> params = random_params(6, 9);
  params.insert(params.begin(), dp::Params{});
  const auto angles = [](const dp::Point& q) {
    return Eigen::VectorXd(Vector2d(q.theta1, q.theta2));
  };
  const auto freqs = [](const dp::Point& q) { return Eigen::VectorXd(q.omega); };
  for (const dp::Params& p : params) {
    const double wc = dp::critical_speed(p);
    for (double w : {0.0, 0.5 * wc, 0.95 * wc, 1.05 * wc, 1.5 * wc, 6.0, 12.0}) {
      const dp::Point pt = dp::solve(p, w);
      REQUIRE(pt.stable);
      for (int b = 0; b < dp::kParams; ++b) {
        const double pb = param(p, b);
        // Compared per relative parameter change: rad and fractions of omega.
        const Vector2d fd_th = pb * fd_solve(p, w, b, 1e-5, angles);
        const Vector2d fd_om = pb * fd_solve(p, w, b, 1e-5, freqs);
        const Vector2d an_th = pb * pt.dtheta.col(b);
        const Vector2d an_om = pb * pt.domega.col(b);
        for (int i = 0; i < 2; ++i) {
          CHECK(an_th[i] == Approx(fd_th[i]).epsilon(1e-6).margin(1e-9));
          CHECK(an_om[i] == Approx(fd_om[i]).epsilon(1e-6).margin(1e-9 * pt.omega[i]));
        }
      }
    }
  }
}

TEST_CASE("sensitivities obey the scaling laws of the model", "[closed_form]") {
  // Scaling both masses changes nothing; scaling both lengths by s equals g -> g / s; and
  // omega(lambda g, sqrt(lambda) Omega) = sqrt(lambda) omega(g, Omega) at fixed angles.
  for (const dp::Params& p : random_params(5, 10)) {
    for (double w : {1.0, 4.0, 10.0}) {
      const dp::Point pt = dp::solve(p, w);
      REQUIRE(pt.stable);
      const auto& dth = pt.dtheta;
      const auto& dom = pt.domega;
      const Vector2d mass_th = p.m1 * dth.col(dp::kM1) + p.m2 * dth.col(dp::kM2);
      const Vector2d mass_om = p.m1 * dom.col(dp::kM1) + p.m2 * dom.col(dp::kM2);
      CHECK(mass_th.norm() <= 1e-10);
      CHECK(mass_om.norm() <= 1e-10 * pt.omega.norm());
      const Vector2d len_th =
          p.L1 * dth.col(dp::kL1) + p.L2 * dth.col(dp::kL2) + p.g * dth.col(dp::kG);
      const Vector2d len_om =
          p.L1 * dom.col(dp::kL1) + p.L2 * dom.col(dp::kL2) + p.g * dom.col(dp::kG);
      CHECK(len_th.norm() <= 1e-10);
      CHECK(len_om.norm() <= 1e-10 * pt.omega.norm());
      // d/dlambda at lambda = 1: g domega/dg + (Omega/2) domega/dOmega = omega / 2.
      const double h = 1e-6 * w;
      const Vector2d dw = (dp::solve(p, w + h).omega - dp::solve(p, w - h).omega) / (2 * h);
      const Vector2d lhs = p.g * dom.col(dp::kG) + w / 2 * dw;
      CHECK((lhs - pt.omega / 2).norm() <= 1e-6 * pt.omega.norm());
    }
  }
}
