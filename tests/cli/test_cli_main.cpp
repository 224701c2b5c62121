// The command line itself: --help at every level, no command, unknown commands and bad
// options.
#include "spinvar/model/model.hpp"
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
  // Every kind a study may be, each with what it does.
  CHECK_THAT(run.out, Catch::Contains("study kinds (the study's \"kind\"; without one, a sweep):\n"
                                      "  sweep     the frequencies' mean and spread") &&
                          Catch::Contains("\n  optimise  nominal values") &&
                          Catch::Contains("\n  allocate  relative tolerances") &&
                          Catch::Contains("\n  accuracy  each method's error"));
  // Defaults as written, not as 17 digits.
  const Run check = run_spinvar({"check", "--help"});
  CHECK_THAT(check.out,
             Catch::Contains("--tolerance arg (=1e-06)") && Catch::Contains("--speed arg (=1)"));
  CHECK_THAT(check.out, !Catch::Contains("9.9999"));
}

TEST_CASE("cli: --version names the version, the plugin API version and the build type",
          "[cli_main]") {
  // The version as the top CMakeLists.txt declares it, the build type as this build's cache has
  // it.
  auto after = [](const std::string& text, const std::string& key, const std::string& end) {
    const std::size_t at = text.find(key);
    REQUIRE(at != std::string::npos);
    const std::size_t from = at + key.size();
    return text.substr(from, text.find_first_of(end, from) - from);
  };
  const std::string version = after(read_file(fs::path(SPINVAR_SOURCE_DIR) / "CMakeLists.txt"),
                                    "project(spinvar VERSION ", " )");
  const std::string build_type = after(read_file(fs::path(SPINVAR_BINARY_DIR) / "CMakeCache.txt"),
                                       "CMAKE_BUILD_TYPE:STRING=", "\n");
  const Run r = run_spinvar({"--version"});
  CHECK(r.status == 0);
  CHECK(r.err.empty());
  CHECK(r.out == "spinvar " + version + "\nplugin API version " +
                     std::to_string(spinvar::kPluginApiVersion) + "\nbuild type " + build_type +
                     "\n");
  CHECK(run_spinvar({"-V"}).out == r.out);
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
