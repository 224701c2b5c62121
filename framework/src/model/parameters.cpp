#include "spinvar/model/parameters.hpp"

#include <cmath>
#include <stdexcept>

namespace spinvar {

ParameterSet::ParameterSet(std::vector<Parameter> params) : params_(std::move(params)) {
  for (std::size_t i = 0; i < params_.size(); ++i) {
    const Parameter& p = params_[i];
    if (p.name.empty())
      throw std::invalid_argument("parameter " + std::to_string(i) + " has no name");
    for (std::size_t j = 0; j < i; ++j)
      if (params_[j].name == p.name)
        throw std::invalid_argument("parameter '" + p.name + "' is declared twice");
    if (!std::isfinite(p.nominal) || std::isnan(p.lower) || std::isnan(p.upper) ||
        p.lower > p.upper || p.nominal < p.lower || p.nominal > p.upper)
      throw std::invalid_argument("parameter '" + p.name +
                                  "': nominal must be finite and inside [lower, upper]");
  }
}

std::optional<std::size_t> ParameterSet::find(std::string_view name) const {
  for (std::size_t i = 0; i < params_.size(); ++i)
    if (params_[i].name == name) return i;
  return std::nullopt;
}

std::size_t ParameterSet::index(std::string_view name) const {
  if (auto i = find(name)) return *i;
  std::string known;
  for (const auto& p : params_) known += (known.empty() ? "" : ", ") + p.name;
  throw std::invalid_argument("unknown parameter '" + std::string(name) + "' (known: " + known +
                              ")");
}

std::vector<double> ParameterSet::nominal() const {
  std::vector<double> v;
  v.reserve(params_.size());
  for (const auto& p : params_) v.push_back(p.nominal);
  return v;
}

std::vector<std::size_t> ParameterSet::design_variables() const {
  std::vector<std::size_t> v;
  for (std::size_t i = 0; i < params_.size(); ++i)
    if (params_[i].design) v.push_back(i);
  return v;
}

}  // namespace spinvar
