// The spinvar program itself, run as a child process: help, plugins, describe, modal (checked
// against the independent closed form) and run (rejected studies and a small valid study).
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <boost/json.hpp>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "plugins/double_pendulum/closed_form.hpp"
#include "support/scratch.hpp"

namespace {

namespace fs = std::filesystem;
namespace json = boost::json;
namespace dp = spinvar::double_pendulum;

const fs::path kProgram = fs::path(SPINVAR_BINARY_DIR) / "spinvar";
const fs::path kModelFile = fs::path(SPINVAR_SOURCE_DIR) / "models" / "double_pendulum.json";

using Scratch = spinvar::test::Scratch;

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The string as one single-quoted shell word.
std::string quote(const std::string& s) {
  std::ostringstream q;
  q << '\'';
  for (const char c : s) {
    if (c == '\'')
      q << "'\\''";
    else
      q << c;
  }
  q << '\'';
  return q.str();
}

struct Run {
  int status = -1;  // exit status, -1 if the program did not exit normally
  std::string out, err;
};

// Runs spinvar with the given arguments; stdout and stderr go to files in a scratch folder.
// `env` (say "PATH=/x") goes before the program.
Run run_spinvar(const std::vector<std::string>& args, const std::string& env = "") {
  const Scratch capture;
  std::ostringstream cmd;
  if (!env.empty()) cmd << "env " << env << ' ';
  cmd << quote(kProgram.string());
  for (const auto& a : args) cmd << ' ' << quote(a);
  cmd << " >" << quote((capture.dir() / "stdout").string()) << " 2>"
      << quote((capture.dir() / "stderr").string()) << " </dev/null";
  const int raw = std::system(cmd.str().c_str());
  Run r;
  r.status = (raw != -1 && WIFEXITED(raw)) ? WEXITSTATUS(raw) : -1;
  r.out = read_file(capture.dir() / "stdout");
  r.err = read_file(capture.dir() / "stderr");
  return r;
}

std::set<std::string> listing(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

double num(const json::value& v) { return v.to_number<double>(); }

bool close(double a, double b, double rel, double abs = 0.0) {
  return std::abs(a - b) <= std::max(rel * std::abs(b), abs);
}

// The documented schema of `spinvar modal --json` and its values against the closed form.
void check_modal_json(const std::string& text, const dp::Params& p, double speed) {
  INFO("modal output: " << text);
  json::value v;
  REQUIRE_NOTHROW(v = json::parse(text));
  REQUIRE(v.is_object());
  const json::object& o = v.as_object();
  REQUIRE(o.contains("speed"));
  REQUIRE(o.contains("status"));
  REQUIRE(o.contains("equilibrium"));
  REQUIRE(o.contains("modes"));
  CHECK(num(o.at("speed")) == speed);
  CHECK(o.at("status").as_string() == "ok");

  const dp::Point cf = dp::solve(p, speed);
  REQUIRE(cf.converged);
  REQUIRE(cf.stable);

  const json::object& eq = o.at("equilibrium").as_object();
  REQUIRE(eq.size() == 2);
  CHECK(close(num(eq.at("theta1")), cf.theta1, 1e-8, 1e-12));
  CHECK(close(num(eq.at("theta2")), cf.theta2, 1e-8, 1e-12));

  const json::array& modes = o.at("modes").as_array();
  REQUIRE(modes.size() == 2);
  const char* names[] = {"m1", "m2", "L1", "L2"};
  for (std::size_t j = 0; j < 2; ++j) {
    INFO("mode " << j + 1);
    const json::object& m = modes[j].as_object();
    const json::array& ev = m.at("eigenvalue").as_array();
    REQUIRE(ev.size() == 2);
    const int i = static_cast<int>(j);
    CHECK(std::abs(num(ev[0])) <= 1e-8 * cf.omega(i));  // undamped: purely imaginary
    CHECK(close(std::abs(num(ev[1])), cf.omega(i), 1e-8));
    CHECK(close(num(m.at("frequency")), cf.omega(i), 1e-8));
    CHECK(std::abs(num(m.at("damping_ratio"))) <= 1e-10);
    const json::object& s = m.at("sensitivity").as_object();
    CHECK(s.size() == 4);  // the design variables; g is not one
    CHECK_FALSE(s.contains("g"));
    for (int k = 0; k < 4; ++k) {
      INFO("d frequency / d " << names[k] << ": closed form " << cf.domega(i, k));
      REQUIRE(s.contains(names[k]));
      CHECK(close(num(s.at(names[k])), cf.domega(i, k), 1e-8, 1e-12));
    }
  }
  // Modes in ascending frequency.
  CHECK(num(modes[0].as_object().at("frequency")) < num(modes[1].as_object().at("frequency")));
}

// A small valid study as JSON; the rejected-study cases edit a copy of it.
json::object valid_study(int samples = 200) {
  return json::parse(R"({
    "study": "small",
    "description": "cli test",
    "plugin": "double_pendulum",
    "model": "double_pendulum.json",
    "speeds": {"from": 0, "to": 4, "count": 9},
    "modes": [1, 2],
    "cases": [{"name": "lengths",
               "tolerances": {"L1": {"relative": 0.03}, "L2": {"absolute": 0.02}}}],
    "methods": ["first_order", "analytic", {"monte_carlo": {"samples": )" +
                     std::to_string(samples) + R"(, "seed": 7}}]
  })")
      .as_object();
}

std::vector<std::vector<std::string>> read_csv(const fs::path& p) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(read_file(p));
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> row;
    std::string cell;
    std::istringstream ls(line);
    while (std::getline(ls, cell, ',')) row.push_back(cell);
    if (!line.empty() && line.back() == ',') row.emplace_back();
    rows.push_back(row);
  }
  return rows;
}

// Drops every "seconds" member, recursively: wall and CPU times differ from run to run.
json::value without_seconds(json::value v) {
  if (v.is_object()) {
    json::object o;
    for (const auto& kv : v.as_object())
      if (kv.key() != "seconds") o[kv.key()] = without_seconds(kv.value());
    return o;
  }
  if (v.is_array()) {
    json::array a;
    for (const auto& e : v.as_array()) a.push_back(without_seconds(e));
    return a;
  }
  return v;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// help and usage errors

TEST_CASE("cli: --help at the top level and for every command", "[cli]") {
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

TEST_CASE("cli: no command, an unknown command and bad options fail", "[cli]") {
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

// ---------------------------------------------------------------------------------------------
// plugins and describe

TEST_CASE("cli: plugins lists double_pendulum", "[cli]") {
  const Run r = run_spinvar({"plugins"});
  REQUIRE(r.status == 0);
  CHECK_THAT(r.out, Catch::Contains("double_pendulum"));
  CHECK_THAT(r.out, Catch::Contains("double_pendulum.so"));
  CHECK_THAT(r.out, Catch::Contains("Rotating double pendulum"));
}

TEST_CASE("cli: SPINVAR_PLUGIN_PATH is searched by the program", "[cli]") {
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

TEST_CASE("cli: describe lists the parameters with units", "[cli]") {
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

// ---------------------------------------------------------------------------------------------
// modal

TEST_CASE("cli: modal --json agrees with the closed form", "[cli]") {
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

TEST_CASE("cli: modal text output", "[cli]") {
  const Run r = run_spinvar({"modal", "double_pendulum", "--speed", "5"});
  REQUIRE(r.status == 0);
  CHECK_THAT(r.out, Catch::Contains("theta1 ="));
  CHECK_THAT(r.out, Catch::Contains("theta2 ="));
  CHECK_THAT(r.out, Catch::Contains("mode 1"));
  CHECK_THAT(r.out, Catch::Contains("mode 2"));
  CHECK_THAT(r.out, Catch::Contains("L1 ="));
}

TEST_CASE("cli: modal rejects bad parameters and speeds", "[cli]") {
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

// ---------------------------------------------------------------------------------------------
// run: rejected studies

TEST_CASE("cli: run rejects bad study files without writing anything", "[cli]") {
  struct Bad {
    const char* what;
    std::string study;              // the study file's text
    std::string model;              // the model file's text (double_pendulum.json in the folder)
    bool error_in_model = false;    // the error names the model file rather than the study
    std::vector<std::string> path;  // what the message must contain besides the file name
  };
  const std::string nominal_model = read_file(kModelFile);
  auto edit = [](auto&& f) {
    json::object o = valid_study();
    f(o);
    return json::serialize(o);
  };
  const std::vector<Bad> cases = {
      {"malformed JSON",
       R"({"study": "small", "plugin": "double_pendulum",)"
       "\n"
       R"("speeds": {)",
       nominal_model,
       false,
       {"line"}},
      {"trailing garbage", json::serialize(valid_study()) + " }", nominal_model, false, {}},
      {"misspelt key",
       edit([](json::object& o) {
         o["methds"] = o["methods"];
         o.erase("methods");
       }),
       nominal_model,
       false,
       {"methds", "did you mean 'methods'"}},
      {"misspelt nested key",
       edit([](json::object& o) {
         json::object& c = o["cases"].as_array()[0].as_object();
         c["tolerence"] = c["tolerances"];
         c.erase("tolerances");
       }),
       nominal_model,
       false,
       {"cases[0].tolerence"}},
      {"missing field",
       edit([](json::object& o) { o.erase("modes"); }),
       nominal_model,
       false,
       {"modes"}},
      {"missing nested field",
       edit([](json::object& o) { o["cases"].as_array()[0].as_object().erase("name"); }),
       nominal_model,
       false,
       {"cases[0]", "name"}},
      {"wrong type",
       edit([](json::object& o) { o["modes"] = "1"; }),
       nominal_model,
       false,
       {"modes"}},
      {"wrong nested type",
       edit([](json::object& o) { o["speeds"].as_object()["count"] = "nine"; }),
       nominal_model,
       false,
       {"speeds.count"}},
      {"negative tolerance",
       edit([](json::object& o) {
         o["cases"].as_array()[0].as_object()["tolerances"].as_object()["L1"] =
             json::object{{"relative", -0.03}};
       }),
       nominal_model,
       false,
       {"cases[0].tolerances.L1.relative"}},
      {"negative absolute tolerance",
       edit([](json::object& o) {
         o["cases"].as_array()[0].as_object()["tolerances"].as_object()["L2"] =
             json::object{{"absolute", -0.01}};
       }),
       nominal_model,
       false,
       {"cases[0].tolerances.L2.absolute"}},
      {"zero mass in the model file",
       json::serialize(valid_study()),
       R"({"plugin": "double_pendulum", "parameters": {"m1": 0.0}})",
       true,
       {"parameters.m1"}},
      {"negative length in the model file",
       json::serialize(valid_study()),
       R"({"plugin": "double_pendulum", "parameters": {"L2": -1.0}})",
       true,
       {"parameters.L2"}},
      {"zero length set in the study",
       edit([](json::object& o) {
         o["set"] = json::object{{"L1", 0.0}};
       }),
       nominal_model,
       false,
       {"set.L1"}},
      {"unknown plugin",
       edit([](json::object& o) { o["plugin"] = "no_such_plugin"; }),
       nominal_model,
       false,
       {"plugin", "no_such_plugin"}},
      {"unknown parameter in a tolerance",
       edit([](json::object& o) {
         o["cases"].as_array()[0].as_object()["tolerances"].as_object()["L9"] =
             json::object{{"relative", 0.01}};
       }),
       nominal_model,
       false,
       {"cases[0].tolerances.L9"}},
      {"unknown parameter in set",
       edit([](json::object& o) {
         o["set"] = json::object{{"zz", 1.0}};
       }),
       nominal_model,
       false,
       {"set.zz"}},
      {"tolerance on g (not a design variable)",
       edit([](json::object& o) {
         o["cases"].as_array()[0].as_object()["tolerances"].as_object()["g"] =
             json::object{{"relative", 0.01}};
       }),
       nominal_model,
       false,
       {"cases[0].tolerances.g"}},
      {"empty speed range",
       edit([](json::object& o) {
         o["speeds"] = json::object{{"from", 4}, {"to", 4}, {"count", 9}};
       }),
       nominal_model,
       false,
       {"speeds.to"}},
      {"reversed speed range",
       edit([](json::object& o) {
         o["speeds"] = json::object{{"from", 4}, {"to", 1}, {"count", 9}};
       }),
       nominal_model,
       false,
       {"speeds.to"}},
      {"empty speed list",
       edit([](json::object& o) {
         o["speeds"] = json::object{{"values", json::array{}}};
       }),
       nominal_model,
       false,
       {"speeds.values"}},
      {"mode beyond the model's two",
       edit([](json::object& o) {
         o["modes"] = json::array{1, 3};
       }),
       nominal_model,
       false,
       {"modes[1]", "3"}},
      {"model file missing",
       edit([](json::object& o) { o["model"] = "nowhere.json"; }),
       nominal_model,
       false,
       {"model", "nowhere.json"}},
      {"model file for another plugin",
       json::serialize(valid_study()),
       R"({"plugin": "other", "parameters": {}})",
       true,
       {"plugin", "other"}},
      {"bad Monte Carlo samples",
       edit([](json::object& o) {
         o["methods"] = json::array{json::object{{"monte_carlo", json::object{{"samples", 1}}}}};
       }),
       nominal_model,
       false,
       {"methods[0].monte_carlo.samples"}},
  };
  for (const Bad& b : cases) {
    INFO(b.what);
    const Scratch s;
    const fs::path study = s.write("study.json", b.study);
    const fs::path model = s.write("double_pendulum.json", b.model);
    const std::set<std::string> before = listing(s.dir());
    const fs::path out = s.dir() / "out";
    const fs::path existing = s.dir() / "existing";
    fs::create_directory(existing);

    const Run r = run_spinvar({"run", study.string(), "--out", out.string(), "--threads", "1"});
    INFO("stderr: " << r.err);
    CHECK(r.status != 0);
    CHECK_THAT(r.err, Catch::Contains((b.error_in_model ? model : study).string()));
    for (const auto& p : b.path) CHECK_THAT(r.err, Catch::Contains(p));
    CHECK_FALSE(fs::exists(out));  // no output folder, no partial output, no temporaries

    // Into an existing, empty folder: it stays empty.
    const Run r2 =
        run_spinvar({"run", study.string(), "--out", existing.string(), "--quiet", "--no-plots"});
    CHECK(r2.status != 0);
    CHECK_THAT(r2.err, Catch::Contains((b.error_in_model ? model : study).string()));
    for (const auto& p : b.path) CHECK_THAT(r2.err, Catch::Contains(p));
    CHECK(fs::is_empty(existing));

    std::set<std::string> after = listing(s.dir());
    after.erase("existing");
    CHECK(after == before);  // nothing left beside the study either
  }
}

TEST_CASE("cli: run rejects a missing study file and bad --threads", "[cli]") {
  const Scratch s;
  const fs::path out = s.dir() / "out";
  {
    const Run r = run_spinvar({"run", (s.dir() / "none.json").string(), "--out", out.string()});
    CHECK(r.status != 0);
    CHECK_THAT(r.err, Catch::Contains("none.json"));
  }
  {
    s.write("double_pendulum.json", read_file(kModelFile));
    const fs::path study = s.write("study.json", json::serialize(valid_study()));
    const Run r = run_spinvar({"run", study.string(), "--out", out.string(), "--threads", "-1"});
    CHECK(r.status != 0);
    CHECK_THAT(r.err, Catch::Contains("--threads"));
    const Run r2 = run_spinvar({"run", study.string(), "--out", out.string(), "--threads", "two"});
    CHECK(r2.status != 0);
    CHECK_THAT(r2.err, Catch::Contains("two"));
  }
  CHECK_FALSE(fs::exists(out));
}

// ---------------------------------------------------------------------------------------------
// run: a valid study

TEST_CASE("cli: run writes the same results with one and with two threads", "[cli][parallel]") {
  const Scratch s;
  s.write("double_pendulum.json", read_file(kModelFile));
  const fs::path study = s.write("study.json", json::serialize(valid_study(200)));
  const fs::path out1 = s.dir() / "out1";
  const fs::path out2 = s.dir() / "nested" / "out2";

  const Run r1 =
      run_spinvar({"run", study.string(), "--out", out1.string(), "--threads", "1", "--quiet"});
  INFO("stderr 1: " << r1.err);
  REQUIRE(r1.status == 0);
  CHECK(r1.err.empty());  // --quiet
  CHECK_THAT(r1.out, Catch::Contains("small"));
  CHECK_THAT(r1.out, Catch::Contains("wrote:"));

  const Run r2 = run_spinvar({"run", study.string(), "--out", out2.string(), "--threads", "2"});
  INFO("stderr 2: " << r2.err);
  REQUIRE(r2.status == 0);
  CHECK_THAT(r2.err, Catch::Contains("spinvar: "));  // progress lines without --quiet

  // The files: four text files and the plots, the same in both folders, nothing else.
  const auto files1 = listing(out1);
  const auto files2 = listing(out2);
  CHECK(files1 == files2);
  for (const char* f : {"small.csv", "small_nominal.csv", "small.json", "small_contributions.csv"})
    CHECK(files1.count(f) == 1);
  CHECK(read_file(out1 / "small_contributions.csv") == read_file(out2 / "small_contributions.csv"));
  std::size_t pngs = 0;
  for (const auto& f : files1) {
    INFO(f);
    const bool png = fs::path(f).extension() == ".png";
    CHECK((png || f == "small.csv" || f == "small_nominal.csv" || f == "small.json" ||
           f == "small_contributions.csv"));
    if (!png) continue;
    ++pngs;
    const std::string bytes = read_file(out1 / f);
    REQUIRE(bytes.size() > 8);
    CHECK(bytes.substr(0, 8) == std::string("\x89PNG\r\n\x1a\n", 8));
    CHECK_THAT(r1.out, Catch::Contains((out1 / f).string()));
  }
  CHECK(pngs >= 4);  // equilibrium, frequencies, mean, std

  // The long-form CSV.
  const auto csv1 = read_csv(out1 / "small.csv");
  const auto csv2 = read_csv(out2 / "small.csv");
  REQUIRE(!csv1.empty());
  const std::string header =
      read_file(out1 / "small.csv").substr(0, read_file(out1 / "small.csv").find('\n'));
  CHECK(header.rfind("case,speed,mode,method,mean,std", 0) == 0);
  CHECK(csv1.size() == 1 + 9 * 2 * 3);  // speeds x modes x methods, one case
  REQUIRE(csv1.size() == csv2.size());
  std::size_t seconds_col = csv1[0].size();
  for (std::size_t c = 0; c < csv1[0].size(); ++c)
    if (csv1[0][c] == "seconds") seconds_col = c;
  REQUIRE(seconds_col < csv1[0].size());
  // Determinism across thread counts: every column except the measured CPU time is
  // byte-identical.
  for (std::size_t i = 0; i < csv1.size(); ++i) {
    INFO("row " << i);
    REQUIRE(csv1[i].size() == csv1[0].size());
    REQUIRE(csv2[i].size() == csv1[0].size());
    for (std::size_t c = 0; c < csv1[i].size(); ++c)
      if (c != seconds_col) CHECK(csv1[i][c] == csv2[i][c]);
  }
  std::size_t status_col = csv1[0].size();
  for (std::size_t c = 0; c < csv1[0].size(); ++c)
    if (csv1[0][c] == "status") status_col = c;
  REQUIRE(status_col < csv1[0].size());
  for (std::size_t i = 1; i < csv1.size(); ++i) {
    CHECK(csv1[i][0] == "lengths");
    CHECK(csv1[i][status_col] == "ok");
  }
  CHECK(read_file(out1 / "small_nominal.csv") == read_file(out2 / "small_nominal.csv"));

  // The JSON summary: settings, threads and timings.
  const json::object j1 = json::parse(read_file(out1 / "small.json")).as_object();
  const json::object j2 = json::parse(read_file(out2 / "small.json")).as_object();
  CHECK(j1.at("study").as_string() == "small");
  CHECK(j1.at("threads").to_number<int>() == 1);
  CHECK(j2.at("threads").to_number<int>() == 2);
  CHECK(j1.at("settings") == j2.at("settings"));
  REQUIRE(j1.contains("timings"));
  const json::array& timings = j1.at("timings").as_array();
  REQUIRE(timings.size() == 3);
  const char* methods[] = {"first_order", "analytic", "monte_carlo"};
  const std::int64_t evaluations[] = {9, 9, 9 * 200};
  for (std::size_t m = 0; m < 3; ++m) {
    INFO(methods[m]);
    const json::object& t = timings[m].as_object();
    CHECK(t.at("method").as_string() == methods[m]);
    CHECK(t.at("seconds").to_number<double>() >= 0.0);
    CHECK(t.at("evaluations").to_number<std::int64_t>() == evaluations[m]);
  }
  CHECK(without_seconds(j1.at("summary")) == without_seconds(j2.at("summary")));
}

namespace spinvar::test {
namespace {

TEST_CASE("cli: a design study writes its report; a bad one writes nothing", "[cli]") {
  const Scratch dir;
  const fs::path model = fs::path(SPINVAR_SOURCE_DIR) / "models" / "double_pendulum.json";
  json::object study = json::parse(R"({
    "study": "alloc", "kind": "allocate", "plugin": "double_pendulum",
    "case": {"name": "a", "tolerances": {"L1": {"relative": 0.05}, "L2": {"relative": 0.05}}},
    "allocate": {"L1": {"min": 0.001, "max": 0.2}, "L2": {"min": 0.001, "max": 0.2, "weight": 2}},
    "constraints": [{"quantity": "std", "mode": 1, "speeds": {"values": [4, 5]}, "max": 0.01}],
    "optimiser": {"algorithm": "LD_SLSQP", "starts": 2},
    "continuation_step": 1.0,
    "check": {"monte_carlo": {"samples": 400, "seed": 3}}})")
                           .as_object();
  study["model"] = model.string();
  const fs::path file = dir.write_json("alloc.json", study);
  const fs::path out = dir.dir() / "out";
  const Run r = run_spinvar({"run", file.string(), "--out", out.string(), "--quiet"});
  INFO(r.err);
  REQUIRE(r.status == 0);
  const auto files = listing(out);
  for (const char* f :
       {"alloc.json", "alloc_history.csv", "alloc_contributions.csv", "alloc_profile.csv",
        "alloc_std.png", "alloc_history.png", "alloc_contributions.png"})
    CHECK(files.count(f) == 1);
  const json::object o = json::parse(read_file(out / "alloc.json")).as_object();
  CHECK(o.at("kind").as_string() == "allocate");
  CHECK(o.at("optimum").at("feasible").as_bool());
  CHECK(o.at("monte_carlo_check").at("agrees").as_bool());
  CHECK(o.at("confirmed").as_bool());
  // The nominals stay; the tolerances moved, the weighted one wider (cost w / T).
  CHECK(o.at("optimum").at("design").at("L1").to_number<double>() == 1.0);
  const double t1 = o.at("optimum").at("tolerances").at("L1").to_number<double>();
  const double t2 = o.at("optimum").at("tolerances").at("L2").to_number<double>();
  CHECK(t1 != 0.05);
  CHECK(t2 > 0.0);
  for (const auto& c : o.at("optimum").at("constraints").as_array()) {
    CHECK(c.at("satisfied").as_bool());
    CHECK(c.at("value").to_number<double>() <= 0.01 * (1 + 1e-6));
  }
  CHECK_THAT(r.out, Catch::Contains("confirmed by Monte Carlo"));
  CHECK(read_file(out / "alloc_history.csv").rfind("start,evaluation,objective", 0) == 0);

  // Unknown algorithm: exit 2, the message names file and field, nothing written.
  study["optimiser"].as_object()["algorithm"] = "LD_SLSPQ";
  const fs::path bad = dir.write_json("bad.json", study);
  const fs::path out2 = dir.dir() / "out2";
  const Run b = run_spinvar({"run", bad.string(), "--out", out2.string(), "--quiet"});
  CHECK(b.status == 2);
  CHECK_THAT(b.err, Catch::Contains("bad.json: optimiser.algorithm: unknown algorithm"));
  CHECK_FALSE(fs::exists(out2));
}

}  // namespace
}  // namespace spinvar::test

namespace spinvar::test {
namespace {

TEST_CASE("cli: without gnuplot the results are written and the exit status says so", "[cli]") {
  const Scratch dir;
  json::object study = json::parse(R"({"study": "nogp", "plugin": "double_pendulum",
    "speeds": {"values": [1, 2]}, "modes": [1],
    "cases": [{"name": "a", "tolerances": {"L1": {"relative": 0.03}}}],
    "methods": ["first_order"]})")
                           .as_object();
  const fs::path file = dir.write_json("nogp.json", study);
  const fs::path out = dir.dir() / "out";
  const Run r = run_spinvar({"run", file.string(), "--out", out.string(), "--quiet"},
                            "PATH=" + quote((dir.dir() / "empty").string()));
  CHECK(r.status == 4);
  CHECK_THAT(r.err, Catch::Contains("warning: results written, but the plots were not drawn"));
  CHECK_THAT(r.err, Catch::Contains("gnuplot"));
  CHECK(listing(out) == std::set<std::string>{"nogp.csv", "nogp_nominal.csv", "nogp.json",
                                              "nogp_contributions.csv"});
  CHECK_THAT(r.out, Catch::Contains("max std"));  // the summary still printed
}

}  // namespace
}  // namespace spinvar::test

namespace spinvar::test {
namespace {

TEST_CASE("cli: modal prints only what each status allows", "[cli]") {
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
  CHECK_THAT(ne.out, !Catch::Contains("phi1 ="));
  const Run nej =
      run_spinvar({"modal", "governor", "--speed", "5", "--set", "link_length=0.01", "--json"});
  const json::object n = json::parse(nej.out).as_object();
  CHECK(n.at("equilibrium").is_null());
  CHECK(n.at("modes").as_array().empty());
}

}  // namespace
}  // namespace spinvar::test
TEST_CASE("cli: check passes on the shipped plugins and fails, with reasons, on a broken one",
          "[cli]") {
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

TEST_CASE("cli: plugins lists the good plugins and names the broken ones", "[cli]") {
  ::setenv("SPINVAR_PLUGIN_PATH", SPINVAR_TEST_PLUGIN_DIR, 1);
  const Run r = run_spinvar({"plugins"});
  ::unsetenv("SPINVAR_PLUGIN_PATH");
  CHECK(r.status == 1);
  CHECK_THAT(r.out, Catch::Contains("double_pendulum") && Catch::Contains("broken_check"));
  CHECK_THAT(r.err, Catch::Contains("bad_plugin_1.so") && Catch::Contains("bad_plugin_2.so"));
}

namespace {

struct Interrupted {
  int status = -1;  // exit status, -1 if the program did not exit normally
  std::string err;
  bool signalled = false;  // the line was seen and the signal sent
  double latency = 0.0;    // seconds from the signal to the exit
};

// Runs spinvar with stderr on a pipe and sends `sig` when a stderr line contains `line`.
Interrupted run_and_signal(const std::vector<std::string>& args, const std::string& line, int sig) {
  int fds[2];
  REQUIRE(::pipe(fds) == 0);
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    ::dup2(fds[1], 2);
    const int null = ::open("/dev/null", O_RDWR);
    ::dup2(null, 0);
    ::dup2(null, 1);
    ::close(fds[0]);
    ::close(fds[1]);
    std::vector<std::string> argv_s{kProgram.string()};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::close(fds[1]);
  Interrupted r;
  std::string pending;
  std::chrono::steady_clock::time_point sent;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    r.err.append(buf, static_cast<std::size_t>(n));
    pending.append(buf, static_cast<std::size_t>(n));
    std::size_t eol;
    while (!r.signalled && (eol = pending.find('\n')) != std::string::npos) {
      if (pending.substr(0, eol).find(line) != std::string::npos) {
        sent = std::chrono::steady_clock::now();
        ::kill(pid, sig);
        r.signalled = true;
      }
      pending.erase(0, eol + 1);
    }
  }
  ::close(fds[0]);
  int raw = 0;
  while (::waitpid(pid, &raw, 0) < 0 && errno == EINTR) {
  }
  if (r.signalled)
    r.latency = std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

// Every cell of the long-form CSV but the timing column.
std::vector<std::vector<std::string>> without_timing(std::vector<std::vector<std::string>> csv) {
  REQUIRE(!csv.empty());
  std::size_t col = csv[0].size();
  for (std::size_t c = 0; c < csv[0].size(); ++c)
    if (csv[0][c] == "seconds") col = c;
  REQUIRE(col < csv[0].size());
  const std::size_t width = csv[0].size();
  for (auto& row : csv) {
    REQUIRE(row.size() == width);
    row.erase(row.begin() + static_cast<std::ptrdiff_t>(col));
  }
  return csv;
}

json::object resumable_study(const std::string& description) {
  json::object s = valid_study(1200);
  s["description"] = description;
  s["speeds"] = json::parse(R"({"from": 0, "to": 4, "count": 5})");
  s["cases"] = json::parse(R"([
    {"name": "lengths", "tolerances": {"L1": {"relative": 0.03}, "L2": {"absolute": 0.02}}},
    {"name": "wide", "tolerances": {"L1": {"relative": 0.06}, "m2": {"relative": 0.1}}}])");
  s["methods"] = json::parse(R"(["first_order", {"monte_carlo": {"samples": 1200, "seed": 7}},
    {"quasi_monte_carlo": {"samples": 768, "scramblings": 4}}])");
  return s;
}

}  // namespace

TEST_CASE("cli: an interrupted run resumes to exactly the numbers of an uninterrupted one",
          "[cli]") {
  const Scratch s;
  s.write("double_pendulum.json", read_file(kModelFile));
  const fs::path study = s.write("study.json", json::serialize(resumable_study("resume")));
  const fs::path whole = s.dir() / "whole", out = s.dir() / "out";
  const fs::path checkpoint = out / ".small.checkpoint";
  const std::vector<std::string> args{"run",        study.string(), "--out", out.string(),
                                      "--no-plots", "--threads",    "2"};
  auto resume = args;
  resume.push_back("--resume");

  const Run w = run_spinvar({"run", study.string(), "--out", whole.string(), "--no-plots", "-q"});
  REQUIRE(w.status == 0);
  CHECK(listing(whole).count(".small.checkpoint") == 0);

  // SIGINT in the first case's Monte Carlo: nothing but the checkpoint is left.
  const Interrupted a = run_and_signal(args, "monte carlo, case lengths:", SIGINT);
  INFO("stderr: " << a.err);
  REQUIRE(a.signalled);
  CHECK(a.status == 130);
  CHECK_THAT(a.err, Catch::Contains("interrupted by SIGINT") &&
                        Catch::Contains(checkpoint.string()) && Catch::Contains("--resume"));
  CHECK(listing(out) == std::set<std::string>{".small.checkpoint"});
  CHECK(a.latency < 1.0);
  WARN("interrupt latency " << a.latency << " s");

  // Resumed, then SIGTERM in the second case's quasi Monte Carlo.
  const Interrupted b = run_and_signal(resume, "quasi monte carlo, case wide:", SIGTERM);
  INFO("stderr: " << b.err);
  REQUIRE(b.signalled);
  CHECK(b.status == 143);
  CHECK_THAT(b.err, Catch::Contains("resuming from") && Catch::Contains("interrupted by SIGTERM"));
  CHECK(listing(out) == std::set<std::string>{".small.checkpoint"});
  const std::string kept = read_file(checkpoint);

  // A checkpoint of another study file, or of another build, is refused and left alone.
  const fs::path other = s.write("other.json", json::serialize(resumable_study("changed")));
  const Run o = run_spinvar({"run", other.string(), "--out", out.string(), "--resume", "-q"});
  CHECK(o.status == 2);
  CHECK_THAT(o.err, Catch::Contains(checkpoint.string()) && Catch::Contains("study_hash") &&
                        Catch::Contains("another study file"));
  json::object tampered = json::parse(kept).as_object();
  tampered["build"] = "0123456789abcdef";
  s.write("out/.small.checkpoint", json::serialize(tampered));
  const Run t = run_spinvar(resume);
  CHECK(t.status == 2);
  CHECK_THAT(t.err, Catch::Contains("build") && Catch::Contains("another build"));
  s.write("out/.small.checkpoint", kept);

  // Resumed to the end: the results of the uninterrupted run, and no checkpoint left.
  const Run c = run_spinvar(resume);
  INFO("stderr: " << c.err);
  REQUIRE(c.status == 0);
  CHECK(listing(out).count(".small.checkpoint") == 0);
  CHECK(without_timing(read_csv(out / "small.csv")) ==
        without_timing(read_csv(whole / "small.csv")));
  CHECK(read_file(out / "small_nominal.csv") == read_file(whole / "small_nominal.csv"));
  CHECK(read_file(out / "small_contributions.csv") == read_file(whole / "small_contributions.csv"));

  // The time a run took before the stop is carried: each finished run's wall and CPU time in
  // the checkpoint is part of its case's timing in the results.
  const auto hex_number = [](const json::value& v) {
    return std::bit_cast<double>(std::stoull(std::string(v.as_string()), nullptr, 16));
  };
  const json::value results = json::parse(read_file(out / "small.json"));
  const json::value kept_json = json::parse(kept);
  const json::array& cases = results.at("case_timings").as_array();
  const json::array& finished = kept_json.at("finished").as_array();
  REQUIRE_FALSE(finished.empty());
  for (const json::value& f : finished) {
    const double wall = hex_number(f.at("seconds")), cpu = hex_number(f.at("cpu_seconds"));
    const std::size_t c = f.at("case").to_number<std::size_t>(),
                      k = f.at("method").to_number<std::size_t>();
    CHECK(wall > 0.0);
    CHECK(cpu >= 0.0);
    if (k == 1) CHECK(cpu > 0.0);  // 1200 Monte Carlo samples take measurable CPU time
    const json::object& t = cases.at(c * 3 + k).as_object();  // case-major, three methods
    CHECK(t.at("wall_seconds").to_number<double>() >= wall);
    CHECK(t.at("cpu_seconds").to_number<double>() >= cpu);
  }
}

// The robust-design study governor_min_variance cut to two starts, with a long Monte Carlo
// check: runs long enough, in both phases, to be interrupted.
json::object interruptible_design_study() {
  json::object st = json::parse(read_file(fs::path(SPINVAR_SOURCE_DIR) / "studies" /
                                          "governor_min_variance.json"))
                        .as_object();
  st["model"] = (fs::path(SPINVAR_SOURCE_DIR) / "models" / "governor.json").string();
  st["optimiser"].as_object()["starts"] = 2;
  st["check"] = json::parse(R"({"monte_carlo": {"samples": 100000, "seed": 1}})");
  return st;
}

TEST_CASE("cli: a design study stops on SIGTERM within a second and leaves no output", "[cli]") {
  const Scratch s;
  const fs::path study = s.write("design.json", json::serialize(interruptible_design_study()));
  const fs::path out = s.dir() / "out";
  const Interrupted r = run_and_signal(
      {"run", study.string(), "--out", out.string(), "--threads", "2"}, "starts done", SIGTERM);
  INFO("stderr: " << r.err);
  REQUIRE(r.signalled);
  CHECK(r.status == 143);
  CHECK(r.latency < 1.0);
  CHECK_THAT(r.err,
             Catch::Contains("interrupted by SIGTERM") && Catch::Contains("no results written"));
  CHECK((!fs::exists(out) || listing(out).empty()));
}

TEST_CASE("cli: a design study stops on SIGINT in its Monte Carlo check", "[cli][slow]") {
  const Scratch s;
  const fs::path study = s.write("design.json", json::serialize(interruptible_design_study()));
  const fs::path out = s.dir() / "out";
  const Interrupted r =
      run_and_signal({"run", study.string(), "--out", out.string(), "--threads", "2"},
                     "monte carlo check:", SIGINT);
  INFO("stderr: " << r.err);
  REQUIRE(r.signalled);
  CHECK(r.status == 130);
  CHECK(r.latency < 1.0);
  CHECK_THAT(r.err, Catch::Contains("interrupted by SIGINT") &&
                        Catch::Contains("stopped in Monte Carlo after"));
  CHECK((!fs::exists(out) || listing(out).empty()));
}

TEST_CASE("cli: a run above --max-memory is refused before any work", "[cli]") {
  const Scratch s;
  s.write("double_pendulum.json", read_file(kModelFile));
  json::object st = valid_study(100'000'000);
  const fs::path study = s.write("study.json", json::serialize(st));
  const fs::path out = s.dir() / "out";
  const Run r = run_spinvar({"run", study.string(), "--out", out.string(), "--max-memory", "0.5"});
  CHECK(r.status == 2);
  CHECK_THAT(r.err, Catch::Contains(study.string()) && Catch::Contains("memory limit of 1 MiB") &&
                        Catch::Contains("got an estimate of"));
  CHECK_FALSE(fs::exists(out));
  CHECK(r.err.find("first order") == std::string::npos);  // no progress line: no work done
}
