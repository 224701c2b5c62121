#include "closed_form.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace spinvar::rotating_chain {
namespace {

// A forward-mode dual number, enough for the expressions of V_eff and M.
struct Dual {
  double v = 0, d = 0;
  Dual() = default;
  Dual(double value, double slope = 0) : v(value), d(slope) {}  // NOLINT: implicit from double
};
Dual operator+(Dual a, Dual b) { return {a.v + b.v, a.d + b.d}; }
Dual operator-(Dual a, Dual b) { return {a.v - b.v, a.d - b.d}; }
Dual operator*(Dual a, Dual b) { return {a.v * b.v, a.d * b.v + a.v * b.d}; }
Dual sin(Dual a) { return {std::sin(a.v), a.d * std::cos(a.v)}; }
Dual cos(Dual a) { return {std::cos(a.v), -a.d * std::sin(a.v)}; }
double slope(Dual a) { return a.d; }

template <class T>
struct Lifted {
  std::vector<T> m, L, k, d;
  T g;
};

Lifted<double> lift(const Params& p) { return {p.mass, p.length, p.stiffness, p.damping, p.g}; }

// Parameter b of the flat order mass (n), length (n), stiffness (n), damping (n), g, seeded.
Lifted<Dual> seed(const Params& p, std::size_t b) {
  const std::size_t n = p.links();
  Lifted<Dual> q;
  auto copy = [&](const std::vector<double>& v, std::size_t offset) {
    std::vector<Dual> out(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) out[i] = Dual(v[i], offset + i == b ? 1.0 : 0.0);
    return out;
  };
  q.m = copy(p.mass, 0);
  q.L = copy(p.length, n);
  q.k = copy(p.stiffness, 2 * n);
  q.d = copy(p.damping, 3 * n);
  q.g = Dual(p.g, b == 4 * n ? 1.0 : 0.0);
  return q;
}

// a_j and c_ij (see the header).
template <class T>
void coefficients(const Lifted<T>& p, std::vector<T>& a, std::vector<T>& c) {
  const std::size_t n = p.m.size();
  a.assign(n, T(0));
  c.assign(n * n, T(0));
  std::vector<T> tail(n + 1, T(0));  // tail[j] = sum_{k > j} m_k (0-based: k >= j + 1)
  for (std::size_t j = n; j-- > 0;) tail[j] = tail[j + 1] + (j + 1 < n ? p.m[j + 1] : T(0));
  for (std::size_t j = 0; j < n; ++j) {
    a[j] = p.L[j] * (p.m[j] * T(0.5) + tail[j]);
    c[j * n + j] = p.L[j] * p.L[j] * (p.m[j] * T(1.0 / 3.0) + tail[j]);
    for (std::size_t i = 0; i < j; ++i) {
      c[i * n + j] = p.L[i] * p.L[j] * (p.m[j] * T(0.5) + tail[j]);
      c[j * n + i] = c[i * n + j];
    }
  }
}

template <class T>
T pin_stiffness(const Lifted<T>& p, std::size_t i) {
  return i < p.k.size() ? p.k[i] : T(0);
}

// grad V_eff.
template <class T>
std::vector<T> gradient_t(const Lifted<T>& p, double speed, const std::vector<T>& th) {
  using std::cos;
  using std::sin;
  const std::size_t n = th.size();
  std::vector<T> a, c;
  coefficients(p, a, c);
  const double w2 = speed * speed;
  std::vector<T> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    T s(0);
    for (std::size_t j = 0; j < n; ++j) s = s + c[i * n + j] * sin(th[j]);
    out[i] = p.g * a[i] * sin(th[i]) - T(w2) * cos(th[i]) * s;
    const T below = i == 0 ? th[0] : th[i] - th[i - 1];
    out[i] = out[i] + pin_stiffness(p, i) * below;
    if (i + 1 < n) out[i] = out[i] - pin_stiffness(p, i + 1) * (th[i + 1] - th[i]);
  }
  return out;
}

// hess V_eff, row-major n x n.
template <class T>
std::vector<T> hessian_t(const Lifted<T>& p, double speed, const std::vector<T>& th) {
  using std::cos;
  using std::sin;
  const std::size_t n = th.size();
  std::vector<T> a, c;
  coefficients(p, a, c);
  const double w2 = speed * speed;
  std::vector<T> h(n * n, T(0));
  for (std::size_t i = 0; i < n; ++i) {
    T s(0);
    for (std::size_t l = 0; l < n; ++l) s = s + c[i * n + l] * sin(th[l]);
    h[i * n + i] = p.g * a[i] * cos(th[i]) + T(w2) * sin(th[i]) * s;
    for (std::size_t j = 0; j < n; ++j)
      h[i * n + j] = h[i * n + j] - T(w2) * c[i * n + j] * cos(th[i]) * cos(th[j]);
  }
  // Pin springs: 1/2 k_i (theta_i - theta_{i-1})^2.
  for (std::size_t i = 0; i < n; ++i) {
    const T k = pin_stiffness(p, i);
    h[i * n + i] = h[i * n + i] + k;
    if (i > 0) {
      h[(i - 1) * n + (i - 1)] = h[(i - 1) * n + (i - 1)] + k;
      h[i * n + (i - 1)] = h[i * n + (i - 1)] - k;
      h[(i - 1) * n + i] = h[(i - 1) * n + i] - k;
    }
  }
  return h;
}

template <class T>
std::vector<T> mass_t(const Lifted<T>& p, const std::vector<T>& th) {
  using std::cos;
  using std::sin;
  const std::size_t n = th.size();
  std::vector<T> a, c;
  coefficients(p, a, c);
  std::vector<T> m(n * n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) m[i * n + j] = c[i * n + j] * cos(th[i] - th[j]);
  return m;
}

template <class T>
std::vector<T> damping_t(const Lifted<T>& p, std::size_t n) {
  std::vector<T> h(n * n, T(0));
  for (std::size_t i = 0; i < n && i < p.d.size(); ++i) {
    const T d = p.d[i];
    h[i * n + i] = h[i * n + i] + d;
    if (i > 0) {
      h[(i - 1) * n + (i - 1)] = h[(i - 1) * n + (i - 1)] + d;
      h[i * n + (i - 1)] = h[i * n + (i - 1)] - d;
      h[(i - 1) * n + i] = h[(i - 1) * n + i] - d;
    }
  }
  return h;
}

std::vector<double> to_std(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

Eigen::MatrixXd values(const std::vector<double>& h, std::size_t n) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j)
      out(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = h[i * n + j];
  return out;
}
Eigen::MatrixXd slopes(const std::vector<Dual>& h, std::size_t n) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j)
      out(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = slope(h[i * n + j]);
  return out;
}

bool positive_definite(const Eigen::MatrixXd& K) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(K, Eigen::EigenvaluesOnly);
  return es.eigenvalues().minCoeff() > 1e-12 * std::max(1.0, K.norm());
}

// Newton on grad V_eff with the Hessian shifted until positive definite and a backtracking line
// search on V_eff: a descent method, so it lands on a minimum.
bool minimise(const Params& p, double speed, Eigen::VectorXd& th) {
  const auto n = th.size();
  const double scale = 1.0 + hessian(p, speed, Eigen::VectorXd::Zero(n)).norm();
  for (int it = 0; it < 200; ++it) {
    const Eigen::VectorXd gr = gradient(p, speed, th);
    if (gr.lpNorm<Eigen::Infinity>() <= 1e-13 * scale) return true;
    const Eigen::MatrixXd H = hessian(p, speed, th);
    double shift = 0.0;
    Eigen::LLT<Eigen::MatrixXd> llt;
    for (int tries = 0; tries < 60; ++tries) {
      llt.compute(H + shift * Eigen::MatrixXd::Identity(n, n));
      if (llt.info() == Eigen::Success) break;
      shift = shift == 0.0 ? 1e-8 * scale : 4.0 * shift;
    }
    Eigen::VectorXd step = -llt.solve(gr);
    const double longest = step.lpNorm<Eigen::Infinity>();
    if (longest > 0.5) step *= 0.5 / longest;
    const double v0 = potential(p, speed, th);
    double t = 1.0;
    bool moved = false;
    for (int ls = 0; ls < 50; ++ls, t *= 0.5) {
      const Eigen::VectorXd trial = th + t * step;
      if (potential(p, speed, trial) <= v0 + 1e-4 * t * gr.dot(step) ||
          (t * step).lpNorm<Eigen::Infinity>() < 1e-15) {
        th = trial;
        moved = true;
        break;
      }
    }
    if (!moved) return gradient(p, speed, th).lpNorm<Eigen::Infinity>() <= 1e-10 * scale;
  }
  return gradient(p, speed, th).lpNorm<Eigen::Infinity>() <= 1e-10 * scale;
}

}  // namespace

Params uniform(std::size_t n, double m, double L, double k, double d) {
  Params p;
  p.mass.assign(n, m);
  p.length.assign(n, L);
  p.stiffness.assign(n, k);
  p.damping.assign(n, d);
  return p;
}

double potential(const Params& p, double speed, const Eigen::VectorXd& theta) {
  const std::size_t n = p.links();
  std::vector<double> a, c;
  coefficients(lift(p), a, c);
  double v = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto ii = static_cast<Eigen::Index>(i);
    v -= p.g * a[i] * std::cos(theta(ii));
    for (std::size_t j = 0; j < n; ++j)
      v -= 0.5 * speed * speed * c[i * n + j] * std::sin(theta(ii)) *
           std::sin(theta(static_cast<Eigen::Index>(j)));
    const double rel = i == 0 ? theta(0) : theta(ii) - theta(ii - 1);
    v += 0.5 * (i < p.stiffness.size() ? p.stiffness[i] : 0.0) * rel * rel;
  }
  return v;
}

Eigen::VectorXd gradient(const Params& p, double speed, const Eigen::VectorXd& theta) {
  const std::vector<double> g = gradient_t(lift(p), speed, to_std(theta));
  return Eigen::Map<const Eigen::VectorXd>(g.data(), static_cast<Eigen::Index>(g.size()));
}

Eigen::MatrixXd hessian(const Params& p, double speed, const Eigen::VectorXd& theta) {
  return values(hessian_t(lift(p), speed, to_std(theta)), p.links());
}

Eigen::MatrixXd mass_matrix(const Params& p, const Eigen::VectorXd& theta) {
  return values(mass_t(lift(p), to_std(theta)), p.links());
}

Eigen::MatrixXd damping_matrix(const Params& p) {
  return values(damping_t(lift(p), p.links()), p.links());
}

double critical_speed(const Params& p) {
  const auto n = static_cast<Eigen::Index>(p.links());
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  const Eigen::MatrixXd K0 = hessian(p, 0.0, zero);  // g diag(a) + K_spring
  const Eigen::MatrixXd C = mass_matrix(p, zero);    // c: the centrifugal term is -Omega^2 c
  const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(K0, C);
  return std::sqrt(std::max(es.eigenvalues()(0), 0.0));
}

Point solve(const Params& p, double speed) {
  const std::size_t n = p.links();
  const auto ni = static_cast<Eigen::Index>(n);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Point pt;
  pt.theta = Eigen::VectorXd::Zero(ni);
  const double wc = critical_speed(p);
  if (speed > wc) {
    // Continuation in Omega^2 from just past the critical speed, along the buckling mode.
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(ni);
    const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(hessian(p, 0.0, zero),
                                                                       mass_matrix(p, zero));
    Eigen::VectorXd mode = es.eigenvectors().col(0).normalized();
    if (mode(0) < 0) mode = -mode;
    constexpr int kSteps = 40;
    bool ok = true;
    Eigen::VectorXd th = 1e-3 * mode;
    for (int s = 1; s <= kSteps && ok; ++s) {
      const double w2 = wc * wc + (speed * speed - wc * wc) * s / kSteps;
      ok = minimise(p, std::sqrt(w2), th);
    }
    pt.converged = ok;
    pt.theta = th;
  } else {
    pt.converged = true;
  }
  pt.gradient_norm = gradient(p, speed, pt.theta).lpNorm<Eigen::Infinity>();
  pt.M = mass_matrix(p, pt.theta);
  pt.D = damping_matrix(p);
  pt.K = hessian(p, speed, pt.theta);
  pt.stable = pt.converged && positive_definite(pt.K);
  pt.frequency = Eigen::VectorXd::Constant(ni, nan);
  pt.damping_ratio = Eigen::VectorXd::Constant(ni, nan);
  pt.lambda.assign(n, {nan, nan});
  auto& df = pt.dfrequency;
  df.mass = df.length = df.stiffness = df.damping = Eigen::MatrixXd::Constant(ni, ni, nan);
  df.g = Eigen::VectorXd::Constant(ni, nan);
  if (!pt.stable) return pt;

  // Modes of M x'' + D x' + K x = 0 from the first-order form, one per conjugate pair (or the
  // slower of two real roots), ascending |lambda|.
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * ni, 2 * ni);
  const Eigen::MatrixXd Minv = pt.M.inverse();
  A.topRightCorner(ni, ni).setIdentity();
  A.bottomLeftCorner(ni, ni) = -Minv * pt.K;
  A.bottomRightCorner(ni, ni) = -Minv * pt.D;
  const Eigen::EigenSolver<Eigen::MatrixXd> ev(A);
  std::vector<std::pair<std::complex<double>, Eigen::VectorXcd>> roots;
  for (Eigen::Index i = 0; i < 2 * ni; ++i) {
    const std::complex<double> l = ev.eigenvalues()(i);
    if (l.imag() >= 0) roots.emplace_back(l, ev.eigenvectors().col(i).head(ni));
  }
  std::sort(roots.begin(), roots.end(),
            [](const auto& x, const auto& y) { return std::abs(x.first) < std::abs(y.first); });
  // Real roots come two per mode: keep the slower (larger real part) of each adjacent pair.
  std::vector<std::pair<std::complex<double>, Eigen::VectorXcd>> modes;
  for (std::size_t i = 0; i < roots.size() && modes.size() < n; ++i) {
    if (roots[i].first.imag() > 0 || i + 1 >= roots.size() || roots[i + 1].first.imag() > 0) {
      modes.push_back(roots[i]);
      continue;
    }
    modes.push_back(roots[i].first.real() > roots[i + 1].first.real() ? roots[i] : roots[i + 1]);
    ++i;
  }
  // Derivatives: dlambda = -phi^T (lambda^2 M' + lambda D' + K') phi / phi^T (2 lambda M + D) phi
  // (M, D, K symmetric: the left vector is the right one, unconjugated), with total M', K'.
  const Eigen::LDLT<Eigen::MatrixXd> Kf(pt.K);
  const std::vector<double> th = to_std(pt.theta);
  const std::size_t np = 4 * n + 1;
  std::vector<Eigen::MatrixXd> dM(np), dD(np), dK(np);
  for (std::size_t b = 0; b < np; ++b) {
    const Lifted<Dual> q = seed(p, b);
    std::vector<Dual> thd(th.begin(), th.end());
    const std::vector<Dual> gb = gradient_t(q, speed, thd);
    Eigen::VectorXd partial(ni);
    for (std::size_t i = 0; i < n; ++i) partial(static_cast<Eigen::Index>(i)) = slope(gb[i]);
    const Eigen::VectorXd dth = -Kf.solve(partial);
    for (std::size_t i = 0; i < n; ++i) thd[i] = Dual(th[i], dth(static_cast<Eigen::Index>(i)));
    dK[b] = slopes(hessian_t(q, speed, thd), n);
    dM[b] = slopes(mass_t(q, thd), n);
    dD[b] = slopes(damping_t(q, n), n);
  }
  for (std::size_t k = 0; k < modes.size(); ++k) {
    const auto kk = static_cast<Eigen::Index>(k);
    const std::complex<double> l = modes[k].first;
    const Eigen::VectorXcd& phi = modes[k].second;
    pt.lambda[k] = l;
    pt.damping_ratio(kk) = -l.real() / std::abs(l);
    if (!(l.imag() > 0)) continue;  // does not oscillate: no frequency, no derivative
    pt.frequency(kk) = l.imag();
    const std::complex<double> den =
        phi.transpose() *
        ((2.0 * l) * pt.M.cast<std::complex<double>>() + pt.D.cast<std::complex<double>>()) * phi;
    for (std::size_t b = 0; b < np; ++b) {
      const Eigen::MatrixXcd P = (l * l) * dM[b].cast<std::complex<double>>() +
                                 l * dD[b].cast<std::complex<double>>() +
                                 dK[b].cast<std::complex<double>>();
      const std::complex<double> num = phi.transpose() * P * phi;
      const double d = (-num / den).imag();
      const auto j = static_cast<Eigen::Index>(b % n);
      if (b < n)
        df.mass(kk, j) = d;
      else if (b < 2 * n)
        df.length(kk, j) = d;
      else if (b < 3 * n)
        df.stiffness(kk, j) = d;
      else if (b < 4 * n)
        df.damping(kk, j) = d;
      else
        df.g(kk) = d;
    }
  }
  return pt;
}

}  // namespace spinvar::rotating_chain
