// Dynamic equilibrium: critical speed, the stable branch past the bifurcation, statuses.
#include <bit>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>

#include "kernel/dense_inplace.hpp"
#include "spinvar/analysis/equilibrium.hpp"
#include "support/support.hpp"

using namespace spinvar;
using namespace spinvar::test;

TEST_CASE("critical speed of the paper's double pendulum is 2.679 rad/s", "[equilibrium]") {
  const Model& model = pendulum_model();
  Workspace ws;
  const auto p = model.parameters().nominal();
  const double wc = find_critical_speed(model, ws, p, 0.0, 5.0, Eigen::VectorXd::Zero(2));
  CHECK(wc == Approx(2.679).margin(1e-3));  // the paper gives 2.679
  // Against the closed form sqrt of the smallest eigenvalue of (K_gravity, M) at rest.
  CHECK(rel_err(wc, double_pendulum::critical_speed(dp_params(p))) < 1e-9);
}

TEST_CASE("past the critical speed the vertical pose is an unstable equilibrium", "[equilibrium]") {
  const Model& model = pendulum_model();
  Workspace ws;
  const auto p = model.parameters().nominal();
  EquilibriumOptions stay;
  stay.branch_steps.clear();  // no stepping off: Newton stays where it starts
  const Equilibrium vertical = solve_equilibrium(model, ws, p, 3.0, Eigen::VectorXd::Zero(2), stay);
  CHECK(vertical.status == Status::unstable);
  CHECK(!vertical.stable);
  CHECK(vertical.q.norm() == 0.0);
  CHECK(vertical.min_stiffness < 0.0);

  const Equilibrium e = solve_equilibrium(model, ws, p, 3.0, Eigen::VectorXd::Zero(2));
  REQUIRE(e.status == Status::ok);
  CHECK(e.switched_branch);
  const Eigen::Vector2d theta = dp_transform() * e.q;
  CHECK(theta(0) > 0.0);
  CHECK(theta(1) > theta(0));
  const auto ref = double_pendulum::solve(dp_params(p), 3.0);
  CHECK(rel_err(theta(0), ref.theta1) < 1e-10);
  CHECK(rel_err(theta(1), ref.theta2) < 1e-10);
}

TEST_CASE("continuation follows the stable branch: vertical, then deflected towards pi/2",
          "[equilibrium]") {
  const Model& model = pendulum_model();
  Workspace ws;
  const auto p = model.parameters().nominal();
  std::vector<double> speeds;
  for (int i = 0; i <= 200; ++i) speeds.push_back(0.05 * i);
  const auto path = follow_equilibrium(model, ws, p, speeds);
  int switches = 0;
  double last = 0.0;
  for (std::size_t i = 0; i < speeds.size(); ++i) {
    INFO("speed " << speeds[i]);
    REQUIRE(path[i].status == Status::ok);
    REQUIRE(path[i].stable);
    switches += path[i].switched_branch;
    const Eigen::Vector2d theta = dp_transform() * path[i].q;
    if (speeds[i] < 2.679) {
      CHECK(theta.norm() == 0.0);
    } else {
      CHECK(theta(1) > theta(0));
      CHECK(theta(0) > last);  // grows monotonically
      last = theta(0);
    }
  }
  CHECK(switches == 1);
  CHECK(last > 1.45);
  CHECK(last < 1.5707963267948966);
}

TEST_CASE("no stable equilibrium is a status, not a crash or a NaN", "[equilibrium]") {
  // The slider runs away once m W^2 exceeds k: the only equilibrium (x < 0 side of the axis,
  // or none) is not stable.
  const Model& model = slider_model();
  Workspace ws;
  const std::vector<double> p{2.0, 800.0, 10.0, 0.3};
  Eigen::VectorXd guess(1);
  guess << 0.3;
  const Equilibrium e = solve_equilibrium(model, ws, p, 25.0, guess);  // k - m W^2 = -450
  CHECK(e.status != Status::ok);
  CHECK(!e.stable);
  CHECK(e.q.allFinite());
  std::vector<double> speeds{0.0, 10.0, 19.0, 25.0, 30.0};
  const auto path = follow_equilibrium(model, ws, p, speeds);
  CHECK(path[0].status == Status::ok);
  CHECK(path[2].status == Status::ok);
  CHECK(path[3].status != Status::ok);
  CHECK(path[4].status != Status::ok);
}

TEST_CASE("options are validated", "[equilibrium]") {
  EquilibriumOptions o;
  CHECK_NOTHROW(o.validate());
  o.max_iterations = 0;
  CHECK_THROWS_AS(o.validate(), std::invalid_argument);
  CHECK_THROWS_WITH(o.validate(), "EquilibriumOptions.max_iterations = 0: must be >= 1");
  o = {};
  o.branch_steps = {0.05, -1.0};
  CHECK_THROWS_AS(o.validate(), std::invalid_argument);
  CHECK_THROWS_WITH(o.validate(), "EquilibriumOptions.branch_steps[1] = -1: must be > 0");
  // Each of Newton's and the line search's named constants is checked against its rule.
  o = {};
  o.armijo = 1.0;
  CHECK_THROWS_WITH(o.validate(), "EquilibriumOptions.armijo = 1: must be in [0, 1)");
  o = {};
  o.min_step_fraction = 0.0;
  CHECK_THROWS_WITH(o.validate(), "EquilibriumOptions.min_step_fraction = 0: must be in (0, 1]");
  o = {};
  o.chord_contraction = 1.5;
  CHECK_THROWS_WITH(o.validate(), "EquilibriumOptions.chord_contraction = 1.5: must be in (0, 1)");
  o = {};
  o.lm_growth = 1.0;
  CHECK_THROWS_WITH(o.validate(), "EquilibriumOptions.lm_growth = 1: must be > 1");
  o = {};
  o.stability_tolerance = std::nan("");
  CHECK_THROWS_WITH(o.validate(), "EquilibriumOptions.stability_tolerance = nan: must be >= 0");
}

TEST_CASE("the bordered system's one-column solve equals FullPivLU::solve to the last bit",
          "[equilibrium]") {
  // Random systems of 1 to 52 unknowns, well conditioned, rank deficient (repeated rows) and with
  // constraints, against the Eigen solve that Newton's step used before (the fallback past 47).
  std::uint64_t state = 12345;
  auto uniform = [&state] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) * 0x1.0p-53 * 2.0 - 1.0;
  };
  int compared = 0, deficient = 0;
  for (int n = 1; n <= 46; ++n)
    for (int m : {0, 1, 3, 6}) {
      if (m >= n) continue;
      for (int kind = 0; kind < 3; ++kind) {
        Tangent t;
        t.K.resize(n, n);
        t.A.resize(m, n);
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < n; ++j) t.K(i, j) = uniform() * std::pow(10.0, 3.0 * uniform());
        for (int i = 0; i < m; ++i)
          for (int j = 0; j < n; ++j) t.A(i, j) = uniform();
        if (kind == 1 && n >= 2) t.K.row(n - 1) = t.K.row(0);  // singular K
        if (kind == 2 && n >= 2) t.K.col(n - 1).setZero();
        Eigen::VectorXd F(n), Phi(m);
        for (int i = 0; i < n; ++i) F(i) = uniform();
        for (int i = 0; i < m; ++i) Phi(i) = 1e-3 * uniform();
        BorderedSystem b(t);
        const Eigen::MatrixXd ref = b.solve(F, Phi);
        Eigen::VectorXd rhs, c, out;
        b.solve_into(F, Phi, rhs, c, out);
        REQUIRE(out.size() == ref.rows());
        for (Eigen::Index i = 0; i < out.size(); ++i) {
          INFO("n " << n << " m " << m << " kind " << kind << " entry " << i);
          // Bit for bit (NaN only where the reference has NaN too).
          if (std::isnan(ref(i, 0)))
            CHECK(std::isnan(out(i)));
          else
            CHECK(std::bit_cast<std::uint64_t>(out(i)) == std::bit_cast<std::uint64_t>(ref(i, 0)));
        }
        ++compared;
        if (!b.invertible()) ++deficient;
      }
    }
  CHECK(compared > 400);
  CHECK(deficient > 0);  // the rank-deficient path was taken
}

TEST_CASE("the kept-buffer decompositions equal Eigen's to the last bit", "[equilibrium]") {
  // Random symmetric, definite, indefinite and singular matrices of 1 to 12 rows: the symmetric
  // and generalized symmetric eigensolvers, FullPivLU's solves and its rcond estimate as the
  // stability check, the modal analysis and the reduction use them, against Eigen's own. Each
  // object is reused from one size to the next, as a workspace reuses it.
  std::uint64_t state = 777;
  auto uniform = [&state] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) * 0x1.0p-53 * 2.0 - 1.0;
  };
  detail::SymmetricEigen symmetric;
  detail::GeneralizedSymmetricEigen generalized;
  detail::LuSolver lu_solver;
  int compared = 0, singular = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const int n = 1 + trial % 12;
    INFO("trial " << trial << " n " << n);
    Eigen::MatrixXd K(n, n), B(n, n), A(n, n), X(n, 1 + trial % 3);
    for (Eigen::Index i = 0; i < K.size(); ++i) {
      K(i) = uniform() * std::pow(10.0, 2.0 * uniform());
      B(i) = uniform();
      A(i) = uniform();
    }
    for (Eigen::Index i = 0; i < X.size(); ++i) X(i) = uniform();
    K = (K + K.transpose()).eval();
    B = (B * B.transpose() + 0.01 * Eigen::MatrixXd::Identity(n, n)).eval();
    if (trial % 5 == 0 && n > 1) {
      A.row(n - 1) = A.row(0);  // rank deficient
      ++singular;
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> s(K);
    symmetric.compute(K, true);
    CHECK(symmetric.info == s.info());
    CHECK(bitwise(symmetric.values, s.eigenvalues()));
    CHECK(bitwise(symmetric.vectors, s.eigenvectors()));
    const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> g(K, B);
    generalized.compute(K, B);
    CHECK(generalized.info() == g.info());
    CHECK(bitwise(generalized.eigenvalues(), g.eigenvalues()));
    CHECK(bitwise(generalized.eigenvectors(), g.eigenvectors()));
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
    Eigen::MatrixXd Y;
    lu_solver.solve(lu, X, Y);
    CHECK(bitwise(Y, lu.solve(X)));
    const Eigen::VectorXd b = X.col(0);
    Eigen::VectorXd y, yt;
    lu_solver.solve(lu, b, y);
    CHECK(bitwise(y, lu.solve(b)));
    lu_solver.solve_transposed(lu, b, yt);
    CHECK(bitwise(yt, lu.transpose().solve(b)));
    const double r = lu.rcond(), ours = lu_solver.rcond(lu, A);
    CHECK(std::bit_cast<std::uint64_t>(ours) == std::bit_cast<std::uint64_t>(r));
    ++compared;
  }
  CHECK(compared == 600);
  CHECK(singular > 0);
}
