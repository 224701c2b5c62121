#pragma once
// Shared test fixtures: the double pendulum loaded as a real plugin, a test-local slider
// mechanism with a closed form, and conversions to the closed form's coordinates.
#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <cstring>
#include <memory>
#include <random>
#include <type_traits>
#include <utility>
#include <vector>

#include "plugins/double_pendulum/closed_form.hpp"
#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/model/model.hpp"
#include "spinvar/model/plugin.hpp"
#include "spinvar/model/plugin_api.hpp"
#include "spinvar/study/study.hpp"

namespace spinvar::test {

// a and b of one size with every entry's bits alike, real or complex (so 0 and -0 differ);
// expressions (a solve, say) are evaluated first.
template <class A, class B>
bool bitwise(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  using Scalar = typename A::Scalar;
  static_assert(std::is_same_v<Scalar, typename B::Scalar>);
  const auto x = a.eval();
  const auto y = b.eval();
  return x.rows() == y.rows() && x.cols() == y.cols() &&
         (x.size() == 0 || std::memcmp(x.data(), y.data(),
                                       sizeof(Scalar) * static_cast<std::size_t>(x.size())) == 0);
}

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

// |a - b| relative to |b|, or to `scale` (the size of the quantity's kind) where b is smaller:
// an angle that is 0 at rest is judged against the angles it takes, not against 1 of any unit.
inline double rel_err(double a, double b, double scale = 0.0) {
  const double d = std::abs(a - b);
  return d == 0.0 ? 0.0 : d / std::max(std::abs(b), scale);
}
inline double rel_err(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double scale = 0.0) {
  const double d = (a - b).norm();
  return d == 0.0 ? 0.0 : d / std::max(b.norm(), scale);
}

// A derivative dX/dp against a reference, both scaled by the parameter (p dX/dp, in the units of
// X) so that parameters of every size and unit are held alike: their difference relative to the
// scaled reference, or to `floor` (a size of X itself) where the reference vanishes.
template <class T>
double scaled_error(const T& derivative, const T& reference, double p, double floor) {
  using std::abs;
  const double d = std::abs(p) * abs(derivative - reference);
  return d == 0.0 ? 0.0 : d / std::max(std::abs(p) * abs(reference), floor);
}
inline double scaled_error(const Eigen::VectorXd& derivative, const Eigen::VectorXd& reference,
                           double p, double floor) {
  const double d = std::abs(p) * (derivative - reference).lpNorm<Eigen::Infinity>();
  return d == 0.0 ? 0.0 : d / std::max(std::abs(p) * reference.lpNorm<Eigen::Infinity>(), floor);
}

// Gauss-Hermite nodes and weights for the standard normal (probabilists'), n points, by
// Golub-Welsch: the eigenvalues of the Jacobi matrix and the squares of its eigenvectors' first
// entries. Written here, apart from the framework's quadrature it checks.
inline std::pair<Eigen::VectorXd, Eigen::VectorXd> gauss_hermite(int n) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n, n);
  for (int k = 0; k + 1 < n; ++k) J(k, k + 1) = J(k + 1, k) = std::sqrt(k + 1.0);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(J);
  return {es.eigenvalues(), es.eigenvectors().row(0).transpose().cwiseAbs2()};
}

// The derivative of f (any value with + - and * by a double) at x by the five-point central
// stencil: central differences at h and 2h, Richardson-extrapolated (truncation O(h^4)).
template <class F>
auto five_point(F f, double x, double h) {
  using R = decltype(f(x));
  const R a = f(x + h), b = f(x - h), c = f(x + 2.0 * h), d = f(x - 2.0 * h);
  return R(((a - b) * 8.0 - (c - d)) * (1.0 / (12.0 * h)));
}

// A collar of mass m on a rod that turns about the vertical at the drive speed; a spring
// (stiffness k, free length r0) and a damper c tie it to the axis. Closed form:
// x* = k r0 / (k - m W^2), and m x'' + c x' + (k - m W^2) x = 0 about it.
class Slider final : public ModelPlugin {
 public:
  std::string name() const override { return "slider"; }
  std::string description() const override { return "collar on a spinning rod"; }
  void build(ModelBuilder& b) const override {
    const Value m = b.parameter({"m", "kg", "collar mass", 2.0, 1e-6, 1e6});
    const Value k = b.parameter({"k", "N/m", "spring stiffness", 800.0, 0.0, 1e9});
    const Value c = b.parameter({"c", "N s/m", "damping", 10.0, 0.0, 1e9});
    const Value r0 = b.parameter({"r0", "m", "free length", 0.3, 1e-6, 1e3});
    b.output("x", "m");
    Mechanism<Value>& mech = b.mechanism();
    mech.gravity = Vec3<Value>(0.0, -9.80665, 0.0);
    Body<Value> rod;
    rod.name = "rod";
    rod.joint_axis = Vec3<Value>::UnitY();
    rod.driven = true;
    rod.mass = 5.0;
    rod.inertia = Mat3<Value>::Identity();
    mech.bodies.push_back(rod);
    Body<Value> collar;
    collar.name = "collar";
    collar.parent = 0;
    collar.joint = JointType::prismatic;
    collar.joint_axis = Vec3<Value>::UnitX();
    collar.mass = m;
    collar.inertia = Mat3<Value>::Identity() * 0.01;
    collar.inertia(1, 1) = 0.02;
    mech.bodies.push_back(collar);
    SpringDamper<Value> f;
    f.name = "spring";
    f.body_a = 0;
    f.body_b = 1;
    f.stiffness = k;
    f.damping = c;
    f.free_length = r0;
    mech.forces.push_back(f);
  }
  void initial_coordinates(const ParameterValues& p, std::span<double> q) const override {
    q[0] = p["r0"];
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

// The governor loaded as a real plugin, once per test program.
inline const Model& governor_model() {
  static const Model model(
      PluginRegistry({std::string(SPINVAR_BINARY_DIR) + "/plugins"}).load("governor"));
  return model;
}

// A shipped study, studies/<name>.json, read with the built plugins.
inline Study shipped_study(const std::string& name) {
  static const PluginRegistry reg({std::string(SPINVAR_BINARY_DIR) + "/plugins"});
  const std::filesystem::path file =
      std::filesystem::path(SPINVAR_SOURCE_DIR) / "studies" / (name + ".json");
  const ParametersOf parameters_of = [](const std::string& plugin, const OptionValues& options) {
    return Model(reg.load(plugin), options).parameters();
  };
  return load_study(file, parameters_of);
}

// A study written in the test, not read from a file: `model`'s nominal values, no speeds yet.
inline Study inline_study(const std::string& plugin, const Model& model) {
  Study s;
  s.file = "inline.json";
  s.name = "inline";
  s.plugin = plugin;
  s.parameters = model.parameters().nominal();
  return s;
}

// A normal tolerance of `r` (relative, 3 sigma) on the parameter `name` at `model`'s nominal value.
inline Tolerance relative_tolerance(const Model& model, const std::string& name, double r) {
  Tolerance t;
  t.parameter = model.parameters().index(name);
  t.relative = r;
  t.half_width = r * std::fabs(model.parameters().nominal()[t.parameter]);
  return t;
}

// Every variable toleranced in some case of `study`, once each, in order of first appearance.
inline std::vector<std::size_t> toleranced_variables(const Study& study) {
  std::vector<std::size_t> vars;
  for (const ToleranceCase& c : study.cases)
    for (const Tolerance& t : c.tolerances)
      if (std::find(vars.begin(), vars.end(), t.parameter) == vars.end())
        vars.push_back(t.parameter);
  return vars;
}

// One point of the pipeline from a guess: equilibrium, linearisation, modes.
struct Pipeline {
  Equilibrium eq;
  Linearisation lin;
  ModalResult modal;
};

inline Pipeline run(const Model& model, Workspace& ws, const std::vector<double>& p, double speed,
                    const Eigen::VectorXd& guess) {
  Pipeline r;
  r.eq = solve_equilibrium(model, ws, p, speed, guess);
  r.lin = linearise(r.eq);
  r.modal = modal_analysis(r.lin);
  return r;
}

}  // namespace spinvar::test
