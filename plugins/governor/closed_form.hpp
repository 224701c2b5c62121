#pragma once
// Closed-form ("analytic method") reference for the centrifugal governor of the model card:
// equations derived by hand, independent of the multibody machinery they are used to test.
//
// Frame turning with the spindle, y up the spin axis. Both arms hang from O1 = (0, h, 0) at the
// angle phi from the downward vertical, positive outward: ball i at (-+l_i sin phi, h - l_i cos
// phi), link points P, Q at (-+a sin phi, h - a cos phi). The collar O4 = (0, y, 0) hangs below
// P and Q on links of length L:
//   y(phi) = h - a cos phi - r,  r = sqrt(L^2 - a^2 sin^2 phi)   (r = L cos beta, beta the
//   angle of a link to the vertical).
// Because P and Q sit at the same offset a and both links have the same length, the collar fixes
// both arm angles through the same y(phi): phi1 = phi2 = phi is kinematic, and one coordinate
// remains even if the two balls or arms differ. In the inertial frame the ball velocity is
// Omega e_y x r + r_phi phid with the two parts orthogonal (the first is normal to the plane),
// the ball angular velocity is Omega e_y -+ phid e_z (so an isotropic inertia J only adds
// J phid^2 per ball), and the collar moves along the axis with y' phid and spins at Omega
// (a constant). Hence T = 1/2 M(phi) phid^2 + 1/2 Omega^2 I sin^2 phi + const, with no term
// linear in phid (no gyroscopic coupling), and the Rayleigh function of the axial damper is
// 1/2 c (y' phid)^2. With G = m1 l1 + m2 l2, I = m1 l1^2 + m2 l2^2, s = h - y the spring length:
//   V_eff(phi) = g (m1 + m2) h - g G cos phi + mc g y + k/2 (s - l0)^2 - Omega^2/2 I sin^2 phi,
//   M(phi) = I + 2 J + mc y'^2,  C(phi) = c y'^2,  K = V_eff''(phi*) at V_eff'(phi*) = 0.
// (Symmetric case: I = 2 mb l^2, G = 2 mb l, as in the brief; M' does not enter K at an
// equilibrium since it multiplies phid^2.) The linearised motion M x'' + C x' + K x = 0 has
// lambda = (-C + sqrt(C^2 - 4 M K)) / (2 M).
//
// All parameter derivatives are total (they include the shift of the equilibrium,
// dphi*/db = -(d V_eff'/d b) / V_eff'') and are exact (forward-mode dual numbers on the
// hand-written expressions), not finite differences.
//
// Paired parameters (ball_mass_1/2, arm_length_1/2): the paper and the plugin's analytic method
// treat the symmetric mechanism, Params::symmetric() checks it. Since phi1 = phi2 holds
// kinematically, the expressions above are in fact exact for unequal balls and arms too, and the
// derivative with respect to one ball mass (or one arm length) is its true one-sided derivative.
// At a symmetric point it equals HALF of the derivative along the symmetric direction (both
// balls, or both arms, changed together): the two balls enter G and I as a sum of identical
// terms, so by symmetry each contributes equally to the first-order change.
#include <array>
#include <complex>
#include <string_view>

namespace spinvar::governor {

// Parameter order for every derivative array (the plugin's declaration order). All but g are
// design variables.
inline constexpr int kParams = 13;
enum ParamIndex : int {
  kK = 0,             // spring stiffness, N/m
  kC = 1,             // damper constant, N s/m
  kFreeLength = 2,    // spring free length, m
  kBallMass1 = 3,     // kg
  kBallMass2 = 4,     // kg
  kBallInertia = 5,   // each ball, about any axis through its centre, kg m^2
  kArmLength1 = 6,    // hinge O1 to ball 1 centre, m
  kArmLength2 = 7,    // m
  kLinkOffset = 8,    // hinge O1 to link point P (Q), m
  kLinkLength = 9,    // P-O4 and Q-O4, m
  kCollarMass = 10,   // kg
  kHingeHeight = 11,  // y of O1, m
  kG = 12,            // gravity, m/s^2 (not a design variable)
};
inline constexpr std::array<std::string_view, kParams> kParamNames = {"k",
                                                                      "c",
                                                                      "free_length",
                                                                      "ball_mass_1",
                                                                      "ball_mass_2",
                                                                      "ball_inertia",
                                                                      "arm_length_1",
                                                                      "arm_length_2",
                                                                      "link_offset",
                                                                      "link_length",
                                                                      "collar_mass",
                                                                      "hinge_height",
                                                                      "g"};

using ParamArray = std::array<double, kParams>;

struct Params {
  ParamArray v{};
  // The model card: k 1000, c 400, l0 0.15, balls 1 kg / 0.1 kg m^2 at 0.16 m, a 0.08, L 0.1092,
  // collar 1 kg, h 0.2, g 9.80665.
  static Params nominal();
  double& operator[](int b) { return v[b]; }
  double operator[](int b) const { return v[b]; }
  // ball_mass_1 == ball_mass_2 and arm_length_1 == arm_length_2, to within rel_tol relative
  // (exact equality by default): the symmetric mechanism of the paper.
  bool symmetric(double rel_tol = 0) const;
};

struct Point {
  bool converged = false;      // an equilibrium (minimum of V_eff) found to working precision
  bool stable = false;         // K > 0 there (M > 0 always)
  bool overdamped = false;     // C^2 >= 4 M K: no oscillation, frequency and dfrequency are NaN
  int minima = 0;              // minima of V_eff found on [0, phi_max); the lowest is returned
  double phi = 0;              // equilibrium arm angle, rad (both arms)
  double collar = 0;           // equilibrium collar height y*, m
  double M = 0, C = 0, K = 0;  // kg m^2, N m s, N m (per rad^2)
  double residual = 0;         // |V_eff'(phi*)|, N m
  // Root with the larger real part: (-C + i sqrt(4MK - C^2)) / (2M) when underdamped, the
  // slower real root (-C + sqrt(C^2 - 4MK)) / (2M) when overdamped.
  std::complex<double> lambda{0, 0};
  double frequency = 0;      // damped natural frequency Im(lambda), rad/s; NaN if overdamped
  double damping_ratio = 0;  // C / (2 sqrt(K M)); NaN if not stable
  // Tension in each link at the equilibrium (positive = tension, N) from the vertical balance of
  // the collar: 2 T cos(beta) + k (s - l0) - mc g = 0. With unequal balls it is the mean of the
  // two tensions (see arm_link_tensions).
  double link_tension = 0;
  // Total derivatives in ParamIndex order; NaN where the quantity is undefined (not converged;
  // not stable; dfrequency when overdamped).
  ParamArray dfrequency{}, ddamping{}, dphi{}, dcollar{};
  ParamArray dM{}, dC{}, dK{};
};

// Largest arm angle the links allow (a sin phi < L): pi when a < L, else asin(L / a).
double phi_max(const Params& p);

// The stable equilibrium at spindle speed `speed` (rad/s): V_eff' is sampled on [0, phi_max),
// every sign change from - to + (and phi = 0 when V_eff''(0) > 0) is refined by safeguarded
// Newton (bisection fallback), and the candidate with the lowest V_eff is returned.
Point solve(const Params& p, double speed);

// Pieces, exposed for tests; phi-derivatives at fixed parameters.
double collar_height(const Params& p, double phi);            // y(phi)
double collar_slope(const Params& p, double phi);             // y'(phi)
double collar_curvature(const Params& p, double phi);         // y''(phi)
double potential(const Params& p, double speed, double phi);  // V_eff (constant included)
double gradient(const Params& p, double speed, double phi);   // V_eff'
double stiffness(const Params& p, double speed, double phi);  // V_eff''
double mass(const Params& p, double phi);                     // M(phi)
double damping(const Params& p, double phi);                  // C(phi)
// Partials at fixed phi in ParamIndex order: d V_eff' / d b and d V_eff'' / d b.
ParamArray gradient_partials(const Params& p, double speed, double phi);
ParamArray stiffness_partials(const Params& p, double speed, double phi);
// Link tension from the collar balance at pose phi (meaningful at an equilibrium).
double link_tension(const Params& p, double phi);
// Tensions in the P (ball 1) and Q (ball 2) links from the moment balance of each arm about
// O1, T_i = m_i l_i sin phi (Omega^2 l_i cos phi - g) / (y' cos beta); at an equilibrium their
// mean equals link_tension. NaN at phi = 0 (y' = 0, the arm balance does not fix T).
std::array<double, 2> arm_link_tensions(const Params& p, double speed, double phi);

}  // namespace spinvar::governor
