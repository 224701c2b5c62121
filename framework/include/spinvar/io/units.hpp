#pragma once
// The unit a study shows its speeds and frequencies in (its "units" field): its plots and
// terminal summaries; the files always hold rad/s.
#include <numbers>
#include <optional>
#include <string_view>

namespace spinvar {

enum class FrequencyUnit { rad_per_s, hertz, rpm };

constexpr std::string_view to_string(FrequencyUnit u) {
  switch (u) {
    case FrequencyUnit::rad_per_s:
      return "rad/s";
    case FrequencyUnit::hertz:
      return "Hz";
    case FrequencyUnit::rpm:
      return "rpm";
  }
  return "rad/s";
}

// The unit named `text` ("rad/s", "Hz", "rpm"), or nothing.
constexpr std::optional<FrequencyUnit> frequency_unit(std::string_view text) {
  for (FrequencyUnit u : {FrequencyUnit::rad_per_s, FrequencyUnit::hertz, FrequencyUnit::rpm})
    if (to_string(u) == text) return u;
  return std::nullopt;
}

// How many of `u` make one rad/s: 1 / (2 pi) Hz, 60 / (2 pi) rpm.
constexpr double per_rad_per_s(FrequencyUnit u) {
  switch (u) {
    case FrequencyUnit::rad_per_s:
      return 1.0;
    case FrequencyUnit::hertz:
      return 0.5 / std::numbers::pi;
    case FrequencyUnit::rpm:
      return 30.0 / std::numbers::pi;
  }
  return 1.0;
}

}  // namespace spinvar
