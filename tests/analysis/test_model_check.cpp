// spinvar check's checks: every shipped plugin passes, a deliberately broken one fails with the
// reasons (a parameter without a unit, no stable equilibrium).
#include <catch2/catch.hpp>

#include "spinvar/analysis/model_check.hpp"
#include "spinvar/model/plugin.hpp"

using namespace spinvar;

namespace {
const PluginRegistry& shipped() {
  static const PluginRegistry reg({std::string(SPINVAR_BINARY_DIR) + "/plugins"});
  return reg;
}
}  // namespace

TEST_CASE("model_check: every shipped plugin passes", "[model_check]") {
  struct Case {
    const char* plugin;
    OptionValues options;
    double speed;
  };
  for (const Case& c : {Case{"double_pendulum", {}, 4.0}, Case{"governor", {}, 12.0},
                        Case{"rotating_chain", {{"links", 3}}, 3.0},
                        Case{"rotating_chain", {{"links", 2}, {"pin_springs", 1}}, 3.0}}) {
    INFO(c.plugin);
    const Model model(shipped().load(c.plugin), c.options);
    // Damped pins (the chain with springs) leave the eigenvalues of the general solver, whose
    // differences are good to about 1e-6 for the small damping sensitivities: a looser bound.
    const double tol = c.options.count("pin_springs") ? 1e-5 : 1e-6;
    const ModelCheck r = check_model(model, model.parameters().nominal(), c.speed, tol);
    INFO(r.report());
    CHECK(r.ok);
    CHECK(r.items.size() == 5);
  }
}

TEST_CASE("model_check: a broken plugin fails with the reasons", "[model_check]") {
  const PluginRegistry reg({std::string(SPINVAR_TEST_PLUGIN_DIR)});
  const Model model(reg.load("broken_check"));
  const ModelCheck r = check_model(model, model.parameters().nominal(), 1.0);
  INFO(r.report());
  CHECK_FALSE(r.ok);
  REQUIRE(r.items.size() == 5);
  CHECK_FALSE(r.items[0].passed);
  CHECK_THAT(r.items[0].detail, Catch::Contains("L: no unit"));
  CHECK(r.items[1].passed);        // it assembles
  CHECK(r.items[2].passed);        // and its mass matrix is fine
  CHECK_FALSE(r.items[3].passed);  // but it stands on its head: no stable equilibrium
  CHECK_FALSE(r.items[4].passed);
  CHECK_THAT(r.report(), Catch::Contains("FAIL  parameters") && Catch::Contains("PASS  mass"));
}
