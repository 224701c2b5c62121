// spinvar run under SIGINT and SIGTERM: a sweep resumes from its checkpoint to exactly the
// numbers of an uninterrupted run; a design study stops and leaves no output.
#include <regex>

#include "support/cli.hpp"

namespace {

// Longer than any run here takes, loaded or not: the stop is checked by its outcome, and a
// run that does not stop fails instead of hanging the suite.
constexpr double kHang = 60.0;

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
          "[cli_signals]") {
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
  // How fast it stops is the benchmark's business; here only that it stops (a hang guard).
  CHECK(a.latency < kHang);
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
  // the checkpoint is part of its case's timing in the results (first order's with its validity
  // indicator's line, after the methods' lines).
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
    double part_wall = 0.0, part_cpu = 0.0;
    for (const json::value& p : cases)
      if (k == 0 && p.at("method").as_string() == "first_order_validity" &&
          p.at("case") == t.at("case")) {
        part_wall = p.at("wall_seconds").to_number<double>();
        part_cpu = p.at("cpu_seconds").to_number<double>();
      }
    CHECK(t.at("wall_seconds").to_number<double>() + part_wall >= wall * (1 - 1e-12));
    CHECK(t.at("cpu_seconds").to_number<double>() + part_cpu >= cpu * (1 - 1e-12));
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

TEST_CASE("cli: a design study stops on SIGTERM and leaves no output", "[cli_signals]") {
  const Scratch s;
  const fs::path study = s.write("design.json", json::serialize(interruptible_design_study()));
  const fs::path out = s.dir() / "out";
  const Interrupted r = run_and_signal(
      {"run", study.string(), "--out", out.string(), "--threads", "2"}, "starts done", SIGTERM);
  INFO("stderr: " << r.err);
  REQUIRE(r.signalled);
  CHECK(r.status == 143);
  CHECK(r.latency < kHang);
  CHECK_THAT(r.err,
             Catch::Contains("interrupted by SIGTERM") && Catch::Contains("no results written"));
  CHECK((!fs::exists(out) || listing(out).empty()));
}

TEST_CASE("cli: a design study stops on SIGINT in its Monte Carlo check", "[cli_signals][slow]") {
  const Scratch s;
  const fs::path study = s.write("design.json", json::serialize(interruptible_design_study()));
  const fs::path out = s.dir() / "out";
  const Interrupted r =
      run_and_signal({"run", study.string(), "--out", out.string(), "--threads", "2"},
                     "monte carlo check:", SIGINT);
  INFO("stderr: " << r.err);
  REQUIRE(r.signalled);
  CHECK(r.status == 130);
  CHECK(r.latency < kHang);
  CHECK_THAT(r.err, Catch::Contains("interrupted by SIGINT") &&
                        Catch::Contains("stopped in Monte Carlo after"));
  // It stopped where it was, not at the end of the check's 100000 samples.
  std::smatch m;
  const std::regex count("stopped in Monte Carlo after ([0-9]+) of ([0-9]+)");
  REQUIRE(std::regex_search(r.err, m, count));
  CHECK(std::stoll(m[1].str()) < std::stoll(m[2].str()));
  CHECK((!fs::exists(out) || listing(out).empty()));
}
