#pragma once
// A multibody mechanism in relative coordinates: a tree of rigid bodies, each attached to its
// parent (or the ground) by one joint, plus force elements and loop-closing cut joints.
// Templated on the scalar so that the same plugin code yields double and autodiff mechanisms.
#include <Eigen/Dense>
#include <string>
#include <vector>

namespace spinvar {

template <class S>
using Vec3 = Eigen::Matrix<S, 3, 1>;
template <class S>
using Mat3 = Eigen::Matrix<S, 3, 3>;

inline constexpr int kGround = -1;

enum class JointType {
  revolute,   // rotation about axis through point
  prismatic,  // translation along axis, origin at point
  fixed       // welded, no coordinate
};

// Body i hangs from body `parent` (< i, or kGround) by its inboard joint. The body frame
// coincides, at zero joint coordinate, with the parent frame translated to `joint_point`.
template <class S>
struct Body {
  std::string name;
  int parent = kGround;
  JointType joint = JointType::revolute;
  Vec3<S> joint_point = Vec3<S>::Zero();  // in the parent frame
  Vec3<S> joint_axis = Vec3<S>::UnitZ();  // unit, in the parent frame
  bool driven = false;                    // the one joint turning at the constant speed
  S mass = S(0);
  Vec3<S> com = Vec3<S>::Zero();      // in the body frame
  Mat3<S> inertia = Mat3<S>::Zero();  // about the centre of mass, body axes
};

// Linear spring and viscous damper in parallel between two points (tension positive).
template <class S>
struct SpringDamper {
  std::string name;
  int body_a = kGround;
  Vec3<S> point_a = Vec3<S>::Zero();  // in body_a's frame (ground frame if kGround)
  int body_b = kGround;
  Vec3<S> point_b = Vec3<S>::Zero();
  S stiffness = S(0);
  S free_length = S(0);
  S damping = S(0);
};

// A spring and viscous damper acting on one joint coordinate: a torsional one on a revolute
// joint (N m/rad, N m s/rad, free angle in rad) or a linear one on a prismatic joint (N/m,
// N s/m, free length in m). Generalised force -stiffness (q - free_position) - damping qd.
template <class S>
struct JointSpring {
  std::string name;
  int body = kGround;  // the body whose inboard joint it acts on (not the driven one)
  S stiffness = S(0);
  S damping = S(0);
  S free_position = S(0);
};

enum class CutJointType {
  distance  // |x_b - x_a| = length
};

// A loop-closing joint: algebraic constraints between two bodies, with Lagrange multipliers.
template <class S>
struct CutJoint {
  std::string name;
  CutJointType type = CutJointType::distance;
  int body_a = kGround;
  Vec3<S> point_a = Vec3<S>::Zero();
  int body_b = kGround;
  Vec3<S> point_b = Vec3<S>::Zero();
  S length = S(0);
};

inline int constraint_count(CutJointType t) {
  switch (t) {
    case CutJointType::distance:
      return 1;
  }
  return 0;
}

template <class S>
struct Mechanism {
  std::vector<Body<S>> bodies;
  std::vector<SpringDamper<S>> forces;
  std::vector<JointSpring<S>> joint_springs;
  std::vector<CutJoint<S>> cut_joints;
  Vec3<S> gravity = Vec3<S>::Zero();  // in the ground frame

  // Keeps capacity so that a workspace rebuilding a mechanism allocates nothing.
  void clear() {
    bodies.clear();
    forces.clear();
    joint_springs.clear();
    cut_joints.clear();
    gravity.setZero();
  }
};

// The coordinate layout of a mechanism: which body's joint each coordinate belongs to.
struct Topology {
  std::vector<int> coordinate_body;  // coordinate k -> body index
  std::vector<int> body_coordinate;  // body -> coordinate index, -1 if fixed or driven
  std::vector<std::string> coordinate_names;
  int driven_body = -1;
  int constraints = 0;  // number of cut-joint equations
  // body -> 1 where its frame keeps the turning frame's axes at every q (the driven root at its
  // angle 0, and prismatic or fixed joints below it): the kernel skips products with identity.
  std::vector<char> world_axes;
  std::size_t coordinates() const { return coordinate_body.size(); }
  std::size_t dof() const { return coordinate_body.size() - static_cast<std::size_t>(constraints); }
};

// Checks the structure of a double mechanism and returns its layout: indices; exactly one driven
// revolute joint, the root body's (body 0, on the ground), with gravity along its axis (else the
// state in the turning frame is not autonomous); every other body below it; positive finite
// masses; unit joint axes; inertia tensors symmetric, positive semi-definite and physically
// possible (each principal moment at most the sum of the other two); force elements with finite
// non-negative stiffness, damping and free length; joint springs on non-driven moving joints.
// Throws std::invalid_argument naming the body or element that is wrong.
Topology analyse_topology(const Mechanism<double>& m);

}  // namespace spinvar
