#pragma once
// Closed-form reference for the rotating chain: written directly from the chain's effective
// potential and mass matrix, independent of the multibody machinery it is used to test.
//
// N uniform slender links (mass m_i, length L_i) hang in series from a pin on the axis of a
// shaft turning at Omega; the pins are parallel, horizontal and turn with the shaft, so the
// chain moves in a vertical plane through the axis. theta_i is link i's absolute angle from the
// downward vertical. A point at distance s along link k sits at
//   x = sum_{j<k} L_j sin theta_j + s sin theta_k,   y = -sum_{j<k} L_j cos theta_j - s cos
//   theta_k.
// Its velocity in the plane is r_theta thetad, and the shaft adds Omega x normal to the plane,
// so T = 1/2 thetad^T M thetad + 1/2 Omega^2 int x^2 dm with no term linear in thetad (no
// gyroscopic coupling). Integrating the line masses, with S_j = sum_{k>j} m_k:
//   a_j   = L_j (m_j / 2 + S_j)                      (first moments)
//   c_jj  = L_j^2 (m_j / 3 + S_j),  c_ij = L_i L_j (m_j / 2 + S_j) for i < j   (symmetric c)
//   M_ij  = c_ij cos(theta_i - theta_j),   int x^2 dm = sum_ij c_ij sin theta_i sin theta_j,
//   V_eff = -g sum_j a_j cos theta_j - Omega^2 / 2 sum_ij c_ij sin theta_i sin theta_j
//           + 1/2 sum_i k_i (theta_i - theta_{i-1})^2      (theta_0 = 0: the shaft),
// with a torsional spring k_i and damper d_i at pin i (Rayleigh function
// 1/2 sum_i d_i (thetad_i - thetad_{i-1})^2). The linearised motion about an equilibrium
// grad V_eff = 0 is M thetad'' + D thetad' + K theta = 0 with K = hess V_eff.
//
// The stable equilibrium: the vertical pose while K(0) is positive definite; past the first
// critical speed (K(0) singular), the minimum of V_eff reached by continuation in Omega^2 from
// the critical speed along its buckling mode, first link deflected to theta_1 > 0.
// Parameter derivatives are total (with d theta* / d b = -K^-1 d grad / d b) and exact:
// forward-mode dual numbers through the expressions above.
#include <Eigen/Dense>
#include <complex>
#include <vector>

namespace spinvar::rotating_chain {

struct Params {
  std::vector<double> mass, length;        // per link, kg and m
  std::vector<double> stiffness, damping;  // per pin (pin 1: shaft to link 1), N m/rad, N m s/rad
  double g = 9.80665;
  std::size_t links() const { return mass.size(); }
};

// Uniform chain: n links of mass m and length L, pin springs k and dampers d.
Params uniform(std::size_t n, double m, double L, double k = 0.0, double d = 0.0);

// d / d parameter, one column block per kind (links x links each, g one column).
struct Derivatives {
  Eigen::MatrixXd mass, length, stiffness, damping;  // (mode, link)
  Eigen::VectorXd g;                                 // (mode)
};

struct Point {
  bool converged = false;  // equilibrium found to working precision
  bool stable = false;     // K positive definite there
  Eigen::VectorXd theta;   // absolute angles, rad
  Eigen::MatrixXd M, D, K;
  // Per mode, ascending natural frequency |lambda|: the eigenvalue with Im >= 0, the damped
  // natural frequency Im(lambda) (NaN if the mode does not oscillate) and the damping ratio.
  std::vector<std::complex<double>> lambda;
  Eigen::VectorXd frequency, damping_ratio;
  Derivatives dfrequency;  // NaN where undefined (not converged, not stable, overdamped)
  double gradient_norm = 0;
};

// The first critical speed: smallest Omega with K(0) singular, sqrt of the smallest eigenvalue
// of (g diag(a) + K_spring) v = Omega^2 c v.
double critical_speed(const Params& p);
Point solve(const Params& p, double speed);

// Pieces, exposed for tests.
double potential(const Params& p, double speed, const Eigen::VectorXd& theta);
Eigen::VectorXd gradient(const Params& p, double speed, const Eigen::VectorXd& theta);
Eigen::MatrixXd hessian(const Params& p, double speed, const Eigen::VectorXd& theta);
Eigen::MatrixXd mass_matrix(const Params& p, const Eigen::VectorXd& theta);
Eigen::MatrixXd damping_matrix(const Params& p);

}  // namespace spinvar::rotating_chain
