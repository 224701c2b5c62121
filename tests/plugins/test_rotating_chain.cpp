// The rotating chain: its closed form checked on its own (against the double pendulum's
// independently derived closed form for N = 2, and its gradient and Hessian against differences
// of its potential), then the framework's whole pipeline against it for N = 1, 2, 5, 20, below
// and above the first critical speed, with and without pin springs; and its derivatives with
// respect to the pin dampers against Richardson-extrapolated differences of the pipeline.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "plugins/double_pendulum/closed_form.hpp"
#include "plugins/rotating_chain/closed_form.hpp"
#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/analysis/sensitivity.hpp"
#include "spinvar/analysis/tracking.hpp"
#include "spinvar/model/plugin.hpp"

using namespace spinvar;
namespace rc = spinvar::rotating_chain;

namespace {

std::shared_ptr<const ModelPlugin> chain_plugin() {
  static const auto p =
      PluginRegistry({std::string(SPINVAR_BINARY_DIR) + "/plugins"}).load("rotating_chain");
  return p;
}

Model chain_model(int links, bool springs) {
  return Model(chain_plugin(), {{"links", links}, {"pin_springs", springs ? 1 : 0}});
}

// Slightly uneven links, so that no symmetry hides an indexing slip.
std::vector<double> uneven(const Model& model, int links, bool springs, double damping = 0.0) {
  std::vector<double> p = model.parameters().nominal();
  const auto& ps = model.parameters();
  for (int i = 1; i <= links; ++i) {
    const std::string k = std::to_string(i);
    p[ps.index("mass_" + k)] = 1.0 + 0.1 * std::sin(1.0 * i);
    p[ps.index("length_" + k)] = 0.5 + 0.05 * std::cos(1.3 * i);
    if (springs) {
      p[ps.index("pin_stiffness_" + k)] = 1.5 + 0.2 * i / links;
      p[ps.index("pin_damping_" + k)] = damping;
    }
  }
  return p;
}

double rel(double a, double b) { return a == b ? 0.0 : std::abs(a - b) / std::abs(b); }

// p dX/dp against the closed form's, relative; a derivative that vanishes is judged at 1e-4 of
// the frequency it belongs to.
double scaled(double d, double ref, double p, double frequency) {
  const double e = std::abs(p) * std::abs(d - ref);
  return e == 0.0 ? 0.0 : e / std::max(std::abs(p * ref), 1e-4 * frequency);
}

}  // namespace

TEST_CASE("rotating chain closed form: two links are the double pendulum's closed form",
          "[rotating_chain]") {
  rc::Params c = rc::uniform(2, 0.0, 0.0);
  c.mass = {2.0, 1.3};
  c.length = {0.8, 1.1};
  const double_pendulum::Params d{2.0, 1.3, 0.8, 1.1, 9.80665};
  for (double ratio : {0.5, 1.5, 3.0}) {
    const double speed = ratio * double_pendulum::critical_speed(d);
    const Eigen::Vector2d th(0.3, -0.7);
    CHECK(rel(rc::potential(c, speed, th), double_pendulum::potential(d, speed, th)) < 1e-13);
    CHECK((rc::hessian(c, speed, th) - double_pendulum::hessian(d, speed, th)).norm() < 1e-12);
    CHECK((rc::mass_matrix(c, th) - double_pendulum::mass(d, th)).norm() < 1e-13);
    const rc::Point a = rc::solve(c, speed);
    const double_pendulum::Point b = double_pendulum::solve(d, speed);
    REQUIRE(a.stable);
    CHECK(std::abs(a.theta(0) - b.theta1) < 1e-9);
    CHECK(std::abs(a.theta(1) - b.theta2) < 1e-9);
    // Two exact derivations of every derivative, each scaled by its parameter.
    const double p[] = {d.m1, d.m2, d.L1, d.L2, d.g};
    for (int k = 0; k < 2; ++k) {
      CHECK(rel(a.frequency(k), b.omega(k)) < 1e-9);
      const double f = b.omega(k);
      const double chain[] = {a.dfrequency.mass(k, 0), a.dfrequency.mass(k, 1),
                              a.dfrequency.length(k, 0), a.dfrequency.length(k, 1),
                              a.dfrequency.g(k)};
      for (int j = 0; j < double_pendulum::kParams; ++j) {
        INFO("mode " << k + 1 << ", parameter " << j);
        CHECK(scaled(chain[j], b.domega(k, j), p[j], f) < 1e-9);
      }
    }
  }
  CHECK(rel(rc::critical_speed(c), double_pendulum::critical_speed(d)) < 1e-12);
}

TEST_CASE("rotating chain closed form: gradient and Hessian are derivatives of the potential",
          "[rotating_chain]") {
  rc::Params c = rc::uniform(5, 1.0, 0.5, 2.0, 0.1);
  for (std::size_t i = 0; i < 5; ++i) c.mass[i] += 0.1 * static_cast<double>(i);
  Eigen::VectorXd th(5);
  th << 0.2, -0.4, 0.9, 0.1, -1.2;
  const double speed = 2.5, h = 1e-5;
  const Eigen::VectorXd g = rc::gradient(c, speed, th);
  const Eigen::MatrixXd H = rc::hessian(c, speed, th);
  for (Eigen::Index i = 0; i < 5; ++i) {
    Eigen::VectorXd lo = th, hi = th;
    lo(i) -= h;
    hi(i) += h;
    CHECK(std::abs((rc::potential(c, speed, hi) - rc::potential(c, speed, lo)) / (2 * h) - g(i)) <
          1e-8);
    CHECK(
        (((rc::gradient(c, speed, hi) - rc::gradient(c, speed, lo)) / (2 * h)) - H.col(i)).norm() <
        1e-8);
  }
  // The kinetic energy of a rigid rotation of the whole chain about its first pin is that of a
  // bar of all its mass: here just M's symmetry and positive definiteness.
  const Eigen::MatrixXd M = rc::mass_matrix(c, th);
  CHECK((M - M.transpose()).norm() == 0.0);
  CHECK(Eigen::LLT<Eigen::MatrixXd>(M).info() == Eigen::Success);
  // Hanging straight and turning rigidly about the first pin (every thetad equal), the chain is
  // one bar: 1^T M(0) 1 is its moment of inertia, sum_k m_k (a_k^2 + a_k L_k + L_k^2 / 3) with
  // a_k the distance of link k's top from the pin.
  const Eigen::MatrixXd M0 = rc::mass_matrix(c, Eigen::VectorXd::Zero(5));
  double inertia = 0, a = 0;
  for (std::size_t k = 0; k < 5; ++k) {
    const double L = c.length[k];
    inertia += c.mass[k] * (a * a + a * L + L * L / 3.0);
    a += L;
  }
  CHECK(std::abs(M0.sum() - inertia) <= 1e-13 * inertia);
}

TEST_CASE("rotating chain: the framework against the closed form, N = 1, 2, 5, 20",
          "[rotating_chain]") {
  double worst = 0;
  for (int links : {1, 2, 5, 20}) {
    for (bool springs : {false, true}) {
      const Model model = chain_model(links, springs);
      REQUIRE(model.coordinates() == static_cast<std::size_t>(links));
      REQUIRE(model.output_names().size() == static_cast<std::size_t>(links));
      const std::vector<double> p = uneven(model, links, springs);
      const rc::Params cp = [&] {
        rc::Params c = rc::uniform(static_cast<std::size_t>(links), 0.0, 0.0);
        const auto& ps = model.parameters();
        for (int i = 1; i <= links; ++i) {
          const std::string k = std::to_string(i);
          c.mass[static_cast<std::size_t>(i - 1)] = p[ps.index("mass_" + k)];
          c.length[static_cast<std::size_t>(i - 1)] = p[ps.index("length_" + k)];
          if (springs)
            c.stiffness[static_cast<std::size_t>(i - 1)] = p[ps.index("pin_stiffness_" + k)];
        }
        return c;
      }();
      const double wc = rc::critical_speed(cp);
      for (double ratio : {0.6, 1.4}) {
        const double speed = ratio * wc;
        INFO("links " << links << " springs " << springs << " speed " << speed << " (critical "
                      << wc << ")");
        Workspace ws;
        const Equilibrium eq = equilibrium_at(model, ws, p, speed, {}, wc / 20);
        REQUIRE(eq.status == Status::ok);
        const rc::Point ref = rc::solve(cp, speed);
        REQUIRE(ref.stable);
        std::vector<double> theta(static_cast<std::size_t>(links));
        model.outputs(p, std::span<const double>(eq.q.data(), eq.q.size()), theta);
        for (int i = 0; i < links; ++i) CHECK(std::abs(theta[i] - ref.theta(i)) < 1e-8);
        if (ratio > 1) CHECK(ref.theta(0) > 0.01);  // the deflected branch, theta_1 > 0
        const Linearisation lin = linearise(eq);
        const ModalResult modal = modal_analysis(lin);
        REQUIRE(modal.modes.size() == static_cast<std::size_t>(links));
        const std::size_t check = std::min<std::size_t>(3, modal.modes.size());
        for (std::size_t k = 0; k < check; ++k)
          CHECK(rel(modal.modes[k].frequency, ref.frequency(static_cast<Eigen::Index>(k))) < 1e-7);
        // Sensitivities to the first and last length and mass (and spring), including the
        // move of the equilibrium.
        std::vector<std::size_t> vars;
        const auto& ps = model.parameters();
        const std::string last = std::to_string(links);
        for (const std::string& n :
             std::vector<std::string>{"length_1", "mass_1", "length_" + last, "mass_" + last})
          vars.push_back(ps.index(n));
        if (springs) vars.push_back(ps.index("pin_stiffness_1"));
        // (With one link the first and last are the same: listed twice, as a study may.)
        const Sensitivity s = sensitivities(model, ws, p, speed, eq, lin, modal, vars);
        REQUIRE(s.status == Status::ok);
        for (std::size_t k = 0; k < check; ++k) {
          const auto kk = static_cast<Eigen::Index>(k);
          const double f = ref.frequency(kk);
          const std::vector<double> refs{ref.dfrequency.length(kk, 0), ref.dfrequency.mass(kk, 0),
                                         ref.dfrequency.length(kk, links - 1),
                                         ref.dfrequency.mass(kk, links - 1),
                                         springs ? ref.dfrequency.stiffness(kk, 0) : 0.0};
          for (std::size_t v = 0; v < vars.size(); ++v) {
            INFO("mode " << k + 1 << ", " << ps[vars[v]].name);
            const double e =
                scaled(s.dfrequency(kk, static_cast<Eigen::Index>(v)), refs[v], p[vars[v]], f);
            worst = std::max(worst, e);
            CHECK(e < 1e-8);
          }
        }
      }
    }
  }
  WARN("sensitivities against the closed form: scaled error " << worst);
}

TEST_CASE("rotating chain: damped pins, frequencies and damping ratios against the closed form",
          "[rotating_chain]") {
  const int links = 4;
  const Model model = chain_model(links, true);
  const std::vector<double> p = uneven(model, links, true, 0.05);
  const ReferencePoint ref0 = model.reference(p, 0.0);
  REQUIRE(ref0.modes.size() == 4);
  for (double speed : {0.5, 3.0}) {
    INFO("speed " << speed);
    Workspace ws;
    const Equilibrium eq = equilibrium_at(model, ws, p, speed);
    REQUIRE(eq.status == Status::ok);
    const ModalResult modal = modal_analysis(linearise(eq));
    const ReferencePoint ref = model.reference(p, speed);
    REQUIRE(ref.status == Status::ok);
    for (std::size_t k = 0; k < 4; ++k) {
      CHECK(rel(modal.modes[k].frequency, ref.modes[k].frequency) < 1e-7);
      CHECK(std::abs(modal.modes[k].damping_ratio - ref.modes[k].damping_ratio) < 1e-8);
      CHECK(ref.modes[k].damping_ratio > 0.0);
    }
  }
}

TEST_CASE("rotating chain: options fix the parameter list and are checked", "[rotating_chain]") {
  const Model m3 = chain_model(3, false);
  CHECK(m3.parameters().size() == 7);  // 3 masses, 3 lengths, g
  CHECK(m3.parameters()[0].name == "mass_1");
  CHECK(m3.parameters()[5].name == "length_3");
  const Model m3s = chain_model(3, true);
  CHECK(m3s.parameters().size() == 13);
  CHECK(m3s.parameters().find("pin_damping_3"));
  CHECK(m3.output_names() == std::vector<std::string>{"theta_1", "theta_2", "theta_3"});
  const Model m64 = chain_model(64, true);  // the largest: no fixed cap on coordinates
  CHECK(m64.coordinates() == 64);
  auto msg = [](int links) {
    try {
      chain_model(links, false);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK_THAT(msg(65), Catch::Contains("links") && Catch::Contains("[1, 64]"));
  CHECK_THAT(msg(0), Catch::Contains("links"));
  try {
    const Model bad(chain_plugin(), {{"segments", 3}});
    FAIL("an unknown option was accepted");
  } catch (const std::invalid_argument& e) {
    CHECK_THAT(e.what(), Catch::Contains("segments") && Catch::Contains("links"));
  }
}

TEST_CASE("rotating chain: sensitivities to the pin dampers against differences of the pipeline",
          "[rotating_chain]") {
  // Three links with a different damper at each pin (damping ratios 0.003 to 0.2), below and
  // above the first critical speed. The reference is the whole pipeline (equilibrium from rest,
  // linearisation, modes) at b +- h, b +- h/2 and b +- h/4, h = 4 % of the damper's value,
  // extrapolated twice (Richardson): its truncation error is about (h / b)^6 relative.
  const int links = 3;
  const Model model = chain_model(links, true);
  std::vector<double> p = uneven(model, links, true);
  const auto& ps = model.parameters();
  const double dampers[] = {0.08, 0.12, 0.05};
  std::vector<std::size_t> vars;
  rc::Params cp = rc::uniform(static_cast<std::size_t>(links), 0.0, 0.0);
  for (int i = 1; i <= links; ++i) {
    const std::string k = std::to_string(i);
    const auto j = static_cast<std::size_t>(i - 1);
    vars.push_back(ps.index("pin_damping_" + k));
    p[vars.back()] = dampers[j];
    cp.mass[j] = p[ps.index("mass_" + k)];
    cp.length[j] = p[ps.index("length_" + k)];
    cp.stiffness[j] = p[ps.index("pin_stiffness_" + k)];
    cp.damping[j] = dampers[j];
  }
  const double wc = rc::critical_speed(cp);
  struct Values {
    Eigen::VectorXd frequency, damping_ratio, natural;
  };
  auto pipeline = [&](const std::vector<double>& q, double speed) {
    Workspace ws;
    const Equilibrium eq = equilibrium_at(model, ws, q, speed, {}, wc / 20);
    REQUIRE(eq.status == Status::ok);
    const ModalResult modal = modal_analysis(linearise(eq));
    REQUIRE(modal.modes.size() == static_cast<std::size_t>(links));
    Values v{Eigen::VectorXd(links), Eigen::VectorXd(links), Eigen::VectorXd(links)};
    for (int k = 0; k < links; ++k) {
      const Mode& m = modal.modes[static_cast<std::size_t>(k)];
      REQUIRE(m.status == Status::ok);
      v.frequency(k) = m.frequency;
      v.damping_ratio(k) = m.damping_ratio;
      v.natural(k) = m.natural_frequency;
    }
    return v;
  };
  constexpr double eps = std::numeric_limits<double>::epsilon();
  for (double ratio : {0.3, 0.8, 1.3, 2.0}) {
    const double speed = ratio * wc;
    Workspace ws;
    const Equilibrium eq = equilibrium_at(model, ws, p, speed, {}, wc / 20);
    REQUIRE(eq.status == Status::ok);
    const Linearisation lin = linearise(eq);
    const ModalResult modal = modal_analysis(lin);
    const Sensitivity s = sensitivities(model, ws, p, speed, eq, lin, modal, vars);
    REQUIRE(s.status == Status::ok);
    const Values v0 = pipeline(p, speed);
    const double top = v0.natural.maxCoeff();  // the eigenvalues' rounding scales with it
    const rc::Point ref = rc::solve(cp, speed);
    REQUIRE(ref.stable);
    for (std::size_t j = 0; j < vars.size(); ++j) {
      const double b = p[vars[j]], h = 0.04 * b;
      auto central = [&](double step) {
        std::vector<double> q = p;
        q[vars[j]] = b + step;
        const Values hi = pipeline(q, speed);
        q[vars[j]] = b - step;
        const Values lo = pipeline(q, speed);
        return std::pair<Eigen::VectorXd, Eigen::VectorXd>{
            (hi.frequency - lo.frequency) / (2 * step),
            (hi.damping_ratio - lo.damping_ratio) / (2 * step)};
      };
      const auto d1 = central(h), d2 = central(h / 2), d4 = central(h / 4);
      auto richardson = [](const Eigen::VectorXd& a, const Eigen::VectorXd& b2,
                           const Eigen::VectorXd& b4) -> Eigen::VectorXd {
        const Eigen::VectorXd r1 = (4 * b2 - a) / 3, r2 = (4 * b4 - b2) / 3;
        return (16 * r2 - r1) / 15;
      };
      const Eigen::VectorXd df = richardson(d1.first, d2.first, d4.first);
      const Eigen::VectorXd dz = richardson(d1.second, d2.second, d4.second);
      const auto jj = static_cast<Eigen::Index>(j);
      for (int k = 0; k < links; ++k) {
        INFO("speed " << speed << " (" << ratio << " x critical), pin " << j + 1 << ", mode "
                      << k + 1 << ": d frequency " << s.dfrequency(k, jj) << " vs " << df(k)
                      << ", d damping ratio " << s.ddamping(k, jj) << " vs " << dz(k));
        // 1e-6 of the derivative, plus the differences' rounding: the eigenvalues' last digits
        // (relative to the largest) over the smallest step, a share of the damper's value.
        const double round_f = 100 * eps * top / (h / 4);
        const double round_z = round_f / v0.natural(k);
        // Far from the rounding, so the relative part is what is tested.
        REQUIRE(round_f <= 1e-3 * std::abs(df(k)));
        REQUIRE(round_z <= 1e-3 * std::abs(dz(k)));
        CHECK(std::abs(s.dfrequency(k, jj) - df(k)) <= 1e-6 * std::abs(df(k)) + round_f);
        CHECK(std::abs(s.ddamping(k, jj) - dz(k)) <= 1e-6 * std::abs(dz(k)) + round_z);
        // And the closed form's exact frequency derivative.
        CHECK(std::abs(s.dfrequency(k, jj) - ref.dfrequency.damping(k, jj)) <=
              1e-7 * std::abs(ref.dfrequency.damping(k, jj)) + 100 * eps * top / b);
      }
    }
  }
}
