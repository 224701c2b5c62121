// Modal analysis: frequencies, damping, left and right modes, tracking.
#include <algorithm>
#include <catch2/catch.hpp>
#include <random>

#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "support/support.hpp"

using namespace spinvar;
using namespace spinvar::test;

TEST_CASE("below the critical speed omega_i(W)^2 = omega_i(0)^2 - W^2", "[modal]") {
  const Model& model = pendulum_model();
  Workspace ws;
  const auto p = model.parameters().nominal();
  std::vector<double> speeds;
  for (int i = 0; i <= 50; ++i) speeds.push_back(2.6 * i / 50.0);
  const auto path = follow_equilibrium(model, ws, p, speeds);
  const ModalResult rest = modal_analysis(linearise(path[0]));
  REQUIRE(rest.symmetric_path);
  // At rest: against the closed form's characteristic quadratic.
  const Eigen::Vector2d w0 = double_pendulum::rest_frequencies(dp_params(p));
  CHECK(rel_err(rest.modes[0].frequency, w0(0)) < 1e-12);
  CHECK(rel_err(rest.modes[1].frequency, w0(1)) < 1e-12);
  for (std::size_t i = 1; i < speeds.size(); ++i) {
    const ModalResult m = modal_analysis(linearise(path[i]));
    for (int j = 0; j < 2; ++j) {
      const double expect = w0(j) * w0(j) - speeds[i] * speeds[i];
      CHECK(std::abs(m.modes[static_cast<std::size_t>(j)].frequency *
                         m.modes[static_cast<std::size_t>(j)].frequency -
                     expect) < 1e-10 * w0(1) * w0(1));
      CHECK(m.modes[static_cast<std::size_t>(j)].damping_ratio == 0.0);
    }
  }
}

TEST_CASE("damped slider: eigenvalue and damping ratio from the quadratic formula", "[modal]") {
  const Model& model = slider_model();
  Workspace ws;
  for (double c : {10.0, 40.0, 70.0}) {  // critical damping at c = 73.3
    const std::vector<double> p{2.0, 800.0, c, 0.3};
    Eigen::VectorXd guess(1);
    guess << 0.3;
    const Equilibrium e = solve_equilibrium(model, ws, p, 8.0, guess);
    const Linearisation lin = linearise(e);
    REQUIRE(lin.damped);
    const ModalResult m = modal_analysis(lin);
    REQUIRE(m.modes.size() == 1);
    const auto l = slider_lambda(2.0, 800.0, c, 8.0);
    const double K = 800.0 - 2.0 * 64.0;
    CHECK(std::abs(m.modes[0].eigenvalue - l) < 1e-10 * std::abs(l));
    CHECK(rel_err(m.modes[0].frequency, l.imag()) < 1e-10);
    CHECK(rel_err(m.modes[0].damping_ratio, c / (2.0 * std::sqrt(K * 2.0))) < 1e-10);
    CHECK(m.modes[0].status == Status::ok);
  }
}

TEST_CASE("past critical damping the mode is overdamped, with its real roots and no frequency",
          "[modal]") {
  const Model& model = slider_model();
  Workspace ws;
  const std::vector<double> p{2.0, 800.0, 400.0, 0.3};  // c^2 > 4 m K
  Eigen::VectorXd guess(1);
  guess << 0.3;
  const ModalResult m = modal_analysis(linearise(solve_equilibrium(model, ws, p, 8.0, guess)));
  REQUIRE(m.modes.size() == 1);
  CHECK(m.modes[0].status == Status::overdamped);
  CHECK(m.modes[0].frequency == 0.0);
  const double K = 800.0 - 128.0, disc = std::sqrt(400.0 * 400.0 - 8.0 * K);
  CHECK(rel_err(m.modes[0].eigenvalue.real(), (-400.0 + disc) / 4.0) < 1e-9);
  CHECK(rel_err(m.modes[0].partner.real(), (-400.0 - disc) / 4.0) < 1e-9);
  // The two real roots' product and sum: natural frequency sqrt(K / m), c / (2 sqrt(m K)).
  CHECK(rel_err(m.modes[0].natural_frequency, std::sqrt(K / 2.0)) < 1e-10);
  CHECK(rel_err(m.modes[0].damping_ratio, 400.0 / (2.0 * std::sqrt(2.0 * K))) < 1e-10);
}

TEST_CASE("general C: right and left eigenvectors are null vectors of P(lambda)", "[modal]") {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> z;
  for (int k = 0; k < 20; ++k) {
    const int n = 2 + k % 4;
    Linearisation lin;
    Eigen::MatrixXd a(n, n), b(n, n), c(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) a(i, j) = z(rng), b(i, j) = z(rng), c(i, j) = z(rng);
    lin.M = a * a.transpose() + n * Eigen::MatrixXd::Identity(n, n);
    lin.K =
        b * b.transpose() + 10.0 * n * Eigen::MatrixXd::Identity(n, n) + 0.3 * c;  // non-symmetric
    lin.C =
        0.2 * (c - c.transpose()) + 0.1 * Eigen::MatrixXd::Identity(n, n);  // gyroscopic + damping
    lin.damped = true;
    const ModalResult m = modal_analysis(lin);
    REQUIRE(m.status == Status::ok);
    for (const Mode& mode : m.modes) {
      const auto l = mode.eigenvalue;
      const Eigen::MatrixXcd P = l * l * lin.M.cast<std::complex<double>>() +
                                 l * lin.C.cast<std::complex<double>>() +
                                 lin.K.cast<std::complex<double>>();
      CHECK((P * mode.right).norm() < 1e-10 * P.norm() * mode.right.norm());
      CHECK((mode.left.transpose() * P).norm() < 1e-10 * P.norm() * mode.left.norm());
      // The reported quantities from the root they belong to.
      if (mode.status == Status::ok) {
        CHECK(mode.frequency == l.imag());
        CHECK(std::abs(mode.damping_ratio + l.real() / std::abs(l)) <= 1e-12);
      }
    }
    // Every root, once: the modes' roots and partners are the 2n eigenvalues of the first-order
    // companion matrix, solved on their own.
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * n, 2 * n);
    A.topRightCorner(n, n).setIdentity();
    A.bottomLeftCorner(n, n) = -lin.M.lu().solve(lin.K);
    A.bottomRightCorner(n, n) = -lin.M.lu().solve(lin.C);
    const Eigen::VectorXcd roots = Eigen::EigenSolver<Eigen::MatrixXd>(A).eigenvalues();
    std::vector<std::complex<double>> ours;
    for (const Mode& mode : m.modes) {
      ours.push_back(mode.eigenvalue);
      ours.push_back(mode.partner);
    }
    REQUIRE(ours.size() == static_cast<std::size_t>(2 * n));
    for (Eigen::Index i = 0; i < roots.size(); ++i) {
      auto near = std::min_element(ours.begin(), ours.end(), [&](auto x, auto y) {
        return std::abs(x - roots(i)) < std::abs(y - roots(i));
      });
      INFO("root " << roots(i) << ", nearest " << *near);
      CHECK(std::abs(*near - roots(i)) <= 1e-10 * std::abs(roots(i)));
      ours.erase(near);
    }
  }
}

TEST_CASE("track_modes restores the previous order by MAC", "[modal]") {
  const Model& model = pendulum_model();
  Workspace ws;
  const auto p = model.parameters().nominal();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(2);
  const ModalResult a = modal_analysis(linearise(solve_equilibrium(model, ws, p, 1.0, q)));
  ModalResult b = modal_analysis(linearise(solve_equilibrium(model, ws, p, 1.05, q)));
  std::swap(b.modes[0], b.modes[1]);
  track_modes(a, b);
  CHECK(b.modes[0].frequency < b.modes[1].frequency);
  CHECK(mac(a.modes[0].right, b.modes[0].right) > 0.99);
  // |u^H v|^2 / (|u|^2 |v|^2) by hand: (1, 1) against (1, 0) is 1 / 2, against (1, -1) 0.
  const Eigen::VectorXcd u = Eigen::Vector2cd(1.0, 1.0), e1 = Eigen::Vector2cd(1.0, 0.0),
                         w = Eigen::Vector2cd(1.0, -1.0);
  CHECK(std::abs(mac(u, e1) - 0.5) <= 1e-15);
  CHECK(std::abs(mac(u, w)) <= 1e-15);
}

TEST_CASE("the modal analysis reuses the stability check's decomposition, to the bit", "[modal]") {
  Workspace ws;
  struct Case {
    const Model* model;
    double speed;
    bool symmetric;  // which decomposition the check keeps
  };
  const Case cases[] = {{&pendulum_model(), 5.0, true},
                        {&pendulum_model(), 2.0, true},
                        {&governor_model(), 12.0, false},
                        {&governor_model(), 25.0, false}};
  for (const Case& c : cases) {
    CAPTURE(c.speed);
    const auto p = c.model->parameters().nominal();
    const Eigen::VectorXd guess =
        Eigen::VectorXd::Constant(static_cast<Eigen::Index>(c.model->coordinates()), 0.5);
    const Pipeline r = run(*c.model, ws, p, c.speed, guess);
    REQUIRE(r.eq.status == Status::ok);
    const Spectrum* known = spectrum_of(r.lin);
    REQUIRE(known != nullptr);
    CHECK(known->symmetric == c.symmetric);
    // The same analysis without it: every eigenvalue and vector bit for bit.
    Linearisation fresh = r.lin;
    fresh.spectrum.reset();
    const ModalResult m = modal_analysis(fresh);
    REQUIRE(m.modes.size() == r.modal.modes.size());
    for (std::size_t j = 0; j < m.modes.size(); ++j) {
      CHECK(m.modes[j].eigenvalue == r.modal.modes[j].eigenvalue);
      CHECK(m.modes[j].right == r.modal.modes[j].right);
      CHECK(m.modes[j].left == r.modal.modes[j].left);
    }
    // Changed matrices never take a stale decomposition.
    Linearisation changed = r.lin;
    changed.K(0, 0) *= 1.5;
    CHECK(spectrum_of(changed) == nullptr);
  }
}

TEST_CASE("a Monte Carlo sample's modal detail: the same frequencies, no vectors it does not use",
          "[modal]") {
  // ModalDetail::frequencies against the full analysis at 0 to 30 rad/s on both plugins: every
  // eigenvalue, frequency, damping ratio and status bit for bit, the shapes where there are two
  // modes to track; the governor's single mode gets no null vectors at all.
  Workspace ws;
  for (const Model* model : {&pendulum_model(), &governor_model()}) {
    const auto p = model->parameters().nominal();
    std::vector<double> speeds;
    for (int i = 0; i <= 60; ++i) speeds.push_back(0.5 * i);
    const std::vector<Equilibrium> path = follow_equilibrium(*model, ws, p, speeds);
    int compared = 0;
    for (const Equilibrium& eq : path) {
      const Linearisation lin = linearise(eq);
      const ModalResult full = modal_analysis(lin);
      const ModalResult lean = modal_analysis(lin, ModalDetail::frequencies);
      REQUIRE(lean.status == full.status);
      REQUIRE(lean.modes.size() == full.modes.size());
      for (std::size_t j = 0; j < full.modes.size(); ++j) {
        const Mode &a = lean.modes[j], &b = full.modes[j];
        CHECK(a.status == b.status);
        CHECK(a.eigenvalue == b.eigenvalue);
        CHECK(a.partner == b.partner);
        CHECK(a.frequency == b.frequency);
        CHECK(a.natural_frequency == b.natural_frequency);
        CHECK(a.damping_ratio == b.damping_ratio);
        CHECK(a.left.size() == 0);
        if (full.modes.size() >= 2) {
          CHECK(a.shape == b.shape);
        } else {
          CHECK(a.right.size() == 0);
          CHECK(a.shape.size() == 0);
        }
        ++compared;
      }
    }
    CHECK(compared >= 60);
  }
}
