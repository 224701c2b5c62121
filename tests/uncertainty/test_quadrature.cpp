// Gauss rules, tensor and Smolyak grids, the latent space of a tolerance case and the adaptive
// Gauss-Kronrod rule, against moments known in closed form.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "spinvar/uncertainty/quadrature.hpp"

using namespace spinvar;

namespace {

// E[X^k] of a standard normal: (k - 1)!! for even k, 0 for odd k.
double normal_moment(int k) {
  if (k % 2) return 0.0;
  double m = 1.0;
  for (int j = k - 1; j > 0; j -= 2) m *= j;
  return m;
}

// E[U^k] of U uniform on [-1, 1].
double uniform_moment(int k) { return k % 2 ? 0.0 : 1.0 / (k + 1); }

double moment(RuleKind kind, int k) {
  return kind == RuleKind::hermite ? normal_moment(k) : uniform_moment(k);
}

double grid_mean(const Grid& g, const std::function<double(std::span<const double>)>& f) {
  double s = 0.0;
  for (std::size_t i = 0; i < g.size(); ++i) s += g.weights[i] * f(g.node(i));
  return s;
}

}  // namespace

TEST_CASE("Gauss rules integrate polynomials up to degree 2n - 1 exactly", "[quadrature]") {
  for (RuleKind kind : {RuleKind::hermite, RuleKind::legendre})
    for (int n = 1; n <= 16; ++n) {
      const Rule1D r = gauss_rule(kind, n);
      REQUIRE(r.nodes.size() == static_cast<std::size_t>(n));
      double sum = 0.0;
      for (double w : r.weights) {
        CHECK(w > 0.0);
        sum += w;
      }
      CHECK(sum == Approx(1.0).epsilon(1e-15));
      for (int k = 0; k <= 2 * n - 1; ++k) {
        // Relative to the sum of the magnitudes (odd moments cancel between huge terms).
        double q = 0.0, scale = 0.0;
        for (int i = 0; i < n; ++i) {
          q += r.weights[i] * std::pow(r.nodes[i], k);
          scale += r.weights[i] * std::abs(std::pow(r.nodes[i], k));
        }
        INFO("kind " << static_cast<int>(kind) << " n " << n << " k " << k);
        CHECK(std::abs(q - moment(kind, k)) <= 1e-12 * std::max(1.0, scale) * (1 + k));
      }
      // Not exact one degree further (the rule is not better than claimed).
      if (n <= 10) {
        double q = 0.0;
        for (int i = 0; i < n; ++i) q += r.weights[i] * std::pow(r.nodes[i], 2 * n);
        CHECK(std::abs(q - moment(kind, 2 * n)) > 1e-6 * moment(kind, 2 * n));
      }
    }
  CHECK_THROWS_AS(gauss_rule(RuleKind::hermite, 0), std::invalid_argument);
  CHECK_THROWS_AS(gauss_rule(RuleKind::legendre, max_rule_points + 1), std::invalid_argument);
}

TEST_CASE("Gauss rules converge on exp: E[exp(aX)] = exp(a^2 / 2), E[exp(aU)] = sinh(a) / a",
          "[quadrature]") {
  for (double a : {0.3, 1.0, 2.0}) {
    const Rule1D h = gauss_rule(RuleKind::hermite, 30), l = gauss_rule(RuleKind::legendre, 20);
    double qh = 0.0, ql = 0.0;
    for (std::size_t i = 0; i < h.nodes.size(); ++i) qh += h.weights[i] * std::exp(a * h.nodes[i]);
    for (std::size_t i = 0; i < l.nodes.size(); ++i) ql += l.weights[i] * std::exp(a * l.nodes[i]);
    CHECK(qh == Approx(std::exp(0.5 * a * a)).epsilon(1e-12));
    CHECK(ql == Approx(std::sinh(a) / a).epsilon(1e-13));
  }
}

TEST_CASE("tensor and Smolyak grids: exact degrees, sizes, and convergence on a product of exps",
          "[quadrature]") {
  const std::vector<RuleKind> kinds = {RuleKind::hermite, RuleKind::legendre, RuleKind::hermite};
  for (std::size_t d = 1; d <= 3; ++d) {
    const std::span<const RuleKind> k(kinds.data(), d);
    for (int level = 1; level <= 5; ++level) {
      const Grid t = tensor_grid(k, level), s = smolyak_grid(k, level);
      CHECK(t.size() == static_cast<std::size_t>(tensor_grid_size(d, level)));
      CHECK(s.size() <= static_cast<std::size_t>(smolyak_grid_size(d, level)));
      if (d == 1) CHECK(s.size() == t.size());
      double wt = 0.0, ws = 0.0;
      for (double w : t.weights) wt += w;
      for (double w : s.weights) ws += w;
      CHECK(wt == Approx(1.0).epsilon(1e-14));
      CHECK(ws == Approx(1.0).epsilon(1e-14));
      // Every monomial x^a y^b z^c: the tensor grid is exact for each exponent up to
      // 2 level - 1, Smolyak for total degree up to 2 level - 1.
      const int top = 2 * level - 1;
      for (int a = 0; a <= top; ++a)
        for (int b = 0; b <= (d > 1 ? top : 0); ++b)
          for (int c = 0; c <= (d > 2 ? top : 0); ++c) {
            const int e[3] = {a, b, c};
            auto mono = [&](std::span<const double> x) {
              double v = 1.0;
              for (std::size_t j = 0; j < d; ++j) v *= std::pow(x[j], e[j]);
              return v;
            };
            double exact = 1.0;
            for (std::size_t j = 0; j < d; ++j) exact *= moment(kinds[j], e[j]);
            INFO("d " << d << " level " << level << " exponents " << a << " " << b << " " << c);
            CHECK(std::abs(grid_mean(t, mono) - exact) <= 1e-11 * std::max(1.0, exact));
            if (a + b + c <= top)
              CHECK(std::abs(grid_mean(s, mono) - exact) <= 1e-11 * std::max(1.0, exact));
          }
    }
  }
  // exp(0.5 x + 0.7 u + 0.3 y): the product of the one-dimensional moments; both grids converge.
  const double exact = std::exp(0.5 * 0.25) * std::sinh(0.7) / 0.7 * std::exp(0.5 * 0.09);
  auto f = [](std::span<const double> x) { return std::exp(0.5 * x[0] + 0.7 * x[1] + 0.3 * x[2]); };
  double previous = 1.0;
  for (int level = 1; level <= 7; ++level) {
    const double err = std::abs(grid_mean(smolyak_grid(kinds, level), f) - exact);
    CHECK(err < std::max(0.3 * previous, 1e-14));
    previous = err;
  }
  CHECK(previous < 1e-9);
  CHECK(std::abs(grid_mean(tensor_grid(kinds, 8), f) - exact) < 1e-12);
}

TEST_CASE("latent space: independent uniforms on Gauss-Legendre, correlation 1 one variable",
          "[quadrature]") {
  ToleranceCase c;
  c.name = "c";
  c.tolerances = {{0, 0.3, Distribution::uniform}, {1, 0.6, Distribution::normal}};
  const std::vector<double> nominal = {1.0, 2.0, 3.0};
  {
    const LatentSpace s(c);
    REQUIRE(s.dim() == 2);
    CHECK(s.kinds()[0] == RuleKind::legendre);
    CHECK(s.kinds()[1] == RuleKind::hermite);
    std::vector<double> v;
    const std::vector<double> x = {0.5, -1.5};
    s.map(nominal, x, v);
    CHECK(v[0] == Approx(1.0 + 0.3 * 0.5).epsilon(1e-14));
    CHECK(v[1] == Approx(2.0 - 0.2 * 1.5).epsilon(1e-14));
    CHECK(v[2] == 3.0);
  }
  c.correlations = {{0, 1, 0.5}};
  CHECK(LatentSpace(c).kinds() == std::vector<RuleKind>{RuleKind::hermite, RuleKind::hermite});
  c.tolerances[0].distribution = Distribution::normal;
  c.correlations = {{0, 1, 1.0}};
  const LatentSpace one(c);
  REQUIRE(one.dim() == 1);
  std::vector<double> v;
  const std::vector<double> x = {2.0};
  one.map(nominal, x, v);
  // Both move together by 2 sigma (in one direction or the other).
  CHECK(std::abs(v[0] - 1.0) == Approx(0.2).epsilon(1e-12));
  CHECK((v[1] - 2.0) * (v[0] - 1.0) > 0);
  CHECK(std::abs(v[1] - 2.0) == Approx(0.4).epsilon(1e-12));
}

TEST_CASE("adaptive Gauss-Kronrod resolves a kink and a square-root edge", "[quadrature]") {
  const double pdf = 1.0 / std::sqrt(2.0 * std::numbers::pi);
  // E|X| = sqrt(2 / pi), and E[X^2] = 1 alongside, as a second component.
  const AdaptiveResult a = adaptive_gauss_kronrod(
      [&](double x, std::span<double> out) {
        const double w = pdf * std::exp(-0.5 * x * x);
        out[0] = std::abs(x - 0.3) * w;
        out[1] = x * x * w;
      },
      2, -9.0, 9.0, 1e-13, 1e-12);
  CHECK(a.converged);
  const double e_abs = 2.0 * pdf * std::exp(-0.045) + 0.3 * std::erf(0.3 / std::sqrt(2.0));
  CHECK(std::abs(a.value[0] - e_abs) < 1e-11);
  CHECK(std::abs(a.value[1] - 1.0) < 1e-11);
  CHECK(a.error[0] < 1e-11);
  // int_{-1}^{1} sqrt(max(0, x)) dx = 2/3.
  const AdaptiveResult b = adaptive_gauss_kronrod(
      [](double x, std::span<double> out) { out[0] = std::sqrt(std::max(0.0, x)); }, 1, -1.0, 1.0,
      1e-12, 1e-12);
  CHECK(b.converged);
  CHECK(std::abs(b.value[0] - 2.0 / 3.0) < 1e-11);
}
