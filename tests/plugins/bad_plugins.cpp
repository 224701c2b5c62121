// Deliberately broken plugins for the registry's tests, one shared library per case, chosen by
// the macro SPINVAR_BAD_PLUGIN: each must be refused with the file and the reason.
#include <stdexcept>

#include "spinvar/model/plugin_api.hpp"

namespace {

using namespace spinvar;

// A one-link pendulum on a driven shaft.
class Good : public ModelPlugin {
 public:
  std::string name() const override { return SPINVAR_PLUGIN_NAME; }
  std::string description() const override { return "broken on purpose"; }
  void build(ModelBuilder& b) const override {
    const Value L = b.parameter({"L", SPINVAR_LENGTH_UNIT, "length", 1.0, 1e-3, 10.0});
    Mechanism<Value>& m = b.mechanism();
    m.gravity = Vec3<Value>(0.0, -9.80665, 0.0);
    Body<Value> shaft;
    shaft.name = "shaft";
    shaft.joint_axis = Vec3<Value>::UnitY();
    shaft.driven = true;
    shaft.mass = 1.0;
    shaft.inertia = Mat3<Value>::Identity();
    m.bodies.push_back(shaft);
    Body<Value> arm;
    arm.name = "arm";
    arm.parent = 0;
    arm.mass = 1.0;
    arm.com = Vec3<Value>(0.0, -L, 0.0);
    arm.inertia = Mat3<Value>::Identity() * 0.01;
#if SPINVAR_BAD_PLUGIN == 3
    // Broken for `spinvar check`: a slider pushed outward by a spring of negative stiffness, so
    // its only equilibrium (on the axis) is unstable and there is no stable one.
    arm.joint = JointType::prismatic;
    arm.joint_axis = Vec3<Value>::UnitX();
    arm.com = Vec3<Value>::Zero();
    arm.mass = L;
    JointSpring<Value> push;
    push.name = "push";
    push.body = 1;
    push.stiffness = -5.0;
    m.joint_springs.push_back(push);
#endif
    m.bodies.push_back(arm);
#if SPINVAR_BAD_PLUGIN == 2
    throw std::runtime_error("cannot read my configuration");
#endif
  }
};

std::shared_ptr<ModelPlugin> create() { return std::make_shared<Good>(); }
#if SPINVAR_BAD_PLUGIN == 1
[[maybe_unused]] int version() { return kPluginApiVersion + 1; }  // built "against another spinvar"
#else
[[maybe_unused]] int version() { return kPluginApiVersion; }
#endif

}  // namespace

BOOST_DLL_ALIAS(create, spinvar_create_plugin)
#if SPINVAR_BAD_PLUGIN != 4  // 4: an old plugin without the version symbol
BOOST_DLL_ALIAS(version, spinvar_plugin_api_version)
#endif
