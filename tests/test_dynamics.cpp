// The general formulation against closed forms derived independently of it.
#include <catch2/catch.hpp>
#include <random>

#include "spinvar/equilibrium.hpp"
#include "spinvar/tangent.hpp"
#include "support.hpp"

using namespace spinvar;
using namespace spinvar::test;

TEST_CASE("double pendulum: M, C, K at the equilibrium equal the closed form to 1e-8",
          "[dynamics]") {
  const Model& model = pendulum_model();
  Workspace ws;
  std::mt19937_64 rng(42);
  const Eigen::Matrix2d T = dp_transform();
  for (int set = 0; set < 12; ++set) {
    const std::vector<double> p = set == 0 ? model.parameters().nominal() : random_dp_params(rng);
    const auto cp = dp_params(p);
    const double wc = double_pendulum::critical_speed(cp);
    std::vector<double> speeds;
    for (int i = 0; i <= 60; ++i) speeds.push_back(3.5 * wc * i / 60.0);
    const auto path = follow_equilibrium(model, ws, p, speeds);
    for (std::size_t i = 0; i < speeds.size(); ++i) {
      if (std::abs(speeds[i] / wc - 1.0) < 1e-3) continue;  // the closed form's own band
      const auto ref = double_pendulum::solve(cp, speeds[i]);
      REQUIRE(ref.stable);
      INFO("set " << set << " speed " << speeds[i]);
      REQUIRE(path[i].status == Status::ok);
      const Eigen::Vector2d theta = T * path[i].q;
      CHECK(rel_err(theta(0), ref.theta1) < 1e-8);
      CHECK(rel_err(theta(1), ref.theta2) < 1e-8);
      const Tangent& t = path[i].tangent;
      CHECK(rel_err(t.M, T.transpose() * ref.M * T) < 1e-8);
      CHECK(rel_err(t.K, T.transpose() * ref.K * T) < 1e-8);
      CHECK(t.C.norm() < 1e-12 * t.K.norm());  // no gyroscopic coupling in the arms' plane
      CHECK(t.F.lpNorm<Eigen::Infinity>() < 1e-10 * (1.0 + t.K.norm()));
    }
  }
}

TEST_CASE("double pendulum: residual is minus the gradient of the effective potential",
          "[dynamics]") {
  // Away from equilibrium too: G(q) = -T^T grad V_eff(T q).
  const Model& model = pendulum_model();
  Workspace ws;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-1.2, 1.2), speed(0.0, 8.0);
  for (int k = 0; k < 50; ++k) {
    const std::vector<double> p = random_dp_params(rng);
    Eigen::VectorXd q(2);
    q << angle(rng), angle(rng);
    const double w = speed(rng);
    Tangent t;
    evaluate_tangent(model, ws, p, w, q, {}, true, t);
    const Eigen::Matrix2d T = dp_transform();
    const Eigen::Vector2d th = T * q;
    const Eigen::Vector2d g = double_pendulum::gradient(dp_params(p), w, th);
    CHECK(rel_err(t.F, -(T.transpose() * g)) < 1e-10);
    CHECK(rel_err(t.K, T.transpose() * double_pendulum::hessian(dp_params(p), w, th) * T) < 1e-9);
    CHECK(rel_err(t.M, T.transpose() * double_pendulum::mass(dp_params(p), th) * T) < 1e-12);
  }
}

TEST_CASE("slider: prismatic joint, spring and damper against the closed form", "[dynamics]") {
  const Model& model = slider_model();
  Workspace ws;
  for (double w : {0.0, 5.0, 12.0, 18.0}) {
    const std::vector<double> p{2.0, 800.0, 10.0, 0.3};
    Eigen::VectorXd guess(1);
    guess << 0.3;
    const Equilibrium e = solve_equilibrium(model, ws, p, w, guess);
    const double K = 800.0 - 2.0 * w * w;
    REQUIRE(e.status == Status::ok);
    CHECK(rel_err(e.q(0), 800.0 * 0.3 / K) < 1e-12);
    CHECK(rel_err(e.tangent.K(0, 0), K) < 1e-10);
    CHECK(rel_err(e.tangent.C(0, 0), 10.0) < 1e-12);
    CHECK(rel_err(e.tangent.M(0, 0), 2.0) < 1e-12);
  }
}
