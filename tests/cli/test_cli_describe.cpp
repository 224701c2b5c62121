// spinvar describe: a plugin's parameters, units and options.
#include "support/cli.hpp"

TEST_CASE("cli: describe lists the parameters with units", "[cli_describe]") {
  const Run r = run_spinvar({"describe", "double_pendulum"});
  REQUIRE(r.status == 0);
  std::istringstream in(r.out);
  std::string line;
  std::set<std::string> seen;
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"m1", "kg"}, {"m2", "kg"}, {"L1", "m"}, {"L2", "m"}, {"g", "m/s^2"}};
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string name, unit, nominal;
    ls >> name >> unit >> nominal;
    for (const auto& [n, u] : expected)
      if (name == n) {
        INFO(line);
        CHECK(unit == u);
        seen.insert(n);
        // Design variables are marked, g is not one.
        CHECK_THAT(line, Catch::Contains(n == "g" ? " no " : " yes "));
      }
  }
  CHECK(seen.size() == expected.size());
  CHECK_THAT(r.out, Catch::Contains("theta1"));
  CHECK_THAT(r.out, Catch::Contains("theta2"));

  const Run bad = run_spinvar({"describe", "no_such_plugin"});
  CHECK(bad.status != 0);
  CHECK_THAT(bad.err, Catch::Contains("no_such_plugin"));
  CHECK_THAT(bad.err, Catch::Contains("plugins"));  // the folder searched
}
