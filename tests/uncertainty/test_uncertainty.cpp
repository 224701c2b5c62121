// Tolerances, covariances, first-order propagation.
#include <catch2/catch.hpp>

#include "spinvar/analysis/moments.hpp"
#include "spinvar/model/uncertainty.hpp"

using namespace spinvar;

TEST_CASE("a normal tolerance is 3 sigma, a uniform one +-T", "[uncertainty]") {
  CHECK(standard_deviation({0, 0.3, Distribution::normal}) == Approx(0.1));
  CHECK(standard_deviation({0, 0.3, Distribution::uniform}) == Approx(0.3 / std::sqrt(3.0)));
}

TEST_CASE("covariance and a factor that survives correlation 1", "[uncertainty]") {
  ToleranceCase c;
  c.tolerances = {{0, 0.3, Distribution::normal}, {1, 0.6, Distribution::normal}};
  c.correlations = {{0, 1, 1.0}};
  const Eigen::MatrixXd cov = covariance(c);
  CHECK(cov(0, 0) == Approx(0.01));
  CHECK(cov(1, 1) == Approx(0.04));
  CHECK(cov(0, 1) == Approx(0.02));
  const Eigen::MatrixXd L = correlation_factor(c);
  CHECK((L * L.transpose() - correlation(c)).norm() < 1e-14);
  // With rho = 1 the two variables move as one: sigma of a + b is the sum of the sigmas.
  CHECK(propagate(Eigen::Vector2d(1, 1), cov) == Approx(0.3));
  CHECK(propagate(Eigen::Vector2d(1, -1), cov) == Approx(0.1));
}

TEST_CASE("first-order moment flags a spread that reaches zero frequency", "[uncertainty]") {
  Eigen::MatrixXd cov = Eigen::MatrixXd::Identity(1, 1) * 0.01;
  auto m = first_order_moment(2.0, Eigen::VectorXd::Constant(1, 1.0), cov, Status::ok);
  CHECK(m.status == Status::ok);
  CHECK(m.mean == 2.0);
  CHECK(m.std == Approx(0.1));
  m = first_order_moment(0.2, Eigen::VectorXd::Constant(1, 1.0), cov, Status::ok);
  CHECK(m.status == Status::near_bifurcation);
  m = first_order_moment(2.0, Eigen::VectorXd::Constant(1, 1.0), cov, Status::overdamped);
  CHECK(m.status == Status::overdamped);
  CHECK(std::isnan(m.std));
}
