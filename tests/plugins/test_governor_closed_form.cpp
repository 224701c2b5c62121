// Checks the closed-form governor against things written independently here: the positions of
// the balls, link points and collar built from the geometry of the card, an inertial kinetic
// energy, a dissipation function and a potential assembled from those positions, free-body
// balances of the collar and of the arms, finite differences of solve, and scaling laws.
#include <Eigen/Dense>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

// Relative path: the double pendulum has a closed_form.hpp of its own on the include path.
#include "plugins/governor/closed_form.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/analysis/tracking.hpp"
#include "support/support.hpp"

namespace gv = spinvar::governor;
using Eigen::Vector3d;

namespace {

constexpr double kPi = std::numbers::pi;

// Parameter sets near the card: every design variable within +-10 %, the two balls and the two
// arms kept equal unless `symmetric` is false. Sets in which the hanging pose phi = 0 is (nearly)
// stable at rest are skipped: there the deflected branch is born in a pitchfork at some speed,
// where derivatives are unbounded (that regime has its own test below). Some sets are
// overdamped near the damping peak (zeta peaks at 0.98 on the card); tests allow for it.
double stiffness_at_rest_hanging(const gv::Params& p);
std::vector<gv::Params> random_params(int n, unsigned seed, bool symmetric = true) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> f(0.9, 1.1);
  std::vector<gv::Params> out;
  while (int(out.size()) < n) {
    gv::Params p = gv::Params::nominal();
    for (int b = 0; b < gv::kG; ++b) p[b] *= f(rng);
    if (symmetric) {
      p[gv::kBallMass2] = p[gv::kBallMass1];
      p[gv::kArmLength2] = p[gv::kArmLength1];
    }
    if (stiffness_at_rest_hanging(p) < -0.2) out.push_back(p);
  }
  return out;
}

// ---- Geometry of the card, in the frame turning with the spindle (y up the axis) ----------

Vector3d hinge(const gv::Params& p) { return {0, p[gv::kHingeHeight], 0}; }

// Point at distance d from O1 along arm i (i = 0: ball 1 on -x, i = 1: ball 2 on +x); phi from
// the downward vertical, positive outward.
Vector3d arm_point(const gv::Params& p, int i, double phi, double d) {
  const double side = i == 0 ? -1 : 1;
  return hinge(p) + d * Vector3d(side * std::sin(phi), -std::cos(phi), 0);
}

Vector3d ball(const gv::Params& p, int i, double phi) {
  return arm_point(p, i, phi, p[i == 0 ? gv::kArmLength1 : gv::kArmLength2]);
}

Vector3d link_point(const gv::Params& p, int i, double phi) {
  return arm_point(p, i, phi, p[gv::kLinkOffset]);
}

// Collar centre on the axis at distance link_length from P, below P: |P - O4|^2 = L^2 solved
// for the axial coordinate.
Vector3d collar(const gv::Params& p, double phi) {
  const Vector3d P = link_point(p, 0, phi);
  const double L = p[gv::kLinkLength];
  return {0, P.y() - std::sqrt(L * L - P.x() * P.x()), 0};
}

double spring_length(const gv::Params& p, double phi) { return (hinge(p) - collar(p, phi)).norm(); }

// d/dphi of a position by a 4th-order central difference.
template <class F>
Vector3d rate(F f, double phi) {
  const double h = 1e-4;
  return (8 * (f(phi + h) - f(phi - h)) - (f(phi + 2 * h) - f(phi - 2 * h))) / (12 * h);
}

// Kinetic energy in the inertial frame at the instant the turning frame coincides with it:
// v = Omega e_y x r + r_phi phid; balls spin at Omega e_y -+ phid e_z (isotropic inertia J);
// the collar spins at Omega e_y with I_yy = 0.125 (Table 2; a constant).
double kinetic_energy(const gv::Params& p, double speed, double phi, double phid) {
  const Vector3d w = speed * Vector3d::UnitY();
  double T = 0;
  for (int i = 0; i < 2; ++i) {
    const double m = p[i == 0 ? gv::kBallMass1 : gv::kBallMass2];
    const Vector3d r = ball(p, i, phi);
    const Vector3d v = w.cross(r) + rate([&](double q) { return ball(p, i, q); }, phi) * phid;
    const Vector3d om = w + (i == 0 ? -1.0 : 1.0) * phid * Vector3d::UnitZ();
    T += 0.5 * m * v.squaredNorm() + 0.5 * p[gv::kBallInertia] * om.squaredNorm();
  }
  const Vector3d rc = collar(p, phi);
  const Vector3d vc = w.cross(rc) + rate([&](double q) { return collar(p, q); }, phi) * phid;
  T += 0.5 * p[gv::kCollarMass] * vc.squaredNorm() + 0.5 * 0.125 * speed * speed;
  return T;
}

// Rayleigh dissipation of the axial damper between O1 and O4.
double dissipation(const gv::Params& p, double phi, double phid) {
  const double h = 1e-4;
  const auto s = [&](double q) { return spring_length(p, q); };
  const double ds = (8 * (s(phi + h) - s(phi - h)) - (s(phi + 2 * h) - s(phi - 2 * h))) / (12 * h);
  return 0.5 * p[gv::kC] * ds * ds * phid * phid;
}

double potential(const gv::Params& p, double phi) {
  const double g = p[gv::kG];
  double V = 0;
  for (int i = 0; i < 2; ++i)
    V += p[i == 0 ? gv::kBallMass1 : gv::kBallMass2] * g * ball(p, i, phi).y();
  V += p[gv::kCollarMass] * g * collar(p, phi).y();
  const double e = spring_length(p, phi) - p[gv::kFreeLength];
  return V + 0.5 * p[gv::kK] * e * e;
}

// Routh's effective potential for the steadily driven spin: V - T|_{phid = 0}.
double v_eff(const gv::Params& p, double speed, double phi) {
  return potential(p, phi) - kinetic_energy(p, speed, phi, 0);
}

double fd1(const gv::Params& p, double speed, double phi, double h) {
  return (v_eff(p, speed, phi + h) - v_eff(p, speed, phi - h)) / (2 * h);
}

double fd2(const gv::Params& p, double speed, double phi, double h) {
  return (v_eff(p, speed, phi + h) - 2 * v_eff(p, speed, phi) + v_eff(p, speed, phi - h)) / (h * h);
}

// V_eff''(0) at rest, from the potential built here.
double stiffness_at_rest_hanging(const gv::Params& p) { return fd2(p, 0, 0, 1e-3); }

// Size of the terms of V_eff' (N m), for absolute tolerances.
double force_scale(const gv::Params& p, double speed) {
  const double ml = p[gv::kBallMass1] * p[gv::kArmLength1] + p[gv::kBallMass2] * p[gv::kArmLength2];
  const double ml2 = p[gv::kBallMass1] * p[gv::kArmLength1] * p[gv::kArmLength1] +
                     p[gv::kBallMass2] * p[gv::kArmLength2] * p[gv::kArmLength2];
  return p[gv::kG] * ml + p[gv::kCollarMass] * p[gv::kG] * p[gv::kLinkOffset] +
         p[gv::kK] * 0.1 * p[gv::kLinkOffset] + speed * speed * ml2;
}

const std::vector<double> kAngles = {0.05, 0.3, 0.8, 1.2, 1.5, 1.9, 2.6};

// Central difference of f(solve(p, speed)) in parameter b (relative step), or along the
// symmetric direction of a pair (both members of the pair moved together) when pair >= 0;
// Richardson-extrapolated from steps h and 2 h (error O(h^4): the frequency bends sharply near
// critical damping).
template <class F>
double fd_solve(const gv::Params& p, double speed, int b, double rel, F f, int pair = -1) {
  const auto diff = [&](double h) {
    gv::Params hi = p, lo = p;
    hi[b] += h;
    lo[b] -= h;
    if (pair >= 0) {
      hi[pair] += h;
      lo[pair] -= h;
    }
    const gv::Point a = gv::solve(hi, speed), c = gv::solve(lo, speed);
    REQUIRE(a.stable);
    REQUIRE(c.stable);
    REQUIRE(a.minima == 1);
    REQUIRE(c.minima == 1);
    return (f(a) - f(c)) / (2 * h);
  };
  const double h = rel * p[b];
  return (4 * diff(h) - diff(2 * h)) / 3;
}

}  // namespace

TEST_CASE("collar height reproduces Table 3 and the geometry of the card",
          "[governor_closed_form]") {
  const gv::Params p = gv::Params::nominal();
  // Arms horizontal: y = 0.2 - sqrt(0.1092^2 - 0.08^2) = 0.125672 (Table 3 prints 0.1256).
  CHECK(gv::collar_height(p, kPi / 2) == Approx(0.1256).margin(1e-4));
  CHECK(gv::collar_height(p, kPi / 2) ==
        Approx(0.2 - std::sqrt(0.1092 * 0.1092 - 0.0064)).epsilon(1e-14));
  // Arms hanging: y = h - a - L.
  CHECK(gv::collar_height(p, 0) == Approx(0.2 - 0.08 - 0.1092).epsilon(1e-14));
  for (const gv::Params& q : random_params(5, 1, false)) {
    for (double phi : kAngles) {
      CHECK(gv::collar_height(q, phi) == Approx(collar(q, phi).y()).epsilon(1e-14));
      // Both links at their length, the second (Q) too.
      CHECK((link_point(q, 1, phi) - collar(q, phi)).norm() ==
            Approx(q[gv::kLinkLength]).epsilon(1e-14));
      const double h = 1e-5;
      const double dy = (gv::collar_height(q, phi + h) - gv::collar_height(q, phi - h)) / (2 * h);
      const double d2y = (gv::collar_slope(q, phi + h) - gv::collar_slope(q, phi - h)) / (2 * h);
      CHECK(gv::collar_slope(q, phi) == Approx(dy).epsilon(1e-8).margin(1e-12));
      CHECK(gv::collar_curvature(q, phi) == Approx(d2y).epsilon(1e-8).margin(1e-10));
      CHECK(gv::collar_slope(q, phi) > 0);  // y rises monotonically on (0, pi) when a < L
    }
    CHECK(gv::phi_max(q) == kPi);
  }
}

TEST_CASE("V_eff' and V_eff'' against differences of a potential built from positions",
          "[governor_closed_form]") {
  std::vector<gv::Params> params = random_params(4, 2, true);
  const std::vector<gv::Params> asym = random_params(3, 3, false);
  params.insert(params.end(), asym.begin(), asym.end());
  params.insert(params.begin(), gv::Params::nominal());
  for (const gv::Params& p : params) {
    for (double w : {0.0, 5.0, 12.0, 30.0}) {
      const double s = force_scale(p, w);
      const double c0 = v_eff(p, w, 0.7) - gv::potential(p, w, 0.7);
      for (double phi : kAngles) {
        // Same potential up to a constant (the spin energies of balls and collar).
        CHECK(v_eff(p, w, phi) - gv::potential(p, w, phi) == Approx(c0).margin(1e-10 * s));
        CHECK(gv::gradient(p, w, phi) == Approx(fd1(p, w, phi, 1e-4)).margin(1e-8 * s));
        CHECK(gv::stiffness(p, w, phi) == Approx(fd2(p, w, phi, 1e-3)).margin(1e-5 * s));
        // Tighter, against differences of the tested functions themselves.
        const double h = 1e-6;
        CHECK(gv::stiffness(p, w, phi) ==
              Approx((gv::gradient(p, w, phi + h) - gv::gradient(p, w, phi - h)) / (2 * h))
                  .margin(1e-8 * s));
        CHECK(gv::gradient(p, w, phi) ==
              Approx((gv::potential(p, w, phi + h) - gv::potential(p, w, phi - h)) / (2 * h))
                  .margin(1e-8 * s));
      }
      // phi = 0 is always an equilibrium by symmetry.
      CHECK(std::abs(gv::gradient(p, w, 0)) <= 1e-15 * s);
    }
  }
}

TEST_CASE("M and C from an inertial kinetic energy and a dissipation function",
          "[governor_closed_form]") {
  std::vector<gv::Params> params = random_params(3, 4, true);
  const std::vector<gv::Params> asym = random_params(3, 5, false);
  params.insert(params.end(), asym.begin(), asym.end());
  params.insert(params.begin(), gv::Params::nominal());
  for (const gv::Params& p : params) {
    for (double w : {0.0, 7.0, 25.0}) {
      for (double phi : kAngles) {
        const double T0 = kinetic_energy(p, w, phi, 0);
        const double Tp = kinetic_energy(p, w, phi, 1), Tm = kinetic_energy(p, w, phi, -1);
        const double M = gv::mass(p, phi);
        // T = T0 + b phid + 1/2 M phid^2 exactly, so these differences give M and b.
        CHECK(Tp + Tm - 2 * T0 == Approx(M).epsilon(1e-9));
        CHECK(std::abs(Tp - Tm) <= 1e-10 * (M + T0));  // no gyroscopic term
        CHECK(2 * dissipation(p, phi, 1) ==
              Approx(gv::damping(p, phi)).epsilon(1e-9).margin(1e-12 * p[gv::kC]));
      }
    }
  }
}

TEST_CASE("parameter partials at fixed phi against finite differences", "[governor_closed_form]") {
  std::vector<gv::Params> params = random_params(2, 6, true);
  params.push_back(random_params(1, 7, false)[0]);
  params.insert(params.begin(), gv::Params::nominal());
  for (const gv::Params& p : params) {
    for (double w : {0.0, 12.0, 30.0}) {
      for (double phi : kAngles) {
        const gv::ParamArray dg = gv::gradient_partials(p, w, phi);
        const gv::ParamArray dk = gv::stiffness_partials(p, w, phi);
        for (int b = 0; b < gv::kParams; ++b) {
          gv::Params hi = p, lo = p;
          const double h = 1e-5 * p[b];
          hi[b] += h;
          lo[b] -= h;
          const double s = force_scale(p, w) / p[b];
          // Independent: mixed differences of the potential built from positions.
          CHECK(dg[b] ==
                Approx((fd1(hi, w, phi, 1e-4) - fd1(lo, w, phi, 1e-4)) / (2 * h)).margin(1e-5 * s));
          // Tight: differences of the tested functions.
          CHECK(dg[b] == Approx((gv::gradient(hi, w, phi) - gv::gradient(lo, w, phi)) / (2 * h))
                             .margin(1e-8 * s));
          CHECK(dk[b] == Approx((gv::stiffness(hi, w, phi) - gv::stiffness(lo, w, phi)) / (2 * h))
                             .margin(1e-8 * s));
        }
      }
    }
  }
}

TEST_CASE("equilibrium: converged, unique, stable and rising with speed",
          "[governor_closed_form]") {
  std::vector<gv::Params> params = random_params(6, 8, true);
  params.insert(params.begin(), gv::Params::nominal());
  for (const gv::Params& p : params) {
    double prev_phi = 0, prev_y = -1;
    for (double w = 0; w <= 30.0001; w += 0.5) {
      const gv::Point pt = gv::solve(p, w);
      REQUIRE(pt.converged);
      REQUIRE(pt.stable);
      CHECK(pt.minima == 1);
      CHECK(std::abs(gv::gradient(p, w, pt.phi)) <= 1e-13 * force_scale(p, w));
      CHECK(pt.residual == std::abs(gv::gradient(p, w, pt.phi)));
      CHECK(pt.phi > prev_phi);
      CHECK(pt.phi < kPi / 2);
      CHECK(pt.collar > prev_y);
      CHECK(pt.collar == gv::collar_height(p, pt.phi));
      CHECK(pt.K == gv::stiffness(p, w, pt.phi));
      CHECK(pt.M == gv::mass(p, pt.phi));
      CHECK(pt.C == gv::damping(p, pt.phi));
      // A minimum of the potential built here: lower than its neighbours.
      CHECK(v_eff(p, w, pt.phi) < v_eff(p, w, pt.phi + 1e-3));
      CHECK(v_eff(p, w, pt.phi) < v_eff(p, w, pt.phi - 1e-3));
      // lambda is a root of M lambda^2 + C lambda + K.
      const std::complex<double> l = pt.lambda;
      CHECK(std::abs(pt.M * l * l + pt.C * l + pt.K) <= 1e-12 * pt.K);
      CHECK(pt.damping_ratio == Approx(pt.C / (2 * std::sqrt(pt.K * pt.M))).epsilon(1e-14));
      CHECK(pt.overdamped == (pt.C * pt.C >= 4 * pt.M * pt.K));
      if (pt.overdamped) {
        CHECK(std::isnan(pt.frequency));
        CHECK(l.imag() == 0);
        CHECK(pt.damping_ratio >= 1);
      } else {
        CHECK(pt.frequency == l.imag());
        CHECK(pt.damping_ratio == Approx(-l.real() / std::abs(l)).epsilon(1e-12));
      }
      prev_phi = pt.phi;
      prev_y = pt.collar;
    }
  }
}

namespace {

// The largest value of f on [a, b] and where it is, by golden section: f unimodal there.
template <class F>
std::pair<double, double> golden_max(F f, double a, double b) {
  const double r = (std::sqrt(5.0) - 1.0) / 2.0;
  double x1 = b - r * (b - a), x2 = a + r * (b - a);
  double f1 = f(x1), f2 = f(x2);
  while (b - a > 1e-9 * (1.0 + std::abs(b))) {
    if (f1 < f2) {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + r * (b - a);
      f2 = f(x2);
    } else {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - r * (b - a);
      f1 = f(x1);
    }
  }
  return f1 > f2 ? std::pair{x1, f1} : std::pair{x2, f2};
}

}  // namespace

TEST_CASE("damping ratio peaks a little below 1 between 10 and 15 rad/s, frequency lowest there",
          "[governor_closed_form]") {
  const gv::Params p = gv::Params::nominal();
  double zeta_max = 0, at_zeta = -1, f_min = 1e300, at_f = -1;
  for (double w = 0; w <= 30.0001; w += 0.01) {
    const gv::Point pt = gv::solve(p, w);
    REQUIRE(pt.stable);
    REQUIRE_FALSE(pt.overdamped);
    if (pt.damping_ratio > zeta_max) {
      zeta_max = pt.damping_ratio;
      at_zeta = w;
    }
    if (pt.frequency < f_min) {
      f_min = pt.frequency;
      at_f = w;
    }
  }
  INFO("peak zeta " << zeta_max << " at " << at_zeta << " rad/s; min frequency " << f_min << " at "
                    << at_f << " rad/s");
  CHECK(at_zeta > 10);
  CHECK(at_zeta < 15);
  CHECK(zeta_max < 1);
  CHECK(zeta_max > 0.95);
  CHECK(at_f > 10);
  CHECK(at_f < 15);
  CHECK(std::abs(at_f - at_zeta) < 1);
  // Both extremes refined, on the closed form and through the general multibody formulation
  // (the governor plugin): two derivations of each number, and of where it is.
  using namespace spinvar;
  const Model& model = test::governor_model();
  const std::vector<double> nominal = model.parameters().nominal();
  for (int b = 0; b < gv::kParams; ++b) REQUIRE(nominal[static_cast<std::size_t>(b)] == p[b]);
  auto multibody = [&](double w) {
    Workspace ws;
    const ModalResult r = modal_analysis(linearise(equilibrium_at(model, ws, nominal, w)));
    REQUIRE(r.status == Status::ok);
    return r.modes.at(0);
  };
  auto damping = [&](double w) { return gv::solve(p, w).damping_ratio; };
  auto frequency = [&](double w) { return -gv::solve(p, w).frequency; };
  const auto [wz, z] = golden_max(damping, at_zeta - 0.02, at_zeta + 0.02);
  const auto [wz_mb, z_mb] = golden_max([&](double w) { return multibody(w).damping_ratio; },
                                        at_zeta - 0.02, at_zeta + 0.02);
  const auto [wf, f] = golden_max(frequency, at_f - 0.02, at_f + 0.02);
  const auto [wf_mb, f_mb] =
      golden_max([&](double w) { return -multibody(w).frequency; }, at_f - 0.02, at_f + 0.02);
  CHECK(std::abs(z - z_mb) <= 1e-10);
  CHECK(std::abs(f - f_mb) <= 1e-10 * std::abs(f));
  // A smooth extreme's place is known to about the root of the value's rounding.
  CHECK(std::abs(wz - wz_mb) <= 1e-4);
  CHECK(std::abs(wf - wf_mb) <= 1e-4);
  // The grid's extremes are within its step of the refined ones, and below them.
  CHECK(std::abs(wz - at_zeta) <= 0.01);
  CHECK(std::abs(wf - at_f) <= 0.01);
  CHECK(z >= zeta_max);
  CHECK(-f <= f_min);
  // Rising before, falling after.
  CHECK(gv::solve(p, 0).damping_ratio < gv::solve(p, 5).damping_ratio);
  CHECK(gv::solve(p, 5).damping_ratio < gv::solve(p, 10).damping_ratio);
  CHECK(gv::solve(p, 15).damping_ratio > gv::solve(p, 20).damping_ratio);
  CHECK(gv::solve(p, 20).damping_ratio > gv::solve(p, 30).damping_ratio);
}

TEST_CASE("sensitivities against central differences of solve", "[governor_closed_form]") {
  std::vector<gv::Params> params = random_params(3, 9, true);
  params.insert(params.begin(), gv::Params::nominal());
  params.push_back(random_params(1, 10, false)[0]);  // one-sided derivatives, unequal balls
  const auto freq = [](const gv::Point& q) { return q.frequency; };
  const auto zeta = [](const gv::Point& q) { return q.damping_ratio; };
  const auto phi = [](const gv::Point& q) { return q.phi; };
  const auto coll = [](const gv::Point& q) { return q.collar; };
  int points = 0, overdamped = 0, frequencies = 0;
  for (const gv::Params& p : params) {
    for (double w : {0.0, 5.0, 10.0, 12.0, 20.0, 30.0}) {
      const gv::Point pt = gv::solve(p, w);
      REQUIRE(pt.stable);
      // Frequencies only clear of critical damping (the steps must not cross it).
      const bool has_frequency = pt.damping_ratio < 0.999;
      ++points;
      if (pt.overdamped) ++overdamped;
      if (has_frequency) ++frequencies;
      for (int b = 0; b < gv::kParams; ++b) {
        INFO("speed " << w << ", parameter " << gv::kParamNames[b]);
        const double pb = p[b];
        // Per relative parameter change: rad, m, and fractions of frequency / damping ratio.
        if (has_frequency) {
          CHECK(
              pb * pt.dfrequency[b] ==
              Approx(pb * fd_solve(p, w, b, 1e-5, freq)).epsilon(1e-6).margin(1e-9 * pt.frequency));
        } else if (pt.overdamped) {
          CHECK(std::isnan(pt.dfrequency[b]));
        }
        CHECK(pb * pt.ddamping[b] ==
              Approx(pb * fd_solve(p, w, b, 1e-5, zeta)).epsilon(1e-6).margin(1e-9));
        CHECK(pb * pt.dphi[b] ==
              Approx(pb * fd_solve(p, w, b, 1e-5, phi)).epsilon(1e-6).margin(1e-10));
        CHECK(pb * pt.dcollar[b] ==
              Approx(pb * fd_solve(p, w, b, 1e-5, coll)).epsilon(1e-6).margin(1e-12));
      }
    }
  }
  // Most points oscillate, and both kinds were seen.
  INFO("points " << points << ", overdamped " << overdamped << ", with frequency " << frequencies);
  CHECK(frequencies >= points / 2);
  CHECK(overdamped > 0);
}

TEST_CASE("paired parameters: each member gives half the symmetric derivative",
          "[governor_closed_form]") {
  std::vector<gv::Params> params = random_params(3, 11, true);
  params.insert(params.begin(), gv::Params::nominal());
  const auto freq = [](const gv::Point& q) { return q.frequency; };
  const auto zeta = [](const gv::Point& q) { return q.damping_ratio; };
  for (const gv::Params& p : params) {
    REQUIRE(p.symmetric());
    for (double w : {0.0, 12.0, 30.0}) {
      const gv::Point pt = gv::solve(p, w);
      REQUIRE(pt.stable);
      for (auto [b1, b2] : {std::pair{gv::kBallMass1, gv::kBallMass2},
                            std::pair{gv::kArmLength1, gv::kArmLength2}}) {
        const double pb = p[b1];
        for (const gv::ParamArray* a : {&pt.dfrequency, &pt.ddamping, &pt.dphi, &pt.dcollar}) {
          if (!pt.overdamped || a != &pt.dfrequency)
            CHECK((*a)[b1] == Approx((*a)[b2]).epsilon(1e-13));
        }
        // Both balls (arms) moved together, the paper's correlation-1 study.
        if (pt.damping_ratio < 0.999) {
          CHECK(pb * (pt.dfrequency[b1] + pt.dfrequency[b2]) ==
                Approx(pb * fd_solve(p, w, b1, 1e-5, freq, b2)).epsilon(1e-6).margin(1e-9));
        }
        CHECK(pb * (pt.ddamping[b1] + pt.ddamping[b2]) ==
              Approx(pb * fd_solve(p, w, b1, 1e-5, zeta, b2)).epsilon(1e-6).margin(1e-9));
      }
    }
  }
}

TEST_CASE("governor closed form: sensitivities obey the scaling laws of the model",
          "[governor_closed_form]") {
  // Scaling every mass, inertia, k and c by s scales M, C and K by s: nothing observed changes.
  // Scaling every length and g by s, the inertia by s^2: V_eff, M and C scale by s^2, so angle,
  // frequency and damping ratio are unchanged and the collar height scales by s.
  using namespace gv;
  const std::vector<int> mass_like = {kK, kC, kBallMass1, kBallMass2, kBallInertia, kCollarMass};
  const std::vector<int> length_like = {kFreeLength, kArmLength1,  kArmLength2, kLinkOffset,
                                        kLinkLength, kHingeHeight, kG};
  std::vector<Params> params = random_params(4, 12, true);
  params.push_back(random_params(1, 13, false)[0]);
  for (const Params& p : params) {
    for (double w : {0.0, 11.0, 25.0}) {
      const Point pt = solve(p, w);
      REQUIRE(pt.stable);
      const auto sum = [&](const ParamArray& d, const std::vector<int>& set, double inertia_w) {
        double s = 0;
        for (int b : set) s += p[b] * d[b];
        return s + inertia_w * p[kBallInertia] * d[kBallInertia];
      };
      if (!pt.overdamped) {
        CHECK(std::abs(sum(pt.dfrequency, mass_like, 0)) <= 1e-12 * pt.frequency);
        CHECK(std::abs(sum(pt.dfrequency, length_like, 2)) <= 1e-12 * pt.frequency);
      }
      CHECK(std::abs(sum(pt.ddamping, mass_like, 0)) <= 1e-12);
      CHECK(std::abs(sum(pt.dphi, mass_like, 0)) <= 1e-12);
      CHECK(std::abs(sum(pt.ddamping, length_like, 2)) <= 1e-12);
      CHECK(std::abs(sum(pt.dphi, length_like, 2)) <= 1e-12);
      CHECK(sum(pt.dcollar, length_like, 2) == Approx(pt.collar).epsilon(1e-12));
      // And the stiffness, mass and damping derivatives are consistent with M, C, K.
      CHECK(sum(pt.dK, mass_like, 0) == Approx(pt.K).epsilon(1e-12));
      CHECK(sum(pt.dM, mass_like, 0) == Approx(pt.M).epsilon(1e-12));
      CHECK(sum(pt.dC, mass_like, 0) == Approx(pt.C).epsilon(1e-12));
    }
  }
}

TEST_CASE("heavy damping is reported as overdamped, with no frequency", "[governor_closed_form]") {
  gv::Params p = gv::Params::nominal();
  p[gv::kC] = 2000;
  for (double w : {0.0, 5.0, 12.0, 20.0}) {
    const gv::Point pt = gv::solve(p, w);
    REQUIRE(pt.converged);
    REQUIRE(pt.stable);
    CHECK(pt.overdamped);
    CHECK(std::isnan(pt.frequency));
    CHECK(std::isnan(pt.dfrequency[gv::kK]));
    CHECK(pt.damping_ratio > 1);
    CHECK(pt.lambda.imag() == 0);
    CHECK(pt.lambda.real() < 0);
    const double l = pt.lambda.real();
    CHECK(pt.M * l * l + pt.C * l + pt.K == Approx(0).margin(1e-10 * pt.K));
    for (int b = 0; b < gv::kParams; ++b) {
      CHECK(std::isfinite(pt.ddamping[b]));
      CHECK(std::isfinite(pt.dphi[b]));
    }
    // The equilibrium does not depend on c.
    CHECK(pt.phi == gv::solve(gv::Params::nominal(), w).phi);
  }
  // Just past critical at the peak: 5 % more damping than the card tips it over.
  gv::Params q = gv::Params::nominal();
  CHECK_FALSE(gv::solve(q, 12.56).overdamped);
  q[gv::kC] *= 1.05;
  CHECK(gv::solve(q, 12.56).overdamped);
  CHECK_FALSE(gv::solve(q, 0).overdamped);
}

TEST_CASE("link tension against free-body balances of the collar and the arms",
          "[governor_closed_form]") {
  std::vector<gv::Params> params = random_params(4, 14, true);
  params.insert(params.begin(), gv::Params::nominal());
  const std::vector<gv::Params> asym = random_params(2, 15, false);
  params.insert(params.end(), asym.begin(), asym.end());
  for (const gv::Params& p : params) {
    for (double w : {0.0, 5.0, 12.0, 20.0, 30.0}) {
      const gv::Point pt = gv::solve(p, w);
      REQUIRE(pt.stable);
      const double phi = pt.phi;
      const Vector3d O1 = hinge(p), O4 = collar(p, phi);
      // Collar: weight, spring (tension k (s - l0) pulls O4 toward O1), the links' pull T u_i
      // toward P and Q; the translational joint reacts only normal to the axis.
      const Vector3d spring =
          p[gv::kK] * ((O1 - O4).norm() - p[gv::kFreeLength]) * (O1 - O4).normalized();
      const Vector3d u1 = (link_point(p, 0, phi) - O4).normalized();
      const Vector3d u2 = (link_point(p, 1, phi) - O4).normalized();
      const double rest = spring.y() - p[gv::kCollarMass] * p[gv::kG];
      const double T = -rest / (u1.y() + u2.y());
      const double F = p[gv::kCollarMass] * p[gv::kG] + std::abs(spring.y());
      CHECK(pt.link_tension == Approx(T).epsilon(1e-12).margin(1e-12 * F));
      CHECK(gv::link_tension(p, phi) == pt.link_tension);
      // Arms: moments about O1 of the ball's weight and centrifugal force (rotating frame) and
      // of the link force -T_i u_i acting at P (Q).
      std::array<double, 2> Ti{};
      for (int i = 0; i < 2; ++i) {
        const double m = p[i == 0 ? gv::kBallMass1 : gv::kBallMass2];
        const Vector3d rb = ball(p, i, phi), rp = link_point(p, i, phi);
        const Vector3d Fb(m * w * w * rb.x(), -m * p[gv::kG], 0);
        const Vector3d u = (O4 - rp).normalized();  // link pulls the arm toward the collar
        const double mb = (rb - O1).cross(Fb).z(), mu = (rp - O1).cross(u).z();
        Ti[i] = -mb / mu;
      }
      const std::array<double, 2> arm = gv::arm_link_tensions(p, w, phi);
      for (int i = 0; i < 2; ++i) CHECK(arm[i] == Approx(Ti[i]).epsilon(1e-10).margin(1e-10 * F));
      // Equilibrium: the collar sees the mean of the two.
      CHECK(0.5 * (Ti[0] + Ti[1]) == Approx(T).epsilon(1e-9).margin(1e-10 * F));
      if (p.symmetric()) CHECK(Ti[0] == Approx(Ti[1]).epsilon(1e-12));
    }
  }
  // The card: links pushed (compression) at rest, where the stretched spring lifts the collar,
  // and pulled at speed, where the compressed spring presses it down.
  const gv::Params p = gv::Params::nominal();
  CHECK(gv::solve(p, 0).link_tension < 0);
  CHECK(gv::solve(p, 30).link_tension > 0);
}

TEST_CASE("symmetry check and unusable inputs", "[governor_closed_form]") {
  gv::Params p = gv::Params::nominal();
  CHECK(p.symmetric());
  p[gv::kBallMass2] = 1.001;
  CHECK_FALSE(p.symmetric());
  CHECK(p.symmetric(1e-2));
  p = gv::Params::nominal();
  p[gv::kArmLength1] = 0.17;
  CHECK_FALSE(p.symmetric());
  CHECK(gv::kParamNames[gv::kHingeHeight] == "hinge_height");
  CHECK(gv::kParamNames[gv::kG] == "g");

  const gv::Point nan_speed = gv::solve(gv::Params::nominal(), std::nan(""));
  CHECK_FALSE(nan_speed.converged);
  CHECK_FALSE(nan_speed.stable);
  CHECK(std::isnan(nan_speed.frequency));
  gv::Params bad = gv::Params::nominal();
  bad[gv::kK] = std::nan("");
  CHECK_FALSE(gv::solve(bad, 10).converged);
  // Links shorter than the offset: the arms can only open to asin(L / a).
  gv::Params shortl = gv::Params::nominal();
  shortl[gv::kLinkLength] = 0.07;
  CHECK(gv::phi_max(shortl) == Approx(std::asin(0.07 / 0.08)).epsilon(1e-14));
  const gv::Point sp = gv::solve(shortl, 10);
  if (sp.converged) CHECK(sp.phi < gv::phi_max(shortl));
}

TEST_CASE("weaker spring: hanging pose stable at rest, deflected branch above a pitchfork",
          "[governor_closed_form]") {
  // k = 800: V_eff''(0) = 2 mb g l + (mc g - k (a + L - l0)) (a + a^2 / L) - 2 Omega^2 mb l^2
  // is positive at rest, so the arms hang (phi = 0, y' = 0: no damping) up to
  // Omega_c = sqrt(V_eff''(0)|_rest / (2 mb l^2)).
  gv::Params p = gv::Params::nominal();
  p[gv::kK] = 800;
  const double a = 0.08, L = 0.1092, l = 0.16, g = p[gv::kG];
  const double k0 = 2 * l * g + (g - 800 * (a + L - 0.15)) * (a + a * a / L);
  REQUIRE(k0 > 0);
  const double wc = std::sqrt(k0 / (2 * l * l));
  CHECK(gv::stiffness(p, 0, 0) == Approx(k0).epsilon(1e-12));
  for (double f : {0.0, 0.5, 0.9}) {
    const gv::Point pt = gv::solve(p, f * wc);
    REQUIRE(pt.converged);
    REQUIRE(pt.stable);
    CHECK(pt.phi == 0);
    CHECK(pt.C == 0);
    CHECK(pt.damping_ratio == 0);
    const double K = k0 - 2 * l * l * f * f * wc * wc, M = 2 * l * l + 2 * 0.1;
    CHECK(pt.frequency == Approx(std::sqrt(K / M)).epsilon(1e-12));
    for (int b = 0; b < gv::kParams; ++b) {
      CHECK(pt.dphi[b] == 0);
      CHECK(std::isfinite(pt.dfrequency[b]));
    }
  }
  for (double f : {1.1, 2.0, 5.0}) {
    const gv::Point pt = gv::solve(p, f * wc);
    REQUIRE(pt.converged);
    REQUIRE(pt.stable);
    CHECK(pt.phi > 0);
    CHECK(gv::stiffness(p, f * wc, 0) < 0);  // the hanging pose is now a maximum
  }
}
