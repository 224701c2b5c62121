// The plugin API: the symbolic build phase (parameters by name, options, the tape replayed for
// double and autodiff), and every bad mechanism refused with the body or element named.
#include <catch2/catch.hpp>
#include <functional>
#include <memory>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/kernel/assembly.hpp"
#include "spinvar/kernel/dynamics.hpp"
#include "spinvar/kernel/tangent.hpp"
#include "spinvar/model/model.hpp"
#include "spinvar/model/plugin_api.hpp"
#include "support/support.hpp"

using namespace spinvar;

namespace {

// A pendulum of one arm with a tweakable mechanism, to break one thing at a time.
class Tweak final : public ModelPlugin {
 public:
  explicit Tweak(std::function<void(ModelBuilder&, Mechanism<Value>&)> f) : f_(std::move(f)) {}
  std::string name() const override { return "tweak"; }
  std::string description() const override { return "one arm, one change"; }
  void build(ModelBuilder& b) const override {
    const Value L = b.parameter({"L", "m", "arm length", 1.0, 1e-3, 10.0});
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
    arm.mass = 2.0;
    arm.com = Vec3<Value>(0.0, -L, 0.0);
    arm.inertia = Mat3<Value>::Identity() * 0.01;
    m.bodies.push_back(arm);
    f_(b, m);
  }

 private:
  std::function<void(ModelBuilder&, Mechanism<Value>&)> f_;
};

std::string build_error(std::function<void(ModelBuilder&, Mechanism<Value>&)> f) {
  try {
    const Model m = assembled_model(std::make_shared<Tweak>(std::move(f)));
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  FAIL("the model was accepted");
  return {};
}

}  // namespace

TEST_CASE("model: a symbolic value folds constants and replays for every scalar", "[model]") {
  Tape tape;
  Value p0, p1, e;
  {
    TapeRecording rec(tape);
    p0 = Value::node(tape.push({Op::parameter, 0, -1, 0.0}));
    p1 = Value::node(tape.push({Op::parameter, 1, -1, 0.0}));
    const Value two = Value(1.0) + 1.0;  // folded: no node
    CHECK(two.is_constant());
    CHECK(two.constant() == 2.0);
    CHECK((p0 * 1.0).index() == p0.index());  // identities add nothing
    CHECK((p0 * 0.0).is_constant());
    e = sqrt(p0 * p1 + two) / cos(p1) - exp(log(p0)) + sin(-p1);
  }
  CHECK_THROWS_AS(p0 + p1, std::logic_error);  // no tape outside the build phase
  const double a = 1.7, b = 0.3;
  const double expect = std::sqrt(a * b + 2.0) / std::cos(b) - a + std::sin(-b);
  std::vector<double> out;
  const std::vector<double> pv{a, b};
  replay(tape, std::span<const double>(pv), out, [](double x) { return x; });
  CHECK(std::abs(out[static_cast<std::size_t>(e.index())] - expect) < 1e-15);
  // Forward derivatives by replaying in AD1 against the hand derivative in a.
  std::vector<AD1> pa{AD1(a, 2, 0), AD1(b, 2, 1)}, oa;
  replay(tape, std::span<const AD1>(pa), oa, [](double x) { return AD1(x, Derivatives::Zero(2)); });
  const double dda = 0.5 * b / std::sqrt(a * b + 2.0) / std::cos(b) - 1.0;
  CHECK(std::abs(oa[static_cast<std::size_t>(e.index())].derivatives()(0) - dda) < 1e-14);
}

TEST_CASE("model: parameters are read by name, unknown names are errors", "[model]") {
  const Model& dp = spinvar::test::pendulum_model();
  const std::vector<double> p = dp.parameters().nominal();
  const ParameterValues v = dp.values(p);
  CHECK(v["L2"] == 1.0);
  CHECK(v["g"] == 9.80665);
  CHECK_THROWS_WITH(v["L3"], Catch::Contains("L3") && Catch::Contains("L1"));
  // In the build phase: a parameter used before it is declared, or declared twice.
  CHECK_THAT(build_error([](ModelBuilder& b, Mechanism<Value>&) { (void)b.parameter("K"); }),
             Catch::Contains("'K'") && Catch::Contains("before it is declared"));
  CHECK_THAT(build_error([](ModelBuilder& b, Mechanism<Value>&) {
               (void)b.parameter({"L", "m", "again", 1.0, 0.0, 2.0});
             }),
             Catch::Contains("'L'") && Catch::Contains("twice"));
  CHECK_THAT(build_error([](ModelBuilder& b, Mechanism<Value>&) {
               (void)b.parameter({"k", "N/m", "nominal outside", 5.0, 0.0, 2.0});
             }),
             Catch::Contains("'k'") && Catch::Contains("inside"));
  CHECK_THAT(build_error([](ModelBuilder& b, Mechanism<Value>&) { (void)b.option("links"); }),
             Catch::Contains("links") && Catch::Contains("not declared"));
}

TEST_CASE("model: bad mechanisms are refused, naming the body or element", "[model]") {
  // Gravity not along the driven axis.
  CHECK_THAT(build_error([](ModelBuilder&, Mechanism<Value>& m) {
               m.gravity = Vec3<Value>(1.0, -9.8, 0.0);
             }),
             Catch::Contains("gravity") && Catch::Contains("'shaft'") && Catch::Contains("axis"));
  // The driven joint not the root's.
  CHECK_THAT(build_error([](ModelBuilder&, Mechanism<Value>& m) {
               m.bodies[0].driven = false;
               m.bodies[1].driven = true;
             }),
             Catch::Contains("'shaft'") && Catch::Contains("ground"));
  CHECK_THAT(build_error([](ModelBuilder&, Mechanism<Value>& m) {
               Body<Value> extra = m.bodies[1];
               extra.name = "loose";
               extra.parent = kGround;
               m.bodies.push_back(extra);
             }),
             Catch::Contains("'loose'") && Catch::Contains("ground"));
  // Zero or negative mass, negative or impossible inertia.
  CHECK_THAT(build_error([](ModelBuilder&, Mechanism<Value>& m) { m.bodies[1].mass = 0.0; }),
             Catch::Contains("'arm'") && Catch::Contains("mass"));
  CHECK_THAT(
      build_error([](ModelBuilder&, Mechanism<Value>& m) { m.bodies[1].inertia(2, 2) = -0.01; }),
      Catch::Contains("'arm'") && Catch::Contains("positive semi-definite"));
  CHECK_THAT(build_error([](ModelBuilder&, Mechanism<Value>& m) {
               m.bodies[1].inertia(2, 2) = 1.0;  // 1 > 0.01 + 0.01
             }),
             Catch::Contains("'arm'") && Catch::Contains("physically possible"));
  // A spring of zero length: both ends on the pin.
  CHECK_THAT(build_error([](ModelBuilder&, Mechanism<Value>& m) {
               SpringDamper<Value> s;
               s.name = "pin_spring";
               s.body_a = 0;
               s.body_b = 1;
               s.stiffness = 10.0;
               m.forces.push_back(s);
             }),
             Catch::Contains("'pin_spring'") && Catch::Contains("zero length"));
  // An unreachable closed loop: the arm's end tied to a point 5 m away by a 1 m link.
  CHECK_THAT(build_error([](ModelBuilder&, Mechanism<Value>& m) {
               m.bodies[1].joint_axis = Vec3<Value>::UnitZ();
               CutJoint<Value> c;
               c.name = "too_short";
               c.body_a = 1;
               c.point_a = Vec3<Value>(0.0, -1.0, 0.0);
               c.body_b = 0;
               c.point_b = Vec3<Value>(5.0, 0.0, 0.0);
               c.length = 1.0;
               m.cut_joints.push_back(c);
               Body<Value> second = m.bodies[1];
               second.name = "arm2";
               second.parent = 1;
               m.bodies.push_back(second);
             }),
             Catch::Contains("'too_short'") && Catch::Contains("cannot be assembled"));
  // Joint springs on a joint without a coordinate.
  CHECK_THAT(build_error([](ModelBuilder&, Mechanism<Value>& m) {
               JointSpring<Value> j;
               j.name = "on_the_drive";
               j.body = 0;
               j.stiffness = 1.0;
               m.joint_springs.push_back(j);
             }),
             Catch::Contains("'on_the_drive'") && Catch::Contains("no free joint coordinate"));
}

TEST_CASE("model: torsional and linear joint springs against closed forms", "[model]") {
  // Torsional: an arm (point mass m at L plus isotropic J) on a pin about z with stiffness k
  // and damper c. At rest, linearised: (m L^2 + J) x'' + c x' + (m g L + k) x = 0; the spring's
  // free angle a0 shifts the static pose to m g L sin x = k (a0 - x).
  const double m = 2.0, L = 1.0, J = 0.01, k = 7.0, c = 0.3, a0 = 0.2, g = 9.80665;
  const Model model(std::make_shared<Tweak>([&](ModelBuilder& b, Mechanism<Value>& mech) {
    const Value kk = b.parameter({"k", "N m/rad", "pin stiffness", k, 0.0, 100.0});
    const Value cc = b.parameter({"c", "N m s/rad", "pin damping", c, 0.0, 100.0});
    const Value aa = b.parameter({"a0", "rad", "free angle", a0, -1.0, 1.0});
    mech.bodies[1].joint_axis = Vec3<Value>::UnitZ();
    JointSpring<Value> j;
    j.name = "pin";
    j.body = 1;
    j.stiffness = kk;
    j.damping = cc;
    j.free_position = aa;
    mech.joint_springs.push_back(j);
  }));
  Workspace ws;
  const std::vector<double> p = model.parameters().nominal();
  Tangent t;
  const Eigen::VectorXd q0 = Eigen::VectorXd::Zero(1);
  evaluate_tangent(model, ws, p, 0.0, q0, Eigen::VectorXd(), true, t);
  CHECK(std::abs(t.F(0) - k * a0) < 1e-12);  // at x = 0: only the spring's preload
  CHECK(std::abs(t.K(0, 0) - (m * g * L + k)) < 1e-10);
  CHECK(std::abs(t.C(0, 0) - c) < 1e-14);
  CHECK(std::abs(t.M(0, 0) - (m * L * L + J)) < 1e-12);
  // The static pose: the root of m g L sin x = k (a0 - x) in (0, a0), by bisection.
  double lo = 0.0, hi = a0;
  for (int i = 0; i < 200 && hi - lo > 1e-16; ++i) {
    const double mid = 0.5 * (lo + hi);
    (m * g * L * std::sin(mid) < k * (a0 - mid) ? lo : hi) = mid;
  }
  const Equilibrium e = solve_equilibrium(model, ws, p, 0.0, q0);
  REQUIRE(e.status == Status::ok);
  CHECK(std::abs(e.q(0) - 0.5 * (lo + hi)) <= 1e-12);
  // Linear, on a prismatic joint: the slider of support.hpp with its point spring replaced.
  const Model slide(std::make_shared<Tweak>([&](ModelBuilder& b, Mechanism<Value>& mech) {
    const Value kk = b.parameter({"k", "N/m", "stiffness", 500.0, 0.0, 1e4});
    const Value x0 = b.parameter({"x0", "m", "free length", 0.1, 0.0, 1.0});
    mech.bodies[1].joint = JointType::prismatic;
    mech.bodies[1].joint_axis = Vec3<Value>::UnitX();
    mech.bodies[1].com = Vec3<Value>::Zero();
    JointSpring<Value> j;
    j.name = "slide_spring";
    j.body = 1;
    j.stiffness = kk;
    j.free_position = x0;
    mech.joint_springs.push_back(j);
  }));
  const std::vector<double> ps = slide.parameters().nominal();
  const double W = 5.0;
  const Eigen::VectorXd x = Eigen::VectorXd::Constant(1, 0.04);
  evaluate_tangent(slide, ws, ps, W, x, Eigen::VectorXd(), true, t);
  // Force on the collar: -k (x - x0) + m W^2 x; stiffness k - m W^2.
  CHECK(std::abs(t.F(0) - (-500.0 * (0.04 - 0.1) + m * W * W * 0.04)) < 1e-10);
  CHECK(std::abs(t.K(0, 0) - (500.0 - m * W * W)) < 1e-10);
}
