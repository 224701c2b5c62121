#pragma once
// Per-thread scratch: mechanisms for each scalar, so a sweep allocates nothing per point.
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "spinvar/kernel/autodiff.hpp"
#include "spinvar/model/mechanism.hpp"

namespace spinvar {

// Positions in X, motion and forces in S: X is Plain where only rates and accelerations are
// seeded, so that the positions carry no lanes.
template <class S, class X = S>
struct KinematicScratch {
  std::vector<Mat3<X>> R;
  std::vector<Vec3<X>> r, c;
  std::vector<Vec3<S>> w, v, alpha, a, F, N;
  void resize(std::size_t n) {
    if (R.size() == n) return;  // the common case, every pass: no calls
    for (auto* x : {&w, &v, &alpha, &a, &F, &N}) x->resize(n);
    r.resize(n);
    c.resize(n);
    R.resize(n);
  }
};

// Coordinates, rates, accelerations and multipliers in S; the parameters and with them the
// mechanism's constants in P (double where no parameter is seeded), so that a constant carries
// no derivative lanes of its own.
template <class S, class P = S, class X = S>
struct ScalarWorkspace {
  using Scalar = S;
  using Param = P;
  Mechanism<P> mechanism;
  std::vector<P> params, nodes;
  std::vector<X> q;
  std::vector<S> qd, qdd, lambda, out, constraint;
  KinematicScratch<S, X> kin;
  // What `mechanism` was last built for (model id, parameter values, seed count), so that
  // repeated evaluations at the same parameters (a Newton solve) build it once.
  std::uint64_t built_model = 0;
  int built_seeds = -1;
  std::vector<double> built_params;
};

// Scratch of a later step of the flow, of one type only that step knows, made on first use. A
// copy starts empty: scratch is never shared between workspaces.
class StepScratch {
 public:
  StepScratch() = default;
  StepScratch(const StepScratch&) {}
  StepScratch& operator=(const StepScratch&) { return *this; }
  StepScratch(StepScratch&&) noexcept = default;
  StepScratch& operator=(StepScratch&&) noexcept = default;
  ~StepScratch() = default;
  template <class T>
  T& get() {
    if (!p_) {
      p_ = Holder(new T(), [](void* x) { delete static_cast<T*>(x); });
      type_ = &tag<T>;
    }
    if (type_ != &tag<T>) throw std::logic_error("StepScratch: asked for another type");
    return *static_cast<T*>(p_.get());
  }

 private:
  template <class T>
  static constexpr char tag = 0;  // its address names T
  using Holder = std::unique_ptr<void, void (*)(void*)>;
  Holder p_{nullptr, [](void*) {}};
  const char* type_ = nullptr;
};

namespace detail {
// The one of a8, a4, a2, a1 for W = 8, 4, 2 or 1 lanes.
template <int W, class A8, class A4, class A2, class A1>
auto& by_width(A8& a8, A4& a4, A2& a2, A1& a1) {
  if constexpr (W == 8)
    return a8;
  else if constexpr (W == 4)
    return a4;
  else if constexpr (W == 2)
    return a2;
  else
    return a1;
}
}  // namespace detail

struct Workspace {
  ScalarWorkspace<double> d;
  // First derivatives along coordinates, rates and accelerations, at constant parameters: a pass
  // of 8, 4, 2 or 1 seeds.
  ScalarWorkspace<Fwd, double> f;
  ScalarWorkspace<FwdOf<4>, double> f4;
  ScalarWorkspace<FwdOf<2>, double> f2;
  ScalarWorkspace<FwdOf<1>, double> f1;
  // Along rates and accelerations only, the positions Plain: as many lanes.
  ScalarWorkspace<Fwd, double, Plain> m;
  ScalarWorkspace<FwdOf<4>, double, Plain> m4;
  ScalarWorkspace<FwdOf<2>, double, Plain> m2;
  ScalarWorkspace<FwdOf<1>, double, Plain> m1;
  // Along parameters, as many lanes.
  ScalarWorkspace<Fwd> fp;
  ScalarWorkspace<FwdOf<4>> fp4;
  ScalarWorkspace<FwdOf<2>> fp2;
  ScalarWorkspace<FwdOf<1>> fp1;
  // Contracted second derivatives, four, two or one variable a pass.
  ScalarWorkspace<Hyper, VarOf<kVarLanes>> h;
  ScalarWorkspace<Hyper2, VarOf<2>> h2;
  ScalarWorkspace<Hyper1, VarOf<1>> h1;
  std::vector<double> directions;  // their outer seeds
  StepScratch equilibrium;         // Newton's and the stability check's buffers (equilibrium.cpp)
  StepScratch reduction;           // the split's LU and QR (reduction.cpp)
  StepScratch modal;               // the eigensolvers and the tracking's buffers (modal.cpp)
  StepScratch sample;              // a Monte Carlo sample's results, reused (monte_carlo.cpp)
  StepScratch sensitivity;         // the sensitivities' buffers (sensitivity.cpp)

  template <int W>
  auto& forward() {
    return detail::by_width<W>(f, f4, f2, f1);
  }
  template <int W>
  auto& motion() {
    return detail::by_width<W>(m, m4, m2, m1);
  }
  template <int W>
  auto& forward_params() {
    return detail::by_width<W>(fp, fp4, fp2, fp1);
  }
  template <class H>
  auto& hyper() {
    if constexpr (std::is_same_v<H, Hyper>)
      return h;
    else if constexpr (std::is_same_v<H, Hyper2>)
      return h2;
    else
      return h1;
  }
};

}  // namespace spinvar
