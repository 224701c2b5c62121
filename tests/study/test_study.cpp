// Study and model file reading: one valid round trip, then every rejected input.
#include <algorithm>
#include <boost/json.hpp>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>

#include "spinvar/common/errors.hpp"
#include "spinvar/methods/method.hpp"
#include "spinvar/study/study.hpp"
#include "support/scratch.hpp"

namespace {

using namespace spinvar;
namespace fs = std::filesystem;
namespace json = boost::json;

ParameterSet pendulum_parameters() {
  return ParameterSet({
      {"m1", "kg", "mass of the upper bob", 3.0, 1e-6, 1e6, true},
      {"m2", "kg", "mass of the lower bob", 3.0, 1e-6, 1e6, true},
      {"L1", "m", "upper rod length", 1.0, 1e-6, 1e3, true},
      {"L2", "m", "lower rod length", 1.0, 1e-6, 1e3, true},
      {"g", "m/s^2", "gravity", 9.80665, 0.0, 100.0, false},
  });
}

ParameterSet fake_plugins(const std::string& name) {
  if (name == "double_pendulum") return pendulum_parameters();
  throw InputError("", "", "unknown plugin '" + name + "' (known: double_pendulum)");
}

using Scratch = spinvar::test::Scratch;

const char* const valid_study_text = R"({
  "study": "dp_basic",
  "description": "double pendulum, both masses and rods toleranced",
  "plugin": "double_pendulum",
  "model": "model.json",
  "set": {"L2": 1.5},
  "speeds": {"from": 0, "to": 10, "count": 6},
  "modes": [1, 2],
  "cases": [
    {"name": "all",
     "tolerances": {"m1": {"relative": 0.03},
                    "L1": {"absolute": 0.002, "distribution": "uniform"},
                    "L2": {"relative": 0.01, "distribution": "normal"}},
     "correlations": [["m1", "L1", 0.5]]},
    {"name": "m2 only", "tolerances": {"m2": {"absolute": 0.1}}}
  ],
  "methods": ["first_order", "analytic", {"monte_carlo": {"samples": 500, "seed": 7}}]
})";

const char* const valid_model_text = R"({
  "plugin": "double_pendulum",
  "description": "a lighter upper bob",
  "parameters": {"m1": 2.0, "L2": 1.2}
})";

json::object valid_study() { return json::parse(valid_study_text).as_object(); }

json::object& case_at(json::object& s, std::size_t i) {
  return s["cases"].as_array()[i].as_object();
}
json::object& tolerances(json::object& s) { return case_at(s, 0)["tolerances"].as_object(); }

Study load(const fs::path& p) { return load_study(p, fake_plugins); }

// Runs f, which must throw InputError naming `file` and `path` with `word` in the message.
void require_input_error(const std::function<void()>& f, const fs::path& file,
                         const std::string& path, const std::string& word) {
  try {
    f();
  } catch (const InputError& e) {
    const std::string what = e.what();
    INFO("what(): " << what);
    CHECK(e.file() == file.string());
    CHECK(e.json_path() == path);
    CHECK_THAT(what,
               Catch::Contains(file.string()) && Catch::Contains(path) && Catch::Contains(word));
    return;
  }
  FAIL("no InputError thrown; expected one at '" << path << "' about '" << word << "'");
}

// Writes the model and the (modified) study, expects load_study to reject the study.
void require_study_error(const json::object& study, const std::string& path,
                         const std::string& word) {
  Scratch s;
  s.write("model.json", valid_model_text);
  const fs::path file = s.write_json("study.json", study);
  require_input_error([&] { load(file); }, file, path, word);
}

void require_text_error(const std::string& text, const std::string& path, const std::string& word) {
  Scratch s;
  s.write("model.json", valid_model_text);
  const fs::path file = s.write("study.json", text);
  require_input_error([&] { load(file); }, file, path, word);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Valid input

TEST_CASE("a valid study reads back with every field expanded", "[study]") {
  Scratch s;
  s.write("model.json", valid_model_text);
  const fs::path file = s.write("study.json", valid_study_text);
  const Study st = load(file);

  CHECK(st.file == file);
  CHECK(st.name == "dp_basic");
  CHECK(st.description == "double pendulum, both masses and rods toleranced");
  CHECK(st.plugin == "double_pendulum");
  CHECK(st.model == s.dir() / "model.json");

  // nominal, then the model (m1 = 2, L2 = 1.2), then "set" (L2 = 1.5) wins over the model.
  REQUIRE(st.parameters.size() == 5);
  CHECK(st.parameters[0] == 2.0);
  CHECK(st.parameters[1] == 3.0);
  CHECK(st.parameters[2] == 1.0);
  CHECK(st.parameters[3] == 1.5);
  CHECK(st.parameters[4] == 9.80665);

  REQUIRE(st.speeds.size() == 6);
  for (std::size_t i = 0; i < 6; ++i) CHECK(st.speeds[i] == Approx(2.0 * double(i)));
  CHECK(st.speeds.front() == 0.0);
  CHECK(st.speeds.back() == 10.0);

  CHECK(st.modes == std::vector<int>{0, 1});

  REQUIRE(st.cases.size() == 2);
  const ToleranceCase& all = st.cases[0];
  CHECK(all.name == "all");
  REQUIRE(all.tolerances.size() == 3);
  CHECK(all.tolerances[0].parameter == 0);                    // m1, in file order
  CHECK(all.tolerances[0].half_width == Approx(0.03 * 2.0));  // relative to the model's m1
  CHECK(all.tolerances[0].distribution == Distribution::normal);
  CHECK(all.tolerances[1].parameter == 2);  // L1
  CHECK(all.tolerances[1].half_width == 0.002);
  CHECK(all.tolerances[1].distribution == Distribution::uniform);
  CHECK(all.tolerances[2].parameter == 3);                    // L2
  CHECK(all.tolerances[2].half_width == Approx(0.01 * 1.5));  // relative to the "set" value
  CHECK(all.tolerances[2].distribution == Distribution::normal);
  REQUIRE(all.correlations.size() == 1);
  CHECK(all.correlations[0].a == 0);
  CHECK(all.correlations[0].b == 1);
  CHECK(all.correlations[0].rho == 0.5);
  const Eigen::MatrixXd cov = covariance(all);
  CHECK(cov(0, 1) == Approx(0.5 * (0.06 / 3.0) * (0.002 / std::sqrt(3.0))));

  CHECK(st.cases[1].name == "m2 only");
  REQUIRE(st.cases[1].tolerances.size() == 1);
  CHECK(st.cases[1].tolerances[0].parameter == 1);
  CHECK(st.cases[1].tolerances[0].half_width == 0.1);
  CHECK(st.cases[1].correlations.empty());

  REQUIRE(st.methods.size() == 3);
  CHECK(st.methods[0].name() == "first_order");
  CHECK(st.methods[1].name() == "analytic");
  CHECK(st.methods[2].name() == "monte_carlo");
  CHECK(st.methods[2].options_as<SamplingOptions>().samples == 500);
  CHECK(st.methods[2].options_as<SamplingOptions>().seed == 7);
  CHECK(!st.methods[0].options.has_value());
  CHECK(!st.paper);

  CHECK(st.source.at("study").as_string() == "dp_basic");
  CHECK(st.source.at("speeds").as_object().at("count").to_number<int>() == 6);
}

TEST_CASE("speed values, method defaults and a study without a model", "[study]") {
  json::object study = valid_study();
  study.erase("model");
  study.erase("set");
  study.erase("description");
  study["speeds"] = json::parse(R"({"values": [0, 0.5, 100]})");
  study["methods"] = json::parse(R"(["monte_carlo", {"first_order": {}}, {"analytic": {}}])");
  study["modes"] = json::parse("[3, 1.0]");  // an integral double counts as an integer
  Scratch s;
  const Study st = load(s.write_json("study.json", study));
  CHECK(st.model.empty());
  CHECK(st.description.empty());
  CHECK(st.parameters == pendulum_parameters().nominal());
  CHECK(st.speeds == std::vector<double>{0, 0.5, 100});
  CHECK(st.modes == std::vector<int>{2, 0});
  CHECK(st.cases[0].tolerances[0].half_width == Approx(0.03 * 3.0));
  REQUIRE(st.methods.size() == 3);
  CHECK(st.methods[0].name() == "monte_carlo");
  CHECK(st.methods[0].options_as<SamplingOptions>().samples == 3000);
  CHECK(st.methods[0].options_as<SamplingOptions>().seed == 1);
  CHECK(st.methods[1].name() == "first_order");
  CHECK(st.methods[2].name() == "analytic");
}

TEST_CASE("fully correlated, zero and large-seed inputs are accepted", "[study]") {
  json::object study = valid_study();
  case_at(study, 0)["correlations"] = json::parse(R"([["m1", "L1", 1], ["L2", "L1", -1],
                                                      ["m1", "L2", -1]])");
  tolerances(study)["m1"] = json::parse(R"({"absolute": 0})");
  study["methods"] = json::parse(R"([{"monte_carlo": {"seed": 18446744073709551615}}])");
  Scratch s;
  s.write("model.json", valid_model_text);
  const Study st = load(s.write_json("study.json", study));
  CHECK(st.cases[0].correlations.size() == 3);
  CHECK(st.cases[0].correlations[1].a == 2);  // positions follow the tolerances' order
  CHECK(st.cases[0].correlations[1].b == 1);
  CHECK(st.cases[0].tolerances[0].half_width == 0.0);
  CHECK(st.methods[0].options_as<SamplingOptions>().seed == 18446744073709551615ull);
}

TEST_CASE("up to 10^8 samples are accepted by every sampling method", "[study]") {
  json::object study = valid_study();
  study["methods"] = json::parse(R"([{"monte_carlo": {"samples": 100000000}},
                                     {"latin_hypercube": {"samples": 1e8}},
                                     {"quasi_monte_carlo": {"samples": 100000000}}])");
  Scratch s;
  s.write("model.json", valid_model_text);
  const Study st = load(s.write_json("study.json", study));
  CHECK(st.methods[0].options_as<SamplingOptions>().samples == 100'000'000u);
  CHECK(st.methods[1].options_as<SamplingOptions>().samples == 100'000'000u);
}

TEST_CASE("the method table: names, lookup, needs and defaults", "[study]") {
  std::vector<std::string> names;
  for (const Method* m : methods()) {
    REQUIRE(m != nullptr);
    CHECK(m->run != nullptr);
    CHECK(!m->label.empty());
    CHECK(!m->plot_style.empty());
    CHECK(find_method(m->name) == m);
    CHECK(std::find(names.begin(), names.end(), m->name) == names.end());  // names are unique
    names.emplace_back(m->name);
  }
  CHECK(names == std::vector<std::string>{"first_order", "analytic", "monte_carlo",
                                          "quasi_monte_carlo", "latin_hypercube", "collocation",
                                          "second_order"});
  CHECK(find_method("taylor") == nullptr);
  CHECK(find_method("") == nullptr);
  CHECK(find_method("first_order")->needs.sensitivities);
  CHECK(find_method("analytic")->needs.closed_form);
  CHECK(!find_method("monte_carlo")->needs.sensitivities);
  CHECK(method_label("monte_carlo") == "Monte Carlo");
  CHECK(method_label("first_order") == "first order");
  CHECK(method_label("setup") == "setup");  // a name outside the table is its own label

  const MethodSpec mc = method_spec("monte_carlo");
  CHECK(mc.name() == "monte_carlo");
  CHECK(mc.options_as<SamplingOptions>().samples == 3000);
  CHECK(mc.options_as<SamplingOptions>().seed == 1);
  CHECK(method_spec("monte_carlo", SamplingOptions{10, 4}).options_as<SamplingOptions>().seed == 4);
  CHECK(!method_spec("first_order").options.has_value());
  CHECK_THROWS_WITH(method_spec("montecarlo"),
                    Catch::Contains("unknown method 'montecarlo'") &&
                        Catch::Contains("first_order, analytic, monte_carlo,") &&
                        Catch::Contains("did you mean 'monte_carlo'?"));
  CHECK(unknown_method_message("x") ==
        "unknown method 'x' (expected one of: first_order, analytic, monte_carlo, "
        "quasi_monte_carlo, latin_hypercube, collocation, second_order)");
}

// ---------------------------------------------------------------------------------------------
// The file itself

TEST_CASE("a missing study file is reported", "[study]") {
  Scratch s;
  const fs::path file = s.dir() / "nope.json";
  require_input_error([&] { load(file); }, file, "", "not found");
}

TEST_CASE("a directory in place of the study file is reported", "[study]") {
  Scratch s;
  fs::create_directory(s.dir() / "dir.json");
  const fs::path file = s.dir() / "dir.json";
  require_input_error([&] { load(file); }, file, "", "directory");
}

namespace {

// The message after the file name: what was found, where, and the line with a caret under it.
std::string json_error(const std::string& text) {
  Scratch s;
  s.write("model.json", valid_model_text);
  const fs::path file = s.write("study.json", text);
  try {
    load(file);
  } catch (const InputError& e) {
    CHECK(e.file() == file.string());
    CHECK(e.json_path().empty());
    const std::string what = e.what();
    REQUIRE(what.rfind(file.string() + ": ", 0) == 0);
    return what.substr(file.string().size() + 2);
  }
  FAIL("no InputError for " << text);
  return {};
}

}  // namespace

TEST_CASE("a JSON syntax error says what it found and shows the line", "[study]") {
  CHECK(json_error("{\n  \"study\": \"x\",\n  \"plugin\": \"double_pendulum\",\n}\n") ==
        "not valid JSON: a trailing comma before '}' at line 3, column 30 (JSON allows no ',' "
        "after the last member)\n"
        "    \"plugin\": \"double_pendulum\",\n"
        "                               ^");
  CHECK(json_error(R"({"modes": [1, 2,]})") ==
        "not valid JSON: a trailing comma before ']' at line 1, column 16 (JSON allows no ',' "
        "after the last element)\n"
        "  {\"modes\": [1, 2,]}\n"
        "                 ^");
  CHECK(json_error("{\n  \"study\": \"x,\n  \"plugin\": \"double_pendulum\"\n}") ==
        "not valid JSON: a string is not closed: the one that starts at line 2, column 12 has no "
        "closing '\"' on its line (a JSON string ends on the line it starts)\n"
        "    \"study\": \"x,\n"
        "             ^");
  CHECK(json_error("{\n  \"study\": \"x\"\n  \"plugin\": \"double_pendulum\"\n}") ==
        "not valid JSON: missing ',' (or '}') before the string \"plugin\" at line 3, column 3\n"
        "    \"plugin\": \"double_pendulum\"\n"
        "    ^");
  CHECK(json_error(R"({"modes": [1 2]})") ==
        "not valid JSON: missing ',' (or ']') before '2' at line 1, column 14\n"
        "  {\"modes\": [1 2]}\n"
        "               ^");
  CHECK(json_error(R"({"study" "x"})") ==
        "not valid JSON: missing ':' after the key 'study', found the string \"x\" at line 1, "
        "column 10\n"
        "  {\"study\" \"x\"}\n"
        "           ^");
  CHECK(json_error(R"({"study": NaN})") ==
        "not valid JSON: expected a value (an object, array, string, number, true, false or "
        "null), found 'NaN' at line 1, column 11\n"
        "  {\"study\": NaN}\n"
        "            ^");
  CHECK(json_error(R"({study: 1})") ==
        "not valid JSON: expected a key in double quotes, found 'study' at line 1, column 2\n"
        "  {study: 1}\n"
        "   ^");
  CHECK(json_error(R"({"speeds": {"from": 01}})") ==
        "not valid JSON: not a number, true, false or null at line 1, column 21: found '01'\n"
        "  {\"speeds\": {\"from\": 01}}\n"
        "                      ^");
  CHECK(json_error("{\"study\": \"x\",") ==
        "not valid JSON: the file ends inside the object that starts at line 1, column 1 "
        "(missing '}')\n"
        "  {\"study\": \"x\",\n"
        "  ^");
  // A tab is kept under the line, so that the caret stays under the column.
  CHECK(json_error("{\n\t\"study\": \"a\tb\"}") ==
        "not valid JSON: a control character (byte 9) inside a string at line 2, column 13 "
        "(write a tab as \\t)\n"
        "  \t\"study\": \"a\tb\"}\n"
        "  \t           ^");
  // Columns count characters: each é is two bytes of UTF-8 and one column.
  CHECK(json_error("{\"study\": \"\xC3\xA9\xC3\xA9\", \"x\": 1,}") ==
        "not valid JSON: a trailing comma before '}' at line 1, column 23 (JSON allows no ',' "
        "after the last member)\n"
        "  {\"study\": \"\xC3\xA9\xC3\xA9\", \"x\": 1,}\n"
        "                        ^");
}

TEST_CASE("invalid JSON is reported with its line", "[study]") {
  SECTION("missing comma") {
    require_text_error("{\n  \"study\": \"x\"\n  \"plugin\": \"double_pendulum\"\n}", "", "line 3");
  }
  SECTION("NaN is not JSON") { require_text_error("{\"study\": NaN}", "", "not valid JSON"); }
  SECTION("truncated") { require_text_error("{\"study\": \"x\",", "", "not valid JSON"); }
  SECTION("trailing text") { require_text_error("{\"study\": \"x\"} {}", "", "extra text"); }
  SECTION("empty file") { require_text_error(" \n", "", "the file is empty"); }
  SECTION("byte order mark is tolerated, the error still found") {
    require_text_error("\xEF\xBB\xBF[]", "", "top level");
  }
}

TEST_CASE("a top level that is not an object is reported", "[study]") {
  require_text_error("[1, 2]", "", "expected a JSON object at the top level, got array");
}

TEST_CASE("duplicate keys are reported", "[study]") {
  SECTION("top level") {
    require_text_error(R"({"study": "a", "study": "b"})", "study", "duplicate key 'study'");
  }
  SECTION("nested") {
    std::string text = valid_study_text;
    const std::string from = R"("m1": {"relative": 0.03},)";
    text.replace(text.find(from), from.size(), from + R"( "m1": {"relative": 0.05},)");
    require_text_error(text, "cases[0].tolerances.m1", "duplicate key 'm1'");
  }
}

TEST_CASE("numbers out of the double range are reported", "[study]") {
  std::string text = valid_study_text;
  const std::string from = R"("to": 10)";
  text.replace(text.find(from), from.size(), R"("to": 1e400)");
  require_text_error(text, "speeds.to", "finite");
}

// ---------------------------------------------------------------------------------------------
// Keys and types

TEST_CASE("unknown keys are reported with the expected ones", "[study]") {
  SECTION("top level") {
    json::object study = valid_study();
    study["mode"] = json::array{1};
    require_study_error(study, "mode", "unknown key 'mode' (expected one of: study,");
    require_study_error(study, "mode", "did you mean 'model' or 'modes'?");
  }
  SECTION("a typo in a case suggests the right key") {
    json::object study = valid_study();
    json::object& c = case_at(study, 0);
    c["tolerence"] = c["tolerances"];
    c.erase("tolerances");
    require_study_error(study, "cases[0].tolerence", "did you mean 'tolerances'?");
  }
  SECTION("inside a tolerance") {
    json::object study = valid_study();
    tolerances(study)["m1"].as_object()["distrib"] = "normal";
    require_study_error(study, "cases[0].tolerances.m1.distrib", "unknown key 'distrib'");
  }
  SECTION("inside speeds") {
    json::object study = valid_study();
    study["speeds"].as_object()["step"] = 1;
    require_study_error(study, "speeds.step", "unknown key 'step'");
  }
  SECTION("inside a method") {
    json::object study = valid_study();
    study["methods"].as_array()[2] = json::parse(R"({"monte_carlo": {"sample": 10}})");
    require_study_error(study, "methods[2].monte_carlo.sample", "did you mean 'samples'?");
  }
}

TEST_CASE("missing required fields are reported", "[study]") {
  for (const char* key : {"study", "plugin", "speeds", "modes", "cases", "methods"}) {
    DYNAMIC_SECTION("missing " << key) {
      json::object study = valid_study();
      study.erase(key);
      require_study_error(study, "", std::string("missing field '") + key + "'");
    }
  }
  SECTION("the missing list of methods names the methods") {
    json::object study = valid_study();
    study.erase("methods");
    require_study_error(study, "",
                        "missing field 'methods' (a list of methods, each one of: first_order, "
                        "analytic, monte_carlo, quasi_monte_carlo, latin_hypercube, collocation, "
                        "second_order)");
    study["methods"] = json::array{};
    require_study_error(study, "methods",
                        "expected a non-empty array, got [] (a list of methods, each one of: "
                        "first_order, analytic, monte_carlo, quasi_monte_carlo, latin_hypercube, "
                        "collocation, second_order)");
  }
  SECTION("a misspelt method is suggested") {
    json::object study = valid_study();
    study["methods"] = json::array{"first_order", "monte_carla"};
    require_study_error(study, "methods[1]", "did you mean 'monte_carlo'?");
  }
  SECTION("case name") {
    json::object study = valid_study();
    case_at(study, 1).erase("name");
    require_study_error(study, "cases[1]", "missing field 'name'");
  }
  SECTION("case tolerances") {
    json::object study = valid_study();
    case_at(study, 1).erase("tolerances");
    require_study_error(study, "cases[1]", "missing field 'tolerances'");
  }
}

TEST_CASE("wrong types are reported with what came", "[study]") {
  SECTION("study name a number") {
    json::object study = valid_study();
    study["study"] = 3;
    require_study_error(study, "study", "expected a string, got number 3");
  }
  SECTION("description an array") {
    json::object study = valid_study();
    study["description"] = json::array{};
    require_study_error(study, "description", "expected a string, got array");
  }
  SECTION("speeds an array") {
    json::object study = valid_study();
    study["speeds"] = json::array{1, 2};
    require_study_error(study, "speeds", "expected an object, got array");
  }
  SECTION("modes an object") {
    json::object study = valid_study();
    study["modes"] = json::object{};
    require_study_error(study, "modes", "expected an array, got object");
  }
  SECTION("tolerance a string") {
    json::object study = valid_study();
    tolerances(study)["m1"].as_object()["relative"] = "3%";
    require_study_error(study, "cases[0].tolerances.m1.relative",
                        "expected a number, got string '3%'");
  }
  SECTION("set value a boolean") {
    json::object study = valid_study();
    study["set"].as_object()["L2"] = true;
    require_study_error(study, "set.L2", "expected a number, got boolean true");
  }
  SECTION("method a number") {
    json::object study = valid_study();
    study["methods"].as_array()[0] = 1;
    require_study_error(study, "methods[0]", "got number 1");
  }
  SECTION("correlation not an array") {
    json::object study = valid_study();
    case_at(study, 0)["correlations"] = json::parse(R"([{"m1": "L1"}])");
    require_study_error(study, "cases[0].correlations[0]", "expected an array, got object");
  }
}

// ---------------------------------------------------------------------------------------------
// Values

TEST_CASE("the study name must be usable in file names", "[study]") {
  SECTION("space") {
    json::object study = valid_study();
    study["study"] = "my study";
    require_study_error(study, "study", "letters, digits");
  }
  SECTION("path") {
    json::object study = valid_study();
    study["study"] = "../x";
    require_study_error(study, "study", "got '../x'");
  }
  SECTION("empty") {
    json::object study = valid_study();
    study["study"] = "";
    require_study_error(study, "study", "got ''");
  }
}

TEST_CASE("an unknown plugin is reported at 'plugin'", "[study]") {
  json::object study = valid_study();
  study["plugin"] = "triple_pendulum";
  require_study_error(study, "plugin", "unknown plugin 'triple_pendulum'");
}

TEST_CASE("a plugin error that already names the study file and path is kept", "[study]") {
  Scratch s;
  const fs::path file = s.write_json("study.json", valid_study());
  const ParametersOf picky = [&](const std::string&) -> ParameterSet {
    throw InputError(file.string(), "plugin", "plugin failed to load");
  };
  require_input_error([&] { load_study(file, picky); }, file, "plugin", "failed to load");
}

TEST_CASE("bad speed ranges are reported", "[study]") {
  struct Bad {
    const char* speeds;
    const char* path;
    const char* word;
  };
  const Bad bad[] = {
      {R"({"from": 0, "to": 10, "count": 1})", "speeds.count", "expected an integer from 2"},
      {R"({"from": 0, "to": 10, "count": 2.5})", "speeds.count", "got 2.5"},
      {R"({"from": 0, "to": 10, "count": "5"})", "speeds.count", "got string '5'"},
      {R"({"from": 0, "to": 10, "count": 1e9})", "speeds.count", "integer from 2 to 1000000"},
      {R"({"from": -1, "to": 10, "count": 3})", "speeds.from", "non-negative number, got -1"},
      {R"({"from": 5, "to": 2, "count": 3})", "speeds.to", "greater than 'from' (5), got 2"},
      {R"({"from": 5, "to": 5, "count": 3})", "speeds.to", "greater than 'from'"},
      {R"({"from": 0, "count": 3})", "speeds", "missing field 'to'"},
      {R"({"to": 3, "count": 3})", "speeds", "missing field 'from'"},
      {R"({"from": 0, "to": 3})", "speeds", "missing field 'count'"},
      {R"({})", "speeds", "missing field 'values'"},
      {R"({"values": [1], "count": 3})", "speeds", "not both"},
  };
  for (const Bad& b : bad) {
    DYNAMIC_SECTION(b.speeds) {
      json::object study = valid_study();
      study["speeds"] = json::parse(b.speeds);
      require_study_error(study, b.path, b.word);
    }
  }
}

TEST_CASE("bad speed lists are reported", "[study]") {
  struct Bad {
    const char* speeds;
    const char* path;
    const char* word;
  };
  const Bad bad[] = {
      {R"({"values": []})", "speeds.values", "non-empty"},
      {R"({"values": [0, -2]})", "speeds.values[1]", "non-negative number, got -2"},
      {R"({"values": [0, 2, 2]})", "speeds.values[2]", "strictly increasing"},
      {R"({"values": [3, 1]})", "speeds.values[1]", "greater than the previous one (3)"},
      {R"({"values": [0, null]})", "speeds.values[1]", "expected a number, got null"},
  };
  for (const Bad& b : bad) {
    DYNAMIC_SECTION(b.speeds) {
      json::object study = valid_study();
      study["speeds"] = json::parse(b.speeds);
      require_study_error(study, b.path, b.word);
    }
  }
}

TEST_CASE("bad modes are reported", "[study]") {
  struct Bad {
    const char* modes;
    const char* path;
    const char* word;
  };
  const Bad bad[] = {
      {"[]", "modes", "non-empty"},
      {"[1, 0]", "modes[1]", "positive integer (1-based), got 0"},
      {"[-2]", "modes[0]", "positive integer"},
      {"[1.5]", "modes[0]", "got 1.5"},
      {"[1, 2, 1]", "modes[2]", "mode 1 is listed twice (first at modes[0])"},
  };
  for (const Bad& b : bad) {
    DYNAMIC_SECTION(b.modes) {
      json::object study = valid_study();
      study["modes"] = json::parse(b.modes);
      require_study_error(study, b.path, b.word);
    }
  }
}

TEST_CASE("bad case lists and names are reported", "[study]") {
  SECTION("no cases") {
    json::object study = valid_study();
    study["cases"] = json::array{};
    require_study_error(study, "cases", "non-empty");
  }
  SECTION("empty name") {
    json::object study = valid_study();
    case_at(study, 1)["name"] = "";
    require_study_error(study, "cases[1].name", "non-empty string");
  }
  SECTION("duplicate name") {
    json::object study = valid_study();
    case_at(study, 1)["name"] = "all";
    require_study_error(study, "cases[1].name", "used twice (first at cases[0])");
  }
  SECTION("a comma would break the CSV") {
    json::object study = valid_study();
    case_at(study, 1)["name"] = "a,b";
    require_study_error(study, "cases[1].name", "without commas");
  }
  SECTION("no tolerances") {
    json::object study = valid_study();
    case_at(study, 1)["tolerances"] = json::object{};
    require_study_error(study, "cases[1].tolerances", "nothing would vary");
  }
}

TEST_CASE("tolerances on unknown or fixed parameters are reported", "[study]") {
  SECTION("unknown") {
    json::object study = valid_study();
    tolerances(study)["L3"] = json::parse(R"({"relative": 0.01})");
    require_study_error(study, "cases[0].tolerances.L3", "unknown parameter 'L3'");
  }
  SECTION("not a design variable") {
    json::object study = valid_study();
    tolerances(study)["g"] = json::parse(R"({"relative": 0.01})");
    require_study_error(study, "cases[0].tolerances.g", "not a design variable");
  }
}

TEST_CASE("bad tolerance values are reported", "[study]") {
  struct Bad {
    const char* tolerance;
    const char* path;
    const char* word;
  };
  const Bad bad[] = {
      {R"({"relative": -0.03})", "cases[0].tolerances.m1.relative",
       "expected a non-negative number, got -0.03"},
      {R"({"absolute": -1})", "cases[0].tolerances.m1.absolute", "non-negative number, got -1"},
      {R"({"relative": 5})", "cases[0].tolerances.m1.relative", "fraction of the nominal"},
      {R"({"relative": 0.1, "absolute": 0.1})", "cases[0].tolerances.m1", "not both"},
      {R"({"distribution": "normal"})", "cases[0].tolerances.m1", "missing field 'relative'"},
      {R"({"relative": 0.1, "distribution": "gauss"})", "cases[0].tolerances.m1.distribution",
       "expected 'normal' or 'uniform', got 'gauss'"},
      {R"({"relative": 0.1, "distribution": "unifrom"})", "cases[0].tolerances.m1.distribution",
       "did you mean 'uniform'?"},
      {R"(0.03)", "cases[0].tolerances.m1", "expected an object, got number 0.03"},
      {R"({"absolute": 4})", "cases[0].tolerances.m1",
       "the tolerance band [-2, 6] of m1 leaves its valid range"},
      {R"({"relative": 1})", "cases[0].tolerances.m1", "designs outside it cannot be evaluated"},
  };
  for (const Bad& b : bad) {
    DYNAMIC_SECTION(b.tolerance) {
      json::object study = valid_study();
      tolerances(study)["m1"] = json::parse(b.tolerance);
      require_study_error(study, b.path, b.word);
    }
  }
}

TEST_CASE("bad correlations are reported", "[study]") {
  struct Bad {
    const char* correlations;
    const char* path;
    const char* word;
  };
  const Bad bad[] = {
      {R"([["m1", "m2", 0.1]])", "cases[0].correlations[0][1]",
       "'m2' has no tolerance in this case"},
      {R"([["mass", "L1", 0.1]])", "cases[0].correlations[0][0]", "unknown parameter 'mass'"},
      {R"([["m1", "l1", 0.1]])", "cases[0].correlations[0][1]", "did you mean 'L1'?"},
      {R"([["m1", "m1", 0.1]])", "cases[0].correlations[0][1]", "correlated with itself"},
      {R"([["m1", "L1", 1.5]])", "cases[0].correlations[0][2]",
       "expected a correlation in [-1, 1], got 1.5"},
      {R"([["m1", "L1", -1.01]])", "cases[0].correlations[0][2]", "in [-1, 1]"},
      {R"([["m1", "L1", 0.1], ["L1", "m1", 0.2]])", "cases[0].correlations[1]",
       "already correlated at cases[0].correlations[0]"},
      {R"([["m1", "L1"]])", "cases[0].correlations[0]", "[name, name, rho]"},
      {R"([["m1", 2, 0.1]])", "cases[0].correlations[0][1]", "expected a string, got number 2"},
      {R"([["m1", "L1", -0.9], ["m1", "L2", -0.9], ["L1", "L2", -0.9]])", "cases[0].correlations",
       "positive semi-definite"},
      {R"({"m1": "L1"})", "cases[0].correlations", "expected an array, got object"},
  };
  for (const Bad& b : bad) {
    DYNAMIC_SECTION(b.correlations) {
      json::object study = valid_study();
      case_at(study, 0)["correlations"] = json::parse(b.correlations);
      require_study_error(study, b.path, b.word);
    }
  }
}

TEST_CASE("bad method lists are reported", "[study]") {
  struct Bad {
    const char* methods;
    const char* path;
    const char* word;
  };
  const Bad bad[] = {
      {"[]", "methods", "non-empty"},
      {R"(["first_order", "taylor"])", "methods[1]", "unknown method 'taylor'"},
      {R"(["montecarlo"])", "methods[0]", "did you mean 'monte_carlo'?"},
      {R"(["analytic", {"analytic": {}}])", "methods[1]",
       "'analytic' is listed twice (first at methods[0])"},
      {R"([{"monte_carlo": {"samples": 1}}])", "methods[0].monte_carlo.samples",
       "expected an integer from 2 to 100000000, got 1"},
      {R"([{"monte_carlo": {"samples": 100000001}}])", "methods[0].monte_carlo.samples",
       "expected an integer from 2 to 100000000, got 100000001"},
      {R"([{"monte_carlo": {"samples": 1e300}}])", "methods[0].monte_carlo.samples",
       "expected an integer from 2 to 100000000"},
      {R"([{"latin_hypercube": {"samples": 100000001}}])", "methods[0].latin_hypercube.samples",
       "expected an integer from 2 to 100000000, got 100000001"},
      {R"([{"quasi_monte_carlo": {"samples": 4294967296}}])",
       "methods[0].quasi_monte_carlo.samples", "expected an integer from 16 to 100000000"},
      {R"([{"monte_carlo": {"samples": 2.5}}])", "methods[0].monte_carlo.samples", "got 2.5"},
      {R"([{"monte_carlo": {"seed": -1}}])", "methods[0].monte_carlo.seed", "non-negative integer"},
      {R"([{"monte_carlo": {"seed": 0.5}}])", "methods[0].monte_carlo.seed", "got 0.5"},
      {R"([{"monte_carlo": 3000}])", "methods[0].monte_carlo", "expected an object, got number"},
      {R"([{"first_order": {"samples": 10}}])", "methods[0].first_order.samples",
       "takes no options; these methods take options: monte_carlo, quasi_monte_carlo, "
       "latin_hypercube"},
      {R"([{"quasi_monte_carlo": {"samples": 15}}])", "methods[0].quasi_monte_carlo.samples",
       "expected an integer from 16 to 100000000, got 15"},
      {R"([{"quasi_monte_carlo": {"samples": 100, "scramblings": 51}}])",
       "methods[0].quasi_monte_carlo.samples", "expected an integer from 102 to"},
      {R"([{"quasi_monte_carlo": {"scramblings": 1}}])", "methods[0].quasi_monte_carlo.scramblings",
       "expected an integer from 2 to 1000000, got 1"},
      {R"([{"quasi_monte_carlo": {"seed": -2}}])", "methods[0].quasi_monte_carlo.seed",
       "non-negative integer"},
      {R"([{"quasi_monte_carlo": {"points": 8}}])", "methods[0].quasi_monte_carlo.points",
       "unknown key 'points' (expected one of: samples, seed, scramblings)"},
      {R"([{"latin_hypercube": {"samples": 1}}])", "methods[0].latin_hypercube.samples",
       "expected an integer from 2 to 100000000, got 1"},
      {R"(["latin_hypercube", "latin_hypercube"])", "methods[1]",
       "'latin_hypercube' is listed twice"},
      {R"(["quasimontecarlo"])", "methods[0]", "did you mean 'quasi_monte_carlo'?"},
      {R"([{"analytic": {"seed": 1}}])", "methods[0].analytic.seed", "'analytic' takes no options"},
      {R"([{"monte_carlo": {"sample": 10}}])", "methods[0].monte_carlo.sample",
       "did you mean 'samples'?"},
      {R"([5])", "methods[0]", "expected a method name or"},
      {R"([{"first_order": {}, "analytic": {}}])", "methods[0]", "got 2 keys"},
      {R"([{}])", "methods[0]", "got 0 keys"},
      {R"([{"newton": {}}])", "methods[0].newton", "unknown method 'newton'"},
  };
  for (const Bad& b : bad) {
    DYNAMIC_SECTION(b.methods) {
      json::object study = valid_study();
      study["methods"] = json::parse(b.methods);
      require_study_error(study, b.path, b.word);
    }
  }
}

TEST_CASE("sampling methods read their options", "[study]") {
  json::object study = valid_study();
  study["methods"] = json::parse(R"(["quasi_monte_carlo",
      {"latin_hypercube": {"samples": 300, "seed": 9}},
      {"monte_carlo": {"samples": 20}}])");
  Scratch s;
  s.write("model.json", valid_model_text);
  Study st = load(s.write_json("study.json", study));
  REQUIRE(st.methods.size() == 3);
  CHECK(st.methods[0].name() == "quasi_monte_carlo");
  CHECK(st.methods[0].options.has_value());
  CHECK(st.methods[1].options_as<SamplingOptions>().samples == 300);
  CHECK(st.methods[1].options_as<SamplingOptions>().seed == 9);
  CHECK(st.methods[2].options_as<SamplingOptions>().seed == 1);
  study["methods"] =
      json::parse(R"([{"quasi_monte_carlo": {"samples": 64, "seed": 3, "scramblings": 32}}])");
  st = load(s.write_json("study.json", study));
  CHECK(st.methods[0].name() == "quasi_monte_carlo");
}

TEST_CASE("the paper's timings are read from 'paper'", "[study]") {
  json::object study = valid_study();
  study["paper"] = json::parse(
      R"({"table": "Table 1", "first_order_seconds": 3.297, "monte_carlo_seconds": 3286,
          "ratio": 997})");
  Scratch s;
  s.write("model.json", valid_model_text);
  Study st = load(s.write_json("study.json", study));
  REQUIRE(st.paper);
  CHECK(st.paper->table == "Table 1");
  CHECK(st.paper->first_order_seconds == 3.297);
  CHECK(st.paper->monte_carlo_seconds == 3286.0);
  CHECK(st.paper->ratio == 997.0);

  // Without a published ratio it is the quotient of the two times.
  study["paper"].as_object().erase("ratio");
  st = load(s.write_json("study.json", study));
  REQUIRE(st.paper);
  CHECK(st.paper->ratio == Approx(3286.0 / 3.297));
}

TEST_CASE("bad paper timings are reported", "[study]") {
  struct Bad {
    const char* paper;
    const char* path;
    const char* word;
  };
  const Bad bad[] = {
      {R"("Table 1")", "paper", "expected an object, got string 'Table 1'"},
      {R"({"first_order_seconds": 1, "monte_carlo_seconds": 2})", "paper", "missing field 'table'"},
      {R"({"table": "T", "monte_carlo_seconds": 2})", "paper",
       "missing field 'first_order_seconds'"},
      {R"({"table": "T", "first_order_seconds": 1})", "paper",
       "missing field 'monte_carlo_seconds'"},
      {R"({"table": "", "first_order_seconds": 1, "monte_carlo_seconds": 2})", "paper.table",
       "non-empty string"},
      {R"({"table": 1, "first_order_seconds": 1, "monte_carlo_seconds": 2})", "paper.table",
       "expected a string, got number 1"},
      {R"({"table": "T", "first_order_seconds": 0, "monte_carlo_seconds": 2})",
       "paper.first_order_seconds", "expected a positive number of seconds, got 0"},
      {R"({"table": "T", "first_order_seconds": 1, "monte_carlo_seconds": -2})",
       "paper.monte_carlo_seconds", "expected a positive number of seconds, got -2"},
      {R"({"table": "T", "first_order_seconds": "1", "monte_carlo_seconds": 2})",
       "paper.first_order_seconds", "expected a number, got string '1'"},
      {R"({"table": "T", "first_order_seconds": 1, "monte_carlo_seconds": 2, "ratio": 3})",
       "paper.ratio",
       "expected monte_carlo_seconds / first_order_seconds (2) to within 1 %, got 3"},
      {R"({"table": "T", "first_order_seconds": 1, "monte_carlo_seconds": 2, "ratio": null})",
       "paper.ratio", "expected a number, got null"},
      {R"({"table": "T", "first_order_seconds": 1, "monte_carlo_seconds": 2, "seconds": 3})",
       "paper.seconds", "unknown key 'seconds'"},
  };
  for (const Bad& b : bad) {
    DYNAMIC_SECTION(b.paper) {
      json::object study = valid_study();
      study["paper"] = json::parse(b.paper);
      require_study_error(study, b.path, b.word);
    }
  }
}

TEST_CASE("bad overrides in 'set' are reported", "[study]") {
  SECTION("unknown parameter") {
    json::object study = valid_study();
    study["set"].as_object()["L3"] = 1.0;
    require_study_error(study, "set.L3", "unknown parameter 'L3' (known: m1, m2, L1, L2, g)");
  }
  SECTION("non-positive mass") {
    json::object study = valid_study();
    study["set"].as_object()["m2"] = -1.0;
    require_study_error(study, "set.m2", "m2 = -1 kg must be within [1e-06, 1e+06] kg");
  }
  SECTION("zero length") {
    json::object study = valid_study();
    study["set"].as_object()["L1"] = 0;
    require_study_error(study, "set.L1", "must be within");
  }
  SECTION("not an object") {
    json::object study = valid_study();
    study["set"] = json::array{};
    require_study_error(study, "set", "expected an object, got array");
  }
}

TEST_CASE("set_parameter rejects non-finite values", "[study]") {
  const ParameterSet params = pendulum_parameters();
  std::vector<double> values = params.nominal();
  require_input_error([&] { set_parameter(values, params, "L1", std::nan(""), "cli", "--set L1"); },
                      "cli", "--set L1", "finite");
  require_input_error([&] { set_parameter(values, params, "L1", HUGE_VAL, "cli", "--set L1"); },
                      "cli", "--set L1", "finite");
  set_parameter(values, params, "g", 1.62, "cli", "--set g");  // fixed, but still settable
  CHECK(values[4] == 1.62);
}

// ---------------------------------------------------------------------------------------------
// Model files

TEST_CASE("a missing model file is reported at 'model' of the study", "[study]") {
  Scratch s;
  json::object study = valid_study();
  study["model"] = "models/absent.json";
  const fs::path file = s.write_json("study.json", study);
  require_input_error([&] { load(file); }, file, "model", "not found");
}

TEST_CASE("model file errors name the model file", "[study]") {
  struct Bad {
    const char* model;
    const char* path;
    const char* word;
  };
  const Bad bad[] = {
      {R"({"plugin": "double_pendulum", "parameters": {"m1": 0}})", "parameters.m1",
       "m1 = 0 kg must be within [1e-06, 1e+06] kg"},
      {R"({"plugin": "double_pendulum", "parameters": {"L2": -0.5}})", "parameters.L2",
       "must be within"},
      {R"({"plugin": "double_pendulum", "parameters": {"mass": 1}})", "parameters.mass",
       "unknown parameter 'mass'"},
      {R"({"plugin": "double_pendulum", "parameters": {"m1": "1"}})", "parameters.m1",
       "expected a number, got string"},
      {R"({"plugin": "other", "parameters": {}})", "plugin",
       "expected plugin 'double_pendulum' (the study's plugin), got 'other'"},
      {R"({"parameters": {}})", "", "missing field 'plugin'"},
      {R"({"plugin": "double_pendulum"})", "", "missing field 'parameters'"},
      {R"({"plugin": "double_pendulum", "parameter": {}})", "parameter",
       "did you mean 'parameters'?"},
      {R"({"plugin": "double_pendulum", "parameters": {"m1": 1,}})", "", "line 1"},
      {R"(["double_pendulum"])", "", "top level"},
  };
  for (const Bad& b : bad) {
    DYNAMIC_SECTION(b.model) {
      Scratch s;
      const fs::path model = s.write("model.json", b.model);
      const fs::path file = s.write("study.json", valid_study_text);
      require_input_error([&] { load(file); }, model, b.path, b.word);
    }
  }
}

TEST_CASE("load_model_file reads a model on its own", "[study]") {
  Scratch s;
  const fs::path model = s.write("model.json", valid_model_text);
  const std::vector<double> v = load_model_file(model, "double_pendulum", pendulum_parameters());
  CHECK(v == std::vector<double>{2.0, 3.0, 1.0, 1.2, 9.80665});
  require_input_error(
      [&] { load_model_file(s.dir() / "none.json", "double_pendulum", pendulum_parameters()); },
      s.dir() / "none.json", "", "not found");
}

TEST_CASE("units: rad/s by default, Hz and rpm as asked, anything else refused", "[study]") {
  Scratch s;
  s.write("model.json", valid_model_text);
  CHECK(load(s.write_json("a.json", valid_study())).units == FrequencyUnit::rad_per_s);
  for (const auto& [text, unit] :
       {std::pair{"rad/s", FrequencyUnit::rad_per_s}, std::pair{"Hz", FrequencyUnit::hertz},
        std::pair{"rpm", FrequencyUnit::rpm}}) {
    json::object st = valid_study();
    st["units"] = text;
    CHECK(load(s.write_json("b.json", st)).units == unit);
  }
  json::object st = valid_study();
  st["units"] = "hz";
  require_study_error(st, "units", "did you mean 'Hz'?");
  st["units"] = 60;
  require_study_error(st, "units", "expected a string");
  st["units"] = "rev/min";
  require_study_error(st, "units", "expected one of \"rad/s\", \"Hz\", \"rpm\"");
}

TEST_CASE("engine orders: read, defaulted, and bad ones refused", "[study]") {
  {
    Scratch s;
    s.write("model.json", valid_model_text);
    CHECK(load(s.write_json("ok.json", valid_study())).engine_orders ==
          std::vector<double>{1.0, 2.0});
    json::object study = valid_study();
    study["engine_orders"] = json::parse("[0.5, 3]");
    CHECK(load(s.write_json("o.json", study)).engine_orders == std::vector<double>{0.5, 3.0});
    study["engine_orders"] = json::parse("[]");
    CHECK(load(s.write_json("e.json", study)).engine_orders.empty());
  }
  struct Bad {
    const char* orders;
    const char* path;
    const char* word;
  };
  const Bad bad[] = {
      {"[0]", "engine_orders[0]", "an order above 0 and at most 1000"},
      {"[-1]", "engine_orders[0]", "an order above 0"},
      {"[1, 1]", "engine_orders[1]", "listed twice"},
      {R"(["1x"])", "engine_orders[0]", "expected a number"},
      {"2", "engine_orders", "expected an array"},
  };
  for (const Bad& b : bad) {
    DYNAMIC_SECTION(b.orders) {
      json::object study = valid_study();
      study["engine_orders"] = json::parse(b.orders);
      require_study_error(study, b.path, b.word);
    }
  }
}
