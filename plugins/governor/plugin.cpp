// The paper's centrifugal governor (model card in shared/model-cards.md): a driven spindle, two
// pendulums with balls, a collar sliding on the spindle, two distance links closing two loops,
// and a spring and damper between the hinge and the collar.
#include <cmath>

#include "closed_form.hpp"
#include "spinvar/model/plugin_api.hpp"

namespace spinvar::governor {

class Plugin final : public ModelPlugin {
 public:
  std::string name() const override { return "governor"; }
  std::string description() const override {
    return "Centrifugal governor: spindle, two ball pendulums, a collar on the spindle, two "
           "distance links (two closed loops), spring and damper (paper section 4, Fig. 9).";
  }

  void build(ModelBuilder& b) const override {
    const Value k = b.parameter({.name = "k",
                                 .unit = "N/m",
                                 .description = "spring stiffness",
                                 .nominal = 1000.0,
                                 .lower = 0.0,
                                 .upper = 1e12});
    const Value c = b.parameter({.name = "c",
                                 .unit = "N s/m",
                                 .description = "damping constant",
                                 .nominal = 400.0,
                                 .lower = 0.0,
                                 .upper = 1e12});
    const Value l0 = b.parameter({.name = "free_length",
                                  .unit = "m",
                                  .description = "spring free length",
                                  .nominal = 0.15,
                                  .lower = 0.0,
                                  .upper = 10.0});
    const Value mb1 = b.parameter({.name = "ball_mass_1",
                                   .unit = "kg",
                                   .description = "ball of pendulum 1 (-x side)",
                                   .nominal = 1.0,
                                   .lower = 1e-9,
                                   .upper = 1e9});
    const Value mb2 = b.parameter({.name = "ball_mass_2",
                                   .unit = "kg",
                                   .description = "ball of pendulum 2 (+x side)",
                                   .nominal = 1.0,
                                   .lower = 1e-9,
                                   .upper = 1e9});
    const Value jb = b.parameter({.name = "ball_inertia",
                                  .unit = "kg m^2",
                                  .description = "each ball, about any axis through its centre",
                                  .nominal = 0.1,
                                  .lower = 0.0,
                                  .upper = 1e6});
    const Value l1 = b.parameter({.name = "arm_length_1",
                                  .unit = "m",
                                  .description = "hinge O1 to ball 1 (massless arm)",
                                  .nominal = 0.16,
                                  .lower = 1e-6,
                                  .upper = 10.0});
    const Value l2 = b.parameter({.name = "arm_length_2",
                                  .unit = "m",
                                  .description = "hinge O1 to ball 2 (massless arm)",
                                  .nominal = 0.16,
                                  .lower = 1e-6,
                                  .upper = 10.0});
    const Value a = b.parameter({.name = "link_offset",
                                 .unit = "m",
                                 .description = "hinge O1 to the link points P and Q on the arms",
                                 .nominal = 0.08,
                                 .lower = 1e-6,
                                 .upper = 10.0});
    const Value L = b.parameter({.name = "link_length",
                                 .unit = "m",
                                 .description = "distance links P-O4 and Q-O4",
                                 .nominal = 0.1092,
                                 .lower = 1e-6,
                                 .upper = 10.0});
    const Value mc = b.parameter({.name = "collar_mass",
                                  .unit = "kg",
                                  .description = "collar",
                                  .nominal = 1.0,
                                  .lower = 1e-9,
                                  .upper = 1e9});
    const Value h = b.parameter({.name = "hinge_height",
                                 .unit = "m",
                                 .description = "height of the hinge O1 on the spindle",
                                 .nominal = 0.2,
                                 .lower = 0.0,
                                 .upper = 10.0});
    const Value g = b.parameter({.name = "g",
                                 .unit = "m/s^2",
                                 .description = "gravitational acceleration, down the spindle",
                                 .nominal = 9.80665,
                                 .lower = 0.0,
                                 .upper = 1e3,
                                 .design = false});
    // The first arm's angle: the closed form's coordinate, so reduced matrices compare directly.
    b.independent_coordinate("pendulum1");

    Mechanism<Value>& m = b.mechanism();
    m.gravity = Vec3<Value>(0.0, -g, 0.0);
    const Vec3<Value> hinge(0.0, h, 0.0);

    const BodyRef spindle = add_driven_shaft(m, Vec3<Value>::UnitY(), "spindle", 200.0,
                                             Vec3<Value>(25.0, 50.0, 25.0).asDiagonal());
    // Pendulum 1 swings out to -x: about -z, so that its angle is positive outward.
    const BodyRef pendulum1 = add_body(m, pendulum("pendulum1", spindle, hinge, -1.0, mb1, l1, jb));
    const BodyRef pendulum2 = add_body(m, pendulum("pendulum2", spindle, hinge, 1.0, mb2, l2, jb));
    Body<Value> sleeve;
    sleeve.name = "collar";
    sleeve.parent = spindle;
    sleeve.joint = JointType::prismatic;
    sleeve.joint_axis = Vec3<Value>::UnitY();
    sleeve.mass = mc;
    sleeve.inertia = Vec3<Value>(0.15, 0.125, 0.15).asDiagonal();
    const BodyRef collar = add_body(m, sleeve);

    const Vec3<Value> link_point(0.0, -a, 0.0);
    for (const BodyRef arm : {pendulum1, pendulum2}) {
      CutJoint<Value> link;
      link.name = arm == pendulum1 ? "link_P" : "link_Q";
      link.body_a = arm;
      link.point_a = link_point;
      link.body_b = collar;
      link.length = L;
      m.cut_joints.push_back(link);
    }
    SpringDamper<Value> spring;
    spring.name = "spring_damper";
    spring.body_a = spindle;
    spring.point_a = hinge;
    spring.body_b = collar;
    spring.stiffness = k;
    spring.free_length = l0;
    spring.damping = c;
    m.forces.push_back(spring);
  }

  // The paper's Table 3: arms horizontal, collar where the links then put it.
  void initial_coordinates(const ParameterValues& p, std::span<double> q) const override {
    const double a = p["link_offset"], L = p["link_length"], h = p["hinge_height"];
    q[0] = q[1] = std::acos(0.0);
    q[2] = h - std::sqrt(std::max(L * L - a * a, 0.0));
  }

  bool has_reference() const override { return true; }
  ReferencePoint reference(const ParameterValues& p, double speed) const override {
    const Params cp = closed_form_params(p);
    ReferencePoint r;
    if (!cp.symmetric(1e-12)) {
      // The closed form is the symmetric mechanism only; the general formulation covers the rest.
      r.status = Status::failed;
      return r;
    }
    const Point s = solve(cp, speed);
    r.status = reference_status(s.converged, s.stable);
    r.outputs = {s.phi, s.phi, s.collar};
    ReferenceMode mode;
    mode.status = r.status == Status::ok && s.overdamped ? Status::overdamped : r.status;
    mode.frequency = s.frequency;
    mode.damping_ratio = s.damping_ratio;
    mode.dfrequency = by_parameter(p, kParamNames, [&](std::size_t i) { return s.dfrequency[i]; });
    r.modes.push_back(std::move(mode));
    return r;
  }

  // The closed form's parameters by name (its ParamIndex order is its own).
  static Params closed_form_params(const ParameterValues& p) {
    Params cp;
    for (int i = 0; i < kParams; ++i) cp[i] = p[kParamNames[i]];
    return cp;
  }

 private:
  static Body<Value> pendulum(const char* name, BodyRef spindle, const Vec3<Value>& hinge,
                              double side, const Value& mass, const Value& length,
                              const Value& inertia) {
    Body<Value> b;
    b.name = name;
    b.parent = spindle;
    b.joint_point = hinge;
    b.joint_axis = Vec3<Value>(0.0, 0.0, side);
    b.mass = mass;
    b.com = Vec3<Value>(0.0, -length, 0.0);  // hanging down at zero angle
    b.inertia = isotropic_inertia(inertia);
    return b;
  }
};

}  // namespace spinvar::governor

SPINVAR_EXPORT_PLUGIN(spinvar::governor::Plugin)
