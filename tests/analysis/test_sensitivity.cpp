// Eigenvalue sensitivities against central differences of the whole pipeline and against
// closed forms; the equilibrium shift dq*/db against the closed form's implicit derivative.
#include <catch2/catch.hpp>
#include <random>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/analysis/sensitivity.hpp"
#include "support/support.hpp"

using namespace spinvar;
using namespace spinvar::test;

TEST_CASE("double pendulum sensitivities match central differences of the whole pipeline",
          "[sensitivity]") {
  const Model& model = pendulum_model();
  Workspace ws;
  std::mt19937_64 rng(11);
  const std::vector<std::size_t> vars{0, 1, 2, 3};
  double worst_fd = 0, worst_cf = 0;
  for (int set = 0; set < 4; ++set) {
    std::vector<double> p = model.parameters().nominal();
    if (set > 0) p = random_dp_params(rng);
    const double wc = double_pendulum::critical_speed(dp_params(p));
    for (double ratio : {0.0, 0.5, 0.9, 1.2, 2.0, 3.5}) {
      const double speed = ratio * wc;
      std::vector<double> speeds;
      for (int i = 0; i <= 40; ++i) speeds.push_back(speed * i / 40.0);
      const Equilibrium base = follow_equilibrium(model, ws, p, speeds).back();
      REQUIRE(base.status == Status::ok);
      const Pipeline nominal = run(model, ws, p, speed, base.q);
      const Sensitivity s =
          sensitivities(model, ws, p, speed, nominal.eq, nominal.lin, nominal.modal, vars);
      REQUIRE(s.status == Status::ok);
      const auto ref = double_pendulum::solve(dp_params(p), speed);
      const Eigen::Matrix2d Tinv = dp_transform().inverse();
      const double top = nominal.modal.modes[1].frequency;
      const double qs = std::max(1.0, nominal.eq.q.lpNorm<Eigen::Infinity>());
      for (std::size_t k = 0; k < vars.size(); ++k) {
        INFO("set " << set << " speed " << speed << " variable " << vars[k]);
        const double pk = p[vars[k]];
        // Both frequencies and the equilibrium as functions of p_k alone.
        auto pipeline = [&](double x) {
          std::vector<double> q = p;
          q[vars[k]] = x;
          const Pipeline a = run(model, ws, q, speed, base.q);
          REQUIRE(a.eq.status == Status::ok);
          Eigen::VectorXd v(4);
          v << a.modal.modes[0].frequency, a.modal.modes[1].frequency, a.eq.q;
          return v;
        };
        const Eigen::VectorXd fd = five_point(pipeline, pk, 1e-3 * pk);
        const auto kk = static_cast<Eigen::Index>(k);
        for (std::size_t j = 0; j < 2; ++j) {
          const auto jj = static_cast<Eigen::Index>(j);
          const double ad = s.dfrequency(jj, kk);
          const double e_fd = scaled_error(ad, fd(jj), pk, 1e-6 * top);
          // Against the closed form's analytic sensitivity (the paper's analytical method).
          const double e_cf = scaled_error(ad, ref.domega(jj, kk), pk, 1e-9 * top);
          worst_fd = std::max(worst_fd, e_fd);
          worst_cf = std::max(worst_cf, e_cf);
          CHECK(e_fd <= 1e-7);
          CHECK(e_cf <= 1e-10);  // measured 3.1e-13; against the differences 3.9e-10
        }
        const Eigen::VectorXd dq = s.dq.col(kk);
        const Eigen::VectorXd dq_ref = Tinv * ref.dtheta.col(kk);
        const double eq_cf = scaled_error(dq, dq_ref, pk, 1e-9 * qs);
        const double eq_fd = scaled_error(dq, Eigen::VectorXd(fd.tail(2)), pk, 1e-6 * qs);
        worst_fd = std::max(worst_fd, eq_fd);
        worst_cf = std::max(worst_cf, eq_cf);
        CHECK(eq_cf <= 1e-10);
        CHECK(eq_fd <= 1e-7);
      }
    }
  }
  WARN("scaled errors: against differences " << worst_fd << ", against the closed form "
                                             << worst_cf);
}

TEST_CASE("damped slider: complex eigenvalue sensitivities by left and right modes",
          "[sensitivity]") {
  const Model& model = slider_model();
  Workspace ws;
  const double m = 2.0, k = 800.0, c = 30.0, w = 9.0;
  const std::vector<double> p{m, k, c, 0.3};
  Eigen::VectorXd guess(1);
  guess << 0.3;
  const Pipeline r = run(model, ws, p, w, guess);
  const std::vector<std::size_t> vars{0, 1, 2, 3};
  const Sensitivity s = sensitivities(model, ws, p, w, r.eq, r.lin, r.modal, vars);
  const std::complex<double> l = slider_lambda(m, k, c, w), d = 2.0 * m * l + c;
  // From m l^2 + c l + (k - m w^2) = 0.
  const std::complex<double> expect[4] = {-(l * l - w * w) / d, -1.0 / d, -l / d, 0.0};
  // The natural frequency sqrt(K / m), K = k - m w^2, and the damping ratio c / (2 sqrt(D)),
  // D = m K, differentiated by hand in m, k, c and r0 (which moves only the equilibrium).
  const double K = k - m * w * w, wn = std::sqrt(K / m), D = m * K;
  const double dnatural[4] = {-k / (2.0 * m * m * wn), 1.0 / (2.0 * m * wn), 0.0, 0.0};
  const double ddamping[4] = {-c * (k - 2.0 * m * w * w) / (4.0 * std::pow(D, 1.5)),
                              -c * m / (4.0 * std::pow(D, 1.5)), 1.0 / (2.0 * std::sqrt(D)), 0.0};
  for (int j = 0; j < 4; ++j) {
    INFO("variable " << j);
    // Relative; a derivative that vanishes, to the eigenvalue's rounding.
    const double floor = 1e-6 * std::abs(l) / p[static_cast<std::size_t>(j)];
    CHECK(std::abs(s.dlambda(0, j) - expect[j]) <= 1e-10 * std::max(std::abs(expect[j]), floor));
    CHECK(std::abs(s.dfrequency(0, j) - expect[j].imag()) <=
          1e-10 * std::max(std::abs(expect[j].imag()), floor));
    CHECK(std::abs(s.dnatural(0, j) - dnatural[j]) <=
          1e-10 * std::max(std::abs(dnatural[j]), floor));
    CHECK(std::abs(s.ddamping(0, j) - ddamping[j]) <=
          1e-10 * std::max(std::abs(ddamping[j]), 1e-6 / p[static_cast<std::size_t>(j)]));
  }
}
