// The rotating chain against its number of links.
#include "benchmarks/bench.hpp"

namespace spinvar::bench {
namespace {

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

}  // namespace
}  // namespace spinvar::bench
