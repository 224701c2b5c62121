#pragma once
// Parameters carry units, valid ranges and defaults in one place.
#include <cstddef>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace spinvar {

struct Parameter {
  std::string name;
  std::string unit;
  std::string description;
  double nominal = 0.0;
  double lower = 0.0;  // valid range, inclusive; a model or study value outside it is an error
  double upper = 0.0;
  bool design = true;  // a design variable may carry a tolerance and has a sensitivity
};

// A structural, integer option of a plugin (the number of links of a chain, say): it fixes the
// parameter list. Given in a model file as "options": {"name": value}.
struct OptionSpec {
  std::string name;
  std::string description;
  int nominal = 0;
  int lower = 0;  // valid range, inclusive
  int upper = 0;
};
using OptionValues = std::map<std::string, int, std::less<>>;

class ParameterSet {
 public:
  ParameterSet() = default;
  explicit ParameterSet(std::vector<Parameter> params);  // throws on duplicates / bad ranges

  std::size_t size() const { return params_.size(); }
  const Parameter& operator[](std::size_t i) const { return params_[i]; }
  std::span<const Parameter> all() const { return params_; }
  std::optional<std::size_t> find(std::string_view name) const;
  std::size_t index(std::string_view name) const;  // throws std::invalid_argument if unknown
  std::vector<double> nominal() const;
  std::vector<std::size_t> design_variables() const;

 private:
  std::vector<Parameter> params_;
};

}  // namespace spinvar
