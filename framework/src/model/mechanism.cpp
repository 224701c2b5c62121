#include "spinvar/model/mechanism.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace spinvar {
namespace {

bool finite(const Vec3<double>& v) { return v.allFinite(); }

std::string body_label(const Body<double>& b, std::size_t i) {
  return "body " + std::to_string(i) + " '" + b.name + "'";
}

void check_point(int body, std::size_t nb, const std::string& what) {
  if (body != kGround && (body < 0 || static_cast<std::size_t>(body) >= nb))
    throw std::invalid_argument(what + ": body index " + std::to_string(body) + " out of range");
}

}  // namespace

Topology analyse_topology(const Mechanism<double>& m) {
  Topology t;
  const std::size_t nb = m.bodies.size();
  if (nb == 0) throw std::invalid_argument("mechanism has no bodies");
  t.body_coordinate.assign(nb, -1);
  for (std::size_t i = 0; i < nb; ++i) {
    const Body<double>& b = m.bodies[i];
    const std::string label = body_label(b, i);
    if (b.parent != kGround && (b.parent < 0 || static_cast<std::size_t>(b.parent) >= i))
      throw std::invalid_argument(label + ": parent must be the ground or an earlier body");
    if (!(b.mass > 0.0) || !std::isfinite(b.mass))
      throw std::invalid_argument(label + ": mass must be positive and finite");
    if (!finite(b.com) || !finite(b.joint_point) || !b.inertia.allFinite())
      throw std::invalid_argument(label + ": non-finite geometry or inertia");
    if ((b.inertia - b.inertia.transpose()).norm() > 1e-12 * (1.0 + b.inertia.norm()))
      throw std::invalid_argument(label + ": inertia tensor must be symmetric");
    Eigen::SelfAdjointEigenSolver<Mat3<double>> es(b.inertia);
    const Vec3<double> moments = es.eigenvalues();
    const double slack = 1e-12 * (1.0 + b.inertia.norm());
    if (moments.minCoeff() < -slack) {
      std::ostringstream got;
      got << moments.minCoeff();
      throw std::invalid_argument(label + ": inertia tensor must be positive semi-definite (a " +
                                  "principal moment is " + got.str() + " kg m^2)");
    }
    if (moments(2) > moments(0) + moments(1) + slack)
      throw std::invalid_argument(label +
                                  ": inertia tensor is not physically possible (its largest "
                                  "principal moment exceeds the sum of the other two)");
    if (b.joint != JointType::fixed && std::abs(b.joint_axis.norm() - 1.0) > 1e-12)
      throw std::invalid_argument(label + ": joint axis must be a unit vector");
    if (b.driven) {
      if (b.joint != JointType::revolute)
        throw std::invalid_argument(label + ": the driven joint must be revolute");
      if (t.driven_body >= 0) throw std::invalid_argument(label + ": only one joint may be driven");
      if (i != 0 || b.parent != kGround)
        throw std::invalid_argument(label +
                                    ": the driven joint must be the root's (body 0, on the "
                                    "ground); the whole mechanism turns with it");
      t.driven_body = static_cast<int>(i);
    } else if (b.parent == kGround) {
      throw std::invalid_argument(label +
                                  ": only the driven root body may sit on the ground; attach it "
                                  "to body 0 '" +
                                  m.bodies[0].name + "' or a body below it");
    } else if (b.joint != JointType::fixed) {
      t.body_coordinate[i] = static_cast<int>(t.coordinate_body.size());
      t.coordinate_body.push_back(static_cast<int>(i));
      t.coordinate_names.push_back(b.name);
    }
  }
  if (t.driven_body < 0) throw std::invalid_argument("mechanism has no driven joint");
  t.world_axes.assign(nb, 0);
  for (std::size_t i = 0; i < nb; ++i) {
    const Body<double>& b = m.bodies[i];
    const bool parent = b.parent == kGround || t.world_axes[static_cast<std::size_t>(b.parent)];
    t.world_axes[i] = parent && (b.joint != JointType::revolute || t.body_coordinate[i] < 0);
  }
  {
    // The formulation works in the frame turning with the driven joint: gravity must be along
    // its axis, or the state there is not autonomous (no constant equilibrium exists).
    const Body<double>& d = m.bodies[static_cast<std::size_t>(t.driven_body)];
    if (!m.gravity.allFinite()) throw std::invalid_argument("gravity must be finite");
    const double across = m.gravity.cross(d.joint_axis).norm();
    if (across > 1e-9 * m.gravity.norm()) {
      std::ostringstream g;
      g << "(" << m.gravity(0) << ", " << m.gravity(1) << ", " << m.gravity(2) << ")";
      throw std::invalid_argument("gravity " + g.str() +
                                  " is not along the axis of the driven joint of " +
                                  body_label(d, static_cast<std::size_t>(t.driven_body)) +
                                  "; the turning frame would not be autonomous");
    }
  }
  for (const auto& f : m.forces) {
    check_point(f.body_a, nb, "force '" + f.name + "'");
    check_point(f.body_b, nb, "force '" + f.name + "'");
    if (!std::isfinite(f.stiffness) || !std::isfinite(f.damping) || !std::isfinite(f.free_length) ||
        f.damping < 0.0 || f.free_length < 0.0)
      throw std::invalid_argument("force '" + f.name +
                                  "': stiffness, damping and free length must be finite, "
                                  "damping and free length non-negative");
  }
  for (const auto& f : m.joint_springs) {
    const std::string label = "joint spring '" + f.name + "'";
    if (f.body < 0 || static_cast<std::size_t>(f.body) >= nb)
      throw std::invalid_argument(label + ": body index " + std::to_string(f.body) +
                                  " out of range");
    if (t.body_coordinate[static_cast<std::size_t>(f.body)] < 0)
      throw std::invalid_argument(
          label + ": " +
          body_label(m.bodies[static_cast<std::size_t>(f.body)], static_cast<std::size_t>(f.body)) +
          " has no free joint coordinate (driven or fixed)");
    if (!std::isfinite(f.stiffness) || !std::isfinite(f.damping) ||
        !std::isfinite(f.free_position) || f.damping < 0.0)
      throw std::invalid_argument(label +
                                  ": stiffness, damping and free position must be finite, "
                                  "damping non-negative");
  }
  for (const auto& c : m.cut_joints) {
    check_point(c.body_a, nb, "cut joint '" + c.name + "'");
    check_point(c.body_b, nb, "cut joint '" + c.name + "'");
    if (!(c.length > 0.0))
      throw std::invalid_argument("cut joint '" + c.name + "': length must be positive");
    t.constraints += constraint_count(c.type);
  }
  if (t.coordinate_body.empty()) throw std::invalid_argument("mechanism has no free coordinate");
  if (t.constraints >= static_cast<int>(t.coordinates()))
    throw std::invalid_argument("mechanism has no degree of freedom left after its cut joints");
  return t;
}

}  // namespace spinvar
