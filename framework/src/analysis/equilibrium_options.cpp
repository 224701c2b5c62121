#include "spinvar/analysis/equilibrium_options.hpp"

#include <string>
#include <string_view>

#include "spinvar/common/contract.hpp"

namespace spinvar {

void EquilibriumOptions::validate() const {
  constexpr std::string_view o = "EquilibriumOptions";
  detail::check_option(max_iterations >= 1, o, "max_iterations", max_iterations, "must be >= 1");
  detail::check_option(step_tolerance > 0.0, o, "step_tolerance", step_tolerance, "must be > 0");
  detail::check_option(residual_tolerance > 0.0, o, "residual_tolerance", residual_tolerance,
                       "must be > 0");
  detail::check_option(max_step > 0.0, o, "max_step", max_step, "must be > 0");
  detail::check_option(stability_tolerance >= 0.0, o, "stability_tolerance", stability_tolerance,
                       "must be >= 0");
  for (std::size_t i = 0; i < branch_steps.size(); ++i)
    detail::check_option(branch_steps[i] > 0.0, o, "branch_steps[" + std::to_string(i) + "]",
                         branch_steps[i], "must be > 0");
  detail::check_option(min_step_fraction > 0.0 && min_step_fraction <= 1.0, o, "min_step_fraction",
                       min_step_fraction, "must be in (0, 1]");
  detail::check_option(armijo >= 0.0 && armijo < 1.0, o, "armijo", armijo, "must be in [0, 1)");
  detail::check_option(chord_contraction > 0.0 && chord_contraction < 1.0, o, "chord_contraction",
                       chord_contraction, "must be in (0, 1)");
  detail::check_option(lm_damping > 0.0, o, "lm_damping", lm_damping, "must be > 0");
  detail::check_option(lm_growth > 1.0, o, "lm_growth", lm_growth, "must be > 1");
  detail::check_option(lm_tries >= 0, o, "lm_tries", lm_tries, "must be >= 0");
  detail::check_option(max_coordinate_move > 0.0, o, "max_coordinate_move", max_coordinate_move,
                       "must be > 0");
  detail::check_option(mac_margin >= 0.0 && mac_margin < 1.0, o, "mac_margin", mac_margin,
                       "must be in [0, 1)");
  detail::check_option(min_speed_step > 0.0, o, "min_speed_step", min_speed_step, "must be > 0");
  detail::check_option(look_ahead >= 0.0, o, "look_ahead", look_ahead, "must be >= 0");
}

}  // namespace spinvar
