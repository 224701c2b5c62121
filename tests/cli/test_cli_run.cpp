// spinvar run: rejected studies write nothing; a valid one the same results on one thread and
// two; a design study; plots without gnuplot; the memory limit.
#include <array>

#include "plugins/double_pendulum/closed_form.hpp"
#include "support/cli.hpp"

// ---------------------------------------------------------------------------------------------
// run: rejected studies

TEST_CASE("cli: run rejects bad study files without writing anything", "[cli_run]") {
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

TEST_CASE("cli: run rejects a missing study file and bad --threads", "[cli_run]") {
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

TEST_CASE("cli: run writes the same results with one and with two threads", "[cli_run][parallel]") {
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
  CHECK(read_file(out1 / "small_critical_speeds.csv") ==
        read_file(out2 / "small_critical_speeds.csv"));
  std::size_t pngs = 0;
  for (const auto& f : files1) {
    INFO(f);
    const bool png = fs::path(f).extension() == ".png";
    CHECK((png || f == "small.csv" || f == "small_nominal.csv" || f == "small.json" ||
           f == "small_contributions.csv" || f == "small_critical_speeds.csv"));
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
  CHECK(header.rfind("case,speed,mode,quantity,method,mean,std", 0) == 0);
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
  REQUIRE(timings.size() == 4);  // first order's validity indicator on a line of its own
  const char* methods[] = {"first_order", "analytic", "monte_carlo", "first_order_validity"};
  const std::int64_t evaluations[] = {9, 9, 9 * 200, 0};
  for (std::size_t m = 0; m < 4; ++m) {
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

TEST_CASE("cli: a design study writes its report; a bad one writes nothing", "[cli_run]") {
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
  // The nominals stay; the tolerances are the Lagrange optimum of the closed form: with
  // a_i = (d omega / d L_i L_i / 3)^2 (sigma = T L / 3) and one std constraint active,
  // T_i = kappa (w_i / a_i)^(1/3), kappa = s / sqrt(sum a_i^(1/3) w_i^(2/3)). Of the two
  // speeds' solutions, the one that satisfies the other speed's constraint.
  CHECK(o.at("optimum").at("design").at("L1").to_number<double>() == 1.0);
  const double t1 = o.at("optimum").at("tolerances").at("L1").to_number<double>();
  const double t2 = o.at("optimum").at("tolerances").at("L2").to_number<double>();
  const double_pendulum::Params cp{3.0, 3.0, 1.0, 1.0, 9.80665};
  const double w[2] = {1.0, 2.0}, s_max = 0.01;
  auto a_of = [&](double speed) {
    const double_pendulum::Point pt = double_pendulum::solve(cp, speed);
    return std::array<double, 2>{std::pow(pt.domega(0, double_pendulum::kL1) / 3.0, 2),
                                 std::pow(pt.domega(0, double_pendulum::kL2) / 3.0, 2)};
  };
  int matched = 0;
  for (double speed : {4.0, 5.0}) {
    const auto a = a_of(speed), other = a_of(speed == 4.0 ? 5.0 : 4.0);
    const double kappa = s_max / std::sqrt(std::cbrt(a[0]) * std::cbrt(w[0] * w[0]) +
                                           std::cbrt(a[1]) * std::cbrt(w[1] * w[1]));
    const double T1 = kappa * std::cbrt(w[0] / a[0]), T2 = kappa * std::cbrt(w[1] / a[1]);
    if (std::sqrt(other[0] * T1 * T1 + other[1] * T2 * T2) > s_max * (1 + 1e-9)) continue;
    ++matched;
    INFO("Lagrange optimum at " << speed << " rad/s: " << T1 << ", " << T2);
    CHECK(std::abs(t1 - T1) <= 1e-3 * T1);
    CHECK(std::abs(t2 - T2) <= 1e-3 * T2);
  }
  CHECK(matched == 1);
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

TEST_CASE("cli: without gnuplot the results are written and the exit status says so", "[cli_run]") {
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
                                              "nogp_contributions.csv",
                                              "nogp_critical_speeds.csv"});
  CHECK_THAT(r.out, Catch::Contains("max std"));  // the summary still printed
}

}  // namespace
}  // namespace spinvar::test

TEST_CASE("cli: a run above --max-memory is refused before any work", "[cli_run]") {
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

TEST_CASE("cli: counts of one are singular", "[cli_run]") {
  const Scratch s;
  s.write("double_pendulum.json", read_file(kModelFile));
  json::object st = valid_study();
  st["speeds"] = json::object{{"values", json::array{2.5}}};
  st["modes"] = json::array{1};
  st["methods"] = json::array{"first_order"};
  const fs::path study = s.write("study.json", json::serialize(st));
  const fs::path out = s.dir() / "out";
  const Run r =
      run_spinvar({"run", study.string(), "--out", out.string(), "--threads", "1", "--no-plots"});
  INFO(r.out << r.err);
  REQUIRE(r.status == 0);
  CHECK_THAT(r.err, Catch::Contains("spinvar: first order: sensitivities at 1 speed\n"));
  CHECK_THAT(r.out, Catch::Contains("study small (plugin double_pendulum, 1 thread, "));
  const Run big = run_spinvar(
      {"run", study.string(), "--out", out.string(), "--threads", "1", "--max-memory", "1e-5"});
  CHECK(big.status == 2);
  CHECK_THAT(big.err, Catch::Contains("(1 speed x 1 mode x 1 case x 1 method, 1 thread)\n"));
  // The checks of a one-link chain: one coordinate, one degree of freedom.
  const Run chain = run_spinvar({"check", "rotating_chain", "--option", "links=1"});
  CHECK_THAT(chain.out, Catch::Contains("1 coordinate, 1 degree of freedom"));
}
