#pragma once
// A lean forward-mode scalar: a value and N derivative lanes of compile-time width, kept on the
// stack (no allocation, no expression templates, no run-time size). Nesting gives higher
// derivatives: Lean<Lean<double, E>, T> carries, per operation, the value, E first derivatives
// along the inner directions, T along the outer ones, and the T x E mixed second derivatives
// (a hyper-dual number). Lanes that no seed reached are zero and simply cost their width.
// Layout: the lanes first, so that pairs of lanes load and store as one SSE2 register and no
// copy splits a register across the value and a lane (with the value first, every operation
// stalled on store forwarding: the kernel took 6 times as long, and longer than Eigen's
// AutoDiffScalar). Results return by construction, never through a by-value copy.
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <type_traits>

namespace spinvar {

// Every operation inlined into the kernel: a hyper-dual product left out of line (as GCC's
// size heuristics did) was called through the shared library's PLT and took a quarter of a
// sensitivity's time. Inlining does not change a rounding (no fast-math, no FMA contraction).
#if defined(__GNUC__)
#define SPINVAR_LEAN_INLINE inline __attribute__((always_inline))
#else
#define SPINVAR_LEAN_INLINE inline
#endif

struct LeanNoInit {};

template <class T, int N>
struct Lean {
  std::array<T, N> d;
  T v;

  Lean() : d{}, v{} {}
  explicit Lean(LeanNoInit) {}
  // Implicit from a constant, as the kernels' S(0), S(1), S(speed) need.
  Lean(double x) : d{}, v(x) {}  // NOLINT(google-explicit-constructor)
  Lean(const T& x, int lane, const T& slope) : d{}, v(x) {
    d[static_cast<std::size_t>(lane)] = slope;
  }
  template <class U = T, class = std::enable_if_t<!std::is_same_v<U, double>>>
  Lean(const T& x) : d{}, v(x) {}  // NOLINT(google-explicit-constructor)

  SPINVAR_LEAN_INLINE Lean& operator+=(const Lean& o) {
    for (int i = 0; i < N; ++i) d[i] += o.d[i];
    v += o.v;
    return *this;
  }
  SPINVAR_LEAN_INLINE Lean& operator-=(const Lean& o) {
    for (int i = 0; i < N; ++i) d[i] -= o.d[i];
    v -= o.v;
    return *this;
  }
  SPINVAR_LEAN_INLINE Lean& operator*=(const Lean& o) {
    *this = *this * o;
    return *this;
  }
  SPINVAR_LEAN_INLINE Lean& operator/=(const Lean& o) {
    *this = *this / o;
    return *this;
  }
  SPINVAR_LEAN_INLINE Lean& operator*=(double s) {
    for (int i = 0; i < N; ++i) d[i] *= s;
    v *= s;
    return *this;
  }
};

template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> operator+(const Lean<T, N>& a, const Lean<T, N>& b) {
  Lean<T, N> r{LeanNoInit{}};
  for (int i = 0; i < N; ++i) r.d[i] = a.d[i] + b.d[i];
  r.v = a.v + b.v;
  return r;
}
template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> operator-(const Lean<T, N>& a, const Lean<T, N>& b) {
  Lean<T, N> r{LeanNoInit{}};
  for (int i = 0; i < N; ++i) r.d[i] = a.d[i] - b.d[i];
  r.v = a.v - b.v;
  return r;
}
template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> operator-(const Lean<T, N>& a) {
  Lean<T, N> r{LeanNoInit{}};
  for (int i = 0; i < N; ++i) r.d[i] = -a.d[i];
  r.v = -a.v;
  return r;
}
template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> operator+(const Lean<T, N>& a) {
  return a;
}
template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> operator*(const Lean<T, N>& a, const Lean<T, N>& b) {
  Lean<T, N> r{LeanNoInit{}};
  for (int i = 0; i < N; ++i) r.d[i] = a.d[i] * b.v + a.v * b.d[i];
  r.v = a.v * b.v;
  return r;
}
template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> operator/(const Lean<T, N>& a, const Lean<T, N>& b) {
  // The value divided (as the double kernel does), the lanes by the reciprocal.
  Lean<T, N> r{LeanNoInit{}};
  r.v = a.v / b.v;
  const T inv = T(1.0) / b.v;
  for (int i = 0; i < N; ++i) r.d[i] = (a.d[i] - r.v * b.d[i]) * inv;
  return r;
}
template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> operator*(double s, const Lean<T, N>& a) {
  Lean<T, N> r{LeanNoInit{}};
  for (int i = 0; i < N; ++i) r.d[i] = a.d[i] * s;
  r.v = a.v * s;
  return r;
}
template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> operator*(const Lean<T, N>& a, double s) {
  return s * a;
}
template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> operator+(Lean<T, N> a, double s) {
  a.v += s;
  return a;
}
template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> operator+(double s, Lean<T, N> a) {
  a.v += s;
  return a;
}
template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> operator-(Lean<T, N> a, double s) {
  a.v -= s;
  return a;
}
template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> operator-(double s, const Lean<T, N>& a) {
  Lean<T, N> r = -a;
  r.v += s;
  return r;
}
template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> operator/(const Lean<T, N>& a, double s) {
  Lean<T, N> r{LeanNoInit{}};
  const double inv = 1.0 / s;
  for (int i = 0; i < N; ++i) r.d[i] = a.d[i] * inv;
  r.v = a.v / s;
  return r;
}
template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> operator/(double s, const Lean<T, N>& a) {
  return Lean<T, N>(s) / a;
}

// The same with the lane type T as the constant, for a kernel whose parameters are T (the
// design variables' directions) and coordinates Lean<T, N>: the operations a constant Lean<T, N>
// would do, less its zero lanes, so every rounding is the same.
template <class T>
inline constexpr bool kNested = !std::is_same_v<T, double>;
template <class T, int N, class = std::enable_if_t<kNested<T>>>
SPINVAR_LEAN_INLINE Lean<T, N> operator*(const T& s, const Lean<T, N>& a) {
  Lean<T, N> r{LeanNoInit{}};
  for (int i = 0; i < N; ++i) r.d[i] = a.d[i] * s;
  r.v = a.v * s;
  return r;
}
template <class T, int N, class = std::enable_if_t<kNested<T>>>
SPINVAR_LEAN_INLINE Lean<T, N> operator*(const Lean<T, N>& a, const T& s) {
  return s * a;
}
template <class T, int N, class = std::enable_if_t<kNested<T>>>
SPINVAR_LEAN_INLINE Lean<T, N> operator+(Lean<T, N> a, const T& s) {
  a.v += s;
  return a;
}
template <class T, int N, class = std::enable_if_t<kNested<T>>>
SPINVAR_LEAN_INLINE Lean<T, N> operator+(const T& s, Lean<T, N> a) {
  a.v += s;
  return a;
}
template <class T, int N, class = std::enable_if_t<kNested<T>>>
SPINVAR_LEAN_INLINE Lean<T, N> operator-(Lean<T, N> a, const T& s) {
  a.v -= s;
  return a;
}
template <class T, int N, class = std::enable_if_t<kNested<T>>>
SPINVAR_LEAN_INLINE Lean<T, N> operator-(const T& s, const Lean<T, N>& a) {
  Lean<T, N> r = -a;
  r.v += s;
  return r;
}
template <class T, int N, class = std::enable_if_t<kNested<T>>>
SPINVAR_LEAN_INLINE Lean<T, N> operator/(const Lean<T, N>& a, const T& s) {
  Lean<T, N> r{LeanNoInit{}};
  const T inv = T(1.0) / s;
  for (int i = 0; i < N; ++i) r.d[i] = a.d[i] * inv;
  r.v = a.v / s;
  return r;
}
template <class T, int N, class = std::enable_if_t<kNested<T>>>
SPINVAR_LEAN_INLINE Lean<T, N> operator/(const T& s, const Lean<T, N>& a) {
  return Lean<T, N>(s) / a;
}

// A position-only double of the kernel (Lean<double, 0>) beside rates and accelerations in
// Lean<double, N>: the operations a Lean<double, N> with zero lanes would do, less those lanes, so
// every rounding is the same but for a zero's sign. It is not a double so that Eigen evaluates
// its products in the same order as the lanes' (no vector packets).
using Plain = Lean<double, 0>;
template <int N>
concept Laned = N >
0;
template <int N>
requires Laned<N> SPINVAR_LEAN_INLINE Lean<double, N>
operator*(const Plain& a, const Lean<double, N>& b) { return a.v * b; }
template <int N>
requires Laned<N> SPINVAR_LEAN_INLINE Lean<double, N>
operator*(const Lean<double, N>& a, const Plain& b) { return a * b.v; }
template <int N>
requires Laned<N> SPINVAR_LEAN_INLINE Lean<double, N>
operator+(const Plain& a, const Lean<double, N>& b) { return a.v + b; }
template <int N>
requires Laned<N> SPINVAR_LEAN_INLINE Lean<double, N>
operator+(const Lean<double, N>& a, const Plain& b) { return a + b.v; }
template <int N>
requires Laned<N> SPINVAR_LEAN_INLINE Lean<double, N>
operator-(const Plain& a, const Lean<double, N>& b) { return a.v - b; }
template <int N>
requires Laned<N> SPINVAR_LEAN_INLINE Lean<double, N>
operator-(const Lean<double, N>& a, const Plain& b) { return a - b.v; }
template <int N>
requires Laned<N> SPINVAR_LEAN_INLINE Lean<double, N>
operator/(const Lean<double, N>& a, const Plain& b) { return a / b.v; }
template <int N>
requires Laned<N> SPINVAR_LEAN_INLINE Lean<double, N>
operator/(const Plain& a, const Lean<double, N>& b) { return a.v / b; }

// f(a) with f(a.v) = fv and f'(a.v) = dv: the chain rule lane by lane.
template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> chain(const Lean<T, N>& a, const T& fv, const T& dv) {
  Lean<T, N> r{LeanNoInit{}};
  for (int i = 0; i < N; ++i) r.d[i] = dv * a.d[i];
  r.v = fv;
  return r;
}

template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> sin(const Lean<T, N>& a) {
  using std::cos;
  using std::sin;
  return chain(a, T(sin(a.v)), T(cos(a.v)));
}
template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> cos(const Lean<T, N>& a) {
  using std::cos;
  using std::sin;
  return chain(a, T(cos(a.v)), T(-sin(a.v)));
}
template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> sqrt(const Lean<T, N>& a) {
  using std::sqrt;
  const T s = sqrt(a.v);
  return chain(a, s, T(0.5 / s));
}
template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> exp(const Lean<T, N>& a) {
  using std::exp;
  const T e = exp(a.v);
  return chain(a, e, e);
}
template <class T, int N>
SPINVAR_LEAN_INLINE Lean<T, N> log(const Lean<T, N>& a) {
  using std::log;
  return chain(a, T(log(a.v)), T(1.0 / a.v));
}

template <class T, int N>
SPINVAR_LEAN_INLINE double value_of(const Lean<T, N>& x) {
  if constexpr (std::is_same_v<T, double>)
    return x.v;
  else
    return value_of(x.v);
}

}  // namespace spinvar

namespace Eigen {
template <class T, int N>
struct NumTraits<spinvar::Lean<T, N>> : NumTraits<double> {
  using Real = spinvar::Lean<T, N>;
  using NonInteger = spinvar::Lean<T, N>;
  using Nested = spinvar::Lean<T, N>;
  using Literal = spinvar::Lean<T, N>;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = N + 1,
    AddCost = N + 1,
    MulCost = 2 * N + 1
  };
};
// A Lean<T, N> and its lane type T (double, or the inner Lean of a hyper-dual) combine: the
// kernel's constants stay T beside Lean<T, N> coordinates.
template <class T, int N, typename BinaryOp>
struct ScalarBinaryOpTraits<spinvar::Lean<T, N>, T, BinaryOp> {
  using ReturnType = spinvar::Lean<T, N>;
};
template <class T, int N, typename BinaryOp>
struct ScalarBinaryOpTraits<T, spinvar::Lean<T, N>, BinaryOp> {
  using ReturnType = spinvar::Lean<T, N>;
};
template <int N, typename BinaryOp>
requires spinvar::Laned<N>
struct ScalarBinaryOpTraits<spinvar::Plain, spinvar::Lean<double, N>, BinaryOp> {
  using ReturnType = spinvar::Lean<double, N>;
};
template <int N, typename BinaryOp>
requires spinvar::Laned<N>
struct ScalarBinaryOpTraits<spinvar::Lean<double, N>, spinvar::Plain, BinaryOp> {
  using ReturnType = spinvar::Lean<double, N>;
};
}  // namespace Eigen
