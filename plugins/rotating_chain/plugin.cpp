// A chain of N uniform slender links pinned in series below a shaft turning at constant speed,
// in a vertical plane that turns with the shaft, with an optional torsional spring-damper at
// every pin. The worked example of plugins/README.md; closed form in closed_form.hpp.
#include <string>

#include "closed_form.hpp"
#include "spinvar/model/plugin_api.hpp"

namespace spinvar::rotating_chain {

namespace {
std::string numbered(const char* stem, std::size_t i) { return stem + std::to_string(i + 1); }
}  // namespace

class Plugin final : public ModelPlugin {
 public:
  std::string name() const override { return "rotating_chain"; }
  std::string description() const override {
    return "Rotating chain: N uniform slender links pinned in series below a shaft turning at "
           "constant speed (options: links 1-64, pin_springs 0/1).";
  }
  std::vector<OptionSpec> options() const override {
    return {{"links", "number of links", 2, 1, 64},
            {"pin_springs", "1: a torsional spring-damper at every pin", 0, 0, 1}};
  }

  void build(ModelBuilder& b) const override {
    const auto n = static_cast<std::size_t>(b.option("links"));
    const bool springs = b.option("pin_springs") == 1;
    std::vector<Value> mass, length, stiffness, damping;
    for (std::size_t i = 0; i < n; ++i)
      mass.push_back(b.parameter({.name = numbered("mass_", i),
                                  .unit = "kg",
                                  .description = "mass of link " + std::to_string(i + 1),
                                  .nominal = 1.0,
                                  .lower = 1e-6,
                                  .upper = 1e6}));
    for (std::size_t i = 0; i < n; ++i)
      length.push_back(b.parameter(
          {.name = numbered("length_", i),
           .unit = "m",
           .description = "length of link " + std::to_string(i + 1) + " (its mass held fixed)",
           .nominal = 0.5,
           .lower = 1e-6,
           .upper = 1e3}));
    if (springs) {
      for (std::size_t i = 0; i < n; ++i)
        stiffness.push_back(
            b.parameter({.name = numbered("pin_stiffness_", i),
                         .unit = "N m/rad",
                         .description = "torsional spring at pin " + std::to_string(i + 1) +
                                        (i == 0 ? " (shaft to link 1)" : ""),
                         .nominal = 2.0,
                         .lower = 0.0,
                         .upper = 1e9}));
      for (std::size_t i = 0; i < n; ++i)
        damping.push_back(
            b.parameter({.name = numbered("pin_damping_", i),
                         .unit = "N m s/rad",
                         .description = "torsional damper at pin " + std::to_string(i + 1),
                         .nominal = 0.02,
                         .lower = 0.0,
                         .upper = 1e9}));
    }
    const Value g = b.parameter({.name = "g",
                                 .unit = "m/s^2",
                                 .description = "gravitational acceleration, down the shaft",
                                 .nominal = 9.80665,
                                 .lower = 0.0,
                                 .upper = 1e3,
                                 .design = false});
    for (std::size_t i = 0; i < n; ++i) b.output(numbered("theta_", i), "rad");

    Mechanism<Value>& m = b.mechanism();
    m.gravity = Vec3<Value>(0.0, -g, 0.0);
    BodyRef above = add_driven_shaft(m, Vec3<Value>::UnitY());
    for (std::size_t i = 0; i < n; ++i) {
      // Link i hangs down its body y axis from its pin (the lower end of link i - 1).
      Body<Value> link;
      link.name = numbered("link_", i);
      link.parent = above;
      link.joint_point = i == 0 ? Vec3<Value>::Zero() : Vec3<Value>(0.0, -length[i - 1], 0.0);
      link.joint_axis = Vec3<Value>::UnitZ();
      link.mass = mass[i];
      link.com = Vec3<Value>(0.0, -length[i] / 2.0, 0.0);
      link.inertia = slender_rod_inertia(mass[i], length[i], 1);
      above = add_body(m, link);
      if (springs) {
        JointSpring<Value> pin;
        pin.name = numbered("pin_", i);
        pin.body = above;
        pin.stiffness = stiffness[i];
        pin.damping = damping[i];
        m.joint_springs.push_back(pin);
      }
    }
  }

  // The coordinates are the pins' relative angles; each link's absolute angle is their sum.
  void outputs(const ParameterValues&, std::span<const double> q,
               std::span<double> out) const override {
    double sum = 0.0;
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = sum += q[i];
  }

  bool has_reference() const override { return true; }
  ReferencePoint reference(const ParameterValues& p, double speed) const override {
    const std::size_t n = static_cast<std::size_t>(p.option("links"));
    const bool springs = p.option("pin_springs") == 1;
    const Params cp = closed_form_params(p);
    const Point s = solve(cp, speed);
    ReferencePoint r;
    r.status = reference_status(s.converged, s.stable);
    r.outputs.assign(s.theta.data(), s.theta.data() + s.theta.size());
    for (std::size_t k = 0; k < n; ++k) {
      const auto kk = static_cast<Eigen::Index>(k);
      ReferenceMode mode;
      mode.status = r.status;
      if (r.status == Status::ok && !(s.frequency(kk) > 0)) mode.status = Status::overdamped;
      mode.frequency = s.frequency(kk);
      mode.damping_ratio = s.damping_ratio(kk);
      mode.dfrequency.assign(p.values().size(), 0.0);
      for (std::size_t i = 0; i < n; ++i) {
        const auto ii = static_cast<Eigen::Index>(i);
        mode.dfrequency[p.index(numbered("mass_", i))] = s.dfrequency.mass(kk, ii);
        mode.dfrequency[p.index(numbered("length_", i))] = s.dfrequency.length(kk, ii);
        if (springs) {
          mode.dfrequency[p.index(numbered("pin_stiffness_", i))] = s.dfrequency.stiffness(kk, ii);
          mode.dfrequency[p.index(numbered("pin_damping_", i))] = s.dfrequency.damping(kk, ii);
        }
      }
      mode.dfrequency[p.index("g")] = s.dfrequency.g(kk);
      r.modes.push_back(std::move(mode));
    }
    return r;
  }

  // The closed form's parameters, read by name.
  static Params closed_form_params(const ParameterValues& p) {
    const std::size_t n = static_cast<std::size_t>(p.option("links"));
    const bool springs = p.option("pin_springs") == 1;
    Params cp = uniform(n, 0.0, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      cp.mass[i] = p[numbered("mass_", i)];
      cp.length[i] = p[numbered("length_", i)];
      cp.stiffness[i] = springs ? p[numbered("pin_stiffness_", i)] : 0.0;
      cp.damping[i] = springs ? p[numbered("pin_damping_", i)] : 0.0;
    }
    cp.g = p["g"];
    return cp;
  }
};

}  // namespace spinvar::rotating_chain

SPINVAR_EXPORT_PLUGIN(spinvar::rotating_chain::Plugin)
