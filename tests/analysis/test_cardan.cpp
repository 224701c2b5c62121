// A pendulum on a Cardan joint under a turning shaft (tests/support/cardan.hpp): two degrees of
// freedom with damping and gyroscopic (Coriolis) coupling, built through the plugin API like any
// model. The general formulation against the closed form derived by hand (equilibrium cone angle,
// M, C, K, eigenvalues) below and past the critical speed, on random parameter sets; then the
// eigenvalue sensitivities of eq. 27, whose left and right vectors differ here, against central
// differences of the whole pipeline for every design variable.
#include <catch2/catch.hpp>
#include <random>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/analysis/sensitivity.hpp"
#include "spinvar/analysis/tracking.hpp"
#include "support/cardan.hpp"
#include "support/support.hpp"

using namespace spinvar;
namespace cf = spinvar::test::cardan;

namespace {

double critical_speed(const std::vector<double>& p) {
  const double B = p[cf::kIy] + p[cf::kM] * p[cf::kL] * p[cf::kL];
  const double B2 = B + p[cf::kJ0y] - p[cf::kJ0z] - p[cf::kIz];
  return std::sqrt((p[cf::kM] * p[cf::kG] * p[cf::kL] + p[cf::kK1]) / B2);
}

struct Pipeline {
  Equilibrium eq;
  Linearisation lin;
  ModalResult modal;
};

Pipeline again(const std::vector<double>& p, double speed, const Eigen::VectorXd& guess,
               Workspace& ws) {
  Pipeline r;
  r.eq = solve_equilibrium(cf::model(), ws, p, speed, guess);
  r.lin = linearise(r.eq);
  r.modal = modal_analysis(r.lin);
  return r;
}

Pipeline spun_up(const std::vector<double>& p, double speed, Workspace& ws) {
  Pipeline r;
  r.eq = equilibrium_at(cf::model(), ws, p, speed);
  r.lin = linearise(r.eq);
  r.modal = modal_analysis(r.lin);
  return r;
}

std::vector<std::vector<double>> parameter_sets() {
  std::vector<std::vector<double>> sets{cf::model().parameters().nominal()};
  std::mt19937_64 rng(2718);
  for (int i = 0; i < 5; ++i) sets.push_back(cf::random_params(rng));
  return sets;
}

const std::vector<double> kRatios{0.0, 0.4, 0.8, 0.95, 1.1, 1.3, 1.7, 2.5, 4.0};

}  // namespace

TEST_CASE("Cardan pendulum: equilibrium, M, C, K and eigenvalues match the closed form",
          "[cardan]") {
  Workspace ws;
  for (const auto& p : parameter_sets()) {
    const double wc = critical_speed(p);
    for (const double ratio : kRatios) {
      const double w = ratio * wc;
      INFO("parameters m " << p[cf::kM] << " l " << p[cf::kL] << ", speed " << w << " (" << ratio
                           << " x critical " << wc << ")");
      const Pipeline r = spun_up(p, w, ws);
      REQUIRE(r.eq.status == Status::ok);
      REQUIRE(r.eq.stable);
      const double alpha = cf::alpha_double(p, w);
      CHECK(std::abs(std::abs(r.eq.q(0)) - alpha) < 1e-9);
      CHECK(std::abs(r.eq.q(1)) < 1e-9);
      if (ratio > 1.0) CHECK(alpha > 0.05);  // it cones past the critical speed
      const cf::Point<double> c = cf::point(p, w, alpha);
      Eigen::Matrix2d M, C, K;
      M << c.M[0], 0, 0, c.M[1];
      C << c.c[0], c.G, -c.G, c.c[1];
      K << c.Kd[0], 0, 0, c.Kd[1];
      const double scale = M.norm() + C.norm() + K.norm();
      CHECK((r.lin.M - M).norm() < 1e-9 * scale);
      CHECK((r.lin.C - C).norm() < 1e-9 * scale);
      CHECK((r.lin.K - K).norm() < 1e-9 * scale);
      if (w > 0) CHECK(r.lin.damped);
      // Every root of the quartic is a framework eigenvalue (or its partner).
      REQUIRE(r.modal.status == Status::ok);
      REQUIRE(r.modal.modes.size() == 2);
      std::vector<std::complex<double>> fw;
      for (const Mode& m : r.modal.modes) {
        fw.push_back(m.eigenvalue);
        fw.push_back(m.partner);
      }
      for (const auto root : cf::roots(cf::quartic(c))) {
        double best = 1e300;
        for (const auto e : fw) best = std::min(best, std::abs(e - root));
        CHECK(best < 1e-7 * (1.0 + std::abs(root)));
      }
    }
  }
}

TEST_CASE("Cardan pendulum: Coriolis coupling splits the coned modes", "[cardan]") {
  // The gyroscopic term G couples the two swings and pushes their frequencies apart: the
  // framework's frequencies are the closed form's with G, clearly apart from those without it.
  Workspace ws;
  std::vector<double> p = cf::model().parameters().nominal();
  p[cf::kC1] = p[cf::kC2] = 0.0;  // undamped: only the gyroscopic part is left in C
  auto imag_roots = [](const cf::Point<double>& c) {
    std::vector<double> r;
    for (const auto root : cf::roots(cf::quartic(c)))
      if (root.imag() > 0) r.push_back(root.imag());
    std::sort(r.begin(), r.end());
    return r;
  };
  for (const double ratio : {1.3, 2.0, 3.0}) {
    const double w = ratio * critical_speed(p);
    INFO("speed " << w);
    const Pipeline r = spun_up(p, w, ws);
    REQUIRE(r.eq.status == Status::ok);
    REQUIRE(r.modal.modes.size() == 2);
    const double alpha = cf::alpha_double(p, w);
    REQUIRE(alpha > 0.1);
    cf::Point<double> c = cf::point(p, w, alpha);
    const std::vector<double> want = imag_roots(c);
    c.G = 0.0;
    const std::vector<double> uncoupled = imag_roots(c);
    REQUIRE(want.size() == 2);
    REQUIRE(uncoupled.size() == 2);
    std::vector<double> got{r.modal.modes[0].frequency, r.modal.modes[1].frequency};
    std::sort(got.begin(), got.end());
    CHECK(std::abs(got[0] - want[0]) < 1e-7 * want[1]);
    CHECK(std::abs(got[1] - want[1]) < 1e-7 * want[1]);
    CHECK(std::abs(r.modal.modes[0].damping_ratio) < 1e-9);
    // Split further apart than without the coupling, by more than 1 % of the upper frequency
    // (10^5 times the agreement above).
    CHECK((got[1] - got[0]) - (uncoupled[1] - uncoupled[0]) > 0.01 * got[1]);
  }
}

TEST_CASE(
    "Cardan pendulum: eq. 27 sensitivities with distinct left and right vectors match "
    "central differences of the whole pipeline",
    "[cardan]") {
  Workspace ws;
  const std::vector<std::size_t> vars = cf::model().parameters().design_variables();
  REQUIRE(vars.size() == cf::kParams - 1);
  const auto sets = parameter_sets();
  for (std::size_t set = 0; set < 3; ++set) {
    const std::vector<double>& p = sets[set];
    const double wc = critical_speed(p);
    for (const double ratio : {0.5, 0.9, 1.3, 2.0, 3.5}) {
      const double w = ratio * wc;
      const Pipeline nominal = spun_up(p, w, ws);
      REQUIRE(nominal.eq.status == Status::ok);
      REQUIRE(nominal.modal.status == Status::ok);
      // Damping and gyroscopic coupling: C is not symmetric, and the left vectors are not the
      // right ones, so eq. 27 as printed (phi^T on the left) would not hold. (With light damping
      // the left vector is close to the conjugate of the right one: for a conservative
      // gyroscopic system psi = conj(phi) exactly.)
      CHECK((nominal.lin.C - nominal.lin.C.transpose()).norm() > 0.1 * nominal.lin.C.norm());
      for (const Mode& m : nominal.modal.modes) {
        using cd = std::complex<double>;
        const cd l = m.eigenvalue;
        const Eigen::MatrixXcd P = (l * l) * nominal.lin.M.cast<cd>() +
                                   l * nominal.lin.C.cast<cd>() + nominal.lin.K.cast<cd>();
        CHECK((P.transpose() * m.left).norm() < 1e-9 * P.norm() * m.left.norm());
        CHECK((P.transpose() * m.right).norm() > 1e-3 * P.norm() * m.right.norm());
      }
      const Sensitivity s =
          sensitivities(cf::model(), ws, p, w, nominal.eq, nominal.lin, nominal.modal, vars);
      REQUIRE(s.status == Status::ok);
      for (std::size_t k = 0; k < vars.size(); ++k) {
        INFO("set " << set << " speed " << w << " variable " << cf::kNames[vars[k]]);
        // Both eigenvalues (each shifted pipeline's mode nearest the nominal one) and the
        // equilibrium as functions of p_k alone, differenced by the five-point stencil at 1e-3
        // of the parameter: its truncation and rounding both stay near 1e-11 relative, where
        // two-point differences at 1e-6 lose up to 5e-9 of |lambda| on a small inertia.
        const auto nq = nominal.eq.q.size();
        auto pipeline = [&](double x) {
          std::vector<double> q = p;
          q[vars[k]] = x;
          const Pipeline a = again(q, w, nominal.eq.q, ws);
          REQUIRE(a.eq.status == Status::ok);
          Eigen::VectorXcd v(2 + nq);
          for (std::size_t j = 0; j < 2; ++j) {
            const auto l0 = nominal.modal.modes[j].eigenvalue;
            std::complex<double> best = a.modal.modes[0].eigenvalue;
            for (const Mode& m : a.modal.modes)
              if (std::abs(m.eigenvalue - l0) < std::abs(best - l0)) best = m.eigenvalue;
            v(static_cast<Eigen::Index>(j)) = best;
          }
          v.tail(nq) = a.eq.q.cast<std::complex<double>>();
          return v;
        };
        // Scaled by the parameter (p dlambda/dp), to compare across units and sizes.
        const double scale = p[vars[k]];
        const Eigen::VectorXcd fd =
            scale * spinvar::test::five_point(pipeline, scale, 1e-3 * std::abs(scale));
        for (std::size_t j = 0; j < 2; ++j) {
          const auto jj = static_cast<Eigen::Index>(j), kk = static_cast<Eigen::Index>(k);
          const std::complex<double> ad = scale * s.dlambda(jj, kk);
          // Relative, or at 1e-3 of the mode's |lambda| where the parameter hardly moves it.
          const double floor = 1e-3 * std::abs(nominal.modal.modes[j].eigenvalue);
          CHECK(std::abs(ad - fd(jj)) <= 1e-7 * std::max(std::abs(fd(jj)), floor));
          CHECK(std::abs(scale * s.dfrequency(jj, kk) - fd(jj).imag()) <=
                1e-7 * std::max(std::abs(fd(jj).imag()), floor));
        }
        const Eigen::VectorXd dq_fd = fd.tail(nq).real();
        CHECK((p[vars[k]] * s.dq.col(static_cast<Eigen::Index>(k)) - dq_fd).norm() <=
              1e-7 * std::max(dq_fd.norm(), 1e-3));
      }
    }
  }
}
