// spinvar check: the checks for plugin authors pass on the shipped plugins and fail, with
// reasons, on a broken one.
#include "support/cli.hpp"

TEST_CASE("cli: check passes on the shipped plugins and fails, with reasons, on a broken one",
          "[cli_check]") {
  const Run dp_run = run_spinvar({"check", "double_pendulum", "--speed", "4"});
  INFO(dp_run.out << dp_run.err);
  CHECK(dp_run.status == 0);
  CHECK_THAT(dp_run.out,
             Catch::Contains("PASS  mass matrix") && Catch::Contains("all checks passed"));
  const fs::path chain_model = fs::path(SPINVAR_SOURCE_DIR) / "models" / "rotating_chain.json";
  const Run chain = run_spinvar({"check", "rotating_chain", "--model", chain_model.string(),
                                 "--option", "links=4", "--speed", "2"});
  INFO(chain.out << chain.err);
  CHECK(chain.status == 0);
  const Run gov = run_spinvar({"check", "governor", "--speed", "12", "--set", "c=300"});
  CHECK(gov.status == 0);

  ::setenv("SPINVAR_PLUGIN_PATH", SPINVAR_TEST_PLUGIN_DIR, 1);
  const Run broken = run_spinvar({"check", "broken_check"});
  ::unsetenv("SPINVAR_PLUGIN_PATH");
  INFO(broken.out << broken.err);
  CHECK(broken.status == 1);
  CHECK_THAT(broken.out, Catch::Contains("FAIL  parameters") && Catch::Contains("no unit") &&
                             Catch::Contains("FAIL  equilibrium") && Catch::Contains("FAILED"));
  // A bad option is an input error naming it.
  const Run bad = run_spinvar({"describe", "rotating_chain", "--option", "links=99"});
  CHECK(bad.status == 2);
  CHECK_THAT(bad.err, Catch::Contains("links") && Catch::Contains("[1, 64]"));
  const Run desc = run_spinvar({"describe", "rotating_chain", "--option", "links=3"});
  CHECK(desc.status == 0);
  CHECK_THAT(desc.out, Catch::Contains("length_3") && Catch::Contains("options:"));
}
