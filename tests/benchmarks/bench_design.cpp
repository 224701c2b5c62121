// The design studies' optimisations, gradient-based and derivative-free.
#include "benchmarks/bench.hpp"

namespace spinvar::bench {
namespace {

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

}  // namespace
}  // namespace spinvar::bench
