// The paper's rotating double pendulum (model card in shared/model-cards.md): a driven vertical
// shaft and two uniform slender arms on horizontal pins that turn with it.
#include "closed_form.hpp"
#include "spinvar/model.hpp"

namespace spinvar::double_pendulum {

class Plugin final : public MechanismPlugin<Plugin> {
 public:
  std::string name() const override { return "double_pendulum"; }
  std::string description() const override {
    return "Rotating double pendulum: two uniform slender arms pinned in series to a vertical "
           "shaft turning at constant speed (paper section 4, Fig. 1).";
  }
  std::vector<Parameter> parameters() const override {
    return {
        {"m1", "kg", "mass of arm 1 (uniform slender bar)", 3.0, 1e-6, 1e6, true},
        {"m2", "kg", "mass of arm 2 (uniform slender bar)", 3.0, 1e-6, 1e6, true},
        {"L1", "m", "length of arm 1 (its mass held fixed)", 1.0, 1e-6, 1e3, true},
        {"L2", "m", "length of arm 2 (its mass held fixed)", 1.0, 1e-6, 1e3, true},
        {"g", "m/s^2", "gravitational acceleration, down the shaft", 9.80665, 0.0, 1e3, false},
    };
  }
  std::vector<std::string> output_names() const override { return {"theta1", "theta2"}; }
  void outputs(std::span<const double>, std::span<const double> q,
               std::span<double> out) const override {
    out[0] = q[0];
    out[1] = q[0] + q[1];  // the relative joint angle adds to arm 1's absolute angle
  }

  template <class S>
  void make(std::span<const S> p, Mechanism<S>& m) const {
    const S& m1 = p[0];
    const S& m2 = p[1];
    const S& L1 = p[2];
    const S& L2 = p[3];
    m.gravity = Vec3<S>(S(0), -p[4], S(0));

    Body<S> shaft;  // prescribed motion: its inertia does not enter the result
    shaft.name = "shaft";
    shaft.joint_axis = Vec3<S>::UnitY();
    shaft.driven = true;
    shaft.mass = S(1);
    shaft.inertia = Mat3<S>::Identity();
    m.bodies.push_back(shaft);

    m.bodies.push_back(arm<S>("arm1", 0, Vec3<S>::Zero(), m1, L1));
    m.bodies.push_back(arm<S>("arm2", 1, Vec3<S>(S(0), -L1, S(0)), m2, L2));
  }

  bool has_reference() const override { return true; }
  ReferencePoint reference(std::span<const double> p, double speed) const override {
    const Params cp{p[0], p[1], p[2], p[3], p[4]};
    const Point s = solve(cp, speed);
    ReferencePoint r;
    r.status = !s.converged ? Status::no_equilibrium : (s.stable ? Status::ok : Status::unstable);
    r.outputs = {s.theta1, s.theta2};
    for (int i = 0; i < 2; ++i) {
      ReferenceMode mode;
      mode.status = r.status;
      mode.frequency = s.omega(i);
      mode.dfrequency.resize(kParams);
      for (int j = 0; j < kParams; ++j)
        mode.dfrequency[static_cast<std::size_t>(j)] = s.domega(i, j);
      r.modes.push_back(std::move(mode));
    }
    return r;
  }

 private:
  // Hangs down its body y axis; pin along z; inertia m L^2 / 12 across, none about its axis.
  template <class S>
  static Body<S> arm(const char* name, int parent, const Vec3<S>& pin, const S& mass,
                     const S& length) {
    Body<S> b;
    b.name = name;
    b.parent = parent;
    b.joint_point = pin;
    b.joint_axis = Vec3<S>::UnitZ();
    b.mass = mass;
    b.com = Vec3<S>(S(0), -length / S(2), S(0));
    const S across = mass * length * length / S(12);
    b.inertia = Mat3<S>::Zero();
    b.inertia(0, 0) = across;
    b.inertia(2, 2) = across;
    return b;
  }
};

}  // namespace spinvar::double_pendulum

SPINVAR_EXPORT_PLUGIN(spinvar::double_pendulum::Plugin)
