// spinvar modal: the JSON and text output against the independent closed form, bad input, and
// what each status allows.
#include "support/cli.hpp"

// ---------------------------------------------------------------------------------------------
// modal

TEST_CASE("cli: modal --json agrees with the closed form", "[cli_modal]") {
  SECTION("deflected branch at 5 rad/s") {
    const Run r = run_spinvar({"modal", "double_pendulum", "--speed", "5", "--json"});
    REQUIRE(r.status == 0);
    check_modal_json(r.out, dp::Params{}, 5.0);
  }
  SECTION("vertical pose below the critical speed") {
    REQUIRE(dp::critical_speed(dp::Params{}) > 2.0);
    const Run r = run_spinvar({"modal", "double_pendulum", "--speed", "2", "--json"});
    REQUIRE(r.status == 0);
    check_modal_json(r.out, dp::Params{}, 2.0);
  }
  SECTION("--set L1=1.2") {
    const Run r =
        run_spinvar({"modal", "double_pendulum", "--speed", "5", "--set", "L1=1.2", "--json"});
    REQUIRE(r.status == 0);
    dp::Params p;
    p.L1 = 1.2;
    check_modal_json(r.out, p, 5.0);
    // And it is a different answer from the nominal one.
    const dp::Point nominal = dp::solve(dp::Params{}, 5.0);
    CHECK(std::abs(json::parse(r.out).at("equilibrium").at("theta1").to_number<double>() -
                   nominal.theta1) > 1e-3);
  }
  SECTION("several --set, g included (not a design variable)") {
    const Run r = run_spinvar({"modal", "double_pendulum", "--speed", "5", "--set", "m2=2", "--set",
                               "L2=0.7", "--set", "g=9.5", "--json"});
    REQUIRE(r.status == 0);
    dp::Params p;
    p.m2 = 2.0;
    p.L2 = 0.7;
    p.g = 9.5;
    check_modal_json(r.out, p, 5.0);
  }
  SECTION("--model FILE, and --set on top of it") {
    const Scratch s;
    const fs::path model = s.write("design.json",
                                   R"({"plugin": "double_pendulum", "description": "test design",
            "parameters": {"m1": 2.0, "m2": 4.0, "L1": 0.8, "L2": 1.3, "g": 9.81}})");
    const dp::Params p{2.0, 4.0, 0.8, 1.3, 9.81};
    const Run r = run_spinvar(
        {"modal", "double_pendulum", "--speed", "5", "--model", model.string(), "--json"});
    REQUIRE(r.status == 0);
    check_modal_json(r.out, p, 5.0);

    const Run r2 = run_spinvar({"modal", "double_pendulum", "--speed", "5", "--model",
                                model.string(), "--set", "L1=1.1", "--json"});
    REQUIRE(r2.status == 0);
    dp::Params p2 = p;
    p2.L1 = 1.1;
    check_modal_json(r2.out, p2, 5.0);

    // The repository's model file is the nominal design.
    const Run r3 = run_spinvar(
        {"modal", "double_pendulum", "--speed", "5", "--model", kModelFile.string(), "--json"});
    REQUIRE(r3.status == 0);
    check_modal_json(r3.out, dp::Params{}, 5.0);
  }
}

TEST_CASE("cli: modal text output", "[cli_modal]") {
  const Run r = run_spinvar({"modal", "double_pendulum", "--speed", "5"});
  REQUIRE(r.status == 0);
  // Seven significant digits and a unit on every value the model knows the unit of: the joint
  // angles in rad; the outputs (absolute angles) in the units the plugin declares.
  CHECK_THAT(r.out, Catch::Contains("equilibrium (stable): arm1 = 1.246321 rad, arm2 = "
                                    "0.08335554 rad\noutputs: theta1 = 1.246321 rad, theta2 = "
                                    "1.329676 rad\n"));
  CHECK_THAT(r.out, Catch::Contains("mode 1 [ok]: lambda = 0 + 4.782246i 1/s, damped frequency "
                                    "4.782246 rad/s, natural frequency 4.782246 rad/s, damping "
                                    "ratio 0\n"));
  CHECK_THAT(r.out, Catch::Contains("mode 2 [ok]: lambda = 0 + 13.81799i 1/s, damped frequency "
                                    "13.81799 rad/s, natural frequency 13.81799 rad/s, damping "
                                    "ratio 0\n"));
  // The digits written above are the closed form's, rounded.
  const dp::Point cf = dp::solve(dp::Params{}, 5.0);
  CHECK(std::abs(cf.theta1 - 1.246321) < 5e-7);
  CHECK(std::abs(cf.theta2 - 1.329676) < 5e-7);
  CHECK(std::abs(cf.omega(0) - 4.782246) < 5e-7);
  CHECK(std::abs(cf.omega(1) - 13.81799) < 5e-5);
  // Sensitivities per unit of each variable, said so.
  CHECK_THAT(r.out, Catch::Contains("d frequency / d variable: m1 "));
  CHECK_THAT(r.out, Catch::Contains(" rad/s per kg, m2 "));
  CHECK_THAT(r.out, Catch::Contains(" rad/s per m"));
  const Run j = run_spinvar({"modal", "double_pendulum", "--speed", "5", "--json"});
  REQUIRE(j.status == 0);
  const json::object o = json::parse(j.out).as_object();
  const json::object& units = o.at("sensitivity_units").as_object();
  CHECK(units.at("sensitivity").as_string() == "rad/s per unit of the variable");
  CHECK(units.at("variables").as_object().at("L1").as_string() == "m");
  CHECK(units.at("variables").as_object().at("m2").as_string() == "kg");
  // A zero is printed 0: at rest the governor's frequency does not depend on every variable.
  for (const char* fmt : {"text", "json"}) {
    INFO(fmt);
    std::vector<std::string> args{"modal", "governor", "--speed", "0"};
    if (std::string(fmt) == "json") args.push_back("--json");
    const Run g = run_spinvar(args);
    REQUIRE(g.status == 0);
    CHECK_THAT(g.out, !Catch::Contains(" -0 ") && !Catch::Contains(":-0,") &&
                          !Catch::Contains(":-0}") && !Catch::Contains(" -0,"));
  }
  // The usage line lists every option the command takes.
  const Run h = run_spinvar({"modal", "--help"});
  CHECK_THAT(h.out, Catch::Contains("[--option NAME=N]...") && Catch::Contains("--set") &&
                        Catch::Contains("[--digits N]"));
}

TEST_CASE("cli: modal --digits, and rounding noise shown as 0", "[cli_modal]") {
  const Run three = run_spinvar({"modal", "double_pendulum", "--speed", "5", "--digits", "3"});
  REQUIRE(three.status == 0);
  CHECK_THAT(three.out, Catch::Contains("arm1 = 1.25 rad, arm2 = 0.0834 rad\n"));
  CHECK_THAT(three.out, Catch::Contains("damped frequency 4.78 rad/s"));
  // 17 digits give the double back, bit for bit.
  const Run all = run_spinvar({"modal", "double_pendulum", "--speed", "5", "--digits", "17"});
  const Run j = run_spinvar({"modal", "double_pendulum", "--speed", "5", "--json"});
  REQUIRE(all.status == 0);
  REQUIRE(j.status == 0);
  const std::string from = "mode 1 [ok]: lambda = 0 + ";
  const std::size_t at = all.out.find(from);
  REQUIRE(at != std::string::npos);
  const double printed = std::stod(all.out.substr(at + from.size()));
  CHECK(printed == num(json::parse(j.out).at("modes").as_array()[0].at("frequency")));
  for (const std::string bad : {"0", "18", "-3"}) {
    INFO("--digits " << bad);
    const Run r = run_spinvar({"modal", "double_pendulum", "--speed", "5", "--digits", bad});
    CHECK(r.status == 2);
    CHECK(r.out.empty());
    CHECK(r.err == "spinvar: error: --digits: expected an integer from 1 to 17, got " + bad + "\n");
  }
  // The governor's frequency at 10 rad/s does not depend on the hinge height (the whole
  // mechanism moves with it): its sensitivity is rounding noise, 1e-15 beside the others.
  const Run g = run_spinvar({"modal", "governor", "--speed", "10"});
  REQUIRE(g.status == 0);
  CHECK_THAT(g.out, Catch::Contains("collar_mass 1.356335 rad/s per kg, hinge_height 0 rad/s per "
                                    "m\n"));
  CHECK_THAT(g.out, Catch::Contains("equilibrium (stable): pendulum1 = 0.7326338 rad, pendulum2 = "
                                    "0.7326338 rad, collar = 0.04533378 m\n"));
  CHECK_THAT(g.out, Catch::Contains("mode 1 [ok]: lambda = -5.841563 + 1.889714i 1/s, damped "
                                    "frequency 1.889714 rad/s, natural frequency 6.139616 rad/s, "
                                    "damping ratio 0.9514542\n"));
  // The natural frequency is |lambda| and the damping ratio -Re(lambda) / |lambda|.
  CHECK(std::abs(std::hypot(5.841563, 1.889714) - 6.139616) < 1e-6);
  CHECK(std::abs(5.841563 / 6.139616 - 0.9514542) < 1e-6);
}

TEST_CASE("cli: modal rejects bad parameters and speeds", "[cli_modal]") {
  struct Bad {
    std::vector<std::string> extra;
    std::vector<std::string> mentions;
  };
  const std::vector<Bad> cases = {
      {{"--set", "L1=-1"}, {"L1", "-1"}},   {{"--set", "L1=0"}, {"L1"}},
      {{"--set", "m1=0"}, {"m1"}},          {{"--set", "nope=1"}, {"nope"}},
      {{"--set", "L1=abc"}, {"L1", "abc"}}, {{"--set", "L1=1.2x"}, {"L1", "1.2x"}},
      {{"--set", "L1="}, {"L1"}},           {{"--set", "L1"}, {"L1", "NAME=VALUE"}},
      {{"--set", "=1"}, {"NAME=VALUE"}},    {{"--set", "L1=nan"}, {"L1"}},
      {{"--set", "L1=1e400"}, {"L1"}},
  };
  for (const Bad& b : cases) {
    std::vector<std::string> args = {"modal", "double_pendulum", "--speed", "5", "--json"};
    args.insert(args.end(), b.extra.begin(), b.extra.end());
    INFO(b.extra.back());
    const Run r = run_spinvar(args);
    CHECK(r.status != 0);
    CHECK(r.out.empty());
    for (const auto& m : b.mentions) CHECK_THAT(r.err, Catch::Contains(m));
  }
  for (const std::string speed : {"-1", "nan", "inf", "-0.5"}) {
    INFO("--speed " << speed);
    const Run r = run_spinvar({"modal", "double_pendulum", "--speed", speed, "--json"});
    CHECK(r.status != 0);
    CHECK(r.out.empty());
    CHECK_THAT(r.err, Catch::Contains("--speed"));
  }
  {
    const Run r = run_spinvar({"modal", "no_such_plugin", "--speed", "5"});
    CHECK(r.status != 0);
    CHECK_THAT(r.err, Catch::Contains("no_such_plugin"));
  }
  {
    const Scratch s;
    const fs::path bad =
        s.write("bad.json", R"({"plugin": "double_pendulum", "parameters": {"m1": 0}})");
    const Run r =
        run_spinvar({"modal", "double_pendulum", "--speed", "5", "--model", bad.string()});
    CHECK(r.status != 0);
    CHECK_THAT(r.err, Catch::Contains(bad.string()));
    CHECK_THAT(r.err, Catch::Contains("parameters.m1"));

    const fs::path other = s.write("other.json", R"({"plugin": "elsewhere", "parameters": {}})");
    const Run r2 =
        run_spinvar({"modal", "double_pendulum", "--speed", "5", "--model", other.string()});
    CHECK(r2.status != 0);
    CHECK_THAT(r2.err, Catch::Contains(other.string()));
    CHECK_THAT(r2.err, Catch::Contains("plugin"));

    const Run r3 = run_spinvar({"modal", "double_pendulum", "--speed", "5", "--model",
                                (s.dir() / "missing.json").string()});
    CHECK(r3.status != 0);
    CHECK_THAT(r3.err, Catch::Contains("missing.json"));
  }
}

namespace spinvar::test {
namespace {

TEST_CASE("cli: modal prints only what each status allows", "[cli_modal]") {
  // Overdamped: real roots, no damped frequency, no frequency sensitivities.
  const Run od = run_spinvar({"modal", "governor", "--speed", "12", "--set", "c=5000"});
  REQUIRE(od.status == 0);
  CHECK_THAT(od.out, Catch::Contains("[overdamped]: real roots"));
  CHECK_THAT(od.out, !Catch::Contains("d frequency / d"));
  const Run odj = run_spinvar({"modal", "governor", "--speed", "12", "--set", "c=5000", "--json"});
  const json::object o = json::parse(odj.out).as_object();
  const json::object& m = o.at("modes").as_array()[0].as_object();
  CHECK(m.at("frequency").is_null());
  CHECK(m.at("sensitivity").is_null());
  CHECK(m.at("eigenvalues").as_array().size() == 2);
  // No equilibrium (links too short to reach the collar): no equilibrium values, no modes.
  const Run ne = run_spinvar({"modal", "governor", "--speed", "5", "--set", "link_length=0.01"});
  CHECK(ne.status == 3);
  CHECK_THAT(ne.out, Catch::Contains("no equilibrium found: no modes"));
  CHECK_THAT(ne.out, !Catch::Contains("pendulum1 ="));
  const Run nej =
      run_spinvar({"modal", "governor", "--speed", "5", "--set", "link_length=0.01", "--json"});
  const json::object n = json::parse(nej.out).as_object();
  CHECK(n.at("equilibrium").is_null());
  CHECK(n.at("modes").as_array().empty());
}

}  // namespace
}  // namespace spinvar::test
