#pragma once
// Framework-internal: the scalar of the exact second derivatives (second_order.hpp).
//
// HyperDual is a number a + a1 e1 + a2 e2 + a12 e1 e2 with e1^2 = e2^2 = 0 (Fike and Alonso's
// hyper-dual numbers): a function evaluated on it carries its first derivatives along two
// directions and the mixed second derivative along both, exactly, in one pass. AD3 puts it
// under Eigen's forward autodiff, whose seeds are the coordinates, rates and accelerations, so
// that the tangent matrices K, C, M (first derivatives of the residual) come with their second
// derivatives along two design directions. Eigen's AutoDiffScalar cannot be nested three deep
// (its own code constructs Scalar(0) from an int), hence this small scalar of its own.
#include <Eigen/Core>
#include <cmath>
#include <unsupported/Eigen/AutoDiff>

namespace spinvar {

struct HyperDual {
  double v = 0.0, e1 = 0.0, e2 = 0.0, e12 = 0.0;

  HyperDual() = default;
  HyperDual(double x) : v(x) {}  // NOLINT: implicit, as a scalar constant
  HyperDual(double x, double d1, double d2, double d12) : v(x), e1(d1), e2(d2), e12(d12) {}

  HyperDual& operator+=(const HyperDual& o) {
    v += o.v;
    e1 += o.e1;
    e2 += o.e2;
    e12 += o.e12;
    return *this;
  }
  HyperDual& operator-=(const HyperDual& o) {
    v -= o.v;
    e1 -= o.e1;
    e2 -= o.e2;
    e12 -= o.e12;
    return *this;
  }
  HyperDual& operator*=(const HyperDual& o) {
    *this = HyperDual(v * o.v, v * o.e1 + e1 * o.v, v * o.e2 + e2 * o.v,
                      v * o.e12 + e1 * o.e2 + e2 * o.e1 + e12 * o.v);
    return *this;
  }
  HyperDual& operator/=(const HyperDual& o);
};

// f(x) for a function with value f0, first derivative f1 and second derivative f2 at x.v.
inline HyperDual chain(const HyperDual& x, double f0, double f1, double f2) {
  return {f0, f1 * x.e1, f1 * x.e2, f1 * x.e12 + f2 * x.e1 * x.e2};
}

inline HyperDual operator+(HyperDual a, const HyperDual& b) { return a += b; }
inline HyperDual operator-(HyperDual a, const HyperDual& b) { return a -= b; }
inline HyperDual operator*(HyperDual a, const HyperDual& b) { return a *= b; }
inline HyperDual operator-(const HyperDual& a) { return {-a.v, -a.e1, -a.e2, -a.e12}; }
inline HyperDual operator+(const HyperDual& a) { return a; }
inline HyperDual reciprocal(const HyperDual& x) {
  const double r = 1.0 / x.v;
  return chain(x, r, -r * r, 2.0 * r * r * r);
}
inline HyperDual& HyperDual::operator/=(const HyperDual& o) { return *this *= reciprocal(o); }
inline HyperDual operator/(HyperDual a, const HyperDual& b) { return a /= b; }
inline HyperDual operator+(HyperDual a, double b) { return a += HyperDual(b); }
inline HyperDual operator+(double a, HyperDual b) { return b += HyperDual(a); }
inline HyperDual operator-(HyperDual a, double b) { return a -= HyperDual(b); }
inline HyperDual operator-(double a, const HyperDual& b) { return HyperDual(a) - b; }
inline HyperDual operator*(HyperDual a, double b) {
  return {a.v * b, a.e1 * b, a.e2 * b, a.e12 * b};
}
inline HyperDual operator*(double a, const HyperDual& b) { return b * a; }
inline HyperDual operator/(const HyperDual& a, double b) { return a * (1.0 / b); }
inline HyperDual operator/(double a, const HyperDual& b) { return a * reciprocal(b); }
// Comparisons (Eigen's generic code may ask) look at the value only.
inline bool operator==(const HyperDual& a, const HyperDual& b) { return a.v == b.v; }
inline bool operator!=(const HyperDual& a, const HyperDual& b) { return a.v != b.v; }
inline bool operator<(const HyperDual& a, const HyperDual& b) { return a.v < b.v; }
inline bool operator>(const HyperDual& a, const HyperDual& b) { return a.v > b.v; }
inline bool operator<=(const HyperDual& a, const HyperDual& b) { return a.v <= b.v; }
inline bool operator>=(const HyperDual& a, const HyperDual& b) { return a.v >= b.v; }

inline HyperDual sqrt(const HyperDual& x) {
  const double s = std::sqrt(x.v);
  return chain(x, s, 0.5 / s, -0.25 / (s * x.v));
}
inline HyperDual sin(const HyperDual& x) {
  const double s = std::sin(x.v), c = std::cos(x.v);
  return chain(x, s, c, -s);
}
inline HyperDual cos(const HyperDual& x) {
  const double s = std::sin(x.v), c = std::cos(x.v);
  return chain(x, c, -s, -c);
}
inline HyperDual exp(const HyperDual& x) {
  const double e = std::exp(x.v);
  return chain(x, e, e, e);
}
inline HyperDual log(const HyperDual& x) {
  return chain(x, std::log(x.v), 1.0 / x.v, -1.0 / (x.v * x.v));
}
inline HyperDual abs(const HyperDual& x) { return x.v < 0 ? -x : x; }
inline HyperDual abs2(const HyperDual& x) { return x * x; }
inline bool isfinite(const HyperDual& x) {
  return std::isfinite(x.v) && std::isfinite(x.e1) && std::isfinite(x.e2) && std::isfinite(x.e12);
}

// Coordinates, rates and accelerations seeded by Eigen's autodiff over hyper-dual values.
using AD3 = Eigen::AutoDiffScalar<Eigen::Matrix<HyperDual, Eigen::Dynamic, 1>>;

}  // namespace spinvar

namespace Eigen {
template <>
struct NumTraits<spinvar::HyperDual> : GenericNumTraits<double> {
  using Real = spinvar::HyperDual;
  using NonInteger = spinvar::HyperDual;
  using Nested = spinvar::HyperDual;
  using Literal = double;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 4,
    AddCost = 4,
    MulCost = 12
  };
  static inline Real epsilon() { return Real(std::numeric_limits<double>::epsilon()); }
  static inline Real dummy_precision() { return Real(1e-12); }
  static inline Real highest() { return Real(std::numeric_limits<double>::max()); }
  static inline Real lowest() { return Real(std::numeric_limits<double>::lowest()); }
  static inline int digits10() { return std::numeric_limits<double>::digits10; }
};
template <typename BinaryOp>
struct ScalarBinaryOpTraits<spinvar::HyperDual, double, BinaryOp> {
  using ReturnType = spinvar::HyperDual;
};
template <typename BinaryOp>
struct ScalarBinaryOpTraits<double, spinvar::HyperDual, BinaryOp> {
  using ReturnType = spinvar::HyperDual;
};
}  // namespace Eigen
