#pragma once
// The quantities of a mode a study may propagate (a sweep study's "quantities"): the damped
// frequency, the natural frequency and the damping ratio, as modal.hpp defines them.
#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <string_view>

namespace spinvar {

enum class Quantity { frequency, natural_frequency, damping_ratio };

// How each is named: in study files, the CSV's `quantity` column and plot file names; in titles
// (singular and plural); and the unit of its values (the damping ratio has none).
struct QuantityNames {
  Quantity quantity;
  std::string_view name, words, plural, unit;
};

inline constexpr std::array<QuantityNames, 3> quantity_names{{
    {Quantity::frequency, "frequency", "damped frequency", "damped frequencies", "rad/s"},
    {Quantity::natural_frequency, "natural_frequency", "natural frequency", "natural frequencies",
     "rad/s"},
    {Quantity::damping_ratio, "damping_ratio", "damping ratio", "damping ratios", ""},
}};

// What a study propagates when it does not say: the damped frequency alone.
inline constexpr std::array<Quantity, 1> default_quantities{Quantity::frequency};

constexpr const QuantityNames& names_of(Quantity q) {
  return quantity_names[static_cast<std::size_t>(q)];
}
constexpr std::string_view to_string(Quantity q) { return names_of(q).name; }
constexpr std::string_view quantity_words(Quantity q) { return names_of(q).words; }
constexpr std::string_view quantity_unit(Quantity q) { return names_of(q).unit; }

constexpr std::optional<Quantity> quantity_named(std::string_view name) {
  for (const QuantityNames& n : quantity_names)
    if (n.name == name) return n.quantity;
  return std::nullopt;
}

// Where quantity `q` sits in `qs`, or qs.size().
constexpr std::size_t quantity_index(std::span<const Quantity> qs, Quantity q) {
  std::size_t k = 0;
  while (k < qs.size() && qs[k] != q) ++k;
  return k;
}

}  // namespace spinvar
