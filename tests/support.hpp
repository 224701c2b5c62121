#pragma once
// Shared test fixtures: the double pendulum loaded as a real plugin, a test-local slider
// mechanism with a closed form, and conversions to the closed form's coordinates.
#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <memory>
#include <random>
#include <vector>

#include "../plugins/double_pendulum/closed_form.hpp"
#include "spinvar/model.hpp"
#include "spinvar/plugin.hpp"

namespace spinvar::test {

inline const Model& pendulum_model() {
  static const Model model(
      PluginRegistry({std::string(SPINVAR_BINARY_DIR) + "/plugins"}).load("double_pendulum"));
  return model;
}

// Parameters of a random double pendulum: masses 1-5 kg, lengths 0.5-2 m, standard gravity.
inline std::vector<double> random_dp_params(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> mass(1.0, 5.0), length(0.5, 2.0);
  return {mass(rng), mass(rng), length(rng), length(rng), 9.80665};
}

inline double_pendulum::Params dp_params(std::span<const double> p) {
  return {p[0], p[1], p[2], p[3], p[4]};
}

// theta (absolute angles) = T q (arm 1 angle, relative joint angle).
inline Eigen::Matrix2d dp_transform() {
  Eigen::Matrix2d T;
  T << 1, 0, 1, 1;
  return T;
}

inline double rel_err(double a, double b) { return std::abs(a - b) / std::max(1.0, std::abs(b)); }
inline double rel_err(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / std::max(1.0, b.norm());
}

// A collar of mass m on a rod that turns about the vertical at the drive speed; a spring
// (stiffness k, free length r0) and a damper c tie it to the axis. Closed form:
// x* = k r0 / (k - m W^2), and m x'' + c x' + (k - m W^2) x = 0 about it.
class Slider final : public MechanismPlugin<Slider> {
 public:
  std::string name() const override { return "slider"; }
  std::string description() const override { return "collar on a spinning rod"; }
  std::vector<Parameter> parameters() const override {
    return {{"m", "kg", "collar mass", 2.0, 1e-6, 1e6, true},
            {"k", "N/m", "spring stiffness", 800.0, 0.0, 1e9, true},
            {"c", "N s/m", "damping", 10.0, 0.0, 1e9, true},
            {"r0", "m", "free length", 0.3, 1e-6, 1e3, true}};
  }
  std::vector<std::string> output_names() const override { return {"x"}; }
  void outputs(std::span<const double>, std::span<const double> q,
               std::span<double> out) const override {
    out[0] = q[0];
  }
  void initial_coordinates(std::span<const double> p, std::span<double> q) const override {
    q[0] = p[3];
  }
  template <class S>
  void make(std::span<const S> p, Mechanism<S>& m) const {
    m.gravity = Vec3<S>(S(0), S(-9.80665), S(0));
    Body<S> rod;
    rod.name = "rod";
    rod.joint_axis = Vec3<S>::UnitY();
    rod.driven = true;
    rod.mass = S(5);
    rod.inertia = Mat3<S>::Identity();
    m.bodies.push_back(rod);
    Body<S> collar;
    collar.name = "collar";
    collar.parent = 0;
    collar.joint = JointType::prismatic;
    collar.joint_axis = Vec3<S>::UnitX();
    collar.mass = p[0];
    collar.inertia = Mat3<S>::Identity() * S(0.01);
    collar.inertia(1, 1) = S(0.02);
    m.bodies.push_back(collar);
    SpringDamper<S> f;
    f.name = "spring";
    f.body_a = 0;
    f.body_b = 1;
    f.stiffness = p[1];
    f.damping = p[2];
    f.free_length = p[3];
    m.forces.push_back(f);
  }
};

inline const Model& slider_model() {
  static const Model model(std::make_shared<Slider>());
  return model;
}

// The slider's eigenvalue with the larger imaginary part (or the slower real root).
inline std::complex<double> slider_lambda(double m, double k, double c, double speed) {
  const double K = k - m * speed * speed;
  const std::complex<double> disc = std::sqrt(std::complex<double>(c * c - 4 * m * K, 0.0));
  return (-c + disc) / (2 * m);
}

}  // namespace spinvar::test
