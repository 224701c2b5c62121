// Google Benchmark timings of the double pendulum study (paper section 4): one first-order
// point, one modal analysis with sensitivities, one Monte Carlo sample, and the whole study at
// one and two threads; and of the governor (paper section 4, Fig. 9: two closed loops, three
// coordinates, one degree of freedom): one first-order point, one Monte Carlo sample, and the
// four paper studies (spring, damping, mass, length) at two threads, and at one thread with
// SPINVAR_BENCH_SLOW=1 (it takes about four minutes more). A summary against the targets and
// the paper's timing tables is printed at the end.
//
//   cmake -S . -B build && cmake --build build -j2 --target spinvar_bench  # and the plugins
//   ./build/spinvar_bench                          # all of it (the studies take a while)
//   ./build/spinvar_bench --benchmark_filter=Point  # any Google Benchmark flag works
//   SPINVAR_BENCH_SLOW=1 ./build/spinvar_bench     # also the governor studies at one thread
//
// The plugins come from PluginRegistry::default_search_path() (SPINVAR_PLUGIN_PATH, then
// <binary dir>/plugins); the study files from $SPINVAR_SOURCE_DIR/studies, else
// <binary dir>/../studies.
#include <benchmark/benchmark.h>
#ifdef SPINVAR_HAVE_CERES_JET
#include <ceres/jet.h>  // header-only: no Ceres library is linked
#endif
#include <unistd.h>

#include <algorithm>
#include <boost/dll/runtime_symbol_info.hpp>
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

#include "kernel/dynamics.hxx"  // the kernel, for scalars the library lacks
#include "model/instantiate.hpp"
#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/analysis/sensitivity.hpp"
#include "spinvar/design/optimise.hpp"
#include "spinvar/kernel/dynamics.hpp"
#include "spinvar/kernel/tangent.hpp"
#include "spinvar/kernel/workspace.hpp"
#include "spinvar/methods/results.hpp"
#include "spinvar/model/model.hpp"
#include "spinvar/model/plugin.hpp"
#include "spinvar/model/uncertainty.hpp"
#include "spinvar/run/sweep.hpp"
#include "spinvar/study/design_study.hpp"
#include "spinvar/study/study.hpp"
#include "spinvar/uncertainty/moments.hpp"
#include "spinvar/uncertainty/monte_carlo.hpp"
#include "support/malloc_counter.hpp"  // allocations per Monte Carlo point

namespace {

namespace fs = std::filesystem;
using namespace spinvar;

constexpr const char* kPlugin = "double_pendulum";
constexpr std::size_t kSpeeds = 201;  // the paper's grid, 0..10 rad/s
constexpr double kMaxSpeed = 10.0;
constexpr double kStep = kMaxSpeed / static_cast<double>(kSpeeds - 1);  // 0.05 rad/s
constexpr int kModes[] = {0, 1};                                        // modes 1 and 2, 0-based

// Targets and the paper's timing table (double pendulum).
// (targets: first-order point <= 8 us, Monte Carlo (sample, speed) point <= 3 us, study <= 5 s)
constexpr double kTargetPointMicros = 8.0;
constexpr double kTargetMonteCarloPointMicros = 3.0;
constexpr double kTargetStudySeconds = 5.0;
constexpr double kPaperFirstOrder = 3.297, kPaperMonteCarlo = 3286.0, kPaperRatio = 997.0;

// The governor: the paper's grid 0..30 rad/s, its one mode, the four paper studies run one
// after the other, the targets and the paper's timing table (summed over the four studies).
constexpr const char* kGovernor = "governor";
constexpr std::size_t kGovernorSpeeds = 121;
constexpr double kGovernorMaxSpeed = 30.0;
constexpr double kGovernorStep =
    kGovernorMaxSpeed / static_cast<double>(kGovernorSpeeds - 1);  // 0.25 rad/s
constexpr int kGovernorModes[] = {0};                              // mode 1, 0-based
constexpr const char* kGovernorStudies[] = {"governor_spring", "governor_damping", "governor_mass",
                                            "governor_length"};
// (targets: point <= 30 us, Monte Carlo point <= 8 us, the four studies <= 25 s)
constexpr double kTargetGovernorPointMicros = 30.0;
constexpr double kTargetGovernorMonteCarloPointMicros = 8.0;
constexpr double kTargetGovernorStudySeconds = 25.0;
constexpr double kPaperGovernorFirstOrder = 2.188, kPaperGovernorMonteCarlo = 2525.0,
                 kPaperGovernorRatio = 1154.0;

// SPINVAR_BENCH_SLOW=1 adds the governor studies at one thread.
bool slow_runs() {
  const char* s = std::getenv("SPINVAR_BENCH_SLOW");
  return s && std::strcmp(s, "1") == 0;
}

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

// The same for the governor: its variables in the paper's four studies, and those studies'
// tolerance cases built the way the study files put them (normal, T = 3 sigma; the two ball
// masses and the two arm lengths each toleranced together, correlation 1).
struct GovernorEnv {
  PluginRegistry registry;  // default_search_path()
  std::shared_ptr<const Model> model;
  std::vector<double> nominal;
  std::vector<double> speeds;
  std::vector<std::size_t> paper;  // k, c, ball_mass_1, ball_mass_2, arm_length_1, arm_length_2

  // One paper case: its tolerances, and their columns in a Sensitivity to `paper`.
  struct Case {
    ToleranceCase tolerances;
    std::vector<Eigen::Index> columns;
  };

  GovernorEnv() {
    model = std::make_shared<const Model>(registry.load(kGovernor));
    nominal = model->parameters().nominal();
    for (const char* name :
         {"k", "c", "ball_mass_1", "ball_mass_2", "arm_length_1", "arm_length_2"})
      paper.push_back(model->parameters().index(name));
    for (std::size_t i = 0; i < kGovernorSpeeds; ++i)
      speeds.push_back(kGovernorMaxSpeed * static_cast<double>(i) /
                       static_cast<double>(kGovernorSpeeds - 1));
  }

  // "spring", "damping", "mass" or "length" at T = relative.
  Case paper_case(const std::string& study, double relative) const {
    std::vector<std::size_t> columns;  // positions in `paper`
    if (study == "spring") columns = {0};
    if (study == "damping") columns = {1};
    if (study == "mass") columns = {2, 3};
    if (study == "length") columns = {4, 5};
    if (columns.empty()) throw std::invalid_argument("no governor paper study '" + study + "'");
    Case c;
    c.tolerances.name =
        study + " T" + std::to_string(static_cast<int>(std::lround(relative * 100)));
    for (std::size_t j : columns) {
      const std::size_t i = paper[j];
      c.tolerances.tolerances.push_back(
          {i, relative * std::fabs(nominal[i]), Distribution::normal});
      c.columns.push_back(static_cast<Eigen::Index>(j));
    }
    if (columns.size() == 2) c.tolerances.correlations.push_back({0, 1, 1.0});
    return c;
  }

  Equilibrium equilibrium_at(Workspace& ws, double speed) const {
    std::vector<double> path;
    for (double s : speeds)
      if (s <= speed + 1e-12) path.push_back(s);
    return follow_equilibrium(*model, ws, nominal, path).back();
  }
};

// Null (with the reason in `error`) if the plugin cannot be loaded. E is Env or GovernorEnv.
template <class E = Env>
const E* env(std::string* error = nullptr) {
  static std::string failure;
  static const std::unique_ptr<const E> e = []() -> std::unique_ptr<const E> {
    try {
      return std::make_unique<const E>();
    } catch (const std::exception& ex) {
      failure = ex.what();
      return nullptr;
    }
  }();
  if (!e && error) *error = failure;
  return e.get();
}

template <class E = Env>
const E* env_or_skip(benchmark::State& state) {
  std::string error;
  const E* e = env<E>(&error);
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

// A sweep's point into results of the last point's sizes: the equilibrium from `previous` (its q
// the guess, its K the chord stiffness), the linearisation, the modes and the sensitivities.
void first_order_point(const Model& model, Workspace& ws, std::span<const double> p, double speed,
                       const Equilibrium& previous, const EquilibriumOptions& options,
                       std::span<const std::size_t> vars, Equilibrium& eq, Linearisation& lin,
                       Eigen::MatrixXd& work, ModalResult& modal, Sensitivity& sens) {
  solve_equilibrium(model, ws, p, speed, previous.q, options, &previous.tangent,
                    &previous.multipliers, eq);
  linearise(eq, lin, work);
  modal_analysis(lin, ModalDetail::full, ws.modal, modal);
  // The stability check's decomposition, shared for the modal analysis: released, so that the
  // next solve writes into it rather than a new one.
  lin.spectrum.reset();
  sensitivities(model, ws, p, speed, eq, lin, modal, vars, sens);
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

  // The point's results, reused from one iteration to the next as a sweep's storage is.
  Equilibrium eq;
  Linearisation lin;
  Eigen::MatrixXd work;
  ModalResult modal;
  Sensitivity sens;
  FirstOrderMoment fm[2];
  const EquilibriumOptions options;
  spinvar_test::allocations = 0;
  spinvar_test::counting = true;
  for (auto _ : state) {
    first_order_point(model, ws, e->nominal, speed, previous, options, e->lengths, eq, lin, work,
                      modal, sens);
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
  spinvar_test::counting = false;
  state.counters["allocs/point"] =
      static_cast<double>(spinvar_test::allocations) / static_cast<double>(state.iterations());
  if (eq.status != Status::ok || modal.status != Status::ok) {
    state.SkipWithError(("equilibrium/modal not ok: " + describe(eq, modal)).c_str());
    return;
  }
  state.SetLabel(describe(eq, modal) + ", sd1=" + fixed(fm[0].std, 4) +
                 ", sd2=" + fixed(fm[1].std, 4));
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
// The timed loop shared by the Monte Carlo sample benchmarks: successive iterations take
// successive sample indices (seed 1, as in the studies).
void run_samples(benchmark::State& state, const Model& model, std::span<const double> nominal,
                 std::span<const double> speeds, const ToleranceCase& c,
                 std::span<const int> modes) {
  const Eigen::MatrixXd L = correlation_factor(c);
  const std::size_t ns = speeds.size(), nm = modes.size();
  constexpr std::uint64_t kSeed = 1;
  Workspace ws;
  std::vector<double> p;
  std::vector<double> freq(ns * nm), zeta(ns * nm);
  std::uint64_t index = 0;
  long invalid = 0, missing = 0;
  const EquilibriumOptions options;  // outside the count: its branch steps are a vector

  for (auto _ : state) {
    std::fill(freq.begin(), freq.end(), std::nan(""));
    draw_sample(nominal, c, L, kSeed, index++, p);
    spinvar_test::counting = true;
    if (!evaluate_sample(model, ws, p, speeds, modes, options, freq, zeta)) ++invalid;
    spinvar_test::counting = false;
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
  // Mode values missing per sample (overdamped or failed points), and samples rejected by
  // check_parameters.
  state.counters["gaps"] =
      benchmark::Counter(static_cast<double>(missing), benchmark::Counter::kAvgIterations);
  state.counters["rejected"] = static_cast<double>(invalid);
  state.counters["allocs/point"] = static_cast<double>(spinvar_test::allocations) / points;
  spinvar_test::allocations = 0;
  state.SetLabel(c.name + ", " + std::to_string(state.iterations()) + " samples");
}

void BM_MonteCarloSample(benchmark::State& state, double relative) {
  const Env* e = env_or_skip(state);
  if (!e) return;
  run_samples(state, *e->model, e->nominal, e->speeds, e->lengths_case(relative), kModes);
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
    model =
        name == e->model->name() ? e->model : std::make_shared<const Model>(e->registry.load(name));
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

// The governor's equilibrium and mode 1, for the benchmark's label.
std::string describe_governor(const Equilibrium& eq, const ModalResult& modal) {
  std::string s = std::string(to_string(eq.status)) + (eq.stable ? " stable" : " not stable");
  if (eq.q.size() >= 3)
    s += ", phi=(" + fixed(eq.q(0)) + "," + fixed(eq.q(1)) + ") rad, collar=" + fixed(eq.q(2), 4) +
         " m";
  if (!modal.modes.empty()) {
    const Mode& m = modal.modes[0];
    s += ", w1=" + fixed(m.frequency) + ", zeta1=" + fixed(m.damping_ratio);
    if (m.status != Status::ok) s += " (" + std::string(to_string(m.status)) + ")";
  }
  return s;
}

// 5. One governor first-order point, as a sweep does it at `speed`: the equilibrium from the
// previous speed's (speed - 0.25) with its tangent as the chord and its multipliers as the
// start, the linearisation, the mode, the sensitivities to the six variables of the paper's four
// studies (k, c, both ball masses, both arm lengths), and the first-order moments of mode 1 for
// the T = 3 % case of each of the four studies.
void BM_GovernorFirstOrderPoint(benchmark::State& state, double speed) {
  const GovernorEnv* e = env_or_skip<GovernorEnv>(state);
  if (!e) return;
  const Model& model = *e->model;
  Workspace ws;
  const Equilibrium previous = e->equilibrium_at(ws, speed - kGovernorStep);
  std::vector<GovernorEnv::Case> cases;
  std::vector<Eigen::MatrixXd> cov;
  std::vector<Eigen::VectorXd> g;
  for (const char* study : {"spring", "damping", "mass", "length"}) {
    cases.push_back(e->paper_case(study, 0.03));
    cov.push_back(covariance(cases.back().tolerances));
    g.push_back(Eigen::VectorXd::Zero(static_cast<Eigen::Index>(cases.back().columns.size())));
  }
  const auto mi = static_cast<std::size_t>(kGovernorModes[0]);

  Equilibrium eq;
  Linearisation lin;
  Eigen::MatrixXd work;
  ModalResult modal;
  Sensitivity sens;
  std::vector<FirstOrderMoment> fm(cases.size());
  const EquilibriumOptions options;
  spinvar_test::allocations = 0;
  spinvar_test::counting = true;
  for (auto _ : state) {
    first_order_point(model, ws, e->nominal, speed, previous, options, e->paper, eq, lin, work,
                      modal, sens);
    const bool has =
        mi < modal.modes.size() && sens.dfrequency.rows() > static_cast<Eigen::Index>(mi);
    const Status st = !has                      ? Status::failed
                      : eq.status != Status::ok ? eq.status
                                                : modal.modes[mi].status;
    for (std::size_t k = 0; k < cases.size(); ++k) {
      if (has)
        for (Eigen::Index j = 0; j < g[k].size(); ++j)
          g[k](j) = sens.dfrequency(static_cast<Eigen::Index>(mi),
                                    cases[k].columns[static_cast<std::size_t>(j)]);
      fm[k] = first_order_moment(has ? modal.modes[mi].frequency : 0.0, g[k], cov[k], st);
    }
    benchmark::DoNotOptimize(fm.data());
    benchmark::ClobberMemory();
  }
  spinvar_test::counting = false;
  state.counters["allocs/point"] =
      static_cast<double>(spinvar_test::allocations) / static_cast<double>(state.iterations());
  if (eq.status != Status::ok || modal.status != Status::ok) {
    state.SkipWithError(("equilibrium/modal not ok: " + describe_governor(eq, modal)).c_str());
    return;
  }
  std::string label = describe_governor(eq, modal) + ", sd";
  for (std::size_t k = 0; k < cases.size(); ++k) {
    label += (k ? "/" : " ") + fixed(fm[k].std, 4);
    if (fm[k].status != Status::ok) label += " (" + std::string(to_string(fm[k].status)) + ")";
  }
  state.SetLabel(label + " (k/c/m/L T3)");
  state.counters["newton_it"] = static_cast<double>(eq.iterations);
}
BENCHMARK_CAPTURE(BM_GovernorFirstOrderPoint, near_critical_12rad_s, 12.0)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_GovernorFirstOrderPoint, fast_25rad_s, 25.0)->Unit(benchmark::kMicrosecond);

// 6. One governor Monte Carlo sample as monte_carlo() does it, over the 121 speeds: draw it,
// check it, follow the equilibrium, and linearise, analyse and track the mode at each speed.
// Successive iterations take successive sample indices (seed 1, as in the studies).
void BM_GovernorMonteCarloSample(benchmark::State& state, const char* study, double relative) {
  const GovernorEnv* e = env_or_skip<GovernorEnv>(state);
  if (!e) return;
  run_samples(state, *e->model, e->nominal, e->speeds, e->paper_case(study, relative).tolerances,
              kGovernorModes);
}
BENCHMARK_CAPTURE(BM_GovernorMonteCarloSample, spring_T3, "spring", 0.03)
    ->Unit(benchmark::kMillisecond);

// 7. The governor paper study: the four study files (spring, damping, mass, length; each with
// first order, analytic and Monte Carlo 3 x 3000 samples) run one after the other at
// state.range(0) threads. The files are read once, outside the timing; the times are summed.
void BM_GovernorPaperStudy(benchmark::State& state) {
  const GovernorEnv* e = env_or_skip<GovernorEnv>(state);
  if (!e) return;
  std::shared_ptr<const Model> model;
  const ParametersOf parameters_of = [&](const std::string& name) {
    model =
        name == e->model->name() ? e->model : std::make_shared<const Model>(e->registry.load(name));
    return model->parameters();
  };
  std::vector<Study> studies;
  std::vector<std::shared_ptr<const Model>> models;
  for (const char* name : kGovernorStudies) {
    const fs::path file = source_dir() / "studies" / (std::string(name) + ".json");
    model.reset();
    try {
      studies.push_back(load_study(file, parameters_of));
    } catch (const std::exception& ex) {
      state.SkipWithError((std::string("cannot load study: ") + ex.what()).c_str());
      return;
    }
    if (!model) {
      state.SkipWithError(("the study " + file.string() + " named no plugin").c_str());
      return;
    }
    models.push_back(model);
  }
  RunOptions opt;
  opt.threads = static_cast<int>(state.range(0));
  std::vector<StudyResult> results(studies.size());
  for (auto _ : state) {
    for (std::size_t i = 0; i < studies.size(); ++i) {
      results[i] = run_study(*models[i], studies[i], opt);
      benchmark::DoNotOptimize(results[i].rows.data());
    }
  }
  double total = 0.0, fo = 0.0, an = 0.0, mc = 0.0;
  long rows = 0, failed = 0;
  std::string each;
  for (const StudyResult& r : results) {
    const MethodTiming* f = timing(r, "first_order");
    const MethodTiming* m = timing(r, "monte_carlo");
    const MethodTiming* a = timing(r, "analytic");
    if (!f || !m) {
      state.SkipWithError(
          ("study " + r.study + " has no first_order or monte_carlo timing").c_str());
      return;
    }
    total += r.seconds;
    fo += f->seconds;
    mc += m->seconds;
    an += a ? a->seconds : 0.0;
    rows += static_cast<long>(r.rows.size());
    for (const auto& row : r.rows) failed += row.status == Status::failed ? 1 : 0;
    std::string name = r.study;
    if (name.rfind("governor_", 0) == 0) name.erase(0, std::strlen("governor_"));
    each += (each.empty() ? "" : ", ") + name + " " + fixed(r.seconds, 1) + " s";
  }
  state.counters["threads"] = results.empty() ? 0 : results.front().threads;
  state.counters["study_s"] = total;
  state.counters["first_order_s"] = fo;
  state.counters["analytic_s"] = an;
  state.counters["monte_carlo_s"] = mc;
  state.counters["mc/fo"] = mc / fo;
  state.SetLabel(std::to_string(results.size()) + " studies (" + each + "), " +
                 std::to_string(rows) + " rows, " + std::to_string(failed) + " failed");
}
// Two threads always; one thread (about four minutes) only with SPINVAR_BENCH_SLOW=1.
void governor_study_threads(benchmark::internal::Benchmark* b) {
  if (slow_runs()) b->Arg(1);
  b->Arg(2);
}
BENCHMARK(BM_GovernorPaperStudy)
    ->ArgName("threads")
    ->Apply(governor_study_threads)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);

// A design study's optimisation alone (no Monte Carlo check), with the study's algorithm or
// another: evaluations, analyses and the objective reached as counters.
void BM_DesignStudy(benchmark::State& state, const char* name, const char* algorithm) {
  PluginRegistry registry;
  std::shared_ptr<const Model> model;
  const ParametersOf params_of = [&](const std::string& plugin) {
    model = std::make_shared<const Model>(registry.load(plugin));
    return model->parameters();
  };
  DesignStudy s =
      load_design_study(source_dir() / "studies" / (std::string(name) + ".json"), params_of);
  if (algorithm) s.problem.optimiser.algorithm = algorithm;
  DesignResult r;
  for (auto _ : state) r = optimise_design(*model, s.problem, {2, {}});
  state.counters["evaluations"] = static_cast<double>(r.evaluations);
  state.counters["analyses"] = static_cast<double>(r.analyses);
  state.counters["objective"] = r.optimum.objective;
  state.counters["feasible"] = r.optimum.feasible ? 1 : 0;
}
BENCHMARK_CAPTURE(BM_DesignStudy, allocation_slsqp, "double_pendulum_allocation", "LD_SLSQP")
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_DesignStudy, allocation_cobyla, "double_pendulum_allocation", "LN_COBYLA")
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_DesignStudy, min_variance_slsqp, "governor_min_variance", "LD_SLSQP")
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_DesignStudy, min_variance_cobyla, "governor_min_variance", "LN_COBYLA")
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_DesignStudy, steer_clear_cobyla, "governor_steer_clear", "LN_COBYLA")
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);

// 7. The rotating chain against its number of links N (2 ... 64): one first-order point past the
// first critical speed (1.5 omega_c; the equilibrium from a point 1 % slower, the sensitivities
// to the N link lengths, the first-order moment of mode 1 for T = 3 % on every length) and one
// Monte Carlo sample over 21 speeds from 0 to 2 omega_c. Complexity() reports the fit;
// scripts/chain_scaling.sh fits the exponent of the power law and draws the log-log plot.
struct ChainEnv {
  std::shared_ptr<const Model> model;
  std::vector<double> nominal, speeds;
  std::vector<std::size_t> lengths;
  double critical = 0.0;
  explicit ChainEnv(int links) {
    const PluginRegistry registry;
    model = std::make_shared<const Model>(registry.load("rotating_chain"),
                                          OptionValues{{"links", links}});
    nominal = model->parameters().nominal();
    for (int i = 1; i <= links; ++i)
      lengths.push_back(model->parameters().index("length_" + std::to_string(i)));
    // The uniform chain's first critical speed, from the framework: where the smallest stiffness
    // eigenvalue of the vertical pose crosses zero.
    Workspace ws;
    critical = find_critical_speed(*model, ws, nominal, 0.0, 10.0, Eigen::VectorXd::Zero(links));
    for (int i = 0; i <= 20; ++i) speeds.push_back(2.0 * critical * i / 20.0);
  }
  ToleranceCase lengths_case(double relative) const {
    ToleranceCase c;
    c.name = "T3";
    for (std::size_t i : lengths)
      c.tolerances.push_back({i, relative * std::fabs(nominal[i]), Distribution::normal});
    return c;
  }
};

const ChainEnv& chain_env(int links) {
  static std::map<int, std::unique_ptr<ChainEnv>> envs;
  auto& e = envs[links];
  if (!e) e = std::make_unique<ChainEnv>(links);
  return *e;
}

void BM_ChainFirstOrderPoint(benchmark::State& state) {
  const int links = static_cast<int>(state.range(0));
  const ChainEnv& e = chain_env(links);
  const Model& model = *e.model;
  Workspace ws;
  const double speed = 1.5 * e.critical;
  const Equilibrium previous =
      equilibrium_at(model, ws, e.nominal, 0.99 * speed, {}, e.critical / 20);
  const Eigen::MatrixXd cov = covariance(e.lengths_case(0.03));
  FirstOrderMoment fm;
  Equilibrium eq;
  Linearisation lin;
  Eigen::MatrixXd work;
  ModalResult modal;
  Sensitivity sens;
  for (auto _ : state) {
    first_order_point(model, ws, e.nominal, speed, previous, {}, e.lengths, eq, lin, work, modal,
                      sens);
    const Eigen::VectorXd g = sens.dfrequency.row(0).transpose();
    fm = first_order_moment(modal.modes[0].frequency, g, cov, modal.modes[0].status);
    benchmark::DoNotOptimize(fm);
  }
  if (eq.status != Status::ok) state.SkipWithError("no stable equilibrium");
  state.SetComplexityN(links);
  state.SetLabel("sd1=" + fixed(fm.std, 5));
}
BENCHMARK(BM_ChainFirstOrderPoint)
    ->RangeMultiplier(2)
    ->Range(2, 64)
    ->Unit(benchmark::kMillisecond)
    ->Complexity();

void BM_ChainMonteCarloSample(benchmark::State& state) {
  const int links = static_cast<int>(state.range(0));
  const ChainEnv& e = chain_env(links);
  const std::vector<int> modes{0};
  run_samples(state, *e.model, e.nominal, e.speeds, e.lengths_case(0.03), modes);
  state.SetComplexityN(links);
}
BENCHMARK(BM_ChainMonteCarloSample)
    ->RangeMultiplier(2)
    ->Range(2, 64)
    ->Unit(benchmark::kMillisecond)
    ->Complexity();

// 7. Cost of a first-order point against the number of design variables (1..12; past the
// plugin's parameter count they repeat, which a study may do and which costs the same): the
// equilibrium from the previous speed's, linearisation, modes and sensitivities, as in 1 and 5.
// The summary fits the slope per added variable and states it in residual passes (8).
template <class E>
void first_order_variables(benchmark::State& state, const E& e, double speed, double step) {
  const Model& model = *e.model;
  Workspace ws;
  const Equilibrium previous = e.equilibrium_at(ws, speed - step);
  std::vector<std::size_t> vars;
  for (std::int64_t i = 0; i < state.range(0); ++i)
    vars.push_back(static_cast<std::size_t>(i) % e.nominal.size());
  double f = 0.0;
  Equilibrium eq;
  Linearisation lin;
  Eigen::MatrixXd work;
  ModalResult modal;
  Sensitivity sens;
  for (auto _ : state) {
    first_order_point(model, ws, e.nominal, speed, previous, {}, vars, eq, lin, work, modal, sens);
    f = sens.dfrequency.size() ? sens.dfrequency(0, 0) : 0.0;
    benchmark::DoNotOptimize(f);
    benchmark::ClobberMemory();
  }
  state.SetComplexityN(state.range(0));
}
void BM_FirstOrderVariables_double_pendulum(benchmark::State& state) {
  if (const Env* e = env_or_skip(state)) first_order_variables(state, *e, 5.0, kStep);
}
void BM_FirstOrderVariables_governor(benchmark::State& state) {
  if (const GovernorEnv* e = env_or_skip<GovernorEnv>(state))
    first_order_variables(state, *e, 12.0, kGovernorStep);
}
BENCHMARK(BM_FirstOrderVariables_double_pendulum)->DenseRange(1, 12)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FirstOrderVariables_governor)->DenseRange(1, 12)->Unit(benchmark::kMicrosecond);

// 8. One residual pass in double at the nominal equilibrium (the unit of the slope above).
template <class E>
void residual_pass(benchmark::State& state, const E& e, double speed) {
  Workspace ws;
  const Equilibrium eq = e.equilibrium_at(ws, speed);
  Eigen::VectorXd F;
  for (auto _ : state) {
    evaluate_residual(*e.model, ws, e.nominal, speed, eq.q, eq.multipliers, F);
    benchmark::DoNotOptimize(F.data());
    benchmark::ClobberMemory();
  }
}
void BM_ResidualPass_double_pendulum(benchmark::State& state) {
  if (const Env* e = env_or_skip(state)) residual_pass(state, *e, 5.0);
}
void BM_ResidualPass_governor(benchmark::State& state) {
  if (const GovernorEnv* e = env_or_skip<GovernorEnv>(state)) residual_pass(state, *e, 12.0);
}
BENCHMARK(BM_ResidualPass_double_pendulum)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ResidualPass_governor)->Unit(benchmark::kMicrosecond);

// 9. The scalar types on the same kernel: one dynamics_residual pass of the double pendulum at
// its 5 rad/s equilibrium with the 3n = 6 seeds of a full tangent (q, qd, qdd), for the lean
// Lean<double, 8> (8 lanes on the stack, the engine's), Eigen's AutoDiffScalar with
// fixed-maximum derivatives (AD1, up to 36) and with heap derivatives (AD1X), and Ceres' Jet
// (6 and 8 lanes, when Ceres' headers are found). Each with the mechanism's constants in P:
// double (as the engine runs it) or the derivative scalar itself (every constant carrying zero
// lanes, as Eigen's AutoDiffScalar needs: its lanes must all have one length).
template <class S>
constexpr bool kEigenAD = std::is_same_v<S, AD1> || std::is_same_v<S, AD1X>;

template <class S, class P>
void BM_KernelScalar(benchmark::State& state) {
  const Env* e = env_or_skip(state);
  if (!e) return;
  const Model& model = *e->model;
  Workspace ws;
  const Equilibrium eq = e->equilibrium_at(ws, 5.0);
  const std::size_t n = model.coordinates();
  const int seeds = static_cast<int>(3 * n);
  auto lift = [&](double x) {
    if constexpr (kEigenAD<P>)
      return P(x, P::DerType::Zero(seeds));
    else
      return P(x);
  };
  auto seed = [&](double x, int k) {
    if constexpr (kEigenAD<S>)
      return S(x, seeds, k);
    else if constexpr (std::is_same_v<S, Fwd>)
      return S(x, k, 1.0);
    else
      return S(x, k);  // Ceres' Jet
  };
  std::vector<P> params, nodes;
  std::vector<S> q(n), qd(n), qdd(n), lambda, out(n);
  for (double x : e->nominal) params.push_back(lift(x));
  Mechanism<P> mech;
  detail::instantiate<P>(model.tape(), model.mechanism_template(), std::span<const P>(params),
                         nodes, lift, mech);
  KinematicScratch<S> kin;
  for (std::size_t i = 0; i < n; ++i) {
    const int k = static_cast<int>(i);
    q[i] = seed(eq.q(k), k);
    qd[i] = seed(0.0, static_cast<int>(n) + k);
    qdd[i] = seed(0.0, 2 * static_cast<int>(n) + k);
  }
  for (auto _ : state) {
    dynamics_residual<S, P>(mech, model.topology(), 5.0, q, qd, qdd, lambda, out, kin);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetLabel(std::to_string(seeds) + " seeds");
}
void BM_KernelScalar_lean8_double_constants(benchmark::State& state) {
  BM_KernelScalar<Fwd, double>(state);
}
void BM_KernelScalar_lean8_lean_constants(benchmark::State& state) {
  BM_KernelScalar<Fwd, Fwd>(state);
}
void BM_KernelScalar_eigen_fixed36(benchmark::State& state) { BM_KernelScalar<AD1, AD1>(state); }
void BM_KernelScalar_eigen_dynamic(benchmark::State& state) { BM_KernelScalar<AD1X, AD1X>(state); }
BENCHMARK(BM_KernelScalar_lean8_double_constants)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_KernelScalar_lean8_lean_constants)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_KernelScalar_eigen_fixed36)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_KernelScalar_eigen_dynamic)->Unit(benchmark::kMicrosecond);
#ifdef SPINVAR_HAVE_CERES_JET
template <int N>
using Jet = ceres::Jet<double, N>;
void BM_KernelScalar_jet6_double_constants(benchmark::State& state) {
  BM_KernelScalar<Jet<6>, double>(state);
}
void BM_KernelScalar_jet6_jet_constants(benchmark::State& state) {
  BM_KernelScalar<Jet<6>, Jet<6>>(state);
}
void BM_KernelScalar_jet8_double_constants(benchmark::State& state) {
  BM_KernelScalar<Jet<8>, double>(state);
}
BENCHMARK(BM_KernelScalar_jet6_double_constants)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_KernelScalar_jet6_jet_constants)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_KernelScalar_jet8_double_constants)->Unit(benchmark::kMicrosecond);
#endif

// Forwards to the reporter --benchmark_format asks for and keeps the runs for the summary.
class Recorder : public benchmark::BenchmarkReporter {
 public:
  explicit Recorder(std::unique_ptr<benchmark::BenchmarkReporter> inner)
      : inner_(std::move(inner)) {}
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
      const std::string key =
          r.run_name.function_name + (r.run_name.args.empty() ? "" : "/" + r.run_name.args);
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
    const auto per_point =
        t ? std::optional<double>(*t / static_cast<double>(kSpeeds)) : std::nullopt;
    line(std::string("Monte Carlo sample, ") + name, cell(t, 1e3, 3), "ms",
         "per (sample, speed) point " + cell(per_point, 1e6, 2) + " us, " +
             vs_target(per_point ? std::optional<double>(*per_point * 1e6) : std::nullopt,
                       kTargetMonteCarloPointMicros, "us"));
    if (t)
      predicted += 3000.0 * *t;
    else
      all_cases = false;
  }
  if (all_cases)
    line("  => 3 x 3000 samples, one thread", fixed(predicted, 2), "s",
         "(prediction from the above)");

  std::optional<double> study[3];
  for (int th : {1, 2}) {
    const std::string key = "BM_PaperStudy/threads:" + std::to_string(th);
    study[th] = rec.seconds(key);
    line("paper study, threads=" + std::to_string(th), cell(study[th], 1.0, 2), "s",
         vs_target(study[th], kTargetStudySeconds, "s"));
    const auto fo = rec.counter(key, "first_order_s");
    const auto mc = rec.counter(key, "monte_carlo_s");
    const auto ratio = rec.counter(key, "mc/fo");
    line("  first order / Monte Carlo (StudyResult)", cell(fo, 1.0, 4) + " / " + cell(mc, 1.0, 2),
         "s", "paper " + fixed(kPaperFirstOrder) + " s / " + fixed(kPaperMonteCarlo, 0) + " s");
    line("  Monte Carlo / first order time ratio", cell(ratio, 1.0, 1), "",
         "paper " + fixed(kPaperRatio, 0) +
             (ratio ? " (" + fixed(*ratio / kPaperRatio, 2) + "x the paper's)" : std::string()));
  }
  line("speedup, threads=1 / threads=2",
       study[1] && study[2] ? fixed(*study[1] / *study[2], 2) : "-", "x", "ideal 2");

  std::fprintf(out, "%s\n", std::string(100, '-').c_str());
  std::fprintf(out, "governor (closed loops, 3 coordinates, 1 degree of freedom)\n");
  for (const char* name : {"near_critical_12rad_s", "fast_25rad_s"}) {
    const auto t = rec.seconds(std::string("BM_GovernorFirstOrderPoint/") + name);
    line(std::string("first-order point, ") + name, cell(t, 1e6, 2), "us",
         vs_target(t ? std::optional<double>(*t * 1e6) : std::nullopt, kTargetGovernorPointMicros,
                   "us"));
  }
  {
    const auto t = rec.seconds("BM_GovernorMonteCarloSample/spring_T3");
    const auto per_point =
        t ? std::optional<double>(*t / static_cast<double>(kGovernorSpeeds)) : std::nullopt;
    line("Monte Carlo sample, spring_T3", cell(t, 1e3, 3), "ms",
         "per (sample, speed) point " + cell(per_point, 1e6, 2) + " us, " +
             vs_target(per_point ? std::optional<double>(*per_point * 1e6) : std::nullopt,
                       kTargetGovernorMonteCarloPointMicros, "us"));
    if (t)
      line("  => 4 x 3 x 3000 samples, one thread", fixed(4 * 3 * 3000.0 * *t, 2), "s",
           "(prediction from spring_T3)");
  }
  std::optional<double> governor[3];
  for (int th : {1, 2}) {
    const std::string key = "BM_GovernorPaperStudy/threads:" + std::to_string(th);
    governor[th] = rec.seconds(key);
    if (th == 1 && !governor[th]) {
      line("paper study (4 studies), threads=1", "-", "s",
           slow_runs() ? "" : "not run: set SPINVAR_BENCH_SLOW=1 (about 4 min)");
      continue;
    }
    line("paper study (4 studies), threads=" + std::to_string(th), cell(governor[th], 1.0, 2), "s",
         vs_target(governor[th], kTargetGovernorStudySeconds, "s"));
    const auto fo = rec.counter(key, "first_order_s");
    const auto mc = rec.counter(key, "monte_carlo_s");
    const auto ratio = rec.counter(key, "mc/fo");
    line("  first order / Monte Carlo (summed)", cell(fo, 1.0, 4) + " / " + cell(mc, 1.0, 2), "s",
         "paper " + fixed(kPaperGovernorFirstOrder) + " s / " + fixed(kPaperGovernorMonteCarlo, 0) +
             " s");
    line("  Monte Carlo / first order time ratio (summed)", cell(ratio, 1.0, 1), "",
         "paper " + fixed(kPaperGovernorRatio, 0) +
             (ratio ? " (" + fixed(*ratio / kPaperGovernorRatio, 2) + "x the paper's)"
                    : std::string()));
  }
  if (governor[1])
    line("speedup, threads=1 / threads=2",
         governor[2] ? fixed(*governor[1] / *governor[2], 2) : "-", "x", "ideal 2");
  std::fprintf(out, "%s\n", std::string(100, '-').c_str());
  std::fprintf(out, "first-order point against design variables: t = a + b N, N = 1..12\n");
  for (const char* plugin : {"double_pendulum", "governor"}) {
    // Least squares over the N that ran.
    double sn = 0, st = 0, snn = 0, snt = 0, count = 0;
    for (int N = 1; N <= 12; ++N) {
      const auto t =
          rec.seconds(std::string("BM_FirstOrderVariables_") + plugin + "/" + std::to_string(N));
      if (!t) continue;
      sn += N;
      st += *t;
      snn += N * N;
      snt += N * *t;
      count += 1;
    }
    if (count < 2) continue;
    const double b = (count * snt - sn * st) / (count * snn - sn * sn), a = (st - b * sn) / count;
    const auto residual = rec.seconds(std::string("BM_ResidualPass_") + plugin);
    line(std::string(plugin) + ": slope b per variable", fixed(b * 1e6, 3), "us",
         "a = " + fixed(a * 1e6, 2) + " us; one residual pass " + cell(residual, 1e6, 3) + " us" +
             (residual ? " (b = " + fixed(b / *residual, 2) + " passes)" : std::string()));
  }
  std::fprintf(out, "scalar types, one 6-seed kernel pass of the double pendulum\n");
  for (const char* name :
       {"BM_KernelScalar_lean8_double_constants", "BM_KernelScalar_lean8_lean_constants",
        "BM_KernelScalar_eigen_fixed36", "BM_KernelScalar_eigen_dynamic",
        "BM_KernelScalar_jet6_double_constants", "BM_KernelScalar_jet6_jet_constants",
        "BM_KernelScalar_jet8_double_constants"}) {
    const auto t = rec.seconds(name);
    if (t) line(name, fixed(*t * 1e6, 3), "us", "");
  }
  std::fprintf(out, "%s\n", std::string(100, '-').c_str());
}

}  // namespace

int main(int argc, char** argv) {
  bool console = true;
  Recorder recorder(make_display_reporter(argc, argv, &console));
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  std::string error;
  if (!env(&error))
    std::fprintf(stderr, "spinvar_bench: cannot load plugin '%s': %s\n", kPlugin, error.c_str());
  if (!env<GovernorEnv>(&error))
    std::fprintf(stderr, "spinvar_bench: cannot load plugin '%s': %s\n", kGovernor, error.c_str());
  std::fflush(stdout);
  benchmark::RunSpecifiedBenchmarks(&recorder);
  benchmark::Shutdown();
  std::cout.flush();
  // With a machine-readable format on stdout, the summary goes to stderr.
  print_summary(recorder, console ? stdout : stderr);
  return 0;
}
