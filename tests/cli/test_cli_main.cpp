// The command line itself: --help at every level, no command, unknown commands and bad
// options.
#include "support/cli.hpp"

// ---------------------------------------------------------------------------------------------
// help and usage errors

TEST_CASE("cli: --help at the top level and for every command", "[cli_main]") {
  REQUIRE(fs::exists(kProgram));
  for (const std::string flag : {"--help", "-h", "help"}) {
    INFO(flag);
    const Run r = run_spinvar({flag});
    CHECK(r.status == 0);
    CHECK_THAT(r.out, Catch::Contains("usage: spinvar"));
    for (const char* cmd : {"plugins", "describe", "modal", "run"})
      CHECK_THAT(r.out, Catch::Contains(cmd));
  }
  for (const std::string cmd : {"plugins", "describe", "modal", "run"}) {
    for (const std::string flag : {"--help", "-h"}) {
      INFO(cmd << " " << flag);
      const Run r = run_spinvar({cmd, flag});
      CHECK(r.status == 0);
      CHECK_THAT(r.out, Catch::Contains("spinvar " + cmd));
      CHECK_THAT(r.out, Catch::Contains("--help"));
      CHECK(r.err.empty());
    }
  }
  // The per-command help lists the command's options.
  const Run modal = run_spinvar({"modal", "--help"});
  for (const char* opt : {"--speed", "--model", "--set", "--json"})
    CHECK_THAT(modal.out, Catch::Contains(opt));
  const Run run = run_spinvar({"run", "--help"});
  for (const char* opt : {"--out", "--threads", "--no-plots", "--quiet"})
    CHECK_THAT(run.out, Catch::Contains(opt));
}

TEST_CASE("cli: no command, an unknown command and bad options fail", "[cli_main]") {
  {
    const Run r = run_spinvar({});
    CHECK(r.status != 0);
    CHECK_THAT(r.out + r.err, Catch::Contains("usage: spinvar"));
  }
  {
    const Run r = run_spinvar({"frobnicate"});
    CHECK(r.status != 0);
    CHECK_THAT(r.err, Catch::Contains("frobnicate"));
    CHECK_THAT(r.err, Catch::Contains("usage: spinvar"));
  }
  {
    const Run r = run_spinvar({"modal", "double_pendulum", "--speed", "1", "--bogus"});
    CHECK(r.status != 0);
    CHECK_THAT(r.err, Catch::Contains("--bogus"));
    CHECK(r.out.empty());
  }
  {
    const Run r = run_spinvar({"plugins", "--verbose"});
    CHECK(r.status != 0);
    CHECK_THAT(r.err, Catch::Contains("--verbose"));
  }
  {
    const Run r = run_spinvar({"run", "--outdir", "x"});
    CHECK(r.status != 0);
    CHECK_THAT(r.err, Catch::Contains("--outdir"));
  }
  {
    const Run r = run_spinvar({"modal", "double_pendulum"});  // --speed is required
    CHECK(r.status != 0);
    CHECK_THAT(r.err, Catch::Contains("speed"));
  }
  {
    const Run r = run_spinvar({"modal", "double_pendulum", "--speed", "fast"});
    CHECK(r.status != 0);
    CHECK_THAT(r.err, Catch::Contains("fast"));
  }
  {
    const Run r = run_spinvar({"describe"});  // the plugin is required
    CHECK(r.status != 0);
    CHECK_THAT(r.err, Catch::Contains("plugin"));
  }
  {
    const Run r = run_spinvar({"run"});  // the study is required
    CHECK(r.status != 0);
    CHECK_THAT(r.err, Catch::Contains("study"));
  }
}
