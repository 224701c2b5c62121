#include "spinvar/analysis/tracking.hpp"

#include <algorithm>
#include <cmath>

#include "spinvar/common/contract.hpp"

namespace spinvar {

TrackedPath::TrackedPath(const Model& model, Workspace& ws, std::span<const double> params,
                         const EquilibriumOptions& opt, ModalDetail detail, TrackedPathState* state)
    : model_(model),
      ws_(ws),
      opt_(opt),
      detail_(detail),
      own_(state ? nullptr : std::make_unique<TrackedPathState>()),
      s_(state ? *state : *own_),
      cont_(model, ws, params, opt, &s_.continuation) {
  s_.no_search = opt;  // reuses the state's buffers
  s_.no_search.branch_steps.clear();
}

namespace {

// The last accepted point with a modal result, which the next point's modes are tracked from.
const ModalResult* reference_of(bool have, bool current, const TrackedPathState& s) {
  if (!have) return nullptr;
  return current ? &s.modal : &s.reference;
}

}  // namespace

bool TrackedPath::try_step(double speed, bool last_chance, bool& ambiguous) {
  ++trials_;
  // From a stable point, a step that loses stability is refused whatever the branch search would
  // find, so the search is left out until the step is the smallest: it then runs once.
  const bool from_stable = cont_.accepted() > 0 && cont_.last().status == Status::ok;
  // The trial's linearisation lets go of the spectrum it shares with the equilibrium about to be
  // overwritten, which then reuses it instead of allocating another.
  s_.trial_lin.spectrum.reset();
  const Equilibrium& e = cont_.trial(speed, from_stable && !last_chance ? &s_.no_search : nullptr);
  linearise(e, s_.trial_lin, s_.work);
  modal_analysis(s_.trial_lin, detail_, ws_.modal, s_.trial_modal);
  double margin = 1.0;
  const ModalResult* ref = reference_of(have_reference_, reference_is_current_, s_);
  if (s_.trial_modal.status == Status::ok && ref && !ref->modes.empty())
    margin = track_modes(*ref, s_.trial_modal, ws_.modal);
  ambiguous = !lost_ && margin < opt_.mac_margin;  // once lost, refining cannot help
  // Only a stable point predicts the next (Continuation::trial starts from the plugin's
  // coordinates otherwise), so only a step from one can be refined.
  if (!from_stable) return false;
  const Equilibrium& a = cont_.last();
  if (e.status != a.status || e.switched_branch) return true;
  if (e.status == Status::ok && (e.q - a.q).lpNorm<Eigen::Infinity>() > opt_.max_coordinate_move)
    return true;
  return ambiguous;
}

void TrackedPath::accept() {
  cont_.accept();
  std::swap(s_.lin, s_.trial_lin);
  if (s_.trial_modal.status == Status::ok) {
    std::swap(s_.modal, s_.trial_modal);
    have_reference_ = reference_is_current_ = true;
    return;
  }
  // Tracking goes on from the last point with a modal result: keep it out of the trial's way.
  if (reference_is_current_) std::swap(s_.reference, s_.modal);
  std::swap(s_.modal, s_.trial_modal);
  reference_is_current_ = false;
}

void TrackedPath::advance(double speed) {
  SPINVAR_THROW_UNLESS(std::isfinite(speed) && speed >= 0, "a finite speed >= 0");
  if (cont_.accepted() == 0 && speed > 0) advance(0.0);  // from rest
  SPINVAR_THROW_UNLESS(cont_.accepted() == 0 || speed >= cont_.last_speed(),
                       "speeds in increasing order");
  if (cont_.accepted() > 0 && speed == cont_.last_speed()) return;
  if (cont_.accepted() == 0) {
    bool ambiguous = false;
    try_step(speed, true, ambiguous);
    accept();
    return;
  }
  // Steps carry over from one asked speed to the next: halved where refused, doubled after.
  while (cont_.last_speed() < speed) {
    const double from = cont_.last_speed();
    const double rest = speed - from;
    // The smallest step: min_speed_step, or twice the spacing of doubles at `from` where that is
    // coarser (at 1e15 rad/s and above a step of 1e-2 rad/s would not move from `from`, and the
    // path would stall there for ever).
    const double spacing = std::nextafter(from, HUGE_VAL) - from;
    const double smallest = std::min(std::max(opt_.min_speed_step, 2.0 * spacing), rest);
    double h = step_ > 0 ? std::min(step_, rest) : rest;
    // No sliver of a last step: within a step's tenth of the speed, go all the way.
    if (rest - h < 0.1 * h) h = rest;
    for (;;) {
      const double to = h == rest ? speed : from + h;
      bool ambiguous = false;
      const bool last_chance = h <= smallest;
      const bool refused = try_step(to, last_chance, ambiguous);
      if (refused && !last_chance) {
        h = std::max(0.5 * h, smallest);
        continue;
      }
      if (ambiguous) lost_ = true;
      accept();
      step_ = refused ? h : 2.0 * h;
      break;
    }
  }
}

Equilibrium equilibrium_at(const Model& model, Workspace& ws, std::span<const double> p,
                           double speed, const EquilibriumOptions& opt, double step) {
  SPINVAR_THROW_UNLESS(step > 0, "a continuation step > 0");
  const auto steps = static_cast<int>(std::clamp(std::ceil(speed / step) + 1.0, 2.0, 2001.0));
  TrackedPath path(model, ws, p, opt, ModalDetail::frequencies);
  for (int i = 0; i < steps; ++i)
    path.advance(i + 1 == steps ? speed : speed * (static_cast<double>(i) / (steps - 1)));
  return path.equilibrium();
}

}  // namespace spinvar
