// The public gradient check: passes on the real plugins, catches a plugin whose autodiff build
// disagrees with its double build.
#include <catch2/catch.hpp>

#include "spinvar/gradient_check.hpp"
#include "support.hpp"

using namespace spinvar;
using namespace spinvar::test;

namespace {
// The slider, but its stiffness goes through a double on the way (value_of), which drops its
// derivative: the kind of slip the check exists to catch.
class InconsistentSlider final : public MechanismPlugin<InconsistentSlider> {
 public:
  std::string name() const override { return "inconsistent"; }
  std::string description() const override { return "broken on purpose"; }
  std::vector<Parameter> parameters() const override { return Slider().parameters(); }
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
    std::vector<S> copy(p.begin(), p.end());
    copy[1] = S(value_of(p[1]));
    Slider().make<S>(std::span<const S>(copy), m);
  }
};
}  // namespace

TEST_CASE("gradient check passes on the double pendulum and the slider", "[gradient_check]") {
  const Model& dp = pendulum_model();
  for (double w : {1.0, 4.0}) {
    const GradientCheck g = check_gradients(dp, dp.parameters().nominal(), w);
    INFO(g.report);
    CHECK(g.status == Status::ok);
    CHECK(g.ok);
    CHECK(g.max_error < 1e-6);
  }
  const GradientCheck g =
      check_gradients(slider_model(), slider_model().parameters().nominal(), 8.0);
  CHECK(g.ok);
}

TEST_CASE("gradient check flags a plugin whose autodiff build differs", "[gradient_check]") {
  const Model broken(std::make_shared<InconsistentSlider>());
  const GradientCheck g = check_gradients(broken, broken.parameters().nominal(), 8.0);
  CHECK(g.status == Status::ok);
  CHECK_FALSE(g.ok);
  CHECK(g.max_error > 1e-4);
  CHECK(!g.worst.empty());
}
