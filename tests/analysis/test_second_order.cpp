// Exact second derivatives of the eigenvalues (second_order.hpp) and the `second_order` method:
// the Hessian against central differences of the exact first-order gradient of the whole
// pipeline (double pendulum, governor, Cardan pendulum, several speeds), against closed forms
// differentiated on the test's own hyper-dual numbers (the Cardan pendulum below and past its
// critical speed, with damping; the double pendulum below it); the moments against exact
// moments of quadratic functions (Gauss quadrature, exact for them) and against Monte Carlo on
// the double pendulum where the second-order term matters.
#include <catch2/catch.hpp>
#include <cstring>
#include <random>

#include "plugins/governor/closed_form.hpp"
#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/analysis/second_order.hpp"
#include "spinvar/analysis/sensitivity.hpp"
#include "spinvar/methods/method.hpp"
#include "spinvar/run/sweep.hpp"
#include "support/cardan.hpp"
#include "support/support.hpp"

using namespace spinvar;
using namespace spinvar::test;
namespace cf = spinvar::test::cardan;
using cd = std::complex<double>;

namespace {

Pipeline spun_up(const Model& model, const std::vector<double>& p, double speed, Workspace& ws) {
  std::vector<double> speeds;
  const int steps = std::max(2, static_cast<int>(speed / 0.1) + 1);
  for (int i = 0; i < steps; ++i) speeds.push_back(speed * i / (steps - 1));
  Pipeline r;
  r.eq = follow_equilibrium(model, ws, p, speeds).back();
  r.lin = linearise(r.eq);
  r.modal = modal_analysis(r.lin);
  return r;
}

Pipeline near(const Model& model, const std::vector<double>& p, double speed, Workspace& ws,
              const Equilibrium& start) {
  Pipeline r;
  r.eq = solve_equilibrium(model, ws, p, speed, start.q, {}, nullptr, &start.multipliers);
  r.lin = linearise(r.eq);
  r.modal = modal_analysis(r.lin);
  return r;
}

// The index of the mode of x closest to eigenvalue l.
std::size_t closest(const ModalResult& x, cd l) {
  std::size_t best = 0;
  for (std::size_t k = 0; k < x.modes.size(); ++k)
    if (std::abs(x.modes[k].eigenvalue - l) < std::abs(x.modes[best].eigenvalue - l)) best = k;
  return best;
}

// The Hessian of every mode against central differences of the first-order sensitivities
// (eq. 27 with the equilibrium's move, exact by autodiff) of the whole pipeline, entries scaled
// by the parameters (p_i p_k d2 lambda / db_i db_k) to compare across units.
void check_hessian_by_differences(const Model& model, const std::vector<double>& p,
                                  const std::vector<double>& speeds) {
  Workspace ws;
  SecondOrderWorkspace sws;
  const std::vector<std::size_t> vars = model.parameters().design_variables();
  const auto nv = static_cast<Eigen::Index>(vars.size());
  double worst = 0;
  for (const double w : speeds) {
    const Pipeline nom = spun_up(model, p, w, ws);
    REQUIRE(nom.eq.status == Status::ok);
    REQUIRE(nom.modal.status == Status::ok);
    const SecondOrderSensitivity s =
        second_order_sensitivities(model, sws, p, w, nom.eq, nom.lin, nom.modal, vars);
    REQUIRE(s.status == Status::ok);
    const Sensitivity s1 = sensitivities(model, ws, p, w, nom.eq, nom.lin, nom.modal, vars);
    REQUIRE(s1.status == Status::ok);
    // The first derivatives of the hyper-dual path are the first-order path's.
    CHECK((s.dlambda - s1.dlambda).norm() < 1e-9 * (1.0 + s1.dlambda.norm()));
    CHECK((s.dq - s1.dq).norm() < 1e-9 * (1.0 + s1.dq.norm()));
    const auto nm = static_cast<Eigen::Index>(nom.modal.modes.size());
    const auto nq = nom.eq.q.size();
    for (Eigen::Index k = 0; k < nv; ++k) {
      const std::size_t var = vars[static_cast<std::size_t>(k)];
      // The first-order sensitivities (each mode's nearest to the nominal one) and the
      // equilibrium's move as functions of p_var alone, five-point differenced at 1e-3 of it.
      auto first = [&](double x) {
        std::vector<double> q = p;
        q[var] = x;
        const Pipeline a = near(model, q, w, ws, nom.eq);
        REQUIRE(a.eq.status == Status::ok);
        const Sensitivity sa = sensitivities(model, ws, q, w, a.eq, a.lin, a.modal, vars);
        REQUIRE(sa.status == Status::ok);
        Eigen::VectorXcd v((nm + nq) * nv);
        for (Eigen::Index j = 0; j < nm; ++j) {
          const auto ja = static_cast<Eigen::Index>(
              closest(a.modal, nom.modal.modes[static_cast<std::size_t>(j)].eigenvalue));
          v.segment(j * nv, nv) = sa.dlambda.row(ja).transpose();
        }
        for (Eigen::Index c = 0; c < nq; ++c)
          v.segment((nm + c) * nv, nv) = sa.dq.row(c).transpose().cast<cd>();
        return v;
      };
      const Eigen::VectorXcd fd = five_point(first, p[var], 1e-3 * std::abs(p[var]));
      for (Eigen::Index j = 0; j < nm; ++j) {
        // Scaled by both parameters, relative; an entry that hardly moves is judged at 1e-4 of
        // the mode's |lambda|. Measured: 3.6e-10 (double pendulum), 2.2e-7 (governor), 5.8e-9
        // (Cardan pendulum).
        const double floor =
            1e-4 * std::abs(nom.modal.modes[static_cast<std::size_t>(j)].eigenvalue);
        for (Eigen::Index i = 0; i < nv; ++i) {
          INFO(model.name() << " speed " << w << " mode " << j + 1 << " d2 / d "
                            << model.parameters()[vars[static_cast<std::size_t>(i)]].name << " d "
                            << model.parameters()[var].name);
          const double scale = p[vars[static_cast<std::size_t>(i)]] * p[var];
          const cd f = scale * fd(j * nv + i);
          const cd ad = scale * s.d2lambda[static_cast<std::size_t>(j)](i, k);
          const double e = std::abs(ad - f) / std::max(std::abs(f), floor);
          worst = std::max(worst, e);
          CHECK(e <= 1e-6);
        }
      }
      // The equilibrium's second-order move against differences of its first-order one.
      const double qs = std::max(1.0, nom.eq.q.lpNorm<Eigen::Infinity>());
      for (Eigen::Index c = 0; c < nq; ++c)
        for (Eigen::Index i = 0; i < nv; ++i) {
          const double scale = p[vars[static_cast<std::size_t>(i)]] * p[var];
          const double f = scale * fd((nm + c) * nv + i).real();
          const double ad = scale * s.d2q[static_cast<std::size_t>(c)](i, k);
          const double e = std::abs(ad - f) / std::max(std::abs(f), 1e-4 * qs);
          worst = std::max(worst, e);
          CHECK(e <= 1e-6);
        }
    }
  }
  WARN(model.name() << ": second derivatives against differences, scaled error " << worst);
}

}  // namespace

TEST_CASE("second derivatives match differences of the exact gradient: double pendulum",
          "[second_order]") {
  const Model& model = pendulum_model();
  std::vector<double> p = model.parameters().nominal();
  const double wc = double_pendulum::critical_speed(dp_params(p));
  check_hessian_by_differences(model, p, {0.5 * wc, 1.5 * wc, 3.0 * wc});
  std::mt19937_64 rng(5);
  p = random_dp_params(rng);
  check_hessian_by_differences(model, p, {0.8 * wc, 2.0 * wc});
}

TEST_CASE("second derivatives match differences of the exact gradient: governor",
          "[second_order]") {
  // A closed loop: the reduction R and the multipliers move to second order too.
  check_hessian_by_differences(governor_model(), governor_model().parameters().nominal(),
                               {4.0, 8.0, 20.0});
}

TEST_CASE("second derivatives match differences of the exact gradient: Cardan pendulum",
          "[second_order]") {
  const std::vector<double> p = cf::model().parameters().nominal();
  check_hessian_by_differences(cf::model(), p, {2.0, 9.0});
}

namespace {

// det(l^2 M + l C + K) of 2x2 hyper-dual matrices, highest power first.
using HDd = cf::HD<double>;
using Mat2 = std::array<std::array<HDd, 2>, 2>;
std::array<HDd, 5> det_quartic(const Mat2& M, const Mat2& C, const Mat2& K) {
  auto mul = [](const std::array<HDd, 3>& a, const std::array<HDd, 3>& b) {
    std::array<HDd, 5> r{};
    for (std::size_t i = 0; i < 3; ++i)
      for (std::size_t j = 0; j < 3; ++j) r[i + j] = r[i + j] + a[i] * b[j];
    return r;
  };
  auto entry = [&](std::size_t i, std::size_t j) {
    return std::array<HDd, 3>{M[i][j], C[i][j], K[i][j]};
  };
  const auto d = mul(entry(0, 0), entry(1, 1)), o = mul(entry(0, 1), entry(1, 0));
  std::array<HDd, 5> r;
  for (std::size_t k = 0; k < 5; ++k) r[k] = d[k] - o[k];
  return r;
}

std::vector<HDd> seeded(const std::vector<double>& p, std::size_t i, std::size_t j) {
  std::vector<HDd> x(p.begin(), p.end());
  x[i].a = 1.0;
  x[j].b = 1.0;
  return x;
}

}  // namespace

TEST_CASE("second derivatives match the closed form: Cardan pendulum below and past critical",
          "[second_order]") {
  // The closed form (tests/support/cardan.hpp) on the test's hyper-dual numbers: the cone angle by
  // Newton on its own equation (so its second-order move is in), M, C, K, and the eigenvalue by
  // Newton on the quartic. Damped and gyroscopic, every design variable.
  Workspace ws;
  SecondOrderWorkspace sws;
  const std::vector<std::size_t> vars = cf::model().parameters().design_variables();
  std::mt19937_64 rng(99);
  std::vector<std::vector<double>> sets{cf::model().parameters().nominal(), cf::random_params(rng)};
  for (const auto& p : sets) {
    const double B = p[cf::kIy] + p[cf::kM] * p[cf::kL] * p[cf::kL];
    const double wc = std::sqrt((p[cf::kM] * p[cf::kG] * p[cf::kL] + p[cf::kK1]) /
                                (B + p[cf::kJ0y] - p[cf::kJ0z] - p[cf::kIz]));
    for (const double ratio : {0.6, 1.4, 2.5}) {
      const double w = ratio * wc;
      const Pipeline nom = spun_up(cf::model(), p, w, ws);
      REQUIRE(nom.eq.status == Status::ok);
      const SecondOrderSensitivity s =
          second_order_sensitivities(cf::model(), sws, p, w, nom.eq, nom.lin, nom.modal, vars);
      REQUIRE(s.status == Status::ok);
      const double alpha = cf::alpha_double(p, w);
      for (std::size_t i = 0; i < vars.size(); ++i)
        for (std::size_t k = i; k < vars.size(); ++k) {
          const cf::Point<HDd> c = cf::point(seeded(p, vars[i], vars[k]), w, alpha);
          const auto coeffs = cf::quartic(c);
          for (std::size_t j = 0; j < nom.modal.modes.size(); ++j) {
            INFO("speed " << w << " mode " << j + 1 << " d2 / d " << cf::kNames[vars[i]] << " d "
                          << cf::kNames[vars[k]]);
            const auto l = cf::polish(coeffs, nom.modal.modes[j].eigenvalue);
            CHECK(std::abs(l.v - nom.modal.modes[j].eigenvalue) < 1e-9 * std::abs(l.v));
            const double scale = p[vars[i]] * p[vars[k]];
            CHECK(std::abs(scale * (s.d2lambda[j](static_cast<Eigen::Index>(i),
                                                  static_cast<Eigen::Index>(k)) -
                                    l.ab)) < 1e-7 * (1.0 + std::abs(scale * l.ab)));
            CHECK(std::abs(p[vars[i]] *
                           (s.dlambda(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(i)) -
                            l.a)) < 1e-8 * (1.0 + std::abs(p[vars[i]] * l.a)));
          }
        }
    }
  }
}

TEST_CASE("second derivatives match the closed form: double pendulum below critical",
          "[second_order]") {
  // Arms hanging straight: M the planar mass matrix of two slender bars, K = G - Omega^2 M with
  // G the gravity stiffness (centrifugal and kinetic terms share the quadratic form), C = 0;
  // the frequencies from det(l^2 M + K) on hyper-dual numbers.
  const Model& model = pendulum_model();
  Workspace ws;
  SecondOrderWorkspace sws;
  const std::vector<std::size_t> vars{0, 1, 2, 3};  // m1, m2, L1, L2
  std::mt19937_64 rng(17);
  std::vector<std::vector<double>> sets{model.parameters().nominal(), random_dp_params(rng)};
  for (const auto& p : sets) {
    const double wc = double_pendulum::critical_speed(dp_params(p));
    for (const double ratio : {0.0, 0.5, 0.9}) {
      const double w = ratio * wc;
      const Pipeline nom = spun_up(model, p, w, ws);
      REQUIRE(nom.eq.status == Status::ok);
      const SecondOrderSensitivity s =
          second_order_sensitivities(model, sws, p, w, nom.eq, nom.lin, nom.modal, vars);
      REQUIRE(s.status == Status::ok);
      for (std::size_t i = 0; i < vars.size(); ++i)
        for (std::size_t k = 0; k < vars.size(); ++k) {
          const std::vector<HDd> x = seeded(p, vars[i], vars[k]);
          const HDd &m1 = x[0], &m2 = x[1], &L1 = x[2], &L2 = x[3], &g = x[4];
          const HDd half(0.5), third(1.0 / 3.0), w2(w * w);
          Mat2 M, C, K;
          M[0][0] = (third * m1 + m2) * L1 * L1;
          M[0][1] = M[1][0] = half * m2 * L1 * L2;
          M[1][1] = third * m2 * L2 * L2;
          C[0][0] = C[0][1] = C[1][0] = C[1][1] = HDd(0.0);
          K[0][0] = (half * m1 + m2) * g * L1 - w2 * M[0][0];
          K[0][1] = K[1][0] = -(w2 * M[0][1]);
          K[1][1] = half * m2 * g * L2 - w2 * M[1][1];
          const auto coeffs = det_quartic(M, C, K);
          for (std::size_t j = 0; j < nom.modal.modes.size(); ++j) {
            INFO("speed " << w << " mode " << j + 1 << " vars " << i << ", " << k);
            const auto l = cf::polish(coeffs, nom.modal.modes[j].eigenvalue);
            const double scale = p[vars[i]] * p[vars[k]];
            CHECK(std::abs(l.v - nom.modal.modes[j].eigenvalue) < 1e-9 * std::abs(l.v));
            CHECK(std::abs(scale * (s.d2frequency[j](static_cast<Eigen::Index>(i),
                                                     static_cast<Eigen::Index>(k)) -
                                    l.ab.imag())) < 1e-7 * (1.0 + std::abs(scale * l.ab)));
          }
        }
    }
  }
}

namespace {

// Exact moments of q(x) = f0 + g^T x + 1/2 x^T H x by tensor Gauss quadrature over independent
// standard factors z (x = A z): 3-point Gauss-Hermite for normals, 3-point Gauss-Legendre for
// uniforms on [-sqrt 3, sqrt 3], both exact for the polynomials of degree 4 that E[q^2] needs.
std::pair<double, double> quadrature_moments(double f0, const Eigen::VectorXd& g,
                                             const Eigen::MatrixXd& H, const Eigen::MatrixXd& A,
                                             const std::vector<bool>& uniform) {
  const auto d = A.cols();
  const double s3 = std::sqrt(3.0), s35 = std::sqrt(3.0 / 5.0);
  int points = 1;
  for (Eigen::Index i = 0; i < d; ++i) points *= 3;
  double m1 = 0, m2 = 0;
  for (int idx = 0; idx < points; ++idx) {
    Eigen::VectorXd z(d);
    double wgt = 1.0;
    int r = idx;
    for (Eigen::Index i = 0; i < d; ++i, r /= 3) {
      const int k = r % 3 - 1;  // -1, 0, 1
      if (uniform[static_cast<std::size_t>(i)]) {
        z(i) = k * s35 * s3;
        wgt *= (k == 0 ? 8.0 : 5.0) / 18.0;
      } else {
        z(i) = k * s3;
        wgt *= k == 0 ? 2.0 / 3.0 : 1.0 / 6.0;
      }
    }
    const Eigen::VectorXd x = A * z;
    const double q = f0 + g.dot(x) + 0.5 * x.dot(H * x);
    m1 += wgt * q;
    m2 += wgt * q * q;
  }
  return {m1, m2 - m1 * m1};
}

}  // namespace

TEST_CASE("second-order moments are exact for quadratic functions", "[second_order]") {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n01;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Index d = 3;
    Eigen::VectorXd g(d);
    Eigen::MatrixXd H(d, d);
    for (Eigen::Index i = 0; i < d; ++i) g(i) = n01(rng);
    for (Eigen::Index i = 0; i < d; ++i)
      for (Eigen::Index j = 0; j <= i; ++j) H(i, j) = H(j, i) = 3.0 * n01(rng);
    const double f0 = 5.0 + n01(rng);
    ToleranceCase c;
    c.name = "q";
    const int kind = trial % 5;
    const Distribution dist = kind >= 3 ? Distribution::uniform : Distribution::normal;
    for (std::size_t k = 0; k < 3; ++k) c.tolerances.push_back({k, 0.1 + 0.2 * k, dist});
    Eigen::VectorXd s(d);
    for (Eigen::Index i = 0; i < d; ++i)
      s(i) = standard_deviation(c.tolerances[static_cast<std::size_t>(i)]);
    Eigen::MatrixXd A = s.asDiagonal();  // x = A z, z independent with unit variance
    std::vector<bool> uniform(3, dist == Distribution::uniform);
    if (kind == 1) {  // normals with a partial correlation
      c.correlations = {{0, 2, 0.6}};
      Eigen::Matrix3d rho = Eigen::Matrix3d::Identity();
      rho(0, 2) = rho(2, 0) = 0.6;
      A = s.asDiagonal() * Eigen::Matrix3d(rho.llt().matrixL());
    } else if (kind == 2 || kind == 4) {  // two variables tied by correlation -1 (one factor)
      c.correlations = {{0, 1, -1.0}};
      A.col(0) = Eigen::Vector3d(s(0), -s(1), 0.0);
      A.col(1).setZero();
    }
    INFO("trial " << trial << " kind " << kind);
    const auto [mean, var] = quadrature_moments(f0, g, H, A, uniform);
    const SecondOrderMoment m = second_order_moment(f0, g, H, c, Status::ok);
    REQUIRE(m.status == Status::ok);
    CHECK(m.mean == Approx(mean).epsilon(1e-12));
    CHECK(m.std * m.std == Approx(var).epsilon(1e-12));
    CHECK(m.first_order_variance == Approx(g.dot(A * A.transpose() * g)).epsilon(1e-12));
  }
  // A mixed case: a uniform and a normal, independent.
  ToleranceCase c;
  c.tolerances = {{0, 0.3, Distribution::uniform}, {1, 0.6, Distribution::normal}};
  const Eigen::Vector2d g(0.5, -1.0);
  Eigen::Matrix2d H;
  H << 4.0, 1.5, 1.5, -2.0;
  const Eigen::Matrix2d A = Eigen::Vector2d(0.3 / std::sqrt(3.0), 0.2).asDiagonal();
  const auto [mean, var] = quadrature_moments(1.0, g, H, A, {true, false});
  const SecondOrderMoment m = second_order_moment(1.0, g, H, c, Status::ok);
  CHECK(m.mean == Approx(mean).epsilon(1e-12));
  CHECK(m.std * m.std == Approx(var).epsilon(1e-12));
  // Status and bad input: passed through, NaN only with a status that says why.
  const SecondOrderMoment bad = second_order_moment(1.0, g, H, c, Status::overdamped);
  CHECK(bad.status == Status::overdamped);
  const SecondOrderMoment wrong =
      second_order_moment(1.0, Eigen::Vector3d::Zero(), H, c, Status::ok);
  CHECK(wrong.status == Status::failed);
}

TEST_CASE(
    "second order in a study: its rows, and its mean against Monte Carlo where the "
    "curvature matters",
    "[second_order][slow]") {
  // Just below the critical speed the first frequency of the double pendulum is strongly curved
  // in the arm lengths: at 12 % the mean moves by many Monte Carlo standard errors, which
  // first order (mean = nominal) misses and second order catches.
  const Model& model = pendulum_model();
  const double wc = double_pendulum::critical_speed(dp_params(model.parameters().nominal()));
  Study s;
  s.file = "inline.json";
  s.name = "second";
  s.plugin = "double_pendulum";
  s.parameters = model.parameters().nominal();
  s.speeds = {0.0, 0.85 * wc, 0.9 * wc};
  s.modes = {0, 1};
  ToleranceCase c;
  c.name = "T12";
  c.tolerances = {{2, 0.12, Distribution::normal}, {3, 0.12, Distribution::normal}};
  s.cases = {c};
  s.methods = {method_spec("first_order"), method_spec("second_order"),
               method_spec("monte_carlo", SamplingOptions{40000, 7})};
  const StudyResult r = run_study(model, s);
  auto row = [&](std::string_view method, double speed, int mode) {
    for (const MomentRow& x : r.rows)
      if (x.method == method && x.speed == speed && x.mode == mode) return x;
    FAIL("no row " << method << " " << speed << " " << mode);
    return MomentRow{};
  };
  int shifted = 0;
  for (const double w : s.speeds)
    for (const int mode : s.modes) {
      INFO("speed " << w << " mode " << mode + 1);
      const MomentRow fo = row("first_order", w, mode + 1), so = row("second_order", w, mode + 1),
                      mc = row("monte_carlo", w, mode + 1);
      REQUIRE(so.status == Status::ok);
      REQUIRE(mc.status == Status::ok);
      CHECK(std::abs(so.mean - mc.mean) < 4.0 * mc.mean_se);
      CHECK(std::abs(so.std - mc.std) < 4.0 * mc.std_se + 0.02 * mc.std);
      if (std::abs(fo.mean - mc.mean) > 6.0 * mc.mean_se) ++shifted;
      CHECK(so.damping_ratio == fo.damping_ratio);
    }
  CHECK(shifted >= 2);  // the second-order term matters at the speeds near critical
  CHECK(std::find(r.methods.begin(), r.methods.end(), "second_order") != r.methods.end());
}

TEST_CASE("second order in a study: the same numbers on one thread and on several",
          "[second_order][parallel]") {
  // The governor (a closed loop) over a few speeds and two cases, one with correlated uniform
  // variables; rows kept by speed index, so the thread count must not change a digit.
  const Model& model = governor_model();
  Study s;
  s.file = "inline.json";
  s.name = "threads";
  s.plugin = "governor";
  s.parameters = model.parameters().nominal();
  s.speeds = {2.0, 6.0, 10.0, 16.0, 22.0};
  s.modes = {0};
  ToleranceCase c;
  c.name = "k";
  c.tolerances = {{model.parameters().index("k"), 60.0, Distribution::normal},
                  {model.parameters().index("c"), 24.0, Distribution::normal}};
  s.cases = {c};
  c.name = "mass";
  c.tolerances = {{model.parameters().index("ball_mass_1"), 0.06, Distribution::uniform},
                  {model.parameters().index("ball_mass_2"), 0.06, Distribution::uniform}};
  c.correlations = {{0, 1, 1.0}};
  s.cases.push_back(c);
  s.methods = {method_spec("first_order"), method_spec("second_order")};
  RunOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const StudyResult a = run_study(model, s, one), b = run_study(model, s, two);
  REQUIRE(a.rows.size() == b.rows.size());
  int second = 0, tied = 0;
  for (std::size_t i = 0; i < a.rows.size(); ++i) {
    CHECK(a.rows[i].method == b.rows[i].method);
    CHECK(std::memcmp(&a.rows[i].mean, &b.rows[i].mean, sizeof(double)) == 0);
    CHECK(std::memcmp(&a.rows[i].std, &b.rows[i].std, sizeof(double)) == 0);
    if (a.rows[i].method != "second_order") continue;
    ++second;
    CHECK(std::isfinite(a.rows[i].mean));
    CHECK(std::isfinite(a.rows[i].std));
    if (a.rows[i].case_name != "mass") continue;
    // Both balls are one uniform draw u on [-0.06, 0.06] kg (sigma^2 = 0.0012), so the quadratic
    // model is f0 + g u + h u^2 / 2 with g and h along (1, 1): mean f0 + h sigma^2 / 2 and
    // variance g^2 sigma^2 + h^2 (E u^4 - sigma^4) / 4 = g^2 sigma^2 + h^2 sigma^4 / 5. g from the
    // closed form's derivatives, h from their central difference.
    ++tied;
    const double w = a.rows[i].speed;
    INFO("mass case at " << w << " rad/s");
    auto slope = [&](double u) {
      governor::Params cp = governor::Params::nominal();
      cp[governor::kBallMass1] += u;
      cp[governor::kBallMass2] += u;
      const governor::Point pt = governor::solve(cp, w);
      REQUIRE(pt.stable);
      REQUIRE_FALSE(pt.overdamped);
      return std::pair{pt.frequency,
                       pt.dfrequency[governor::kBallMass1] + pt.dfrequency[governor::kBallMass2]};
    };
    const double du = 1e-4;
    const auto [f0, g] = slope(0.0);
    const double h = (slope(du).second - slope(-du).second) / (2 * du);
    const double var = 0.06 * 0.06 / 3.0;
    const double mean = f0 + 0.5 * h * var;
    const double std = std::sqrt(g * g * var + h * h * var * var / 5.0);
    CHECK(std::abs(a.rows[i].mean - mean) <= 1e-9 * f0);
    CHECK(std::abs(a.rows[i].std - std) <= 1e-7 * std);
    // The kurtosis term is what distinguishes the uniform from a normal here.
    CHECK(std::abs(std::sqrt(g * g * var + h * h * var * var / 2.0) - std) > 1e-6 * std);
  }
  CHECK(second == 10);
  CHECK(tied == 5);
}

TEST_CASE("second order with a damper of zero nominal value: the curvature in c",
          "[second_order]") {
  // The collar on a spinning rod (tests/support/support.hpp): m x'' + c x' + (k - m W^2) x = 0, so
  // lambda = -c / 2m + i sqrt((k - m W^2) / m - c^2 / 4 m^2). At c = 0 the frequency is even in c:
  // d omega / dc = 0, d2 omega / dc2 = -1 / (4 m^2 omega), d lambda / dc = -1 / 2m.
  const Model model(std::make_shared<Slider>());
  std::vector<double> p = model.parameters().nominal();
  const std::size_t ic = model.parameters().index("c");
  p[ic] = 0.0;
  const double m = p[model.parameters().index("m")], k = p[model.parameters().index("k")];
  Workspace ws;
  SecondOrderWorkspace sws;
  const std::vector<std::size_t> vars = model.parameters().design_variables();
  const auto col =
      static_cast<Eigen::Index>(std::find(vars.begin(), vars.end(), ic) - vars.begin());
  for (const double w : {0.0, 5.0, 15.0}) {
    const Pipeline nom = spun_up(model, p, w, ws);
    REQUIRE(nom.eq.status == Status::ok);
    const SecondOrderSensitivity s =
        second_order_sensitivities(model, sws, p, w, nom.eq, nom.lin, nom.modal, vars);
    REQUIRE(s.status == Status::ok);
    const double omega = std::sqrt((k - m * w * w) / m);
    CHECK(nom.modal.modes[0].frequency == Approx(omega).epsilon(1e-10));
    CHECK(std::abs(s.dlambda(0, col) - cd(-1.0 / (2.0 * m), 0.0)) < 1e-10);
    CHECK(s.d2frequency[0](col, col) == Approx(-1.0 / (4.0 * m * m * omega)).epsilon(1e-8));
  }
}

TEST_CASE("second order on the governor with every variable toleranced: against Monte Carlo",
          "[second_order][slow]") {
  // At 5 rad/s with all twelve design variables at 3 %, the frequency is curved enough that
  // first order misses a fifth of the standard deviation and shifts the mean by many standard
  // errors; second order agrees with Monte Carlo within its errors.
  const Model& model = governor_model();
  Study s;
  s.file = "inline.json";
  s.name = "all";
  s.plugin = "governor";
  s.parameters = model.parameters().nominal();
  s.speeds = {0.0, 5.0};
  s.modes = {0};
  ToleranceCase c;
  c.name = "all3";
  for (const std::size_t v : model.parameters().design_variables())
    c.tolerances.push_back({v, 0.03 * std::abs(s.parameters[v]), Distribution::normal, 0.03});
  s.cases = {c};
  s.methods = {method_spec("first_order"), method_spec("second_order"),
               method_spec("monte_carlo", SamplingOptions{6000, 11})};
  const StudyResult r = run_study(model, s);
  MomentRow fo, so, mc;
  for (const MomentRow& x : r.rows)
    if (x.speed == 5.0) (x.method == "first_order" ? fo : x.method == "second_order" ? so : mc) = x;
  REQUIRE(so.status == Status::ok);
  REQUIRE(mc.status == Status::ok);
  CHECK(std::abs(so.mean - mc.mean) < 4.0 * mc.mean_se);
  CHECK(std::abs(so.std - mc.std) < 4.0 * mc.std_se);
  CHECK(std::abs(fo.mean - mc.mean) > 8.0 * mc.mean_se);
  CHECK(mc.std - fo.std > 6.0 * mc.std_se);
  // What the comment above says: first order misses about a fifth of the spread (more than a
  // tenth, less than a third, beyond Monte Carlo's errors).
  CHECK(mc.std - fo.std - 4.0 * mc.std_se > 0.1 * mc.std);
  CHECK(mc.std - fo.std + 4.0 * mc.std_se < 0.33 * mc.std);
}
