// spinvar plugins: the plugin path and the registry's report of broken plugins.
#include "support/cli.hpp"

// ---------------------------------------------------------------------------------------------
// plugins and describe

TEST_CASE("cli: plugins lists double_pendulum", "[cli_plugins]") {
  const Run r = run_spinvar({"plugins"});
  REQUIRE(r.status == 0);
  CHECK_THAT(r.out, Catch::Contains("double_pendulum"));
  CHECK_THAT(r.out, Catch::Contains("double_pendulum.so"));
  CHECK_THAT(r.out, Catch::Contains("Rotating double pendulum"));
}

TEST_CASE("cli: SPINVAR_PLUGIN_PATH is searched by the program", "[cli_plugins]") {
  // An empty folder first on the path changes nothing; a missing plugin names the folder.
  const Scratch s;
  std::ostringstream cmd;
  cmd << "SPINVAR_PLUGIN_PATH=" << quote(s.dir().string()) << ' ' << quote(kProgram.string())
      << " describe nope >/dev/null 2>" << quote((s.dir() / "err.txt").string());
  const int raw = std::system(cmd.str().c_str());
  REQUIRE(WIFEXITED(raw));
  CHECK(WEXITSTATUS(raw) != 0);
  const std::string err = read_file(s.dir() / "err.txt");
  CHECK_THAT(err, Catch::Contains("nope"));
  CHECK_THAT(err, Catch::Contains(s.dir().string()));
}

TEST_CASE("cli: plugins lists the good plugins and names the broken ones", "[cli_plugins]") {
  ::setenv("SPINVAR_PLUGIN_PATH", SPINVAR_TEST_PLUGIN_DIR, 1);
  const Run r = run_spinvar({"plugins"});
  ::unsetenv("SPINVAR_PLUGIN_PATH");
  CHECK(r.status == 1);
  CHECK_THAT(r.out, Catch::Contains("double_pendulum") && Catch::Contains("broken_check"));
  CHECK_THAT(r.err, Catch::Contains("bad_plugin_1.so") && Catch::Contains("bad_plugin_2.so"));
}

TEST_CASE("cli: plugins names a plugin whose file name and name() differ", "[cli_plugins]") {
  const Scratch s;
  fs::copy_file(fs::path(SPINVAR_BINARY_DIR) / "plugins" / "double_pendulum.so",
                s.dir() / "renamed.so");
  const Run r = run_spinvar({"plugins"}, "SPINVAR_PLUGIN_PATH=" + quote(s.dir().string()));
  CHECK(r.status == 1);
  CHECK_THAT(r.out, Catch::Contains("renamed"));  // listed, and
  CHECK_THAT(r.err, Catch::Contains("renamed.so") && Catch::Contains("named 'renamed'") &&
                        Catch::Contains("calls itself 'double_pendulum'"));
}
