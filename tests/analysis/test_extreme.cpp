// Extreme cases: speeds within 1e-6 rad/s of the bifurcation and up to
// 1000 rad/s, critical damping approached and passed, no damping, stiff springs, large mass
// ratios, tolerances from 0.01 % to 30 %. Every row finite with the right status; Monte Carlo
// near critical damping against an exact quadrature that counts the overdamped samples; the
// sensitivities of an overdamped mode, and of the damping ratio at zero damping, against
// central differences of the whole pipeline; Newton judged by its residual; mode tracking.
#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <numeric>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "plugins/double_pendulum/closed_form.hpp"
#include "plugins/governor/closed_form.hpp"
#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/analysis/sensitivity.hpp"
#include "spinvar/analysis/tracking.hpp"
#include "spinvar/run/sweep.hpp"
#include "spinvar/uncertainty/monte_carlo.hpp"
#include "support/support.hpp"

using namespace spinvar;
using namespace spinvar::test;
namespace gv = spinvar::governor;

namespace {

Eigen::VectorXd slider_guess() { return Eigen::VectorXd::Constant(1, 0.3); }

// The slider's damped frequency in closed form: sqrt(K/m - c^2/(4 m^2)), 0 once overdamped.
double slider_damped(double m, double k, double c, double w) {
  const double d = (k - m * w * w) / m - c * c / (4.0 * m * m);
  return d > 0 ? std::sqrt(d) : 0.0;
}

bool valued(Status s) {
  return s == Status::ok || s == Status::partial || s == Status::overdamped || doubtful(s);
}

// Every row of a study result is sound: a row with a value has finite numbers, a row without
// one says why in its status; no column holds an infinity; the first-order validity columns are
// there wherever first order has a value.
void check_sound(const StudyResult& r) {
  REQUIRE(!r.rows.empty());
  for (const MomentRow& row : r.rows) {
    INFO(row.case_name << " " << row.method << " speed " << row.speed << " mode " << row.mode
                       << " status " << to_string(row.status));
    if (valued(row.status)) {
      CHECK(std::isfinite(row.mean));
      CHECK(std::isfinite(row.std));
      CHECK(row.std >= 0.0);
      CHECK(std::isfinite(row.damping_ratio));
    } else {
      CHECK((row.status == Status::no_equilibrium || row.status == Status::failed ||
             row.status == Status::unstable || row.status == Status::not_converged ||
             row.status == Status::singular_configuration ||
             row.status == Status::tracking_failed));
    }
    for (double x : {row.overdamped_fraction, row.failed_fraction, row.tracking_failed_fraction,
                     row.nonlinearity, row.bifurcation_margin, row.damping_margin, row.residual,
                     row.stiffness_condition})
      CHECK(!std::isinf(x));
    if (row.method == "first_order" && valued(row.status)) {
      CHECK(std::isfinite(row.nonlinearity));
      CHECK(std::isfinite(row.bifurcation_margin));
      CHECK(std::isfinite(row.damping_margin));
      CHECK(std::isfinite(row.residual));
      CHECK(row.residual <= 1e-9);
      CHECK(std::isfinite(row.stiffness_condition));
    }
    if (row.method == "monte_carlo") {
      CHECK(row.overdamped_fraction >= 0.0);
      CHECK(row.failed_fraction >= 0.0);
      CHECK(row.overdamped_fraction + row.failed_fraction <= 1.0);
      CHECK(row.tracking_failed_fraction >= 0.0);
      CHECK(row.tracking_failed_fraction <= row.failed_fraction);
      if (row.status == Status::ok) CHECK(row.failed_fraction == 0.0);
      if (row.status == Status::partial) CHECK(row.failed_fraction > 0.0);
    }
  }
}

Study make_study(const Model& model, std::string plugin, std::vector<double> speeds,
                 std::vector<ToleranceCase> cases, std::size_t samples,
                 std::vector<int> modes /* 0-based */) {
  Study s;
  s.file = "inline.json";
  s.name = "extreme";
  s.plugin = std::move(plugin);
  s.parameters = model.parameters().nominal();
  s.speeds = std::move(speeds);
  s.modes = std::move(modes);
  s.cases = std::move(cases);
  SamplingOptions mc;
  mc.samples = samples;
  mc.seed = 7;
  s.methods = {method_spec("first_order"), method_spec("monte_carlo", mc)};
  return s;
}

ToleranceCase tolerance_case(std::string name, std::vector<std::size_t> params, double relative,
                             std::span<const double> nominal) {
  ToleranceCase c;
  c.name = std::move(name);
  for (std::size_t p : params)
    c.tolerances.push_back({p, relative * std::abs(nominal[p]), Distribution::normal, relative});
  return c;
}

const MomentRow* find_row(const StudyResult& r, const std::string& c, const std::string& method,
                          double speed, int mode) {
  for (const MomentRow& row : r.rows)
    if (row.case_name == c && row.method == method && row.speed == speed && row.mode == mode)
      return &row;
  return nullptr;
}

// Means and standard deviations of N quantities over independent samples drawn by the test,
// with their standard errors (from the fourth central moment): a Monte Carlo reference that
// shares nothing with the framework's sampling but the distribution. `value(rng, x)` draws one
// sample and stores its N values in x, or returns false where the sample has none.
struct Reference {
  double mean = 0, std = 0, mean_se = 0, std_se = 0;
  int failed = 0;
};

template <std::size_t N, class F>
std::array<Reference, N> sample_reference(F value, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::array<double, N>> xs;
  int failed = 0;
  for (int i = 0; i < n; ++i) {
    std::array<double, N> x{};
    if (value(rng, x))
      xs.push_back(x);
    else
      ++failed;
  }
  std::array<Reference, N> out;
  const auto m = static_cast<double>(xs.size());
  for (std::size_t k = 0; k < N; ++k) {
    Reference& r = out[k];
    r.failed = failed;
    for (const auto& x : xs) r.mean += x[k] / m;
    double m2 = 0, m4 = 0;
    for (const auto& x : xs) {
      const double d = (x[k] - r.mean) * (x[k] - r.mean);
      m2 += d / m;
      m4 += d * d / m;
    }
    r.std = std::sqrt(m2 * m / (m - 1));
    r.mean_se = r.std / std::sqrt(m);
    r.std_se = r.std > 0 ? std::sqrt(std::max(0.0, m4 - m2 * m2) / m) / (2.0 * r.std) : 0.0;
  }
  return out;
}

// A sampled row against a reference: within 4.5 combined standard errors.
void check_sampled(const MomentRow& row, const Reference& ref) {
  INFO("Monte Carlo " << row.mean << " +- " << row.mean_se << ", std " << row.std << " +- "
                      << row.std_se << "; reference " << ref.mean << " +- " << ref.mean_se
                      << ", std " << ref.std << " +- " << ref.std_se);
  CHECK(std::abs(row.mean - ref.mean) <= 4.5 * std::hypot(row.mean_se, ref.mean_se));
  CHECK(std::abs(row.std - ref.std) <= 4.5 * std::hypot(row.std_se, ref.std_se));
}

// The double pendulum's rows against its closed form at every speed: first order's mean is the
// nominal frequency and its std that of the closed form's derivatives; Monte Carlo's against
// the closed form over samples of its own. First order within 1e-6 (relative) of the critical
// speed is left out: the closed form's conditioning, not the framework's, limits it there. A
// case's tolerances are on L1 and L2.
void check_pendulum(const StudyResult& r, const Study& s, int samples) {
  const double_pendulum::Params cp = dp_params(s.parameters);
  const double wc = double_pendulum::critical_speed(cp);
  int compared = 0, untracked = 0;
  for (const ToleranceCase& c : s.cases) {
    std::array<double, 2> sigma{};  // L1, L2: a normal's T is 3 sigma
    for (const Tolerance& t : c.tolerances) sigma.at(t.parameter - 2) = t.half_width / 3.0;
    for (double w : s.speeds) {
      const double_pendulum::Point ref = double_pendulum::solve(cp, w);
      REQUIRE(ref.stable);
      const auto sampled = sample_reference<2>(
          [&](std::mt19937_64& rng, std::array<double, 2>& x) {
            std::normal_distribution<double> z;
            double_pendulum::Params q = cp;
            q.L1 += sigma[0] * z(rng);
            q.L2 += sigma[1] * z(rng);
            const double_pendulum::Point pt = double_pendulum::solve(q, w);
            x = {pt.omega(0), pt.omega(1)};
            return pt.stable;
          },
          samples, 1000 + static_cast<std::uint64_t>(compared));
      for (int mode : {1, 2}) {
        INFO(c.name << ", speed " << w << ", mode " << mode);
        const auto i = static_cast<std::size_t>(mode - 1);
        const MomentRow* fo = find_row(r, c.name, "first_order", w, mode);
        const MomentRow* mc = find_row(r, c.name, "monte_carlo", w, mode);
        REQUIRE(fo);
        REQUIRE(mc);
        if (fo->status == Status::tracking_failed) {
          // Which mode is which is not known along this path (with one arm a million times
          // lighter the two modes are nearly degenerate and go soft together): said, not
          // guessed, and the samples say so too.
          CHECK(mc->tracking_failed_fraction > 0.0);
          ++untracked;
          continue;
        }
        REQUIRE(valued(fo->status));
        const double omega = ref.omega(static_cast<Eigen::Index>(i));
        if (std::abs(w * w / (wc * wc) - 1.0) >= 1e-6) {
          const auto row = static_cast<Eigen::Index>(i);
          const double fo_std = std::hypot(ref.domega(row, double_pendulum::kL1) * sigma[0],
                                           ref.domega(row, double_pendulum::kL2) * sigma[1]);
          CHECK(std::abs(fo->mean - omega) <= 1e-8 * omega);
          CHECK(std::abs(fo->std - fo_std) <= 1e-6 * fo_std + 1e-12 * omega);
          // The validity columns: zero frequency omega / sigma standard deviations away (capped);
          // undamped, critical damping never in reach.
          const double margin = fo_std > 0 ? std::min(omega / fo_std, kValidityCap) : kValidityCap;
          CHECK(std::abs(fo->bifurcation_margin - margin) <= 1e-6 * margin);
          CHECK(fo->damping_margin == kValidityCap);
          // The nonlinearity by hand: the closed form one standard deviation either side along
          // the first-order direction u = sigma g / s in the standard normals, then the secant
          // slope d and curvature k against first order's slope s.
          if (fo_std > 0) {
            auto along = [&](double t) {
              double_pendulum::Params q = cp;
              q.L1 += t * sigma[0] * sigma[0] * ref.domega(row, double_pendulum::kL1) / fo_std;
              q.L2 += t * sigma[1] * sigma[1] * ref.domega(row, double_pendulum::kL2) / fo_std;
              return double_pendulum::solve(q, w).omega(row);
            };
            const double up = along(1.0), down = along(-1.0);
            const double d = (up - down) / 2.0, k = up - 2.0 * omega + down;
            const double departure = std::sqrt((d - fo_std) * (d - fo_std) + k * k / 2.0);
            CHECK(std::abs(fo->nonlinearity * fo_std - departure) <=
                  1e-4 * departure + 1e-9 * omega);
          }
        }
        REQUIRE(mc->status == Status::ok);
        REQUIRE(sampled[i].failed == 0);
        if (sampled[i].std > 1e-9 * omega) {
          check_sampled(*mc, sampled[i]);
        } else {
          // A spread below the frequencies' rounding (mode 1 at 1000 rad/s is the speed): both
          // there, where the reference's own noise is all it measures.
          CHECK(std::abs(mc->mean - sampled[i].mean) <= 1e-9 * omega);
          CHECK(mc->std <= 1e-9 * omega);
        }
        ++compared;
      }
    }
  }
  CHECK(compared > untracked);
}

gv::Params governor_params(std::span<const double> p) {
  gv::Params c;
  for (int b = 0; b < gv::kParams; ++b) c[b] = p[static_cast<std::size_t>(b)];
  return c;
}

// The governor's first-order and Monte Carlo rows (mode 1) against its closed form at every
// speed, as check_pendulum; an overdamped design counts with damped frequency 0. Monte Carlo
// only for the cases named in `sampled_cases`, over `samples` samples of the closed form.
void check_governor(const StudyResult& r, const Study& s,
                    const std::vector<std::string>& sampled_cases, int samples) {
  const gv::Params cp = governor_params(s.parameters);
  int compared = 0;
  for (const ToleranceCase& c : s.cases)
    for (double w : s.speeds) {
      INFO(c.name << ", speed " << w);
      const gv::Point ref = gv::solve(cp, w);
      REQUIRE(ref.converged);
      REQUIRE(ref.stable);
      const MomentRow* fo = find_row(r, c.name, "first_order", w, 1);
      REQUIRE(fo);
      if (ref.overdamped) {
        CHECK(fo->status == Status::overdamped);
        CHECK(fo->mean == 0.0);
      } else {
        REQUIRE(valued(fo->status));
        double var = 0;
        for (const Tolerance& t : c.tolerances)
          var += std::pow(ref.dfrequency[t.parameter] * t.half_width / 3.0, 2);
        CHECK(std::abs(fo->mean - ref.frequency) <= 1e-8 * ref.frequency);
        CHECK(std::abs(fo->std - std::sqrt(var)) <= 1e-6 * std::sqrt(var) + 1e-12 * ref.frequency);
        const double margin =
            var > 0 ? std::min(ref.frequency / std::sqrt(var), kValidityCap) : kValidityCap;
        CHECK(std::abs(fo->bifurcation_margin - margin) <= 1e-6 * margin);
        // The nonlinearity by hand, as check_pendulum's (an overdamped side at frequency 0).
        const double s1 = std::sqrt(var);
        if (s1 > 0) {
          auto along = [&](double t) {
            gv::Params q = cp;
            for (const Tolerance& tol : c.tolerances) {
              const double sd = tol.half_width / 3.0;
              q[static_cast<int>(tol.parameter)] +=
                  t * sd * sd * ref.dfrequency[tol.parameter] / s1;
            }
            const gv::Point pt = gv::solve(q, w);
            return pt.overdamped ? 0.0 : pt.frequency;
          };
          const double up = along(1.0), down = along(-1.0);
          const double d = (up - down) / 2.0, k = up - 2.0 * ref.frequency + down;
          const double departure = std::sqrt((d - s1) * (d - s1) + k * k / 2.0);
          CHECK(std::abs(fo->nonlinearity * s1 - departure) <=
                1e-4 * departure + 1e-9 * ref.frequency);
        }
      }
      // Critical damping (1 - zeta) / sigma_zeta standard deviations away, overdamped or not.
      double var_z = 0;
      for (const Tolerance& t : c.tolerances)
        var_z += std::pow(ref.ddamping[t.parameter] * t.half_width / 3.0, 2);
      const double dmargin = var_z > 0 ? std::clamp((1.0 - ref.damping_ratio) / std::sqrt(var_z),
                                                    -kValidityCap, kValidityCap)
                                       : kValidityCap;
      CHECK(std::abs(fo->damping_margin - dmargin) <= 1e-6 * std::abs(dmargin) + 1e-9);
      if (std::find(sampled_cases.begin(), sampled_cases.end(), c.name) == sampled_cases.end())
        continue;
      const MomentRow* mc = find_row(r, c.name, "monte_carlo", w, 1);
      REQUIRE(mc);
      REQUIRE(mc->status == Status::ok);
      const auto sampled = sample_reference<1>(
          [&](std::mt19937_64& rng, std::array<double, 1>& x) {
            std::normal_distribution<double> z;
            gv::Params q = cp;
            for (const Tolerance& t : c.tolerances)
              q[static_cast<int>(t.parameter)] += t.half_width / 3.0 * z(rng);
            const gv::Point pt = gv::solve(q, w);
            x[0] = pt.overdamped ? 0.0 : pt.frequency;
            return pt.converged && pt.stable;
          },
          samples, 2000 + static_cast<std::uint64_t>(compared++));
      REQUIRE(sampled[0].failed == 0);
      check_sampled(*mc, sampled[0]);
    }
}

// Composite Gauss-Legendre (5 points per panel) of f over [a, b].
template <class F>
double integrate(F f, double a, double b, int panels) {
  static const double x[5] = {0.0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                              0.9061798459386640};
  static const double w[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                              0.2369268850561891, 0.2369268850561891};
  const double h = (b - a) / panels;
  double sum = 0.0;
  for (int i = 0; i < panels; ++i) {
    const double mid = a + (i + 0.5) * h;
    for (int k = 0; k < 5; ++k) sum += w[k] * f(mid + 0.5 * h * x[k]);
  }
  return 0.5 * h * sum;
}

}  // namespace

TEST_CASE(
    "Monte Carlo near critical damping matches an exact quadrature that counts the "
    "overdamped samples",
    "[extreme]") {
  // The slider at 8 rad/s, its damper toleranced: c ~ N(70, 3.5^2), critical at
  // cc = 2 sqrt(m K) = 73.32, so about 17 % of the designs are overdamped (damped frequency 0).
  const Model& model = slider_model();
  const double m = 2.0, k = 800.0, c0 = 70.0, w = 8.0, T = 0.15 * c0, sigma = T / 3.0;
  const double K = k - m * w * w, cc = 2.0 * std::sqrt(m * K), B = 1.0 / (4.0 * m * m);
  const std::vector<double> nominal{m, k, c0, 0.3};
  // E[g(c)] over c < cc with c = cc - s^2: the square-root edge of the damped frequency
  // sqrt(B (cc^2 - c^2)) = s sqrt(B (2 cc - s^2)) becomes smooth in s. Below c0 - 12 sigma the
  // normal density is negligible (and c stays positive).
  const double S = std::sqrt(cc - c0 + 12.0 * sigma);
  auto density = [&](double c) {
    const double z = (c - c0) / sigma;
    return std::exp(-0.5 * z * z) / (sigma * std::sqrt(2.0 * std::numbers::pi));
  };
  const double mean = integrate(
      [&](double s) {
        const double c = cc - s * s;
        return s * std::sqrt(B * (2.0 * cc - s * s)) * density(c) * 2.0 * s;
      },
      0.0, S, 400);
  const double second = integrate(
      [&](double s) {
        const double c = cc - s * s;
        return B * s * s * (2.0 * cc - s * s) * density(c) * 2.0 * s;
      },
      0.0, S, 400);
  const double sd = std::sqrt(second - mean * mean);
  const double p_over = 0.5 * std::erfc((cc - c0) / (sigma * std::numbers::sqrt2));
  // The mean of the survivors only (what dropping the overdamped samples gave).
  const double survivors = mean / (1.0 - p_over);
  // The quadrature itself against a plain Riemann sum in c (coarse but independent).
  {
    double riemann = 0.0;
    const int n = 2'000'000;
    const double a = c0 - 12.0 * sigma, h = (cc - a) / n;
    for (int i = 0; i < n; ++i) {
      const double c = a + (i + 0.5) * h;
      riemann += std::sqrt(B * (cc * cc - c * c)) * density(c) * h;
    }
    CHECK(std::abs(riemann - mean) < 1e-7 * mean);
  }
  ToleranceCase tc;
  tc.name = "c";
  tc.tolerances = {{2, T, Distribution::normal}};
  MonteCarloOptions opt;
  opt.samples = 40000;
  opt.seed = 11;
  const std::vector<double> speeds{w};
  const std::vector<int> modes{0};
  const MonteCarloResult mc = monte_carlo(model, nominal, speeds, modes, tc, opt);
  const MonteCarloPoint& pt = mc.points[0][0];
  CHECK(pt.status == Status::ok);
  CHECK(pt.failures == 0);
  CHECK(pt.evaluations == 40000);
  const double n = 40000.0;
  CHECK(std::abs(pt.overdamped_fraction() - p_over) < 4.0 * std::sqrt(p_over * (1 - p_over) / n));
  CHECK(std::abs(pt.mean - mean) < 4.0 * pt.mean_se);
  CHECK(std::abs(pt.std - sd) < 4.0 * pt.std_se);
  // The damping ratio c / (2 sqrt(m K)) is linear in c: its mean over all samples is exact.
  const double zeta_sd = sigma / (2.0 * std::sqrt(m * K));
  CHECK(std::abs(pt.damping_ratio - c0 / (2.0 * std::sqrt(m * K))) < 4.0 * zeta_sd / std::sqrt(n));
  // Dropping the overdamped samples would be far off.
  CHECK(std::abs(survivors - mean) > 20.0 * pt.mean_se);
}

TEST_CASE("the damped frequency is continuous through critical damping, on a stiff spring",
          "[extreme]") {
  const Model& model = slider_model();
  Workspace ws;
  const double m = 2.0, w = 8.0;
  for (double k : {800.0, 1e6, 1e9}) {
    const double K = k - m * w * w, cc = 2.0 * std::sqrt(m * K), wn = std::sqrt(K / m);
    for (double rel : {-1e-3, -1e-6, -1e-9, -1e-12, 0.0, 1e-12, 1e-9, 1e-6, 1e-3}) {
      INFO("k " << k << " c/cc - 1 = " << rel);
      const double c = cc * (1.0 + rel);
      const Pipeline r = run(model, ws, {m, k, c, 0.3}, w, slider_guess());
      REQUIRE(r.modal.status == Status::ok);
      REQUIRE(r.modal.modes.size() == 1);
      const Mode& md = r.modal.modes[0];
      CHECK(std::isfinite(md.frequency));
      CHECK(std::isfinite(md.damping_ratio));
      CHECK(std::isfinite(md.natural_frequency));
      // Near a double root the eigenvalues carry about sqrt(eps) of their size.
      CHECK(std::abs(md.frequency - slider_damped(m, k, c, w)) < 1e-6 * wn);
      CHECK(std::abs(md.natural_frequency - wn) < 1e-7 * wn);
      CHECK(std::abs(md.damping_ratio - c / cc) < 1e-7);
      if (rel >= 1e-6) {
        CHECK(md.status == Status::overdamped);
        CHECK(md.frequency == 0.0);
        CHECK(md.damping_ratio > 1.0);
      }
      if (rel <= -1e-6) {
        CHECK(md.status == Status::ok);
        CHECK(md.damping_ratio < 1.0);
      }
    }
  }
}

TEST_CASE(
    "sensitivities of an overdamped mode are those of its reported natural frequency and "
    "damping ratio",
    "[extreme]") {
  Workspace ws;
  SECTION("slider, against central differences and the closed form") {
    const Model& model = slider_model();
    const double m = 2.0, k = 800.0, c = 400.0, w = 8.0;
    const std::vector<double> p{m, k, c, 0.3};
    const Pipeline r = run(model, ws, p, w, slider_guess());
    REQUIRE(r.modal.modes[0].status == Status::overdamped);
    const std::vector<std::size_t> vars{0, 1, 2};
    const Sensitivity s = sensitivities(model, ws, p, w, r.eq, r.lin, r.modal, vars);
    for (std::size_t j = 0; j < vars.size(); ++j) {
      const double h = 1e-6 * p[vars[j]];
      std::vector<double> a = p, b = p;
      a[vars[j]] += h;
      b[vars[j]] -= h;
      const Mode ma = run(model, ws, a, w, slider_guess()).modal.modes[0];
      const Mode mb = run(model, ws, b, w, slider_guess()).modal.modes[0];
      const double dn = (ma.natural_frequency - mb.natural_frequency) / (2 * h);
      const double dz = (ma.damping_ratio - mb.damping_ratio) / (2 * h);
      const auto jj = static_cast<Eigen::Index>(j);
      INFO("variable " << j);
      CHECK(std::abs(s.dnatural(0, jj) - dn) < 1e-6 * (std::abs(dn) + 1e-3));
      CHECK(std::abs(s.ddamping(0, jj) - dz) < 1e-6 * (std::abs(dz) + 1e-3));
      CHECK(s.dfrequency(0, jj) == 0.0);
    }
    // Closed form: zeta = c / (2 sqrt(m K)), d zeta / dc = 1 / (2 sqrt(m K)).
    const double K = k - m * w * w;
    CHECK(rel_err(s.ddamping(0, 2), 1.0 / (2.0 * std::sqrt(m * K))) < 1e-9);
    CHECK(rel_err(s.dnatural(0, 1), 0.5 / std::sqrt(m * K)) < 1e-9);
  }
  SECTION("governor with its damper raised until overdamped (a closed loop)") {
    const Model& model = governor_model();
    std::vector<double> p = model.parameters().nominal();
    p[gv::kC] = 4e5;
    const double w = 10.0;
    const Equilibrium start = equilibrium_at(model, ws, p, w);
    const Pipeline r = run(model, ws, p, w, start.q);
    REQUIRE(r.modal.modes.size() == 1);
    REQUIRE(r.modal.modes[0].status == Status::overdamped);
    std::vector<std::size_t> vars(gv::kParams - 1);
    std::iota(vars.begin(), vars.end(), std::size_t{0});
    const Sensitivity s = sensitivities(model, ws, p, w, r.eq, r.lin, r.modal, vars);
    REQUIRE(s.status == Status::overdamped);
    for (std::size_t j = 0; j < vars.size(); ++j) {
      const double h = 1e-6 * std::max(1e-3, std::abs(p[vars[j]]));
      std::vector<double> a = p, b = p;
      a[vars[j]] += h;
      b[vars[j]] -= h;
      const Mode ma = run(model, ws, a, w, r.eq.q).modal.modes[0];
      const Mode mb = run(model, ws, b, w, r.eq.q).modal.modes[0];
      const double dn = (ma.natural_frequency - mb.natural_frequency) / (2 * h);
      const double dz = (ma.damping_ratio - mb.damping_ratio) / (2 * h);
      const auto jj = static_cast<Eigen::Index>(j);
      INFO("variable " << gv::kParamNames[vars[j]]);
      // Rounding in the differences: about 1e-10 of the value over the step's parameter.
      const double scale = std::max(std::abs(p[vars[j]]), 1e-3);
      CHECK(std::abs(s.dnatural(0, jj) - dn) <
            1e-5 * std::abs(dn) + 1e-7 * r.modal.modes[0].natural_frequency / scale);
      CHECK(std::abs(s.ddamping(0, jj) - dz) <
            1e-5 * std::abs(dz) + 1e-7 * r.modal.modes[0].damping_ratio / scale);
      CHECK(s.dfrequency(0, jj) == 0.0);
    }
  }
}

TEST_CASE(
    "with no nominal damping the damping ratio's sensitivity to a toleranced damper is "
    "right",
    "[extreme]") {
  Workspace ws;
  SECTION("slider: 1 / (2 sqrt(m K)), and a difference of the pipeline") {
    const Model& model = slider_model();
    const double m = 2.0, k = 800.0, w = 8.0;
    const std::vector<double> p{m, k, 0.0, 0.3};
    const Pipeline r = run(model, ws, p, w, slider_guess());
    REQUIRE(!r.lin.damped);
    const std::vector<std::size_t> vars{2};
    const Sensitivity s = sensitivities(model, ws, p, w, r.eq, r.lin, r.modal, vars);
    const double K = k - m * w * w;
    CHECK(rel_err(s.ddamping(0, 0), 1.0 / (2.0 * std::sqrt(m * K))) < 1e-9);
    const double h = 1e-4;  // zeta is linear in c: a forward difference is exact to rounding
    const Mode a = run(model, ws, {m, k, h, 0.3}, w, slider_guess()).modal.modes[0];
    CHECK(rel_err(s.ddamping(0, 0), a.damping_ratio / h) < 1e-7);
    CHECK(std::abs(s.dfrequency(0, 0)) < 1e-12);  // d omega_d / dc = -c / (4 m^2 omega_d) = 0
  }
  SECTION("governor: a forward difference of the pipeline and the closed form") {
    const Model& model = governor_model();
    std::vector<double> p = model.parameters().nominal();
    p[gv::kC] = 0.0;
    const double w = 12.0;
    const Equilibrium e = equilibrium_at(model, ws, p, w);
    const Pipeline r = run(model, ws, p, w, e.q);
    REQUIRE(r.modal.modes.size() == 1);
    const std::vector<std::size_t> vars{gv::kC};
    const Sensitivity s = sensitivities(model, ws, p, w, r.eq, r.lin, r.modal, vars);
    std::vector<double> a = p;
    const double h = 1e-3;
    a[gv::kC] = h;
    const Mode ma = run(model, ws, a, w, r.eq.q).modal.modes[0];
    CHECK(s.ddamping(0, 0) > 0.0);
    CHECK(rel_err(s.ddamping(0, 0), ma.damping_ratio / h) < 1e-6);
    // The closed form's own total derivative (hand-written dual numbers) at c = 0.
    gv::Params cp;
    for (int i = 0; i < gv::kParams; ++i) cp[i] = p[static_cast<std::size_t>(i)];
    const gv::Point ref = gv::solve(cp, w);
    REQUIRE(ref.converged);
    REQUIRE(ref.stable);
    CHECK(rel_err(s.ddamping(0, 0), ref.ddamping[gv::kC]) < 1e-6);
  }
}

TEST_CASE("Newton is judged by its scaled residual as well as its step", "[extreme]") {
  const Model& model = pendulum_model();
  Workspace ws;
  const auto p = model.parameters().nominal();
  const double w = 5.0;  // past the bifurcation: a deflected equilibrium, F = 0 only to rounding
  const Equilibrium start = equilibrium_at(model, ws, p, 4.9);
  const Equilibrium good = solve_equilibrium(model, ws, p, w, start.q);
  REQUIRE(good.status == Status::ok);
  CHECK(good.scaled_residual <= EquilibriumOptions{}.residual_tolerance);
  CHECK(good.scaled_residual >= 0.0);
  // A residual tolerance below rounding cannot be met: not converged, however small the step.
  EquilibriumOptions strict;
  strict.residual_tolerance = 1e-300;
  const Equilibrium none = solve_equilibrium(model, ws, p, w, start.q, strict);
  CHECK(none.status == Status::no_equilibrium);
  EquilibriumOptions bad;
  bad.residual_tolerance = 0.0;
  CHECK_THROWS_AS(bad.validate(), std::invalid_argument);
}

TEST_CASE("mode tracking: the assignment of largest total MAC, on shapes in all coordinates",
          "[extreme]") {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> z;
  int greedy_wrong = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 2 + trial % 4, dim = 3;
    ModalResult prev, cur;
    for (int i = 0; i < n; ++i) {
      Mode a, b;
      a.shape = Eigen::VectorXcd::Zero(dim);
      b.shape = Eigen::VectorXcd::Zero(dim);
      for (int d = 0; d < dim; ++d) {
        a.shape(d) = {z(rng), 0.2 * z(rng)};
        b.shape(d) = {z(rng), 0.2 * z(rng)};
      }
      a.right = a.shape;
      b.right = b.shape;
      b.eigenvalue = {0.0, static_cast<double>(i)};  // a label
      prev.modes.push_back(a);
      cur.modes.push_back(b);
    }
    // The best permutation by brute force, and the greedy one, here in the test.
    std::vector<int> perm(static_cast<std::size_t>(n));
    std::iota(perm.begin(), perm.end(), 0);
    double best = -1.0;
    auto total = [&](const std::vector<int>& q) {
      double t = 0.0;
      for (int i = 0; i < n; ++i)
        t += mac(prev.modes[static_cast<std::size_t>(i)].shape,
                 cur.modes[static_cast<std::size_t>(q[static_cast<std::size_t>(i)])].shape);
      return t;
    };
    do best = std::max(best, total(perm));
    while (std::next_permutation(perm.begin(), perm.end()));
    std::vector<int> greedy(static_cast<std::size_t>(n), -1);
    {
      Eigen::MatrixXd mm(n, n);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
          mm(i, j) = mac(prev.modes[static_cast<std::size_t>(i)].shape,
                         cur.modes[static_cast<std::size_t>(j)].shape);
      for (int kk = 0; kk < n; ++kk) {
        Eigen::Index i, j;
        mm.maxCoeff(&i, &j);
        greedy[static_cast<std::size_t>(i)] = static_cast<int>(j);
        mm.row(i).setConstant(-1);
        mm.col(j).setConstant(-1);
      }
    }
    if (total(greedy) < best - 1e-9) ++greedy_wrong;
    ModalResult tracked = cur;
    track_modes(prev, tracked);
    std::vector<int> got;
    for (const Mode& md : tracked.modes) got.push_back(static_cast<int>(md.eigenvalue.imag()));
    CHECK(total(got) >= best - 1e-9);
  }
  CHECK(greedy_wrong > 0);  // the test can tell the two apart

  // The reduced coordinates of two points may differ (another split): the shapes in all
  // coordinates decide, not the reduced vectors.
  ModalResult prev, cur;
  for (int i = 0; i < 2; ++i) {
    Mode a;
    a.shape = Eigen::VectorXcd::Unit(3, i);
    a.right = Eigen::VectorXcd::Unit(2, i);
    prev.modes.push_back(a);
  }
  for (int i = 0; i < 2; ++i) {
    Mode b;
    b.shape = Eigen::VectorXcd::Unit(3, 1 - i);  // swapped in all coordinates
    b.right = Eigen::VectorXcd::Unit(2, i);      // but not in the (other) reduced ones
    b.eigenvalue = {0.0, static_cast<double>(i)};
    cur.modes.push_back(b);
  }
  track_modes(prev, cur);
  CHECK(cur.modes[0].eigenvalue.imag() == 1.0);
  CHECK(cur.modes[1].eigenvalue.imag() == 0.0);
}

TEST_CASE(
    "double pendulum: within 1e-6 rad/s of the bifurcation, up to 1000 rad/s, mass ratio "
    "1e6, tolerances 0.01 % to 30 %",
    "[extreme]") {
  const Model& model = pendulum_model();
  const auto nominal = model.parameters().nominal();
  const double wc = double_pendulum::rest_frequencies(dp_params(nominal))(0);
  std::vector<double> speeds{0.0, 1.0};
  for (double d : {-1e-3, -1e-6, -1e-9, 1e-9, 1e-6, 1e-3}) speeds.push_back(wc + d);
  for (double w : {10.0, 100.0, 1000.0}) speeds.push_back(w);
  std::vector<ToleranceCase> cases;
  for (double t : {1e-4, 0.03, 0.3})
    cases.push_back(tolerance_case("T" + std::to_string(t), {2, 3}, t, nominal));
  Study s = make_study(model, "double_pendulum", speeds, cases, 300, {0, 1});
  SECTION("the paper's masses") {
    const StudyResult r = run_study(model, s);
    check_sound(r);
    for (const ToleranceCase& c : cases)
      for (double d : {-1e-6, 1e-6}) {
        const MomentRow* fo = find_row(r, c.name, "first_order", wc + d, 1);
        const MomentRow* mc = find_row(r, c.name, "monte_carlo", wc + d, 1);
        REQUIRE(fo);
        REQUIRE(mc);
        INFO(c.name << " " << d);
        CHECK(fo->status == Status::near_bifurcation);
        CHECK(fo->nonlinearity >= 0.1);  // flagged as doubtful
        CHECK(std::abs(fo->bifurcation_margin) < 3.0);
        CHECK(mc->status == Status::ok);  // every sample has a stable equilibrium
        CHECK(mc->failed_fraction == 0.0);
      }
    // Every row away from the critical speed against the closed form; the Monte Carlo rows
    // beside it too, where the samples straddle the bifurcation (their spread is the distance
    // of the bent branch from the vertical, not first order's).
    check_pendulum(r, s, 300);
    // Far from the bifurcation with a 0.01 % tolerance, first order is trusted and agrees with
    // Monte Carlo.
    const MomentRow* fo = find_row(r, cases[0].name, "first_order", 1.0, 1);
    const MomentRow* mc = find_row(r, cases[0].name, "monte_carlo", 1.0, 1);
    REQUIRE(fo);
    REQUIRE(mc);
    CHECK(fo->status == Status::ok);
    CHECK(fo->nonlinearity < 0.01);
    CHECK(fo->bifurcation_margin > 100.0);
    CHECK(std::abs(mc->std - fo->std) < 4.0 * mc->std_se + 1e-3 * fo->std);
    // 1000 rad/s: the arms nearly horizontal, frequencies of the order of the speed.
    const MomentRow* fast = find_row(r, cases[1].name, "first_order", 1000.0, 2);
    REQUIRE(fast);
    CHECK(fast->status == Status::ok);
  }
  SECTION("mass ratios 1e6 and 1e-6") {
    // Inside the masses' range [1e-6, 1e6] kg, so that no sample falls outside it.
    for (const auto& [m1, m2] : {std::pair{0.5, 5e5}, std::pair{3.0, 3e-6}}) {
      const double ratio = m2 / m1;
      s.parameters[0] = m1;
      s.parameters[1] = m2;
      const StudyResult r = run_study(model, s);
      INFO("m2/m1 = " << ratio);
      check_sound(r);
      check_pendulum(r, s, 300);
    }
  }
}

TEST_CASE(
    "governor: damper from none to far past critical, spring up to 1e9 N/m, ball-to-collar "
    "mass ratio 1e6",
    "[extreme]") {
  const Model& model = governor_model();
  const std::vector<double> speeds{0.0, 5.0, 10.0, 12.5, 20.0, 30.0};
  auto base = model.parameters().nominal();
  for (double c : {0.0, 400.0, 4000.0, 4e4, 4e5}) {
    std::vector<double> p = base;
    p[gv::kC] = c;
    std::vector<ToleranceCase> cases;
    for (double t : {1e-4, 0.12, 0.3})
      cases.push_back(tolerance_case("T" + std::to_string(t), {gv::kK, gv::kArmLength1}, t, p));
    if (c > 0) cases.push_back(tolerance_case("c", {gv::kC}, 0.3, p));
    Study s = make_study(model, "governor", speeds, cases, 200, {0});
    s.parameters = p;
    const StudyResult r = run_study(model, s);
    INFO("c = " << c);
    check_sound(r);
    check_governor(r, s, {cases[1].name, "c"}, 200);
    if (c == 4e5) {
      // Overdamped everywhere: first order 0 +- 0 and Monte Carlo counting every sample.
      const MomentRow* fo = find_row(r, cases[1].name, "first_order", 10.0, 1);
      const MomentRow* mc = find_row(r, cases[1].name, "monte_carlo", 10.0, 1);
      REQUIRE(fo);
      REQUIRE(mc);
      CHECK(fo->status == Status::overdamped);
      CHECK(fo->mean == 0.0);
      CHECK(fo->damping_margin < 0.0);
      CHECK(mc->status == Status::ok);
      CHECK(mc->overdamped_fraction == 1.0);
      CHECK(mc->mean == 0.0);
    }
  }
  // Up to 1e9 N/m: the equilibrium exists at every speed (the spring holds the collar near its
  // free length), so every nominal row must have found it. Before the bordered Newton system
  // was scaled by |K|, k >= 1e8 gave no_equilibrium from the plugin's start.
  for (double k : {1e6, 1e7, 1e8, 1e9}) {
    std::vector<double> p = base;
    p[gv::kK] = k;
    Study s =
        make_study(model, "governor", speeds,
                   {tolerance_case("T", {gv::kK, gv::kC, gv::kCollarMass}, 0.05, p)}, 200, {0});
    s.parameters = p;
    INFO("k = " << k);
    const StudyResult r = run_study(model, s);
    check_sound(r);
    check_governor(r, s, {}, 0);
    const gv::Params cp = governor_params(p);
    for (double w : speeds) {
      const MomentRow* fo = find_row(r, "T", "first_order", w, 1);
      const MomentRow* mc = find_row(r, "T", "monte_carlo", w, 1);
      REQUIRE(fo);
      REQUIRE(mc);
      INFO("speed " << w);
      CHECK(fo->status != Status::no_equilibrium);
      CHECK(fo->status != Status::not_converged);
      CHECK(fo->mean > 0.0);
      // Every sample is a design the plugin accepts (its range reaches past 1e9 N/m) and has
      // its equilibrium.
      CHECK(mc->status == Status::ok);
      CHECK(mc->failed_fraction == 0.0);
      // The closed form finds the same equilibrium at every speed: its acceptance test scales
      // with the rounding of k (h - y - l0), not with k times the small extension alone.
      const gv::Point cf = gv::solve(cp, w);
      CHECK(cf.converged);
      CHECK(cf.stable);
      CHECK(rel_err(fo->mean, cf.frequency) <= 1e-8);
    }
  }
  for (double collar : {1e-6, 1e-3}) {
    std::vector<double> p = base;
    p[gv::kCollarMass] = collar;  // balls of 1 kg: a mass ratio of 1e6 and 1e3
    const double ratio = p[gv::kBallMass1] / collar;
    Study s = make_study(
        model, "governor", speeds,
        {tolerance_case("T", {gv::kBallMass1, gv::kBallMass2, gv::kCollarMass}, 0.05, p)}, 200,
        {0});
    s.parameters = p;
    INFO("ball / collar mass = " << ratio);
    const StudyResult r = run_study(model, s);
    check_sound(r);
    check_governor(r, s, {"T"}, 200);
  }
}

TEST_CASE("governor with heavy balls: the dead centre at rest is a singular configuration",
          "[extreme]") {
  // With balls above about 1.3 kg the arms hang at rest in line with the links (the closed
  // form's stable equilibrium is phi = 0): the two cut joints' gradients are then parallel, the
  // split of the link forces is not fixed by a rigid model and neither is the stiffness. Newton
  // closes in on such a pose and must say so, not report that no equilibrium exists.
  const Model& model = governor_model();
  for (double ball : {2.0, 5.0}) {
    std::vector<double> p = model.parameters().nominal();
    p[gv::kBallMass1] = p[gv::kBallMass2] = ball;
    INFO("balls of " << ball << " kg");
    gv::Params cp;
    for (int i = 0; i < gv::kParams; ++i) cp[i] = p[static_cast<std::size_t>(i)];
    const gv::Point rest = gv::solve(cp, 0.0);
    REQUIRE(rest.converged);
    CHECK(rest.phi == 0.0);
    Workspace ws;
    const std::vector<double> speeds{0.0, 10.0};
    const std::vector<Equilibrium> path = follow_equilibrium(model, ws, p, speeds);
    CHECK(path[0].status == Status::singular_configuration);
    CHECK(without_equilibrium(path[0].status));
    // A dead centre: both arms in line with the spindle (phi = 0 or pi).
    CHECK(std::abs(std::sin(path[0].q(0))) <= 1e-6);
    CHECK(std::abs(std::sin(path[0].q(1))) <= 1e-6);
    CHECK(std::isfinite(path[0].scaled_residual));
    CHECK(linearise(path[0]).status == Status::singular_configuration);
    // Spinning, the arms lift off the dead centre and the equilibrium is regular again.
    REQUIRE(path[1].status == Status::ok);
    const ModalResult mr = modal_analysis(linearise(path[1]));
    REQUIRE(mr.status == Status::ok);
    CHECK(rel_err(mr.modes[0].frequency, gv::solve(cp, 10.0).frequency) <= 1e-8);
    Study s =
        make_study(model, "governor", {0.0, 5.0, 10.0},
                   {tolerance_case("T", {gv::kBallMass1, gv::kBallMass2}, 0.03, p)}, 100, {0});
    s.parameters = p;
    const StudyResult r = run_study(model, s);
    check_sound(r);
    const MomentRow* fo = find_row(r, "T", "first_order", 0.0, 1);
    REQUIRE(fo);
    CHECK(fo->status == Status::singular_configuration);
  }
}

TEST_CASE(
    "slider with a 1e9 N/m spring: from no damping to far past critical damping, "
    "tolerances 0.01 % to 30 %",
    "[extreme]") {
  const Model& model = slider_model();
  const double m = 2.0, k = 1e9;
  const std::vector<double> speeds{0.0, 100.0, 1000.0};
  const double cc = 2.0 * std::sqrt(m * (k - m * 1000.0 * 1000.0));  // critical at 1000 rad/s
  for (double c : {0.0, 0.5 * cc, 0.999 * cc, cc, 1.001 * cc, 10.0 * cc}) {
    std::vector<double> p{m, k, c, 0.3};
    std::vector<ToleranceCase> cases;
    for (double t : {1e-4, 0.01, 0.3})
      cases.push_back(tolerance_case("T" + std::to_string(t), {0, 1}, t, p));
    if (c > 0) cases.push_back(tolerance_case("c", {2}, 0.3, p));
    Study s = make_study(model, "slider", speeds, cases, 400, {0});
    s.parameters = p;
    INFO("c / cc = " << c / cc);
    const StudyResult r = run_study(model, s);
    check_sound(r);
    for (const MomentRow& row : r.rows) {
      if (row.method != "first_order" || row.speed != 1000.0 || row.case_name != cases[0].name)
        continue;
      // 0.01 %: first order agrees with the closed form's damped frequency.
      CHECK(std::abs(row.mean - slider_damped(m, k, c, 1000.0)) <=
            1e-6 * std::sqrt(k / m) + 1e-9 * std::abs(row.mean));
      // Within 1e-4 of critical damping either status is right, with the value that goes with it.
      if (c > 1.0001 * cc)
        CHECK(row.status == Status::overdamped);
      else if (c < 0.9999 * cc)
        CHECK(row.status == Status::ok);
      else
        CHECK((row.status == Status::ok || row.status == Status::overdamped));
      if (row.status == Status::overdamped) CHECK(row.mean == 0.0);
    }
  }
}
