#pragma once
// Per-thread scratch: mechanisms for each scalar, so a sweep allocates nothing per point.
#include <cstdint>
#include <type_traits>
#include <vector>

#include "spinvar/autodiff.hpp"
#include "spinvar/mechanism.hpp"

namespace spinvar {

template <class S>
struct KinematicScratch {
  std::vector<Mat3<S>> R;
  std::vector<Vec3<S>> r, w, v, alpha, a, c, F, N;
  void resize(std::size_t n) {
    for (auto* x : {&r, &w, &v, &alpha, &a, &c, &F, &N}) x->resize(n);
    R.resize(n);
  }
};

template <class S>
struct ScalarWorkspace {
  Mechanism<S> mechanism;
  std::vector<S> params, nodes, q, qd, qdd, lambda, out, constraint;
  KinematicScratch<S> kin;
  // What `mechanism` was last built for (model id, parameter values, seed count), so that
  // repeated evaluations at the same parameters (a Newton solve) build it once.
  std::uint64_t built_model = 0;
  int built_seeds = -1;
  std::vector<double> built_params;
};

struct Workspace {
  ScalarWorkspace<double> d;
  ScalarWorkspace<Fwd> f;          // first derivatives, kLanes seeds a pass
  ScalarWorkspace<Hyper> h;        // contracted second derivatives, four variables a pass
  ScalarWorkspace<Hyper2> h2;      // two
  ScalarWorkspace<Hyper1> h1;      // one
  std::vector<double> directions;  // their outer seeds

  template <class H>
  ScalarWorkspace<H>& hyper() {
    if constexpr (std::is_same_v<H, Hyper>)
      return h;
    else if constexpr (std::is_same_v<H, Hyper2>)
      return h2;
    else
      return h1;
  }
};

}  // namespace spinvar
