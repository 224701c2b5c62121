#pragma once
// The spinvar program run as a child process, for the tests of its commands (tests/cli/): the
// program, scratch folders, its output captured, and the small studies the tests edit.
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

inline const fs::path kProgram = fs::path(SPINVAR_BINARY_DIR) / "spinvar";
inline const fs::path kModelFile = fs::path(SPINVAR_SOURCE_DIR) / "models" / "double_pendulum.json";

using Scratch = spinvar::test::Scratch;

inline std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The string as one single-quoted shell word.
inline std::string quote(const std::string& s) {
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
inline Run run_spinvar(const std::vector<std::string>& args, const std::string& env = "") {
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

inline std::set<std::string> listing(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

inline double num(const json::value& v) { return v.to_number<double>(); }

inline bool close(double a, double b, double rel, double abs = 0.0) {
  return std::abs(a - b) <= std::max(rel * std::abs(b), abs);
}

// The documented schema of `spinvar modal --json` and its values against the closed form.
inline void check_modal_json(const std::string& text, const dp::Params& p, double speed) {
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
inline json::object valid_study(int samples = 200) {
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

inline std::vector<std::vector<std::string>> read_csv(const fs::path& p) {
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
inline json::value without_seconds(json::value v) {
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
