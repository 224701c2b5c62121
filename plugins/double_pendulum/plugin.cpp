// The paper's rotating double pendulum (model card in shared/model-cards.md): a driven vertical
// shaft and two uniform slender arms on horizontal pins that turn with it.
#include "closed_form.hpp"
#include "spinvar/model/plugin_api.hpp"

namespace spinvar::double_pendulum {

// The closed form's parameter order (ParamIndex) by name: the plugin reads and writes every
// closed-form array through these, so the declaration order below does not matter.
constexpr const char* kParamNames[kParams] = {"m1", "m2", "L1", "L2", "g"};

class Plugin final : public ModelPlugin {
 public:
  std::string name() const override { return "double_pendulum"; }
  std::string description() const override {
    return "Rotating double pendulum: two uniform slender arms pinned in series to a vertical "
           "shaft turning at constant speed (paper section 4, Fig. 1).";
  }

  void build(ModelBuilder& b) const override {
    const Value m1 = b.parameter({.name = "m1",
                                  .unit = "kg",
                                  .description = "mass of arm 1 (uniform slender bar)",
                                  .nominal = 3.0,
                                  .lower = 1e-6,
                                  .upper = 1e6});
    const Value m2 = b.parameter({.name = "m2",
                                  .unit = "kg",
                                  .description = "mass of arm 2 (uniform slender bar)",
                                  .nominal = 3.0,
                                  .lower = 1e-6,
                                  .upper = 1e6});
    const Value L1 = b.parameter({.name = "L1",
                                  .unit = "m",
                                  .description = "length of arm 1 (its mass held fixed)",
                                  .nominal = 1.0,
                                  .lower = 1e-6,
                                  .upper = 1e3});
    const Value L2 = b.parameter({.name = "L2",
                                  .unit = "m",
                                  .description = "length of arm 2 (its mass held fixed)",
                                  .nominal = 1.0,
                                  .lower = 1e-6,
                                  .upper = 1e3});
    const Value g = b.parameter({.name = "g",
                                 .unit = "m/s^2",
                                 .description = "gravitational acceleration, down the shaft",
                                 .nominal = 9.80665,
                                 .lower = 0.0,
                                 .upper = 1e3,
                                 .design = false});
    b.output("theta1", "rad");
    b.output("theta2", "rad");

    Mechanism<Value>& m = b.mechanism();
    m.gravity = Vec3<Value>(0.0, -g, 0.0);
    const BodyRef shaft = add_driven_shaft(m, Vec3<Value>::UnitY());
    const BodyRef arm1 = add_body(m, arm("arm1", shaft, Vec3<Value>::Zero(), m1, L1));
    add_body(m, arm("arm2", arm1, Vec3<Value>(0.0, -L1, 0.0), m2, L2));
  }

  void outputs(const ParameterValues&, std::span<const double> q,
               std::span<double> out) const override {
    out[0] = q[0];
    out[1] = q[0] + q[1];  // the relative joint angle adds to arm 1's absolute angle
  }

  bool has_reference() const override { return true; }
  ReferencePoint reference(const ParameterValues& p, double speed) const override {
    const Point s = solve(closed_form_params(p), speed);
    ReferencePoint r;
    r.status = reference_status(s.converged, s.stable);
    r.outputs = {s.theta1, s.theta2};
    for (int i = 0; i < 2; ++i) {
      ReferenceMode mode;
      mode.status = r.status;
      mode.frequency = s.omega(i);
      mode.dfrequency = by_parameter(
          p, kParamNames, [&](std::size_t j) { return s.domega(i, static_cast<int>(j)); });
      r.modes.push_back(std::move(mode));
    }
    return r;
  }

  static Params closed_form_params(const ParameterValues& p) {
    return {p["m1"], p["m2"], p["L1"], p["L2"], p["g"]};
  }

 private:
  // Hangs down its body y axis; pin along z; inertia m L^2 / 12 across, none about its axis.
  static Body<Value> arm(const char* name, BodyRef parent, const Vec3<Value>& pin,
                         const Value& mass, const Value& length) {
    Body<Value> b;
    b.name = name;
    b.parent = parent;
    b.joint_point = pin;
    b.joint_axis = Vec3<Value>::UnitZ();
    b.mass = mass;
    b.com = Vec3<Value>(0.0, -length / 2.0, 0.0);
    b.inertia = slender_rod_inertia(mass, length, 1);
    return b;
  }
};

}  // namespace spinvar::double_pendulum

SPINVAR_EXPORT_PLUGIN(spinvar::double_pendulum::Plugin)
