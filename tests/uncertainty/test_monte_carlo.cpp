// Monte Carlo: sampling, its own error estimates, agreement with first order away from the
// bifurcation, and identical numbers for any thread count.
#include <tbb/global_control.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <cstring>
#include <random>

#include "spinvar/uncertainty/monte_carlo.hpp"
#include "support/support.hpp"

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
  o.samples = 2000;
  const std::vector<double> speeds{1.0};
  const std::vector<int> modes{0};
  const MonteCarloResult mc = monte_carlo(model, p, speeds, modes, c, o);
  CHECK(mc.points[0][0].status == Status::partial);
  CHECK(std::isfinite(mc.points[0][0].std));
  // The share refused is the normal's tail below L1's range (1e-6 m): Phi(-(1 - 1e-6)), within
  // four binomial standard errors.
  const double tail = 0.5 * std::erfc((1.0 - 1e-6) / std::sqrt(2.0));
  const double share = static_cast<double>(mc.points[0][0].failures) / 2000.0;
  CHECK(std::abs(share - tail) <= 4.0 * std::sqrt(tail * (1.0 - tail) / 2000.0));
}

namespace {

// Two-pass central sums of the non-NaN entries: the reference for the online moments.
struct TwoPass {
  double n = 0, mean = 0, m2 = 0, m3 = 0, m4 = 0;
  explicit TwoPass(const std::vector<double>& x) {
    for (double v : x)
      if (!std::isnan(v)) n += 1, mean += v;
    mean /= n;
    for (double v : x) {
      if (std::isnan(v)) continue;
      const double d = v - mean;
      m2 += d * d, m3 += d * d * d, m4 += d * d * d * d;
    }
  }
};

void same_bits(const MonteCarloPoint& a, const MonteCarloPoint& b) {
  CHECK(std::memcmp(&a.mean, &b.mean, sizeof(double)) == 0);
  CHECK(std::memcmp(&a.std, &b.std, sizeof(double)) == 0);
  CHECK(std::memcmp(&a.mean_se, &b.mean_se, sizeof(double)) == 0);
  CHECK(std::memcmp(&a.std_se, &b.std_se, sizeof(double)) == 0);
  CHECK(std::memcmp(&a.damping_ratio, &b.damping_ratio, sizeof(double)) == 0);
  CHECK(a.evaluations == b.evaluations);
  CHECK(a.failures == b.failures);
  CHECK(a.status == b.status);
}

}  // namespace

TEST_CASE("moments: online updates and pairwise merges agree with a two-pass computation",
          "[monte_carlo]") {
  std::mt19937_64 rng(3);
  std::lognormal_distribution<double> skewed(0.0, 0.8);
  // Large offset and a skewed spread: the case where naive power sums lose every digit.
  std::vector<double> x(5000);
  for (double& v : x) v = 1e6 + skewed(rng);
  for (std::size_t i = 0; i < x.size(); i += 97) x[i] = std::nan("");
  const TwoPass ref(x);
  for (std::size_t block : {std::size_t{1}, std::size_t{7}, std::size_t{64}, x.size()}) {
    INFO("block " << block);
    Moments all;
    for (std::size_t b = 0; b < x.size(); b += block) {
      Moments part;
      for (std::size_t i = b; i < std::min(x.size(), b + block); ++i) part.add(x[i], 0.25);
      all.merge(part);
    }
    CHECK(static_cast<double>(all.n) == ref.n);
    CHECK(all.failures == static_cast<std::int64_t>(x.size()) - all.n);
    CHECK(all.mean == Approx(ref.mean).epsilon(1e-14));
    CHECK(all.m2 == Approx(ref.m2).epsilon(1e-10));
    CHECK(all.m3 == Approx(ref.m3).epsilon(1e-8));
    CHECK(all.m4 == Approx(ref.m4).epsilon(1e-9));
    const MonteCarloPoint p = summarise(all);
    const double var = ref.m2 / (ref.n - 1);
    const double var_s2 = (ref.m4 / ref.n - var * var * (ref.n - 3) / (ref.n - 1)) / ref.n;
    CHECK(p.std == Approx(std::sqrt(var)).epsilon(1e-11));
    CHECK(p.std_se == Approx(std::sqrt(var_s2) / (2 * std::sqrt(var))).epsilon(1e-9));
    CHECK(p.damping_ratio == Approx(0.25).epsilon(1e-14));
    CHECK(p.status == Status::partial);
  }
  // A merge with an empty set changes nothing; an empty set merged with one copies it.
  Moments a, e;
  a.add(1.0, 0.0), a.add(2.0, 0.0);
  Moments b = a;
  b.merge(e);
  CHECK((b.n == a.n && b.mean == a.mean && b.m2 == a.m2));
  e.merge(a);
  CHECK((e.n == a.n && e.mean == a.mean && e.m2 == a.m2));
}

namespace {

// The pendulum samples of `layout` folded from scratch, or stopped after `stop_after` blocks
// and resumed from what was folded (through a copy, as a checkpoint would keep it).
SampleReduction fold(const SampleLayout& layout, bool replicated, std::uint64_t stop_after,
                     int threads) {
  const Model& model = pendulum_model();
  const auto p = model.parameters().nominal();
  static const std::vector<double> speeds{0.0, 2.0, 2.7, 3.5};
  static const std::vector<int> modes{0, 1};
  const ToleranceCase c = lengths(0.12);
  const Eigen::MatrixXd L = correlation_factor(c);
  const DrawDesign draw = [&](std::size_t s, std::vector<double>& v) {
    draw_sample(p, c, L, 11, s, v);
  };
  tbb::global_control g(tbb::global_control::max_allowed_parallelism,
                        static_cast<std::size_t>(threads));
  SampleReduction state = SampleReduction::start(speeds.size() * modes.size(), replicated);
  if (stop_after > 0) {
    std::atomic<bool> stop{false};
    SamplingControl control;
    control.stop = &stop;
    control.folded = [&](const SampleReduction& s) {
      if (s.blocks == stop_after) stop = true;
    };
    // Blocks already finished when the flag is set are still folded, in order.
    const bool done = reduce_samples(model, layout, draw, speeds, modes, {}, state, control);
    REQUIRE(state.blocks >= stop_after);
    REQUIRE(done == (state.blocks == layout.blocks()));
  }
  SampleReduction resumed = state;
  REQUIRE(reduce_samples(model, layout, draw, speeds, modes, {}, resumed));
  CHECK(resumed.blocks == layout.blocks());
  CHECK(resumed.samples == layout.samples());
  return resumed;
}

}  // namespace

TEST_CASE("reduce_samples: stopped and resumed anywhere, on any thread count, gives the same bits",
          "[monte_carlo][parallel]") {
  for (const bool replicated : {false, true}) {
    INFO("replicated " << replicated);
    SampleLayout layout;
    layout.block = 8;
    layout.segments =
        replicated ? std::vector<std::size_t>{41, 40, 40} : std::vector<std::size_t>{121};
    const SampleReduction whole = fold(layout, replicated, 0, 1);
    for (const auto& [stop_after, threads] :
         std::vector<std::pair<std::uint64_t, int>>{{1, 1}, {6, 2}, {layout.blocks() - 2, 2}}) {
      INFO("stopped after " << stop_after << " blocks on " << threads << " threads");
      const SampleReduction r = fold(layout, replicated, stop_after, threads);
      for (std::size_t j = 0; j < whole.pooled.size(); ++j) same_bits(r.point(j), whole.point(j));
    }
  }
}

TEST_CASE("reduce_samples: the folded moments are those of the samples taken one by one",
          "[monte_carlo]") {
  // The independent reference: each sample evaluated on its own, its values kept, and the
  // statistics computed from them in two passes.
  const Model& model = pendulum_model();
  const auto p = model.parameters().nominal();
  const std::vector<double> speeds{1.0, 3.0};
  const std::vector<int> modes{0, 1};
  const ToleranceCase c = lengths(0.3);  // wide: some samples fail near the bifurcation
  const Eigen::MatrixXd L = correlation_factor(c);
  const std::vector<std::size_t> sizes{30, 30, 29};
  const std::size_t n = 89, points = speeds.size() * modes.size();
  std::vector<std::vector<double>> values(points, std::vector<double>(n));
  std::vector<double> v;
  Workspace ws;
  for (std::size_t s = 0; s < n; ++s) {
    draw_sample(p, c, L, 4, s, v);
    std::vector<double> f(points, std::nan("")), z(points, std::nan(""));
    evaluate_sample(model, ws, v, speeds, modes, {}, f, z);
    for (std::size_t j = 0; j < points; ++j) values[j][s] = f[j];
  }
  SampleLayout layout;
  layout.block = 16;  // blocks of 16, 14; 16, 14; 16, 13
  layout.segments = sizes;
  SampleReduction r = SampleReduction::start(points, true);
  REQUIRE(reduce_samples(
      model, layout, [&](std::size_t s, std::vector<double>& q) { draw_sample(p, c, L, 4, s, q); },
      speeds, modes, {}, r));
  for (std::size_t j = 0; j < points; ++j) {
    const TwoPass all(values[j]);
    const MonteCarloPoint q = r.point(j);
    CHECK(static_cast<double>(q.evaluations) == all.n);
    CHECK(q.mean == Approx(all.mean).epsilon(1e-13));
    CHECK(q.std == Approx(std::sqrt(all.m2 / (all.n - 1))).epsilon(1e-11));
    // The replicates' means, and their spread.
    std::vector<double> means;
    std::size_t offset = 0;
    for (std::size_t size : sizes) {
      const TwoPass rep(std::vector<double>(values[j].begin() + static_cast<long>(offset),
                                            values[j].begin() + static_cast<long>(offset + size)));
      offset += size;
      if (rep.n >= 2) means.push_back(rep.mean);
    }
    const TwoPass spread(means);
    const double k = static_cast<double>(means.size());
    CHECK(q.mean_se == Approx(std::sqrt(spread.m2 / (k - 1) / k)).epsilon(1e-9));
  }
}
