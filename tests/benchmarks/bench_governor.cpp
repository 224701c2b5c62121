// The governor (paper section 4, Fig. 9): a first-order point, a Monte Carlo sample, the four
// paper studies.
#include "benchmarks/bench.hpp"

namespace spinvar::bench {
namespace {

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

}  // namespace
}  // namespace spinvar::bench
