#pragma once
// What the benchmarks of spinvar_bench share (tests/benchmarks/): the studies' grids, targets and
// the paper's timing tables, the shipped plugins loaded once, a sweep's first-order point and the
// Monte Carlo sample loop.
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
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "kernel/dynamics.hxx"  // the kernel, for scalars the library lacks
#include "model/instantiate.hpp"
#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/analysis/tracking.hpp"
#include "spinvar/analysis/moments.hpp"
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
#include "spinvar/uncertainty/monte_carlo.hpp"
#include "support/allocation_count.hpp"  // allocations per Monte Carlo point

namespace spinvar::bench {

namespace fs = std::filesystem;
using namespace spinvar;

inline constexpr const char* kPlugin = "double_pendulum";
inline constexpr std::size_t kSpeeds = 201;  // the paper's grid, 0..10 rad/s
inline constexpr double kMaxSpeed = 10.0;
inline constexpr double kStep = kMaxSpeed / static_cast<double>(kSpeeds - 1);  // 0.05 rad/s
inline constexpr int kModes[] = {0, 1};  // modes 1 and 2, 0-based

// Targets and the paper's timing table (double pendulum).
// (targets: first-order point <= 8 us, Monte Carlo (sample, speed) point <= 3 us, study <= 5 s)
inline constexpr double kTargetPointMicros = 8.0;
inline constexpr double kTargetMonteCarloPointMicros = 3.0;
inline constexpr double kTargetStudySeconds = 5.0;
inline constexpr double kPaperFirstOrder = 3.297, kPaperMonteCarlo = 3286.0, kPaperRatio = 997.0;

// The governor: the paper's grid 0..30 rad/s, its one mode, the four paper studies run one
// after the other, the targets and the paper's timing table (summed over the four studies).
inline constexpr const char* kGovernor = "governor";
inline constexpr std::size_t kGovernorSpeeds = 121;
inline constexpr double kGovernorMaxSpeed = 30.0;
inline constexpr double kGovernorStep =
    kGovernorMaxSpeed / static_cast<double>(kGovernorSpeeds - 1);  // 0.25 rad/s
inline constexpr int kGovernorModes[] = {0};                       // mode 1, 0-based
inline constexpr const char* kGovernorStudies[] = {"governor_spring", "governor_damping",
                                                   "governor_mass", "governor_length"};
// (targets: point <= 30 us, Monte Carlo point <= 8 us, the four studies <= 25 s)
inline constexpr double kTargetGovernorPointMicros = 30.0;
inline constexpr double kTargetGovernorMonteCarloPointMicros = 8.0;
inline constexpr double kTargetGovernorStudySeconds = 25.0;
inline constexpr double kPaperGovernorFirstOrder = 2.188, kPaperGovernorMonteCarlo = 2525.0,
                        kPaperGovernorRatio = 1154.0;

// SPINVAR_BENCH_SLOW=1 adds the governor studies at one thread.
inline bool slow_runs() {
  const char* s = std::getenv("SPINVAR_BENCH_SLOW");
  return s && std::strcmp(s, "1") == 0;
}

inline fs::path binary_dir() {
  return fs::path(boost::dll::program_location().parent_path().string());
}

inline fs::path source_dir() {
  if (const char* s = std::getenv("SPINVAR_SOURCE_DIR"); s && *s) return fs::path(s);
  return binary_dir() / "..";
}

// The nominal equilibrium at `speed`, reached by continuation along `grid` from rest.
inline Equilibrium continued_to(const Model& model, Workspace& ws, std::span<const double> p,
                                std::span<const double> grid, double speed) {
  std::vector<double> path;
  for (double s : grid)
    if (s <= speed + 1e-12) path.push_back(s);
  return follow_equilibrium(model, ws, p, path).back();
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
    return continued_to(*model, ws, nominal, speeds, speed);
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
    return continued_to(*model, ws, nominal, speeds, speed);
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

inline std::string fixed(double x, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

// What the equilibrium and its first two modes look like, for the benchmark's label.
inline std::string describe(const Equilibrium& eq, const ModalResult& modal) {
  std::string s = std::string(to_string(eq.status)) + (eq.stable ? " stable" : " not stable");
  if (eq.q.size() >= 2) s += ", q=(" + fixed(eq.q(0)) + "," + fixed(eq.q(1)) + ") rad";
  for (std::size_t m = 0; m < modal.modes.size() && m < 2; ++m)
    s += ", w" + std::to_string(m + 1) + "=" + fixed(modal.modes[m].frequency);
  return s;
}

// A sweep's point into results of the last point's sizes: the equilibrium from `previous` (its q
// the guess, its K the chord stiffness), the linearisation, the modes and the sensitivities.
inline void first_order_point(const Model& model, Workspace& ws, std::span<const double> p,
                              double speed, const Equilibrium& previous,
                              const EquilibriumOptions& options, std::span<const std::size_t> vars,
                              Equilibrium& eq, Linearisation& lin, Eigen::MatrixXd& work,
                              ModalResult& modal, Sensitivity& sens) {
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

// 3. One Monte Carlo sample as monte_carlo() does it: draw it, check it, follow the equilibrium
// over the 201 speeds, and linearise, analyse and track the modes at each. Successive
// iterations take successive sample indices (seed 1, as in the study).
// The timed loop shared by the Monte Carlo sample benchmarks: successive iterations take
// successive sample indices (seed 1, as in the studies).
inline void run_samples(benchmark::State& state, const Model& model,
                        std::span<const double> nominal, std::span<const double> speeds,
                        const ToleranceCase& c, std::span<const int> modes) {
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

inline const MethodTiming* timing(const StudyResult& r, const std::string& method) {
  for (const auto& t : r.timings)
    if (t.method == method) return &t;
  return nullptr;
}

}  // namespace spinvar::bench
