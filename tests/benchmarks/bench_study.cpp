// The first-order point a user runs: a first-order-only sweep through `spinvar run`, per point
// from the JSON's timings, with and without the validity indicator (its own timing line); and
// where the time of such a point goes, each step of the sweep timed on its own over the same
// speeds.
// The studies are tests/benchmarks/studies/first_order_<plugin>.json: one mode, 401 speeds.
#include <fstream>
#include <iterator>

#include "analysis/stability.hpp"
#include "benchmarks/bench.hpp"
#include "spinvar/analysis/evaluator.hpp"
#include "spinvar/methods/method.hpp"
#include "spinvar/methods/method_context.hpp"
#include "spinvar/uncertainty/contributions.hpp"

namespace spinvar::bench {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The benchmark study of `plugin` and its model, loaded once.
struct StudyEnv {
  PluginRegistry registry;
  std::shared_ptr<const Model> model;
  std::optional<Study> study;
  std::string error;

  explicit StudyEnv(const std::string& plugin) {
    const fs::path file =
        source_dir() / "tests" / "benchmarks" / "studies" / ("first_order_" + plugin + ".json");
    try {
      const ParametersOf parameters_of = [&](const std::string& name) {
        model = std::make_shared<const Model>(registry.load(name));
        return model->parameters();
      };
      study = load_study(file, parameters_of);
    } catch (const std::exception& ex) {
      error = "cannot load " + file.string() + ": " + ex.what();
    }
  }
  std::size_t points() const { return study->speeds.size() * study->modes.size(); }
};

const StudyEnv* study_env(benchmark::State& state, const std::string& plugin) {
  static std::map<std::string, std::unique_ptr<StudyEnv>> envs;
  auto& e = envs[plugin];
  if (!e) e = std::make_unique<StudyEnv>(plugin);
  if (!e->error.empty()) {
    state.SkipWithError(e->error.c_str());
    return nullptr;
  }
  return e.get();
}

// 8. The study as a user runs it: `spinvar run STUDY --threads 1` (the program beside this one,
// a fresh process each iteration), per point from its JSON's timings: first_order_us the
// first-order line (the indicator's own line not in it), indicator_us the indicator's line,
// with_indicator_us their sum; wall time, as the JSON's "seconds" (its CPU time beside it).
void BM_StudyFirstOrderPoint(benchmark::State& state, const char* plugin) {
  const StudyEnv* e = study_env(state, plugin);
  if (!e) return;
  const fs::path program = binary_dir() / "spinvar";
  const fs::path out = fs::temp_directory_path() / ("spinvar_bench_" + std::to_string(getpid()));
  const std::string command = "'" + program.string() + "' run '" + e->study->file.string() +
                              "' --out '" + out.string() +
                              "' --threads 1 -q --no-plots > /dev/null";
  double fo = 0, indicator = 0, fo_cpu = 0, indicator_cpu = 0;
  for (auto _ : state) {
    if (std::system(command.c_str()) != 0) {
      state.SkipWithError(("failed: " + command).c_str());
      return;
    }
    std::ifstream in(out / (e->study->name + ".json"));
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const boost::json::value summary = boost::json::parse(text);
    for (const boost::json::value& t : summary.at("timings").as_array()) {
      const double wall = t.at("seconds").to_number<double>();
      const double cpu = t.at("cpu_seconds").to_number<double>();
      if (t.at("method") == "first_order") fo += wall, fo_cpu += cpu;
      if (t.at("method") == "first_order_validity") indicator += wall, indicator_cpu += cpu;
    }
  }
  std::error_code ec;
  fs::remove_all(out, ec);
  const double n =
      1e-6 * static_cast<double>(state.iterations()) * static_cast<double>(e->points());
  state.counters["first_order_us"] = fo / n;
  state.counters["indicator_us"] = indicator / n;
  state.counters["with_indicator_us"] = (fo + indicator) / n;
  state.counters["cpu_first_order_us"] = fo_cpu / n;
  state.counters["cpu_indicator_us"] = indicator_cpu / n;
  state.SetLabel(e->study->name + ", " + std::to_string(e->points()) + " points");
}
BENCHMARK_CAPTURE(BM_StudyFirstOrderPoint, double_pendulum, "double_pendulum")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(20);
BENCHMARK_CAPTURE(BM_StudyFirstOrderPoint, governor, "governor")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(20);

// 9. Where the time of that point goes, us per point, each step timed on its own over the study's
// speeds as the sweep runs it (one thread): the nominal path (of which its stability checks and
// the mode tracking, each timed again alone), the sensitivities, and the first-order method's run
// for the case (of which the validity indicator, from the run's own account, and the moments and
// contributions, timed again alone); bookkeeping is what run_study's first-order time (with the
// indicator) has beyond these.
void BM_StudyFirstOrderBreakdown(benchmark::State& state, const char* plugin) {
  const StudyEnv* e = study_env(state, plugin);
  if (!e) return;
  const Model& model = *e->model;
  const Study& s = *e->study;
  const ToleranceCase& c = s.cases.front();
  std::vector<std::size_t> vars;
  for (const Tolerance& t : c.tolerances) vars.push_back(t.parameter);
  std::sort(vars.begin(), vars.end());
  std::vector<std::size_t> at(s.speeds.size());
  for (std::size_t i = 0; i < at.size(); ++i) at[i] = i;
  const Eigen::MatrixXd cov = covariance(c);
  const Method* fo = find_method("first_order");
  RunOptions opt;
  opt.threads = 1;

  double path_s = 0, stability_s = 0, tracking_s = 0, sens_s = 0, method_s = 0, indicator_s = 0,
         moments_s = 0, contributions_s = 0, study_s = 0;
  for (auto _ : state) {
    Workspace ws;
    Clock::time_point t = Clock::now();
    NominalPath path = follow_path(model, ws, s.parameters, s.speeds, opt.equilibrium);
    path_s += since(t);

    detail::StabilityScratch scratch;
    std::shared_ptr<const Spectrum> spectrum;
    t = Clock::now();
    for (const Equilibrium& eq : path.equilibria)
      if (eq.status != Status::no_equilibrium)
        benchmark::DoNotOptimize(check_stability(
            eq.tangent, eq.reduction, opt.equilibrium.stability_tolerance, scratch, spectrum));
    stability_s += since(t);

    ModalResult current;
    for (std::size_t i = 1; i < path.modal.size(); ++i) {
      current = path.modal[i];
      t = Clock::now();
      benchmark::DoNotOptimize(track_modes(path.modal[i - 1], current, ws.modal));
      tracking_s += since(t);
    }

    t = Clock::now();
    add_sensitivities(model, ws, s.parameters, path, vars, at, false);
    sens_s += since(t);

    const MethodContext context{model,           s.parameters, s.speeds, s.modes,     path,
                                opt.equilibrium, nullptr,      nullptr,  s.quantities};
    t = Clock::now();
    const MethodOutput out = fo->run(context, c, {});
    method_s += since(t);
    for (const MethodPart& p : out.parts) indicator_s += p.seconds;

    // Each row's gradient, then its moment and its contributions from it.
    auto each_row = [&](const auto& f) {
      const Clock::time_point t0 = Clock::now();
      for (std::size_t i = 0; i < s.speeds.size(); ++i)
        for (int mode : s.modes) {
          const auto m = static_cast<Eigen::Index>(mode);
          const Sensitivity& sn = path.sensitivities[i];
          if (sn.dfrequency.rows() <= m) continue;
          const Eigen::VectorXd g = sn.dfrequency.row(m).transpose();
          f(g);
        }
      return since(t0);
    };
    moments_s += each_row([&](const Eigen::VectorXd& g) {
      benchmark::DoNotOptimize(first_order_moment(1.0, g, cov, Status::ok));
    });
    contributions_s += each_row(
        [&](const Eigen::VectorXd& g) { benchmark::DoNotOptimize(contributions(g, cov)); });

    const StudyResult r = run_study(model, s, opt);
    const MethodTiming* f = timing(r, "first_order");
    const MethodTiming* v = timing(r, "first_order_validity");
    study_s += (f ? f->seconds : 0.0) + (v ? v->seconds : 0.0);
  }
  const double n =
      1e-6 * static_cast<double>(state.iterations()) * static_cast<double>(e->points());
  state.counters["path"] = path_s / n;
  state.counters["stability"] = stability_s / n;
  state.counters["tracking"] = tracking_s / n;
  state.counters["sensitivities"] = sens_s / n;
  state.counters["method"] = method_s / n;
  state.counters["indicator"] = indicator_s / n;
  state.counters["moments"] = moments_s / n;
  state.counters["contributions"] = contributions_s / n;
  state.counters["study"] = study_s / n;
  state.counters["bookkeeping"] = (study_s - path_s - sens_s - method_s) / n;
  state.SetLabel(s.name + ", us per point (wall)");
}
BENCHMARK_CAPTURE(BM_StudyFirstOrderBreakdown, double_pendulum, "double_pendulum")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_StudyFirstOrderBreakdown, governor, "governor")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace spinvar::bench
