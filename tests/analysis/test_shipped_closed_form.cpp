// Every speed of the shipped studies that the engine's regression test (test_engine.cpp) compares
// with the engine it replaced, here against something independent of both: the closed forms of
// the three plugins. At each speed the frequencies, natural frequencies and damping ratios of
// every mode, the equilibrium's move and every sensitivity to every toleranced variable.
// Sensitivities are compared scaled by their parameter (p dX/dp, in the units of X), so that
// variables of any unit and size are held to the same relative standard.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "plugins/double_pendulum/closed_form.hpp"
#include "plugins/governor/closed_form.hpp"
#include "plugins/rotating_chain/closed_form.hpp"
#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/analysis/sensitivity.hpp"
#include "spinvar/model/plugin.hpp"
#include "spinvar/study/study.hpp"
#include "support/support.hpp"

using namespace spinvar;
namespace fs = std::filesystem;
namespace dp = spinvar::double_pendulum;
namespace gv = spinvar::governor;
namespace rc = spinvar::rotating_chain;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const PluginRegistry& registry() {
  static const PluginRegistry reg({std::string(SPINVAR_BINARY_DIR) + "/plugins"});
  return reg;
}

// A closed form's answer at one speed: the modes in ascending natural frequency, and per mode
// and variable d frequency and d damping ratio (NaN where the closed form has none); dq per
// coordinate and variable, empty where the closed form's coordinates are not the model's.
struct Reference {
  bool valid = false;
  std::vector<std::complex<double>> lambda;
  Eigen::MatrixXd dfrequency, ddamping, dq;
};

Reference pendulum(const std::vector<double>& p, double speed, const std::vector<std::size_t>& v) {
  const dp::Params cp{p[0], p[1], p[2], p[3], p[4]};
  const double wc = dp::critical_speed(cp);
  Reference r;
  const dp::Point pt = dp::solve(cp, speed);
  // Within 1e-6 of the critical speed the closed form's own conditioning limits it.
  r.valid = pt.stable && std::abs(speed * speed / (wc * wc) - 1.0) > 1e-6;
  if (!r.valid) return r;
  const auto n = static_cast<Eigen::Index>(v.size());
  r.dfrequency.resize(2, n);
  r.ddamping.setZero(2, n);  // undamped: the damping ratio is 0 whatever the design
  r.dq.resize(2, n);
  for (Eigen::Index j = 0; j < 2; ++j) r.lambda.emplace_back(0.0, pt.omega(j));
  for (Eigen::Index k = 0; k < n; ++k) {
    const auto b = static_cast<Eigen::Index>(v[static_cast<std::size_t>(k)]);
    r.dfrequency.col(k) = pt.domega.col(b);
    // The model's coordinates: arm 1's angle and arm 2's relative to it.
    r.dq(0, k) = pt.dtheta(0, b);
    r.dq(1, k) = pt.dtheta(1, b) - pt.dtheta(0, b);
  }
  return r;
}

Reference governor(const std::vector<double>& p, double speed, const std::vector<std::size_t>& v) {
  gv::Params cp;
  for (int b = 0; b < gv::kParams; ++b) cp[b] = p[static_cast<std::size_t>(b)];
  Reference r;
  const gv::Point pt = gv::solve(cp, speed);
  r.valid = pt.converged && pt.stable && !pt.overdamped;
  if (!r.valid) return r;
  const auto n = static_cast<Eigen::Index>(v.size());
  r.lambda = {pt.lambda};
  r.dfrequency.resize(1, n);
  r.ddamping.resize(1, n);
  r.dq.resize(3, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const auto b = v[static_cast<std::size_t>(k)];
    r.dfrequency(0, k) = pt.dfrequency[b];
    r.ddamping(0, k) = pt.ddamping[b];
    r.dq.col(k) << pt.dphi[b], pt.dphi[b], pt.dcollar[b];  // both arms, then the collar
  }
  return r;
}

Reference chain(const Model& model, const std::vector<double>& p, double speed,
                const std::vector<std::size_t>& v) {
  const ParameterSet& ps = model.parameters();
  const auto links = model.coordinates();
  rc::Params cp = rc::uniform(links, 0.0, 0.0);
  for (std::size_t i = 0; i < links; ++i) {
    const std::string k = std::to_string(i + 1);
    cp.mass[i] = p[ps.index("mass_" + k)];
    cp.length[i] = p[ps.index("length_" + k)];
    if (const auto s = ps.find("pin_stiffness_" + k)) cp.stiffness[i] = p[*s];
    if (const auto d = ps.find("pin_damping_" + k)) cp.damping[i] = p[*d];
  }
  Reference r;
  const rc::Point pt = rc::solve(cp, speed);
  r.valid = pt.converged && pt.stable && std::abs(speed - rc::critical_speed(cp)) > 1e-6 * speed;
  if (!r.valid) return r;
  const auto modes = static_cast<Eigen::Index>(links);
  r.lambda = pt.lambda;
  r.dfrequency.resize(modes, static_cast<Eigen::Index>(v.size()));
  r.ddamping.setConstant(modes, static_cast<Eigen::Index>(v.size()), kNaN);
  for (std::size_t k = 0; k < v.size(); ++k) {
    const std::string& name = ps[v[k]].name;
    const auto cut = name.rfind('_');
    const auto link = static_cast<Eigen::Index>(std::stoul(name.substr(cut + 1)) - 1);
    const std::string kind = name.substr(0, cut);
    const Eigen::MatrixXd& d = kind == "mass"            ? pt.dfrequency.mass
                               : kind == "length"        ? pt.dfrequency.length
                               : kind == "pin_stiffness" ? pt.dfrequency.stiffness
                                                         : pt.dfrequency.damping;
    r.dfrequency.col(static_cast<Eigen::Index>(k)) = d.col(link);
  }
  return r;
}

struct Worst {
  double lambda = 0, damping = 0, dfrequency = 0, ddamping = 0, dq = 0;
  std::size_t points = 0, sensitivities = 0;
};

// At every speed of `name`: the framework's point (continuation through the study's speeds,
// as the engine's test takes it) against the closed form.
Worst compare_study(const std::string& name) {
  const Study study = spinvar::test::shipped_study(name);
  const Model model(registry().load(study.plugin), study.options);
  const std::vector<std::size_t> vars = spinvar::test::toleranced_variables(study);
  REQUIRE(!vars.empty());
  const std::vector<double>& p = study.parameters;
  Workspace ws;
  const std::vector<Equilibrium> path = follow_equilibrium(model, ws, p, study.speeds);
  Worst worst;
  for (std::size_t i = 0; i < study.speeds.size(); ++i) {
    const double speed = study.speeds[i];
    const Reference ref = study.plugin == "double_pendulum" ? pendulum(p, speed, vars)
                          : study.plugin == "governor"      ? governor(p, speed, vars)
                                                            : chain(model, p, speed, vars);
    if (!ref.valid) continue;
    INFO(name << " at " << speed << " rad/s");
    REQUIRE(path[i].status == Status::ok);
    const Linearisation lin = linearise(path[i]);
    const ModalResult modal = modal_analysis(lin);
    REQUIRE(modal.status == Status::ok);
    REQUIRE(modal.modes.size() == ref.lambda.size());
    const Sensitivity s = sensitivities(model, ws, p, speed, path[i], lin, modal, vars);
    REQUIRE(s.status == Status::ok);
    const double top = std::abs(ref.lambda.back());  // the scale of this point's eigenvalues
    for (std::size_t j = 0; j < ref.lambda.size(); ++j) {
      // The framework's mode nearest the closed form's j-th.
      std::size_t m = 0;
      for (std::size_t c = 1; c < modal.modes.size(); ++c)
        if (std::abs(modal.modes[c].eigenvalue - ref.lambda[j]) <
            std::abs(modal.modes[m].eigenvalue - ref.lambda[j]))
          m = c;
      const Mode& mode = modal.modes[m];
      const std::complex<double> l = ref.lambda[j];
      INFO("mode " << j + 1 << ": " << mode.eigenvalue << " against " << l);
      const double e = std::abs(mode.eigenvalue - l) / std::abs(l);
      worst.lambda = std::max(worst.lambda, e);
      // Measured to 6.3e-13 (eigenvalues), 4.2e-14 (damping ratios), 7.2e-11 (sensitivities)
      // and 1.3e-11 (the equilibrium's move): the tolerances are a hundred times that.
      CHECK(e <= 1e-10);
      CHECK(std::abs(mode.frequency - l.imag()) <= 1e-10 * std::abs(l));
      CHECK(std::abs(mode.natural_frequency - std::abs(l)) <= 1e-10 * std::abs(l));
      const double zeta = -l.real() / std::abs(l);
      worst.damping = std::max(worst.damping, std::abs(mode.damping_ratio - zeta));
      CHECK(std::abs(mode.damping_ratio - zeta) <= 1e-10);
      const auto jm = static_cast<Eigen::Index>(m), jr = static_cast<Eigen::Index>(j);
      for (std::size_t k = 0; k < vars.size(); ++k) {
        const auto kk = static_cast<Eigen::Index>(k);
        const double pk = std::abs(p[vars[k]]);
        INFO("variable " << model.parameters()[vars[k]].name << ": d frequency "
                         << s.dfrequency(jm, kk) << " against " << ref.dfrequency(jr, kk)
                         << ", d damping ratio " << s.ddamping(jm, kk) << " against "
                         << ref.ddamping(jr, kk));
        // Scaled by the parameter; a derivative that vanishes is judged at 1e-3 of the point's
        // largest eigenvalue (of a damping ratio, at 1e-3).
        const double ef = pk * std::abs(s.dfrequency(jm, kk) - ref.dfrequency(jr, kk)) /
                          std::max(pk * std::abs(ref.dfrequency(jr, kk)), 1e-3 * top);
        worst.dfrequency = std::max(worst.dfrequency, ef);
        CHECK(ef <= 1e-8);
        if (!std::isnan(ref.ddamping(jr, kk))) {
          const double ez = pk * std::abs(s.ddamping(jm, kk) - ref.ddamping(jr, kk)) /
                            std::max(pk * std::abs(ref.ddamping(jr, kk)), 1e-3);
          worst.ddamping = std::max(worst.ddamping, ez);
          CHECK(ez <= 1e-8);
        }
        ++worst.sensitivities;
      }
    }
    if (ref.dq.size() > 0) {
      for (std::size_t k = 0; k < vars.size(); ++k) {
        const auto kk = static_cast<Eigen::Index>(k);
        const double pk = std::abs(p[vars[k]]);
        const double scale = std::max(1.0, path[i].q.lpNorm<Eigen::Infinity>());
        const double eq = pk * (s.dq.col(kk) - ref.dq.col(kk)).lpNorm<Eigen::Infinity>() /
                          std::max(pk * ref.dq.col(kk).lpNorm<Eigen::Infinity>(), 1e-3 * scale);
        worst.dq = std::max(worst.dq, eq);
        CHECK(eq <= 1e-8);
      }
    }
    ++worst.points;
  }
  return worst;
}

}  // namespace

TEST_CASE("shipped studies: every speed against the closed forms, modes and sensitivities",
          "[shipped_closed_form]") {
  // The studies and the least number of their speeds the closed form reaches (the rest are
  // within 1e-6 of a critical speed, or overdamped).
  const std::vector<std::pair<std::string, std::size_t>> studies{
      {"double_pendulum_paper", 150}, {"governor_spring", 100}, {"governor_damping", 100},
      {"governor_mass", 100},         {"governor_length", 100}, {"governor_asymmetric", 50},
      {"rotating_chain", 30}};
  for (const auto& [name, at_least] : studies) {
    const Worst w = compare_study(name);
    WARN(name << ": " << w.points << " points, " << w.sensitivities
              << " sensitivities; worst relative: eigenvalue " << w.lambda << ", damping ratio "
              << w.damping << ", d frequency " << w.dfrequency << ", d damping ratio " << w.ddamping
              << ", d q " << w.dq);
    CHECK(w.points >= at_least);
    CHECK(w.sensitivities >= w.points);
  }
}
