// The kernel: the cost of a first-order point per design variable, one residual pass, and the
// derivative scalars compared.
#include "benchmarks/bench.hpp"

namespace spinvar::bench {
namespace {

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

}  // namespace
}  // namespace spinvar::bench
