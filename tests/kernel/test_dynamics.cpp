// The general formulation against closed forms derived independently of it.
#include <catch2/catch.hpp>
#include <random>

#include "model/instantiate.hpp"
#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/kernel/dynamics.hpp"
#include "spinvar/kernel/tangent.hpp"
#include "support/support.hpp"

using namespace spinvar;
using namespace spinvar::test;

TEST_CASE("double pendulum: M, C, K at the equilibrium equal the closed form to 1e-8",
          "[dynamics]") {
  const Model& model = pendulum_model();
  Workspace ws;
  std::mt19937_64 rng(42);
  const Eigen::Matrix2d T = dp_transform();
  for (int set = 0; set < 12; ++set) {
    const std::vector<double> p = set == 0 ? model.parameters().nominal() : random_dp_params(rng);
    const auto cp = dp_params(p);
    const double wc = double_pendulum::critical_speed(cp);
    std::vector<double> speeds;
    for (int i = 0; i <= 60; ++i) speeds.push_back(3.5 * wc * i / 60.0);
    const auto path = follow_equilibrium(model, ws, p, speeds);
    for (std::size_t i = 0; i < speeds.size(); ++i) {
      if (std::abs(speeds[i] / wc - 1.0) < 1e-3) continue;  // the closed form's own band
      const auto ref = double_pendulum::solve(cp, speeds[i]);
      REQUIRE(ref.stable);
      INFO("set " << set << " speed " << speeds[i]);
      REQUIRE(path[i].status == Status::ok);
      const Eigen::Vector2d theta = T * path[i].q;
      CHECK(rel_err(theta(0), ref.theta1) < 1e-8);
      CHECK(rel_err(theta(1), ref.theta2) < 1e-8);
      const Tangent& t = path[i].tangent;
      CHECK(rel_err(t.M, T.transpose() * ref.M * T) < 1e-8);
      CHECK(rel_err(t.K, T.transpose() * ref.K * T) < 1e-8);
      CHECK(t.C.norm() < 1e-12 * t.K.norm());  // no gyroscopic coupling in the arms' plane
      CHECK(t.F.lpNorm<Eigen::Infinity>() < 1e-10 * (1.0 + t.K.norm()));
    }
  }
}

TEST_CASE("double pendulum: residual is minus the gradient of the effective potential",
          "[dynamics]") {
  // Away from equilibrium too: G(q) = -T^T grad V_eff(T q).
  const Model& model = pendulum_model();
  Workspace ws;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-1.2, 1.2), speed(0.0, 8.0);
  for (int k = 0; k < 50; ++k) {
    const std::vector<double> p = random_dp_params(rng);
    Eigen::VectorXd q(2);
    q << angle(rng), angle(rng);
    const double w = speed(rng);
    Tangent t;
    evaluate_tangent(model, ws, p, w, q, {}, true, t);
    const Eigen::Matrix2d T = dp_transform();
    const Eigen::Vector2d th = T * q;
    const Eigen::Vector2d g = double_pendulum::gradient(dp_params(p), w, th);
    CHECK(rel_err(t.F, -(T.transpose() * g)) < 1e-10);
    CHECK(rel_err(t.K, T.transpose() * double_pendulum::hessian(dp_params(p), w, th) * T) < 1e-9);
    CHECK(rel_err(t.M, T.transpose() * double_pendulum::mass(dp_params(p), th) * T) < 1e-12);
  }
}

TEST_CASE("slider: prismatic joint, spring and damper against the closed form", "[dynamics]") {
  const Model& model = slider_model();
  Workspace ws;
  for (double w : {0.0, 5.0, 12.0, 18.0}) {
    const std::vector<double> p{2.0, 800.0, 10.0, 0.3};
    Eigen::VectorXd guess(1);
    guess << 0.3;
    const Equilibrium e = solve_equilibrium(model, ws, p, w, guess);
    const double K = 800.0 - 2.0 * w * w;
    REQUIRE(e.status == Status::ok);
    CHECK(rel_err(e.q(0), 800.0 * 0.3 / K) < 1e-12);
    CHECK(rel_err(e.tangent.K(0, 0), K) < 1e-10);
    CHECK(rel_err(e.tangent.C(0, 0), 10.0) < 1e-12);
    CHECK(rel_err(e.tangent.M(0, 0), 2.0) < 1e-12);
  }
}

namespace {

template <int W>
bool same_bits(const std::vector<FwdOf<W>>& a, const std::vector<FwdOf<W>>& b) {
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!(a[i].v == b[i].v)) return false;
    for (int l = 0; l < W; ++l)
      if (!(a[i].d[static_cast<std::size_t>(l)] == b[i].d[static_cast<std::size_t>(l)]))
        return false;
  }
  return true;
}

}  // namespace

TEST_CASE("kernel: identity frames skipped and Plain positions give the general kernel's bits",
          "[dynamics]") {
  // Both shortcuts drop only products with exact ones and zeros, so every value and lane must be
  // equal (== treats the two zeros alike: the one thing they may change is a zero's sign).
  using F = FwdOf<4>;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const Model* model : {&pendulum_model(), &slider_model(), &governor_model()}) {
    const std::vector<double> p = model->parameters().nominal();
    Mechanism<double> mech;
    std::vector<double> nodes;
    detail::instantiate<double>(
        model->tape(), model->mechanism_template(), std::span<const double>(p), nodes,
        [](double x) { return x; }, mech);
    const Topology& t = model->topology();
    REQUIRE(t.world_axes.size() == mech.bodies.size());
    REQUIRE(t.world_axes[0] == 1);  // the driven root at its angle 0
    Topology general = t;
    general.world_axes.clear();  // every frame through the general products
    const std::size_t n = model->coordinates(), m = static_cast<std::size_t>(t.constraints);
    KinematicScratch<F> ka, kb;
    KinematicScratch<F, Plain> kp;
    KinematicScratch<double> kd;
    for (int k = 0; k < 25; ++k) {
      INFO(model->name() << " state " << k);
      const double speed = 4.0 * (u(rng) + 1.0);
      std::vector<F> q(n), qd(n), qdd(n), lambda(m), a(n), b(n);
      std::vector<F> q0(n), rate(n), accel(n);  // rates and accelerations seeded only
      std::vector<Plain> qp(n);
      std::vector<double> qv(n), qdv(n), qddv(n), lv(m), da(n), db(n);
      for (std::size_t i = 0; i < n; ++i) {
        qv[i] = 0.4 * u(rng);
        qdv[i] = u(rng);
        qddv[i] = u(rng);
        q[i] = F(qv[i]);
        qd[i] = F(qdv[i]);
        qdd[i] = F(qddv[i]);
        q0[i] = F(qv[i]);
        qp[i] = Plain(qv[i]);
        rate[i] = F(qdv[i]);
        accel[i] = F(qddv[i]);
        for (std::size_t l = 0; l < 4; ++l) {
          // Lanes 0, 1 along q, 2 along qd, 3 along qdd; for the Plain check 0, 1 along qd and
          // 2, 3 along qdd.
          (l < 2 ? q[i] : l == 2 ? qd[i] : qdd[i]).d[l] = u(rng);
          (l < 2 ? rate[i] : accel[i]).d[l] = u(rng);
        }
      }
      for (std::size_t i = 0; i < m; ++i) {
        lv[i] = 50.0 * u(rng);
        lambda[i] = F(lv[i]);
      }
      dynamics_residual<F, double>(mech, t, speed, q, qd, qdd, lambda, a, ka);
      dynamics_residual<F, double>(mech, general, speed, q, qd, qdd, lambda, b, kb);
      CHECK(same_bits<4>(a, b));
      dynamics_residual<double>(mech, t, speed, qv, qdv, qddv, lv, da, kd);
      dynamics_residual<double>(mech, general, speed, qv, qdv, qddv, lv, db, kd);
      CHECK(da == db);
      dynamics_residual<F, double>(mech, t, speed, q0, rate, accel, lambda, a, ka);
      dynamics_residual<F, double, Plain>(mech, t, speed, qp, rate, accel, lambda, b, kp);
      CHECK(same_bits<4>(a, b));
      // The check can fail: the lanes differ where the shortcut would drop a real term.
      if (k == 0) {
        std::vector<F> moved = q0;
        moved[0].d[0] = 1.0;  // a position lane the Plain pass cannot carry
        dynamics_residual<F, double>(mech, t, speed, moved, rate, accel, lambda, a, ka);
        CHECK_FALSE(same_bits<4>(a, b));
      }
    }
  }
}
