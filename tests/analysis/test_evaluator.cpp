// The first-order evaluator against the double pendulum's closed form: the path it builds, the
// frequencies and first-order standard deviations at the asked speeds, sensitivities only where
// asked, and the mode status of a point without a stable equilibrium.
#include <catch2/catch.hpp>
#include <cmath>

#include "spinvar/analysis/evaluator.hpp"
#include "support/support.hpp"

using namespace spinvar;
using namespace spinvar::test;

TEST_CASE("continuation_path reaches every needed speed from rest in bounded steps",
          "[evaluator]") {
  const std::vector<double> needed{0.0, 0.3, 2.0, 2.05, 7.5};
  for (double step : {0.1, 0.5, 3.0}) {
    INFO("step " << step);
    const std::vector<double> path = continuation_path(needed, step);
    REQUIRE(path.front() == 0.0);
    for (std::size_t i = 1; i < path.size(); ++i) {
      CHECK(path[i] > path[i - 1]);
      CHECK(path[i] - path[i - 1] <= step * (1 + 1e-12));
    }
    for (double w : needed) CHECK(std::find(path.begin(), path.end(), w) != path.end());
    // The fewest equal steps between needed speeds: ceil(gap / step) each.
    std::size_t expect = 1;
    for (std::size_t i = 1; i < needed.size(); ++i)
      expect += static_cast<std::size_t>(std::ceil((needed[i] - needed[i - 1]) / step - 1e-9));
    CHECK(path.size() == expect);
  }
  CHECK_THROWS_AS(continuation_path(needed, 0.0), std::invalid_argument);
}

TEST_CASE("the evaluator's frequencies and first-order std equal the closed form's",
          "[evaluator]") {
  const Model& model = pendulum_model();
  const std::vector<double> p = model.parameters().nominal();
  const double wc = double_pendulum::critical_speed(dp_params(p));
  EvaluationRequest rq;
  rq.speeds = {0.3 * wc, 1.5 * wc, 2.5 * wc};
  rq.sensitivities = {true, false, true};
  rq.modes = {0, 1};
  rq.variables = {0, 1, 2, 3};  // m1, m2, L1, L2
  const Eigen::Vector4d sigma(0.01 * p[0], 0.02 * p[1], 0.005 * p[2], 0.01 * p[3]);
  rq.covariance = sigma.cwiseAbs2().asDiagonal();
  rq.continuation_step = 0.1 * wc;
  Workspace ws;
  const Evaluation ev = evaluate(model, ws, p, rq);

  const NominalPath& path = ev.path;
  REQUIRE(ev.at.size() == 3);
  REQUIRE(ev.values.size() == 3);
  CHECK(path.speeds.front() == 0.0);
  for (std::size_t i = 1; i < path.speeds.size(); ++i)
    CHECK(path.speeds[i] - path.speeds[i - 1] <= 0.1 * wc * (1 + 1e-12));
  for (std::size_t k = 0; k < 3; ++k) {
    INFO("speed " << rq.speeds[k]);
    CHECK(path.speeds[ev.at[k]] == rq.speeds[k]);
    const auto cf = double_pendulum::solve(dp_params(p), rq.speeds[k]);
    REQUIRE(cf.stable);
    // Sensitivities exactly where asked.
    CHECK((path.sensitivities[ev.at[k]].dfrequency.size() > 0) == rq.sensitivities[k]);
    for (std::size_t j = 0; j < 2; ++j) {
      INFO("mode " << j);
      const ModeValue& v = ev.values[k][j];
      REQUIRE(v.status == Status::ok);
      CHECK(mode_status(path, ev.at[k], j) == Status::ok);
      const double w = cf.omega(static_cast<Eigen::Index>(j));
      CHECK(std::abs(v.frequency - w) <= 1e-9 * w);
      CHECK(std::abs(v.natural_frequency - w) <= 1e-9 * w);  // undamped
      if (!rq.sensitivities[k]) {
        CHECK(std::isnan(v.std));
        CHECK(v.gradient.size() == 0);
        continue;
      }
      // std^2 = sum (d omega / d b_i sigma_i)^2 with the closed form's total derivatives.
      double var = 0.0;
      for (Eigen::Index i = 0; i < 4; ++i) {
        const double g = cf.domega(static_cast<Eigen::Index>(j), i);
        CHECK(std::abs(v.gradient(i) - g) <= 1e-8 * std::abs(g) + 1e-12 * w / p[i]);
        var += g * g * sigma(i) * sigma(i);
      }
      CHECK(std::abs(v.std - std::sqrt(var)) <= 1e-8 * std::sqrt(var));
      CHECK(std::abs(v.spread - 3.0 * std::sqrt(var) / w) <= 1e-8 * v.spread);
    }
  }
}

TEST_CASE("the evaluator's path is the asked speeds without a continuation step", "[evaluator]") {
  const Model& model = pendulum_model();
  const std::vector<double> p = model.parameters().nominal();
  const double wc = double_pendulum::critical_speed(dp_params(p));
  EvaluationRequest rq;
  rq.speeds = {0.0, 0.5 * wc, 0.9 * wc};
  rq.modes = {1};
  Workspace ws;
  const Evaluation ev = evaluate(model, ws, p, rq);
  CHECK(ev.path.speeds == rq.speeds);
  CHECK(ev.path.sensitivities.empty());  // no variables: none asked
  for (std::size_t k = 0; k < 3; ++k) {
    CHECK(ev.at[k] == k);
    const double w = double_pendulum::solve(dp_params(p), rq.speeds[k]).omega(1);
    CHECK(std::abs(ev.values[k][0].frequency - w) <= 1e-9 * w);
    CHECK(std::isnan(ev.values[k][0].std));
  }
  // A mode the model does not have fails; it does not read past the modes.
  CHECK(mode_status(ev.path, 0, 2) == Status::failed);
  CHECK(mode_value(ev.path, 0, 2, nullptr).status == Status::failed);
}

TEST_CASE("the evaluator takes a speed asked twice once, and refuses a negative one",
          "[evaluator][parallel]") {
  const Model& model = pendulum_model();
  const std::vector<double> p = model.parameters().nominal();
  const double wc = double_pendulum::critical_speed(dp_params(p));
  EvaluationRequest rq;
  rq.speeds = {0.5 * wc, 1.5 * wc, 1.5 * wc};
  rq.modes = {0};
  rq.variables = {2, 3};
  rq.covariance = Eigen::Matrix2d::Identity() * 1e-6;
  rq.continuation_step = 0.2 * wc;
  rq.parallel = true;
  Workspace ws;
  const Evaluation ev = evaluate(model, ws, p, rq);
  REQUIRE(ev.at[1] == ev.at[2]);
  const auto cf = double_pendulum::solve(dp_params(p), 1.5 * wc);
  const double g2 = cf.domega(0, 2), g3 = cf.domega(0, 3);
  const double expect = std::sqrt(1e-6 * (g2 * g2 + g3 * g3));
  for (std::size_t k : {1u, 2u}) {
    REQUIRE(ev.values[k][0].status == Status::ok);
    CHECK(std::abs(ev.values[k][0].std - expect) <= 1e-8 * expect);
  }
  rq.speeds = {-1.0, 1.0};
  CHECK_THROWS_AS(evaluate(model, ws, p, rq), std::invalid_argument);
}
