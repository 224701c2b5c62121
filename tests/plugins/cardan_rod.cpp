// A test plugin with a symmetric bifurcation in 3-D: a slender rod on a Cardan joint below a
// shaft turning about the vertical (y), held by a spring-damper from its tip to an anchor on the
// shaft. Joint 1 turns the cross about the shaft frame's x axis (out of the plane), joint 2 the
// rod about the cross's z axis (in the plane). The in-plane equilibrium loses stability near
// 4.4 rad/s to a pair of out-of-plane ones (+-alpha) and returns to the plane by about 5.5 rad/s.
// The cross's small inertia J_x is what a central difference of a fixed step gets wrong.
#include "spinvar/model/plugin_api.hpp"

namespace spinvar::test::cardan_rod {

class Plugin final : public ModelPlugin {
 public:
  std::string name() const override { return "cardan_rod"; }
  std::string description() const override {
    return "Slender rod on a Cardan joint below a vertical shaft, with a spring-damper from its "
           "tip to the shaft (test only).";
  }

  void build(ModelBuilder& b) const override {
    const Value m = b.parameter({.name = "m",
                                 .unit = "kg",
                                 .description = "rod mass",
                                 .nominal = 2.0,
                                 .lower = 1e-6,
                                 .upper = 1e6});
    const Value L = b.parameter({.name = "L",
                                 .unit = "m",
                                 .description = "rod length",
                                 .nominal = 0.8,
                                 .lower = 1e-3,
                                 .upper = 1e3});
    const Value mc = b.parameter({.name = "m_cross",
                                  .unit = "kg",
                                  .description = "mass of the cross",
                                  .nominal = 0.05,
                                  .lower = 1e-9,
                                  .upper = 1e6});
    const Value jx = b.parameter({.name = "J_x",
                                  .unit = "kg m^2",
                                  .description = "inertia of the cross about its pin (x)",
                                  .nominal = 1e-3,
                                  .lower = 1e-9,
                                  .upper = 1e3});
    const Value jyz = b.parameter({.name = "J_yz",
                                   .unit = "kg m^2",
                                   .description = "inertia of the cross about y and z",
                                   .nominal = 1e-3,
                                   .lower = 1e-9,
                                   .upper = 1e3});
    const Value k = b.parameter({.name = "k",
                                 .unit = "N/m",
                                 .description = "spring stiffness",
                                 .nominal = 60.0,
                                 .lower = 0.0,
                                 .upper = 1e7});
    const Value c = b.parameter({.name = "c",
                                 .unit = "N s/m",
                                 .description = "damper coefficient",
                                 .nominal = 1.5,
                                 .lower = 0.0,
                                 .upper = 1e6});
    const Value l0 = b.parameter({.name = "l0",
                                  .unit = "m",
                                  .description = "spring free length",
                                  .nominal = 0.5,
                                  .lower = 0.0,
                                  .upper = 1e3});
    const Value g = b.parameter({.name = "g",
                                 .unit = "m/s^2",
                                 .description = "gravitational acceleration, down the shaft",
                                 .nominal = 9.80665,
                                 .lower = 0.0,
                                 .upper = 1e3,
                                 .design = false});
    b.output("alpha", "rad");
    b.output("beta", "rad");

    Mechanism<Value>& mech = b.mechanism();
    mech.gravity = Vec3<Value>(0.0, -g, 0.0);
    const BodyRef shaft = add_driven_shaft(mech, Vec3<Value>::UnitY());
    Body<Value> cross;
    cross.name = "cross";
    cross.parent = shaft;
    cross.joint_axis = Vec3<Value>::UnitX();
    cross.mass = mc;
    cross.inertia = Mat3<Value>::Zero();
    cross.inertia(0, 0) = jx;
    cross.inertia(1, 1) = jyz;
    cross.inertia(2, 2) = jyz;
    const BodyRef cross_ref = add_body(mech, cross);
    Body<Value> rod;
    rod.name = "rod";
    rod.parent = cross_ref;
    rod.joint_axis = Vec3<Value>::UnitZ();
    rod.mass = m;
    rod.com = Vec3<Value>(0.0, -L / 2.0, 0.0);
    rod.inertia = slender_rod_inertia(m, L, 1);
    const BodyRef rod_ref = add_body(mech, rod);
    SpringDamper<Value> s;
    s.name = "tip_spring";
    s.body_a = rod_ref;
    s.point_a = Vec3<Value>(0.0, -L, 0.0);
    s.body_b = shaft;
    s.point_b = Vec3<Value>(0.3, -0.9, 0.0);
    s.stiffness = k;
    s.damping = c;
    s.free_length = l0;
    mech.forces.push_back(s);
  }

  void outputs(const ParameterValues&, std::span<const double> q,
               std::span<double> out) const override {
    out[0] = q[0];
    out[1] = q[1];
  }
};

}  // namespace spinvar::test::cardan_rod

SPINVAR_EXPORT_PLUGIN(spinvar::test::cardan_rod::Plugin)
