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
    const Value k = b.parameter({"k", "N/m", "spring stiffness", 1000.0, 0.0, 1e12});
    const Value c = b.parameter({"c", "N s/m", "damping constant", 400.0, 0.0, 1e12});
    const Value l0 = b.parameter({"free_length", "m", "spring free length", 0.15, 0.0, 10.0});
    const Value mb1 =
        b.parameter({"ball_mass_1", "kg", "ball of pendulum 1 (-x side)", 1.0, 1e-9, 1e9});
    const Value mb2 =
        b.parameter({"ball_mass_2", "kg", "ball of pendulum 2 (+x side)", 1.0, 1e-9, 1e9});
    const Value jb = b.parameter(
        {"ball_inertia", "kg m^2", "each ball, about any axis through its centre", 0.1, 0.0, 1e6});
    const Value l1 =
        b.parameter({"arm_length_1", "m", "hinge O1 to ball 1 (massless arm)", 0.16, 1e-6, 10.0});
    const Value l2 =
        b.parameter({"arm_length_2", "m", "hinge O1 to ball 2 (massless arm)", 0.16, 1e-6, 10.0});
    const Value a = b.parameter(
        {"link_offset", "m", "hinge O1 to the link points P and Q on the arms", 0.08, 1e-6, 10.0});
    const Value L =
        b.parameter({"link_length", "m", "distance links P-O4 and Q-O4", 0.1092, 1e-6, 10.0});
    const Value mc = b.parameter({"collar_mass", "kg", "collar", 1.0, 1e-9, 1e9});
    const Value h =
        b.parameter({"hinge_height", "m", "height of the hinge O1 on the spindle", 0.2, 0.0, 10.0});
    const Value g = b.parameter(
        {"g", "m/s^2", "gravitational acceleration, down the spindle", 9.80665, 0.0, 1e3, false});
    for (const char* o : {"phi1", "phi2", "collar"}) b.output(o);
    // The first arm's angle: the closed form's coordinate, so reduced matrices compare directly.
    b.independent_coordinate("pendulum1");

    Mechanism<Value>& m = b.mechanism();
    m.gravity = Vec3<Value>(0.0, -g, 0.0);
    const Vec3<Value> hinge(0.0, h, 0.0);

    Body<Value> spindle;
    spindle.name = "spindle";
    spindle.joint_axis = Vec3<Value>::UnitY();
    spindle.driven = true;
    spindle.mass = 200.0;
    spindle.inertia = Vec3<Value>(25.0, 50.0, 25.0).asDiagonal();
    m.bodies.push_back(spindle);
    // Pendulum 1 swings out to -x: about -z, so that its angle is positive outward.
    m.bodies.push_back(pendulum("pendulum1", hinge, -1.0, mb1, l1, jb));
    m.bodies.push_back(pendulum("pendulum2", hinge, 1.0, mb2, l2, jb));
    Body<Value> collar;
    collar.name = "collar";
    collar.parent = 0;
    collar.joint = JointType::prismatic;
    collar.joint_axis = Vec3<Value>::UnitY();
    collar.mass = mc;
    collar.inertia = Vec3<Value>(0.15, 0.125, 0.15).asDiagonal();
    m.bodies.push_back(collar);

    const Vec3<Value> link_point(0.0, -a, 0.0);
    for (int arm : {1, 2}) {
      CutJoint<Value> link;
      link.name = arm == 1 ? "link_P" : "link_Q";
      link.body_a = arm;
      link.point_a = link_point;
      link.body_b = 3;
      link.length = L;
      m.cut_joints.push_back(link);
    }
    SpringDamper<Value> spring;
    spring.name = "spring_damper";
    spring.body_a = 0;
    spring.point_a = hinge;
    spring.body_b = 3;
    spring.stiffness = k;
    spring.free_length = l0;
    spring.damping = c;
    m.forces.push_back(spring);
  }

  void outputs(const ParameterValues&, std::span<const double> q,
               std::span<double> out) const override {
    for (std::size_t i = 0; i < 3; ++i) out[i] = q[i];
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
    r.status = !s.converged ? Status::no_equilibrium : (s.stable ? Status::ok : Status::unstable);
    r.outputs = {s.phi, s.phi, s.collar};
    ReferenceMode mode;
    mode.status = r.status == Status::ok && s.overdamped ? Status::overdamped : r.status;
    mode.frequency = s.frequency;
    mode.damping_ratio = s.damping_ratio;
    mode.dfrequency.assign(p.values().size(), 0.0);
    for (int i = 0; i < kParams; ++i) mode.dfrequency[p.index(kParamNames[i])] = s.dfrequency[i];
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
  static Body<Value> pendulum(const char* name, const Vec3<Value>& hinge, double side,
                              const Value& mass, const Value& length, const Value& inertia) {
    Body<Value> b;
    b.name = name;
    b.parent = 0;
    b.joint_point = hinge;
    b.joint_axis = Vec3<Value>(0.0, 0.0, side);
    b.mass = mass;
    b.com = Vec3<Value>(0.0, -length, 0.0);  // hanging down at zero angle
    b.inertia = Mat3<Value>::Identity() * inertia;
    return b;
  }
};

}  // namespace spinvar::governor

SPINVAR_EXPORT_PLUGIN(spinvar::governor::Plugin)
