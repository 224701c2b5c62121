// The public gradient check: passes on the real plugins, reports the worst entry when it fails.
#include <catch2/catch.hpp>
#include <string>

#include "spinvar/analysis/gradient_check.hpp"
#include "spinvar/model/plugin.hpp"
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

// A correct plugin with a small inertia (the Cardan rod's cross, J_x): the difference's step is
// the parameter's own, lengthened until the difference rises above the pipeline's precision, so
// the check passes where a fixed relative step of 1e-6 failed it by 1/J_x.
TEST_CASE("gradient check passes a correct plugin with a small inertia", "[gradient_check]") {
  const Model model(PluginRegistry({SPINVAR_TEST_PLUGIN_DIR}).load("cardan_rod"));
  for (double jx : {1e-3, 1e-4})
    for (double w : {1.0, 2.0, 3.0, 5.0}) {
      std::vector<double> p = model.parameters().nominal();
      p[model.parameters().index("J_x")] = jx;
      const GradientCheck g = check_gradients(model, p, w);
      INFO("J_x " << jx << " speed " << w << ": " << g.worst);
      CHECK(g.status == Status::ok);
      CHECK(g.ok);
      // What the differences can confirm: to 1e-6 at the shipped inertia, less at a tenth of it.
      CHECK(g.max_error < (jx < 1e-3 ? 1e-4 : 1e-6));
    }
}

// A plugin describes one symbolic mechanism, replayed for every scalar, so its derivatives are
// exact wherever they exist; what the check must catch is a derivative the differences
// contradict, here one beside a kink a tenth of a step from the nominal. The check fails, naming
// the entry, both values, the step and the difference's estimated error.
TEST_CASE("gradient check fails a derivative the differences contradict", "[gradient_check]") {
  const Model model(PluginRegistry({SPINVAR_TEST_PLUGIN_DIR}).load("kinked_pendulum"));
  std::vector<double> p = model.parameters().nominal();
  const GradientCheck g = check_gradients(model, p, 1.0);
  CHECK(g.status == Status::ok);
  CHECK_FALSE(g.ok);
  CHECK(g.worst.find("dfrequency/de:") != std::string::npos);
  CHECK(g.worst.find("autodiff") != std::string::npos);
  CHECK(g.worst.find("vs difference") != std::string::npos);
  CHECK(g.worst.find("estimated error") != std::string::npos);
  CHECK(g.worst_relative > 1.0);
  // Away from the kink the same plugin passes.
  p[model.parameters().index("e")] = 1.5;
  CHECK(check_gradients(model, p, 1.0).ok);
}
