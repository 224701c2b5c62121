// The plugin helpers (model/parts.hpp): the common bodies' inertia tensors against the same body
// summed from small pieces, the handles against the mechanism's lists, and the reference
// bookkeeping against a parameter set.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "spinvar/model/parts.hpp"

using namespace spinvar;

namespace {

Eigen::Matrix3d constants(const Mat3<Value>& J) {
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      REQUIRE(J(r, c).is_constant());
      out(r, c) = J(r, c).constant();
    }
  return out;
}

// The inertia about the centre of points of mass w at x (rows of `points`).
Eigen::Matrix3d of_points(const std::vector<Eigen::Vector3d>& points, double w) {
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& x : points)
    J += w * (x.squaredNorm() * Eigen::Matrix3d::Identity() - x * x.transpose());
  return J;
}

}  // namespace

TEST_CASE("parts: a slender rod's inertia is that of its mass spread along its axis", "[parts]") {
  const double m = 2.5, L = 1.7;
  for (int axis = 0; axis < 3; ++axis) {
    // 4000 equal pieces at the midpoints along the axis, centred on the centre of mass.
    constexpr int kPieces = 4000;
    std::vector<Eigen::Vector3d> x;
    for (int i = 0; i < kPieces; ++i) {
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      p(axis) = -L / 2 + L * (i + 0.5) / kPieces;
      x.push_back(p);
    }
    const Eigen::Matrix3d J = constants(slender_rod_inertia(m, L, axis));
    // The midpoint rule's error here is m L^2 / (12 kPieces^2).
    CHECK((J - of_points(x, m / kPieces)).norm() < 1e-6);
    CHECK(J(axis, axis) == 0.0);
  }
  CHECK_THROWS_AS(slender_rod_inertia(1.0, 1.0, 3), std::invalid_argument);
}

TEST_CASE("parts: a solid cylinder's inertia is that of its volume's mass", "[parts]") {
  const double m = 3.0, r = 0.4, L = 1.1;
  for (int axis = 0; axis < 3; ++axis) {
    // Midpoints of a polar grid over the cross-section times the length, weighted by area.
    constexpr int kr = 60, kt = 64, kz = 60;
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
    const double rho = m / (std::numbers::pi * r * r * L);
    for (int i = 0; i < kr; ++i) {
      const double s = r * (i + 0.5) / kr, ds = r / kr;
      for (int j = 0; j < kt; ++j) {
        const double t = 2 * std::numbers::pi * (j + 0.5) / kt, dt = 2 * std::numbers::pi / kt;
        for (int k = 0; k < kz; ++k) {
          Eigen::Vector3d x;
          x(axis) = -L / 2 + L * (k + 0.5) / kz;
          x(u) = s * std::cos(t);
          x(v) = s * std::sin(t);
          const double w = rho * s * ds * dt * (L / kz);
          J += w * (x.squaredNorm() * Eigen::Matrix3d::Identity() - x * x.transpose());
        }
      }
    }
    CHECK((constants(solid_cylinder_inertia(m, r, L, axis)) - J).norm() < 1e-3 * J.norm());
  }
}

TEST_CASE("parts: isotropic and point-mass inertias", "[parts]") {
  CHECK(constants(isotropic_inertia(0.3)) == 0.3 * Eigen::Matrix3d::Identity());
  CHECK(constants(point_mass_inertia()) == Eigen::Matrix3d::Zero());
}

TEST_CASE("parts: handles are the bodies' places, whatever the order of adding", "[parts]") {
  Mechanism<Value> m;
  const BodyRef shaft = add_driven_shaft(m, Vec3<Value>::UnitY());
  Body<Value> arm;
  arm.name = "arm";
  arm.parent = shaft;
  const BodyRef a = add_body(m, arm);
  arm.name = "other";
  arm.parent = a;
  const BodyRef b = add_body(m, arm);
  REQUIRE(m.bodies.size() == 3);
  CHECK(m.bodies[static_cast<std::size_t>(shaft.index)].driven);
  CHECK(m.bodies[static_cast<std::size_t>(a.index)].name == "arm");
  CHECK(m.bodies[static_cast<std::size_t>(b.index)].parent == a.index);
  // The driven shaft is the root: a second one, or one after other bodies, is refused.
  CHECK_THROWS_AS(add_driven_shaft(m, Vec3<Value>::UnitY()), std::invalid_argument);
}

TEST_CASE("parts: a reference's status and its derivatives by parameter name", "[parts]") {
  CHECK(reference_status(false, true) == Status::no_equilibrium);
  CHECK(reference_status(false, false) == Status::no_equilibrium);
  CHECK(reference_status(true, false) == Status::unstable);
  CHECK(reference_status(true, true) == Status::ok);
  const ParameterSet set(std::vector<Parameter>{
      {.name = "a", .unit = "m", .description = "", .nominal = 1, .lower = 0, .upper = 2},
      {.name = "b", .unit = "m", .description = "", .nominal = 1, .lower = 0, .upper = 2},
      {.name = "c", .unit = "m", .description = "", .nominal = 1, .lower = 0, .upper = 2}});
  const std::vector<double> values{1.0, 1.5, 2.0};
  const OptionValues none;
  const ParameterValues p(set, values, none);
  // The closed form knows c and a, in that order; b gets zero.
  const char* const names[] = {"c", "a"};
  const std::vector<double> d =
      by_parameter(p, names, [](std::size_t j) { return 10.0 * static_cast<double>(j + 1); });
  CHECK(d == std::vector<double>{20.0, 0.0, 10.0});
}
