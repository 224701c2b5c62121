// The public gradient check: passes on the real plugins, reports the worst entry when it fails.
#include <catch2/catch.hpp>

#include "spinvar/analysis/gradient_check.hpp"
#include "support/support.hpp"

using namespace spinvar;
using namespace spinvar::test;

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

// A plugin can no longer build its double and autodiff mechanisms differently (it describes one
// symbolic mechanism, replayed for every scalar), so the check's failure path is exercised with a
// tolerance no difference quotient can meet.
TEST_CASE("gradient check reports a failure with the worst entry", "[gradient_check]") {
  const GradientCheck g =
      check_gradients(slider_model(), slider_model().parameters().nominal(), 8.0, 1e-15);
  CHECK(g.status == Status::ok);
  CHECK_FALSE(g.ok);
  CHECK(g.max_error > 1e-15);
  CHECK(!g.worst.empty());
}
