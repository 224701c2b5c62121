// The double pendulum (paper section 4): a first-order point, a modal analysis with
// sensitivities, a Monte Carlo sample, the whole paper study.
#include "benchmarks/bench.hpp"

namespace spinvar::bench {
namespace {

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

}  // namespace
}  // namespace spinvar::bench
