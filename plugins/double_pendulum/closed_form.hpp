#pragma once
// Closed-form ("analytic method") reference for the rotating double pendulum of the model card:
// equations derived by hand, independent of the multibody machinery they are used to test.
//
// In the plane turning with the shaft, T = 1/2 qd^T M(theta) qd + 1/2 Omega^2 J(theta) with no
// term linear in qd (the transport velocity is normal to the plane), so the linearised motion
// about an equilibrium is M qdd + K q = 0 with K the Hessian of the effective potential
//   V_eff = -g A cos th1 - g B cos th2 - Omega^2 / 2 * J,
//   J = P sin^2 th1 + Q sin th1 sin th2 + R sin^2 th2,
//   M = [[P, Q/2 cos(th1 - th2)], [Q/2 cos(th1 - th2), R]],
// A = (m1/2 + m2) L1, B = m2 L2 / 2, P = (m1/3 + m2) L1^2, Q = m2 L1 L2, R = m2 L2^2 / 3.
#include <Eigen/Dense>

namespace spinvar::double_pendulum {

struct Params {
  double m1 = 3, m2 = 3, L1 = 1, L2 = 1, g = 9.80665;
};

// Parameter order for all derivative arrays: m1, m2, L1, L2, g.
inline constexpr int kParams = 5;
enum ParamIndex : int { kM1 = 0, kM2 = 1, kL1 = 2, kL2 = 3, kG = 4 };

using ParamJacobian = Eigen::Matrix<double, 2, kParams>;

// Within |Omega^2 / omega_c^2 - 1| <= kCriticalBand the pose is reported vertical, converged,
// not stable, with omega_1 = 0 and NaN derivatives: K is singular to working precision and the
// derivatives are unbounded there. Outside it, accuracy near the critical speed degrades like
// 1e-16 / |Omega^2 / omega_c^2 - 1| relative (the problem's own conditioning).
inline constexpr double kCriticalBand = 1e-12;

struct Point {
  bool converged = false;  // equilibrium found
  bool stable = false;     // K positive definite at it
  double theta1 = 0, theta2 = 0;
  Eigen::Matrix2d M = Eigen::Matrix2d::Zero(), K = Eigen::Matrix2d::Zero();  // at the equilibrium
  // Natural frequencies, ascending, rad/s; a mode whose eigenvalue is not positive gets 0.
  Eigen::Vector2d omega = Eigen::Vector2d::Zero();
  // Columns: mass-normalised mode shapes in (theta1, theta2), signed with theta1 entry >= 0.
  Eigen::Matrix2d modes = Eigen::Matrix2d::Zero();
  // Total derivatives; NaN when undefined (not converged, or K singular / not stable).
  ParamJacobian dtheta = ParamJacobian::Zero();  // d theta* / d b (implicit function theorem)
  ParamJacobian domega = ParamJacobian::Zero();  // d omega_i / d b incl. the equilibrium shift
  double gradient_norm = 0;                      // max |grad V_eff| at the returned pose, N m
};

// omega_1 at rest: the speed at which the vertical pose loses stability.
double critical_speed(const Params& p);
// Both natural frequencies of the vertical pose at rest, ascending.
Eigen::Vector2d rest_frequencies(const Params& p);

// The stable equilibrium at `speed`: vertical below the critical speed, the deflected branch
// with theta1 > 0 above it.
Point solve(const Params& p, double speed);

// Pieces, exposed for tests. Derivatives in theta are at fixed parameters; partials in the
// parameters (index b in ParamIndex order) are at fixed theta.
double potential(const Params& p, double speed, const Eigen::Vector2d& theta);
Eigen::Vector2d gradient(const Params& p, double speed, const Eigen::Vector2d& theta);
Eigen::Matrix2d hessian(const Params& p, double speed, const Eigen::Vector2d& theta);
// d hessian / d theta_k, k in {0, 1}: the third derivatives of V_eff.
Eigen::Matrix2d hessian_derivative(const Params& p, double speed, const Eigen::Vector2d& theta,
                                   int k);
ParamJacobian gradient_partials(const Params& p, double speed, const Eigen::Vector2d& theta);
Eigen::Matrix2d hessian_partial(const Params& p, double speed, const Eigen::Vector2d& theta, int b);
Eigen::Matrix2d mass(const Params& p, const Eigen::Vector2d& theta);
Eigen::Matrix2d mass_derivative(const Params& p, const Eigen::Vector2d& theta, int k);
Eigen::Matrix2d mass_partial(const Params& p, const Eigen::Vector2d& theta, int b);

}  // namespace spinvar::double_pendulum
