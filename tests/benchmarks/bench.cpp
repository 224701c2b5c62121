// Google Benchmark timings of the double pendulum study (paper section 4): one first-order
// point, one modal analysis with sensitivities, one Monte Carlo sample, and the whole study at
// one and two threads. A summary against the targets and the paper's timing table is printed
// at the end.
//
//   cmake -S . -B build && cmake --build build -j2 --target spinvar_bench spinvar_plugin_double_pendulum
//   ./build/spinvar_bench                          # all of it (the study takes a while)
//   ./build/spinvar_bench --benchmark_filter=Point  # any Google Benchmark flag works
//
// The plugin comes from PluginRegistry::default_search_path() (SPINVAR_PLUGIN_PATH, then
// <binary dir>/plugins); the study file from $SPINVAR_SOURCE_DIR/studies, else
// <binary dir>/../studies.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <boost/dll/runtime_symbol_info.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "spinvar/equilibrium.hpp"
#include "spinvar/linearisation.hpp"
#include "spinvar/modal.hpp"
#include "spinvar/model.hpp"
#include "spinvar/moments.hpp"
#include "spinvar/monte_carlo.hpp"
#include "spinvar/plugin.hpp"
#include "spinvar/results.hpp"
#include "spinvar/sensitivity.hpp"
#include "spinvar/study.hpp"
#include "spinvar/sweep.hpp"
#include "spinvar/uncertainty.hpp"
#include "spinvar/workspace.hpp"

namespace {

namespace fs = std::filesystem;
using namespace spinvar;

constexpr const char* kPlugin = "double_pendulum";
constexpr std::size_t kSpeeds = 201;  // the paper's grid, 0..10 rad/s
constexpr double kMaxSpeed = 10.0;
constexpr double kStep = kMaxSpeed / static_cast<double>(kSpeeds - 1);  // 0.05 rad/s
constexpr int kModes[] = {0, 1};                                        // modes 1 and 2, 0-based

// Targets and the paper's timing table (double pendulum).
constexpr double kTargetPointMicros = 20.0;
constexpr double kTargetStudySeconds = 30.0;
constexpr double kPaperFirstOrder = 3.297, kPaperMonteCarlo = 3286.0, kPaperRatio = 997.0;

fs::path binary_dir() { return fs::path(boost::dll::program_location().parent_path().string()); }

fs::path source_dir() {
  if (const char* s = std::getenv("SPINVAR_SOURCE_DIR"); s && *s) return fs::path(s);
  return binary_dir() / "..";
}

// Everything the benchmarks share, built once: the plugin, the model, its nominal parameters
// and the paper's tolerance cases (L1 and L2, normal, T = 3 sigma).
struct Env {
  PluginRegistry registry;  // default_search_path()
  std::shared_ptr<const Model> model;
  std::vector<double> nominal;
  std::vector<double> speeds;
  std::size_t L1 = 0, L2 = 0;
  std::vector<std::size_t> lengths;  // {L1, L2}
  std::vector<std::size_t> design;   // all design variables (m1, m2, L1, L2)

  Env() {
    model = std::make_shared<const Model>(registry.load(kPlugin));
    nominal = model->parameters().nominal();
    L1 = model->parameters().index("L1");
    L2 = model->parameters().index("L2");
    lengths = {L1, L2};
    design = model->parameters().design_variables();
    for (std::size_t i = 0; i < kSpeeds; ++i)
      speeds.push_back(kMaxSpeed * static_cast<double>(i) / static_cast<double>(kSpeeds - 1));
  }

  ToleranceCase lengths_case(double relative) const {
    ToleranceCase c;
    c.name = "T" + std::to_string(static_cast<int>(std::lround(relative * 100)));
    for (std::size_t i : lengths)
      c.tolerances.push_back({i, relative * std::fabs(nominal[i]), Distribution::normal});
    return c;
  }

  // The nominal equilibrium at `speed` reached by continuation along the paper's grid.
  Equilibrium equilibrium_at(Workspace& ws, double speed) const {
    std::vector<double> path;
    for (double s : speeds)
      if (s <= speed + 1e-12) path.push_back(s);
    return follow_equilibrium(*model, ws, nominal, path).back();
  }
};

// Null (with the reason in `error`) if the plugin cannot be loaded.
const Env* env(std::string* error = nullptr) {
  static std::string failure;
  static const std::unique_ptr<const Env> e = []() -> std::unique_ptr<const Env> {
    try {
      return std::make_unique<const Env>();
    } catch (const std::exception& ex) {
      failure = ex.what();
      return nullptr;
    }
  }();
  if (!e && error) *error = failure;
  return e.get();
}

const Env* env_or_skip(benchmark::State& state) {
  std::string error;
  const Env* e = env(&error);
  if (!e) state.SkipWithError(("cannot load plugin: " + error).c_str());
  return e;
}

std::string fixed(double x, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

// What the equilibrium and its first two modes look like, for the benchmark's label.
std::string describe(const Equilibrium& eq, const ModalResult& modal) {
  std::string s = std::string(to_string(eq.status)) + (eq.stable ? " stable" : " not stable");
  if (eq.q.size() >= 2) s += ", q=(" + fixed(eq.q(0)) + "," + fixed(eq.q(1)) + ") rad";
  for (std::size_t m = 0; m < modal.modes.size() && m < 2; ++m)
    s += ", w" + std::to_string(m + 1) + "=" + fixed(modal.modes[m].frequency);
  return s;
}

// 1. One first-order point, as a sweep does it at `speed`: the equilibrium from the previous
// speed's (speed - 0.05) with its K as the chord stiffness, the linearisation, the modes, the
// sensitivities to L1 and L2, and the first-order moments of modes 1 and 2 for T = 3 %.
void BM_FirstOrderPoint(benchmark::State& state, double speed) {
  const Env* e = env_or_skip(state);
  if (!e) return;
  const Model& model = *e->model;
  Workspace ws;  // per thread, outside the timing loop
  const Equilibrium previous = e->equilibrium_at(ws, speed - kStep);
  const ToleranceCase t3 = e->lengths_case(0.03);
  const Eigen::MatrixXd cov = covariance(t3);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(e->lengths.size()));

  Equilibrium eq;
  ModalResult modal;
  FirstOrderMoment fm[2];
  for (auto _ : state) {
    eq = solve_equilibrium(model, ws, e->nominal, speed, previous.q, {}, &previous.tangent);
    const Linearisation lin = linearise(eq);
    modal = modal_analysis(lin);
    const Sensitivity sens = sensitivities(model, ws, e->nominal, speed, eq, lin, modal, e->lengths);
    for (int k = 0; k < 2; ++k) {
      const auto mi = static_cast<std::size_t>(kModes[k]);
      if (mi >= modal.modes.size() || sens.dfrequency.rows() <= static_cast<Eigen::Index>(mi)) {
        fm[k] = first_order_moment(0.0, g, cov, Status::failed);
        continue;
      }
      g = sens.dfrequency.row(static_cast<Eigen::Index>(mi)).transpose();
      const Status st = eq.status != Status::ok ? eq.status : modal.modes[mi].status;
      fm[k] = first_order_moment(modal.modes[mi].frequency, g, cov, st);
    }
    benchmark::DoNotOptimize(fm[0]);
    benchmark::DoNotOptimize(fm[1]);
    benchmark::ClobberMemory();
  }
  if (eq.status != Status::ok || modal.status != Status::ok) {
    state.SkipWithError(("equilibrium/modal not ok: " + describe(eq, modal)).c_str());
    return;
  }
  state.SetLabel(describe(eq, modal) + ", sd1=" + fixed(fm[0].std, 4) + ", sd2=" + fixed(fm[1].std, 4));
  state.counters["newton_it"] = static_cast<double>(eq.iterations);
}
BENCHMARK_CAPTURE(BM_FirstOrderPoint, deflected_5rad_s, 5.0)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_FirstOrderPoint, below_critical_2rad_s, 2.0)->Unit(benchmark::kMicrosecond);

// 2. Linearisation, modal analysis and sensitivities to all four design variables at a fixed
// equilibrium.
void BM_ModalWithSensitivities(benchmark::State& state, double speed) {
  const Env* e = env_or_skip(state);
  if (!e) return;
  const Model& model = *e->model;
  Workspace ws;
  const Equilibrium eq = e->equilibrium_at(ws, speed);
  if (eq.status != Status::ok) {
    state.SkipWithError("no stable equilibrium");
    return;
  }
  ModalResult modal;
  for (auto _ : state) {
    const Linearisation lin = linearise(eq);
    modal = modal_analysis(lin);
    Sensitivity sens = sensitivities(model, ws, e->nominal, speed, eq, lin, modal, e->design);
    benchmark::DoNotOptimize(sens);
    benchmark::ClobberMemory();
  }
  state.SetLabel(describe(eq, modal) + ", " + std::to_string(e->design.size()) + " variables");
}
BENCHMARK_CAPTURE(BM_ModalWithSensitivities, deflected_5rad_s, 5.0)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ModalWithSensitivities, below_critical_2rad_s, 2.0)
    ->Unit(benchmark::kMicrosecond);

// 3. One Monte Carlo sample as monte_carlo() does it: draw it, check it, follow the equilibrium
// over the 201 speeds, and linearise, analyse and track the modes at each. Successive
// iterations take successive sample indices (seed 1, as in the study).
void BM_MonteCarloSample(benchmark::State& state, double relative) {
  const Env* e = env_or_skip(state);
  if (!e) return;
  const Model& model = *e->model;
  const ToleranceCase c = e->lengths_case(relative);
  const Eigen::MatrixXd L = correlation_factor(c);
  const std::size_t ns = e->speeds.size(), nm = std::size(kModes);
  constexpr std::uint64_t kSeed = 1;
  Workspace ws;
  std::vector<double> p;
  std::vector<double> freq(ns * nm), zeta(ns * nm);
  std::uint64_t index = 0;
  long invalid = 0, missing = 0;

  for (auto _ : state) {
    std::fill(freq.begin(), freq.end(), std::nan(""));
    draw_sample(e->nominal, c, L, kSeed, index++, p);
    bool valid = true;
    try {
      model.check_parameters(p);
    } catch (const std::invalid_argument&) {
      valid = false;
      ++invalid;
    }
    if (valid) {
      const std::vector<Equilibrium> path = follow_equilibrium(model, ws, p, e->speeds);
      ModalResult previous;
      for (std::size_t i = 0; i < ns; ++i) {
        ModalResult mr = modal_analysis(linearise(path[i]));
        if (path[i].status != Status::ok || mr.status != Status::ok) continue;
        if (!previous.modes.empty()) track_modes(previous, mr);
        for (std::size_t m = 0; m < nm; ++m) {
          const auto mi = static_cast<std::size_t>(kModes[m]);
          if (mi >= mr.modes.size() || mr.modes[mi].status != Status::ok) continue;
          freq[i * nm + m] = mr.modes[mi].frequency;
          zeta[i * nm + m] = mr.modes[mi].damping_ratio;
        }
        previous = std::move(mr);
      }
    }
    for (double f : freq) missing += std::isnan(f) ? 1 : 0;
    benchmark::DoNotOptimize(freq.data());
    benchmark::DoNotOptimize(zeta.data());
    benchmark::ClobberMemory();
  }
  const auto points = static_cast<double>(state.iterations()) * static_cast<double>(ns);
  // Seconds per (sample, speed) point, and points per second, over CPU time.
  state.counters["t_point"] =
      benchmark::Counter(points, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["points/s"] = benchmark::Counter(points, benchmark::Counter::kIsRate);
  state.counters["speeds"] = benchmark::Counter(points, benchmark::Counter::kAvgIterations);
  // Mode values missing per sample (of 201 x 2), and samples rejected by check_parameters.
  state.counters["gaps"] =
      benchmark::Counter(static_cast<double>(missing), benchmark::Counter::kAvgIterations);
  state.counters["rejected"] = static_cast<double>(invalid);
  state.SetLabel(c.name + ", " + std::to_string(state.iterations()) + " samples");
}
BENCHMARK_CAPTURE(BM_MonteCarloSample, T3, 0.03)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_MonteCarloSample, T6, 0.06)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_MonteCarloSample, T12, 0.12)->Unit(benchmark::kMillisecond);

// 4. The whole paper study (first order, analytic, Monte Carlo 3 x 3000 samples) at
// state.range(0) threads. The study file is read once, outside the timing.
const MethodTiming* timing(const StudyResult& r, const std::string& method) {
  for (const auto& t : r.timings)
    if (t.method == method) return &t;
  return nullptr;
}

void BM_PaperStudy(benchmark::State& state) {
  const Env* e = env_or_skip(state);
  if (!e) return;
  const fs::path file = source_dir() / "studies" / "double_pendulum_paper.json";
  std::shared_ptr<const Model> model;
  const ParametersOf parameters_of = [&](const std::string& name) {
    model = name == e->model->name() ? e->model
                                     : std::make_shared<const Model>(e->registry.load(name));
    return model->parameters();
  };
  std::optional<Study> study;
  try {
    study = load_study(file, parameters_of);
  } catch (const std::exception& ex) {
    state.SkipWithError((std::string("cannot load study: ") + ex.what()).c_str());
    return;
  }
  if (!model) {
    state.SkipWithError("the study named no plugin");
    return;
  }
  RunOptions opt;
  opt.threads = static_cast<int>(state.range(0));
  StudyResult r;
  for (auto _ : state) {
    r = run_study(*model, *study, opt);
    benchmark::DoNotOptimize(r.rows.data());
  }
  const MethodTiming* fo = timing(r, "first_order");
  const MethodTiming* mc = timing(r, "monte_carlo");
  const MethodTiming* an = timing(r, "analytic");
  if (!fo || !mc) {
    state.SkipWithError("study has no first_order or monte_carlo timing");
    return;
  }
  state.counters["threads"] = r.threads;
  state.counters["study_s"] = r.seconds;
  state.counters["first_order_s"] = fo->seconds;
  state.counters["analytic_s"] = an ? an->seconds : 0.0;
  state.counters["monte_carlo_s"] = mc->seconds;
  state.counters["mc/fo"] = mc->seconds / fo->seconds;
  long failed = 0;
  for (const auto& row : r.rows) failed += row.status == Status::failed ? 1 : 0;
  state.SetLabel(std::to_string(r.rows.size()) + " rows, " + std::to_string(failed) + " failed");
}
BENCHMARK(BM_PaperStudy)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);

// Forwards to the reporter --benchmark_format asks for and keeps the runs for the summary.
class Recorder : public benchmark::BenchmarkReporter {
 public:
  explicit Recorder(std::unique_ptr<benchmark::BenchmarkReporter> inner) : inner_(std::move(inner)) {}
  bool ReportContext(const Context& c) override {
    inner_->SetOutputStream(&GetOutputStream());
    inner_->SetErrorStream(&GetErrorStream());
    return inner_->ReportContext(c);
  }
  void ReportRuns(const std::vector<Run>& runs) override {
    inner_->ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.error_occurred) continue;
      // Keyed by the family name (with the capture name) and the arguments; with repetitions
      // the mean wins over the single repetitions.
      const std::string key = r.run_name.function_name + (r.run_name.args.empty() ? "" : "/" + r.run_name.args);
      if (r.run_type == Run::RT_Aggregate && r.aggregate_name != "mean") continue;
      if (r.run_type == Run::RT_Iteration && means_.count(key)) continue;
      if (r.run_type == Run::RT_Aggregate) means_.insert(key);
      runs_[key] = r;
    }
  }
  void Finalize() override { inner_->Finalize(); }

  const Run* find(const std::string& key) const {
    auto it = runs_.find(key);
    return it == runs_.end() ? nullptr : &it->second;
  }
  // Real time per iteration in seconds.
  std::optional<double> seconds(const std::string& key) const {
    const Run* r = find(key);
    if (!r) return std::nullopt;
    return r->GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(r->time_unit);
  }
  std::optional<double> counter(const std::string& key, const std::string& name) const {
    const Run* r = find(key);
    if (!r) return std::nullopt;
    auto it = r->counters.find(name);
    if (it == r->counters.end()) return std::nullopt;
    return it->second.value;
  }

 private:
  std::unique_ptr<benchmark::BenchmarkReporter> inner_;
  std::map<std::string, Run> runs_;
  std::set<std::string> means_;
};

// The display reporter Google Benchmark's own main would make (flags read before Initialize
// strips them).
std::unique_ptr<benchmark::BenchmarkReporter> make_display_reporter(int argc, char** argv,
                                                                   bool* console) {
  std::string format = "console";
  bool tabular = false;
  std::optional<bool> color;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* flag) -> std::optional<std::string> {
      const std::string f = std::string(flag) + "=";
      if (a.rfind(f, 0) == 0) return a.substr(f.size());
      return std::nullopt;
    };
    if (auto v = value("--benchmark_format")) format = *v;
    if (auto v = value("--benchmark_counters_tabular")) tabular = *v == "true" || *v == "1";
    if (auto v = value("--benchmark_color")) {
      if (*v == "true" || *v == "yes" || *v == "1") color = true;
      if (*v == "false" || *v == "no" || *v == "0") color = false;
    }
  }
  *console = format == "console";
  if (format == "json") return std::make_unique<benchmark::JSONReporter>();
  int opts = benchmark::ConsoleReporter::OO_None;
  if (color.value_or(isatty(STDOUT_FILENO) != 0)) opts |= benchmark::ConsoleReporter::OO_Color;
  if (tabular) opts |= benchmark::ConsoleReporter::OO_Tabular;
  return std::make_unique<benchmark::ConsoleReporter>(
      static_cast<benchmark::ConsoleReporter::OutputOptions>(opts));
}

void print_summary(const Recorder& rec, std::FILE* out) {
  auto cell = [](std::optional<double> v, double scale, int digits) {
    return v ? fixed(*v * scale, digits) : std::string("-");
  };
  auto line = [&](const std::string& what, const std::string& value, const std::string& unit,
                  const std::string& versus) {
    std::fprintf(out, "%-48s %12s %-5s %s\n", what.c_str(), value.c_str(), unit.c_str(),
                 versus.c_str());
  };
  auto vs_target = [](std::optional<double> v, double target, const char* unit) {
    if (!v) return std::string();
    return "target " + fixed(target, 0) + " " + unit + " (" + fixed(*v / target, 2) + "x)";
  };

  std::fprintf(out, "\nSummary (real time; nproc %ld)\n", sysconf(_SC_NPROCESSORS_ONLN));
  std::fprintf(out, "%s\n", std::string(100, '-').c_str());
  for (const char* name : {"deflected_5rad_s", "below_critical_2rad_s"}) {
    const auto t = rec.seconds(std::string("BM_FirstOrderPoint/") + name);
    line(std::string("first-order point, ") + name, cell(t, 1e6, 2), "us",
         vs_target(t ? std::optional<double>(*t * 1e6) : std::nullopt, kTargetPointMicros, "us"));
  }
  for (const char* name : {"deflected_5rad_s", "below_critical_2rad_s"}) {
    const auto t = rec.seconds(std::string("BM_ModalWithSensitivities/") + name);
    line(std::string("modal + 4 sensitivities, ") + name, cell(t, 1e6, 2), "us", "");
  }
  double predicted = 0.0;
  bool all_cases = true;
  for (const char* name : {"T3", "T6", "T12"}) {
    const std::string key = std::string("BM_MonteCarloSample/") + name;
    const auto t = rec.seconds(key);
    const auto per_point = t ? std::optional<double>(*t / static_cast<double>(kSpeeds)) : std::nullopt;
    line(std::string("Monte Carlo sample, ") + name, cell(t, 1e3, 3), "ms",
         "per (sample, speed) point " + cell(per_point, 1e6, 2) + " us");
    if (t)
      predicted += 3000.0 * *t;
    else
      all_cases = false;
  }
  if (all_cases)
    line("  => 3 x 3000 samples, one thread", fixed(predicted, 2), "s", "(prediction from the above)");

  std::optional<double> study[3];
  for (int th : {1, 2}) {
    const std::string key = "BM_PaperStudy/threads:" + std::to_string(th);
    study[th] = rec.seconds(key);
    line("paper study, threads=" + std::to_string(th), cell(study[th], 1.0, 2), "s",
         vs_target(study[th], kTargetStudySeconds, "s"));
    const auto fo = rec.counter(key, "first_order_s");
    const auto mc = rec.counter(key, "monte_carlo_s");
    const auto ratio = rec.counter(key, "mc/fo");
    line("  first order / Monte Carlo (StudyResult)", cell(fo, 1.0, 4) + " / " + cell(mc, 1.0, 2), "s",
         "paper " + fixed(kPaperFirstOrder) + " s / " + fixed(kPaperMonteCarlo, 0) + " s");
    line("  Monte Carlo / first order time ratio", cell(ratio, 1.0, 1), "",
         "paper " + fixed(kPaperRatio, 0) +
             (ratio ? " (" + fixed(*ratio / kPaperRatio, 2) + "x the paper's)" : std::string()));
  }
  line("speedup, threads=1 / threads=2",
       study[1] && study[2] ? fixed(*study[1] / *study[2], 2) : "-", "x", "ideal 2");
  std::fprintf(out, "%s\n", std::string(100, '-').c_str());
}

}  // namespace

int main(int argc, char** argv) {
  bool console = true;
  Recorder recorder(make_display_reporter(argc, argv, &console));
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  std::string error;
  if (!env(&error)) std::fprintf(stderr, "spinvar_bench: cannot load plugin '%s': %s\n", kPlugin, error.c_str());
  std::fflush(stdout);
  benchmark::RunSpecifiedBenchmarks(&recorder);
  benchmark::Shutdown();
  std::cout.flush();
  // With a machine-readable format on stdout, the summary goes to stderr.
  print_summary(recorder, console ? stdout : stderr);
  return 0;
}
