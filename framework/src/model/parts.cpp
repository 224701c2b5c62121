#include "spinvar/model/parts.hpp"

#include <stdexcept>
#include <utility>

namespace spinvar {

BodyRef add_body(Mechanism<Value>& m, Body<Value> b) {
  m.bodies.push_back(std::move(b));
  return {static_cast<int>(m.bodies.size()) - 1};
}

BodyRef add_driven_shaft(Mechanism<Value>& m, const Vec3<Value>& axis, std::string name,
                         const Value& mass, const Mat3<Value>& inertia) {
  if (!m.bodies.empty())
    throw std::invalid_argument("add_driven_shaft: the driven shaft is the mechanism's first body");
  Body<Value> shaft;
  shaft.name = std::move(name);
  shaft.joint_axis = axis;
  shaft.driven = true;
  shaft.mass = mass;
  shaft.inertia = inertia;
  return add_body(m, std::move(shaft));
}

namespace {

int checked_axis(int axis, const char* who) {
  if (axis < 0 || axis > 2)
    throw std::invalid_argument(std::string(who) + ": axis must be 0, 1 or 2 (x, y or z), got " +
                                std::to_string(axis));
  return axis;
}

}  // namespace

Mat3<Value> slender_rod_inertia(const Value& mass, const Value& length, int axis) {
  checked_axis(axis, "slender_rod_inertia");
  const Value across = mass * length * length / 12.0;
  Mat3<Value> J = Mat3<Value>::Zero();
  for (int i = 0; i < 3; ++i)
    if (i != axis) J(i, i) = across;
  return J;
}

Mat3<Value> solid_cylinder_inertia(const Value& mass, const Value& radius, const Value& length,
                                   int axis) {
  checked_axis(axis, "solid_cylinder_inertia");
  const Value along = mass * radius * radius / 2.0;
  const Value across = mass * (3.0 * radius * radius + length * length) / 12.0;
  Mat3<Value> J = Mat3<Value>::Zero();
  for (int i = 0; i < 3; ++i) J(i, i) = i == axis ? along : across;
  return J;
}

Mat3<Value> isotropic_inertia(const Value& j) { return Mat3<Value>::Identity() * j; }

Mat3<Value> point_mass_inertia() { return Mat3<Value>::Zero(); }

Status reference_status(bool converged, bool stable) {
  return !converged ? Status::no_equilibrium : (stable ? Status::ok : Status::unstable);
}

}  // namespace spinvar
