// Variance shares: a hand-worked correlated case, and the sweep's first-order rows.
#include <catch2/catch.hpp>
#include <cmath>
#include <map>

#include "spinvar/run/sweep.hpp"
#include "spinvar/uncertainty/contributions.hpp"
#include "support/support.hpp"

namespace spinvar::test {

TEST_CASE("contributions split the covariance terms evenly", "[contributions]") {
  // g = (1, 2), sigma = (1, 1), rho = 0.5: var = 1 + 4 + 2 * 0.5 * 1 * 2 = 7,
  // shares g_i (Cov g)_i / var = 1 * 2 / 7 and 2 * 2.5 / 7.
  Eigen::VectorXd g(2);
  g << 1, 2;
  Eigen::MatrixXd cov(2, 2);
  cov << 1, 0.5, 0.5, 1;
  const auto c = contributions(g, cov);
  REQUIRE(c.size() == 2);
  CHECK(c[0].share == Approx(2.0 / 7).epsilon(1e-15));
  CHECK(c[1].share == Approx(5.0 / 7).epsilon(1e-15));
  CHECK(c[0].std_part == Approx(1.0));
  CHECK(c[1].std_part == Approx(2.0));
  // No variance: no shares.
  const auto z = contributions(Eigen::VectorXd::Zero(2), cov);
  CHECK(z[0].share == 0.0);
}

TEST_CASE("a sweep's first-order rows carry contributions that rebuild the std",
          "[contributions]") {
  Study s;
  s.name = "c";
  s.plugin = "double_pendulum";
  s.parameters = pendulum_model().parameters().nominal();
  s.speeds = {1.0, 4.0, 6.0};
  s.modes = {0, 1};
  ToleranceCase tc;
  tc.name = "a";
  for (std::size_t i : {std::size_t{2}, std::size_t{3}}) {
    Tolerance t;
    t.parameter = i;
    t.relative = 0.06;
    t.half_width = 0.06 * s.parameters[i];
    tc.tolerances.push_back(t);
  }
  tc.correlations.push_back({0, 1, 0.3});
  s.cases = {tc};
  s.methods = {method_spec("first_order")};
  const StudyResult r = run_study(pendulum_model(), s);
  std::map<std::pair<double, int>, std::vector<ContributionRow>> by_row;
  for (const auto& c : r.contributions) by_row[{c.speed, c.mode}].push_back(c);
  REQUIRE(by_row.size() == 6);
  for (const MomentRow& row : r.rows) {
    const auto& parts = by_row.at({row.speed, row.mode});
    REQUIRE(parts.size() == 2);
    // std^2 = sum of std_part^2 + 2 rho std_part_1 std_part_2 sign(g1 g2); shares sum to 1.
    const double sign = parts[0].sensitivity * parts[1].sensitivity >= 0 ? 1.0 : -1.0;
    const double var = parts[0].std_part * parts[0].std_part +
                       parts[1].std_part * parts[1].std_part +
                       2 * 0.3 * sign * parts[0].std_part * parts[1].std_part;
    CHECK(std::sqrt(var) == Approx(row.std).epsilon(1e-12));
    CHECK(parts[0].share + parts[1].share == Approx(1.0).epsilon(1e-12));
    CHECK(parts[0].parameter == "L1");
  }
}

}  // namespace spinvar::test
