// The study runner: methods agree where they should, thread count does not matter.
#include <catch2/catch.hpp>

#include "spinvar/errors.hpp"
#include "spinvar/sweep.hpp"
#include "support.hpp"

using namespace spinvar;
using namespace spinvar::test;

namespace {
Study small_study(std::vector<MethodSpec> methods) {
  const Model& model = pendulum_model();
  Study s;
  s.file = "inline.json";
  s.name = "small";
  s.plugin = "double_pendulum";
  s.parameters = model.parameters().nominal();
  for (int i = 0; i <= 30; ++i) s.speeds.push_back(0.2 * i);
  s.modes = {1, 2};
  ToleranceCase c;
  c.name = "T6";
  c.tolerances = {{2, 0.06, Distribution::normal}, {3, 0.06, Distribution::normal}};
  s.cases = {c};
  c.name = "T6m";
  c.tolerances.push_back({0, 0.15, Distribution::normal});
  c.correlations = {{0, 1, 0.5}};
  s.cases.push_back(c);
  s.methods = std::move(methods);
  return s;
}
}  // namespace

TEST_CASE("first order through the multibody formulation equals the analytic method", "[sweep]") {
  const Study s = small_study({{MethodKind::first_order}, {MethodKind::analytic}});
  const StudyResult r = run_study(pendulum_model(), s);
  REQUIRE(r.rows.size() == 2 * 2 * 31 * 2);
  CHECK(r.nominal.size() == 31);
  std::size_t compared = 0;
  for (std::size_t c = 0; c < 2; ++c)
    for (std::size_t i = 0; i < 31 * 2; ++i) {
      const MomentRow& fo = r.rows[c * 124 + i];
      const MomentRow& an = r.rows[c * 124 + 62 + i];
      REQUIRE(fo.method == "first_order");
      REQUIRE(an.method == "analytic");
      REQUIRE(fo.speed == an.speed);
      if (std::abs(fo.speed - 2.679) < 0.05) continue;  // both flag it; the numbers are huge
      CHECK(fo.status == an.status);
      if (fo.status != Status::ok) continue;
      CHECK(std::abs(fo.mean - an.mean) < 1e-8 * an.mean);
      CHECK(std::abs(fo.std - an.std) < 1e-8 * an.std);
      ++compared;
    }
  CHECK(compared > 100);
  CHECK(r.timings.size() == 2);
}

TEST_CASE("a study gives the same rows on 1 and 2 threads", "[sweep]") {
  Study s = small_study({{MethodKind::first_order}, {MethodKind::monte_carlo, 100, 3}});
  RunOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const StudyResult a = run_study(pendulum_model(), s, one);
  const StudyResult b = run_study(pendulum_model(), s, two);
  REQUIRE(a.rows.size() == b.rows.size());
  for (std::size_t i = 0; i < a.rows.size(); ++i) {
    CHECK(a.rows[i].mean == b.rows[i].mean);
    CHECK(a.rows[i].std == b.rows[i].std);
    CHECK(a.rows[i].status == b.rows[i].status);
  }
}

TEST_CASE("a mode beyond the model's degrees of freedom is an input error", "[sweep]") {
  Study s = small_study({{MethodKind::first_order}});
  s.modes = {1, 3};
  CHECK_THROWS_AS(run_study(pendulum_model(), s), InputError);
}
