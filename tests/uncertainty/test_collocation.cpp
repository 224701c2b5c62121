// Stochastic collocation through the whole pipeline, against moments of the slider's closed-form
// frequency integrated independently, and its convergence against Monte Carlo's and quasi
// Monte Carlo's (fitted slopes of error against evaluations).
#include <tbb/global_control.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "spinvar/common/errors.hpp"
#include "spinvar/run/sweep.hpp"
#include "spinvar/study/accuracy_study.hpp"
#include "spinvar/uncertainty/collocation.hpp"
#include "support/support.hpp"

using namespace spinvar;
using namespace spinvar::test;

namespace {

constexpr double kSpeed = 5.0;  // rad/s: K = k - m W^2 = 750 N/m, lightly damped

// The slider's damped frequency from its closed form.
double slider_frequency(double m, double k, double c) {
  return slider_lambda(m, k, c, kSpeed).imag();
}

// E[g] and E[g^2] of g(m, k) over k ~ N(800, sigma_k) and m uniform on 2 +- tm, by composite
// Simpson rules (nothing shared with the quadrature under test).
template <class G>
std::pair<double, double> slider_simpson(double sigma_k, double tm, G g) {
  const int nk = 2000, nm = tm > 0 ? 400 : 0;
  double s0 = 0.0, s1 = 0.0, s2 = 0.0;
  for (int a = 0; a <= nk; ++a) {
    const double xi = -10.0 + 20.0 * a / nk;
    const double wk = (a == 0 || a == nk ? 1.0 : (a % 2 ? 4.0 : 2.0)) * std::exp(-0.5 * xi * xi);
    for (int b = 0; b <= nm; ++b) {
      const double u = nm ? -1.0 + 2.0 * b / nm : 0.0;
      const double wm = nm ? (b == 0 || b == nm ? 1.0 : (b % 2 ? 4.0 : 2.0)) : 1.0;
      const double f = g(2.0 + tm * u, 800.0 + sigma_k * xi);
      s0 += wk * wm, s1 += wk * wm * f, s2 += wk * wm * f * f;
    }
  }
  return {s1 / s0, s2 / s0};
}

// Mean and standard deviation of the closed form's damped frequency.
std::pair<double, double> slider_moments(double sigma_k, double tm) {
  const auto [mean, second] =
      slider_simpson(sigma_k, tm, [](double m, double k) { return slider_frequency(m, k, 10.0); });
  return {mean, std::sqrt(second - mean * mean)};
}

// The mean damping ratio c / (2 sqrt(m (k - m W^2))) over the same distribution.
double slider_mean_damping(double sigma_k, double tm) {
  return slider_simpson(sigma_k, tm,
                        [](double m, double k) {
                          const double K = k - m * kSpeed * kSpeed;
                          // (Where K <= 0, 9.4 standard deviations out, the density is below
                          // 1e-19.)
                          return K > 0 ? 10.0 / (2.0 * std::sqrt(m * K)) : 0.0;
                        })
      .first;
}

Study slider_study(std::vector<MethodSpec> methods, bool two_variables) {
  const Model& model = slider_model();
  Study s;
  s.file = "inline.json";
  s.name = "slider";
  s.plugin = "slider";
  s.parameters = model.parameters().nominal();
  s.speeds = {kSpeed};
  s.modes = {0};
  ToleranceCase c;
  c.name = "k";
  c.tolerances = {{1, 240.0, Distribution::normal}};  // sigma_k = 80 N/m, 10 %
  if (two_variables) c.tolerances.push_back({0, 0.4, Distribution::uniform});  // m = 2 +- 0.4
  s.cases = {c};
  s.methods = std::move(methods);
  return s;
}

MethodSpec collocation(int level, CollocationGrid grid = CollocationGrid::tensor) {
  return method_spec("collocation", CollocationOptions{level, grid});
}

// Least-squares slope of log y against log x.
double slope(const std::vector<double>& x, const std::vector<double>& y) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double a = std::log(x[i]), b = std::log(y[i]);
    sx += a, sy += b, sxx += a * a, sxy += a * b;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

}  // namespace

TEST_CASE("collocation on the slider equals the closed form's moments, one and two variables",
          "[collocation]") {
  for (bool two : {false, true}) {
    const auto [mean, std] = slider_moments(80.0, two ? 0.4 : 0.0);
    INFO("two variables: " << two << ", exact mean " << mean << " std " << std);
    double previous = 1.0;
    for (int level : {2, 4, 6, 8}) {
      for (CollocationGrid g : {CollocationGrid::tensor, CollocationGrid::smolyak}) {
        const StudyResult r = run_study(slider_model(), slider_study({collocation(level, g)}, two));
        REQUIRE(r.rows.size() == 1);
        const MomentRow& row = r.rows[0];
        CHECK(row.method == "collocation");
        CHECK(row.status == Status::ok);
        const double err = std::abs(row.mean - mean) + std::abs(row.std - std);
        INFO("level " << level << " grid " << static_cast<int>(g) << ": " << row.mean << " "
                      << row.std << ", error " << err);
        if (level == 8) {
          CHECK(std::abs(row.mean - mean) < 1e-9 * mean);
          CHECK(std::abs(row.std - std) < 1e-7 * std);
          const double zeta = slider_mean_damping(80.0, two ? 0.4 : 0.0);
          CHECK(std::abs(row.damping_ratio - zeta) < 1e-9 * zeta);
        }
        if (g == CollocationGrid::tensor) {
          CHECK(err < std::max(0.1 * previous, 1e-9));
          previous = err;
          CHECK(row.evaluations == (two ? level * level : level));
        }
      }
    }
  }
}

TEST_CASE("collocation gives the same numbers on one and two threads", "[collocation][parallel]") {
  // More nodes than one chunk, so that the fold crosses chunks.
  const Study s = slider_study({collocation(40)}, true);
  RunOptions one, two;
  one.threads = 1, two.threads = 2;
  const StudyResult a = run_study(slider_model(), s, one), b = run_study(slider_model(), s, two);
  REQUIRE(a.rows.size() == 1);
  // The 40-point rule reaches 11.5 sigma: nodes where k = 800 + 80 x is below 0 (outside its
  // range) or the collar has no stable oscillation (4 m (k - m W^2) <= c^2) give no frequency,
  // as a Monte Carlo sample there would (status partial).
  long outside = 0;
  for (double x : gauss_rule(RuleKind::hermite, 40).nodes)
    for (double u : gauss_rule(RuleKind::legendre, 40).nodes) {
      const double k = 800.0 + 80.0 * x, m = 2.0 + 0.4 * u;
      if (k < 0 || 4 * m * (k - m * kSpeed * kSpeed) <= 100.0) ++outside;
    }
  CHECK(a.rows[0].evaluations == 1600 - outside);
  CHECK(a.rows[0].status == Status::partial);
  CHECK(b.rows[0].evaluations == a.rows[0].evaluations);
  CHECK(a.rows[0].mean == b.rows[0].mean);
  CHECK(a.rows[0].std == b.rows[0].std);
  CHECK(a.rows[0].damping_ratio == b.rows[0].damping_ratio);
}

TEST_CASE(
    "error against evaluations: Monte Carlo as N^-1/2, quasi Monte Carlo and collocation "
    "faster",
    "[collocation]") {
  const auto [mean, std] = slider_moments(80.0, 0.4);
  const std::vector<double> ns = {128, 512, 2048, 8192};
  std::vector<double> mc, qmc;
  for (double n : ns) {
    // Root mean square error of the standard deviation over independent seeds.
    double e_mc = 0.0, e_qmc = 0.0;
    constexpr int kSeeds = 8;
    for (int seed = 1; seed <= kSeeds; ++seed) {
      const auto samples = static_cast<std::size_t>(n);
      const StudyResult r = run_study(
          slider_model(),
          slider_study(
              {method_spec("monte_carlo", SamplingOptions{samples, std::uint64_t(seed)}),
               method_spec_from_json("quasi_monte_carlo", {{"samples", samples}, {"seed", seed}})},
              true));
      e_mc += std::pow(r.rows[0].std - std, 2);
      e_qmc += std::pow(r.rows[1].std - std, 2);
    }
    mc.push_back(std::sqrt(e_mc / kSeeds));
    qmc.push_back(std::sqrt(e_qmc / kSeeds));
  }
  const double s_mc = slope(ns, mc), s_qmc = slope(ns, qmc);
  INFO("Monte Carlo slope " << s_mc << ", quasi Monte Carlo slope " << s_qmc);
  CHECK(s_mc > -0.75);
  CHECK(s_mc < -0.3);
  CHECK(s_qmc < -0.75);
  // Collocation: the error falls by more than a decade per two levels (geometric convergence).
  std::vector<double> nodes, col;
  for (int level = 1; level <= 5; ++level) {
    const StudyResult r = run_study(slider_model(), slider_study({collocation(level)}, true));
    nodes.push_back(level * level);
    col.push_back(std::abs(r.rows[0].std - std) + 1e-16);
  }
  INFO("collocation errors " << col[0] << " " << col[2] << " " << col[4]);
  CHECK(col[4] < 1e-3 * col[0]);
  CHECK(slope(nodes, col) < -1.5);
}

TEST_CASE("collocation options: level and grid validated, too large a grid refused",
          "[collocation]") {
  ToleranceCase many;
  many.name = "many";
  for (std::size_t i = 0; i < 12; ++i) many.tolerances.push_back({i, 0.1, Distribution::normal});
  const LatentSpace space(many);
  CHECK_THROWS_WITH(collocation_grid(space, CollocationOptions{4, CollocationGrid::tensor}),
                    Catch::Contains("1.68e+07 nodes") && Catch::Contains("smolyak"));
  CHECK(collocation_grid(space, CollocationOptions{3, CollocationGrid::smolyak}).size() < 400);
}
