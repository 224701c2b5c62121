// The plugin registry: finding, listing and loading model plugins, and every way loading fails.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/analysis/tracking.hpp"
#include "spinvar/common/errors.hpp"
#include "spinvar/model/mechanism.hpp"
#include "spinvar/model/model.hpp"
#include "spinvar/model/plugin.hpp"
#include "support/scratch.hpp"

namespace {

using namespace spinvar;
namespace fs = std::filesystem;

const fs::path kPluginDir = fs::path(SPINVAR_BINARY_DIR) / "plugins";

using Scratch = spinvar::test::Scratch;

// Sets (or unsets) an environment variable for the lifetime of the object, then restores it.
class EnvGuard {
 public:
  EnvGuard(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = std::string(old);
    if (value)
      ::setenv(name, value, 1);
    else
      ::unsetenv(name);
  }
  ~EnvGuard() {
    if (old_)
      ::setenv(name_.c_str(), old_->c_str(), 1);
    else
      ::unsetenv(name_.c_str());
  }
  EnvGuard(const EnvGuard&) = delete;
  EnvGuard& operator=(const EnvGuard&) = delete;

 private:
  std::string name_;
  std::optional<std::string> old_;
};

// Runs f, requires it to throw InputError, and returns the message.
template <class F>
std::string input_error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    FAIL("expected InputError, got another exception: " << e.what());
  }
  FAIL("expected InputError, nothing was thrown");
  return {};
}

bool same_file(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  return fs::equivalent(a, b, ec);
}

bool close(double a, double b, double rel) {
  return std::abs(a - b) <= rel * std::max(std::abs(b), 1e-300);
}

}  // namespace

TEST_CASE("plugin: registry lists and loads the build's double_pendulum plugin", "[plugin]") {
  const PluginRegistry reg({kPluginDir});
  REQUIRE(reg.search_path().size() == 1);

  const auto entries = reg.list();
  REQUIRE(entries.size() >= 1);
  bool found = false;
  for (const auto& e : entries) {
    if (e.name != "double_pendulum") continue;
    found = true;
    CHECK(e.file.filename() == "double_pendulum.so");
    CHECK(same_file(e.file.parent_path(), kPluginDir));
  }
  CHECK(found);

  const auto plugin = reg.load("double_pendulum");
  REQUIRE(plugin);
  CHECK(plugin->name() == "double_pendulum");
  CHECK_FALSE(plugin->description().empty());
  CHECK(plugin->has_reference());

  const Model model(plugin);
  CHECK(model.name() == "double_pendulum");
  CHECK(model.coordinates() == 2);
  CHECK(model.topology().dof() == 2);
  REQUIRE(model.parameters().size() == 5);
  const std::vector<std::string> names = {"m1", "m2", "L1", "L2", "g"};
  const std::vector<std::string> units = {"kg", "kg", "m", "m", "m/s^2"};
  for (std::size_t i = 0; i < names.size(); ++i) {
    CHECK(model.parameters()[i].name == names[i]);
    CHECK(model.parameters()[i].unit == units[i]);
    CHECK(model.parameters()[i].design == (names[i] != "g"));
  }
  const auto g = model.parameters().find("g");
  REQUIRE(g);
  CHECK_FALSE(model.parameters()[*g].design);
  CHECK(model.parameters().design_variables() == std::vector<std::size_t>{0, 1, 2, 3});
  CHECK(model.output_names() == std::vector<std::string>{"theta1", "theta2"});
  CHECK_NOTHROW(model.check_parameters(model.parameters().nominal()));
}

TEST_CASE("plugin: load_file loads a plugin by its path", "[plugin]") {
  const PluginRegistry reg(std::vector<fs::path>{});
  CHECK(reg.list().empty());
  const auto plugin = reg.load_file(kPluginDir / "double_pendulum.so");
  REQUIRE(plugin);
  CHECK(plugin->name() == "double_pendulum");
}

TEST_CASE("plugin: a loaded plugin outlives the registry that loaded it", "[plugin]") {
  std::shared_ptr<const ModelPlugin> plugin;
  {
    auto reg = std::make_unique<PluginRegistry>(std::vector<fs::path>{kPluginDir});
    plugin = reg->load("double_pendulum");
    reg.reset();  // the registry is gone; the library must stay loaded
  }
  REQUIRE(plugin);
  CHECK(plugin->name() == "double_pendulum");

  // Virtual calls into the library's code still work: build, outputs and the reference.
  const Model built(plugin);
  CHECK(built.parameters().size() == 5);
  CHECK(built.output_names() == std::vector<std::string>{"theta1", "theta2"});
  const std::vector<double> p = {3.0, 3.0, 1.0, 1.0, 9.80665};
  Mechanism<double> m;
  build_mechanism(built, p, m);
  CHECK(m.bodies.size() == 3);
  const Topology topo = analyse_topology(m);
  CHECK(topo.coordinates() == 2);

  const std::vector<double> q = {0.25, 0.5};
  std::vector<double> out(2);
  built.outputs(p, q, out);
  CHECK(out[0] == 0.25);
  CHECK(out[1] == 0.75);

  // The library's reference (its closed form) against the general multibody formulation of the
  // same model: an answer from the library's code, checked by an independent derivation.
  const ReferencePoint ref = built.reference(p, 5.0);
  Workspace ws;
  const Equilibrium e = equilibrium_at(built, ws, p, 5.0);
  REQUIRE(e.status == Status::ok);
  const ModalResult mr = modal_analysis(linearise(e));
  REQUIRE(mr.status == Status::ok);
  REQUIRE(ref.outputs.size() == 2);
  REQUIRE(ref.modes.size() == 2);
  CHECK(std::abs(ref.outputs[0] - e.q(0)) <= 1e-9);
  CHECK(std::abs(ref.outputs[1] - (e.q(0) + e.q(1))) <= 1e-9);
  for (std::size_t i = 0; i < 2; ++i)
    CHECK(close(ref.modes[i].frequency, mr.modes[i].frequency, 1e-9));

  // A Model built after the registry is gone holds the library as well.
  auto model = std::make_unique<Model>(plugin);
  plugin.reset();
  CHECK(model->plugin().name() == "double_pendulum");
  CHECK(model->coordinates() == 2);
}

TEST_CASE("plugin: an unknown plugin names itself and the folders searched", "[plugin]") {
  Scratch a, b;
  const PluginRegistry reg({a.dir(), kPluginDir, b.dir()});
  const std::string msg = input_error_of([&] { (void)reg.load("no_such_plugin"); });
  CHECK_THAT(msg, Catch::Contains("no_such_plugin"));
  CHECK_THAT(msg, Catch::Contains(a.dir().string()));
  CHECK_THAT(msg, Catch::Contains(kPluginDir.string()));
  CHECK_THAT(msg, Catch::Contains(b.dir().string()));
  CHECK_THAT(msg, Catch::Contains("double_pendulum"));  // what was found instead
  CHECK_THAT(msg, !Catch::Contains("did you mean"));    // nothing close to it
  // A misspelt name: the close one suggested.
  CHECK_THAT(input_error_of([&] { (void)reg.load("double_pendulm"); }),
             Catch::EndsWith(") (did you mean 'double_pendulum'?)"));

  // With nothing on the path at all.
  const PluginRegistry none(std::vector<fs::path>{});
  const std::string msg2 = input_error_of([&] { (void)none.load("double_pendulum"); });
  CHECK_THAT(msg2, Catch::Contains("double_pendulum"));
}

TEST_CASE("plugin: empty or missing folders list nothing", "[plugin]") {
  Scratch s;
  CHECK(PluginRegistry({s.dir()}).list().empty());
  CHECK(PluginRegistry({s.dir() / "does_not_exist"}).list().empty());
  // Files that are not .so are ignored, and so are folders named like one.
  s.write("readme.txt", "not a plugin");
  s.write("double_pendulum.so.bak", "not a plugin");
  fs::create_directory(s.dir() / "folder.so");
  CHECK(PluginRegistry({s.dir()}).list().empty());
  const std::string msg = input_error_of([&] { (void)PluginRegistry({s.dir()}).load("folder"); });
  CHECK_THAT(msg, Catch::Contains("folder"));
  CHECK_THAT(msg, Catch::Contains(s.dir().string()));
}

TEST_CASE("plugin: a file that is not a shared library gives an InputError naming the file",
          "[plugin]") {
  Scratch s;
  const fs::path bogus = s.write("bogus.so", "this is not an ELF file, just some junk bytes\n");
  const PluginRegistry reg({s.dir()});
  const auto entries = reg.list();
  REQUIRE(entries.size() == 1);
  CHECK(entries[0].name == "bogus");

  const std::string m1 = input_error_of([&] { (void)reg.load("bogus"); });
  CHECK_THAT(m1, Catch::Contains(bogus.string()));
  const std::string m2 = input_error_of([&] { (void)reg.load_file(bogus); });
  CHECK_THAT(m2, Catch::Contains(bogus.string()));

  // An empty file too.
  const fs::path empty = s.write("empty.so", "");
  const std::string m3 = input_error_of([&] { (void)reg.load_file(empty); });
  CHECK_THAT(m3, Catch::Contains(empty.string()));

  // A missing file.
  const std::string m4 = input_error_of([&] { (void)reg.load_file(s.dir() / "gone.so"); });
  CHECK_THAT(m4, Catch::Contains((s.dir() / "gone.so").string()));
}

TEST_CASE("plugin: a shared library without the factory symbol is rejected by name", "[plugin]") {
  // Not a copy of the framework library: loaded twice, its globals would clash (ASan's ODR check).
  const fs::path built = SPINVAR_NOFACTORY_LIBRARY;
  REQUIRE(fs::exists(built));
  Scratch s;
  const fs::path lib = s.dir() / "nofactory.so";
  fs::copy_file(built, lib);
  const PluginRegistry reg({s.dir()});
  REQUIRE(reg.list().size() == 1);

  const std::string m1 = input_error_of([&] { (void)reg.load("nofactory"); });
  CHECK_THAT(m1, Catch::Contains(lib.string()));
  CHECK_THAT(m1, Catch::Contains("spinvar_create_plugin"));
  const std::string m2 = input_error_of([&] { (void)reg.load_file(lib); });
  CHECK_THAT(m2, Catch::Contains("spinvar_create_plugin"));
}

TEST_CASE("plugin: a plugin file whose plugin calls itself otherwise is rejected", "[plugin]") {
  Scratch s;
  fs::copy_file(kPluginDir / "double_pendulum.so", s.dir() / "renamed.so");
  const PluginRegistry reg({s.dir()});
  const std::string msg = input_error_of([&] { (void)reg.load("renamed"); });
  CHECK_THAT(msg, Catch::Contains("renamed"));
  CHECK_THAT(msg, Catch::Contains("double_pendulum"));
}

TEST_CASE("plugin: the first folder on the path wins for a name", "[plugin]") {
  Scratch s;
  fs::copy_file(kPluginDir / "double_pendulum.so", s.dir() / "double_pendulum.so");
  const PluginRegistry reg({s.dir(), kPluginDir});
  const auto entries = reg.list();
  std::size_t count = 0;
  for (const auto& e : entries)
    if (e.name == "double_pendulum") {
      ++count;
      CHECK(e.file == s.dir() / "double_pendulum.so");
    }
  CHECK(count == 1);
  CHECK(reg.load("double_pendulum")->name() == "double_pendulum");
}

TEST_CASE("plugin: SPINVAR_PLUGIN_PATH entries come first in the default search path", "[plugin]") {
  Scratch a, b;
  const std::string value = a.dir().string() + ":" + b.dir().string() + "::";
  {
    EnvGuard env("SPINVAR_PLUGIN_PATH", value.c_str());
    const auto path = PluginRegistry::default_search_path();
    REQUIRE(path.size() == 3);  // empty entries are skipped
    CHECK(path[0] == a.dir());
    CHECK(path[1] == b.dir());
    CHECK(same_file(path[2], kPluginDir));

    // A default-constructed registry uses it, and still finds the build's plugin.
    const PluginRegistry reg;
    REQUIRE(reg.search_path().size() == 3);
    CHECK(reg.search_path()[0] == a.dir());
    CHECK(reg.load("double_pendulum")->name() == "double_pendulum");
  }
  {
    EnvGuard env("SPINVAR_PLUGIN_PATH", "");
    const auto path = PluginRegistry::default_search_path();
    REQUIRE(path.size() == 1);
    CHECK(same_file(path[0], kPluginDir));
  }
  {
    EnvGuard env("SPINVAR_PLUGIN_PATH", nullptr);
    const auto path = PluginRegistry::default_search_path();
    REQUIRE(path.size() == 1);
    CHECK(same_file(path[0], kPluginDir));
  }
}

namespace {
const fs::path kTestPluginDir = fs::path(SPINVAR_TEST_PLUGIN_DIR);
}

TEST_CASE("plugin: another plugin API version is refused before the factory runs", "[plugin]") {
  const PluginRegistry reg({kTestPluginDir});
  const std::string m = input_error_of([&] { (void)reg.load("bad_plugin_1"); });
  CHECK_THAT(m, Catch::Contains((kTestPluginDir / "bad_plugin_1.so").string()));
  CHECK_THAT(m, Catch::Contains("API version " + std::to_string(kPluginApiVersion + 1)));
  CHECK_THAT(m, Catch::Contains("rebuild"));
  const std::string old = input_error_of([&] { (void)reg.load("bad_plugin_4"); });
  CHECK_THAT(old, Catch::Contains("bad_plugin_4.so"));
  CHECK_THAT(old, Catch::Contains("spinvar_plugin_api_version"));
}

TEST_CASE("plugin: a plugin that throws while building names the file and the reason", "[plugin]") {
  const PluginRegistry reg({kTestPluginDir});
  const std::string m = input_error_of([&] { (void)reg.load("bad_plugin_2"); });
  CHECK_THAT(m, Catch::Contains("bad_plugin_2.so"));
  CHECK_THAT(m, Catch::Contains("cannot read my configuration"));
}

TEST_CASE("plugin: broken plugins beside good ones do not stop the good ones", "[plugin]") {
  Scratch s;
  for (const char* f : {"bad_plugin_1.so", "bad_plugin_2.so", "bad_plugin_4.so"})
    fs::copy_file(kTestPluginDir / f, s.dir() / f);
  s.write("junk.so", "not a library");
  fs::copy_file(kPluginDir / "double_pendulum.so", s.dir() / "double_pendulum.so");
  const PluginRegistry reg({s.dir()});
  CHECK(reg.list().size() == 5);
  int failed = 0;
  for (const auto& e : reg.list()) {
    try {
      (void)reg.load_file(e.file);
    } catch (const InputError& err) {
      ++failed;
      CHECK_THAT(err.what(), Catch::Contains(e.file.string()));
    }
  }
  CHECK(failed == 4);
  CHECK(reg.load("double_pendulum")->name() == "double_pendulum");
}
