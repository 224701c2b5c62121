// Sampling designs against moments known in closed form: plain Monte Carlo converges as
// N^-1/2, scrambled Sobol points faster on smooth integrands with honest standard errors from
// their scramblings, Latin hypercube points are stratified and integrate additive functions
// almost exactly.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <numeric>
#include <vector>

#include "spinvar/uncertainty/monte_carlo.hpp"
#include "spinvar/uncertainty/sampling.hpp"

using namespace spinvar;

namespace {

// d standard normal variables: parameters 0..d-1 with nominal 0 and T = 3 sigma = 3.
ToleranceCase unit_normals(std::size_t d) {
  ToleranceCase c;
  c.name = "unit";
  for (std::size_t j = 0; j < d; ++j) c.tolerances.push_back({j, 3.0, Distribution::normal});
  return c;
}

// f(z) = exp(a . z) for standard normal z: mean exp(|a|^2 / 2), variance
// exp(2 |a|^2) - exp(|a|^2).
const std::vector<double> a = {0.3, -0.2, 0.25, 0.1};
double f(const std::vector<double>& z) {
  double s = 0.0;
  for (std::size_t j = 0; j < a.size(); ++j) s += a[j] * z[j];
  return std::exp(s);
}
double a2() { return std::inner_product(a.begin(), a.end(), a.begin(), 0.0); }
double exact_mean() { return std::exp(0.5 * a2()); }
double exact_std() { return std::sqrt(std::exp(2 * a2()) - std::exp(a2())); }

// f over the Sobol points of `scramblings` scramblings of n points each, through
// map_unit_sample: the randomised quasi Monte Carlo estimate with its standard errors.
MonteCarloPoint qmc_estimate(std::size_t n, std::size_t scramblings, std::uint64_t seed) {
  const ToleranceCase c = unit_normals(a.size());
  const Eigen::MatrixXd L = correlation_factor(c);
  const std::vector<double> nominal(a.size(), 0.0);
  std::vector<double> x, zeta, z;
  for (std::size_t k = 0; k < scramblings; ++k) {
    const std::vector<double> u = sobol_points(n, a.size(), seed * 1000 + k);
    for (std::size_t i = 0; i < n; ++i) {
      map_unit_sample(nominal, c, L, std::span<const double>(u).subspan(i * a.size(), a.size()), z);
      x.push_back(f(z));
      zeta.push_back(0.0);
    }
  }
  const std::vector<std::size_t> sizes(scramblings, n);
  return replicated_summary(x, zeta, sizes);
}

MonteCarloPoint mc_estimate(std::size_t n, std::uint64_t seed) {
  const ToleranceCase c = unit_normals(a.size());
  const Eigen::MatrixXd L = correlation_factor(c);
  const std::vector<double> nominal(a.size(), 0.0);
  std::vector<double> x, zeta, z;
  for (std::size_t i = 0; i < n; ++i) {
    draw_sample(nominal, c, L, seed, i, z);
    x.push_back(f(z));
    zeta.push_back(0.0);
  }
  return summarise(x, zeta);
}

MonteCarloPoint lhs_estimate(std::size_t n, std::uint64_t seed,
                             double (*g)(const std::vector<double>&)) {
  const ToleranceCase c = unit_normals(a.size());
  const Eigen::MatrixXd L = correlation_factor(c);
  const std::vector<double> nominal(a.size(), 0.0);
  const std::vector<double> u = latin_hypercube_points(n, a.size(), seed);
  std::vector<double> x, zeta, z;
  for (std::size_t i = 0; i < n; ++i) {
    map_unit_sample(nominal, c, L, std::span<const double>(u).subspan(i * a.size(), a.size()), z);
    x.push_back(g(z));
    zeta.push_back(0.0);
  }
  return summarise(x, zeta);
}

// One point in each interval [k/n, (k+1)/n) of coordinate j.
bool stratified(const std::vector<double>& u, std::size_t n, std::size_t d, std::size_t j) {
  std::vector<int> hits(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = u[i * d + j];
    if (!(x > 0.0 && x < 1.0)) return false;
    ++hits[static_cast<std::size_t>(x * static_cast<double>(n))];
  }
  return std::all_of(hits.begin(), hits.end(), [](int h) { return h == 1; });
}

}  // namespace

TEST_CASE("sampling: the normal quantile inverts the normal distribution", "[sampling]") {
  CHECK(normal_quantile(0.5) == 0.0);
  CHECK(normal_quantile(0.975) == Approx(1.959963984540054).epsilon(1e-14));
  CHECK(normal_quantile(0.025) == Approx(-1.959963984540054).epsilon(1e-14));
  for (double u : {1e-300, 1e-12, 0.001, 0.3, 0.7, 0.999, 1.0 - 1e-16}) {
    const double z = normal_quantile(u);
    CHECK(std::isfinite(z));
    CHECK(0.5 * std::erfc(-z / std::numbers::sqrt2) == Approx(u).epsilon(1e-12));
  }
}

TEST_CASE("sampling: scrambled Sobol points are seeded nets in the open cube", "[sampling]") {
  const std::size_t n = 1024, d = 5;
  const std::vector<double> u = sobol_points(n, d, 7);
  REQUIRE(u.size() == n * d);
  // Scrambling keeps the net: every one-dimensional projection of 2^m points is stratified.
  for (std::size_t j = 0; j < d; ++j) CHECK(stratified(u, n, d, j));
  CHECK(sobol_points(n, d, 7) == u);  // seeded
  CHECK(sobol_points(n, d, 8) != u);
  // A prefix of the points is the same whatever n is asked for.
  const std::vector<double> head = sobol_points(10, d, 7);
  CHECK(std::equal(head.begin(), head.end(), u.begin()));
  CHECK(sobol_max_dimension() >= 1000);
  CHECK_THROWS_AS(sobol_points(4, 0, 1), std::invalid_argument);
  CHECK_THROWS_AS(sobol_points(4, sobol_max_dimension() + 1, 1), std::invalid_argument);
}

TEST_CASE("sampling: Latin hypercube points are stratified in every coordinate", "[sampling]") {
  const std::size_t n = 777, d = 3;
  const std::vector<double> u = latin_hypercube_points(n, d, 5);
  for (std::size_t j = 0; j < d; ++j) CHECK(stratified(u, n, d, j));
  CHECK(latin_hypercube_points(n, d, 5) == u);
  CHECK(latin_hypercube_points(n, d, 6) != u);
}

TEST_CASE("sampling: quasi Monte Carlo finds exact moments with honest errors", "[sampling]") {
  const MonteCarloPoint p = qmc_estimate(1024, 16, 1);
  CHECK(p.status == Status::ok);
  CHECK(p.evaluations == 16 * 1024);
  INFO("mean " << p.mean << " +- " << p.mean_se << ", exact " << exact_mean());
  INFO("std " << p.std << " +- " << p.std_se << ", exact " << exact_std());
  CHECK(std::abs(p.mean - exact_mean()) < 4 * p.mean_se);
  CHECK(std::abs(p.std - exact_std()) < 4 * p.std_se + 1e-4);
  // Far below what plain Monte Carlo reaches with as many samples.
  CHECK(p.mean_se < 0.1 * exact_std() / std::sqrt(16.0 * 1024));
}

TEST_CASE("sampling: Monte Carlo error falls as N^-1/2, quasi Monte Carlo faster", "[sampling]") {
  // Root mean square errors over independent seeds at N = 256 and N = 4096 (16 times more).
  auto rmse = [](auto estimate) {
    double ss = 0.0;
    const int seeds = 24;
    for (int s = 1; s <= seeds; ++s) {
      const double e = estimate(static_cast<std::uint64_t>(s)) - exact_mean();
      ss += e * e;
    }
    return std::sqrt(ss / seeds);
  };
  const double mc_small = rmse([](std::uint64_t s) { return mc_estimate(256, s).mean; });
  const double mc_large = rmse([](std::uint64_t s) { return mc_estimate(4096, s).mean; });
  const double qmc_small = rmse([](std::uint64_t s) { return qmc_estimate(256, 1, s).mean; });
  const double qmc_large = rmse([](std::uint64_t s) { return qmc_estimate(4096, 1, s).mean; });
  INFO("MC " << mc_small << " -> " << mc_large << ", QMC " << qmc_small << " -> " << qmc_large);
  // N^-1/2: a factor 4 (with 24 seeds the RMSE itself is known to about 15 %).
  CHECK(mc_small / mc_large == Approx(4.0).epsilon(0.4));
  CHECK(mc_large == Approx(exact_std() / 64.0).epsilon(0.35));
  // Scrambled nets on a smooth integrand: at least N^-1 here (a factor 16 would be N^-1).
  CHECK(qmc_small / qmc_large > 10.0);
  CHECK(qmc_large < 0.05 * mc_large);
}

TEST_CASE("sampling: Latin hypercube integrates an additive function almost exactly",
          "[sampling]") {
  // g = sum of a_j z_j + z_j^2: mean sum 1 = 4, variance sum (a_j^2 + 2).
  auto g = [](const std::vector<double>& z) {
    double s = 0.0;
    for (std::size_t j = 0; j < a.size(); ++j) s += a[j] * z[j] + z[j] * z[j];
    return s;
  };
  const MonteCarloPoint lhs = lhs_estimate(2000, 3, g);
  const double exact_sd = std::sqrt(a2() + 2.0 * a.size());
  INFO("mean " << lhs.mean << " std " << lhs.std << " (exact 4, " << exact_sd << ")");
  // Plain Monte Carlo would be off by about exact_sd / sqrt(2000) = 0.07.
  CHECK(std::abs(lhs.mean - 4.0) < 0.005);
  CHECK(lhs.std == Approx(exact_sd).epsilon(0.03));
  // The reported standard error is plain Monte Carlo's, an upper bound for the mean.
  CHECK(lhs.mean_se == Approx(lhs.std / std::sqrt(2000.0)));
  const MonteCarloPoint e = lhs_estimate(2000, 4, f);
  CHECK(std::abs(e.mean - exact_mean()) < 4 * e.mean_se);
}

TEST_CASE("sampling: correlated variables through the unit-cube map", "[sampling]") {
  ToleranceCase c = unit_normals(2);
  c.correlations = {{0, 1, 0.6}};
  c.tolerances[1].distribution = Distribution::uniform;
  c.tolerances[1].half_width = 2.0;
  const Eigen::MatrixXd L = correlation_factor(c);
  const std::size_t n = 4096;
  const std::vector<double> u = sobol_points(n, 2, 11);
  const std::vector<double> nominal = {1.0, 5.0};
  double s0 = 0, s1 = 0, min1 = 1e9, max1 = -1e9, s00 = 0, s11 = 0, s01 = 0;
  std::vector<double> v;
  for (std::size_t i = 0; i < n; ++i) {
    map_unit_sample(nominal, c, L, std::span<const double>(u).subspan(2 * i, 2), v);
    s0 += v[0];
    s1 += v[1];
    s00 += (v[0] - 1.0) * (v[0] - 1.0);
    s11 += (v[1] - 5.0) * (v[1] - 5.0);
    s01 += (v[0] - 1.0) * (v[1] - 5.0);
    min1 = std::min(min1, v[1]);
    max1 = std::max(max1, v[1]);
  }
  // The Gaussian copula: a normal and a uniform Phi(Z') with corr(Z, Z') = rho have correlation
  // rho sqrt(3 / pi) (E[Z Phi(Z')] = rho / (2 sqrt(pi)) over the uniform's sd 1 / sqrt(12)); the
  // uniform on 5 +- 2 has sd 2 / sqrt(3).
  const double sd1 = std::sqrt(s11 / n);
  CHECK(std::abs(sd1 - 2.0 / std::sqrt(3.0)) <= 1e-2 * 2.0 / std::sqrt(3.0));
  CHECK(std::abs(s01 / n / (std::sqrt(s00 / n) * sd1) - 0.6 * std::sqrt(3.0 / std::numbers::pi)) <=
        0.01);
  CHECK(s0 / n == Approx(1.0).margin(1e-3));
  CHECK(std::sqrt(s00 / n) == Approx(1.0).epsilon(1e-2));
  CHECK(s1 / n == Approx(5.0).margin(1e-3));
  CHECK(min1 > 3.0);  // uniform on 5 +- 2
  CHECK(max1 < 7.0);
  CHECK(min1 < 3.01);
}

TEST_CASE("sampling: replicated summary takes its errors from the replicates", "[sampling]") {
  // Two replicates with means 1 and 3: pooled mean 2, standard error |3 - 1| / 2 = 1.
  const std::vector<double> x = {0.0, 2.0, 2.0, 4.0}, z(4, 0.1);
  const std::vector<std::size_t> sizes = {2, 2};
  const MonteCarloPoint p = replicated_summary(x, z, sizes);
  CHECK(p.mean == 2.0);
  CHECK(p.mean_se == Approx(1.0));
  CHECK(p.std_se == Approx(0.0).margin(1e-15));  // both replicates have std sqrt(2)
  CHECK(p.damping_ratio == Approx(0.1));
  // A replicate without enough values leaves one: no error estimate, never a made-up one.
  const std::vector<double> y = {0.0, 2.0, std::nan(""), 4.0};
  const MonteCarloPoint q = replicated_summary(y, z, sizes);
  CHECK(q.status == Status::partial);
  CHECK(std::isnan(q.mean_se));
}

TEST_CASE("sampling: Halton points are the radical inverses rotated by a seeded shift",
          "[sampling]") {
  // Point 0 is the shift alone (the radical inverse of 0 is 0): point i less point 0, modulo 1,
  // is the radical inverse of i, written out here digit by digit.
  auto radical_inverse = [](unsigned i, unsigned base) {
    double r = 0.0, scale = 1.0 / base;
    for (; i > 0; i /= base, scale /= base) r += (i % base) * scale;
    return r;
  };
  const unsigned primes[] = {2,  3,  5,  7,  11, 13, 17, 19, 23, 29, 31, 37, 41,
                             43, 47, 53, 59, 61, 67, 71, 73, 79, 83, 89, 97};
  const std::size_t d = 27;  // past the 25 bases: they cycle
  for (std::uint64_t seed : {1ull, 7ull, 123456789ull}) {
    std::vector<double> u0(d), u(d);
    halton_point(0, seed, u0);
    for (double x : u0) CHECK((x >= 0.0 && x < 1.0));
    for (unsigned i : {1u, 2u, 5u, 12u, 1000u}) {
      halton_point(i, seed, u);
      for (std::size_t j = 0; j < d; ++j) {
        INFO("seed " << seed << " point " << i << " coordinate " << j);
        CHECK((u[j] >= 0.0 && u[j] < 1.0));
        double diff = u[j] - u0[j];
        diff -= std::floor(diff);
        const double expect = radical_inverse(i, primes[j % 25]);
        CHECK(std::min(std::abs(diff - expect), 1.0 - std::abs(diff - expect)) <= 1e-14);
      }
    }
  }
  // 1, then 1/2 in base 2: 5 = 101 in binary reverses to 0.101 = 0.625; in base 3, 5 = 12
  // reverses to 0.21 = 7/9.
  CHECK(radical_inverse(5, 2) == 0.625);
  CHECK(std::abs(radical_inverse(5, 3) - 7.0 / 9.0) < 1e-15);
  // Different seeds rotate differently.
  std::vector<double> a(3), b(3);
  halton_point(3, 1, a);
  halton_point(3, 2, b);
  CHECK(a != b);
}
