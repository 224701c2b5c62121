// The derivative engine: the lean-scalar tangents and the contracted second
// derivatives against the engine they replaced (Eigen AutoDiffScalar, one nested pass per
// variable building dK, dC, dM; kept verbatim in reference_engine.hpp) at every speed of the
// shipped studies on all three plugins: a regression check, which proves the two engines agree,
// not that either is right (test_shipped_closed_form.cpp holds the same points against the
// closed forms); a 64-link chain against its closed form; the engine's
// evaluations allocating nothing once a workspace is warm; and the lean scalar's own rules.
#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <new>
#include <string>
#include <vector>

#include "plugins/rotating_chain/closed_form.hpp"
#include "spinvar/analysis/equilibrium.hpp"
#include "spinvar/analysis/linearisation.hpp"
#include "spinvar/analysis/modal.hpp"
#include "spinvar/analysis/sensitivity.hpp"
#include "spinvar/analysis/tracking.hpp"
#include "spinvar/kernel/lean.hpp"
#include "spinvar/kernel/tangent.hpp"
#include "spinvar/model/plugin.hpp"
#include "spinvar/model/uncertainty.hpp"
#include "spinvar/study/study.hpp"
#include "spinvar/uncertainty/monte_carlo.hpp"
#include "support/malloc_counter.hpp"
#include "support/reference_engine.hpp"
#include "support/support.hpp"
using spinvar::test::bitwise;
using spinvar::test::five_point;
using spinvar_test::allocations;
using spinvar_test::counting;

using namespace spinvar;
namespace fs = std::filesystem;
namespace rc = spinvar::rotating_chain;

namespace {

const PluginRegistry& registry() {
  static const PluginRegistry reg({std::string(SPINVAR_BINARY_DIR) + "/plugins"});
  return reg;
}

// |a - b| against 1e-12 of the larger of |b| and `scale` (the size of the quantity's kind at
// that point, so that an entry that is zero up to rounding is judged against its neighbours).
// 1e-12 on the paper's models; the eight-link chain's highest modes sum eight times the terms
// in another order and differ by more than 1e-12, so it gets 1e-11 (measured up to 3.1e-12).
double tolerance = 1e-12;
bool same(double a, double b, double scale, double tol = tolerance) {
  return std::abs(a - b) <= tol * std::max(std::abs(b), scale);
}
bool same(std::complex<double> a, std::complex<double> b, double scale, double tol = tolerance) {
  return std::abs(a - b) <= tol * std::max(std::abs(b), scale);
}
bool same(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double floor = 0.0,
          double tol = tolerance) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  if (b.size() == 0) return true;
  const double scale = std::max(b.cwiseAbs().maxCoeff(), floor);
  for (Eigen::Index i = 0; i < a.size(); ++i)
    if (!same(a.data()[i], b.data()[i], scale, tol)) return false;
  return true;
}

struct Compared {
  std::size_t points = 0, modes = 0, sensitivities = 0;
};

// At every speed of `study`: the new engine's tangent, modes and sensitivities (to every
// toleranced variable of every case) against the reference engine's.
Compared compare_study(const std::string& name) {
  const Study study = spinvar::test::shipped_study(name);
  const Model model(registry().load(study.plugin), study.options);
  const std::vector<std::size_t> vars = spinvar::test::toleranced_variables(study);
  REQUIRE(!vars.empty());
  Workspace ws;
  reference::RefWorkspace rws;
  const std::vector<double>& p = study.parameters;
  const std::vector<Equilibrium> path = follow_equilibrium(model, ws, p, study.speeds);
  Compared n;
  for (std::size_t i = 0; i < study.speeds.size(); ++i) {
    const Equilibrium& eq = path[i];
    if (eq.status == Status::no_equilibrium) continue;
    const double speed = study.speeds[i];
    INFO(name << " at " << speed << " rad/s");
    // The tangent the equilibrium carries against the reference engine's at the same point.
    Tangent ref;
    reference::evaluate_tangent(model, rws, p, speed, eq.q, eq.multipliers, true, ref);
    CHECK(same(eq.tangent.F, ref.F));
    CHECK(same(eq.tangent.K, ref.K));
    CHECK(same(eq.tangent.C, ref.C));
    CHECK(same(eq.tangent.M, ref.M));
    CHECK(same(eq.tangent.Phi, ref.Phi));
    CHECK(same(eq.tangent.A, ref.A));
    Tangent quick, quick_ref;
    evaluate_tangent(model, ws, p, speed, eq.q, eq.multipliers, false, quick);
    reference::evaluate_tangent(model, rws, p, speed, eq.q, eq.multipliers, false, quick_ref);
    CHECK(same(quick.K, quick_ref.K));
    CHECK(same(quick.A, quick_ref.A));
    Eigen::MatrixXd Fb, Phib, Fb_ref, Phib_ref;
    evaluate_parameter_jacobian(model, ws, p, speed, eq.q, eq.multipliers, vars, Fb, Phib);
    reference::evaluate_parameter_jacobian(model, rws, p, speed, eq.q, eq.multipliers, vars, Fb_ref,
                                           Phib_ref);
    CHECK(same(Fb, Fb_ref));
    CHECK(same(Phib, Phib_ref));

    // Frequencies and damping ratios: the modes of the reference tangent.
    Equilibrium eq_ref = eq;
    eq_ref.tangent = ref;
    const Linearisation lin = linearise(eq), lin_ref = linearise(eq_ref);
    const ModalResult modal = modal_analysis(lin), modal_ref = modal_analysis(lin_ref);
    REQUIRE(modal.status == modal_ref.status);
    REQUIRE(modal.modes.size() == modal_ref.modes.size());
    for (std::size_t j = 0; j < modal.modes.size(); ++j) {
      const Mode &a = modal.modes[j], &b = modal_ref.modes[j];
      CHECK(a.status == b.status);
      const double w = std::abs(b.eigenvalue);
      CHECK(same(a.eigenvalue, b.eigenvalue, w));
      CHECK(same(a.frequency, b.frequency, w));
      CHECK(same(a.natural_frequency, b.natural_frequency, w));
      CHECK(same(a.damping_ratio, b.damping_ratio, 1.0));
      ++n.modes;
    }
    if (modal.status != Status::ok) continue;
    // Sensitivities: the new contracted pass against the reference's full dK, dC, dM, each on
    // the same modes.
    const Sensitivity s = sensitivities(model, ws, p, speed, eq, lin, modal, vars);
    const Sensitivity r = reference::sensitivities(model, rws, p, speed, eq, lin, modal, vars);
    REQUIRE(s.status == r.status);
    if (r.dlambda.size() == 0) continue;
    CHECK(same(s.dq, r.dq));
    for (Eigen::Index k = 0; k < r.dlambda.cols(); ++k) {
      // The scale of variable k's column (its unit), over the modes.
      // dfrequency, dnatural and ddamping are linear in dlambda with coefficients of size 1
      // (1 / |lambda| for ddamping): their scale is that of dlambda, which one that cancels
      // (dnatural to a damper is zero in exact arithmetic) is judged against.
      const double sl = r.dlambda.col(k).cwiseAbs().maxCoeff();
      for (Eigen::Index j = 0; j < r.dlambda.rows(); ++j) {
        INFO("mode " << j << " variable " << vars[static_cast<std::size_t>(k)] << ": dlambda "
                     << s.dlambda(j, k) << " against " << r.dlambda(j, k) << ", relative "
                     << std::abs(s.dlambda(j, k) - r.dlambda(j, k)) / sl << ", condition "
                     << modal.modes[static_cast<std::size_t>(j)].condition);
        const double a = std::abs(modal.modes[static_cast<std::size_t>(j)].eigenvalue);
        CHECK(same(s.dlambda(j, k), r.dlambda(j, k), sl));
        CHECK(same(s.dfrequency(j, k), r.dfrequency(j, k), sl));
        CHECK(same(s.dnatural(j, k), r.dnatural(j, k), sl));
        CHECK(same(s.ddamping(j, k), r.ddamping(j, k), a > 0 ? sl / a : sl));
        ++n.sensitivities;
      }
    }
    // The full second derivatives kept for other callers, against the reference's.
    if (i % 10 == 0) {
      const std::size_t var = vars.back();
      Tangent d, d_ref;
      evaluate_tangent_derivative(model, ws, p, speed, eq.q, eq.multipliers, s.dq.col(0),
                                  Eigen::VectorXd::Zero(eq.multipliers.size()), var, d);
      reference::evaluate_tangent_derivative(
          model, rws, p, speed, eq.q, eq.multipliers, s.dq.col(0),
          Eigen::VectorXd::Zero(eq.multipliers.size()), var, d_ref);
      INFO("dC " << d.C << "\nagainst\n" << d_ref.C);
      // One pass makes all three: an all-rounding dC (a governor's damper does not move) is
      // judged at the scale of the pass.
      const double pass = std::max({d_ref.K.cwiseAbs().maxCoeff(), d_ref.C.cwiseAbs().maxCoeff(),
                                    d_ref.M.cwiseAbs().maxCoeff()});
      CHECK(same(d.F, d_ref.F));
      CHECK(same(d.K, d_ref.K, pass));
      CHECK(same(d.C, d_ref.C, pass));
      CHECK(same(d.M, d_ref.M, pass));
      CHECK(same(d.A, d_ref.A));
    }
    ++n.points;
  }
  return n;
}

}  // namespace

TEST_CASE(
    "engine, regression: tangents, modes and sensitivities equal the replaced engine's to 1e-12",
    "[engine]") {
  const std::map<std::string, std::size_t> studies{
      {"double_pendulum_paper", 150}, {"governor_spring", 100}, {"governor_damping", 100},
      {"governor_mass", 100},         {"governor_length", 100}, {"governor_asymmetric", 50},
      {"rotating_chain", 30}};
  for (const auto& [name, at_least] : studies) {
    tolerance = name == "rotating_chain" ? 1e-11 : 1e-12;
    const Compared n = compare_study(name);
    INFO(name << ": " << n.points << " points, " << n.modes << " modes, " << n.sensitivities
              << " sensitivities");
    CHECK(n.points >= at_least);
    CHECK(n.sensitivities >= n.points);
  }
}

TEST_CASE("engine: a 64-link chain at one speed against its closed form", "[engine]") {
  constexpr int links = 64;
  const Model model(registry().load("rotating_chain"), {{"links", links}, {"pin_springs", 0}});
  REQUIRE(model.coordinates() == static_cast<std::size_t>(links));
  std::vector<double> p = model.parameters().nominal();
  const auto& ps = model.parameters();
  rc::Params cp = rc::uniform(links, 0.0, 0.0);
  for (int i = 1; i <= links; ++i) {
    const std::string k = std::to_string(i);
    // Slightly uneven links, so that no symmetry hides an indexing slip.
    p[ps.index("mass_" + k)] = cp.mass[static_cast<std::size_t>(i - 1)] =
        0.2 + 0.02 * std::sin(0.7 * i);
    p[ps.index("length_" + k)] = cp.length[static_cast<std::size_t>(i - 1)] =
        0.05 + 0.005 * std::cos(1.1 * i);
  }
  const double wc = rc::critical_speed(cp);
  const double speed = 0.7 * wc;  // below the first critical speed: the vertical pose
  Workspace ws;
  const Equilibrium eq = equilibrium_at(model, ws, p, speed, {}, wc / 10);
  REQUIRE(eq.status == Status::ok);
  const rc::Point ref = rc::solve(cp, speed);
  REQUIRE(ref.stable);
  const Linearisation lin = linearise(eq);
  const ModalResult modal = modal_analysis(lin);
  REQUIRE(modal.status == Status::ok);
  REQUIRE(modal.modes.size() == static_cast<std::size_t>(links));
  for (std::size_t k = 0; k < 5; ++k) {
    INFO("mode " << k + 1);
    const double f = ref.frequency(static_cast<Eigen::Index>(k));
    CHECK(std::abs(modal.modes[k].frequency - f) < 1e-7 * f);
  }
  // The first mode's sensitivities to the first and last link's length and mass.
  const std::vector<std::size_t> vars{ps.index("length_1"), ps.index("mass_1"),
                                      ps.index("length_64"), ps.index("mass_64")};
  const Sensitivity s = sensitivities(model, ws, p, speed, eq, lin, modal, vars);
  REQUIRE(s.status == Status::ok);
  // Each scaled by its parameter, relative; one that hardly moves the mode is judged at 1e-4 of
  // its frequency.
  const double f1 = ref.frequency(0);
  const std::vector<double> refs{ref.dfrequency.length(0, 0), ref.dfrequency.mass(0, 0),
                                 ref.dfrequency.length(0, links - 1),
                                 ref.dfrequency.mass(0, links - 1)};
  double worst = 0;
  for (std::size_t v = 0; v < vars.size(); ++v) {
    INFO(ps[vars[v]].name << ": " << s.dfrequency(0, static_cast<Eigen::Index>(v)) << " against "
                          << refs[v]);
    const double e = spinvar::test::scaled_error(s.dfrequency(0, static_cast<Eigen::Index>(v)),
                                                 refs[v], p[vars[v]], 1e-4 * f1);
    worst = std::max(worst, e);
    CHECK(e <= 1e-7);
  }
  WARN("64 links: sensitivities against the closed form, scaled error " << worst);
}

#if SPINVAR_COUNT_ALLOCATIONS
TEST_CASE("engine: a warm workspace evaluates without allocating, both plugins", "[engine]") {
  for (const char* plugin : {"double_pendulum", "governor"}) {
    INFO(plugin);
    const Model model(registry().load(plugin));
    const std::vector<double> p = model.parameters().nominal();
    std::vector<std::size_t> vars;
    for (std::size_t i = 0; i < std::min<std::size_t>(p.size(), 6); ++i) vars.push_back(i);
    Workspace ws;
    const Equilibrium eq = equilibrium_at(model, ws, p, 2.0);
    REQUIRE(eq.status == Status::ok);
    const Linearisation lin = linearise(eq);
    const ModalResult modal = modal_analysis(lin);
    REQUIRE(modal.status == Status::ok);
    const auto nm = static_cast<Eigen::Index>(modal.modes.size());
    Eigen::VectorXcd eigenvalues(nm);
    Eigen::MatrixXcd right(eq.q.size(), nm), left(eq.q.size(), nm);
    for (Eigen::Index j = 0; j < nm; ++j) {
      eigenvalues(j) = modal.modes[static_cast<std::size_t>(j)].eigenvalue;
      right.col(j) = eq.reduction.R * modal.modes[static_cast<std::size_t>(j)].right;
      left.col(j) = eq.reduction.R * modal.modes[static_cast<std::size_t>(j)].left;
    }
    const Eigen::MatrixXd dq =
        Eigen::MatrixXd::Ones(eq.q.size(), static_cast<Eigen::Index>(vars.size()));
    const Eigen::MatrixXd dl =
        Eigen::MatrixXd::Ones(eq.multipliers.size(), static_cast<Eigen::Index>(vars.size()));
    Tangent t;
    Eigen::VectorXd F, Phi;
    Eigen::MatrixXd Fb, Phib;
    ContractedDerivative cd;
    long counts[2][5] = {};
    for (int round = 0; round < 2; ++round) {   // the first warms the workspace up
      const double speed = 2.0 + 0.01 * round;  // another point, the same sizes
      auto count = [&](int k, auto&& f) {
        allocations = 0;
        counting = true;
        f();
        counting = false;
        counts[round][k] = allocations;
      };
      count(0, [&] { evaluate_residual(model, ws, p, speed, eq.q, eq.multipliers, F); });
      count(1, [&] { evaluate_constraints(model, ws, p, eq.q, Phi); });
      count(2, [&] { evaluate_tangent(model, ws, p, speed, eq.q, eq.multipliers, true, t); });
      count(3, [&] {
        evaluate_parameter_jacobian(model, ws, p, speed, eq.q, eq.multipliers, vars, Fb, Phib);
      });
      count(4, [&] {
        evaluate_contracted_derivative(model, ws, p, speed, eq.q, eq.multipliers, eigenvalues,
                                       right, left, lin.damped, dq, dl, vars, cd);
      });
    }
    for (int k = 0; k < 5; ++k) {
      INFO("evaluation " << k << ", cold " << counts[0][k]);
      CHECK(counts[1][k] == 0);
    }
    // The counter does see allocations: a cold workspace allocates.
    Workspace cold;
    allocations = 0;
    counting = true;
    evaluate_tangent(model, cold, p, 2.0, eq.q, eq.multipliers, true, t);
    counting = false;
    CHECK(allocations > 0);
  }
}
#endif

#if SPINVAR_COUNT_ALLOCATIONS
// A Monte Carlo sample, at every speed of a paper study, allocates nothing once its
// workspace is warm, and gives what a fresh workspace gives, bit for bit.
TEST_CASE("engine: a warm workspace evaluates Monte Carlo samples without allocating", "[engine]") {
  for (const char* name : {"double_pendulum_paper", "governor_spring", "governor_damping"}) {
    INFO(name);
    const Study study = spinvar::test::shipped_study(name);
    const Model model(registry().load(study.plugin), study.options);
    REQUIRE(!study.cases.empty());
    const ToleranceCase& c = study.cases.front();
    const Eigen::MatrixXd L = correlation_factor(c);
    const std::vector<int> modes{0};
    const std::size_t points = study.speeds.size();
    Workspace ws;
    const EquilibriumOptions options;  // made here: its branch steps are a vector
    std::vector<double> v;
    long allocated = 0, rejected = 0;
    std::size_t compared = 0;
    for (std::uint64_t s = 0; s < 8; ++s) {
      draw_sample(study.parameters, c, L, 11, s, v);
      std::vector<double> f(points, std::nan("")), z(points, std::nan(""));
      allocations = 0;
      // The first three warm the workspace up: the branch search's equilibria take their turns
      // in the continuation's two.
      counting = s >= 3;
      const bool ok = evaluate_sample(model, ws, v, study.speeds, modes, options, f, z);
      counting = false;
      allocated += allocations;
      if (!ok) ++rejected;
      // A fresh workspace, the same numbers.
      Workspace fresh;
      std::vector<double> f0(points, std::nan("")), z0(points, std::nan(""));
      evaluate_sample(model, fresh, v, study.speeds, modes, options, f0, z0);
      for (std::size_t j = 0; j < points; ++j) {
        INFO("sample " << s << " speed " << study.speeds[j]);
        CHECK(std::memcmp(&f[j], &f0[j], sizeof(double)) == 0);
        CHECK(std::memcmp(&z[j], &z0[j], sizeof(double)) == 0);
        compared += std::isfinite(f[j]) ? 1 : 0;
      }
    }
    CHECK(rejected == 0);
    CHECK(compared > 0);
    CHECK(allocated == 0);
    // The counter does see a cold workspace's allocations.
    Workspace cold;
    std::vector<double> f(points), z(points);
    allocations = 0;
    counting = true;
    evaluate_sample(model, cold, v, study.speeds, modes, options, f, z);
    counting = false;
    CHECK(allocations > 0);
  }
}
#endif

TEST_CASE("engine: the lean scalar's derivatives against closed forms", "[engine]") {
  // f(x, y) = sin(x) y / sqrt(x^2 + y) + exp(x y) - log(y) - cos(x / y), first and mixed second
  // derivatives by hand.
  const double x = 0.7, y = 1.9;
  using H2 = Lean<Lean<double, 1>, 1>;
  H2 X(x), Y(y);
  X.d[0].v = 1.0;  // outer lane along x
  Y.v.d[0] = 1.0;  // inner lane along y
  const H2 f = sin(X) * Y / sqrt(X * X + Y) + exp(X * Y) - log(Y) - cos(X / Y);
  const double r = x * x + y, sr = std::sqrt(r);
  const double value = std::sin(x) * y / sr + std::exp(x * y) - std::log(y) - std::cos(x / y);
  // df/dx, df/dy and d2f/dxdy
  const double fx = std::cos(x) * y / sr - std::sin(x) * y * x / (r * sr) + y * std::exp(x * y) +
                    std::sin(x / y) / y;
  const double fy = std::sin(x) / sr - 0.5 * std::sin(x) * y / (r * sr) + x * std::exp(x * y) -
                    1.0 / y - std::sin(x / y) * x / (y * y);
  const double fxy = std::cos(x) / sr - 0.5 * std::cos(x) * y / (r * sr) -
                     std::sin(x) * x / (r * sr) + 1.5 * std::sin(x) * y * x / (r * r * sr) +
                     std::exp(x * y) * (1.0 + x * y) - std::sin(x / y) / (y * y) -
                     std::cos(x / y) * x / (y * y * y);
  CHECK(f.v.v == Approx(value).epsilon(1e-14));
  CHECK(f.d[0].v == Approx(fx).epsilon(1e-13));
  CHECK(f.v.d[0] == Approx(fy).epsilon(1e-13));
  CHECK(f.d[0].d[0] == Approx(fxy).epsilon(1e-12));
  // Mixed with doubles on either side, and the compound operators.
  Lean<double, 2> a(3.0, 0, 1.0), b(2.0, 1, 1.0);
  Lean<double, 2> c = 2.0 - a / b * 4.0 + 1.0 / b;
  c -= a;
  c *= b;
  c /= a;
  // c = ((2 - 4 a / b + 1 / b) - a) b / a
  const double cv = ((2.0 - 4.0 * 3.0 / 2.0 + 0.5) - 3.0) * 2.0 / 3.0;
  const double ca = (-4.0 / 2.0 - 1.0) * 2.0 / 3.0 - ((2.0 - 6.0 + 0.5) - 3.0) * 2.0 / 9.0;
  const double cb = (2.0 - 3.0 + 0.0 * 1.0) / 3.0;  // d/db of (2b - 4a + 1 - a b) / a
  CHECK(c.v == Approx(cv).epsilon(1e-15));
  CHECK(c.d[0] == Approx(ca).epsilon(1e-15));
  CHECK(c.d[1] == Approx(cb).epsilon(1e-15));
}

TEST_CASE("engine: contracted sensitivities against central differences of the whole pipeline",
          "[engine]") {
  // The governor (closed loops: the reduction's derivative enters), symmetric and with one
  // heavier ball, and the damped rotating chain (gyroscopic-free, damped, open tree), each
  // against central differences of equilibrium, linearisation and modes in every parameter.
  struct Case {
    std::string plugin;
    OptionValues options;
    double speed;
    double heavier;  // factor on the first parameter named ball_mass_1, if any
  };
  // (Away from critical damping, where the eigenvalue's second derivative would swamp the
  // differences.)
  const std::vector<Case> cases{{"governor", {}, 25.0, 1.0},
                                {"governor", {}, 20.0, 1.3},
                                {"rotating_chain", {{"links", 3}, {"pin_springs", 1}}, 3.0, 1.0}};
  double worst = 0;
  for (const Case& c : cases) {
    const Model model(registry().load(c.plugin), c.options);
    std::vector<double> p = model.parameters().nominal();
    if (c.heavier != 1.0) p[model.parameters().index("ball_mass_1")] *= c.heavier;
    if (c.plugin == "rotating_chain")
      for (int i = 1; i <= 3; ++i)
        p[model.parameters().index("pin_damping_" + std::to_string(i))] = 0.05 * i;
    INFO(c.plugin << " at " << c.speed << " rad/s, heavier " << c.heavier);
    Workspace ws;
    const Equilibrium eq = equilibrium_at(model, ws, p, c.speed);
    REQUIRE(eq.status == Status::ok);
    const Linearisation lin = linearise(eq);
    const ModalResult modal = modal_analysis(lin);
    REQUIRE(modal.status == Status::ok);
    std::vector<std::size_t> vars(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) vars[i] = i;
    const Sensitivity s = sensitivities(model, ws, p, c.speed, eq, lin, modal, vars);
    REQUIRE(s.status == Status::ok);
    const double top = std::abs(modal.modes.back().eigenvalue);
    for (std::size_t k = 0; k < vars.size(); ++k) {
      const double pk = p[k] != 0.0 ? p[k] : 1.0;
      // Every eigenvalue as a function of p_k alone.
      auto eigenvalues = [&](double x) {
        std::vector<double> q = p;
        q[k] = x;
        const Equilibrium e =
            solve_equilibrium(model, ws, q, c.speed, eq.q, {}, nullptr, &eq.multipliers);
        REQUIRE(e.status == Status::ok);
        const ModalResult mr = modal_analysis(linearise(e));
        REQUIRE(mr.modes.size() == modal.modes.size());
        Eigen::VectorXcd v(static_cast<Eigen::Index>(mr.modes.size()));
        for (std::size_t j = 0; j < mr.modes.size(); ++j)
          v(static_cast<Eigen::Index>(j)) = mr.modes[j].eigenvalue;
        return v;
      };
      const Eigen::VectorXcd fd = five_point(eigenvalues, p[k], 1e-3 * pk);
      for (std::size_t j = 0; j < modal.modes.size(); ++j) {
        INFO("parameter " << model.parameters()[k].name << " mode " << j);
        const auto jj = static_cast<Eigen::Index>(j);
        const std::complex<double> ad = s.dlambda(jj, static_cast<Eigen::Index>(k));
        // Scaled by the parameter; one that hardly moves this mode is judged at the size of
        // the point's eigenvalues.
        const double e = spinvar::test::scaled_error(ad, fd(jj), pk, 1e-6 * top);
        worst = std::max(worst, e);
        CHECK(e <= 2e-7);  // measured 2.6e-8
      }
    }
  }
  WARN("scaled error against the differences: " << worst);
}

#if SPINVAR_COUNT_ALLOCATIONS
// A sweep's point (the equilibrium from the previous speed's, the linearisation, the
// modes, the sensitivities to every design variable), into the results of the last point, allocates
// nothing once the workspace and those results have held every point of the sweep; and gives
// what the returning functions give on a fresh workspace, bit for bit. Three sweeps warm up:
// where the branch search runs (the double pendulum's bifurcation) its equilibria and the
// result take their turns, as in a Monte Carlo sample.
TEST_CASE("engine: a warm workspace evaluates a sweep's points without allocating", "[engine]") {
  for (const char* name : {"double_pendulum_paper", "governor_spring"}) {
    INFO(name);
    const Study study = spinvar::test::shipped_study(name);
    const Model model(registry().load(study.plugin), study.options);
    const std::vector<double>& p = study.parameters;
    const std::vector<std::size_t> vars = model.parameters().design_variables();
    const EquilibriumOptions options;
    Workspace path_ws;
    const std::vector<Equilibrium> path =
        follow_equilibrium(model, path_ws, p, study.speeds, options);
    Workspace ws;
    Equilibrium eq;
    Linearisation lin;
    Eigen::MatrixXd work;
    ModalResult modal;
    Sensitivity sens;
    constexpr int kRounds = 4;
    long allocated[kRounds] = {};
    std::size_t compared = 0;
    for (int round = 0; round < kRounds; ++round) {
      for (std::size_t i = 1; i < study.speeds.size(); ++i) {
        const Equilibrium& previous = path[i - 1];
        const double speed = study.speeds[i];
        allocations = 0;
        counting = true;
        solve_equilibrium(model, ws, p, speed, previous.q, options, &previous.tangent,
                          &previous.multipliers, eq);
        linearise(eq, lin, work);
        modal_analysis(lin, ModalDetail::full, ws.modal, modal);
        lin.spectrum.reset();  // the next solve's stability check writes into it
        sensitivities(model, ws, p, speed, eq, lin, modal, vars, sens);
        counting = false;
        allocated[round] += allocations;
        if (round + 1 < kRounds) continue;
        // The returning functions on a fresh workspace.
        Workspace fresh;
        const Equilibrium e0 = solve_equilibrium(model, fresh, p, speed, previous.q, options,
                                                 &previous.tangent, &previous.multipliers);
        const Linearisation l0 = linearise(e0);
        const ModalResult m0 = modal_analysis(l0);
        const Sensitivity s0 = sensitivities(model, fresh, p, speed, e0, l0, m0, vars);
        INFO("speed " << speed);
        CHECK(eq.status == e0.status);
        CHECK(bitwise(eq.q, e0.q));
        CHECK(bitwise(lin.K, l0.K));
        REQUIRE(modal.modes.size() == m0.modes.size());
        for (std::size_t j = 0; j < m0.modes.size(); ++j) {
          CHECK(std::memcmp(&modal.modes[j].eigenvalue, &m0.modes[j].eigenvalue,
                            sizeof(std::complex<double>)) == 0);
          CHECK(bitwise(modal.modes[j].right, m0.modes[j].right));
        }
        CHECK(sens.status == s0.status);
        CHECK(bitwise(sens.dlambda, s0.dlambda));
        CHECK(bitwise(sens.dpartner, s0.dpartner));
        CHECK(bitwise(sens.dfrequency, s0.dfrequency));
        CHECK(bitwise(sens.dnatural, s0.dnatural));
        CHECK(bitwise(sens.ddamping, s0.ddamping));
        CHECK(bitwise(sens.dq, s0.dq));
        compared += s0.status == Status::ok ? 1 : 0;
      }
    }
    INFO("the sweeps that warmed up allocated " << allocated[0] << ", " << allocated[1] << ", "
                                                << allocated[2]);
    CHECK(allocated[0] > 0);  // the counter sees the first sweep's sizing
    CHECK(allocated[kRounds - 1] == 0);
    CHECK(compared > study.speeds.size() / 2);
  }
}
#endif
