#pragma once
// What the tangent's passes share (internal): the workspace's buffers sized and the mechanism
// built for a pass's scalars, the state set, and passes split by lane width.
#include <Eigen/Dense>
#include <algorithm>
#include <cstddef>
#include <span>
#include <type_traits>
#include <vector>

#include "model/instantiate.hpp"
#include "spinvar/kernel/dynamics.hpp"
#include "spinvar/kernel/tangent.hpp"

namespace spinvar::tangent_detail {

template <class W>
void prepare(W& w, std::size_t n, std::size_t m) {
  if (w.q.size() == n && w.lambda.size() == m) return;  // sized by the last call
  w.q.resize(n);
  w.qd.resize(n);
  w.qdd.resize(n);
  w.out.resize(n);
  w.lambda.resize(m);
  w.constraint.resize(m);
}

// The mechanism at the parameters in w.params (constants lifted to the parameter scalar with
// zero lanes).
template <class W>
void build(const Model& model, W& w) {
  using P = typename W::Param;
  detail::instantiate<P>(
      model.tape(), model.mechanism_template(), std::span<const P>(w.params), w.nodes,
      [](double x) { return P(x); }, w.mechanism);
  w.built_model = 0;  // possibly seeded parameters: not reusable
}

// The mechanism at constant parameters p (no parameter seeds), built only if the workspace does
// not hold it already.
template <class W>
void build_at(const Model& model, W& w, std::span<const double> p) {
  using P = typename W::Param;
  if (w.built_model == model.id() &&
      std::equal(p.begin(), p.end(), w.built_params.begin(), w.built_params.end()))
    return;
  w.params.resize(p.size());
  for (std::size_t j = 0; j < p.size(); ++j) w.params[j] = P(p[j]);
  build(model, w);
  w.built_model = model.id();
  w.built_params.assign(p.begin(), p.end());
}

// A pass's unseeded state at (q, lambda): the positions in the workspace's position scalar, the
// multipliers in its scalar, rates and accelerations zero (w sized by prepare).
template <class W>
void set_state(W& w, const Eigen::VectorXd& q, const Eigen::VectorXd& lambda) {
  using S = typename std::decay_t<decltype(w.qd)>::value_type;
  using X = typename std::decay_t<decltype(w.q)>::value_type;
  for (std::size_t i = 0; i < w.lambda.size(); ++i)
    w.lambda[i] = S(lambda(static_cast<Eigen::Index>(i)));
  for (std::size_t i = 0; i < w.q.size(); ++i) {
    w.q[i] = X(q(static_cast<Eigen::Index>(i)));
    w.qd[i] = S(0.0);
    w.qdd[i] = S(0.0);
  }
}

// f(std::integral_constant<int, W>{}, start, count) for each first-derivative pass over `seeds`
// seeds, in order: W = 8, 4, 2 or 1 lanes, the narrowest its remaining seeds fill. A pass costs
// about (lanes + 1) double evaluations, so 5 or 6 seeds take 4 + 1 or 4 + 2 rather than 8.
template <class F>
void for_each_pass(std::size_t seeds, F&& f) {
  for (std::size_t start = 0; start < seeds;) {
    const std::size_t left = seeds - start;
    const std::size_t width = left >= 7 ? 8 : left >= 3 ? 4 : left;
    const std::size_t count = std::min(width, left);
    switch (width) {
      case 8:
        f(std::integral_constant<int, 8>{}, start, count);
        break;
      case 4:
        f(std::integral_constant<int, 4>{}, start, count);
        break;
      case 2:
        f(std::integral_constant<int, 2>{}, start, count);
        break;
      default:
        f(std::integral_constant<int, 1>{}, start, count);
    }
    start += count;
  }
}

inline std::size_t constraints_of(const Model& model) {
  return static_cast<std::size_t>(model.topology().constraints);
}

}  // namespace spinvar::tangent_detail
