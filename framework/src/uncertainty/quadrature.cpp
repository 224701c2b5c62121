#include "spinvar/uncertainty/quadrature.hpp"

#include <algorithm>
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <cmath>
#include <map>
#include <numbers>
#include <numeric>
#include <queue>
#include <stdexcept>
#include <string>

#include "common/parallel.hpp"
#include "spinvar/uncertainty/sampling.hpp"

namespace spinvar {

Rule1D gauss_rule(RuleKind kind, int n) {
  if (n < 1 || n > max_rule_points)
    throw std::invalid_argument("a Gauss rule needs 1 to " + std::to_string(max_rule_points) +
                                " points, got " + std::to_string(n));
  // Golub-Welsch: the nodes are the eigenvalues of the Jacobi matrix of the orthonormal
  // polynomials' three-term recurrence (zero diagonal for both symmetric densities), the
  // weights the squared first components of the normalised eigenvectors times the density's
  // mass (1). Probabilists' Hermite: b_k = sqrt(k); Legendre: b_k = k / sqrt(4 k^2 - 1).
  const auto N = static_cast<Eigen::Index>(n);
  Eigen::VectorXd diag = Eigen::VectorXd::Zero(N), sub(std::max<Eigen::Index>(N - 1, 1));
  for (Eigen::Index k = 1; k < N; ++k) {
    const double kd = static_cast<double>(k);
    sub(k - 1) = kind == RuleKind::hermite ? std::sqrt(kd) : kd / std::sqrt(4.0 * kd * kd - 1.0);
  }
  Rule1D r;
  r.nodes.resize(static_cast<std::size_t>(n));
  r.weights.resize(static_cast<std::size_t>(n));
  if (n == 1) {
    r.nodes[0] = 0.0;
    r.weights[0] = 1.0;
    return r;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es;
  es.computeFromTridiagonal(diag, sub.head(N - 1), Eigen::ComputeEigenvectors);
  for (Eigen::Index i = 0; i < N; ++i) {
    r.nodes[static_cast<std::size_t>(i)] = es.eigenvalues()(i);
    const double v = es.eigenvectors()(0, i);
    r.weights[static_cast<std::size_t>(i)] = v * v;
  }
  // Exact symmetry (the centre node exactly 0), then weights normalised to sum 1.
  for (int i = 0; i < n / 2; ++i) {
    const auto a = static_cast<std::size_t>(i), b = static_cast<std::size_t>(n - 1 - i);
    const double x = 0.5 * (r.nodes[b] - r.nodes[a]);
    const double w = 0.5 * (r.weights[a] + r.weights[b]);
    r.nodes[a] = -x, r.nodes[b] = x;
    r.weights[a] = r.weights[b] = w;
  }
  if (n % 2 == 1) r.nodes[static_cast<std::size_t>(n / 2)] = 0.0;
  const double sum = std::accumulate(r.weights.begin(), r.weights.end(), 0.0);
  for (double& w : r.weights) w /= sum;
  return r;
}

namespace {

// Adds the tensor product of rules[0..d) with weight factor `scale` to `acc` (keyed by node).
void add_tensor(const std::vector<const Rule1D*>& rules, double scale,
                std::map<std::vector<double>, double>& acc) {
  const std::size_t d = rules.size();
  std::vector<std::size_t> idx(d, 0);
  std::vector<double> x(d);
  for (;;) {
    double w = scale;
    for (std::size_t j = 0; j < d; ++j) {
      x[j] = rules[j]->nodes[idx[j]];
      w *= rules[j]->weights[idx[j]];
    }
    acc[x] += w;
    std::size_t j = 0;
    while (j < d && ++idx[j] == rules[j]->nodes.size()) idx[j++] = 0;
    if (j == d) break;
  }
}

Grid to_grid(std::size_t d, const std::map<std::vector<double>, double>& acc) {
  Grid g;
  g.dim = d;
  g.nodes.reserve(acc.size() * d);
  g.weights.reserve(acc.size());
  for (const auto& [x, w] : acc) {
    if (w == 0.0) continue;
    g.nodes.insert(g.nodes.end(), x.begin(), x.end());
    g.weights.push_back(w);
  }
  return g;
}

void check_grid(std::span<const RuleKind> kinds, int level) {
  if (kinds.empty()) throw std::invalid_argument("a grid needs at least one dimension");
  if (level < 1 || level > max_rule_points)
    throw std::invalid_argument("a grid's level must be from 1 to " +
                                std::to_string(max_rule_points) + ", got " + std::to_string(level));
}

double binomial(int n, int k) {
  if (k < 0 || k > n) return 0.0;
  double b = 1.0;
  for (int i = 1; i <= k; ++i) b = b * (n - k + i) / i;
  return b;
}

// Calls f for each multi-index i (1-based, d entries) with lo <= |i| <= hi.
template <class F>
void for_each_index(std::size_t d, int lo, int hi, F f) {
  std::vector<int> i(d, 1);
  for (;;) {
    const int s = std::accumulate(i.begin(), i.end(), 0);
    if (s >= lo && s <= hi) f(i, s);
    // Next index with |i| <= hi (odometer, resetting a digit when the sum overflows).
    std::size_t j = 0;
    for (; j < d; ++j) {
      ++i[j];
      if (std::accumulate(i.begin(), i.end(), 0) <= hi) break;
      i[j] = 1;
    }
    if (j == d) return;
  }
}

}  // namespace

Grid tensor_grid(std::span<const RuleKind> kinds, int level) {
  check_grid(kinds, level);
  const Rule1D h = gauss_rule(RuleKind::hermite, level), l = gauss_rule(RuleKind::legendre, level);
  std::vector<const Rule1D*> rules;
  for (RuleKind k : kinds) rules.push_back(k == RuleKind::hermite ? &h : &l);
  std::map<std::vector<double>, double> acc;
  add_tensor(rules, 1.0, acc);
  return to_grid(kinds.size(), acc);
}

Grid smolyak_grid(std::span<const RuleKind> kinds, int level) {
  check_grid(kinds, level);
  const std::size_t d = kinds.size();
  const int q = level + static_cast<int>(d) - 1;
  std::map<std::pair<RuleKind, int>, Rule1D> cache;
  auto rule = [&](RuleKind k, int n) -> const Rule1D& {
    auto it = cache.find({k, n});
    if (it == cache.end()) it = cache.emplace(std::make_pair(k, n), gauss_rule(k, n)).first;
    return it->second;
  };
  std::map<std::vector<double>, double> acc;
  for_each_index(d, std::max(level, static_cast<int>(d)), q, [&](const std::vector<int>& i, int s) {
    const double c = ((q - s) % 2 == 0 ? 1.0 : -1.0) * binomial(static_cast<int>(d) - 1, q - s);
    std::vector<const Rule1D*> rules;
    for (std::size_t j = 0; j < d; ++j) rules.push_back(&rule(kinds[j], i[j]));
    add_tensor(rules, c, acc);
  });
  Grid g = to_grid(d, acc);
  // Round-off of the merged weights: rescale so that they sum to exactly what they should (1).
  const double sum = std::accumulate(g.weights.begin(), g.weights.end(), 0.0);
  for (double& w : g.weights) w /= sum;
  return g;
}

double tensor_grid_size(std::size_t dim, int level) {
  return std::pow(static_cast<double>(level), static_cast<double>(dim));
}

double smolyak_grid_size(std::size_t dim, int level) {
  if (dim == 0 || level < 1) return 0.0;
  const int q = level + static_cast<int>(dim) - 1;
  double n = 0.0;
  // Bounded: the count of multi-indices is C(q, d) and each adds prod(i) nodes.
  if (binomial(q, static_cast<int>(dim)) > 1e7) return HUGE_VAL;
  for_each_index(dim, std::max(level, static_cast<int>(dim)), q,
                 [&](const std::vector<int>& i, int) {
                   double p = 1.0;
                   for (int v : i) p *= v;
                   n += p;
                 });
  return n;
}

LatentSpace::LatentSpace(const ToleranceCase& c) : case_(&c) {
  const Eigen::MatrixXd L = correlation_factor(c);
  const Eigen::Index k = L.rows();
  // Latent directions: the factor's columns that carry variance (a correlation of 1 leaves
  // columns of zeros).
  std::vector<Eigen::Index> cols;
  for (Eigen::Index j = 0; j < L.cols(); ++j)
    if (L.col(j).norm() > 1e-7) cols.push_back(j);
  factor_.resize(k, static_cast<Eigen::Index>(cols.size()));
  for (std::size_t j = 0; j < cols.size(); ++j)
    factor_.col(static_cast<Eigen::Index>(j)) = L.col(cols[j]);
  for (Eigen::Index j = 0; j < factor_.cols(); ++j) {
    // Uniform and independent: the direction moves one variable alone, and only it moves it.
    Eigen::Index only = -1;
    int count = 0;
    for (Eigen::Index i = 0; i < k; ++i)
      if (std::abs(factor_(i, j)) > 1e-12) only = i, ++count;
    bool uniform =
        count == 1 &&
        c.tolerances[static_cast<std::size_t>(only)].distribution == Distribution::uniform &&
        std::abs(std::abs(factor_(only, j)) - 1.0) < 1e-12;
    if (uniform)
      for (Eigen::Index jj = 0; jj < factor_.cols(); ++jj)
        if (jj != j && std::abs(factor_(only, jj)) > 1e-12) uniform = false;
    kinds_.push_back(uniform ? RuleKind::legendre : RuleKind::hermite);
    uniform_of_.push_back(uniform ? static_cast<int>(only) : -1);
    if (uniform && factor_(only, j) < 0) factor_.col(j) *= -1.0;
  }
}

void LatentSpace::map(std::span<const double> nominal, std::span<const double> x,
                      std::vector<double>& values) const {
  const auto k = factor_.rows();
  Eigen::VectorXd z = Eigen::VectorXd::Zero(k);
  for (Eigen::Index j = 0; j < factor_.cols(); ++j) {
    const double xj = x[static_cast<std::size_t>(j)];
    if (uniform_of_[static_cast<std::size_t>(j)] < 0) {
      z += factor_.col(j) * xj;
    } else {
      // The copula's normal whose uniform is (1 + x) / 2: apply_marginals gives T x back.
      const double u = std::clamp(0.5 * (1.0 + xj), 1e-300, 1.0 - 1e-16);
      z(uniform_of_[static_cast<std::size_t>(j)]) = normal_quantile(u);
    }
  }
  apply_marginals(nominal, *case_, z, values);
}

AdaptiveResult adaptive_gauss_kronrod(const std::function<void(double, std::span<double>)>& f,
                                      std::size_t components, double a, double b, double abs_tol,
                                      double rel_tol, std::size_t max_intervals) {
  using GK = boost::math::quadrature::gauss_kronrod<double, 15>;
  static const auto& xk = GK::abscissa();  // 8: 0 first, Kronrod odd
  static const auto& wk = GK::weights();
  using G = boost::math::quadrature::gauss<double, 7>;
  static const auto& wg = G::weights();  // 4: 0 first
  struct Piece {
    double a, b;
    std::vector<double> k, err;
    double worst;
  };
  AdaptiveResult res;
  // The 15 abscissae of a piece are evaluated in parallel (f must be thread-safe) and summed
  // in a fixed order, so the result does not depend on the thread count.
  std::vector<double> fx(15 * components);
  auto integrate = [&](double lo, double hi) {
    Piece p{lo, hi, std::vector<double>(components, 0.0), std::vector<double>(components, 0.0), 0};
    std::vector<double> g(components, 0.0);
    const double c = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
    double xs[15], wks[15], wgs[15];
    int n = 0;
    for (std::size_t i = 0; i < xk.size(); ++i)
      for (int s = 0; s < (i == 0 ? 1 : 2); ++s, ++n) {
        xs[n] = c + (s == 0 ? h : -h) * xk[i];
        wks[n] = h * wk[i];
        // The Gauss points are the Kronrod abscissae of even index.
        wgs[n] = i % 2 == 0 ? h * wg[i / 2] : 0.0;
      }
    detail::parallel_for(0, 15, [&](int i) {
      f(xs[i], std::span<double>(fx.data() + static_cast<std::size_t>(i) * components, components));
    });
    res.evaluations += 15;
    for (int i = 0; i < 15; ++i)
      for (std::size_t j = 0; j < components; ++j) {
        const double v = fx[static_cast<std::size_t>(i) * components + j];
        p.k[j] += wks[i] * v;
        g[j] += wgs[i] * v;
      }
    for (std::size_t j = 0; j < components; ++j) p.err[j] = std::abs(p.k[j] - g[j]);
    return p;
  };
  std::vector<Piece> pieces{integrate(a, b)};
  auto totals = [&] {
    res.value.assign(components, 0.0);
    res.error.assign(components, 0.0);
    for (const Piece& p : pieces)
      for (std::size_t j = 0; j < components; ++j) res.value[j] += p.k[j], res.error[j] += p.err[j];
  };
  for (;;) {
    totals();
    // The components still above their tolerance, and the piece that errs most in them.
    std::vector<double> tol(components);
    bool done = true;
    for (std::size_t j = 0; j < components; ++j) {
      tol[j] = std::max(abs_tol, rel_tol * std::abs(res.value[j]));
      if (res.error[j] > tol[j]) done = false;
    }
    if (done || !std::isfinite(std::accumulate(res.error.begin(), res.error.end(), 0.0))) {
      res.converged = done;
      break;
    }
    if (pieces.size() >= max_intervals) break;
    std::size_t worst = 0;
    double worst_share = -1.0;
    for (std::size_t p = 0; p < pieces.size(); ++p) {
      double share = 0.0;
      for (std::size_t j = 0; j < components; ++j)
        share = std::max(share, pieces[p].err[j] / std::max(tol[j], 1e-300));
      if (share > worst_share) worst_share = share, worst = p;
    }
    const Piece w = pieces[worst];
    const double mid = 0.5 * (w.a + w.b);
    if (!(mid > w.a && mid < w.b)) break;  // cannot split further
    pieces[worst] = integrate(w.a, mid);
    pieces.push_back(integrate(mid, w.b));
  }
  res.intervals = pieces.size();
  return res;
}

}  // namespace spinvar
