// The derivatives along the parameters at fixed coordinates (the parameter Jacobian).
#include <algorithm>
#include <complex>
#include <type_traits>
#include <vector>

#include "kernel/tangent.hxx"
#include "spinvar/kernel/dynamics.hpp"
#include "spinvar/kernel/tangent.hpp"

namespace spinvar {

using namespace tangent_detail;

namespace {

// Columns [start, start + count) of evaluate_parameter_jacobian, in W lanes.
template <int W>
void parameter_pass(const Model& model, Workspace& ws, std::span<const double> params, double speed,
                    const Eigen::VectorXd& q, const Eigen::VectorXd& lambda,
                    std::span<const std::size_t> vars, std::size_t start, std::size_t count,
                    Eigen::MatrixXd& Fb, Eigen::MatrixXd& Phib) {
  using F = FwdOf<W>;
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  auto& w = ws.forward_params<W>();
  prepare(w, n, m);
  w.params.resize(params.size());
  for (std::size_t j = 0; j < params.size(); ++j) w.params[j] = F(params[j]);
  // Added, not assigned: a variable listed twice gets both seeds (both columns).
  for (std::size_t l = 0; l < count; ++l) w.params[vars[start + l]].d[l] += 1.0;
  build(model, w);
  set_state(w, q, lambda);
  dynamics_residual<F>(w.mechanism, model.topology(), speed, w.q, w.qd, w.qdd, w.lambda, w.out,
                       w.kin);
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t l = 0; l < count; ++l)
      Fb(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(start + l)) = w.out[r].d[l];
  if (m == 0) return;
  constraint_residual<F>(w.mechanism, model.topology(), w.q, w.constraint, w.kin, true);
  for (std::size_t r = 0; r < m; ++r)
    for (std::size_t l = 0; l < count; ++l)
      Phib(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(start + l)) =
          w.constraint[r].d[l];
}

}  // namespace

void evaluate_parameter_jacobian(const Model& model, Workspace& ws, std::span<const double> params,
                                 double speed, const Eigen::VectorXd& q,
                                 const Eigen::VectorXd& lambda, std::span<const std::size_t> vars,
                                 Eigen::MatrixXd& Fb, Eigen::MatrixXd& Phib) {
  const std::size_t n = model.coordinates(), m = constraints_of(model);
  Fb.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(vars.size()));
  Phib.resize(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(vars.size()));
  for_each_pass(vars.size(), [&](auto w, std::size_t start, std::size_t count) {
    parameter_pass<decltype(w)::value>(model, ws, params, speed, q, lambda, vars, start, count, Fb,
                                       Phib);
  });
}

}  // namespace spinvar
