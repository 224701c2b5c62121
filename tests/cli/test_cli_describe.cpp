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
  // The coordinates by their joints' bodies, with units; the outputs are other angles (each
  // arm's from the shaft), listed apart with the units the plugin gives them.
  CHECK_THAT(r.out, Catch::Contains("\ncoordinates: arm1 (rad), arm2 (rad)\noutputs (computed by "
                                    "the plugin from the coordinates): theta1 (rad), theta2 "
                                    "(rad)\n"));
  // The governor's outputs are its coordinates: one list, one name each.
  const Run g = run_spinvar({"describe", "governor"});
  REQUIRE(g.status == 0);
  CHECK_THAT(g.out, Catch::Contains("\ncoordinates (the outputs): pendulum1 (rad), pendulum2 "
                                    "(rad), collar (m)\nclosed-form reference: yes\n"));
  const Run m = run_spinvar({"modal", "governor", "--speed", "12", "--json"});
  REQUIRE(m.status == 0);
  const json::value modal = json::parse(m.out);
  std::vector<std::string> names;
  for (const auto& kv : modal.at("equilibrium").as_object()) names.emplace_back(kv.key());
  CHECK(names == std::vector<std::string>{"pendulum1", "pendulum2", "collar"});

  const Run bad = run_spinvar({"describe", "no_such_plugin"});
  CHECK(bad.status != 0);
  CHECK_THAT(bad.err, Catch::Contains("no_such_plugin"));
  CHECK_THAT(bad.err, Catch::Contains("plugins"));  // the folder searched
  const Run typo = run_spinvar({"describe", "governer"});
  CHECK(typo.status == 2);
  CHECK_THAT(typo.err, Catch::StartsWith("spinvar: error: unknown plugin 'governer' (found: "
                                         "double_pendulum, governor, rotating_chain; searched ") &&
                           Catch::EndsWith("/plugins) (did you mean 'governor'?)\n"));
}
