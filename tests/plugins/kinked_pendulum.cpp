// A test plugin with a derivative the central differences cannot confirm: the free angle of the
// arm's spring is 0.5 + |e - 1| (written sqrt((e - 1)^2)), so at e = 1.0001 the derivative is that
// of one side of a kink a tenth of a step away, while every difference straddles the kink.
#include "spinvar/model/plugin_api.hpp"

namespace spinvar::test::kinked {

class Plugin final : public ModelPlugin {
 public:
  std::string name() const override { return "kinked_pendulum"; }
  std::string description() const override {
    return "A slender arm on a shaft with a spring whose free angle has a kink (test only).";
  }

  void build(ModelBuilder& b) const override {
    const Value m = b.parameter({.name = "m",
                                 .unit = "kg",
                                 .description = "arm mass",
                                 .nominal = 1.0,
                                 .lower = 1e-6,
                                 .upper = 1e6});
    const Value L = b.parameter({.name = "L",
                                 .unit = "m",
                                 .description = "arm length",
                                 .nominal = 1.0,
                                 .lower = 1e-3,
                                 .upper = 1e3});
    const Value k = b.parameter({.name = "k",
                                 .unit = "N m/rad",
                                 .description = "spring stiffness",
                                 .nominal = 20.0,
                                 .lower = 0.0,
                                 .upper = 1e6});
    const Value e = b.parameter({.name = "e",
                                 .unit = "rad",
                                 .description = "the free angle is 0.5 + |e - 1|",
                                 .nominal = 1.0001,
                                 .lower = 0.0,
                                 .upper = 2.0});
    Mechanism<Value>& mech = b.mechanism();
    mech.gravity = Vec3<Value>(0.0, -9.80665, 0.0);
    const BodyRef shaft = add_driven_shaft(mech, Vec3<Value>::UnitY());
    Body<Value> arm;
    arm.name = "arm";
    arm.parent = shaft;
    arm.joint_axis = Vec3<Value>::UnitZ();
    arm.mass = m;
    arm.com = Vec3<Value>(0.0, -L / 2.0, 0.0);
    arm.inertia = slender_rod_inertia(m, L, 1);
    const BodyRef a = add_body(mech, arm);
    JointSpring<Value> s;
    s.name = "spring";
    s.body = a;
    s.stiffness = k;
    s.damping = 0.1;
    s.free_position = 0.5 + sqrt((e - 1.0) * (e - 1.0) + 1e-24);
    mech.joint_springs.push_back(s);
  }
};

}  // namespace spinvar::test::kinked

SPINVAR_EXPORT_PLUGIN(spinvar::test::kinked::Plugin)
