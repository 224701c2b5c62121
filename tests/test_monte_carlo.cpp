// Monte Carlo: sampling, its own error estimates, agreement with first order away from the
// bifurcation, and identical numbers for any thread count.
#include <tbb/global_control.h>

#include <catch2/catch.hpp>

#include "spinvar/monte_carlo.hpp"
#include "support.hpp"

using namespace spinvar;
using namespace spinvar::test;

namespace {
ToleranceCase lengths(double relative, double rho = 0.0) {
  ToleranceCase c;
  c.name = "L";
  c.tolerances = {{2, relative, Distribution::normal}, {3, relative, Distribution::normal}};
  if (rho != 0.0) c.correlations = {{0, 1, rho}};
  return c;
}
}  // namespace

TEST_CASE("draws have the requested moments and correlation", "[monte_carlo]") {
  const std::vector<double> nominal{3, 3, 1, 1, 9.80665};
  for (double rho : {0.0, 0.6, 1.0}) {
    const ToleranceCase c = lengths(0.06, rho);
    const Eigen::MatrixXd L = correlation_factor(c);
    const int n = 40000;
    double s1 = 0, s2 = 0, s11 = 0, s22 = 0, s12 = 0;
    std::vector<double> v;
    for (int i = 0; i < n; ++i) {
      draw_sample(nominal, c, L, 5, static_cast<std::uint64_t>(i), v);
      CHECK(v[0] == 3.0);
      const double a = v[2] - 1, b = v[3] - 1;
      s1 += a, s2 += b, s11 += a * a, s22 += b * b, s12 += a * b;
    }
    const double sd = 0.02;  // T / 3
    CHECK(std::abs(s1 / n) < 4 * sd / std::sqrt(n));
    CHECK(std::sqrt(s11 / n) == Approx(sd).epsilon(0.02));
    CHECK(std::sqrt(s22 / n) == Approx(sd).epsilon(0.02));
    CHECK(s12 / std::sqrt(s11 * s22) == Approx(rho).margin(0.02));
  }
  // Uniform: within +-T and with variance T^2 / 3.
  ToleranceCase u;
  u.tolerances = {{2, 0.1, Distribution::uniform}};
  std::vector<double> v;
  double s = 0;
  for (int i = 0; i < 20000; ++i) {
    draw_sample(nominal, u, correlation_factor(u), 9, static_cast<std::uint64_t>(i), v);
    REQUIRE(std::abs(v[2] - 1.0) <= 0.1);
    s += (v[2] - 1) * (v[2] - 1);
  }
  CHECK(std::sqrt(s / 20000) == Approx(0.1 / std::sqrt(3.0)).epsilon(0.02));
}

TEST_CASE("summarise: mean, std and their standard errors", "[monte_carlo]") {
  const std::vector<double> x{1, 2, 3, 4, std::nan("")}, z{0, 0, 0, 0, 0};
  const MonteCarloPoint p = summarise(x, z);
  CHECK(p.status == Status::partial);
  CHECK(p.evaluations == 4);
  CHECK(p.failures == 1);
  CHECK(p.mean == Approx(2.5));
  CHECK(p.std == Approx(std::sqrt(5.0 / 3.0)));
  CHECK(p.mean_se == Approx(std::sqrt(5.0 / 3.0 / 4.0)));
}

TEST_CASE("Monte Carlo agrees with first order within its own error away from the bifurcation",
          "[monte_carlo][slow]") {
  const Model& model = pendulum_model();
  const auto p = model.parameters().nominal();
  const std::vector<double> speeds{0.0, 1.0, 2.0, 4.0, 6.0, 8.0};
  const std::vector<int> modes{0, 1};
  const ToleranceCase c = lengths(0.03);
  MonteCarloOptions o;
  o.samples = 4000;
  o.seed = 17;
  const MonteCarloResult mc = monte_carlo(model, p, speeds, modes, c, o);
  const Eigen::MatrixXd cov = covariance(c);
  for (std::size_t i = 0; i < speeds.size(); ++i) {
    const auto ref = double_pendulum::solve(dp_params(p), speeds[i]);
    for (std::size_t j = 0; j < 2; ++j) {
      INFO("speed " << speeds[i] << " mode " << j + 1);
      const MonteCarloPoint& pt = mc.points[i][j];
      REQUIRE(pt.status == Status::ok);
      CHECK(pt.evaluations == 4000);
      const Eigen::Vector2d g(ref.domega(static_cast<Eigen::Index>(j), 2),
                              ref.domega(static_cast<Eigen::Index>(j), 3));
      const double sd = std::sqrt(g.dot(cov * g));
      // 4 standard errors, plus the second-order bias of the mean, which is O(sigma^2).
      CHECK(std::abs(pt.mean - ref.omega(static_cast<Eigen::Index>(j))) <
            4 * pt.mean_se + 0.02 * sd);
      CHECK(std::abs(pt.std - sd) < 4 * pt.std_se + 0.02 * sd);
    }
  }
}

TEST_CASE("Monte Carlo gives identical numbers on 1 and 2 threads", "[monte_carlo][parallel]") {
  const Model& model = pendulum_model();
  const auto p = model.parameters().nominal();
  const std::vector<double> speeds{0.0, 2.0, 2.7, 3.5, 6.0};
  const std::vector<int> modes{0, 1};
  MonteCarloOptions o;
  o.samples = 300;
  MonteCarloResult one, two;
  {
    tbb::global_control g(tbb::global_control::max_allowed_parallelism, 1);
    one = monte_carlo(model, p, speeds, modes, lengths(0.12), o);
  }
  {
    tbb::global_control g(tbb::global_control::max_allowed_parallelism, 2);
    two = monte_carlo(model, p, speeds, modes, lengths(0.12), o);
  }
  for (std::size_t i = 0; i < speeds.size(); ++i)
    for (std::size_t j = 0; j < 2; ++j) {
      CHECK(one.points[i][j].mean == two.points[i][j].mean);
      CHECK(one.points[i][j].std == two.points[i][j].std);
      CHECK(one.points[i][j].std_se == two.points[i][j].std_se);
    }
}

TEST_CASE("a draw outside a parameter's range is a failed sample, not a crash", "[monte_carlo]") {
  const Model& model = pendulum_model();
  const auto p = model.parameters().nominal();
  ToleranceCase c;
  c.tolerances = {{2, 3.0, Distribution::normal}};  // sigma = L1: some lengths are negative
  MonteCarloOptions o;
  o.samples = 200;
  const std::vector<double> speeds{1.0};
  const std::vector<int> modes{0};
  const MonteCarloResult mc = monte_carlo(model, p, speeds, modes, c, o);
  CHECK(mc.points[0][0].failures > 0);
  CHECK(mc.points[0][0].status == Status::partial);
  CHECK(std::isfinite(mc.points[0][0].std));
}
