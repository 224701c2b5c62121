// The peak_std_speed constraint of the design studies, evaluated through evaluate_design on the
// governor, against a fine search of the closed form's first-order std over speed: the peak's
// speed, the constraint's scaled value and verdict for a band around the peak and one clear of
// it, at the model's stiffness and at a changed one (the peak moves with the design).
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "plugins/governor/closed_form.hpp"
#include "spinvar/design/design_evaluation.hpp"
#include "spinvar/design/problem.hpp"
#include "support/governor_rule.hpp"
#include "support/support.hpp"

namespace spinvar::test {
namespace {

namespace gv = spinvar::governor;

// The tolerances of the test: 1.5 % relative (T = 3 sigma, normal) on k and c, so that first
// order is trusted on the whole grid (at 3 % critical damping is within 3 sigma at the peak).
constexpr double kRelative = 0.015;
const char* const kToleranced[] = {"k", "c"};

gv::Params closed_form_params(const Model& model, const std::vector<double>& p) {
  gv::Params cp;
  for (int b = 0; b < gv::kParams; ++b)
    cp[b] = p[model.parameters().index(std::string(gv::kParamNames[b]))];
  return cp;
}

// First-order stds of the closed form (governor_rule.hpp), the tolerances relative to the
// values in `cp`: sqrt(sum (d omega / d b_i sigma_i)^2), sigma_i = T_i / 3.
struct Spread {
  double std = 0, frequency = 0;
};
GovernorSpread closed_form_spread(const gv::Params& cp, double speed) {
  const gv::Point pt = gv::solve(cp, speed);
  std::vector<std::pair<int, double>> sigmas;
  for (int b : {gv::kK, gv::kC}) sigmas.push_back({b, kRelative * std::fabs(cp[b]) / 3.0});
  return governor_spread(pt, sigmas);
}
Spread closed_form_std(const gv::Params& cp, double speed) {
  const GovernorSpread s = closed_form_spread(cp, speed);
  return {s.frequency_std, s.frequency};
}

// The speed of the largest closed-form std on [lo, hi]: a 0.02 rad/s scan, then golden section
// between the neighbours of the largest, to 1e-9 rad/s.
double closed_form_peak(const gv::Params& cp, double lo, double hi) {
  double best = -1, at = lo;
  for (double w = lo; w <= hi + 1e-12; w += 0.02) {
    const double s = closed_form_std(cp, w).std;
    REQUIRE(std::isfinite(s));
    if (s > best) best = s, at = w;
  }
  double a = std::max(lo, at - 0.02), b = std::min(hi, at + 0.02);
  const double r = (std::sqrt(5.0) - 1) / 2;
  double x1 = b - r * (b - a), x2 = a + r * (b - a);
  double f1 = closed_form_std(cp, x1).std, f2 = closed_form_std(cp, x2).std;
  while (b - a > 1e-9) {
    if (f1 > f2) {
      b = x2, x2 = x1, f2 = f1;
      x1 = b - r * (b - a), f1 = closed_form_std(cp, x1).std;
    } else {
      a = x1, x1 = x2, f1 = f2;
      x2 = a + r * (b - a), f2 = closed_form_std(cp, x2).std;
    }
  }
  return 0.5 * (a + b);
}

// A problem moving k, with the peak_std_speed constraint on mode 1 over 4-30 rad/s (a 1 rad/s
// grid, so the refinement between grid points is what puts the peak where it is) outside
// [band_lo, band_hi] by `margin`.
DesignProblem peak_problem(const Model& model, double band_lo, double band_hi, double margin) {
  const ParameterSet& ps = model.parameters();
  DesignProblem pr;
  pr.kind = DesignKind::optimise;
  pr.parameters = ps.nominal();
  for (const char* n : kToleranced) {
    Tolerance t;
    t.parameter = ps.index(n);
    t.relative = kRelative;
    t.half_width = kRelative * pr.parameters[t.parameter];
    pr.tolerances.tolerances.push_back(t);
  }
  pr.variables.push_back({ps.index("k"), 500.0, 2000.0, 1.0, 0});
  pr.objective.kind = ObjectiveKind::change;
  ConstraintSpec c;
  c.quantity = QuantityKind::peak_std_speed;
  c.mode = 0;
  for (int i = 0; i <= 26; ++i) c.search.push_back(4.0 + i);
  c.band_lo = band_lo;
  c.band_hi = band_hi;
  c.margin = margin;
  pr.constraints.push_back(c);
  pr.continuation_step = 1.0;
  return pr;
}

}  // namespace

TEST_CASE("peak_std_speed: evaluate_design finds the closed form's peak and judges the band",
          "[peak_speed]") {
  const Model& model = governor_model();
  Workspace ws;
  for (double k : {1000.0, 1500.0}) {
    std::vector<double> p = model.parameters().nominal();
    p[model.parameters().index("k")] = k;
    const gv::Params cp = closed_form_params(model, p);
    const double peak = closed_form_peak(cp, 4.0, 30.0);
    INFO("k " << k << ": closed-form peak at " << peak << " rad/s");
    REQUIRE(peak > 5.0);
    REQUIRE(peak < 29.0);
    // The allowed error in the speed: where the closed form's std has dropped by 1e-12 relative
    // (about the agreement of the two stds), from its curvature at the peak, plus Brent's own
    // tolerance (half the digits of a double, relative).
    const double h = 1e-3, s0 = closed_form_std(cp, peak).std;
    const double curv =
        (closed_form_std(cp, peak + h).std - 2 * s0 + closed_form_std(cp, peak - h).std) / (h * h);
    REQUIRE(curv < 0);
    const double speed_tol = std::sqrt(2 * 1e-12 * s0 / -curv) + 4e-8 * peak;
    // The rule's largest excess over the grid, what the validity row carries.
    double max_excess = 0;
    for (int i = 0; i <= 26; ++i)
      max_excess = std::max(max_excess, closed_form_spread(cp, 4.0 + i).excess);
    REQUIRE(max_excess < 1.0);  // first order trusted on the whole grid: status ok

    struct Band {
      double lo, hi, margin;
      bool satisfied;
    };
    // A band around the peak (violated), and one well above it (satisfied).
    for (const Band& b :
         {Band{peak - 1.0, peak + 0.5, 0.5, false}, Band{peak + 2.0, peak + 4.0, 1.0, true}}) {
      INFO("band [" << b.lo << ", " << b.hi << "] margin " << b.margin);
      const DesignProblem pr = peak_problem(model, b.lo, b.hi, b.margin);
      const DesignEvaluation ev = evaluate_design(model, ws, pr, std::vector<double>{k});
      INFO(ev.reason);
      REQUIRE(ev.status == Status::ok);
      REQUIRE(ev.analysed);
      REQUIRE(ev.constraints.size() == 1);
      const ConstraintValue& cv = ev.constraints[0];
      CHECK(cv.quantity == QuantityKind::peak_std_speed);
      CHECK(std::abs(cv.speed - peak) <= speed_tol);
      CHECK(cv.value == cv.speed);
      REQUIRE(cv.min);
      REQUIRE(cv.max);
      CHECK(*cv.min == b.lo - b.margin);
      CHECK(*cv.max == b.hi + b.margin);
      // How far inside the forbidden interval, over its half width: from the closed-form peak.
      const double lo = b.lo - b.margin, hi = b.hi + b.margin;
      const double inside = std::min(peak - lo, hi - peak) / (0.5 * (hi - lo));
      REQUIRE(cv.scaled.size() == 1);
      CHECK(std::abs(cv.scaled[0] - inside) <= 2 * speed_tol / (hi - lo));
      CHECK(cv.satisfied == b.satisfied);
      CHECK(ev.feasible == b.satisfied);
      REQUIRE(ev.validity.size() == 1);
      CHECK(std::abs(ev.validity[0] - (max_excess - 1.0)) <= 1e-9 * max_excess);
    }
  }
}

}  // namespace spinvar::test
