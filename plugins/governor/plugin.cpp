// The paper's centrifugal governor (model card in shared/model-cards.md): a driven spindle, two
// pendulums with balls, a collar sliding on the spindle, two distance links closing two loops,
// and a spring and damper between the hinge and the collar.
#include <cmath>

#include "closed_form.hpp"
#include "spinvar/model.hpp"

namespace spinvar::governor {

class Plugin final : public MechanismPlugin<Plugin> {
 public:
  std::string name() const override { return "governor"; }
  std::string description() const override {
    return "Centrifugal governor: spindle, two ball pendulums, a collar on the spindle, two "
           "distance links (two closed loops), spring and damper (paper section 4, Fig. 9).";
  }
  std::vector<Parameter> parameters() const override {
    return {
        {"k", "N/m", "spring stiffness", 1000.0, 0.0, 1e9, true},
        {"c", "N s/m", "damping constant", 400.0, 0.0, 1e9, true},
        {"free_length", "m", "spring free length", 0.15, 0.0, 10.0, true},
        {"ball_mass_1", "kg", "ball of pendulum 1 (-x side)", 1.0, 1e-6, 1e6, true},
        {"ball_mass_2", "kg", "ball of pendulum 2 (+x side)", 1.0, 1e-6, 1e6, true},
        {"ball_inertia", "kg m^2", "each ball, about any axis through its centre", 0.1, 0.0, 1e6,
         true},
        {"arm_length_1", "m", "hinge O1 to ball 1 (massless arm)", 0.16, 1e-6, 10.0, true},
        {"arm_length_2", "m", "hinge O1 to ball 2 (massless arm)", 0.16, 1e-6, 10.0, true},
        {"link_offset", "m", "hinge O1 to the link points P and Q on the arms", 0.08, 1e-6, 10.0,
         true},
        {"link_length", "m", "distance links P-O4 and Q-O4", 0.1092, 1e-6, 10.0, true},
        {"collar_mass", "kg", "collar", 1.0, 1e-6, 1e6, true},
        {"hinge_height", "m", "height of the hinge O1 on the spindle", 0.2, 0.0, 10.0, true},
        {"g", "m/s^2", "gravitational acceleration, down the spindle", 9.80665, 0.0, 1e3, false},
    };
  }
  std::vector<std::string> output_names() const override { return {"phi1", "phi2", "collar"}; }
  void outputs(std::span<const double>, std::span<const double> q,
               std::span<double> out) const override {
    for (std::size_t i = 0; i < 3; ++i) out[i] = q[i];
  }
  // The paper's Table 3: arms horizontal, collar where the links then put it.
  void initial_coordinates(std::span<const double> p, std::span<double> q) const override {
    const double a = p[kLinkOffset], L = p[kLinkLength], h = p[kHingeHeight];
    q[0] = q[1] = std::acos(0.0);
    q[2] = h - std::sqrt(std::max(L * L - a * a, 0.0));
  }
  // The first arm's angle: the closed form's coordinate, so reduced matrices compare directly.
  std::vector<std::string> independent_coordinates() const override { return {"pendulum1"}; }

  template <class S>
  void make(std::span<const S> p, Mechanism<S>& m) const {
    m.gravity = Vec3<S>(S(0), -p[kG], S(0));
    const Vec3<S> hinge(S(0), p[kHingeHeight], S(0));

    Body<S> spindle;
    spindle.name = "spindle";
    spindle.joint_axis = Vec3<S>::UnitY();
    spindle.driven = true;
    spindle.mass = S(200);
    spindle.inertia = Vec3<S>(S(25), S(50), S(25)).asDiagonal();
    m.bodies.push_back(spindle);
    // Pendulum 1 swings out to -x: about -z, so that its angle is positive outward.
    m.bodies.push_back(
        pendulum<S>("pendulum1", hinge, S(-1), p[kBallMass1], p[kArmLength1], p[kBallInertia]));
    m.bodies.push_back(
        pendulum<S>("pendulum2", hinge, S(1), p[kBallMass2], p[kArmLength2], p[kBallInertia]));
    Body<S> collar;
    collar.name = "collar";
    collar.parent = 0;
    collar.joint = JointType::prismatic;
    collar.joint_axis = Vec3<S>::UnitY();
    collar.mass = p[kCollarMass];
    collar.inertia = Vec3<S>(S(0.15), S(0.125), S(0.15)).asDiagonal();
    m.bodies.push_back(collar);

    const Vec3<S> link_point(S(0), -p[kLinkOffset], S(0));
    for (int arm : {1, 2}) {
      CutJoint<S> link;
      link.name = arm == 1 ? "link_P" : "link_Q";
      link.body_a = arm;
      link.point_a = link_point;
      link.body_b = 3;
      link.length = p[kLinkLength];
      m.cut_joints.push_back(link);
    }
    SpringDamper<S> spring;
    spring.name = "spring_damper";
    spring.body_a = 0;
    spring.point_a = hinge;
    spring.body_b = 3;
    spring.stiffness = p[kK];
    spring.free_length = p[kFreeLength];
    spring.damping = p[kC];
    m.forces.push_back(spring);
  }

  bool has_reference() const override { return true; }
  ReferencePoint reference(std::span<const double> p, double speed) const override {
    Params cp;
    for (int i = 0; i < kParams; ++i) cp[i] = p[static_cast<std::size_t>(i)];
    ReferencePoint r;
    if (!cp.symmetric(1e-12)) {
      // The closed form is the symmetric mechanism only; the general formulation covers the rest.
      r.status = Status::failed;
      return r;
    }
    const Point s = solve(cp, speed);
    r.status = !s.converged ? Status::no_equilibrium : (s.stable ? Status::ok : Status::unstable);
    r.outputs = {s.phi, s.phi, s.collar};
    ReferenceMode mode;
    mode.status = r.status == Status::ok && s.overdamped ? Status::overdamped : r.status;
    mode.frequency = s.frequency;
    mode.damping_ratio = s.damping_ratio;
    mode.dfrequency.assign(s.dfrequency.begin(), s.dfrequency.end());
    r.modes.push_back(std::move(mode));
    return r;
  }

 private:
  template <class S>
  static Body<S> pendulum(const char* name, const Vec3<S>& hinge, const S& side, const S& mass,
                          const S& length, const S& inertia) {
    Body<S> b;
    b.name = name;
    b.parent = 0;
    b.joint_point = hinge;
    b.joint_axis = Vec3<S>(S(0), S(0), side);
    b.mass = mass;
    b.com = Vec3<S>(S(0), -length, S(0));  // hanging down at zero angle
    b.inertia = Mat3<S>::Identity() * inertia;
    return b;
  }
};

}  // namespace spinvar::governor

SPINVAR_EXPORT_PLUGIN(spinvar::governor::Plugin)
