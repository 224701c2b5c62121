#pragma once
// Framework-internal: a model's recorded mechanism replayed for one scalar.
#include <span>
#include <vector>

#include "spinvar/model/mechanism.hpp"
#include "spinvar/model/symbolic.hpp"

namespace spinvar::detail {

// out = a model's mechanism (its tape() and mechanism_template()) at parameters p (one S per model
// parameter). `nodes` is scratch for the tape; `lift` makes an S of a double constant (autodiff: a
// full-length zero derivative vector, which Eigen's AutoDiffScalar needs beside seeded values).
// Allocates nothing once `out` and `nodes` have been filled for this model before.
template <class S, class Lift>
void instantiate(const Tape& tape, const Mechanism<Value>& t, std::span<const S> p,
                 std::vector<S>& nodes, const Lift& lift, Mechanism<S>& out) {
  replay(tape, p, nodes, lift);
  const auto v = [&](const Value& x) -> S {
    return x.is_constant() ? lift(x.constant()) : nodes[static_cast<std::size_t>(x.index())];
  };
  const auto v3 = [&](const Vec3<Value>& x) { return Vec3<S>(v(x(0)), v(x(1)), v(x(2))); };
  out.gravity = v3(t.gravity);
  out.bodies.resize(t.bodies.size());
  for (std::size_t i = 0; i < t.bodies.size(); ++i) {
    const Body<Value>& a = t.bodies[i];
    Body<S>& b = out.bodies[i];
    b.name = a.name;
    b.parent = a.parent;
    b.joint = a.joint;
    b.driven = a.driven;
    b.joint_point = v3(a.joint_point);
    b.joint_axis = v3(a.joint_axis);
    b.mass = v(a.mass);
    b.com = v3(a.com);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) b.inertia(r, c) = v(a.inertia(r, c));
  }
  out.forces.resize(t.forces.size());
  for (std::size_t i = 0; i < t.forces.size(); ++i) {
    const SpringDamper<Value>& a = t.forces[i];
    SpringDamper<S>& f = out.forces[i];
    f.name = a.name;
    f.body_a = a.body_a;
    f.body_b = a.body_b;
    f.point_a = v3(a.point_a);
    f.point_b = v3(a.point_b);
    f.stiffness = v(a.stiffness);
    f.free_length = v(a.free_length);
    f.damping = v(a.damping);
  }
  out.joint_springs.resize(t.joint_springs.size());
  for (std::size_t i = 0; i < t.joint_springs.size(); ++i) {
    const JointSpring<Value>& a = t.joint_springs[i];
    JointSpring<S>& f = out.joint_springs[i];
    f.name = a.name;
    f.body = a.body;
    f.stiffness = v(a.stiffness);
    f.damping = v(a.damping);
    f.free_position = v(a.free_position);
  }
  out.cut_joints.resize(t.cut_joints.size());
  for (std::size_t i = 0; i < t.cut_joints.size(); ++i) {
    const CutJoint<Value>& a = t.cut_joints[i];
    CutJoint<S>& c = out.cut_joints[i];
    c.name = a.name;
    c.type = a.type;
    c.body_a = a.body_a;
    c.body_b = a.body_b;
    c.point_a = v3(a.point_a);
    c.point_b = v3(a.point_b);
    c.length = v(a.length);
  }
}

}  // namespace spinvar::detail
