#pragma once
// What most plugins build from, so that each does not write it again: the driven shaft, the
// inertia tensors of common bodies, handles to what was added (later parts name a body by the
// handle adding it returned, not by its place in the list), and the bookkeeping of a closed-form
// reference (its status, its derivatives placed by parameter name).
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "spinvar/model/mechanism.hpp"
#include "spinvar/model/model.hpp"
#include "spinvar/model/symbolic.hpp"

namespace spinvar {

// A body of a mechanism, as adding it returned. Converts to the body's index, which is what
// Body::parent, SpringDamper::body_a/body_b, CutJoint::body_a/body_b and JointSpring::body hold.
struct BodyRef {
  int index = -1;
  operator int() const { return index; }  // NOLINT: a handle stands where an index goes
};

// Appends b to m's bodies and returns its handle.
BodyRef add_body(Mechanism<Value>& m, Body<Value> b);

// The root body, driven at the study's speed about `axis` through the origin. Its motion is
// prescribed, so its mass and inertia do not enter any result; they default to 1 and I.
BodyRef add_driven_shaft(Mechanism<Value>& m, const Vec3<Value>& axis, std::string name = "shaft",
                         const Value& mass = 1.0,
                         const Mat3<Value>& inertia = Mat3<Value>::Identity());

// Inertia tensors about the centre of mass, in the body's frame; `axis` is 0, 1 or 2 (x, y, z).
// A uniform slender rod of length L along `axis`: m L^2 / 12 about the two other axes, none
// about its own.
Mat3<Value> slender_rod_inertia(const Value& mass, const Value& length, int axis);
// A solid cylinder of radius r and length L along `axis`: m r^2 / 2 about it, m (3 r^2 + L^2) / 12
// about the two others.
Mat3<Value> solid_cylinder_inertia(const Value& mass, const Value& radius, const Value& length,
                                   int axis);
// The same moment j about every axis (a sphere, or a ball given its own inertia).
Mat3<Value> isotropic_inertia(const Value& j);
// A point mass: no inertia about its centre.
Mat3<Value> point_mass_inertia();

// A closed form's verdict on its equilibrium: no_equilibrium unless it converged, unstable
// unless stable, else ok.
Status reference_status(bool converged, bool stable);

// d(frequency)/d(parameter) for every model parameter: derivative(j) for the parameter named
// names[j] (any range of names: an array of const char* or std::string_view), zero for the
// parameters the closed form does not have.
template <class Names, class Derivative>
std::vector<double> by_parameter(const ParameterValues& p, const Names& names,
                                 const Derivative& derivative) {
  std::vector<double> d(p.values().size(), 0.0);
  std::size_t j = 0;
  for (const auto& name : names) d[p.index(name)] = derivative(j++);
  return d;
}

}  // namespace spinvar
