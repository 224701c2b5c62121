#pragma once
// Per-thread scratch: mechanisms for each scalar, so a sweep allocates nothing per point.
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
  std::vector<S> params, q, qd, qdd, lambda, out, constraint;
  KinematicScratch<S> kin;
};

struct Workspace {
  ScalarWorkspace<double> d;
  ScalarWorkspace<AD1> a1;
  ScalarWorkspace<AD2> a2;
};

}  // namespace spinvar
